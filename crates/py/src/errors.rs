//! Core errors as Python exceptions.

use meltburn_fluid::FluidError;
use meltburn_sim::SceneError as CoreSceneError;
use pyo3::PyErr;
use pyo3::exceptions::{PyRuntimeError, PyValueError};

pyo3::create_exception!(
    meltburn,
    SceneError,
    PyValueError,
    "The scene is invalid: the message names the offending value and what to do."
);
pyo3::create_exception!(
    meltburn,
    SolverError,
    PyRuntimeError,
    "A solver failed: it did not converge, or the simulation became unstable."
);

/// The Python exception for a core error.
pub fn to_py(error: CoreSceneError) -> PyErr {
    match &error {
        CoreSceneError::Invalid { .. } | CoreSceneError::Format(_) => {
            SceneError::new_err(error.to_string())
        }
        CoreSceneError::Solver(fluid) => match fluid {
            FluidError::Parameter { .. }
            | FluidError::Relation { .. }
            | FluidError::Choice { .. }
            | FluidError::EmptySource { .. }
            | FluidError::Memory(_) => SceneError::new_err(error.to_string()),
            FluidError::Shape { .. } | FluidError::NonFinite(_) => {
                PyValueError::new_err(error.to_string())
            }
            FluidError::Unstable(_) | FluidError::Pressure(_) => {
                SolverError::new_err(error.to_string())
            }
        },
        CoreSceneError::SolidSolver(_) | CoreSceneError::Stalled(_) => {
            SolverError::new_err(error.to_string())
        }
    }
}
