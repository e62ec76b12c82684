//! The solver trait, tolerances and reports.

use crate::{CholeskySolver, MgpcgSolver, PcgSolver, PoissonSystem, PressureError};
use meltburn_linalg::vector::max_abs;
use std::fmt::Debug;

/// When an iterative solve may stop: once the max-norm residual
/// `|b - A p|_inf <= max(relative |b|_inf, absolute)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    /// Residual relative to the right-hand side.
    pub relative: f64,
    /// Absolute residual, in the units of the right-hand side.
    pub absolute: f64,
    /// Iterations after which the solve fails.
    pub max_iterations: usize,
}

/// The most iterations a solve may be allowed: past it a solve that has not
/// converged will not, and only the wait grows.
pub const MAX_ITERATIONS: usize = 100_000;

impl Default for Tolerance {
    fn default() -> Self {
        Self {
            relative: 1e-6,
            absolute: 0.0,
            max_iterations: 5000,
        }
    }
}

impl Tolerance {
    /// The residual accepted for a right-hand side of max norm `rhs_norm`.
    pub fn target(&self, rhs_norm: f64) -> f64 {
        (self.relative * rhs_norm).max(self.absolute)
    }
}

/// Why a solve stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// The residual reached the tolerance.
    Converged,
    /// A direct solver factorised and substituted.
    Direct,
    /// The right-hand side was zero, so is the solution.
    ZeroRightHandSide,
}

/// What a solve did.
#[derive(Clone, Debug, PartialEq)]
pub struct SolveReport {
    /// The solver's name.
    pub solver: &'static str,
    /// Iterations run (0 for a direct solve).
    pub iterations: usize,
    /// Max-norm residual `|b - A p|_inf` of the returned solution.
    pub residual: f64,
    /// `residual / |b|_inf`.
    pub relative_residual: f64,
    /// Why it stopped.
    pub stop: StopReason,
    /// The largest mean removed from the right-hand side of a floating component
    /// to make it compatible (zero for a compatible input or an open domain).
    pub incompatibility: f64,
}

/// A solver of `A p = b` for a [`PoissonSystem`].
///
/// Implementors provide [`PoissonSolver::solve_compatible`]; callers use
/// [`PoissonSolver::solve`], which refuses non-finite input, makes the right-hand
/// side compatible on floating components, fixes the constant of their solutions
/// (zero mean), and measures the true residual of what is returned.
pub trait PoissonSolver<const D: usize>: Send + Sync + Debug {
    /// A short name for reports.
    fn name(&self) -> &'static str;

    /// Solves `A p = b` for a right-hand side that is already compatible; `p` holds
    /// the initial guess on entry. Returns the iterations run and why it stopped.
    fn solve_compatible(
        &mut self,
        system: &PoissonSystem<D>,
        rhs: &[f64],
        solution: &mut [f64],
        tolerance: &Tolerance,
    ) -> Result<(usize, StopReason), PressureError>;

    /// Solves `A p = b`; `solution` holds the initial guess on entry and the
    /// solution on return. `rhs` is modified only on floating components, by
    /// removing its mean there (reported as `incompatibility`).
    fn solve(
        &mut self,
        system: &PoissonSystem<D>,
        rhs: &mut [f64],
        solution: &mut [f64],
        tolerance: &Tolerance,
    ) -> Result<SolveReport, PressureError> {
        let n = system.cell_count();
        for (what, v) in [
            ("the right-hand side", &*rhs),
            ("the initial guess", &*solution),
        ] {
            if v.len() != n {
                return Err(PressureError::Shape {
                    what,
                    expected: n,
                    actual: v.len(),
                });
            }
            if let Some(index) = v.iter().position(|x| !x.is_finite()) {
                return Err(PressureError::NonFinite { what, index });
            }
        }
        for (c, (b, p)) in rhs.iter_mut().zip(solution.iter_mut()).enumerate() {
            if !system.is_unknown(c) {
                *b = 0.0;
                *p = 0.0;
            }
        }
        let incompatibility = system.remove_null_space(rhs);
        let rhs_norm = max_abs(rhs);
        if rhs_norm == 0.0 {
            solution.fill(0.0);
            return Ok(SolveReport {
                solver: self.name(),
                iterations: 0,
                residual: 0.0,
                relative_residual: 0.0,
                stop: StopReason::ZeroRightHandSide,
                incompatibility,
            });
        }
        let (iterations, stop) = self.solve_compatible(system, rhs, solution, tolerance)?;
        system.remove_null_space(solution);
        let mut r = vec![0.0; n];
        let residual = system.residual(solution, rhs, &mut r);
        Ok(SolveReport {
            solver: self.name(),
            iterations,
            residual,
            relative_residual: residual / rhs_norm,
            stop,
            incompatibility,
        })
    }
}

/// The solvers by name, for configuration.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SolverKind {
    /// faer's sparse Cholesky: exact, memory grows quickly with resolution.
    Cholesky,
    /// Conjugate gradients with MIC(0) preconditioning.
    Pcg,
    /// Conjugate gradients with a multigrid V-cycle as preconditioner.
    #[default]
    Mgpcg,
}

impl SolverKind {
    /// Parses `"mgpcg"`, `"pcg"` (MIC(0)) or `"cholesky"`.
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "cholesky" => Some(Self::Cholesky),
            "pcg" | "mic-pcg" => Some(Self::Pcg),
            "mgpcg" | "multigrid" => Some(Self::Mgpcg),
            _ => None,
        }
    }

    /// The names [`SolverKind::parse`] accepts.
    pub const NAMES: &'static [&'static str] = &["mgpcg", "pcg", "cholesky"];

    /// A fresh solver of this kind.
    pub fn build<const D: usize>(self) -> Box<dyn PoissonSolver<D>> {
        match self {
            Self::Cholesky => Box::new(CholeskySolver::default()),
            Self::Pcg => Box::new(PcgSolver::<D>::default()),
            Self::Mgpcg => Box::new(MgpcgSolver::<D>::default()),
        }
    }
}
