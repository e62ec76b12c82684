//! Triangle meshes in the preview: solids' surfaces, ray traced exactly by
//! parry's triangle mesh (its bounding volume hierarchy and ray-triangle
//! test), both faces of every triangle.

use nalgebra::Vector3;
use parry3d_f64::math::Vector;
use parry3d_f64::query::{Ray, RayCast};
use parry3d_f64::shape::TriMesh;

/// Where a ray meets a surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance along the (unit) ray.
    pub t: f64,
    /// Unit normal of the triangle, facing the ray's origin.
    pub normal: Vector3<f64>,
    /// Diffuse reflectance of the surface, linear RGB.
    pub color: [f64; 3],
}

/// Surfaces to render: triangles with a colour each mesh, in one hierarchy.
#[derive(Clone, Default)]
pub struct Surfaces {
    corners: Vec<[[f64; 3]; 3]>,
    colors: Vec<[f64; 3]>,
    mesh: Option<TriMesh>,
}

impl std::fmt::Debug for Surfaces {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Surfaces")
            .field("triangles", &self.corners.len())
            .field("built", &self.mesh.is_some())
            .finish()
    }
}

fn parry(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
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
        self.mesh = None;
    }

    /// Whether there is nothing to render.
    pub fn is_empty(&self) -> bool {
        self.corners.is_empty()
    }

    /// Builds the hierarchy; call after the last [`Surfaces::add`]. Each
    /// triangle keeps its own corners, so triangle `k` of the mesh is the
    /// `k`-th added and its colour is found by its index.
    pub fn build(&mut self) {
        let vertices: Vec<Vector> = self
            .corners
            .iter()
            .flatten()
            .map(|p| Vector::new(p[0], p[1], p[2]))
            .collect();
        let triangles: Vec<[u32; 3]> = (0..self.corners.len() as u32)
            .map(|k| [3 * k, 3 * k + 1, 3 * k + 2])
            .collect();
        // Only an empty list of triangles is refused, and that renders nothing.
        self.mesh = TriMesh::new(vertices, triangles).ok();
    }

    /// The nearest surface along the unit ray from `origin` within `far`.
    pub fn hit(&self, origin: &Vector3<f64>, dir: &Vector3<f64>, far: f64) -> Option<Hit> {
        let mesh = self.mesh.as_ref()?;
        let ray = Ray::new(parry(origin), parry(dir));
        let found = mesh.cast_local_ray_and_get_normal(&ray, far, false)?;
        let k = found.subshape as usize;
        let [a, b, c] = self.corners[k].map(Vector3::from);
        let mut normal = (b - a).cross(&(c - a)).normalize();
        if normal.dot(dir) > 0.0 {
            normal = -normal;
        }
        Some(Hit {
            t: found.time_of_impact,
            normal,
            color: self.colors[k],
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

    /// Möller and Trumbore's ray-triangle test, the brute-force reference:
    /// distance along the unit ray to the triangle, if it meets it.
    fn moller_trumbore(
        origin: &Vector3<f64>,
        dir: &Vector3<f64>,
        t: &[[f64; 3]; 3],
    ) -> Option<f64> {
        let [a, b, c] = t.map(Vector3::from);
        let (e1, e2) = (b - a, c - a);
        let p = dir.cross(&e2);
        let det = e1.dot(&p);
        if det.abs() < 1e-18 {
            return None;
        }
        let s = origin - a;
        let u = s.dot(&p) / det;
        let q = s.cross(&e1);
        let v = dir.dot(&q) / det;
        let t = e2.dot(&q) / det;
        ((0.0..=1.0).contains(&u) && v >= 0.0 && u + v <= 1.0 && t > 0.0).then_some(t)
    }

    #[test]
    fn rays_meet_the_nearest_of_many_cubes_as_brute_force_does() {
        let mut surfaces = Surfaces::default();
        let mut all = Vec::new();
        for k in 0..20 {
            let (v, t) = cube([2.0 * k as f64, 0.3 * (k % 3) as f64, 0.0]);
            surfaces.add(&v, &t, [0.05 * k as f64; 3]);
            all.extend(t.iter().map(|t| (t.map(|i| v[i as usize]), k)));
        }
        surfaces.build();
        for j in 0..200 {
            let origin = Vector3::new(0.2 * j as f64 - 2.0, 0.5, -5.0);
            let dir = Vector3::new(0.1 * (j % 7) as f64 - 0.3, 0.05, 1.0).normalize();
            let brute = all
                .iter()
                .filter_map(|(c, k)| moller_trumbore(&origin, &dir, c).map(|t| (t, *k)))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let hit = surfaces.hit(&origin, &dir, f64::INFINITY);
            match (hit, brute) {
                (Some(h), Some((t, k))) => {
                    assert!((h.t - t).abs() < 1e-12, "{} vs {t}", h.t);
                    assert!(h.normal.dot(&dir) <= 0.0);
                    assert_eq!(h.color, [0.05 * k as f64; 3], "the colour of the cube met");
                }
                (None, None) => {}
                (h, b) => panic!("parry {h:?}, brute force {b:?}"),
            }
        }
        // Straight at the first cube's face z = 0: 5 m away, normal toward us.
        let h = surfaces
            .hit(&Vector3::new(0.5, 0.5, -5.0), &Vector3::z(), f64::INFINITY)
            .expect("hits the first cube");
        assert!((h.t - 5.0).abs() < 1e-12 && (h.normal.z + 1.0).abs() < 1e-12);
        // Nothing within a shorter reach, and nothing in an empty scene.
        assert!(
            surfaces
                .hit(&Vector3::new(0.5, 0.5, -5.0), &Vector3::z(), 4.0)
                .is_none()
        );
        let mut empty = Surfaces::default();
        empty.build();
        assert!(
            empty
                .hit(&Vector3::zeros(), &Vector3::z(), f64::INFINITY)
                .is_none()
        );
    }
}
