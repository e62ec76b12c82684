//! Buoyant smoke around static obstacles.

use crate::error::check_cell_field;
use crate::flow::{Flow, MovingSolids, timed_step};
use crate::gas::Gas;
use crate::obstacles::solid_cells;
use crate::{FluidError, GasParameters, SmokeSource};
use meltburn_levelset::shapes::SignedDistance;
use meltburn_levelset::{Array, Grid, MacVelocity};
use meltburn_pressure::{Projection, ProjectionReport};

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
    /// Wall-clock time of the coupled solid-fluid solve within it (zero
    /// without solids coupled two ways), s.
    pub coupling_seconds: f64,
    /// The coupled solve's report (`None`: no solid is coupled two ways).
    pub coupling: Option<ProjectionReport>,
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
/// 3. vorticity confinement (from the curl of the advected velocity) and
///    buoyancy accelerate the gas;
/// 4. the pressure projection, with obstacle and wall faces at the solid
///    velocity (zero), makes the velocity divergence free.
#[derive(Debug)]
pub struct Smoke<const D: usize> {
    gas: Gas<D>,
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
        let (solid, covered) = solid_cells(grid, obstacles);
        let ambient = Array::new(grid.cells(), parameters.buoyancy.ambient_temperature as f32);
        let density = parameters.density;
        let gas = Gas::new(grid, parameters, density, solid, None, sources, ambient)?;
        Ok((Self { gas }, covered))
    }

    /// The grid.
    pub fn grid(&self) -> &Grid<D> {
        self.gas.flow.grid()
    }

    /// The parameters.
    pub fn parameters(&self) -> &GasParameters<D> {
        &self.gas.parameters
    }

    /// Face velocities, m/s.
    pub fn velocity(&self) -> &MacVelocity<D> {
        self.gas.flow.velocity()
    }

    /// Smoke density per cell.
    pub fn density(&self) -> &Array<f32, D> {
        &self.gas.smoke
    }

    /// Temperature per cell, K.
    pub fn temperature(&self) -> &Array<f32, D> {
        &self.gas.temperature
    }

    /// The coupled solve before the first step ([`Flow::prime_coupling`]):
    /// the gas's buoyancy acts on its smoke and heat, not through gravity.
    pub fn prime_coupling(&mut self, dt: f64) -> Result<(), FluidError> {
        self.gas.flow.prime_coupling(dt, [0.0; D], None)?;
        Ok(())
    }

    /// The flow core: velocity, projections, the coupled solve's pressure.
    pub fn flow(&self) -> &Flow<D> {
        &self.gas.flow
    }

    /// The flow core, to restore the coupled solve's initial guess.
    pub fn flow_mut(&mut self) -> &mut Flow<D> {
        &mut self.gas.flow
    }

    /// Pressure per cell of the last projection, Pa.
    pub fn pressure(&self) -> &[f64] {
        self.gas.flow.pressure()
    }

    /// Sets the solids moving through the gas over the next step
    /// ([`crate::Flow::set_moving_solids`]).
    pub fn set_moving_solids(&mut self, moving: Option<MovingSolids<D>>) -> Result<(), FluidError> {
        self.gas.flow.set_moving_solids(moving)
    }

    /// Which cells are inside obstacles.
    pub fn solid(&self) -> &Array<bool, D> {
        self.gas.flow.solid()
    }

    /// The projection (cell kinds, assembled system).
    pub fn projection(&self) -> &Projection<D> {
        self.gas.flow.projection()
    }

    /// A copy of the evolving state.
    pub fn state(&self) -> SmokeState<D> {
        SmokeState {
            velocity: self.velocity().clone(),
            density: self.gas.smoke.clone(),
            temperature: self.gas.temperature.clone(),
            pressure: self.pressure().to_vec(),
        }
    }

    /// Replaces the evolving state, after checking shapes and values.
    pub fn set_state(&mut self, state: SmokeState<D>) -> Result<(), FluidError> {
        let velocity = self.gas.flow.checked_velocity(state.velocity)?;
        let grid = self.grid();
        check_cell_field("density", &state.density, grid)?;
        check_cell_field("temperature", &state.temperature, grid)?;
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
        self.gas.flow.restore(velocity, &state.pressure)?;
        self.gas.smoke = state.density;
        self.gas.temperature = state.temperature;
        Ok(())
    }

    /// The largest step the CFL condition allows, for CFL number `cfl`
    /// ([`Flow::stable_dt`](crate::Flow::stable_dt)), with buoyancy's
    /// acceleration bounded by the smokiest and hottest gas so that gas at
    /// rest does not take an unbounded first step. Infinite for gas at rest
    /// with no forces.
    pub fn max_stable_dt(&self, cfl: f64) -> f64 {
        let gas = &self.gas;
        let b = &gas.parameters.buoyancy;
        let g = b.gravity.iter().map(|v| v * v).sum::<f64>().sqrt();
        let max_smoke = f64::from(gas.smoke.max_abs()).max(gas.source_smoke());
        let ambient = b.ambient_temperature;
        let hottest = gas
            .temperature
            .as_slice()
            .iter()
            .fold(0.0f64, |m, t| m.max((f64::from(*t) - ambient).abs()))
            .max(gas.source_heat());
        let acceleration = g * (b.smoke_weight * max_smoke + b.thermal_expansion * hottest);
        let speed = gas.flow.velocity().max_speed().max(gas.source_speed());
        gas.flow.stable_dt(cfl, speed, acceleration)
    }

    /// Advances the gas by `dt` seconds: [`Smoke::advect_and_force`], then
    /// [`Smoke::project`].
    pub fn step(&mut self, dt: f64) -> Result<StepReport, FluidError> {
        timed_step(
            || {
                self.advect_and_force(dt)?;
                self.project(dt)
            },
            |report| &mut report.seconds,
        )
    }

    /// The sources, then advection of velocity, smoke and temperature by the
    /// velocity of time n, then vorticity confinement and buoyancy.
    pub fn advect_and_force(&mut self, dt: f64) -> Result<(), FluidError> {
        crate::error::check("dt", dt, |v| v > 0.0, "the time step must be positive")?;
        let gas = &mut self.gas;
        gas.hold_sources();
        gas.blow_sources();
        gas.advect_velocity(dt);
        gas.advect_scalars(dt);
        gas.flow.finish_advection();
        gas.apply_forces(dt);
        gas.blow_sources();
        Ok(())
    }

    /// The pressure projection; obstacles then hold no smoke and stay at the
    /// ambient temperature.
    pub fn project(&mut self, dt: f64) -> Result<StepReport, FluidError> {
        let projected = self.gas.flow.project(dt, None, None)?;
        self.clear_solids();
        Ok(StepReport {
            dt,
            projection: projected.report,
            max_speed: self.velocity().max_speed(),
            seconds: projected.seconds,
            projection_seconds: projected.seconds,
            coupling_seconds: projected.coupling_seconds,
            coupling: projected.coupling,
        })
    }

    /// Obstacles hold no smoke and stay at ambient temperature.
    fn clear_solids(&mut self) {
        let gas = &mut self.gas;
        let ambient = gas.ambient();
        let solid = gas.flow.solid().as_slice();
        for (c, _) in solid.iter().enumerate().filter(|(_, s)| **s) {
            gas.smoke.as_mut_slice()[c] = 0.0;
            gas.temperature.as_mut_slice()[c] = ambient;
        }
    }
}
