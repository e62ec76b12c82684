//! Convex bodies through parry: the contact normal and depth of two convex
//! shapes by GJK and EPA (the axis of least penetration), shared by all the
//! contact points between them.
//!
//! Points sampled on a surface take the normal of the nearest face of the
//! body they are in. Where two bodies sit flush (a box on a box of the same
//! width), a corner lies on the lower body's side face as much as on its top,
//! and the nearest face is ambiguous. For convex pairs the least-penetration
//! axis of the pair is the separating direction, and every point of the pair
//! takes it.

use nalgebra::{Isometry3, Vector3};
use parry3d_f64::math::{Pose, Rot3, Vector};
use parry3d_f64::query::details::contact_support_map_support_map;
use parry3d_f64::shape::{ConvexPolyhedron, SupportMap};

/// A convex body's shape in its own frame.
#[derive(Clone, Debug)]
pub struct ConvexShape {
    polyhedron: ConvexPolyhedron,
}

fn to_parry(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

fn from_parry(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

fn pose(isometry: &Isometry3<f64>) -> Pose {
    let q = isometry.rotation.quaternion();
    Pose::from_parts(
        to_parry(&isometry.translation.vector),
        Rot3::from_xyzw(q.i, q.j, q.k, q.w),
    )
}

/// Volume enclosed by an outward-oriented closed triangle mesh.
fn enclosed_volume(points: &[Vector3<f64>], triangles: &[[u32; 3]]) -> f64 {
    triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| points[v as usize]);
            a.dot(&b.cross(&c)) / 6.0
        })
        .sum()
}

impl ConvexShape {
    /// The convex hull of the closed mesh (`points`, `triangles`), if it
    /// encloses at most the share `tolerance` more than the mesh: a body
    /// whose surface has only shallow dents (a melting ice cube's, rounded
    /// and rippled by a fraction of a cell) collides as its hull.
    pub fn of_nearly_convex_mesh(
        points: &[Vector3<f64>],
        triangles: &[[u32; 3]],
        tolerance: f64,
    ) -> Option<Self> {
        let volume = enclosed_volume(points, triangles);
        let parry_points: Vec<Vector> = points.iter().map(to_parry).collect();
        let polyhedron = ConvexPolyhedron::from_convex_hull(&parry_points)?;
        let hull_points: Vec<Vector3<f64>> =
            polyhedron.points().iter().map(|&p| from_parry(p)).collect();
        let (_, hull_triangles) = polyhedron.to_trimesh();
        let hull_volume = enclosed_volume(&hull_points, &hull_triangles);
        ((hull_volume - volume).abs() <= tolerance * hull_volume).then_some(Self { polyhedron })
    }

    /// Its hull as a closed triangle mesh: vertices and outward triangles.
    pub fn hull(&self) -> (Vec<Vector3<f64>>, Vec<[u32; 3]>) {
        let points = self
            .polyhedron
            .points()
            .iter()
            .map(|&p| from_parry(p))
            .collect();
        (points, self.polyhedron.to_trimesh().1)
    }

    /// The separating axis of `self` at `pose_self` and `other` at
    /// `pose_other`: the unit normal out of `other` toward `self` (through
    /// their closest points when apart, along the least penetration when
    /// overlapping), and the distance between them along it (negative:
    /// overlapping). `None` only for degenerate shapes.
    pub fn separation(
        &self,
        pose_self: &Isometry3<f64>,
        other: &ConvexShape,
        pose_other: &Isometry3<f64>,
    ) -> Option<(Vector3<f64>, f64)> {
        let query = |pose_self: &Isometry3<f64>| {
            let other_to_self = pose_other.inverse() * pose_self;
            contact_support_map_support_map(
                &pose(&other_to_self),
                &other.polyhedron,
                &self.polyhedron,
                f64::MAX,
            )
        };
        let contact = query(pose_self)?;
        let apart = pose_self.translation.vector - pose_other.translation.vector;
        let normal = if contact.dist.abs() <= 1e-9 * apart.norm() {
            // Exactly touching (bodies placed flush), GJK and EPA give no
            // axis (parry returns an arbitrary one): shapes pulled apart by
            // a hair along the line of centres have a well-defined one.
            let mut nudged = *pose_self;
            nudged.translation.vector += 1e-8 * apart;
            query(&nudged).map_or(contact.normal1, |c| c.normal1)
        } else {
            contact.normal1
        };
        Some((pose_other.rotation * from_parry(normal), contact.dist))
    }

    /// How far `point` is inside the shape at `pose`, measured along the unit
    /// direction `normal` out of it: the height of its support plane toward
    /// `normal` above the point (positive: inside that plane).
    pub fn depth_along(
        &self,
        pose: &Isometry3<f64>,
        normal: &Vector3<f64>,
        point: &Vector3<f64>,
    ) -> f64 {
        let local = pose.rotation.inverse() * normal;
        let support = pose
            * nalgebra::Point3::from(from_parry(
                self.polyhedron.local_support_point(to_parry(&local)),
            ));
        normal.dot(&(support.coords - point))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube(side: f64) -> (Vec<Vector3<f64>>, Vec<[u32; 3]>) {
        let (corners, triangles) =
            meltburn_mesh::primitives::box_surface([-0.5 * side; 3], [0.5 * side; 3]);
        (corners.into_iter().map(Vector3::from).collect(), triangles)
    }

    #[test]
    fn flush_boxes_separate_along_the_stacking_axis() {
        let (points, triangles) = cube(0.2);
        let shape = ConvexShape::of_nearly_convex_mesh(&points, &triangles, 1e-9)
            .expect("a cube is convex");
        let below = Isometry3::translation(0.0, 0.1, 0.0);
        // Flush in z, 2 mm off in x, 0.5 mm into the box below.
        let above = Isometry3::translation(0.002, 0.2995 - 0.0, 0.0);
        let (normal, distance) = shape
            .separation(&above, &shape, &below)
            .expect("a cube is not degenerate");
        assert!((normal - Vector3::y()).norm() < 1e-9, "{normal:?}");
        assert!((distance + 5e-4).abs() < 1e-9, "{distance}");
        let corner = Vector3::new(0.1, 0.1995, 0.1);
        assert!((shape.depth_along(&below, &normal, &corner) - 5e-4).abs() < 1e-12);
        // Exactly flush: parry's own axis is arbitrary there.
        let flush = Isometry3::translation(0.0, 0.3, 0.0);
        let (normal, distance) = shape.separation(&flush, &shape, &below).expect("flush");
        assert!(
            (normal - Vector3::y()).norm() < 1e-9 && distance == 0.0,
            "{normal:?}"
        );
        let apart = Isometry3::translation(0.0, 0.31, 0.0);
        let (normal, distance) = shape.separation(&apart, &shape, &below).expect("apart");
        assert!((normal - Vector3::y()).norm() < 1e-9 && (distance - 0.01).abs() < 1e-9);
    }

    #[test]
    fn a_torus_like_mesh_is_not_convex() {
        // A cube with its top face pushed in: the hull holds more.
        let (mut points, triangles) = cube(0.2);
        points.push(Vector3::zeros());
        let dented: Vec<[u32; 3]> = triangles
            .iter()
            .enumerate()
            .flat_map(|(t, tri)| {
                // The top face (y = +0.1) becomes a pyramid dipping to the centre.
                if t == 6 || t == 7 {
                    vec![
                        [tri[0], tri[1], 8],
                        [tri[1], tri[2], 8],
                        [tri[2], tri[0], 8],
                    ]
                } else {
                    vec![*tri]
                }
            })
            .collect();
        assert!(ConvexShape::of_nearly_convex_mesh(&points, &dented, 1e-9).is_none());
        assert!(ConvexShape::of_nearly_convex_mesh(&points[..8], &triangles, 1e-9).is_some());
        // The dent takes a sixth of the cube (a pyramid to the centre): a
        // body that may be a fifth off convex collides as its hull.
        assert!(ConvexShape::of_nearly_convex_mesh(&points, &dented, 0.1).is_none());
        assert!(ConvexShape::of_nearly_convex_mesh(&points, &dented, 0.2).is_some());
    }
}
