//! The core's checks of the scene's parameters and options, for the Python
//! classes and calls that set them.

use meltburn_sim::SceneError;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Checks the parameters of `part` (one of `meltburn_sim::PARTS`) given as
/// the JSON of the scene description; raises ValueError naming the first
/// that is out of range, prefixed by `owner` (the Python class's name, or
/// none for a source, whose parameters' names say what they are of).
#[pyfunction]
pub fn check_parameters(owner: &str, part: &str, json: &str) -> PyResult<()> {
    meltburn_sim::check_parameters(part, json).map_err(|error| match error {
        SceneError::Invalid { at, message } if owner.is_empty() => {
            PyValueError::new_err(format!("{at} {message}"))
        }
        SceneError::Invalid { at, message } => {
            PyValueError::new_err(format!("{owner} {at} {message}"))
        }
        other => PyValueError::new_err(format!("{owner}: {other}")),
    })
}
