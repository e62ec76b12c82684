//! Triangle meshes in the preview: solids' surfaces, ray traced exactly
//! through a bounding volume hierarchy (median splits along the longest axis
//! of the centroids' bounds), with Möller and Trumbore's ray-triangle test.

use crate::camera::{cross, dot, normalize, sub};

/// Triangles in a leaf of the hierarchy, at most.
const LEAF_SIZE: usize = 4;

#[derive(Clone, Copy, Debug)]
struct Node {
    lower: [f64; 3],
    upper: [f64; 3],
    /// A leaf's first triangle (in `order`), or an inner node's second child
    /// (the first follows it).
    start: u32,
    /// Triangles of a leaf; 0 for an inner node.
    count: u32,
}

/// Where a ray meets a surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance along the (unit) ray.
    pub t: f64,
    /// Unit normal of the triangle, facing the ray's origin.
    pub normal: [f64; 3],
    /// Diffuse reflectance of the surface, linear RGB.
    pub color: [f64; 3],
}

/// Surfaces to render: triangles with a colour each mesh, in one hierarchy.
#[derive(Clone, Debug, Default)]
pub struct Surfaces {
    corners: Vec<[[f64; 3]; 3]>,
    colors: Vec<[f64; 3]>,
    nodes: Vec<Node>,
}

fn bounds(corners: &[[[f64; 3]; 3]], items: &[u32]) -> ([f64; 3], [f64; 3]) {
    let mut lower = [f64::INFINITY; 3];
    let mut upper = [f64::NEG_INFINITY; 3];
    for &i in items {
        for p in &corners[i as usize] {
            for a in 0..3 {
                lower[a] = lower[a].min(p[a]);
                upper[a] = upper[a].max(p[a]);
            }
        }
    }
    (lower, upper)
}

/// Distance along the ray to where it enters the box, if it does before `far`.
fn enters(origin: [f64; 3], inverse: [f64; 3], node: &Node, far: f64) -> Option<f64> {
    let (mut near, mut exit) = (0.0f64, far);
    for a in 0..3 {
        let t0 = (node.lower[a] - origin[a]) * inverse[a];
        let t1 = (node.upper[a] - origin[a]) * inverse[a];
        near = near.max(t0.min(t1));
        exit = exit.min(t0.max(t1));
        if near > exit {
            return None;
        }
    }
    Some(near)
}

/// Möller-Trumbore: distance along the ray to the triangle, if it meets it.
fn intersect(origin: [f64; 3], dir: [f64; 3], [a, b, c]: &[[f64; 3]; 3]) -> Option<f64> {
    let e1 = sub(*b, *a);
    let e2 = sub(*c, *a);
    let p = cross(dir, e2);
    let det = dot(e1, p);
    if det.abs() < 1e-18 {
        return None;
    }
    let inverse = 1.0 / det;
    let s = sub(origin, *a);
    let u = dot(s, p) * inverse;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = cross(s, e1);
    let v = dot(dir, q) * inverse;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = dot(e2, q) * inverse;
    (t > 0.0).then_some(t)
}

impl Surfaces {
    /// Adds a mesh: `vertices`, `triangles` over them, and its colour (linear
    /// RGB). Triangles naming a missing vertex are left out.
    pub fn add(&mut self, vertices: &[[f64; 3]], triangles: &[[u32; 3]], color: [f64; 3]) {
        for t in triangles {
            if t.iter().all(|&v| (v as usize) < vertices.len()) {
                self.corners.push(t.map(|v| vertices[v as usize]));
                self.colors.push(color);
            }
        }
        self.nodes.clear();
    }

    /// Whether there is nothing to render.
    pub fn is_empty(&self) -> bool {
        self.corners.is_empty()
    }

    /// Builds the hierarchy; call after the last [`Surfaces::add`].
    pub fn build(&mut self) {
        self.nodes.clear();
        if self.corners.is_empty() {
            return;
        }
        let mut order: Vec<u32> = (0..self.corners.len() as u32).collect();
        self.split(&mut order, 0);
        // Leaves index triangles in hierarchy order: store them that way.
        self.corners = order.iter().map(|&i| self.corners[i as usize]).collect();
        self.colors = order.iter().map(|&i| self.colors[i as usize]).collect();
    }

    fn split(&mut self, items: &mut [u32], offset: usize) -> usize {
        let (lower, upper) = bounds(&self.corners, items);
        let index = self.nodes.len();
        self.nodes.push(Node {
            lower,
            upper,
            start: offset as u32,
            count: items.len() as u32,
        });
        if items.len() <= LEAF_SIZE {
            return index;
        }
        let centroid = |i: u32| {
            let [a, b, c] = self.corners[i as usize];
            std::array::from_fn::<f64, 3, _>(|k| (a[k] + b[k] + c[k]) / 3.0)
        };
        let mut low = [f64::INFINITY; 3];
        let mut high = [f64::NEG_INFINITY; 3];
        for &i in items.iter() {
            let c = centroid(i);
            for a in 0..3 {
                low[a] = low[a].min(c[a]);
                high[a] = high[a].max(c[a]);
            }
        }
        let axis = (0..3)
            .max_by(|&a, &b| (high[a] - low[a]).total_cmp(&(high[b] - low[b])))
            .unwrap_or(0);
        let middle = items.len() / 2;
        items.select_nth_unstable_by(middle, |&i, &j| {
            centroid(i)[axis].total_cmp(&centroid(j)[axis])
        });
        let (left, right) = items.split_at_mut(middle);
        self.split(left, offset);
        let second = self.split(right, offset + middle);
        self.nodes[index].start = second as u32;
        self.nodes[index].count = 0;
        index
    }

    /// The nearest surface along the unit ray from `origin` within `far`.
    pub fn hit(&self, origin: [f64; 3], dir: [f64; 3], far: f64) -> Option<Hit> {
        if self.nodes.is_empty() {
            return None;
        }
        let inverse = dir.map(|d| if d == 0.0 { f64::INFINITY } else { 1.0 / d });
        let mut nearest: Option<(f64, usize)> = None;
        let mut stack = vec![0usize];
        while let Some(n) = stack.pop() {
            let node = &self.nodes[n];
            let limit = nearest.map_or(far, |(t, _)| t);
            if enters(origin, inverse, node, limit).is_none() {
                continue;
            }
            if node.count > 0 {
                let start = node.start as usize;
                for k in start..start + node.count as usize {
                    if let Some(t) = intersect(origin, dir, &self.corners[k])
                        && t < nearest.map_or(far, |(t, _)| t)
                    {
                        nearest = Some((t, k));
                    }
                }
            } else {
                stack.push(node.start as usize);
                stack.push(n + 1);
            }
        }
        nearest.map(|(t, k)| {
            let [a, b, c] = self.corners[k];
            let mut normal = normalize(cross(sub(b, a), sub(c, a)));
            if dot(normal, dir) > 0.0 {
                normal = normal.map(|v| -v);
            }
            Hit {
                t,
                normal,
                color: self.colors[k],
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit cube's surface, from `lower`.
    fn cube(lower: [f64; 3]) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        meltburn_mesh::primitives::box_surface(lower, lower.map(|c| c + 1.0))
    }

    #[test]
    fn rays_meet_the_nearest_of_many_cubes_as_brute_force_does() {
        let mut surfaces = Surfaces::default();
        let mut all = Vec::new();
        for k in 0..20 {
            let (v, t) = cube([2.0 * k as f64, 0.3 * (k % 3) as f64, 0.0]);
            surfaces.add(&v, &t, [0.5; 3]);
            all.extend(t.iter().map(|t| t.map(|i| v[i as usize])));
        }
        surfaces.build();
        for j in 0..200 {
            let origin = [0.2 * j as f64 - 2.0, 0.5, -5.0];
            let dir = normalize([0.1 * (j % 7) as f64 - 0.3, 0.05, 1.0]);
            let brute = all
                .iter()
                .filter_map(|c| intersect(origin, dir, c))
                .fold(f64::INFINITY, f64::min);
            let hit = surfaces.hit(origin, dir, f64::INFINITY);
            match hit {
                Some(h) => {
                    assert!((h.t - brute).abs() < 1e-12, "{} vs {brute}", h.t);
                    assert!(dot(h.normal, dir) <= 0.0);
                }
                None => assert!(brute.is_infinite()),
            }
        }
        // Straight at the first cube's face z = 0: 5 m away, normal toward us.
        let h = surfaces
            .hit([0.5, 0.5, -5.0], [0.0, 0.0, 1.0], f64::INFINITY)
            .expect("hits the first cube");
        assert!((h.t - 5.0).abs() < 1e-12 && (h.normal[2] + 1.0).abs() < 1e-12);
    }
}
