//! Simple polygons (2D outlines of shells).

use super::{Aabb, ParameterError, SignedDistance, require_finite};

/// A simple polygon: the exact signed distance to its boundary, negative inside
/// (by the even-odd crossing rule, the same for either orientation).
#[derive(Clone, Debug, PartialEq)]
pub struct Polygon {
    vertices: Vec<[f64; 2]>,
    bounds: Aabb<2>,
}

impl Polygon {
    /// The polygon through `vertices` in order (closed back to the first). It
    /// needs at least three vertices, a non-zero area, and no two edges may
    /// cross or touch except neighbours at their shared vertex.
    pub fn new(vertices: Vec<[f64; 2]>) -> Result<Self, ParameterError> {
        let invalid = |value: f64, requirement: &'static str| ParameterError {
            shape: "polygon",
            parameter: "vertices",
            value,
            requirement,
        };
        if vertices.len() < 3 {
            return Err(invalid(
                vertices.len() as f64,
                "a polygon needs at least three vertices",
            ));
        }
        for v in &vertices {
            require_finite("polygon", "vertices", v)?;
        }
        let n = vertices.len();
        for i in 0..n {
            for j in i + 1..n {
                let adjacent = j == i + 1 || (i == 0 && j == n - 1);
                let (a, b) = (vertices[i], vertices[(i + 1) % n]);
                let (c, d) = (vertices[j], vertices[(j + 1) % n]);
                if !adjacent && segments_meet(a, b, c, d) {
                    return Err(invalid(
                        i as f64,
                        "edges cross: the outline must be a simple polygon (value: the first \
                         crossing edge's index)",
                    ));
                }
            }
        }
        let area: f64 = (0..n)
            .map(|i| {
                let (p, q) = (vertices[i], vertices[(i + 1) % n]);
                0.5 * (p[0] * q[1] - p[1] * q[0])
            })
            .sum();
        if area.abs() <= f64::EPSILON * bounds_of(&vertices).max_extent().powi(2) {
            return Err(invalid(area, "the polygon encloses no area"));
        }
        let bounds = bounds_of(&vertices);
        Ok(Self { vertices, bounds })
    }

    /// The vertices, in order.
    pub fn vertices(&self) -> &[[f64; 2]] {
        &self.vertices
    }
}

trait Extent {
    fn max_extent(&self) -> f64;
}

impl Extent for Aabb<2> {
    fn max_extent(&self) -> f64 {
        (self.max[0] - self.min[0]).max(self.max[1] - self.min[1])
    }
}

fn bounds_of(vertices: &[[f64; 2]]) -> Aabb<2> {
    let mut b = Aabb {
        min: [f64::INFINITY; 2],
        max: [f64::NEG_INFINITY; 2],
    };
    for v in vertices {
        b = b.union(&Aabb { min: *v, max: *v });
    }
    b
}

fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

fn on_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> bool {
    cross(a, b, p) == 0.0
        && p[0] >= a[0].min(b[0])
        && p[0] <= a[0].max(b[0])
        && p[1] >= a[1].min(b[1])
        && p[1] <= a[1].max(b[1])
}

/// Whether closed segments `a b` and `c d` share a point.
fn segments_meet(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let (d1, d2) = (cross(c, d, a), cross(c, d, b));
    let (d3, d4) = (cross(a, b, c), cross(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    on_segment(a, c, d) || on_segment(b, c, d) || on_segment(c, a, b) || on_segment(d, a, b)
}

impl SignedDistance<2> for Polygon {
    fn signed_distance(&self, p: [f64; 2]) -> f64 {
        let n = self.vertices.len();
        let mut nearest = f64::INFINITY;
        let mut inside = false;
        for i in 0..n {
            let (a, b) = (self.vertices[i], self.vertices[(i + 1) % n]);
            let e = [b[0] - a[0], b[1] - a[1]];
            let w = [p[0] - a[0], p[1] - a[1]];
            let t = ((w[0] * e[0] + w[1] * e[1]) / (e[0] * e[0] + e[1] * e[1])).clamp(0.0, 1.0);
            let d = [w[0] - t * e[0], w[1] - t * e[1]];
            nearest = nearest.min(d[0] * d[0] + d[1] * d[1]);
            if (a[1] > p[1]) != (b[1] > p[1]) {
                let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * e[0];
                if p[0] < x {
                    inside = !inside;
                }
            }
        }
        if inside {
            -nearest.sqrt()
        } else {
            nearest.sqrt()
        }
    }

    fn bounds(&self) -> Aabb<2> {
        self.bounds
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_l_shape_has_exact_distances_either_way_round() {
        let l = vec![
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 2.0],
            [0.0, 2.0],
        ];
        let mut reversed = l.clone();
        reversed.reverse();
        for shape in [Polygon::new(l).unwrap(), Polygon::new(reversed).unwrap()] {
            assert!((shape.signed_distance([0.5, 0.5]) + 0.5).abs() < 1e-15);
            assert!((shape.signed_distance([1.5, 1.5]) - 0.5).abs() < 1e-15);
            assert!((shape.signed_distance([3.0, 0.5]) - 1.0).abs() < 1e-15);
            // Inside, nearest to the re-entrant corner point (1, 1).
            assert!((shape.signed_distance([0.7, 0.6]) + 0.5).abs() < 1e-12);
            assert!((shape.signed_distance([1.3, 1.4]) - 0.3).abs() < 1e-12);
        }
    }

    #[test]
    fn bad_outlines_are_refused() {
        assert!(Polygon::new(vec![[0.0, 0.0], [1.0, 0.0]]).is_err());
        assert!(Polygon::new(vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]).is_err());
        let bow_tie = vec![[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]];
        assert!(Polygon::new(bow_tie).is_err());
        assert!(Polygon::new(vec![[0.0, 0.0], [1.0, f64::NAN], [0.0, 1.0]]).is_err());
    }
}
