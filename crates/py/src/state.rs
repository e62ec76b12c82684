//! A world's state as a Python dict of numpy arrays and numbers, and back:
//! the state's parts and their keys are the core's
//! ([`meltburn_sim::StateVisitor`]); this converts each kind of part.

use crate::conv::{from_numpy, to_numpy};
use crate::world::{flat, points_from_numpy, points_to_numpy};
use meltburn_levelset::Array;
use meltburn_sim::StateVisitor;
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Writes every part it visits into `dict` (taking the arrays, not copying
/// them); `grid_only` skips all but the fields on the grid.
pub(crate) struct DictWriter<'py, const D: usize> {
    pub py: Python<'py>,
    pub dict: Bound<'py, PyDict>,
    pub cells: [usize; D],
    pub grid_only: bool,
}

fn take<T: Copy, const D: usize>(field: &mut Array<T, D>, fill: T) -> Vec<T> {
    std::mem::replace(field, Array::new([0; D], fill)).into_vec()
}

impl<const D: usize> StateVisitor<D> for DictWriter<'_, D> {
    type Error = PyErr;

    fn label(&mut self, key: &str, value: &'static str) -> PyResult<()> {
        if self.grid_only {
            return Ok(());
        }
        self.dict.set_item(key, value)
    }

    fn count(&mut self, key: &str, value: &mut u64) -> PyResult<()> {
        if self.grid_only {
            return Ok(());
        }
        self.dict.set_item(key, *value)
    }

    fn number(&mut self, key: &str, value: &mut f64) -> PyResult<()> {
        if self.grid_only {
            return Ok(());
        }
        self.dict.set_item(key, *value)
    }

    fn cells(&mut self, key: &str, field: &mut Array<f32, D>) -> PyResult<()> {
        let shape = field.shape();
        self.dict
            .set_item(key, to_numpy(self.py, take(field, 0.0), shape)?)
    }

    fn cell_values(&mut self, key: &str, values: &mut Vec<f64>) -> PyResult<()> {
        self.dict
            .set_item(key, to_numpy(self.py, std::mem::take(values), self.cells)?)
    }

    fn faces(&mut self, key: &str, faces: &mut Array<f32, D>) -> PyResult<()> {
        let shape = faces.shape();
        self.dict
            .set_item(key, to_numpy(self.py, take(faces, 0.0), shape)?)
    }

    fn points(&mut self, key: &str, points: &mut Vec<[f64; D]>) -> PyResult<()> {
        if self.grid_only {
            return Ok(());
        }
        self.dict.set_item(key, points_to_numpy(self.py, points)?)
    }

    fn points3(&mut self, key: &str, points: &mut Vec<[f64; 3]>) -> PyResult<()> {
        if self.grid_only {
            return Ok(());
        }
        self.dict.set_item(key, points_to_numpy(self.py, points)?)
    }

    fn floats(&mut self, key: &str, values: &mut Vec<f32>) -> PyResult<()> {
        if self.grid_only {
            return Ok(());
        }
        self.dict
            .set_item(key, PyArray1::from_vec(self.py, std::mem::take(values)))
    }

    fn signs(&mut self, key: &str, values: &mut Vec<i8>) -> PyResult<()> {
        if self.grid_only {
            return Ok(());
        }
        self.dict
            .set_item(key, PyArray1::from_vec(self.py, std::mem::take(values)))
    }

    fn reals(&mut self, key: &str, values: &mut Vec<f64>) -> PyResult<()> {
        if self.grid_only {
            return Ok(());
        }
        self.dict
            .set_item(key, PyArray1::from_vec(self.py, std::mem::take(values)))
    }

    fn numbers(&mut self, key: &str, values: &mut [f64]) -> PyResult<()> {
        if self.grid_only {
            return Ok(());
        }
        self.dict
            .set_item(key, PyArray1::from_vec(self.py, values.to_vec()))
    }

    fn bytes(&mut self, key: &str, values: &mut Vec<u8>) -> PyResult<()> {
        if self.grid_only {
            return Ok(());
        }
        self.dict
            .set_item(key, PyArray1::from_vec(self.py, std::mem::take(values)))
    }
}

/// Replaces every part it visits with the entry of `dict` under its key,
/// which must have the part's shape.
pub(crate) struct DictReader<'a, 'py, const D: usize> {
    pub dict: &'a Bound<'py, PyDict>,
    pub cells: [usize; D],
}

impl<'py, const D: usize> DictReader<'_, 'py, D> {
    fn item(&self, key: &str) -> PyResult<Bound<'py, PyAny>> {
        self.dict.get_item(key)?.ok_or_else(|| {
            PyValueError::new_err(format!(
                "the state has no entry {key:?}: it was not saved from a scene like this one"
            ))
        })
    }
}

/// The error for an entry `key` that is not `what` it must be.
fn not_a(key: &str, what: &str) -> PyErr {
    PyValueError::new_err(format!("the state's {key:?} must be {what}"))
}

impl<const D: usize> StateVisitor<D> for DictReader<'_, '_, D> {
    type Error = PyErr;

    fn label(&mut self, key: &str, value: &'static str) -> PyResult<()> {
        // States written before the label was checked may lack it.
        let Some(stored) = self.dict.get_item(key)? else {
            return Ok(());
        };
        let stored: String = stored.extract().map_err(|_| not_a(key, "a string"))?;
        if stored == value {
            Ok(())
        } else {
            Err(PyValueError::new_err(format!(
                "the state is of a {key} {stored:?}, this scene's is {value:?}"
            )))
        }
    }

    fn count(&mut self, key: &str, value: &mut u64) -> PyResult<()> {
        *value = self
            .item(key)?
            .extract()
            .map_err(|_| not_a(key, "a whole number from 0 up"))?;
        Ok(())
    }

    fn number(&mut self, key: &str, value: &mut f64) -> PyResult<()> {
        *value = self
            .item(key)?
            .extract()
            .map_err(|_| not_a(key, "a number"))?;
        Ok(())
    }

    fn cells(&mut self, key: &str, field: &mut Array<f32, D>) -> PyResult<()> {
        *field = from_numpy(&self.item(key)?, key, field.shape())?;
        Ok(())
    }

    fn cell_values(&mut self, key: &str, values: &mut Vec<f64>) -> PyResult<()> {
        *values = from_numpy::<f64, D>(&self.item(key)?, key, self.cells)?.into_vec();
        Ok(())
    }

    fn faces(&mut self, key: &str, faces: &mut Array<f32, D>) -> PyResult<()> {
        *faces = from_numpy(&self.item(key)?, key, faces.shape())?;
        Ok(())
    }

    fn points(&mut self, key: &str, points: &mut Vec<[f64; D]>) -> PyResult<()> {
        *points = points_from_numpy(&self.item(key)?, key)?;
        Ok(())
    }

    fn points3(&mut self, key: &str, points: &mut Vec<[f64; 3]>) -> PyResult<()> {
        *points = points_from_numpy(&self.item(key)?, key)?;
        Ok(())
    }

    fn floats(&mut self, key: &str, values: &mut Vec<f32>) -> PyResult<()> {
        *values = flat(&self.item(key)?, key)?;
        Ok(())
    }

    fn signs(&mut self, key: &str, values: &mut Vec<i8>) -> PyResult<()> {
        *values = flat(&self.item(key)?, key)?;
        Ok(())
    }

    fn reals(&mut self, key: &str, values: &mut Vec<f64>) -> PyResult<()> {
        *values = flat(&self.item(key)?, key)?;
        Ok(())
    }

    fn numbers(&mut self, key: &str, values: &mut [f64]) -> PyResult<()> {
        let stored: Vec<f64> = self
            .item(key)?
            .extract()
            .map_err(|_| not_a(key, "a list of numbers"))?;
        if stored.len() != values.len() {
            return Err(PyValueError::new_err(format!(
                "{key} must hold {} numbers, got {}",
                values.len(),
                stored.len()
            )));
        }
        values.copy_from_slice(&stored);
        Ok(())
    }

    fn bytes(&mut self, key: &str, values: &mut Vec<u8>) -> PyResult<()> {
        *values = flat(&self.item(key)?, key)?;
        Ok(())
    }
}
