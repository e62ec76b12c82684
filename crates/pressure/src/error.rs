//! Errors of the pressure solve.

use thiserror::Error;

/// Why a pressure solve failed.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PressureError {
    /// The right-hand side or a coefficient is NaN or infinite.
    #[error(
        "the pressure solve was given {what} that is not finite (at entry {index}); the velocity field has probably blown up: reduce the time step"
    )]
    NonFinite {
        /// What held the bad value.
        what: &'static str,
        /// Linear index of the first bad entry.
        index: usize,
    },
    /// A physical parameter is out of range.
    #[error("{what} = {value} is invalid: it {requirement}")]
    Invalid {
        /// Which parameter.
        what: &'static str,
        /// The value given.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// A coefficient is negative.
    #[error(
        "face coefficient {value} at entry {index} of axis {axis} is negative; densities must be positive"
    )]
    NegativeCoefficient {
        /// Axis of the face.
        axis: usize,
        /// Linear face index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// Arrays of the wrong size were passed.
    #[error("{what} has {actual} entries, expected {expected}")]
    Shape {
        /// Which array.
        what: &'static str,
        /// Entries expected.
        expected: usize,
        /// Entries given.
        actual: usize,
    },
    /// An iterative solver reached its iteration cap.
    #[error(
        "the {solver} pressure solve did not converge: after {iterations} iterations the residual \
         is {residual:.3e} (relative {relative:.3e}), the target was {target:.3e}"
    )]
    NotConverged {
        /// Which solver.
        solver: &'static str,
        /// Iterations run.
        iterations: usize,
        /// Max-norm residual reached.
        residual: f64,
        /// Residual relative to the right-hand side.
        relative: f64,
        /// The residual that would have been accepted.
        target: f64,
    },
    /// The direct factorisation failed.
    #[error("the sparse Cholesky factorisation failed: {0}")]
    Factorization(String),
}
