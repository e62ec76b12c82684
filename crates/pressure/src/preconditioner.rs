//! What conjugate gradients needs of a preconditioner.

use crate::PoissonSystem;

/// An approximation `M^-1` of `A^-1`, symmetric positive definite, built once
/// per system.
pub trait Preconditioner<const D: usize>: Send + Sync + std::fmt::Debug + Sized {
    /// The solver's name in reports.
    const NAME: &'static str;

    /// The preconditioner of `system`.
    fn build(system: &PoissonSystem<D>) -> Self;

    /// The [`PoissonSystem::id`] it was built for.
    fn system_id(&self) -> u64;

    /// `z = M^-1 r` (zero off the unknowns).
    fn apply(&mut self, system: &PoissonSystem<D>, r: &[f64], z: &mut [f64]);
}
