//! The simulated world, for Python.

use crate::conv::{from_numpy, to_numpy};
use crate::errors::to_py;
use meltburn_fluid::{DivergenceBand, Droplets, FireState, LiquidState, SmokeState};
use meltburn_levelset::particle_level_set::Particles;
use meltburn_levelset::{Array, MacVelocity};
use meltburn_sim::{
    Fluid, FluidState, SceneSpec, TriangleMesh, World as CoreWorld, WorldState, WorldStep,
};
use numpy::{PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyKeyError, PyValueError};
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

/// Names of the velocity components.
const AXES: [&str; 3] = ["x", "y", "z"];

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
    /// Wall-clock seconds of its pressure projection.
    projection_seconds: f64,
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

fn flat<T: numpy::Element + Copy>(array: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<T>> {
    let view: numpy::PyReadonlyArray1<'_, T> = array.extract().map_err(|_| {
        PyValueError::new_err(format!(
            "{name} must be a one-dimensional array of {}",
            std::any::type_name::<T>()
        ))
    })?;
    Ok(view.as_array().iter().copied().collect())
}

fn velocity_items<'py, const D: usize>(
    py: Python<'py>,
    out: &Bound<'py, PyDict>,
    velocity: &MacVelocity<D>,
) -> PyResult<()> {
    for (a, name) in AXES.iter().take(D).enumerate() {
        let u = velocity.component(a);
        out.set_item(
            format!("velocity_{name}"),
            to_numpy(py, u.as_slice().to_vec(), u.shape())?,
        )?;
    }
    Ok(())
}

fn fields_of<'py, const D: usize>(
    py: Python<'py>,
    world: &CoreWorld<D>,
) -> PyResult<Bound<'py, PyDict>> {
    let grid = world.grid();
    let out = PyDict::new(py);
    let cells = |v: &Array<f32, D>| to_numpy(py, v.as_slice().to_vec(), grid.cells());
    match world.fluid() {
        Fluid::Gas(gas) => {
            velocity_items(py, &out, gas.velocity())?;
            out.set_item("density", cells(gas.density())?)?;
            out.set_item("temperature", cells(gas.temperature())?)?;
            out.set_item(
                "pressure",
                to_numpy(py, gas.pressure().to_vec(), grid.cells())?,
            )?;
            out.set_item(
                "solid",
                to_numpy(py, gas.solid().as_slice().to_vec(), grid.cells())?,
            )?;
        }
        Fluid::Fire(fire) => {
            velocity_items(py, &out, fire.velocity())?;
            out.set_item("fuel_phi", cells(fire.phi())?)?;
            out.set_item("density", cells(fire.smoke())?)?;
            out.set_item("temperature", cells(fire.temperature())?)?;
            out.set_item("emission", cells(&fire.emission())?)?;
            out.set_item(
                "pressure",
                to_numpy(py, fire.pressure().to_vec(), grid.cells())?,
            )?;
            out.set_item(
                "solid",
                to_numpy(py, fire.solid().as_slice().to_vec(), grid.cells())?,
            )?;
        }
        Fluid::Liquid(liquid) => {
            velocity_items(py, &out, liquid.velocity())?;
            out.set_item("liquid_phi", cells(liquid.phi())?)?;
            out.set_item(
                "pressure",
                to_numpy(py, liquid.pressure().to_vec(), grid.cells())?,
            )?;
            out.set_item(
                "solid",
                to_numpy(py, liquid.solid().as_slice().to_vec(), grid.cells())?,
            )?;
        }
    }
    out.set_item("obstacle_distance", cells(world.obstacle_distance())?)?;
    Ok(out)
}

fn state_of<'py, const D: usize>(
    py: Python<'py>,
    world: &CoreWorld<D>,
) -> PyResult<Bound<'py, PyDict>> {
    let state = world.state();
    let grid = world.grid();
    let out = PyDict::new(py);
    out.set_item("time", state.time)?;
    out.set_item("steps", state.steps)?;
    if let Some(solids) = &state.solids {
        crate::solids::state_items(py, &out, solids)?;
    }
    match state.fluid {
        FluidState::Gas(gas) => {
            out.set_item("fluid", "gas")?;
            velocity_items(py, &out, &gas.velocity)?;
            out.set_item(
                "density",
                to_numpy(py, gas.density.into_vec(), grid.cells())?,
            )?;
            out.set_item(
                "temperature",
                to_numpy(py, gas.temperature.into_vec(), grid.cells())?,
            )?;
            out.set_item("pressure", to_numpy(py, gas.pressure, grid.cells())?)?;
        }
        FluidState::Fire(fire) => {
            out.set_item("fluid", "fire")?;
            velocity_items(py, &out, &fire.velocity)?;
            out.set_item("fuel_phi", to_numpy(py, fire.phi.into_vec(), grid.cells())?)?;
            out.set_item(
                "density",
                to_numpy(py, fire.smoke.into_vec(), grid.cells())?,
            )?;
            out.set_item(
                "temperature",
                to_numpy(py, fire.temperature.into_vec(), grid.cells())?,
            )?;
            out.set_item("pressure", to_numpy(py, fire.pressure, grid.cells())?)?;
            out.set_item("fire_steps", fire.steps)?;
        }
        FluidState::Liquid(liquid) => {
            out.set_item("fluid", "liquid")?;
            velocity_items(py, &out, &liquid.velocity)?;
            out.set_item(
                "liquid_phi",
                to_numpy(py, liquid.phi.into_vec(), grid.cells())?,
            )?;
            out.set_item("pressure", to_numpy(py, liquid.pressure, grid.cells())?)?;
            out.set_item(
                "particle_position",
                points_to_numpy(py, &liquid.particles.position)?,
            )?;
            out.set_item(
                "particle_radius",
                numpy::PyArray1::from_vec(py, liquid.particles.radius),
            )?;
            out.set_item(
                "particle_sign",
                numpy::PyArray1::from_vec(py, liquid.particles.sign),
            )?;
            out.set_item(
                "droplet_position",
                points_to_numpy(py, &liquid.droplets.position)?,
            )?;
            out.set_item(
                "droplet_velocity",
                points_to_numpy(py, &liquid.droplets.velocity)?,
            )?;
            out.set_item(
                "droplet_radius",
                numpy::PyArray1::from_vec(py, liquid.droplets.radius),
            )?;
            out.set_item("liquid_steps", liquid.steps)?;
            out.set_item("reseeds", liquid.reseeds)?;
        }
    }
    Ok(out)
}

fn item<'py>(state: &Bound<'py, PyDict>, key: &str) -> PyResult<Bound<'py, PyAny>> {
    state
        .get_item(key)?
        .ok_or_else(|| PyKeyError::new_err(format!("the state has no entry {key:?}")))
}

fn set_state_of<const D: usize>(
    world: &mut CoreWorld<D>,
    state: &Bound<'_, PyDict>,
) -> PyResult<()> {
    let grid = world.grid().clone();
    let time: f64 = item(state, "time")?.extract()?;
    let steps: u64 = item(state, "steps")?.extract()?;
    let mut faces = Vec::with_capacity(D);
    for (a, name) in AXES.iter().take(D).enumerate() {
        let key = format!("velocity_{name}");
        faces.push(from_numpy::<f32, D>(
            &item(state, &key)?,
            &key,
            grid.face_shape(a),
        )?);
    }
    let faces: [_; D] = faces
        .try_into()
        .map_err(|_| PyValueError::new_err("wrong number of velocity components"))?;
    let velocity = MacVelocity::from_components(&grid, faces)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let pressure =
        from_numpy::<f64, D>(&item(state, "pressure")?, "pressure", grid.cells())?.into_vec();
    let fluid = match world.fluid() {
        Fluid::Gas(_) => FluidState::Gas(SmokeState {
            velocity,
            density: from_numpy::<f32, D>(&item(state, "density")?, "density", grid.cells())?,
            temperature: from_numpy::<f32, D>(
                &item(state, "temperature")?,
                "temperature",
                grid.cells(),
            )?,
            pressure,
        }),
        Fluid::Fire(_) => FluidState::Fire(Box::new(FireState {
            velocity,
            phi: from_numpy::<f32, D>(&item(state, "fuel_phi")?, "fuel_phi", grid.cells())?,
            temperature: from_numpy::<f32, D>(
                &item(state, "temperature")?,
                "temperature",
                grid.cells(),
            )?,
            smoke: from_numpy::<f32, D>(&item(state, "density")?, "density", grid.cells())?,
            pressure,
            steps: item(state, "fire_steps")?.extract()?,
        })),
        Fluid::Liquid(_) => FluidState::Liquid(Box::new(LiquidState {
            velocity,
            phi: from_numpy::<f32, D>(&item(state, "liquid_phi")?, "liquid_phi", grid.cells())?,
            particles: Particles {
                position: points_from_numpy(
                    &item(state, "particle_position")?,
                    "particle_position",
                )?,
                radius: flat::<f32>(&item(state, "particle_radius")?, "particle_radius")?,
                sign: flat::<i8>(&item(state, "particle_sign")?, "particle_sign")?,
            },
            droplets: Droplets {
                position: points_from_numpy(&item(state, "droplet_position")?, "droplet_position")?,
                velocity: points_from_numpy(&item(state, "droplet_velocity")?, "droplet_velocity")?,
                radius: flat::<f32>(&item(state, "droplet_radius")?, "droplet_radius")?,
            },
            pressure,
            steps: item(state, "liquid_steps")?.extract()?,
            reseeds: item(state, "reseeds")?.extract()?,
        })),
    };
    let solids = world
        .solids()
        .is_some()
        .then(|| crate::solids::state_from(state))
        .transpose()?;
    world
        .set_state(WorldState {
            time,
            steps,
            fluid,
            solids,
        })
        .map_err(to_py)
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
        dispatch!(&self.inner, w => match w.fluid() {
            Fluid::Gas(_) => "gas",
            Fluid::Fire(_) => "fire",
            Fluid::Liquid(_) => "liquid",
        })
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

    /// The droplets as `(positions (n, D), velocities (n, D), radii (n,))`.
    fn droplets<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        dispatch!(&self.inner, w => {
            let d = w.liquid().map(|l| l.droplets().clone()).unwrap_or_default();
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
