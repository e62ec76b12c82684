//! Exact signed distances of the primitive shapes.

use super::{Aabb, ParameterError, SignedDistance, norm, require_finite, require_positive};

/// A ball (a disk in 2D): `|x - center| - radius`.
#[derive(Clone, Debug, PartialEq)]
pub struct Sphere<const D: usize> {
    center: [f64; D],
    radius: f64,
}

impl<const D: usize> Sphere<D> {
    /// The ball of `radius` around `center`.
    pub fn new(center: [f64; D], radius: f64) -> Result<Self, ParameterError> {
        require_finite("sphere", "center", &center)?;
        require_positive("sphere", "radius", radius)?;
        Ok(Self { center, radius })
    }
}

impl<const D: usize> SignedDistance<D> for Sphere<D> {
    fn signed_distance(&self, p: [f64; D]) -> f64 {
        norm::<D>(std::array::from_fn(|a| p[a] - self.center[a])) - self.radius
    }

    fn bounds(&self) -> Aabb<D> {
        Aabb {
            min: std::array::from_fn(|a| self.center[a] - self.radius),
            max: std::array::from_fn(|a| self.center[a] + self.radius),
        }
    }
}

/// An axis-aligned box (a rectangle in 2D) between two corners.
///
/// Outside, the distance is that to the nearest point of the box; inside, minus
/// the distance to the nearest face.
#[derive(Clone, Debug, PartialEq)]
pub struct Cuboid<const D: usize> {
    min: [f64; D],
    max: [f64; D],
}

impl<const D: usize> Cuboid<D> {
    /// The box between corners `min` and `max`.
    pub fn new(min: [f64; D], max: [f64; D]) -> Result<Self, ParameterError> {
        require_finite("box", "lower corner", &min)?;
        require_finite("box", "upper corner", &max)?;
        for a in 0..D {
            require_positive("box", "extent (upper - lower)", max[a] - min[a])?;
        }
        Ok(Self { min, max })
    }
}

impl<const D: usize> SignedDistance<D> for Cuboid<D> {
    fn signed_distance(&self, p: [f64; D]) -> f64 {
        // q_a > 0 outside along axis a, the (negative) depth inside.
        let q: [f64; D] = std::array::from_fn(|a| {
            let center = 0.5 * (self.min[a] + self.max[a]);
            let half = 0.5 * (self.max[a] - self.min[a]);
            (p[a] - center).abs() - half
        });
        let outside = norm(q.map(|v| v.max(0.0)));
        let inside = q.iter().copied().fold(f64::NEG_INFINITY, f64::max).min(0.0);
        outside + inside
    }

    fn bounds(&self) -> Aabb<D> {
        Aabb {
            min: self.min,
            max: self.max,
        }
    }
}

/// A segment swept by a ball: `dist(x, [a, b]) - radius`.
#[derive(Clone, Debug, PartialEq)]
pub struct Capsule<const D: usize> {
    a: [f64; D],
    b: [f64; D],
    radius: f64,
}

impl<const D: usize> Capsule<D> {
    /// The capsule of `radius` around the segment from `a` to `b`.
    pub fn new(a: [f64; D], b: [f64; D], radius: f64) -> Result<Self, ParameterError> {
        require_finite("capsule", "end point", &a)?;
        require_finite("capsule", "end point", &b)?;
        require_positive("capsule", "radius", radius)?;
        Ok(Self { a, b, radius })
    }
}

impl<const D: usize> SignedDistance<D> for Capsule<D> {
    fn signed_distance(&self, p: [f64; D]) -> f64 {
        let ab: [f64; D] = std::array::from_fn(|i| self.b[i] - self.a[i]);
        let ap: [f64; D] = std::array::from_fn(|i| p[i] - self.a[i]);
        let length2: f64 = ab.iter().map(|v| v * v).sum();
        let t = if length2 > 0.0 {
            (ap.iter().zip(&ab).map(|(x, y)| x * y).sum::<f64>() / length2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        norm::<D>(std::array::from_fn(|i| ap[i] - t * ab[i])) - self.radius
    }

    fn bounds(&self) -> Aabb<D> {
        Aabb {
            min: std::array::from_fn(|i| self.a[i].min(self.b[i]) - self.radius),
            max: std::array::from_fn(|i| self.a[i].max(self.b[i]) + self.radius),
        }
    }
}

/// Splits `p - center` into the coordinate along `axis` and the distance from the
/// axis.
#[inline]
fn axial_radial(p: [f64; 3], center: [f64; 3], axis: usize) -> (f64, f64) {
    let d: [f64; 3] = std::array::from_fn(|i| p[i] - center[i]);
    let radial2: f64 = (0..3).filter(|&i| i != axis).map(|i| d[i] * d[i]).sum();
    (d[axis], radial2.sqrt())
}

fn require_axis(shape: &'static str, axis: usize) -> Result<(), ParameterError> {
    if axis < 3 {
        Ok(())
    } else {
        Err(ParameterError {
            shape,
            parameter: "axis",
            value: axis as f64,
            requirement: "must be 0 (x), 1 (y) or 2 (z)",
        })
    }
}

/// A solid circular cylinder with flat caps, around an axis through `center`.
#[derive(Clone, Debug, PartialEq)]
pub struct Cylinder {
    center: [f64; 3],
    radius: f64,
    half_height: f64,
    axis: usize,
}

impl Cylinder {
    /// The cylinder of `radius` and total `height` centred at `center`, its axis
    /// along coordinate `axis` (0, 1 or 2).
    pub fn new(
        center: [f64; 3],
        radius: f64,
        height: f64,
        axis: usize,
    ) -> Result<Self, ParameterError> {
        require_finite("cylinder", "center", &center)?;
        require_positive("cylinder", "radius", radius)?;
        require_positive("cylinder", "height", height)?;
        require_axis("cylinder", axis)?;
        Ok(Self {
            center,
            radius,
            half_height: 0.5 * height,
            axis,
        })
    }
}

impl SignedDistance<3> for Cylinder {
    fn signed_distance(&self, p: [f64; 3]) -> f64 {
        let (axial, radial) = axial_radial(p, self.center, self.axis);
        let q = [radial - self.radius, axial.abs() - self.half_height];
        norm(q.map(|v| v.max(0.0))) + q[0].max(q[1]).min(0.0)
    }

    fn bounds(&self) -> Aabb<3> {
        let half: [f64; 3] = std::array::from_fn(|i| {
            if i == self.axis {
                self.half_height
            } else {
                self.radius
            }
        });
        Aabb {
            min: std::array::from_fn(|i| self.center[i] - half[i]),
            max: std::array::from_fn(|i| self.center[i] + half[i]),
        }
    }
}

/// A torus: the points within `minor_radius` of a circle of `major_radius` around
/// `center`, in the plane normal to `axis`.
#[derive(Clone, Debug, PartialEq)]
pub struct Torus {
    center: [f64; 3],
    major_radius: f64,
    minor_radius: f64,
    axis: usize,
}

impl Torus {
    /// The torus around `center` whose ring lies in the plane normal to `axis`.
    pub fn new(
        center: [f64; 3],
        major_radius: f64,
        minor_radius: f64,
        axis: usize,
    ) -> Result<Self, ParameterError> {
        require_finite("torus", "center", &center)?;
        require_positive("torus", "major radius", major_radius)?;
        require_positive("torus", "minor radius", minor_radius)?;
        require_axis("torus", axis)?;
        if minor_radius >= major_radius {
            return Err(ParameterError {
                shape: "torus",
                parameter: "minor radius",
                value: minor_radius,
                requirement: "must be smaller than the major radius",
            });
        }
        Ok(Self {
            center,
            major_radius,
            minor_radius,
            axis,
        })
    }
}

impl SignedDistance<3> for Torus {
    fn signed_distance(&self, p: [f64; 3]) -> f64 {
        let (axial, radial) = axial_radial(p, self.center, self.axis);
        norm([radial - self.major_radius, axial]) - self.minor_radius
    }

    fn bounds(&self) -> Aabb<3> {
        let outer = self.major_radius + self.minor_radius;
        let half: [f64; 3] = std::array::from_fn(|i| {
            if i == self.axis {
                self.minor_radius
            } else {
                outer
            }
        });
        Aabb {
            min: std::array::from_fn(|i| self.center[i] - half[i]),
            max: std::array::from_fn(|i| self.center[i] + half[i]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_distance_is_exact() {
        let s = Sphere::new([1.0, 0.0, 0.0], 0.5).unwrap();
        assert!((s.signed_distance([3.0, 0.0, 0.0]) - 1.5).abs() < 1e-12);
        assert!((s.signed_distance([1.0, 0.0, 0.0]) + 0.5).abs() < 1e-12);
        assert!(Sphere::new([0.0; 3], -1.0).is_err());
        assert!(Sphere::new([f64::NAN, 0.0, 0.0], 1.0).is_err());
    }

    #[test]
    fn box_distance_outside_edges_and_inside() {
        let b = Cuboid::new([0.0, 0.0, 0.0], [2.0, 1.0, 1.0]).unwrap();
        // Beyond an edge: distance to the edge line.
        assert!((b.signed_distance([3.0, 2.0, 0.5]) - 2f64.sqrt()).abs() < 1e-12);
        // Inside: minus the distance to the nearest face.
        assert!((b.signed_distance([1.0, 0.2, 0.5]) + 0.2).abs() < 1e-12);
        assert!(Cuboid::new([0.0, 0.0], [1.0, 0.0]).is_err());
    }

    #[test]
    fn cylinder_torus_capsule() {
        let c = Cylinder::new([0.0; 3], 1.0, 2.0, 1).unwrap();
        assert!((c.signed_distance([2.0, 0.0, 0.0]) - 1.0).abs() < 1e-12);
        assert!((c.signed_distance([0.0, 3.0, 0.0]) - 2.0).abs() < 1e-12);
        assert!((c.signed_distance([0.0, 0.5, 0.0]) + 0.5).abs() < 1e-12);
        let t = Torus::new([0.0; 3], 1.0, 0.25, 1).unwrap();
        assert!((t.signed_distance([1.0, 0.0, 0.0]) + 0.25).abs() < 1e-12);
        assert!((t.signed_distance([0.0, 0.0, 0.0]) - 0.75).abs() < 1e-12);
        assert!(Torus::new([0.0; 3], 1.0, 1.5, 1).is_err());
        let k = Capsule::new([0.0, 0.0], [1.0, 0.0], 0.5).unwrap();
        assert!((k.signed_distance([0.5, 1.0]) - 0.5).abs() < 1e-12);
        assert!((k.signed_distance([2.0, 0.0]) - 0.5).abs() < 1e-12);
    }
}
