//! Preconditioned conjugate gradients.

use crate::multigrid::Multigrid;
use crate::preconditioner::Preconditioner;
use crate::solver::{PoissonSolver, StopReason, Tolerance};
use crate::vector::{axpy, dot, max_abs, xpby};
use crate::{Mic0, PoissonSystem, PressureError};

/// Conjugate gradients (Hestenes and Stiefel 1952) with preconditioner `P`,
/// matrix free on the grid stencil; the stencil products and vector kernels run
/// in parallel. The preconditioner is rebuilt only when the system changes
/// ([`PoissonSystem::id`]).
///
/// On floating components the preconditioned residual is projected onto the
/// complement of the constants each iteration, so the iterates stay in the range
/// of the singular matrix.
#[derive(Debug)]
pub struct Pcg<P, const D: usize> {
    preconditioner: Option<P>,
    work: Vec<f64>,
}

impl<P, const D: usize> Default for Pcg<P, D> {
    fn default() -> Self {
        Self {
            preconditioner: None,
            work: Vec::new(),
        }
    }
}

/// Conjugate gradients with the modified incomplete Cholesky preconditioner
/// MIC(0) ([`Mic0`]): serial substitutions, iterations growing with resolution.
pub type PcgSolver<const D: usize> = Pcg<Mic0, D>;

/// Conjugate gradients preconditioned by one multigrid V-cycle ([`Multigrid`];
/// McAdams, Sifakis and Teran 2010): iterations nearly independent of resolution.
pub type MgpcgSolver<const D: usize> = Pcg<Multigrid<D>, D>;

impl<P: Preconditioner<D>, const D: usize> PoissonSolver<D> for Pcg<P, D> {
    fn name(&self) -> &'static str {
        P::NAME
    }

    fn solve_compatible(
        &mut self,
        system: &PoissonSystem<D>,
        rhs: &[f64],
        x: &mut [f64],
        tolerance: &Tolerance,
    ) -> Result<(usize, StopReason), PressureError> {
        if self.preconditioner.as_ref().map(P::system_id) != Some(system.id()) {
            self.preconditioner = Some(P::build(system));
        }
        let Some(precon) = self.preconditioner.as_mut() else {
            return Err(PressureError::Factorization(
                "no preconditioner was built".into(),
            ));
        };
        let n = system.cell_count();
        self.work.resize(3 * n, 0.0);
        let (r, rest) = self.work.split_at_mut(n);
        let (z, s) = rest.split_at_mut(n);
        let rhs_norm = max_abs(rhs);
        let target = tolerance.target(rhs_norm);
        system.remove_null_space(x);
        let mut residual = system.residual(x, rhs, r);
        if residual <= target {
            return Ok((0, StopReason::Converged));
        }
        precon.apply(system, r, z);
        system.remove_null_space(z);
        s.copy_from_slice(z);
        let mut rho = dot(r, z);
        for iteration in 1..=tolerance.max_iterations {
            system.apply(s, z);
            let curvature = dot(s, z);
            if curvature.is_nan() {
                return Err(PressureError::NonFinite {
                    what: "the search direction",
                    index: 0,
                });
            }
            if curvature <= 0.0 {
                // Only a zero search direction has no curvature: the residual is
                // below rounding.
                return Ok((iteration, StopReason::Converged));
            }
            let alpha = rho / curvature;
            axpy(alpha, s, x);
            axpy(-alpha, z, r);
            residual = max_abs(r);
            if residual <= target {
                return Ok((iteration, StopReason::Converged));
            }
            if !residual.is_finite() {
                return Err(PressureError::NonFinite {
                    what: "the residual",
                    index: 0,
                });
            }
            precon.apply(system, r, z);
            system.remove_null_space(z);
            let rho_next = dot(r, z);
            xpby(z, rho_next / rho, s);
            rho = rho_next;
        }
        Err(PressureError::NotConverged {
            solver: P::NAME,
            iterations: tolerance.max_iterations,
            residual,
            relative: residual / rhs_norm,
            target,
        })
    }
}
