//! numpy arrays to and from the core's arrays.

use meltburn_levelset::Array;
use numpy::{
    Element, PyArray1, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A C-ordered numpy array of `shape` that takes ownership of `data` (no copy).
pub fn to_numpy<'py, T: Element, const D: usize>(
    py: Python<'py>,
    data: Vec<T>,
    shape: [usize; D],
) -> PyResult<Bound<'py, PyArrayDyn<T>>> {
    PyArray1::from_vec(py, data).reshape(shape.to_vec())
}

/// The core array of a numpy array, which must have `shape` (`name` for messages).
pub fn from_numpy<T: Element + Copy, const D: usize>(
    array: &Bound<'_, PyAny>,
    name: &str,
    shape: [usize; D],
) -> PyResult<Array<T, D>> {
    let array: PyReadonlyArrayDyn<'_, T> = array.extract().map_err(|_| {
        PyValueError::new_err(format!(
            "{name} must be a numpy array of {}",
            std::any::type_name::<T>()
        ))
    })?;
    if array.shape() != shape {
        return Err(PyValueError::new_err(format!(
            "{name} has shape {:?}, expected {shape:?}",
            array.shape()
        )));
    }
    let data: Vec<T> = match array.as_slice() {
        Ok(contiguous) => contiguous.to_vec(),
        Err(_) => array.as_array().iter().copied().collect(),
    };
    Array::from_vec(shape, data).map_err(|e| PyValueError::new_err(format!("{name}: {e}")))
}
