//! Collision objects through parry: planes, balls, boxes and closed triangle
//! meshes, static or moving rigidly (kinematic), as a signed distance with its
//! normal at any point. nalgebra is the crate's math; parry's vectors appear
//! only here.

use crate::SolidError;
use crate::winding::WindingTree;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::math::Vector;
use parry3d_f64::query::Ray;
use parry3d_f64::shape::{SharedShape, TriMeshFlags};
use std::sync::Arc;

/// A rigid collision object: its shape in its own frame, where that frame is
/// and how it moves, and the friction it offers.
#[derive(Clone)]
pub struct Collider {
    shape: SharedShape,
    /// A triangle mesh's winding tree, which decides its inside.
    winding: Option<Arc<WindingTree>>,
    /// The shape's frame in the world.
    pub pose: Isometry3<f64>,
    /// Velocity of the frame's origin, m/s.
    pub velocity: Vector3<f64>,
    /// Angular velocity, rad/s (world frame).
    pub angular_velocity: Vector3<f64>,
    /// Coulomb friction coefficient against it.
    pub friction: f64,
    /// Whether it takes back the reactions of what touches it (a rigid
    /// body): a deformable touching it then solves its steps to the tight
    /// tolerance, since an unconverged contact force would not be the one
    /// its own motion felt, and momentum would not balance.
    pub takes_reactions: bool,
}

impl std::fmt::Debug for Collider {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Collider")
            .field("shape", &self.shape.shape_type())
            .field("pose", &self.pose)
            .field("velocity", &self.velocity)
            .field("angular_velocity", &self.angular_velocity)
            .field("friction", &self.friction)
            .field("takes_reactions", &self.takes_reactions)
            .finish()
    }
}

fn finite(parameter: &'static str, values: &[f64]) -> Result<(), SolidError> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(&value) => Err(SolidError::Parameter {
            parameter,
            value,
            requirement: "must be a finite number",
        }),
        None => Ok(()),
    }
}

fn positive(parameter: &'static str, value: f64) -> Result<(), SolidError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(SolidError::Parameter {
            parameter,
            value,
            requirement: "must be a positive length in metres",
        })
    }
}

impl Collider {
    fn at(shape: SharedShape, pose: Isometry3<f64>) -> Self {
        Self {
            shape,
            winding: None,
            pose,
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
            friction: 0.0,
            takes_reactions: false,
        }
    }

    /// The half-space `normal . x <= offset` (the ground, a wall).
    pub fn plane(normal: [f64; 3], offset: f64) -> Result<Self, SolidError> {
        finite("plane normal", &normal)?;
        finite("plane offset", &[offset])?;
        let n = Vector3::from(normal);
        let length = n.norm();
        if length == 0.0 {
            return Err(SolidError::Parameter {
                parameter: "plane normal",
                value: 0.0,
                requirement: "must not be the zero vector",
            });
        }
        let n = n / length;
        Ok(Self::at(
            SharedShape::halfspace(Vector::new(n.x, n.y, n.z)),
            Isometry3::from_parts(Translation3::from(n * offset), UnitQuaternion::identity()),
        ))
    }

    /// A ball of `radius` around `center`.
    pub fn ball(center: [f64; 3], radius: f64) -> Result<Self, SolidError> {
        finite("ball centre", &center)?;
        positive("ball radius", radius)?;
        Ok(Self::at(
            SharedShape::ball(radius),
            Isometry3::translation(center[0], center[1], center[2]),
        ))
    }

    /// A box with half-extents `half` around `center`, axis-aligned.
    pub fn cuboid(center: [f64; 3], half: [f64; 3]) -> Result<Self, SolidError> {
        finite("box centre", &center)?;
        for h in half {
            positive("box half-extent", h)?;
        }
        Ok(Self::at(
            SharedShape::cuboid(half[0], half[1], half[2]),
            Isometry3::translation(center[0], center[1], center[2]),
        ))
    }

    /// The solid bounded by a closed, outward-oriented triangle mesh, given in
    /// its own frame (`pose` places it).
    pub fn mesh(
        vertices: &[[f64; 3]],
        triangles: &[[u32; 3]],
        pose: Isometry3<f64>,
    ) -> Result<Self, SolidError> {
        let points = vertices
            .iter()
            .map(|p| Vector::new(p[0], p[1], p[2]))
            .collect();
        let shape = SharedShape::trimesh_with_flags(
            points,
            triangles.to_vec(),
            TriMeshFlags::ORIENTED | TriMeshFlags::MERGE_DUPLICATE_VERTICES,
        )
        .map_err(|e| SolidError::Collision(e.to_string()))?;
        let corner = |v: u32| Vector3::from(vertices[v as usize]);
        let winding = WindingTree::new(triangles.iter().map(|t| t.map(corner)).collect());
        Ok(Self {
            winding: Some(Arc::new(winding)),
            ..Self::at(shape, pose)
        })
    }

    /// With friction coefficient `mu`.
    pub fn with_friction(mut self, mu: f64) -> Result<Self, SolidError> {
        if !(mu.is_finite() && mu >= 0.0) {
            return Err(SolidError::Parameter {
                parameter: "friction",
                value: mu,
                requirement: "the friction coefficient must be zero or positive",
            });
        }
        self.friction = mu;
        Ok(self)
    }

    /// The fraction of the way from `from` to `to` at which the segment
    /// first meets the collider's surface (`None`: it does not), for a
    /// `from` outside the collider. A thin collider that a move would cross
    /// whole is met here though both ends are outside it.
    pub fn first_hit(&self, from: &Vector3<f64>, to: &Vector3<f64>) -> Option<f64> {
        let inverse = self.pose.inverse();
        let origin = inverse.transform_point(&(*from).into());
        let direction = inverse.transform_vector(&(to - from));
        if direction.norm_squared() == 0.0 {
            return None;
        }
        let ray = Ray::new(
            Vector::new(origin.x, origin.y, origin.z),
            Vector::new(direction.x, direction.y, direction.z),
        );
        self.shape.cast_local_ray(&ray, 1.0, false)
    }

    /// Signed distance from `p` to the surface (negative inside) and the
    /// outward unit normal of the nearest surface point.
    pub fn signed_distance(&self, p: &Vector3<f64>) -> (f64, Vector3<f64>) {
        let local = self.pose.inverse_transform_point(&(*p).into());
        let query = Vector::new(local.x, local.y, local.z);
        let projection = self.shape.project_local_point(query, false);
        let offset = query - projection.point;
        let distance = offset.length();
        let inside = projection.is_inside && self.winds_around(query);
        let sign = if inside { -1.0 } else { 1.0 };
        let local_normal = if distance > 1e-12 {
            Vector3::new(offset.x, offset.y, offset.z) * (sign / distance)
        } else {
            self.surface_normal(query)
        };
        (sign * distance, self.pose.rotation * local_normal)
    }

    /// Whether a point that parry's nearest-feature test puts inside the
    /// shape is inside it: for a triangle mesh, by its winding number
    /// ([`crate::winding`]). The angle-weighted pseudo-normals that test
    /// relies on are wrong next to slivers, such as those of a melting
    /// body's embedded surface, and put points there inside from as far as
    /// the body is wide.
    fn winds_around(&self, q: Vector) -> bool {
        match &self.winding {
            Some(tree) => tree.winding_number(&Vector3::new(q.x, q.y, q.z)) > 0.5,
            None => true,
        }
    }

    /// The outward normal at a point on the surface (local frame), from the
    /// distance at points just off it.
    fn surface_normal(&self, q: Vector) -> Vector3<f64> {
        let scale = self.shape.compute_local_aabb().half_extents().length();
        // A half-space is unbounded: its size says nothing of the scale.
        let scale = if scale.is_finite() {
            scale.max(1e-6)
        } else {
            1.0
        };
        let h = 1e-7 * scale;
        let distance = |p: Vector| {
            let projection = self.shape.project_local_point(p, false);
            let d = (p - projection.point).length();
            if projection.is_inside { -d } else { d }
        };
        let mut n = Vector3::zeros();
        for a in 0..3 {
            let mut step = Vector::ZERO;
            step[a] = h;
            n[a] = distance(q + step) - distance(q - step);
        }
        n.try_normalize(0.0).unwrap_or_else(Vector3::y)
    }

    /// The box in the world that holds the collider's shape, `(lower,
    /// upper)` (unbounded for a half-space).
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        let local = self.shape.compute_local_aabb();
        let (lo, hi) = (local.mins, local.maxs);
        let mut lower = [f64::INFINITY; 3];
        let mut upper = [f64::NEG_INFINITY; 3];
        for corner in 0..8 {
            let pick = |a: usize, l: f64, h: f64| if corner >> a & 1 == 0 { l } else { h };
            let p = self.pose
                * nalgebra::Point3::new(
                    pick(0, lo.x, hi.x),
                    pick(1, lo.y, hi.y),
                    pick(2, lo.z, hi.z),
                );
            for a in 0..3 {
                lower[a] = lower[a].min(p[a]);
                upper[a] = upper[a].max(p[a]);
            }
        }
        (lower, upper)
    }

    /// Velocity of the collider's material at world point `p`, m/s.
    pub fn velocity_at(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.velocity
            + self
                .angular_velocity
                .cross(&(p - self.pose.translation.vector))
    }

    /// Moves the collider on by its velocities for `dt` seconds.
    pub fn advance(&mut self, dt: f64) {
        self.pose.translation.vector += self.velocity * dt;
        self.pose.rotation =
            UnitQuaternion::from_scaled_axis(self.angular_velocity * dt) * self.pose.rotation;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::winding::winding_number;

    /// The unit box with its corner `c` = (1, 1, 1) doubled by `c'`, a hair
    /// away, and two triangles of no area between them: what an embedded
    /// surface through a lattice node is made of. `c'` takes the corner's
    /// place in every triangle but the one `T1 = (c, x, y)` along the edge to
    /// `x` = (1, 1, 0); the slivers `(x, c, c')` and `(c, y, c')` close the
    /// surface. The first sliver's normal is noise, and points into the box.
    fn box_with_slivers() -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let (mut v, t) = meltburn_mesh::primitives::box_surface([0.0; 3], [1.0; 3]);
        let (c, x) = (7u32, 3u32);
        let doubled = v.len() as u32;
        let hair = 1e-13;
        v.push([1.0 - hair, 1.0 + hair, 1.0]);
        let first = t
            .iter()
            .position(|tri| (0..3).any(|k| (tri[k], tri[(k + 1) % 3]) == (c, x)))
            .expect("an edge from c to x");
        let k = (0..3).find(|&k| t[first][k] == c).expect("c");
        let y = t[first][(k + 2) % 3];
        let mut triangles: Vec<[u32; 3]> = t
            .iter()
            .enumerate()
            .map(|(i, tri)| {
                if i == first {
                    *tri
                } else {
                    tri.map(|w| if w == c { doubled } else { w })
                }
            })
            .collect();
        triangles.push([x, c, doubled]);
        triangles.push([c, y, doubled]);
        (v, triangles)
    }

    #[test]
    fn a_mesh_with_slivers_at_a_corner_knows_its_outside() {
        let (v, t) = box_with_slivers();
        let corners: Vec<[Vector3<f64>; 3]> = t
            .iter()
            .map(|tri| tri.map(|k| Vector3::from(v[k as usize])))
            .collect();
        assert!(
            (winding_number(corners.iter().copied(), &Vector3::repeat(0.5)) - 1.0).abs() < 1e-9
        );
        let cube = Collider::mesh(&v, &t, Isometry3::identity()).expect("cube");
        let mut wrong = Vec::new();
        for i in 0..9 {
            for j in 0..9 {
                for k in 0..9 {
                    let p = Vector3::new(
                        0.81 + 0.05 * i as f64,
                        0.81 + 0.05 * j as f64,
                        0.05 + 0.1 * k as f64,
                    );
                    let inside = p.iter().all(|&x| x < 1.0);
                    let (d, _) = cube.signed_distance(&p);
                    if (d < 0.0) != inside {
                        wrong.push((p, d));
                    }
                }
            }
        }
        assert!(
            wrong.is_empty(),
            "{} wrong: {:?}",
            wrong.len(),
            &wrong[..wrong.len().min(5)]
        );
    }

    /// A closed mesh gives the signed distance of a solid: negative inside.
    #[test]
    fn a_mesh_collider_knows_its_inside() {
        let (v, t) = meltburn_mesh::primitives::box_surface([-0.5; 3], [0.5; 3]);
        let cube = Collider::mesh(&v, &t, Isometry3::translation(0.0, 1.0, 0.0)).expect("cube");
        let (d, n) = cube.signed_distance(&Vector3::new(0.1, 1.45, 0.0));
        assert!(
            (d + 0.05).abs() < 1e-12 && (n - Vector3::y()).norm() < 1e-12,
            "{d} {n}"
        );
        let (d, n) = cube.signed_distance(&Vector3::new(0.1, 1.6, 0.0));
        assert!(
            (d - 0.1).abs() < 1e-12 && (n - Vector3::y()).norm() < 1e-12,
            "{d} {n}"
        );
        let ball = Collider::ball([0.0, 0.0, 0.0], 1.0).expect("ball");
        let (d, n) = ball.signed_distance(&Vector3::new(0.0, 0.0, 0.5));
        assert!(
            (d + 0.5).abs() < 1e-12 && (n - Vector3::z()).norm() < 1e-12,
            "{d} {n}"
        );
    }

    /// A segment that crosses a thin slab whole meets it at its near face;
    /// one that stops short, or passes beside it, does not.
    #[test]
    fn a_segment_through_a_thin_slab_meets_its_near_face() {
        let slab = Collider::cuboid([0.0, 0.5, 0.0], [1.0, 0.005, 1.0]).expect("slab");
        let from = Vector3::new(0.2, 0.6, 0.0);
        let t = slab
            .first_hit(&from, &Vector3::new(0.2, 0.4, 0.0))
            .expect("a hit");
        assert!((t - 0.475).abs() < 1e-12, "{t}");
        assert_eq!(slab.first_hit(&from, &Vector3::new(0.2, 0.51, 0.0)), None);
        assert_eq!(slab.first_hit(&from, &Vector3::new(3.0, 0.4, 0.0)), None);
    }

    /// On the surface of an unbounded half-space the normal is still its own.
    #[test]
    fn a_point_on_a_plane_has_the_plane_normal() {
        let floor = Collider::plane([0.0, 1.0, 0.0], 0.5).expect("plane");
        let (d, n) = floor.signed_distance(&Vector3::new(3.0, 0.5, -2.0));
        assert!(
            d.abs() < 1e-12 && (n - Vector3::y()).norm() < 1e-9,
            "{d} {n}"
        );
    }
}
