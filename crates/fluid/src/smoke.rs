//! Buoyant smoke around static obstacles.

use crate::error::check_cell_field;
use crate::forces::VorticityConfinement;
use crate::obstacles::solid_cells;
use crate::{FluidError, GasParameters, SmokeSource};
use meltburn_levelset::advection::{AdvectionScratch, Carried, Layout, advect_fields};
use meltburn_levelset::shapes::SignedDistance;
use meltburn_levelset::velocity_advection::{NodeScratch, advect_velocity_at_nodes};
use meltburn_levelset::{Array, Grid, MacVelocity};
use meltburn_pressure::{CellKind, Domain, Projection, ProjectionReport};
use std::time::Instant;

/// What one step did.
#[derive(Clone, Debug, PartialEq)]
pub struct StepReport {
    /// The step taken, s.
    pub dt: f64,
    /// The pressure projection.
    pub projection: ProjectionReport,
    /// Largest speed after the step (upper bound from face values), m/s.
    pub max_speed: f64,
    /// Wall-clock time of the whole step, s.
    pub seconds: f64,
    /// Wall-clock time of the projection (assembly of the right-hand side, solve,
    /// velocity update), s.
    pub projection_seconds: f64,
}

/// Everything a smoke simulation evolves: enough to continue it exactly.
#[derive(Clone, Debug, PartialEq)]
pub struct SmokeState<const D: usize> {
    /// Face velocities, m/s.
    pub velocity: MacVelocity<D>,
    /// Smoke density per cell.
    pub density: Array<f32, D>,
    /// Temperature per cell, K.
    pub temperature: Array<f32, D>,
    /// Pressure per cell, Pa (the next solve's initial guess).
    pub pressure: Vec<f64>,
}

/// A smoke simulation on a MAC grid (Fedkiw, Stam and Jensen 2001): velocity on
/// faces; smoke density and temperature at cell centres. One step:
///
/// 1. sources set smoke, heat and velocity inside their regions;
/// 2. velocity, smoke and temperature are advected by the velocity of time n,
///    the velocity at the grid nodes (see
///    [`velocity_advection`](meltburn_levelset::velocity_advection));
/// 3. buoyancy and vorticity confinement accelerate the gas;
/// 4. obstacle and wall faces take the solid velocity (zero) and the pressure
///    projection makes the velocity divergence free.
#[derive(Debug)]
pub struct Smoke<const D: usize> {
    grid: Grid<D>,
    parameters: GasParameters<D>,
    velocity: MacVelocity<D>,
    density: Array<f32, D>,
    temperature: Array<f32, D>,
    solid: Array<bool, D>,
    projection: Projection<D>,
    sources: Vec<PreparedSource<D>>,
    confinement: VorticityConfinement<D>,
    scratch: Scratch<D>,
}

/// A source with its cells and faces found once.
#[derive(Debug)]
pub(crate) struct PreparedSource<const D: usize> {
    pub cells: Vec<usize>,
    pub faces: [Vec<usize>; D],
    pub density: f32,
    pub temperature: f32,
    pub velocity: Option<[f32; D]>,
}

/// Work arrays of the advection, allocated once.
#[derive(Debug)]
struct Scratch<const D: usize> {
    velocity: MacVelocity<D>,
    nodes: NodeScratch<D>,
    cell: AdvectionScratch<D>,
    cell_out: [Array<f32, D>; 2],
}

impl<const D: usize> Smoke<D> {
    /// Smoke at rest at ambient temperature on `grid` with `obstacles` and
    /// `sources`. Returns, with the solver, how many cells each obstacle covers.
    pub fn new(
        grid: &Grid<D>,
        parameters: GasParameters<D>,
        obstacles: &[&dyn SignedDistance<D>],
        sources: &[SmokeSource<D>],
    ) -> Result<(Self, Vec<usize>), FluidError> {
        parameters.validate()?;
        for s in sources {
            s.validate()?;
        }
        let (solid, covered) = solid_cells(grid, obstacles);
        let kinds = Array::from_vec(
            grid.cells(),
            solid
                .as_slice()
                .iter()
                .map(|&s| if s { CellKind::Solid } else { CellKind::Fluid })
                .collect(),
        )
        .map_err(|source| FluidError::Shape {
            field: "obstacles",
            source,
        })?;
        let projection = Projection::new(
            grid,
            &Domain::new(&kinds, parameters.walls, parameters.density),
            parameters.solver,
            parameters.tolerance,
        )?;
        let sources = sources
            .iter()
            .map(|s| prepare_source(grid, &solid, s))
            .collect();
        let ambient = parameters.buoyancy.ambient_temperature as f32;
        let smoke = Self {
            grid: grid.clone(),
            velocity: MacVelocity::zeros(grid),
            density: Array::new(grid.cells(), 0.0),
            temperature: Array::new(grid.cells(), ambient),
            confinement: VorticityConfinement::new(grid.cells()),
            scratch: Scratch {
                velocity: MacVelocity::zeros(grid),
                nodes: NodeScratch::new(grid.cells()),
                cell: AdvectionScratch::new(grid.cells()),
                cell_out: std::array::from_fn(|_| Array::new(grid.cells(), 0.0)),
            },
            solid,
            projection,
            sources,
            parameters,
        };
        Ok((smoke, covered))
    }

    /// The grid.
    pub fn grid(&self) -> &Grid<D> {
        &self.grid
    }

    /// The parameters.
    pub fn parameters(&self) -> &GasParameters<D> {
        &self.parameters
    }

    /// Face velocities, m/s.
    pub fn velocity(&self) -> &MacVelocity<D> {
        &self.velocity
    }

    /// Smoke density per cell.
    pub fn density(&self) -> &Array<f32, D> {
        &self.density
    }

    /// Temperature per cell, K.
    pub fn temperature(&self) -> &Array<f32, D> {
        &self.temperature
    }

    /// Pressure per cell of the last projection, Pa.
    pub fn pressure(&self) -> &[f64] {
        self.projection.pressure()
    }

    /// Which cells are inside obstacles.
    pub fn solid(&self) -> &Array<bool, D> {
        &self.solid
    }

    /// The projection (cell kinds, assembled system).
    pub fn projection(&self) -> &Projection<D> {
        &self.projection
    }

    /// A copy of the evolving state.
    pub fn state(&self) -> SmokeState<D> {
        SmokeState {
            velocity: self.velocity.clone(),
            density: self.density.clone(),
            temperature: self.temperature.clone(),
            pressure: self.projection.pressure().to_vec(),
        }
    }

    /// Replaces the evolving state, after checking shapes and values.
    pub fn set_state(&mut self, state: SmokeState<D>) -> Result<(), FluidError> {
        let velocity = MacVelocity::from_components(&self.grid, state.velocity.into_components())
            .map_err(|source| FluidError::Shape {
            field: "velocity",
            source,
        })?;
        check_cell_field("density", &state.density, &self.grid)?;
        check_cell_field("temperature", &state.temperature, &self.grid)?;
        if !velocity.all_finite() {
            return Err(FluidError::NonFinite("velocity"));
        }
        if state.density.as_slice().iter().any(|&s| s < 0.0) {
            return Err(FluidError::Parameter {
                name: "density",
                value: f64::from(state.density.as_slice().iter().copied().fold(0.0, f32::min)),
                requirement: "smoke density must not be negative",
            });
        }
        if state.temperature.as_slice().iter().any(|&t| t <= 0.0) {
            return Err(FluidError::Parameter {
                name: "temperature",
                value: f64::from(
                    state
                        .temperature
                        .as_slice()
                        .iter()
                        .copied()
                        .fold(f32::MAX, f32::min),
                ),
                requirement: "temperature must be positive (kelvin)",
            });
        }
        self.projection.set_pressure(&state.pressure)?;
        self.velocity = velocity;
        self.density = state.density;
        self.temperature = state.temperature;
        Ok(())
    }

    /// The largest step the CFL condition allows, for CFL number `cfl`: `dt = cfl
    /// dx / (|u|_max + sqrt(dx |a|_max))`, where `a` bounds buoyancy's
    /// acceleration so that gas at rest does not take an unbounded first step
    /// (after Bridson, *Fluid Simulation for Computer Graphics*, section 3.2).
    /// Infinite for gas at rest with no forces.
    pub fn max_stable_dt(&self, cfl: f64) -> f64 {
        let b = &self.parameters.buoyancy;
        let g = b.gravity.iter().map(|v| v * v).sum::<f64>().sqrt();
        let max_smoke = f64::from(self.density.max_abs()).max(
            self.sources
                .iter()
                .map(|s| f64::from(s.density))
                .fold(0.0, f64::max),
        );
        let ambient = b.ambient_temperature;
        let mut hottest = self
            .temperature
            .as_slice()
            .iter()
            .fold(0.0f64, |m, t| m.max((f64::from(*t) - ambient).abs()));
        for s in &self.sources {
            hottest = hottest.max((f64::from(s.temperature) - ambient).abs());
        }
        let acceleration = g * (b.smoke_weight * max_smoke + b.thermal_expansion * hottest);
        let mut speed = self.velocity.max_speed();
        for s in &self.sources {
            if let Some(v) = s.velocity {
                speed = speed.max(v.iter().map(|c| f64::from(*c).powi(2)).sum::<f64>().sqrt());
            }
        }
        let dx = self.grid.dx();
        let bound = speed + (dx * acceleration).sqrt();
        if bound > 0.0 {
            cfl * dx / bound
        } else {
            f64::INFINITY
        }
    }

    /// Advances the gas by `dt` seconds.
    pub fn step(&mut self, dt: f64) -> Result<StepReport, FluidError> {
        crate::error::check("dt", dt, |v| v > 0.0, "the time step must be positive")?;
        let started = Instant::now();
        self.apply_sources();
        let scheme = self.parameters.advection;
        let open = crate::parameters::open_walls(&self.parameters.walls);
        let ambient = self.parameters.buoyancy.ambient_temperature as f32;
        advect_velocity_at_nodes(
            scheme,
            &self.velocity,
            dt,
            open,
            &mut self.scratch.velocity,
            &mut self.scratch.nodes,
        );
        {
            let [density_out, temperature_out] = &mut self.scratch.cell_out;
            advect_fields(
                scheme,
                &mut [
                    Carried::new(&self.density, density_out, 0.0),
                    Carried::new(&self.temperature, temperature_out, ambient),
                ],
                Layout::cells().open_at(open),
                &self.velocity,
                dt,
                &mut self.scratch.cell,
            );
        }
        let [density_out, temperature_out] = &mut self.scratch.cell_out;
        std::mem::swap(&mut self.density, density_out);
        std::mem::swap(&mut self.temperature, temperature_out);
        std::mem::swap(&mut self.velocity, &mut self.scratch.velocity);
        self.parameters
            .buoyancy
            .apply(&mut self.velocity, &self.density, &self.temperature, dt);
        self.confinement.apply(
            &mut self.velocity,
            self.parameters.vorticity,
            dt,
            self.solid.as_slice(),
        );
        self.apply_source_velocity();
        self.projection
            .apply_solid_velocity(&mut self.velocity, |_, _| 0.0);
        let projection_started = Instant::now();
        let projection = self.projection.project(&mut self.velocity, dt, None)?;
        let projection_seconds = projection_started.elapsed().as_secs_f64();
        if !self.velocity.all_finite() {
            return Err(FluidError::Unstable("infinite or NaN"));
        }
        self.clear_solids();
        Ok(StepReport {
            dt,
            projection,
            max_speed: self.velocity.max_speed(),
            seconds: started.elapsed().as_secs_f64(),
            projection_seconds,
        })
    }

    fn apply_sources(&mut self) {
        for s in &self.sources {
            for &c in &s.cells {
                let d = &mut self.density.as_mut_slice()[c];
                *d = d.max(s.density);
                self.temperature.as_mut_slice()[c] = s.temperature;
            }
        }
        self.apply_source_velocity();
    }

    fn apply_source_velocity(&mut self) {
        for s in &self.sources {
            if let Some(v) = s.velocity {
                for a in 0..D {
                    let u = self.velocity.component_mut(a).as_mut_slice();
                    for &f in &s.faces[a] {
                        u[f] = v[a];
                    }
                }
            }
        }
    }

    /// Obstacles hold no smoke and stay at ambient temperature.
    fn clear_solids(&mut self) {
        let ambient = self.parameters.buoyancy.ambient_temperature as f32;
        let solid = self.solid.as_slice();
        for (c, _) in solid.iter().enumerate().filter(|(_, s)| **s) {
            self.density.as_mut_slice()[c] = 0.0;
            self.temperature.as_mut_slice()[c] = ambient;
        }
    }
}

pub(crate) fn prepare_source<const D: usize>(
    grid: &Grid<D>,
    solid: &Array<bool, D>,
    source: &SmokeSource<D>,
) -> PreparedSource<D> {
    let inside = |p: [f64; D]| source.shape.bounds().contains(p) && source.shape.contains(p);
    let cells = (0..grid.cell_count())
        .filter(|&c| !solid.as_slice()[c] && inside(grid.cell_center(solid.unravel(c))))
        .collect();
    let faces = std::array::from_fn(|a| {
        let shape = grid.face_shape(a);
        let strides = meltburn_levelset::array::strides_of(shape);
        (0..shape.iter().product())
            .filter(|&f| {
                let index = meltburn_levelset::array::unravel(f, &shape, &strides);
                inside(grid.face_center(a, index))
            })
            .collect()
    });
    PreparedSource {
        cells,
        faces,
        density: source.density as f32,
        temperature: source.temperature as f32,
        velocity: source.velocity.map(|v| v.map(|c| c as f32)),
    }
}
