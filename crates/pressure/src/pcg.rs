//! Preconditioned conjugate gradients.

use crate::mic0::Mic0;
use crate::solver::{PoissonSolver, StopReason, Tolerance};
use crate::vector::{axpy, dot, max_abs, xpby};
use crate::{PoissonSystem, PressureError};

/// Conjugate gradients (Hestenes and Stiefel 1952) preconditioned with MIC(0),
/// matrix free on the grid stencil. The stencil products and vector kernels run
/// in parallel; the triangular substitutions of the preconditioner are serial.
///
/// On floating components the preconditioned residual is projected onto the
/// complement of the constants each iteration, so the iterates stay in the range
/// of the singular matrix.
#[derive(Debug, Default)]
pub struct PcgSolver {
    preconditioner: Option<Mic0>,
    work: Vec<f64>,
}

impl<const D: usize> PoissonSolver<D> for PcgSolver {
    fn name(&self) -> &'static str {
        "mic-pcg"
    }

    fn solve_compatible(
        &mut self,
        system: &PoissonSystem<D>,
        rhs: &[f64],
        x: &mut [f64],
        tolerance: &Tolerance,
    ) -> Result<(usize, StopReason), PressureError> {
        if self.preconditioner.as_ref().map(Mic0::system_id) != Some(system.id()) {
            self.preconditioner = Some(Mic0::new(system));
        }
        let Some(precon) = self.preconditioner.as_ref() else {
            return Err(PressureError::Factorization(
                "no preconditioner was built".into(),
            ));
        };
        let n = system.cell_count();
        self.work.resize(4 * n, 0.0);
        let (r, rest) = self.work.split_at_mut(n);
        let (z, rest) = rest.split_at_mut(n);
        let (s, q) = rest.split_at_mut(n);
        let target = tolerance.target(max_abs(rhs));
        system.remove_null_space(x);
        let mut residual = system.residual(x, rhs, r);
        if residual <= target {
            return Ok((0, StopReason::Converged));
        }
        precon.apply(system, r, q, z);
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
            precon.apply(system, r, q, z);
            system.remove_null_space(z);
            let rho_next = dot(r, z);
            xpby(z, rho_next / rho, s);
            rho = rho_next;
        }
        let rhs_norm = max_abs(rhs);
        Err(PressureError::NotConverged {
            solver: "mic-pcg",
            iterations: tolerance.max_iterations,
            residual,
            relative: residual / rhs_norm,
            target,
        })
    }
}
