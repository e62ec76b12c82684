//! Level sets on numpy arrays, for Python: transport, reinitialisation,
//! extrapolation, and the liquid's particle level set with a prescribed
//! velocity.

use crate::conv::{from_numpy, to_numpy};
use meltburn_fluid::{LiquidSurface, SurfaceParameters};
use meltburn_levelset::particle_level_set::{LevelSetScheme, ParticleLevelSet, ParticleParameters};
use meltburn_levelset::{Array, Grid, MacVelocity, extrapolate, measure, reinit};
use numpy::PyArrayDyn;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn scheme(name: &str) -> PyResult<LevelSetScheme> {
    LevelSetScheme::parse(name).ok_or_else(|| {
        PyValueError::new_err(format!(
            "scheme must be one of {:?}, got {name:?}",
            LevelSetScheme::NAMES
        ))
    })
}

fn positive(name: &str, value: f64) -> PyResult<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(PyValueError::new_err(format!(
            "{name} must be a positive number, got {value}"
        )))
    }
}

/// The grid of cells `cells` of spacing `dx` whose lower corner is `lower`.
fn grid<const D: usize>(lower: Option<&[f64]>, dx: f64, cells: [usize; D]) -> PyResult<Grid<D>> {
    let lower: [f64; D] = match lower {
        None => [0.0; D],
        Some(l) => l.try_into().map_err(|_| {
            PyValueError::new_err(format!("lower needs {D} coordinates, got {}", l.len()))
        })?,
    };
    if lower.iter().any(|v| !v.is_finite()) {
        return Err(PyValueError::new_err("lower must be finite"));
    }
    Grid::with_spacing(lower, positive("dx", dx)?, cells)
        .map_err(|e| PyValueError::new_err(e.to_string()))
}

fn cells_of(array: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<usize>> {
    let array: numpy::PyReadonlyArrayDyn<'_, f32> = array
        .extract()
        .map_err(|_| PyValueError::new_err(format!("{name} must be a float32 numpy array")))?;
    Ok(array.as_array().shape().to_vec())
}

fn field<const D: usize>(
    array: &Bound<'_, PyAny>,
    name: &str,
    grid: &Grid<D>,
) -> PyResult<Array<f32, D>> {
    let values = from_numpy::<f32, D>(array, name, grid.cells())?;
    if values.as_slice().iter().any(|v| !v.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{name} holds values that are not finite numbers"
        )));
    }
    Ok(values)
}

fn velocity<const D: usize>(
    faces: &[Bound<'_, PyAny>],
    grid: &Grid<D>,
) -> PyResult<MacVelocity<D>> {
    if faces.len() != D {
        return Err(PyValueError::new_err(format!(
            "velocity needs {D} face arrays, got {}",
            faces.len()
        )));
    }
    let components: Vec<Array<f32, D>> = faces
        .iter()
        .enumerate()
        .map(|(a, v)| from_numpy::<f32, D>(v, &format!("velocity[{a}]"), grid.face_shape(a)))
        .collect::<PyResult<_>>()?;
    let components: [Array<f32, D>; D] = components
        .try_into()
        .map_err(|_| PyValueError::new_err(format!("velocity needs {D} face arrays")))?;
    let u = MacVelocity::from_components(grid, components)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    if !u.all_finite() {
        return Err(PyValueError::new_err(
            "velocity holds values that are not finite numbers",
        ));
    }
    Ok(u)
}

fn dimension(shape: &[usize], name: &str) -> PyResult<usize> {
    match shape.len() {
        2 | 3 if shape.iter().all(|&n| n >= 2) => Ok(shape.len()),
        _ => Err(PyValueError::new_err(format!(
            "{name} must be a 2D or 3D array with at least 2 cells along each axis, got shape {shape:?}"
        ))),
    }
}

/// The most cells a prescribed velocity may carry the level set in one
/// call: beyond it the transport's substeps, not the call, set its cost.
const MAX_CELLS_PER_CALL: f64 = 1000.0;

/// Refuses a step `dt` over which the fastest face of `u` crosses more than
/// [`MAX_CELLS_PER_CALL`] cells.
fn courant<const D: usize>(u: &MacVelocity<D>, dt: f64, grid: &Grid<D>) -> PyResult<()> {
    let cells = u.max_speed() * dt / grid.dx();
    if cells > MAX_CELLS_PER_CALL {
        return Err(PyValueError::new_err(format!(
            "dt = {dt} s carries the level set {cells:.3e} cells at the fastest face, more \
             than {MAX_CELLS_PER_CALL}: take shorter steps"
        )));
    }
    Ok(())
}

/// Transports level set `phi` (cells of spacing `dx`) by the MAC face
/// `velocity` over `dt` with `scheme`; returns the new level set.
#[pyfunction]
#[pyo3(signature = (phi, velocity, dt, dx, scheme = "weno5", lower = None))]
pub fn levelset_advect<'py>(
    py: Python<'py>,
    phi: Bound<'py, PyAny>,
    velocity: Vec<Bound<'py, PyAny>>,
    dt: f64,
    dx: f64,
    scheme: &str,
    lower: Option<Vec<f64>>,
) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
    let kind = self::scheme(scheme)?;
    let dt = positive("dt", dt)?;
    let shape = cells_of(&phi, "phi")?;
    macro_rules! go {
        ($d:literal) => {{
            let cells: [usize; $d] = std::array::from_fn(|a| shape[a]);
            let grid = grid::<$d>(lower.as_deref(), dx, cells)?;
            let values = field(&phi, "phi", &grid)?;
            let u = self::velocity(&velocity, &grid)?;
            courant(&u, dt, &grid)?;
            let moved = py.detach(|| {
                let mut carrier = ParticleLevelSet::new_without_particles(&grid, values);
                carrier.advect(&u, dt, kind);
                carrier.phi().clone()
            });
            to_numpy(py, moved.into_vec(), cells)
        }};
    }
    match dimension(&shape, "phi")? {
        2 => go!(2),
        _ => go!(3),
    }
}

/// Makes `phi` a signed distance within `band` of its zero set (fast
/// marching), keeping the values next to the interface where `|grad phi|` is
/// within `keep` of one; returns it.
#[pyfunction]
#[pyo3(signature = (phi, dx, band = None, keep = reinit::KEEP_TOLERANCE))]
pub fn levelset_reinitialize<'py>(
    py: Python<'py>,
    phi: Bound<'py, PyAny>,
    dx: f64,
    band: Option<f64>,
    keep: f64,
) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
    let shape = cells_of(&phi, "phi")?;
    positive("dx", dx)?;
    let band = band.unwrap_or(5.0 * dx);
    positive("band", band)?;
    if !(keep.is_finite() && keep >= 0.0) {
        return Err(PyValueError::new_err(format!(
            "keep must be a non-negative number, got {keep}"
        )));
    }
    macro_rules! go {
        ($d:literal) => {{
            let cells: [usize; $d] = std::array::from_fn(|a| shape[a]);
            let grid = grid::<$d>(None, dx, cells)?;
            let mut values = field(&phi, "phi", &grid)?;
            py.detach(|| reinit::reinitialize_keeping(&mut values, &grid, band, keep));
            to_numpy(py, values.into_vec(), cells)
        }};
    }
    match dimension(&shape, "phi")? {
        2 => go!(2),
        _ => go!(3),
    }
}

/// Extrapolated values and where they are now known.
type Extrapolated<'py> = (Bound<'py, PyArrayDyn<f32>>, Bound<'py, PyArrayDyn<bool>>);

/// Extends `values` from the cells where `known` holds over `layers` rings
/// of neighbours; returns the extended values and the new `known`.
#[pyfunction]
pub fn levelset_extrapolate<'py>(
    py: Python<'py>,
    values: Bound<'py, PyAny>,
    known: Bound<'py, PyAny>,
    layers: usize,
) -> PyResult<Extrapolated<'py>> {
    let shape = cells_of(&values, "values")?;
    macro_rules! go {
        ($d:literal) => {{
            let cells: [usize; $d] = std::array::from_fn(|a| shape[a]);
            let grid = grid::<$d>(None, 1.0, cells)?;
            let mut values = field(&values, "values", &grid)?;
            let mut known = from_numpy::<bool, $d>(&known, "known", cells)?.into_vec();
            py.detach(|| extrapolate::extrapolate(&mut values, &mut known, layers));
            Ok((
                to_numpy(py, values.into_vec(), cells)?,
                to_numpy(py, known, cells)?,
            ))
        }};
    }
    match dimension(&shape, "values")? {
        2 => go!(2),
        _ => go!(3),
    }
}

/// A surface with the signed distance to the obstacles its droplets meet:
/// none here, so everywhere far (made once, not every step).
enum Surface {
    Two(Box<LiquidSurface<2>>, Array<f32, 2>),
    Three(Box<LiquidSurface<3>>, Array<f32, 3>),
}

/// The liquid's particle level set (Enright, Fedkiw, Ferziger and Mitchell
/// 2002, with the removed particles of Enright, Marschner and Fedkiw 2002):
/// the same code a liquid runs each step, driven by a prescribed velocity.
#[pyclass(module = "meltburn._core", name = "ParticleLevelSet")]
pub struct PyParticleLevelSet {
    surface: Surface,
}

macro_rules! each {
    ($self:expr, $s:ident => $body:expr) => {
        match &$self.surface {
            Surface::Two($s, _) => $body,
            Surface::Three($s, _) => $body,
        }
    };
}

#[pymethods]
impl PyParticleLevelSet {
    #[new]
    #[pyo3(signature = (phi, dx, lower = None, scheme = "weno5", reinitialize_every = 5, particles_per_cell = None, band = 3.0, seed = 1))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        phi: Bound<'_, PyAny>,
        dx: f64,
        lower: Option<Vec<f64>>,
        scheme: &str,
        reinitialize_every: u64,
        particles_per_cell: Option<usize>,
        band: f64,
        seed: u64,
    ) -> PyResult<Self> {
        let level_set = self::scheme(scheme)?;
        if reinitialize_every == 0 {
            return Err(PyValueError::new_err(
                "reinitialize_every must be at least 1",
            ));
        }
        if !(band.is_finite() && band >= 1.0) {
            return Err(PyValueError::new_err(format!(
                "band must be at least one cell, got {band}"
            )));
        }
        let shape = cells_of(&phi, "phi")?;
        macro_rules! go {
            ($d:literal, $variant:ident) => {{
                let cells: [usize; $d] = std::array::from_fn(|a| shape[a]);
                let grid = grid::<$d>(lower.as_deref(), dx, cells)?;
                let values = field(&phi, "phi", &grid)?;
                let mut particles = ParticleParameters::enright::<$d>();
                particles.band = band;
                particles.seed = seed;
                if let Some(n) = particles_per_cell {
                    particles.per_cell = n;
                }
                let parameters = SurfaceParameters {
                    level_set,
                    particles,
                    reinitialize_every,
                };
                let surface = py
                    .detach(|| LiquidSurface::new(&grid, values, parameters))
                    .map_err(|e| PyValueError::new_err(e.to_string()))?;
                Surface::$variant(Box::new(surface), Array::new(grid.cells(), f32::MAX))
            }};
        }
        let surface = match dimension(&shape, "phi")? {
            2 => go!(2, Two),
            _ => go!(3, Three),
        };
        Ok(Self { surface })
    }

    /// One step of the liquid's surface under the prescribed face `velocity`:
    /// transport, then the particles' correction, the periodic
    /// reinitialisation and reseeding (far-escaped inside particles become
    /// droplets), and the droplets' flight without gravity.
    fn step(&mut self, py: Python<'_>, velocity: Vec<Bound<'_, PyAny>>, dt: f64) -> PyResult<()> {
        let dt = positive("dt", dt)?;
        macro_rules! go {
            ($s:ident, $far:ident) => {{
                let u = self::velocity(&velocity, $s.grid())?;
                courant(&u, dt, $s.grid())?;
                py.detach(|| {
                    $s.advect(&u, dt, None);
                    $s.correct_and_reseed(&u, dt, std::array::from_fn(|_| 0.0), $far, None);
                });
                Ok(())
            }};
        }
        match &mut self.surface {
            Surface::Two(s, far) => go!(s, far),
            Surface::Three(s, far) => go!(s, far),
        }
    }

    /// The level set, negative inside (a copy).
    #[getter]
    fn phi<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        each!(self, s => to_numpy(py, s.phi().as_slice().to_vec(), s.grid().cells()))
    }

    /// The volume (area in 2D) inside the level set plus the droplets'.
    fn volume(&self) -> f64 {
        each!(self, s => s.volume())
    }

    /// The volume (area in 2D) inside the level set alone.
    fn inside_volume(&self) -> f64 {
        each!(self, s => s.inside_measure())
    }

    /// The marker particles: `position` (n, D), `radius` (n,), `sign` (n,).
    fn particles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let out = PyDict::new(py);
        each!(self, s => {
            let p = s.particles();
            let n = p.len();
            let positions: Vec<f64> = p.position.iter().flatten().copied().collect();
            let d = positions.len().checked_div(n).unwrap_or(0);
            out.set_item("position", to_numpy(py, positions, [n, d])?)?;
            out.set_item("radius", to_numpy(py, p.radius.clone(), [n])?)?;
            out.set_item("sign", to_numpy(py, p.sign.clone(), [n])?)?;
        });
        Ok(out)
    }

    /// The droplets: `position` (n, D), `velocity` (n, D), `radius` (n,).
    fn droplets<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let out = PyDict::new(py);
        each!(self, s => {
            let d = s.droplets();
            let n = d.len();
            let dim = s.grid().cells().len();
            let x: Vec<f64> = d.position.iter().flatten().copied().collect();
            let v: Vec<f64> = d.velocity.iter().flatten().copied().collect();
            out.set_item("position", to_numpy(py, x, [n, dim])?)?;
            out.set_item("velocity", to_numpy(py, v, [n, dim])?)?;
            out.set_item("radius", to_numpy(py, d.radius.clone(), [n])?)?;
        });
        Ok(out)
    }

    /// Steps taken.
    #[getter]
    fn steps(&self) -> u64 {
        each!(self, s => s.steps())
    }
}

/// The area (2D) or volume (3D) where `phi < 0`, with sub-cell accuracy.
#[pyfunction]
pub fn levelset_inside_measure(phi: Bound<'_, PyAny>, dx: f64) -> PyResult<f64> {
    let shape = cells_of(&phi, "phi")?;
    macro_rules! go {
        ($d:literal) => {{
            let cells: [usize; $d] = std::array::from_fn(|a| shape[a]);
            let grid = grid::<$d>(None, dx, cells)?;
            Ok(measure::negative_measure(
                &field(&phi, "phi", &grid)?,
                &grid,
            ))
        }};
    }
    match dimension(&shape, "phi")? {
        2 => go!(2),
        _ => go!(3),
    }
}
