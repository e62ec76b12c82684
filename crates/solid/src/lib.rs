//! Solids for meltburn: deformable volumes (tetrahedral finite elements),
//! sheets (cloth and shells) and rigid bodies, with collisions through parry.
//!
//! * [`Elastic`] and [`Cloth`]: isotropic elastic materials with Rayleigh
//!   damping, for volumes and for thin sheets;
//! * [`corotated`]: the invertible corotated constitutive model;
//! * [`Deformable`]: tetrahedral volumes and triangle sheets, backward Euler
//!   with Newton and sparse Cholesky (a sheet's preconditioning conjugate
//!   gradients), contact and friction in the same solve;
//!   built from a material-space mesh, a body follows it as it changes;
//! * [`Collider`]: planes, balls, boxes and closed meshes through parry;
//! * [`RigidBody`] and [`RigidWorld`]: rigid bodies from closed meshes, with
//!   restitution, friction and stacking against the ground, kinematic
//!   colliders and each other (Guendelman et al. 2003, shock propagation).

mod backward_euler;
mod bending;
mod collider;
mod contact;
mod convex;
pub mod corotated;
mod deformable;
mod elements;
mod embedded;
mod embedded_sheet;
mod error;
mod friction;
mod hessian;
mod material;
mod membrane;
mod pressure_load;
mod rigid;
mod rigid_world;
mod self_collision;
mod tetrahedra;
mod winding;

pub use backward_euler::SolveReport;
pub use collider::Collider;
pub use contact::{Reaction, SurfacePoint};
pub use deformable::Deformable;
pub use embedded_sheet::SheetChart;
pub use error::SolidError;
pub use material::{Cloth, Elastic, RigidMaterial};
pub use rigid::{Ground, RigidBody};
pub use rigid_world::RigidWorld;
pub use winding::winding_number;
