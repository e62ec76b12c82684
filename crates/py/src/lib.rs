//! Python bindings of meltburn: conversion and delegation only, no physics.
//!
//! The extension module is `meltburn._core`; the Python package `meltburn`
//! builds scenes, runs them and writes their output on top of it.

mod conv;
mod errors;
mod levelset;
mod material;
mod parameters;
mod pressure;
mod render;
mod solids;
mod state;
mod world;

use pyo3::prelude::*;

/// The compiled core of meltburn.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("SceneError", m.py().get_type::<errors::SceneError>())?;
    m.add("SolverError", m.py().get_type::<errors::SolverError>())?;
    m.add_function(wrap_pyfunction!(parameters::check_parameters, m)?)?;
    m.add_class::<world::World>()?;
    m.add_class::<world::StepReport>()?;
    m.add_function(wrap_pyfunction!(render::render_volume, m)?)?;
    m.add_function(wrap_pyfunction!(pressure::project, m)?)?;
    m.add_class::<material::MaterialMesh>()?;
    m.add_function(wrap_pyfunction!(material::lattice, m)?)?;
    m.add_function(wrap_pyfunction!(levelset::levelset_advect, m)?)?;
    m.add_function(wrap_pyfunction!(levelset::levelset_reinitialize, m)?)?;
    m.add_function(wrap_pyfunction!(levelset::levelset_extrapolate, m)?)?;
    m.add_function(wrap_pyfunction!(levelset::levelset_inside_measure, m)?)?;
    m.add_class::<levelset::PyParticleLevelSet>()?;
    Ok(())
}
