//! Solids for meltburn: deformable volumes (tetrahedral finite elements), and,
//! to come, shells, cloth and rigid bodies, with collisions through parry.
//!
//! * [`Elastic`]: isotropic elastic materials with Rayleigh damping;
//! * [`corotated`]: the invertible corotated constitutive model;
//! * [`Deformable`]: tetrahedral bodies, backward Euler with Newton and sparse
//!   Cholesky, built from a material-space mesh and following it as it changes;
//! * [`RigidBody`]: rigid bodies from closed meshes, with restitution and
//!   friction against the ground.

pub mod corotated;
mod deformable;
mod embedded;
mod error;
mod material;
mod rigid;

pub use deformable::{Deformable, Floor, SolveReport};
pub use error::SolidError;
pub use material::Elastic;
pub use rigid::{Ground, RigidBody};
