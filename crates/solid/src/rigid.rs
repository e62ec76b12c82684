//! Rigid bodies with contact and friction against a ground plane, after
//! Guendelman, Bridson and Fedkiw 2003: each step resolves collisions with
//! restitution on the predicted positions, adds gravity to the velocities,
//! then resolves contact (restitution zero) on the positions the new velocities
//! would reach, and only then moves the body. Impulses act at the surface
//! vertices, with Coulomb friction clamped to `mu` times the normal impulse.
//!
//! Mass, centre of mass and inertia come from the closed surface mesh and the
//! density by the divergence theorem (Mirtich 1996, over the tetrahedra that
//! join each triangle to the origin).

use crate::SolidError;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

/// A plane `n . x = offset` with the solid side where `n . x < offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ground {
    /// Unit normal, out of the ground.
    pub normal: Vector3<f64>,
    /// `n . x` on the plane, m.
    pub offset: f64,
    /// Coefficient of restitution `e` in `[0, 1]`.
    pub restitution: f64,
    /// Coefficient of friction `mu >= 0`.
    pub friction: f64,
}

/// A rigid body.
#[derive(Clone, Debug)]
pub struct RigidBody {
    mass: f64,
    inertia: Matrix3<f64>,
    points: Vec<Vector3<f64>>,
    /// Centre of mass, m.
    pub position: Vector3<f64>,
    /// Orientation.
    pub orientation: UnitQuaternion<f64>,
    /// Velocity of the centre of mass, m/s.
    pub velocity: Vector3<f64>,
    /// Angular velocity, rad/s (world frame).
    pub angular_velocity: Vector3<f64>,
}

impl RigidBody {
    /// The body of density `density` bounded by the closed, outward-oriented
    /// triangle mesh (`vertices`, `triangles`), at rest where the mesh is.
    pub fn from_mesh(
        vertices: &[[f64; 3]],
        triangles: &[[u32; 3]],
        density: f64,
    ) -> Result<Self, SolidError> {
        if !(density.is_finite() && density > 0.0) {
            return Err(SolidError::Parameter {
                parameter: "density",
                value: density,
                requirement: "density must be positive, in kg/m^3",
            });
        }
        let p = |v: u32| Vector3::from(vertices[v as usize]);
        let mut volume = 0.0;
        let mut first = Vector3::zeros();
        let mut second = Matrix3::zeros();
        for t in triangles {
            let (a, b, c) = (p(t[0]), p(t[1]), p(t[2]));
            let v = a.dot(&b.cross(&c)) / 6.0;
            volume += v;
            first += v * (a + b + c) / 4.0;
            // Second moment of the tetrahedron (0, a, b, c): V / 20 (sum x x^T
            // over the corners + (sum x)(sum x)^T).
            let s = a + b + c;
            second += v / 20.0
                * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
        }
        if !(volume.is_finite() && volume > 0.0) {
            return Err(SolidError::Parameter {
                parameter: "volume",
                value: volume,
                requirement: "the mesh must enclose a positive volume (closed, outward triangles)",
            });
        }
        let centre = first / volume;
        let covariance = density * (second - volume * centre * centre.transpose());
        let inertia = Matrix3::identity() * covariance.trace() - covariance;
        Ok(Self {
            mass: density * volume,
            inertia,
            points: vertices
                .iter()
                .map(|&x| Vector3::from(x) - centre)
                .collect(),
            position: centre,
            orientation: UnitQuaternion::identity(),
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
        })
    }

    /// Mass, kg.
    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// Inertia tensor about the centre of mass in the body frame, kg m^2.
    pub fn inertia(&self) -> Matrix3<f64> {
        self.inertia
    }

    fn inverse_inertia_world(&self, orientation: &UnitQuaternion<f64>) -> Matrix3<f64> {
        let r = orientation.to_rotation_matrix().into_inner();
        r * self.inertia.try_inverse().unwrap_or_else(Matrix3::zeros) * r.transpose()
    }

    /// World positions of the surface vertices.
    pub fn world_points(&self) -> Vec<Vector3<f64>> {
        self.points
            .iter()
            .map(|q| self.position + self.orientation * q)
            .collect()
    }

    /// Impulses at the vertices that the positions after `dt` would push into
    /// the ground, with restitution `e`, by sequential impulses over the
    /// vertices: each vertex's normal impulse is accumulated and kept
    /// non-negative, its friction impulse accumulated and kept within `mu`
    /// times the normal one (Coulomb's cone), so that resting contact sticks.
    fn resolve(&mut self, ground: &Ground, dt: f64, e: f64) {
        let inverse = self.inverse_inertia_world(&self.orientation);
        let n = ground.normal;
        let spin = UnitQuaternion::from_scaled_axis(self.angular_velocity * dt);
        let predicted_orientation = spin * self.orientation;
        let predicted_centre = self.position + self.velocity * dt;
        let touching: Vec<usize> = (0..self.points.len())
            .filter(|&k| {
                n.dot(&(predicted_centre + predicted_orientation * self.points[k])) < ground.offset
            })
            .collect();
        if touching.is_empty() {
            return;
        }
        let arms: Vec<Vector3<f64>> = touching
            .iter()
            .map(|&k| self.orientation * self.points[k])
            .collect();
        // The normal velocity each contact must reach: -e times its approach.
        let targets: Vec<f64> = arms
            .iter()
            .map(|r| {
                let vn = (self.velocity + self.angular_velocity.cross(r)).dot(&n);
                if vn < 0.0 { -e * vn } else { 0.0 }
            })
            .collect();
        let mut normal_impulse = vec![0.0f64; arms.len()];
        let mut friction_impulse = vec![Vector3::zeros(); arms.len()];
        for _sweep in 0..30 {
            let mut largest = 0.0f64;
            for (c, r) in arms.iter().enumerate() {
                let k =
                    |d: Vector3<f64>| 1.0 / self.mass + d.dot(&(inverse * r.cross(&d)).cross(r));
                let v = self.velocity + self.angular_velocity.cross(r);
                let vn = v.dot(&n);
                let total = (normal_impulse[c] + (targets[c] - vn) / k(n)).max(0.0);
                let dn = total - normal_impulse[c];
                normal_impulse[c] = total;
                let mut impulse = dn * n;
                let vt = v - vn * n;
                let speed = vt.norm();
                let mut wanted = friction_impulse[c];
                if speed > 1e-14 {
                    wanted -= vt / k(vt / speed);
                }
                let limit = ground.friction * normal_impulse[c];
                if wanted.norm() > limit {
                    wanted *= limit / wanted.norm();
                }
                impulse += wanted - friction_impulse[c];
                friction_impulse[c] = wanted;
                self.velocity += impulse / self.mass;
                self.angular_velocity += inverse * r.cross(&impulse);
                largest = largest.max(impulse.norm());
            }
            if largest < 1e-12 * self.mass {
                break;
            }
        }
    }

    /// Advances `dt` seconds under `gravity` above `ground`.
    pub fn step(&mut self, dt: f64, gravity: Vector3<f64>, ground: &Ground) {
        self.resolve(ground, dt, ground.restitution);
        self.velocity += gravity * dt;
        self.resolve(ground, dt, 0.0);
        self.position += self.velocity * dt;
        self.orientation =
            UnitQuaternion::from_scaled_axis(self.angular_velocity * dt) * self.orientation;
    }
}
