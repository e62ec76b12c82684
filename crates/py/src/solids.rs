//! The solids of a world, for Python: per-solid meshes out (their evolving
//! state goes with the world's, `crate::state`).

use crate::world::points_to_numpy;
use meltburn_sim::{Solid, Solids};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// `(n, width)` int64 array of index rows.
fn rows<'py, const W: usize>(py: Python<'py>, rows: &[[u32; W]]) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<i64> = rows.iter().flatten().map(|&v| i64::from(v)).collect();
    Ok(PyArray1::from_vec(py, flat)
        .reshape([rows.len(), W])?
        .into_any())
}

/// One solid as a dict of its name, kind and numpy arrays.
fn solid_dict<'py>(py: Python<'py>, solid: &Solid) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("name", &solid.name)?;
    out.set_item("kind", solid.kind.name())?;
    out.set_item("vertices", points_to_numpy(py, &solid.vertices)?)?;
    out.set_item("velocities", points_to_numpy(py, &solid.velocities)?)?;
    out.set_item("elements", rows(py, &solid.elements)?)?;
    out.set_item(
        "surface_vertices",
        points_to_numpy(py, &solid.surface_vertices)?,
    )?;
    out.set_item("surface_triangles", rows(py, &solid.surface_triangles)?)?;
    out.set_item("volume", solid.volume())?;
    out.set_item("mass", solid.mass)?;
    out.set_item("momentum", solid.momentum.to_vec())?;
    out.set_item("kinetic_energy", solid.kinetic_energy)?;
    if !solid.burning.is_empty() {
        out.set_item("burning", points_to_numpy(py, &solid.burning)?)?;
        out.set_item("burn_time", solid.burn_time)?;
    }
    Ok(out)
}

/// Every solid, as dicts.
pub(crate) fn solids_list<'py>(
    py: Python<'py>,
    solids: &Solids,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    solids.solids().iter().map(|s| solid_dict(py, s)).collect()
}
