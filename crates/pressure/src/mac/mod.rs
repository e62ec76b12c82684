//! The Poisson problem of a MAC-grid fluid: what bounds it ([`Domain`]), its
//! assembly into a [`PoissonSystem`](crate::PoissonSystem) ([`Assembly`]), and the
//! projection of a velocity field ([`Projection`]).

mod assembly;
mod domain;
mod projection;

pub use assembly::{Assembly, FaceRole};
pub use domain::{CellKind, Density, Domain, Front, GHOST_FLUID_MIN_THETA, Wall};
pub use projection::{Projection, ProjectionReport};
