//! The pressure projection on numpy arrays, for Python.

use crate::conv::{from_numpy, to_numpy};
use crate::errors::SolverError;
use meltburn_levelset::{Array, Grid, MacVelocity};
use meltburn_pressure::{
    CellKind, Density, Domain, Front, PressureError, Projection, SolverKind, Tolerance, Wall,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

fn to_py(error: PressureError) -> PyErr {
    match error {
        PressureError::NotConverged { .. } | PressureError::Factorization(_) => {
            SolverError::new_err(error.to_string())
        }
        _ => PyValueError::new_err(error.to_string()),
    }
}

/// The arguments of one solve, already converted.
struct Problem<const D: usize> {
    grid: Grid<D>,
    velocity: MacVelocity<D>,
    cells: Array<CellKind, D>,
    liquid: Option<Array<f32, D>>,
    face_density: Option<[Array<f32, D>; D]>,
    density: f64,
    walls: [[Wall; 2]; D],
    divergence: Option<Array<f32, D>>,
    solid_velocity: Option<MacVelocity<D>>,
    front: Option<(Array<f32, D>, [f64; 4])>,
}

fn wall(name: &str) -> PyResult<Wall> {
    match name {
        "closed" => Ok(Wall::Closed),
        "open" => Ok(Wall::Open),
        other => Err(PyValueError::new_err(format!(
            "a wall is 'closed' or 'open', got {other:?}"
        ))),
    }
}

#[allow(clippy::too_many_arguments)]
fn convert<const D: usize>(
    velocity: &[Bound<'_, PyAny>],
    dx: f64,
    solid: Option<&Bound<'_, PyAny>>,
    liquid: Option<&Bound<'_, PyAny>>,
    walls: &[(String, String)],
    density: &Bound<'_, PyAny>,
    divergence: Option<&Bound<'_, PyAny>>,
    solid_velocity: Option<&[Bound<'_, PyAny>]>,
    front: Option<&Bound<'_, PyDict>>,
) -> PyResult<Problem<D>> {
    let first: numpy::PyReadonlyArrayDyn<'_, f32> = velocity[0]
        .extract()
        .map_err(|_| PyValueError::new_err("velocity components must be float32 numpy arrays"))?;
    let shape = first.as_array().shape().to_vec();
    if shape.len() != D || shape[0] < 2 {
        return Err(PyValueError::new_err(format!(
            "velocity_x must be {D}-dimensional with at least 2 faces along x, got shape {shape:?}"
        )));
    }
    let cells: [usize; D] = std::array::from_fn(|a| if a == 0 { shape[0] - 1 } else { shape[a] });
    let grid = Grid::with_spacing([0.0; D], dx, cells)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let faces = |arrays: &[Bound<'_, PyAny>], what: &str| -> PyResult<MacVelocity<D>> {
        let components: Vec<Array<f32, D>> = arrays
            .iter()
            .enumerate()
            .map(|(a, v)| from_numpy::<f32, D>(v, &format!("{what}[{a}]"), grid.face_shape(a)))
            .collect::<PyResult<_>>()?;
        let components: [Array<f32, D>; D] = components
            .try_into()
            .map_err(|_| PyValueError::new_err(format!("{what} needs {D} components")))?;
        MacVelocity::from_components(&grid, components)
            .map_err(|e| PyValueError::new_err(e.to_string()))
    };
    if velocity.len() != D {
        return Err(PyValueError::new_err(format!(
            "velocity needs {D} components, got {}",
            velocity.len()
        )));
    }
    let velocity = faces(velocity, "velocity")?;
    if !velocity.all_finite() {
        return Err(PyValueError::new_err(
            "velocity holds values that are not finite numbers",
        ));
    }
    let solid = solid
        .map(|s| from_numpy::<bool, D>(s, "solid", cells))
        .transpose()?;
    let liquid = liquid
        .map(|l| from_numpy::<f32, D>(l, "liquid", cells))
        .transpose()?;
    let kinds = Array::from_fn_par(cells, |i| {
        if solid.as_ref().is_some_and(|s| s[i]) {
            CellKind::Solid
        } else if liquid.as_ref().is_some_and(|l| l[i] >= 0.0) {
            CellKind::Air
        } else {
            CellKind::Fluid
        }
    });
    if walls.len() != D {
        return Err(PyValueError::new_err(format!(
            "walls needs a (lower, upper) pair for each of the {D} axes"
        )));
    }
    let mut wall_kinds = [[Wall::Closed; 2]; D];
    for (a, (lo, hi)) in walls.iter().enumerate() {
        wall_kinds[a] = [wall(lo)?, wall(hi)?];
    }
    let (uniform, face_density) = if let Ok(rho) = density.extract::<f64>() {
        (rho, None)
    } else {
        let arrays: Vec<Bound<'_, PyAny>> = density.extract().map_err(|_| {
            PyValueError::new_err("density must be a number or one face array per axis")
        })?;
        if arrays.len() != D {
            return Err(PyValueError::new_err(format!(
                "density needs {D} face arrays, got {}",
                arrays.len()
            )));
        }
        let components = arrays
            .iter()
            .enumerate()
            .map(|(a, v)| from_numpy::<f32, D>(v, &format!("density[{a}]"), grid.face_shape(a)))
            .collect::<PyResult<Vec<_>>>()?;
        let components: [Array<f32, D>; D] = components
            .try_into()
            .map_err(|_| PyValueError::new_err("density needs one array per axis"))?;
        (1.0, Some(components))
    };
    let divergence = divergence
        .map(|d| from_numpy::<f32, D>(d, "divergence", cells))
        .transpose()?;
    let solid_velocity = solid_velocity
        .map(|v| faces(v, "solid_velocity"))
        .transpose()?;
    let front = front
        .map(|f| -> PyResult<(Array<f32, D>, [f64; 4])> {
            let get = |key: &str| -> PyResult<Bound<'_, PyAny>> {
                f.get_item(key)?
                    .ok_or_else(|| PyValueError::new_err(format!("front needs the entry {key:?}")))
            };
            let phi = from_numpy::<f32, D>(&get("phi")?, "front phi", cells)?;
            let numbers = [
                get("pressure_jump")?.extract::<f64>()?,
                get("velocity_jump")?.extract::<f64>()?,
                get("fuel_density")?.extract::<f64>()?,
                get("burnt_density")?.extract::<f64>()?,
            ];
            Ok((phi, numbers))
        })
        .transpose()?;
    Ok(Problem {
        grid,
        velocity,
        cells: kinds,
        liquid,
        face_density,
        density: uniform,
        walls: wall_kinds,
        divergence,
        solid_velocity,
        front,
    })
}

fn run<'py, const D: usize>(
    py: Python<'py>,
    mut problem: Problem<D>,
    dt: f64,
    solver: SolverKind,
    tolerance: Tolerance,
) -> PyResult<Bound<'py, PyTuple>> {
    let result = py.detach(|| -> Result<_, PressureError> {
        let density = match &problem.face_density {
            Some(faces) => Density::Faces(faces),
            None => Density::Uniform(problem.density),
        };
        let front =
            problem
                .front
                .as_ref()
                .map(|(phi, [pressure_jump, velocity_jump, fuel, burnt])| Front {
                    phi,
                    pressure_jump: *pressure_jump,
                    velocity_jump: *velocity_jump,
                    fuel_density: *fuel,
                    burnt_density: *burnt,
                });
        let domain = Domain {
            cells: &problem.cells,
            walls: problem.walls,
            density,
            free_surface: problem.liquid.as_ref(),
            front,
            closed_faces: None,
        };
        let mut projection = Projection::new(&problem.grid, &domain, solver, tolerance)?;
        let solid = problem.solid_velocity.take();
        projection.apply_solid_velocity(&mut problem.velocity, |a, f| {
            solid.as_ref().map_or(0.0, |s| s.component(a)[f])
        });
        let report = projection.project(&mut problem.velocity, dt, problem.divergence.as_ref())?;
        Ok((report, projection.pressure().to_vec()))
    });
    let (report, pressure) = result.map_err(to_py)?;
    let components = problem
        .velocity
        .into_components()
        .into_iter()
        .map(|c| {
            let shape = c.shape();
            to_numpy(py, c.into_vec(), shape).map(Bound::into_any)
        })
        .collect::<PyResult<Vec<_>>>()?;
    let info = PyDict::new(py);
    info.set_item("solver", report.solve.solver)?;
    info.set_item("iterations", report.solve.iterations)?;
    info.set_item("residual", report.solve.residual)?;
    info.set_item("relative_residual", report.solve.relative_residual)?;
    info.set_item("stop", format!("{:?}", report.solve.stop).to_lowercase())?;
    info.set_item("incompatibility", report.solve.incompatibility)?;
    info.set_item("divergence_before", report.divergence_before)?;
    info.set_item("divergence_after", report.divergence_after)?;
    let pressure = to_numpy(py, pressure, problem.grid.cells())?;
    PyTuple::new(
        py,
        [
            PyTuple::new(py, components)?.into_any(),
            pressure.into_any(),
            info.into_any(),
        ],
    )
}

/// Projects MAC face `velocity` (a list of per-axis face arrays, float32) so that
/// its divergence is `divergence` (zero by default) in every fluid cell; returns
/// `(velocity, pressure, report)`. See `meltburn.pressure.solve`.
#[pyfunction]
#[pyo3(signature = (velocity, dx, dt, walls, solid = None, liquid = None, density = None, divergence = None, solid_velocity = None, front = None, solver = "mgpcg", tolerance = 1e-6, max_iterations = 5000))]
#[allow(clippy::too_many_arguments)]
pub fn project<'py>(
    py: Python<'py>,
    velocity: Vec<Bound<'py, PyAny>>,
    dx: f64,
    dt: f64,
    walls: Vec<(String, String)>,
    solid: Option<Bound<'py, PyAny>>,
    liquid: Option<Bound<'py, PyAny>>,
    density: Option<Bound<'py, PyAny>>,
    divergence: Option<Bound<'py, PyAny>>,
    solid_velocity: Option<Vec<Bound<'py, PyAny>>>,
    front: Option<Bound<'py, PyDict>>,
    solver: &str,
    tolerance: f64,
    max_iterations: usize,
) -> PyResult<Bound<'py, PyTuple>> {
    let kind = SolverKind::parse(solver).ok_or_else(|| {
        PyValueError::new_err(format!(
            "solver must be one of {:?}, got {solver:?}",
            SolverKind::NAMES
        ))
    })?;
    if !(tolerance.is_finite() && tolerance > 0.0 && tolerance < 1.0) {
        return Err(PyValueError::new_err(format!(
            "tolerance must lie between 0 and 1, got {tolerance}"
        )));
    }
    if !(1..=meltburn_pressure::MAX_ITERATIONS).contains(&max_iterations) {
        return Err(PyValueError::new_err(format!(
            "max_iterations must be from 1 to {}, got {max_iterations}",
            meltburn_pressure::MAX_ITERATIONS
        )));
    }
    let tolerance = Tolerance {
        relative: tolerance,
        absolute: 0.0,
        max_iterations,
    };
    let one = pyo3::types::PyFloat::new(py, 1.0).into_any();
    let density = density.unwrap_or(one);
    macro_rules! go {
        ($d:literal) => {{
            let problem = convert::<$d>(
                &velocity,
                dx,
                solid.as_ref(),
                liquid.as_ref(),
                &walls,
                &density,
                divergence.as_ref(),
                solid_velocity.as_deref(),
                front.as_ref(),
            )?;
            run::<$d>(py, problem, dt, kind, tolerance)
        }};
    }
    match velocity.len() {
        2 => go!(2),
        3 => go!(3),
        n => Err(PyValueError::new_err(format!(
            "velocity needs 2 or 3 components, got {n}"
        ))),
    }
}
