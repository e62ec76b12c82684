//! Preconditioned conjugate gradients.

use crate::multigrid::Multigrid;
use crate::preconditioner::Preconditioner;
use crate::solver::{PoissonSolver, StopReason, Tolerance};
use crate::{Mic0, PoissonSystem, PressureError};
use meltburn_linalg::vector::max_abs;
use meltburn_linalg::{
    self as linalg, Breakdown, Operator, Parallel, Settings, Start, Stop, conjugate_gradients,
};

/// Conjugate gradients (Hestenes and Stiefel 1952; the one implementation,
/// [`meltburn_linalg::conjugate_gradients`]) with preconditioner `P`, matrix
/// free on the grid stencil; the stencil products and vector kernels run in
/// parallel. The preconditioner is rebuilt only when the system changes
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
        let Some(preconditioner) = self.preconditioner.as_mut() else {
            return Err(PressureError::Factorization(
                "no preconditioner was built".into(),
            ));
        };
        let rhs_norm = max_abs(rhs);
        let target = tolerance.target(rhs_norm);
        system.remove_null_space(x);
        let solved = conjugate_gradients(
            &mut Stencil(system),
            &mut InRange {
                preconditioner,
                system,
            },
            rhs,
            x,
            Settings {
                start: Start::Guess,
                stop: Stop::MaxResidual(target),
                max_iterations: tolerance.max_iterations,
            },
            Parallel,
            &mut self.work,
        );
        match solved {
            Ok(solved) => Ok((solved.iterations, StopReason::Converged)),
            // Only a zero search direction has no curvature: the residual is
            // below rounding.
            Err(Breakdown::NoCurvature { iteration }) => Ok((iteration, StopReason::Converged)),
            Err(Breakdown::NonFinite { what }) => Err(PressureError::NonFinite { what, index: 0 }),
            Err(Breakdown::NotConverged {
                iterations,
                residual,
            }) => Err(PressureError::NotConverged {
                solver: P::NAME,
                iterations,
                residual,
                relative: residual / rhs_norm,
                target,
            }),
        }
    }
}

/// The Poisson matrix as conjugate gradients' operator, matrix free on the
/// grid stencil.
struct Stencil<'a, const D: usize>(&'a PoissonSystem<D>);

impl<const D: usize> Operator for Stencil<'_, D> {
    fn apply(&mut self, x: &[f64], y: &mut [f64]) {
        self.0.apply(x, y);
    }

    fn residual(&mut self, x: &[f64], b: &[f64], r: &mut [f64]) {
        self.0.residual(x, b, r);
    }
}

/// A Poisson preconditioner whose output is projected onto the complement of
/// the constants on floating components, so the iterates stay in the range of
/// the singular matrix.
struct InRange<'a, P, const D: usize> {
    preconditioner: &'a mut P,
    system: &'a PoissonSystem<D>,
}

impl<P: Preconditioner<D>, const D: usize> linalg::Preconditioner for InRange<'_, P, D> {
    fn apply(&mut self, r: &[f64], z: &mut [f64]) {
        self.preconditioner.apply(self.system, r, z);
        self.system.remove_null_space(z);
    }
}
