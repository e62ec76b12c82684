//! The solids of a world, for Python: per-solid meshes out, their evolving
//! state in and out of checkpoints.

use crate::world::{points_from_numpy, points_to_numpy};
use meltburn_sim::{RigidState, SheetState, Solid, Solids, SolidsState};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyValueError;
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
    Ok(out)
}

/// Every solid, as dicts.
pub(crate) fn solids_list<'py>(
    py: Python<'py>,
    solids: &Solids,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    solids.solids().iter().map(|s| solid_dict(py, s)).collect()
}

/// Adds the solids' state to a world's state dict: `solid_positions_K` and
/// `solid_velocities_K` per deformable body or sheet, `rigid_K` (13 numbers:
/// position, orientation `w x y z`, velocity, angular velocity) per rigid body.
pub(crate) fn state_items(
    py: Python<'_>,
    out: &Bound<'_, PyDict>,
    state: &SolidsState,
) -> PyResult<()> {
    out.set_item("solid_bodies", state.bodies.len())?;
    out.set_item("rigid_bodies", state.rigids.len())?;
    for (k, b) in state.bodies.iter().enumerate() {
        out.set_item(
            format!("solid_positions_{k}"),
            points_to_numpy(py, &b.positions)?,
        )?;
        out.set_item(
            format!("solid_velocities_{k}"),
            points_to_numpy(py, &b.velocities)?,
        )?;
    }
    for (k, r) in state.rigids.iter().enumerate() {
        let values: Vec<f64> = r
            .position
            .iter()
            .chain(&r.orientation)
            .chain(&r.velocity)
            .chain(&r.angular_velocity)
            .copied()
            .collect();
        out.set_item(format!("rigid_{k}"), PyArray1::from_vec(py, values))?;
    }
    Ok(())
}

fn item<'py>(state: &Bound<'py, PyDict>, key: &str) -> PyResult<Bound<'py, PyAny>> {
    state.get_item(key)?.ok_or_else(|| {
        PyValueError::new_err(format!(
            "the state has no entry {key:?}: it was not saved from a scene with these solids"
        ))
    })
}

/// The solids' state from a world's state dict.
pub(crate) fn state_from(state: &Bound<'_, PyDict>) -> PyResult<SolidsState> {
    let bodies: usize = item(state, "solid_bodies")?.extract()?;
    let rigids: usize = item(state, "rigid_bodies")?.extract()?;
    let mut out = SolidsState::default();
    for k in 0..bodies {
        let positions = format!("solid_positions_{k}");
        let velocities = format!("solid_velocities_{k}");
        out.bodies.push(SheetState {
            positions: points_from_numpy(&item(state, &positions)?, &positions)?,
            velocities: points_from_numpy(&item(state, &velocities)?, &velocities)?,
        });
    }
    for k in 0..rigids {
        let key = format!("rigid_{k}");
        let values: Vec<f64> = item(state, &key)?.extract()?;
        let v: [f64; 13] = values.try_into().map_err(|v: Vec<f64>| {
            PyValueError::new_err(format!("{key} must hold 13 numbers, got {}", v.len()))
        })?;
        out.rigids.push(RigidState {
            position: [v[0], v[1], v[2]],
            orientation: [v[3], v[4], v[5], v[6]],
            velocity: [v[7], v[8], v[9]],
            angular_velocity: [v[10], v[11], v[12]],
        });
    }
    Ok(out)
}
