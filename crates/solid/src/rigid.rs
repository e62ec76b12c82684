//! Rigid bodies: mass properties from a closed surface mesh, and the state
//! the contact solver of [`crate::RigidWorld`] advances.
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

/// Mass, centre of mass and inertia of a closed surface of uniform
/// density, and its vertices about the centre.
struct MassProperties {
    mass: f64,
    centre: Vector3<f64>,
    inertia: Matrix3<f64>,
    points: Vec<Vector3<f64>>,
}

impl MassProperties {
    /// By the divergence theorem over the tetrahedra joining each triangle
    /// to the origin (Mirtich 1996).
    fn of_mesh(
        vertices: &[[f64; 3]],
        triangles: &[[u32; 3]],
        density: f64,
    ) -> Result<Self, SolidError> {
        crate::material::check_density(density)?;
        for (t, tri) in triangles.iter().enumerate() {
            if let Some(&v) = tri.iter().find(|&&v| v as usize >= vertices.len()) {
                return Err(SolidError::Index {
                    element: t,
                    vertex: v as usize,
                    count: vertices.len(),
                });
            }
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
        Ok(Self {
            mass: density * volume,
            centre,
            inertia: Matrix3::identity() * covariance.trace() - covariance,
            points: vertices
                .iter()
                .map(|&x| Vector3::from(x) - centre)
                .collect(),
        })
    }
}

/// A rigid body.
#[derive(Clone, Debug)]
pub struct RigidBody {
    mass: f64,
    inertia: Matrix3<f64>,
    pub(crate) points: Vec<Vector3<f64>>,
    pub(crate) triangles: Vec<[u32; 3]>,
    /// Coefficient of restitution against other bodies, in `[0, 1]`.
    pub restitution: f64,
    /// Coefficient of friction against other bodies.
    pub friction: f64,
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
        let shape = MassProperties::of_mesh(vertices, triangles, density)?;
        Ok(Self {
            mass: shape.mass,
            inertia: shape.inertia,
            points: shape.points,
            triangles: triangles.to_vec(),
            restitution: 0.0,
            friction: 0.5,
            position: shape.centre,
            orientation: UnitQuaternion::identity(),
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
        })
    }

    /// Gives the body a new surface (`vertices`, `triangles`), closed and
    /// outward, of density `density`: a melting body's, after its material
    /// has eroded. The vertices are in a frame that is the body's up to a
    /// translation (its material space), where the centre of mass was at
    /// `centre`; returns where it is now in that frame.
    ///
    /// Every point of the material that remains keeps its place and its
    /// velocity `v + omega x r`: the centre moves to the new centre of mass,
    /// its velocity takes the rigid motion there, the spin is kept, and mass
    /// and inertia are those of the new surface. What is gone takes its own
    /// momentum with it.
    pub fn reshape(
        &mut self,
        vertices: &[[f64; 3]],
        triangles: &[[u32; 3]],
        density: f64,
        centre: Vector3<f64>,
    ) -> Result<Vector3<f64>, SolidError> {
        let shape = MassProperties::of_mesh(vertices, triangles, density)?;
        let moved = self.orientation * (shape.centre - centre);
        self.position += moved;
        self.velocity += self.angular_velocity.cross(&moved);
        self.mass = shape.mass;
        self.inertia = shape.inertia;
        self.points = shape.points;
        self.triangles = triangles.to_vec();
        Ok(shape.centre)
    }

    /// Mass, kg.
    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// Inertia tensor about the centre of mass in the body frame, kg m^2.
    pub fn inertia(&self) -> Matrix3<f64> {
        self.inertia
    }

    /// The inverse of the inertia tensor turned to the world frame by
    /// `orientation`, `R I^-1 R^T`, 1/(kg m^2).
    pub fn inverse_inertia_world(&self, orientation: &UnitQuaternion<f64>) -> Matrix3<f64> {
        let r = orientation.to_rotation_matrix().into_inner();
        r * self.inertia.try_inverse().unwrap_or_else(Matrix3::zeros) * r.transpose()
    }

    /// Changes the motion by the impulse `impulse` (N s) with moment
    /// `moment` about the centre of mass (N m s): `v += J / m`,
    /// `omega += I^-1 L` with the inertia turned to the world frame.
    pub fn apply_impulse(&mut self, impulse: Vector3<f64>, moment: Vector3<f64>) {
        self.velocity += impulse / self.mass;
        self.angular_velocity += self.inverse_inertia_world(&self.orientation) * moment;
    }

    /// The surface's triangles, over [`RigidBody::world_points`].
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// World positions of the surface vertices.
    pub fn world_points(&self) -> Vec<Vector3<f64>> {
        self.points
            .iter()
            .map(|q| self.position + self.orientation * q)
            .collect()
    }

    /// Advances `dt` seconds under `gravity` above `ground`, alone.
    pub fn step(&mut self, dt: f64, gravity: Vector3<f64>, ground: &Ground) {
        let mut world = crate::RigidWorld::new(Some(*ground));
        world.add(self.clone());
        world.step(dt, gravity);
        *self = world.bodies()[0].clone();
    }
}
