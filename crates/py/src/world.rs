//! The simulated world, for Python.

use crate::conv::{from_numpy, to_numpy};
use crate::errors::to_py;
use crate::state::{DictReader, DictWriter};
use meltburn_fluid::DivergenceBand;
use meltburn_sim::{Fluid, SceneSpec, TriangleMesh, World as CoreWorld, WorldStep};
use numpy::{PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A world of either dimension.
enum AnyWorld {
    Two(Box<CoreWorld<2>>),
    Three(Box<CoreWorld<3>>),
}

/// Runs `$body` with `$w` bound to the world of whichever dimension it is.
macro_rules! dispatch {
    ($world:expr, $w:ident => $body:expr) => {
        match $world {
            AnyWorld::Two($w) => $body,
            AnyWorld::Three($w) => $body,
        }
    };
}

/// A scene being simulated: the compiled core behind `meltburn.Simulation`.
#[pyclass(module = "meltburn._core", name = "World")]
pub struct World {
    inner: AnyWorld,
}

/// What one step did.
#[pyclass(module = "meltburn._core", frozen, get_all)]
#[derive(Clone)]
pub struct StepReport {
    /// The step taken, s.
    dt: f64,
    /// Time after the step, s.
    time: f64,
    /// Pressure solver used.
    solver: &'static str,
    /// Pressure solver iterations.
    iterations: usize,
    /// Iterations of the coupled solve (0: no solid is coupled two ways).
    coupling_iterations: usize,
    /// Max-norm residual of the pressure solve.
    residual: f64,
    /// Residual relative to the right-hand side.
    relative_residual: f64,
    /// Largest |div u| before the projection, 1/s.
    divergence_before: f64,
    /// Largest |div u| after the projection, 1/s.
    divergence_after: f64,
    /// Largest speed after the step, m/s.
    max_speed: f64,
    /// Marker particles of the liquid (0 for a gas).
    particles: usize,
    /// Droplets of the liquid (0 for a gas).
    droplets: usize,
    /// Wall-clock seconds of the step.
    seconds: f64,
    /// Wall-clock seconds of its pressure projection (the coupled solve's
    /// included).
    projection_seconds: f64,
    /// Wall-clock seconds of the two-way coupling: the coupled solve and
    /// the forces on the solids.
    coupling_seconds: f64,
    /// Wall-clock seconds of taking the state a failed step restores.
    state_seconds: f64,
    /// Wall-clock seconds of melting (erosion, remeshing, released liquid).
    melt_seconds: f64,
    /// Wall-clock seconds of burning (the sheets' fuel band, heat, reaction,
    /// erosion and remeshing).
    burn_seconds: f64,
    /// Newton iterations of the deformable solids and sheets.
    solid_iterations: usize,
    /// Steps the solids' solvers took.
    solid_substeps: usize,
    /// Wall-clock seconds of the solids.
    solid_seconds: f64,
}

impl From<WorldStep> for StepReport {
    fn from(step: WorldStep) -> Self {
        let p = step.projection.as_ref();
        let solids = step.solids.clone().unwrap_or_default();
        Self {
            dt: step.dt,
            time: step.time,
            solver: p.map_or("none", |p| p.solve.solver),
            iterations: p.map_or(0, |p| p.solve.iterations),
            coupling_iterations: step.coupling.as_ref().map_or(0, |c| c.solve.iterations),
            residual: p.map_or(0.0, |p| p.solve.residual),
            relative_residual: p.map_or(0.0, |p| p.solve.relative_residual),
            divergence_before: p.map_or(0.0, |p| p.divergence_before),
            divergence_after: p.map_or(0.0, |p| p.divergence_after),
            solid_iterations: solids.iterations,
            solid_substeps: solids.substeps,
            solid_seconds: solids.seconds,
            max_speed: step.max_speed,
            particles: step.particles,
            droplets: step.droplets,
            seconds: step.seconds,
            projection_seconds: step.projection_seconds,
            coupling_seconds: step.coupling_seconds,
            state_seconds: step.state_seconds,
            melt_seconds: step.melt_seconds,
            burn_seconds: step.burn_seconds,
        }
    }
}

#[pymethods]
impl StepReport {
    fn __repr__(&self) -> String {
        format!(
            "StepReport(dt={:.4}, time={:.4}, solver={:?}, iterations={}, relative_residual={:.2e}, \
             divergence_after={:.2e}, max_speed={:.3})",
            self.dt,
            self.time,
            self.solver,
            self.iterations,
            self.relative_residual,
            self.divergence_after,
            self.max_speed
        )
    }
}

pub(crate) fn mesh_from_numpy(
    index: usize,
    vertices: &PyReadonlyArray2<'_, f64>,
    triangles: &PyReadonlyArray2<'_, i64>,
) -> PyResult<TriangleMesh> {
    if vertices.shape()[1] != 3 || triangles.shape()[1] != 3 {
        return Err(PyValueError::new_err(format!(
            "mesh {index}: vertices must have shape (n, 3) and triangles (m, 3), got {:?} and {:?}",
            vertices.shape(),
            triangles.shape()
        )));
    }
    let v = vertices.as_array();
    let t = triangles.as_array();
    let vertices = v.outer_iter().map(|r| [r[0], r[1], r[2]]).collect();
    let mut tris = Vec::with_capacity(t.nrows());
    for (k, r) in t.outer_iter().enumerate() {
        let mut tri = [0usize; 3];
        for (slot, &value) in tri.iter_mut().zip(r.iter()) {
            *slot = usize::try_from(value).map_err(|_| {
                PyValueError::new_err(format!(
                    "mesh {index}: triangle {k} has the negative vertex index {value}"
                ))
            })?;
        }
        tris.push(tri);
    }
    Ok(TriangleMesh {
        vertices,
        triangles: tris,
    })
}

/// `(n, D)` float64 array of points.
pub(crate) fn points_to_numpy<'py, const D: usize>(
    py: Python<'py>,
    points: &[[f64; D]],
) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<f64> = points.iter().flat_map(|p| p.iter().copied()).collect();
    Ok(numpy::PyArray1::from_vec(py, flat)
        .reshape([points.len(), D])?
        .into_any())
}

/// Points from an `(n, D)` float array.
pub(crate) fn points_from_numpy<const D: usize>(
    array: &Bound<'_, PyAny>,
    name: &str,
) -> PyResult<Vec<[f64; D]>> {
    let view: numpy::PyReadonlyArray2<'_, f64> = array
        .extract()
        .map_err(|_| PyValueError::new_err(format!("{name} must be an (n, {D}) float64 array")))?;
    let a = view.as_array();
    if a.ncols() != D {
        return Err(PyValueError::new_err(format!(
            "{name} must have {D} columns, got shape {:?}",
            a.shape()
        )));
    }
    Ok(a.outer_iter()
        .map(|r| std::array::from_fn(|k| r[k]))
        .collect())
}

pub(crate) fn flat<T: numpy::Element + Copy>(
    array: &Bound<'_, PyAny>,
    name: &str,
) -> PyResult<Vec<T>> {
    let view: numpy::PyReadonlyArray1<'_, T> = array.extract().map_err(|_| {
        PyValueError::new_err(format!(
            "{name} must be a one-dimensional array of {}",
            std::any::type_name::<T>()
        ))
    })?;
    Ok(view.as_array().iter().copied().collect())
}

/// The fields a frame is written with: the fluid's state on the grid (face
/// velocities, its cell fields, the pressure), a fire's emission, the solid
/// cells and the signed distance to the obstacles.
fn fields_of<'py, const D: usize>(
    py: Python<'py>,
    world: &CoreWorld<D>,
) -> PyResult<Bound<'py, PyDict>> {
    let cells = world.grid().cells();
    let mut writer = DictWriter {
        py,
        dict: PyDict::new(py),
        cells,
        grid_only: true,
    };
    world.fluid().state().visit(&mut writer)?;
    let out = writer.dict;
    if let Some(fire) = world.fire() {
        out.set_item("emission", to_numpy(py, fire.emission().into_vec(), cells)?)?;
    }
    if let Some(felt) = world.felt_temperature() {
        out.set_item("temperature", to_numpy(py, felt.into_vec(), cells)?)?;
    }
    let solid = world.fluid().solid();
    out.set_item("solid", to_numpy(py, solid.as_slice().to_vec(), cells)?)?;
    out.set_item(
        "obstacle_distance",
        to_numpy(py, world.obstacle_distance().as_slice().to_vec(), cells)?,
    )?;
    Ok(out)
}

/// Every part of the world's state, under its key.
fn state_of<'py, const D: usize>(
    py: Python<'py>,
    world: &CoreWorld<D>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut writer = DictWriter {
        py,
        dict: PyDict::new(py),
        cells: world.grid().cells(),
        grid_only: false,
    };
    world.state().visit(&mut writer)?;
    Ok(writer.dict)
}

/// Continues `world` from a state dict: the world's own state gives the
/// parts expected and their shapes, each replaced by the dict's entry.
fn set_state_of<const D: usize>(
    world: &mut CoreWorld<D>,
    state: &Bound<'_, PyDict>,
) -> PyResult<()> {
    let mut restored = world.state();
    restored.visit(&mut DictReader {
        dict: state,
        cells: world.grid().cells(),
    })?;
    world.set_state(restored).map_err(to_py)
}

#[pymethods]
impl World {
    /// Builds the world of the scene described by `spec` (JSON), with `meshes` the
    /// `(vertices (n, 3) float64, triangles (m, 3) int64)` pairs mesh shapes refer to.
    #[new]
    #[pyo3(signature = (spec, meshes = Vec::new()))]
    fn new(
        py: Python<'_>,
        spec: &str,
        meshes: Vec<(PyReadonlyArray2<'_, f64>, PyReadonlyArray2<'_, i64>)>,
    ) -> PyResult<Self> {
        let spec = SceneSpec::from_json(spec).map_err(to_py)?;
        let meshes = meshes
            .iter()
            .enumerate()
            .map(|(i, (v, t))| mesh_from_numpy(i, v, t))
            .collect::<PyResult<Vec<_>>>()?;
        let inner = py.detach(|| match spec.lower.len() {
            2 => CoreWorld::<2>::new(spec, &meshes).map(|w| AnyWorld::Two(Box::new(w))),
            3 => CoreWorld::<3>::new(spec, &meshes).map(|w| AnyWorld::Three(Box::new(w))),
            n => Err(meltburn_sim::SceneError::invalid(
                "lower",
                format!("scenes are 2D or 3D, this one has {n} coordinates"),
            )),
        });
        Ok(Self {
            inner: inner.map_err(to_py)?,
        })
    }

    /// 2 or 3.
    #[getter]
    fn dimension(&self) -> usize {
        match self.inner {
            AnyWorld::Two(_) => 2,
            AnyWorld::Three(_) => 3,
        }
    }

    /// Simulated time, s.
    #[getter]
    fn time(&self) -> f64 {
        dispatch!(&self.inner, w => w.time())
    }

    /// Steps taken.
    #[getter]
    fn steps(&self) -> u64 {
        dispatch!(&self.inner, w => w.steps())
    }

    /// Cell size, m.
    #[getter]
    fn dx(&self) -> f64 {
        dispatch!(&self.inner, w => w.grid().dx())
    }

    /// Cells along each axis.
    #[getter]
    fn resolution(&self) -> Vec<usize> {
        dispatch!(&self.inner, w => w.grid().cells().to_vec())
    }

    /// The step the CFL condition and the scene's longest step allow now, s.
    fn stable_dt(&self) -> f64 {
        dispatch!(&self.inner, w => w.stable_dt())
    }

    /// Advances by `dt` seconds, or by the stable step when `dt` is None.
    #[pyo3(signature = (dt = None))]
    fn step(&mut self, py: Python<'_>, dt: Option<f64>) -> PyResult<StepReport> {
        let inner = &mut self.inner;
        let report = py.detach(|| {
            dispatch!(inner, w => {
                let dt = dt.unwrap_or_else(|| w.stable_dt());
                w.step(dt)
            })
        });
        report.map(StepReport::from).map_err(to_py)
    }

    /// One stable step toward time `target` (s) that never passes it and lands on
    /// it exactly when it reaches it.
    fn step_toward(&mut self, py: Python<'_>, target: f64) -> PyResult<StepReport> {
        let inner = &mut self.inner;
        let report = py.detach(|| dispatch!(inner, w => w.step_toward(target)));
        report.map(StepReport::from).map_err(to_py)
    }

    /// Copies of the fields: `velocity_x`, `velocity_y` (, `velocity_z`) on faces,
    /// `density`, `temperature`, `pressure` per cell, the `solid` mask and the
    /// `obstacle_distance` (signed, m).
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        dispatch!(&self.inner, w => fields_of(py, w))
    }

    /// The evolving state: `time`, `steps` and the arrays that continue the run.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        dispatch!(&self.inner, w => state_of(py, w))
    }

    /// Continues from a state returned by `state()` for the same scene.
    fn set_state(&mut self, state: &Bound<'_, PyDict>) -> PyResult<()> {
        dispatch!(&mut self.inner, w => set_state_of(w, state))
    }

    /// Each solid: its `name`, `kind` (`"deformable"`, `"rigid"` or `"shell"`),
    /// `vertices` and `velocities` (n, 3), tetrahedra `elements` (m, 4),
    /// `surface_vertices` and `surface_triangles`, and `volume`.
    fn solids<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        match &self.inner {
            AnyWorld::Three(w) => match w.solids() {
                Some(s) => crate::solids::solids_list(py, s),
                None => Ok(Vec::new()),
            },
            AnyWorld::Two(_) => Ok(Vec::new()),
        }
    }

    /// Whether the fluid is stepped (a gas with nothing to move it, beside
    /// solids, is not).
    #[getter]
    fn fluid_active(&self) -> bool {
        dispatch!(&self.inner, w => w.fluid_active())
    }

    /// `"gas"`, `"fire"` or `"liquid"`.
    #[getter]
    fn fluid(&self) -> &'static str {
        dispatch!(&self.inner, w => w.fluid().kind())
    }

    /// The fire's fuel volume (area in 2D), m^3, or None without fire.
    fn fuel_volume(&self) -> Option<f64> {
        dispatch!(&self.inner, w => w.fire().map(|f| f.fuel_volume()))
    }

    /// Sets the fire's divergence band: cells where `band < 0` (a level set on the
    /// cells, m) become fuel and make `rate` (per cell, 1/s) volumes of gas per
    /// volume and second. `None` for both removes the band.
    #[pyo3(signature = (band = None, rate = None))]
    fn set_divergence_band(
        &mut self,
        band: Option<&Bound<'_, PyAny>>,
        rate: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        dispatch!(&mut self.inner, w => {
            let cells = w.grid().cells();
            let band = match (band, rate) {
                (None, None) => None,
                (Some(band), Some(rate)) => Some(DivergenceBand {
                    band: from_numpy::<f32, _>(band, "band", cells)?,
                    rate: from_numpy::<f32, _>(rate, "rate", cells)?,
                }),
                _ => return Err(PyValueError::new_err(
                    "give both the band and its rate, or neither to remove the band",
                )),
            };
            w.set_divergence_band(band).map_err(to_py)
        })
    }

    /// Holds the cells at `values` (K, a float32 array of the grid's cells)
    /// where they are above the ambient temperature: the scene's heat field
    /// (`Scene.add_heat` with a function).
    fn set_heat_field(&mut self, values: &Bound<'_, PyAny>) -> PyResult<()> {
        dispatch!(&mut self.inner, w => {
            let field = from_numpy::<f32, _>(values, "heat field", w.grid().cells())?;
            w.set_heat_field(field.into_vec()).map_err(to_py)
        })
    }

    /// What melting has done so far, as a dict of volumes in m^3:
    /// ``solid_volume`` (the melting bodies' now), ``melted`` (their volume
    /// lost), ``released`` (what their released particles carried),
    /// ``liquid_gained`` (the liquid's volume less its first); None when
    /// nothing melts.
    fn melt_report(&self) -> Option<std::collections::BTreeMap<&'static str, f64>> {
        dispatch!(&self.inner, w => w.melt_report().map(|r| {
            std::collections::BTreeMap::from([
                ("solid_volume", r.solid_volume),
                ("melted", r.melted),
                ("released", r.released),
                ("liquid_gained", r.liquid_gained),
            ])
        }))
    }

    /// What the burning sheets have burnt, or None when none burns.
    fn burn_report(&self) -> Option<std::collections::BTreeMap<&'static str, f64>> {
        dispatch!(&self.inner, w => w.burn_report().map(|r| {
            std::collections::BTreeMap::from([
                ("mass", r.mass),
                ("burnt_mass", r.burnt_mass),
                ("burnt_area", r.burnt_area),
                ("fuel_made", r.fuel_made),
            ])
        }))
    }

    /// The liquid's volume (area in 2D) with its droplets, or None for a gas.
    fn liquid_volume(&self) -> Option<f64> {
        dispatch!(&self.inner, w => w.liquid().map(|l| l.volume()))
    }

    /// The liquid's surface as `(vertices (n, 3), triangles (m, 3))`: closed and
    /// wound counter-clockwise seen from the air (3D liquids only).
    fn liquid_surface<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let AnyWorld::Three(w) = &self.inner else {
            return Err(PyValueError::new_err(
                "liquid surfaces are meshed for 3D scenes",
            ));
        };
        let Some(liquid) = w.liquid() else {
            return Err(PyValueError::new_err("this scene has no liquid"));
        };
        let mesh = py.detach(|| meltburn_levelset::surface::mesh_zero_set(liquid.phi(), w.grid()));
        let triangles: Vec<i64> = mesh
            .triangles
            .iter()
            .flat_map(|t| t.map(i64::from))
            .collect();
        let count = mesh.triangles.len();
        Ok((
            points_to_numpy(py, &mesh.vertices)?,
            numpy::PyArray1::from_vec(py, triangles)
                .reshape([count, 3])?
                .into_any(),
        ))
    }

    /// The droplets as `(positions (n, D), velocities (n, D), radii (n,))`;
    /// with `melt`, the melt droplets (liquid melted from solids, in flight).
    #[pyo3(signature = (melt = false))]
    fn droplets<'py>(
        &self,
        py: Python<'py>,
        melt: bool,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        dispatch!(&self.inner, w => {
            let d = w
                .liquid()
                .map(|l| if melt { l.surface().melt_droplets().clone() } else { l.droplets().clone() })
                .unwrap_or_default();
            Ok((points_to_numpy(py, &d.position)?, points_to_numpy(py, &d.velocity)?, numpy::PyArray1::from_vec(py, d.radius).into_any()))
        })
    }

    /// Adds droplets to the liquid: positions and velocities `(n, D)`, radii `(n,)`.
    fn inject_droplets(
        &mut self,
        positions: &Bound<'_, PyAny>,
        velocities: &Bound<'_, PyAny>,
        radii: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        dispatch!(&mut self.inner, w => {
            let p = points_from_numpy(positions, "positions")?;
            let v = points_from_numpy(velocities, "velocities")?;
            let r = flat::<f32>(radii, "radii")?;
            match w.fluid_mut() {
                Fluid::Liquid(liquid) => liquid.inject_droplets(&p, &v, &r).map_err(|e| PyValueError::new_err(e.to_string())),
                _ => Err(PyValueError::new_err("this scene has no liquid to add droplets to")),
            }
        })
    }

    /// The scene description this world was built from, as JSON.
    fn spec_json(&self) -> String {
        dispatch!(&self.inner, w => w.spec().to_json())
    }

    fn __repr__(&self) -> String {
        format!(
            "World({}D, resolution={:?}, time={:.4} s)",
            self.dimension(),
            self.resolution(),
            self.time()
        )
    }
}
