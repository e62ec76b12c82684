//! Errors of scene construction and stepping.

use meltburn_fluid::FluidError;
use thiserror::Error;

/// What is wrong with a scene, or why a step failed.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SceneError {
    /// The scene description is invalid; `at` says where (`obstacles[1].radius`).
    #[error("{at}: {message}")]
    Invalid {
        /// Where in the scene.
        at: String,
        /// What is wrong and what to do.
        message: String,
    },
    /// The scene JSON could not be read.
    #[error("the scene description is not valid: {0}")]
    Format(String),
    /// A solver failed while stepping.
    #[error(transparent)]
    Solver(#[from] FluidError),
    /// A solid's solver failed while stepping.
    #[error("{0}")]
    SolidSolver(String),
    /// Reaching the time asked for would take more steps than allowed.
    #[error("{0}")]
    Stalled(String),
}

impl SceneError {
    /// An invalid value at `at`.
    pub fn invalid(at: impl Into<String>, message: impl Into<String>) -> Self {
        Self::Invalid {
            at: at.into(),
            message: message.into(),
        }
    }

    /// Whether the error comes from a solver (not from the scene's values).
    pub fn is_solver_failure(&self) -> bool {
        matches!(
            self,
            Self::Solver(FluidError::Pressure(_) | FluidError::Unstable(_))
                | Self::SolidSolver(_)
                | Self::Stalled(_)
        )
    }
}
