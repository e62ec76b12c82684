//! Fire: gaseous fuel burning in a thin flame front into hot products.
//!
//! The model of Nguyen, Fedkiw and Jensen (2002), "Physically based modeling and
//! animation of fire". A level set `phi`, negative in the gaseous fuel (the blue
//! core) and positive in the hot products, carries the reaction zone. The front
//! moves into the fuel at the flame speed `S` relative to it:
//!
//! ```text
//! phi_t + V_f . grad phi = S (1 - L kappa) |grad phi|     (V_f: the fuel's velocity)
//! ```
//!
//! (`L` an optional Markstein length, `kappa` the front's curvature seen from the
//! fuel), transported by fifth-order WENO (`meltburn_levelset::weno`),
//! and across it mass and momentum balance give the jumps of the normal velocity
//! and of the pressure (their equations 3 and 4):
//!
//! ```text
//! V_h - V_f = (rho_f / rho_h - 1) S,     p_f - p_h = rho_f S^2 (rho_f / rho_h - 1),
//! ```
//!
//! enforced in the projection through the ghost fluid method (the pressure
//! crate's flame front). Each side's velocity is carried to the other through the
//! normal jump (ghost velocities) where the fuel level set and the velocity are
//! advected near the front; away from it the velocity is advected at the grid
//! nodes, as for smoke. Behind the front the products are at `T_max` and cool
//! by radiation, `T_t + u . grad T = -c_T ((T - T_air) / (T_max - T_air))^4`; the
//! fuel keeps its own temperature; the products carry smoke. Buoyancy and
//! vorticity confinement act as for smoke.
//!
//! Fuel comes from kinematic objects that inject it through their surface at a
//! given speed (a Neumann velocity on their faces), and from *divergence bands*:
//! a band level set and a rate field, positive divergence in the pressure solve
//! that pushes new fuel out of the band (how burning solids will feed the fire).

use crate::error::{check, check_cell_field};
use crate::flow::{Flow, Interface, MovingSolids, timed_step};
use crate::gas::Gas;
use crate::obstacles::solid_cells;
use crate::{FluidError, SmokeSource};

mod parameters;
mod sources;

use meltburn_levelset::advection::Layout;
use meltburn_levelset::geometry::curvature;
use meltburn_levelset::reinit::reinitialize;
use meltburn_levelset::shapes::SignedDistance;
use meltburn_levelset::{Array, Grid, MacVelocity};
use meltburn_pressure::{Front, ProjectionReport};
pub use parameters::FireParameters;
use rayon::prelude::*;
pub use sources::{DivergenceBand, FuelSource};
use sources::{PreparedFuelSource, prepare_fuel_source};

/// Everything a fire evolves: enough to continue it exactly.
#[derive(Clone, Debug, PartialEq)]
pub struct FireState<const D: usize> {
    /// Face velocities, m/s.
    pub velocity: MacVelocity<D>,
    /// The fuel level set (negative in the fuel), m.
    pub phi: Array<f32, D>,
    /// Temperature, K.
    pub temperature: Array<f32, D>,
    /// Smoke density.
    pub smoke: Array<f32, D>,
    /// Pressure, Pa.
    pub pressure: Vec<f64>,
    /// Steps taken.
    pub steps: u64,
}

/// What one fire step did.
#[derive(Clone, Debug, PartialEq)]
pub struct FireStep {
    /// The step, s.
    pub dt: f64,
    /// The projection.
    pub projection: ProjectionReport,
    /// Largest speed after the step, m/s.
    pub max_speed: f64,
    /// Volume (area in 2D) of fuel, m^3.
    pub fuel_volume: f64,
    /// Wall-clock seconds of the step.
    pub seconds: f64,
    /// Wall-clock seconds of its projection (assembly included).
    pub projection_seconds: f64,
    /// Wall-clock time of the coupled solid-fluid solve within it (zero
    /// without solids coupled two ways), s.
    pub coupling_seconds: f64,
    /// The coupled solve's report (`None`: no solid is coupled two ways).
    pub coupling: Option<ProjectionReport>,
}

/// A fire: the gas ([`Gas`]) with a flame front in it.
#[derive(Debug)]
pub struct Fire<const D: usize> {
    grid: Grid<D>,
    parameters: FireParameters<D>,
    gas: Gas<D>,
    phi: Array<f32, D>,
    fuel_sources: Vec<PreparedFuelSource<D>>,
    band: Option<DivergenceBand<D>>,
    steps: u64,
    scratch: Scratch<D>,
}

#[derive(Debug)]
struct Scratch<const D: usize> {
    /// The fuel level set while it is advected.
    phi: Array<f32, D>,
    ghost: MacVelocity<D>,
}

/// Half-width of the level set kept by reinitialisation, in cells.
const BAND_CELLS: f64 = 6.0;

/// Faces this close to the front (in cells, at the end of a step) take their
/// velocity from their side's ghost field.
const FRONT_FACES_CELLS: f64 = 3.0;

/// How far from the front (in cells) a side's velocity is carried to the other
/// side: the front faces' back-traces, up to a cell long, stay inside it.
const GHOST_BAND_CELLS: f64 = 5.0;

impl<const D: usize> Fire<D> {
    /// A fire in air at rest: `fuel` (shapes) is fuel at the start, `burnt`
    /// (shapes) are products inside it (an ignition), around `obstacles`, fed by
    /// `fuel_sources`, with `smoke_sources` too. Returns it and how many cells each
    /// obstacle covers.
    pub fn new(
        grid: &Grid<D>,
        parameters: FireParameters<D>,
        fuel: &[&dyn SignedDistance<D>],
        burnt: &[&dyn SignedDistance<D>],
        obstacles: &[&dyn SignedDistance<D>],
        fuel_sources: &[FuelSource<D>],
        smoke_sources: &[SmokeSource<D>],
    ) -> Result<(Self, Vec<usize>), FluidError> {
        parameters.validate()?;
        for s in fuel_sources {
            FuelSource::<D>::check(s.rate)?;
        }
        let mut all: Vec<&dyn SignedDistance<D>> = obstacles.to_vec();
        for s in fuel_sources {
            all.push(s.shape.as_ref());
        }
        let (solid, covered) = solid_cells(grid, &all);
        let covered = covered[..obstacles.len()].to_vec();
        let dx = grid.dx();
        let far = (BAND_CELLS * dx) as f32;
        let mut phi = Array::from_fn_par(grid.cells(), |i| {
            let p = grid.cell_center(i);
            let inside_fuel = fuel
                .iter()
                .map(|s| s.signed_distance(p))
                .fold(f64::INFINITY, f64::min);
            let inside_burnt = burnt
                .iter()
                .map(|s| s.signed_distance(p))
                .fold(f64::INFINITY, f64::min);
            // Fuel minus the burnt ignition regions.
            (inside_fuel.max(-inside_burnt) as f32).min(far)
        });
        reinitialize(&mut phi, grid, BAND_CELLS * dx);
        let prepared: Vec<PreparedFuelSource<D>> = fuel_sources
            .iter()
            .map(|s| prepare_fuel_source(grid, &solid, s))
            .collect();
        if let Some(index) = prepared.iter().position(|s| s.faces.is_empty()) {
            return Err(FluidError::EmptySource {
                what: "fuel source",
                index,
            });
        }
        let ambient = parameters.gas.buoyancy.ambient_temperature as f32;
        let fuel_t = parameters.fuel_temperature as f32;
        let temperature =
            Array::from_fn_par(
                grid.cells(),
                |i| if phi[i] < 0.0 { fuel_t } else { ambient },
            );
        let mut gas = Gas::new(
            grid,
            parameters.gas.clone(),
            parameters.fuel_density,
            solid,
            Some(Interface::Front(front(&parameters, &phi))),
            smoke_sources,
            temperature,
        )?;
        // The fuel leaves the sources through their faces at their rate.
        gas.flow.set_moving_faces(
            prepared
                .iter()
                .flat_map(|s| s.faces.iter().copied())
                .collect(),
        );
        let fire = Self {
            grid: grid.clone(),
            gas,
            scratch: Scratch {
                phi: Array::new(grid.cells(), 0.0),
                ghost: MacVelocity::zeros(grid),
            },
            phi,
            fuel_sources: prepared,
            band: None,
            steps: 0,
            parameters,
        };
        Ok((fire, covered))
    }

    /// The grid.
    pub fn grid(&self) -> &Grid<D> {
        &self.grid
    }

    /// The parameters.
    pub fn parameters(&self) -> &FireParameters<D> {
        &self.parameters
    }

    /// Face velocities, m/s.
    pub fn velocity(&self) -> &MacVelocity<D> {
        self.gas.flow.velocity()
    }

    /// The fuel level set, negative in the fuel, m.
    pub fn phi(&self) -> &Array<f32, D> {
        &self.phi
    }

    /// Temperature, K.
    pub fn temperature(&self) -> &Array<f32, D> {
        &self.gas.temperature
    }

    /// Smoke density.
    pub fn smoke(&self) -> &Array<f32, D> {
        &self.gas.smoke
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

    /// Pressure of the last projection, Pa.
    pub fn pressure(&self) -> &[f64] {
        self.gas.flow.pressure()
    }

    /// Sets the solids moving through the fire over the next step
    /// ([`crate::Flow::set_moving_solids`]).
    pub fn set_moving_solids(&mut self, moving: Option<MovingSolids<D>>) -> Result<(), FluidError> {
        self.gas.flow.set_moving_solids(moving)
    }

    /// Cells inside obstacles and fuel sources.
    pub fn solid(&self) -> &Array<bool, D> {
        self.gas.flow.solid()
    }

    /// The flame's emission, `((T - T_air) / (T_max - T_air))^4` in `[0, 1]`: what
    /// a renderer lights the fire with.
    pub fn emission(&self) -> Array<f32, D> {
        let (air, max) = (
            self.parameters.gas.buoyancy.ambient_temperature,
            self.parameters.max_temperature,
        );
        let temperature = &self.gas.temperature;
        Array::from_fn_par(self.grid.cells(), |i| {
            (((f64::from(temperature[i]) - air) / (max - air))
                .clamp(0.0, 1.0)
                .powi(4)) as f32
        })
    }

    /// Sets (or, with `None`, removes) the band that makes new fuel by divergence.
    pub fn set_divergence_band(
        &mut self,
        band: Option<DivergenceBand<D>>,
    ) -> Result<(), FluidError> {
        if let Some(b) = &band {
            check_cell_field("divergence band", &b.band, &self.grid)?;
            check_cell_field("divergence rate", &b.rate, &self.grid)?;
            if b.rate.as_slice().iter().any(|r| *r < 0.0) {
                return Err(FluidError::Parameter {
                    name: "divergence rate",
                    value: f64::from(b.rate.as_slice().iter().copied().fold(0.0, f32::min)),
                    requirement: "must not be negative: bands make gas",
                });
            }
        }
        self.band = band;
        Ok(())
    }

    /// Volume (area in 2D) of fuel, m^3.
    pub fn fuel_volume(&self) -> f64 {
        meltburn_levelset::measure::negative_measure(&self.phi, &self.grid)
    }

    /// The largest stable step ([`Flow::stable_dt`](crate::Flow::stable_dt)):
    /// the fastest speed is `|u|_max + (rho_f/rho_h) S` or a source's, and the
    /// acceleration that of the hottest gas's buoyancy.
    pub fn max_stable_dt(&self, cfl: f64) -> f64 {
        let p = &self.parameters;
        let b = &p.gas.buoyancy;
        let g = b.gravity.iter().map(|v| v * v).sum::<f64>().sqrt();
        let acceleration = g
            * (b.smoke_weight * p.smoke_yield.max(f64::from(self.gas.smoke.max_abs()))
                + b.thermal_expansion * (p.max_temperature - b.ambient_temperature));
        let mut speed =
            self.velocity().max_speed() + p.fuel_density / p.burnt_density * p.flame_speed;
        for s in &self.fuel_sources {
            speed = speed.max(
                s.faces
                    .iter()
                    .map(|f| f64::from(f.2.abs()))
                    .fold(0.0, f64::max),
            );
        }
        self.gas.flow.stable_dt(cfl, speed, acceleration)
    }

    /// A copy of the evolving state.
    pub fn state(&self) -> FireState<D> {
        FireState {
            velocity: self.velocity().clone(),
            phi: self.phi.clone(),
            temperature: self.gas.temperature.clone(),
            smoke: self.gas.smoke.clone(),
            pressure: self.pressure().to_vec(),
            steps: self.steps,
        }
    }

    /// Replaces the evolving state, after checking shapes and values.
    pub fn set_state(&mut self, state: FireState<D>) -> Result<(), FluidError> {
        let velocity = self.gas.flow.checked_velocity(state.velocity)?;
        check_cell_field("fuel level set", &state.phi, &self.grid)?;
        check_cell_field("temperature", &state.temperature, &self.grid)?;
        check_cell_field("smoke", &state.smoke, &self.grid)?;
        self.gas.flow.restore(velocity, &state.pressure)?;
        self.phi = state.phi;
        self.gas.temperature = state.temperature;
        self.gas.smoke = state.smoke;
        self.steps = state.steps;
        Ok(())
    }

    /// Advances the fire by `dt` seconds: [`Fire::advect_and_force`], then
    /// [`Fire::project`].
    pub fn step(&mut self, dt: f64) -> Result<FireStep, FluidError> {
        timed_step(
            || {
                self.advect_and_force(dt)?;
                self.project(dt)
            },
            |report| &mut report.seconds,
        )
    }

    /// The fuel level set moved with the fuel and burnt into it at `S`; the
    /// gas advected (near the front each velocity face from its own side's
    /// ghost field); the fuel's and products' temperatures and smoke; buoyancy
    /// and vorticity confinement.
    pub fn advect_and_force(&mut self, dt: f64) -> Result<(), FluidError> {
        check("dt", dt, |v| v > 0.0, "the time step must be positive")?;
        self.add_fuel_and_smoke();
        // The fuel level set moves with the fuel and burns into it at S.
        let jump = self.parameters.velocity_jump() as f32;
        if jump != 0.0 {
            self.ghost_velocity(true);
        } else {
            self.scratch.ghost.clone_from(self.gas.flow.velocity());
        }
        self.scratch.phi.clone_from(&self.phi);
        meltburn_levelset::weno::advect_weno_band(
            &mut self.scratch.phi,
            &self.grid,
            &self.scratch.ghost,
            dt,
            0.5,
            (BAND_CELLS * self.grid.dx()) as f32,
        );
        self.burn(dt);
        // The velocity; near the front each face then takes the value carried by
        // the ghost field of the side it is on at the end of the step.
        self.gas.advect_velocity(dt);
        if jump != 0.0 {
            for fuel_side in [true, false] {
                self.ghost_velocity(fuel_side);
                let ghost = &self.scratch.ghost;
                let next_phi = &self.scratch.phi;
                let band = FRONT_FACES_CELLS * self.grid.dx();
                let grid = &self.grid;
                for a in 0..D {
                    let layout = Layout::faces(a);
                    self.gas
                        .flow
                        .advected_mut()
                        .component_mut(a)
                        .par_update(|face, value| {
                            let (below, above) = beside_face(next_phi, a, face);
                            let side = 0.5 * (below + above);
                            if side.abs() < band && (side < 0.0) == fuel_side {
                                let x = grid.face_center(a, face);
                                let back = meltburn_levelset::advection::trace(ghost, x, dt);
                                let c = grid.index_coordinate(back, layout.offset);
                                *value = meltburn_levelset::sample::linear(
                                    ghost.component(a),
                                    c,
                                    layout.boundary,
                                );
                            }
                        });
                }
            }
        }
        std::mem::swap(&mut self.phi, &mut self.scratch.phi);
        // Temperature and smoke ride the flow.
        self.gas.advect_scalars(dt);
        self.gas.flow.finish_advection();
        self.steps += 1;
        if self
            .steps
            .is_multiple_of(self.parameters.reinitialize_every)
        {
            reinitialize(&mut self.phi, &self.grid, BAND_CELLS * self.grid.dx());
        }
        self.add_fuel_and_smoke();
        self.combust(dt);
        self.gas.apply_forces(dt);
        Ok(())
    }

    /// The projection with the front's jumps, the sources' injection and the
    /// bands' divergence.
    pub fn project(&mut self, dt: f64) -> Result<FireStep, FluidError> {
        let source = self.band.as_ref().map(|b| {
            Array::from_fn_par(self.grid.cells(), |i| {
                if b.band[i] < 0.0 { b.rate[i] } else { 0.0 }
            })
        });
        let front = front(&self.parameters, &self.phi);
        let projected =
            self.gas
                .flow
                .project(dt, Some(Interface::Front(front)), source.as_ref())?;
        Ok(FireStep {
            dt,
            projection: projected.report,
            max_speed: self.velocity().max_speed(),
            fuel_volume: self.fuel_volume(),
            seconds: projected.seconds,
            projection_seconds: projected.seconds,
            coupling_seconds: projected.coupling_seconds,
            coupling: projected.coupling,
        })
    }

    /// `scratch.phi += S (1 - L kappa) dt`: the front burning into the fuel
    /// (the advected level set is a distance, `|grad phi| = 1`, near the front).
    fn burn(&mut self, dt: f64) {
        let p = &self.parameters;
        let far = (BAND_CELLS * self.grid.dx()) as f32;
        let burn = p.flame_speed * dt;
        if p.markstein_length == 0.0 {
            let burn = burn as f32;
            self.scratch
                .phi
                .as_mut_slice()
                .par_iter_mut()
                .for_each(|phi| *phi = (*phi + burn).min(far));
            return;
        }
        // The curvature of the level set is that of the front seen from the
        // products; the fuel's is its negative.
        let (grid, phi) = (&self.grid, &self.phi);
        let (length, near) = (p.markstein_length, FRONT_FACES_CELLS * grid.dx());
        let limit = 1.0 / grid.dx();
        self.scratch.phi.par_update(|index, value| {
            let mut speed = 1.0;
            if f64::from(phi[index]).abs() < near {
                let kappa_fuel = -curvature(phi, grid, index).clamp(-limit, limit);
                speed = (1.0 - length * kappa_fuel).max(0.0);
            }
            *value = (*value + (burn * speed) as f32).min(far);
        });
    }

    /// Fuel sources and bands keep their cells full of fuel; smoke sources as for smoke.
    fn add_fuel_and_smoke(&mut self) {
        for s in &self.fuel_sources {
            for (phi, source) in self.phi.as_mut_slice().iter_mut().zip(s.phi.as_slice()) {
                *phi = phi.min(*source);
            }
        }
        if let Some(b) = &self.band {
            for (phi, band) in self.phi.as_mut_slice().iter_mut().zip(b.band.as_slice()) {
                *phi = phi.min(*band);
            }
        }
        self.gas.hold_sources();
        for (phi, solid) in self
            .phi
            .as_mut_slice()
            .iter_mut()
            .zip(self.gas.flow.solid().as_slice())
        {
            if *solid {
                *phi = phi.max(0.0);
            }
        }
    }

    /// The fuel keeps its temperature; the products just behind the front are at
    /// `T_max` and carry smoke; everything hotter than the air cools by radiation.
    fn combust(&mut self, dt: f64) {
        let p = &self.parameters;
        let (air, max) = (p.gas.buoyancy.ambient_temperature, p.max_temperature);
        let (fuel_t, max32, yield_) = (p.fuel_temperature as f32, max as f32, p.smoke_yield as f32);
        let (cooling, dx) = (p.cooling, self.grid.dx() as f32);
        let phi = &self.phi;
        let gas = &mut self.gas;
        let solid = gas.flow.solid();
        gas.smoke
            .as_mut_slice()
            .par_iter_mut()
            .zip(phi.as_slice().par_iter())
            .for_each(|(s, f)| {
                if (0.0..dx).contains(f) {
                    *s = s.max(yield_);
                }
            });
        gas.temperature.par_update(|i, t| {
            if solid[i] {
                *t = air as f32;
            } else if phi[i] < 0.0 {
                *t = fuel_t;
            } else if phi[i] < dx {
                *t = t.max(max32);
            } else if f64::from(*t) > air {
                // Radiative cooling, integrated exactly over the step:
                // dT/dt = -c ((T - air)/(max - air))^4.
                let theta = (f64::from(*t) - air) / (max - air);
                let k = cooling * dt / (max - air);
                let next = theta / (1.0 + 3.0 * k * theta.powi(3)).cbrt();
                *t = (air + next * (max - air)) as f32;
            }
        });
    }

    /// `scratch.ghost`: the velocity of one side of the front carried to the other
    /// by the normal jump, `u_fuel = u_burnt - [V] n` (n toward the products).
    fn ghost_velocity(&mut self, fuel_side: bool) {
        let jump = self.parameters.velocity_jump();
        let grid = &self.grid;
        let phi = &self.phi;
        let band = GHOST_BAND_CELLS * grid.dx();
        self.scratch.ghost.clone_from(self.gas.flow.velocity());
        for a in 0..D {
            self.scratch.ghost.component_mut(a).par_update(|face, u| {
                let (below, above) = beside_face(phi, a, face);
                let here = 0.5 * (below + above);
                if here.abs() >= band || (here < 0.0) == fuel_side {
                    return;
                }
                // The face is on the other side: carry its velocity across.
                let normal = ((above - below) / grid.dx()).clamp(-1.0, 1.0);
                let correction = (jump * normal) as f32;
                *u += if fuel_side { -correction } else { correction };
            });
        }
    }
}

/// `phi` in the cells below and above face `face` normal to `axis` (the nearest
/// cell for a face on the domain's side): the face's value is their mean and
/// the level set's derivative along `axis` their difference over `dx`.
#[inline]
fn beside_face<const D: usize>(phi: &Array<f32, D>, axis: usize, face: [usize; D]) -> (f64, f64) {
    let cells = phi.shape()[axis];
    let mut below = face;
    below[axis] = face[axis].saturating_sub(1);
    let mut above = face;
    above[axis] = face[axis].min(cells - 1);
    (f64::from(phi[below]), f64::from(phi[above]))
}

/// The flame front of `phi` with the jumps of the fire's parameters `p`.
fn front<'a, const D: usize>(p: &FireParameters<D>, phi: &'a Array<f32, D>) -> Front<'a, D> {
    Front {
        phi,
        pressure_jump: p.pressure_jump(),
        velocity_jump: p.velocity_jump(),
        fuel_density: p.fuel_density,
        burnt_density: p.burnt_density,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use meltburn_levelset::shapes::{Cuboid, Sphere};
    use std::sync::Arc;

    fn grid() -> Grid<2> {
        Grid::new([0.0; 2], [1.0; 2], [16, 16]).unwrap()
    }

    fn build(p: FireParameters<2>, sources: &[FuelSource<2>]) -> Result<Fire<2>, FluidError> {
        let fuel = Sphere::new([0.5, 0.5], 0.2).unwrap();
        Fire::new(&grid(), p, &[&fuel], &[], &[], sources, &[]).map(|f| f.0)
    }

    fn burner(rate: f64) -> FuelSource<2> {
        FuelSource {
            shape: Arc::new(Cuboid::new([0.4, -1.0], [0.6, 0.1]).unwrap()),
            rate,
            direction: None,
        }
    }

    type Spoil = fn(&mut FireParameters<2>);

    #[test]
    fn bad_parameters_are_refused_with_their_names() {
        let typical = FireParameters::typical([0.0, -9.81]);
        let cases: [(&str, Spoil); 5] = [
            ("flame_speed", |p| p.flame_speed = -0.1),
            ("burnt_density", |p| p.burnt_density = p.fuel_density),
            ("fuel_density", |p| p.fuel_density = f64::NAN),
            ("max_temperature", |p| p.max_temperature = 200.0),
            ("markstein_length", |p| p.markstein_length = f64::INFINITY),
        ];
        for (name, spoil) in cases {
            let mut p = typical.clone();
            spoil(&mut p);
            let error = build(p, &[]).unwrap_err();
            assert!(error.to_string().contains(name), "{name}: {error}");
        }
    }

    #[test]
    fn bad_sources_are_refused() {
        let p = FireParameters::typical([0.0, -9.81]);
        let nan = build(p.clone(), &[burner(f64::NAN)]).unwrap_err();
        assert!(nan.to_string().contains("fuel source rate"), "{nan}");
        let outside = FuelSource {
            shape: Arc::new(Sphere::new([5.0, 5.0], 0.2).unwrap()),
            rate: 1.0,
            direction: None,
        };
        let error = build(p.clone(), &[burner(1.0), outside]).unwrap_err();
        assert_eq!(
            error,
            FluidError::EmptySource {
                what: "fuel source",
                index: 1
            }
        );
        let mut fire = build(p, &[burner(1.0)]).unwrap();
        let band = Array::new(grid().cells(), -1.0);
        let negative = DivergenceBand {
            band: band.clone(),
            rate: Array::new(grid().cells(), -1.0),
        };
        assert!(
            fire.set_divergence_band(Some(negative))
                .unwrap_err()
                .to_string()
                .contains("must not be negative")
        );
        let wrong = DivergenceBand {
            band,
            rate: Array::new([8, 8], 1.0),
        };
        assert!(fire.set_divergence_band(Some(wrong)).is_err());
        assert!(fire.step(f64::NAN).is_err());
    }

    #[test]
    fn a_burner_keeps_its_fuel_and_the_products_are_hot_and_smoky() {
        let p = FireParameters::typical([0.0, -9.81]);
        let mut fire = build(p.clone(), &[burner(1.0)]).unwrap();
        for _ in 0..20 {
            let dt = fire.max_stable_dt(0.5);
            fire.step(dt).unwrap();
        }
        // Fuel stands on the burner; the hottest gas is at T_max, fuel at its own.
        assert!(fire.phi()[[8, 2]] < 0.0);
        let hottest = fire
            .temperature()
            .as_slice()
            .iter()
            .copied()
            .fold(0.0, f32::max);
        assert!((f64::from(hottest) - p.max_temperature).abs() < 1e-3);
        for (phi, t) in fire
            .phi()
            .as_slice()
            .iter()
            .zip(fire.temperature().as_slice())
        {
            if *phi < 0.0 {
                assert_eq!(f64::from(*t), p.fuel_temperature as f32 as f64);
            }
        }
        assert!(fire.smoke().max_abs() > 0.0);
        let emission = fire.emission();
        assert!(emission.as_slice().iter().all(|e| (0.0..=1.0).contains(e)));
        assert!(emission.max_abs() > 0.99);
        // The state round-trips.
        let state = fire.state();
        let mut copy = build(p, &[burner(1.0)]).unwrap();
        copy.set_state(state.clone()).unwrap();
        assert_eq!(copy.state(), state);
    }

    #[test]
    fn radiative_cooling_follows_its_exact_solution() {
        // dtheta/dt = -k theta^4 with k = c_T / (T_max - T_air): theta(t) =
        // theta0 / (1 + 3 k theta0^3 t)^(1/3), for any number of steps.
        let mut p = FireParameters::typical([0.0, 0.0]);
        p.smoke_yield = 0.0;
        let grid = grid();
        let (mut fire, _) = Fire::new(&grid, p.clone(), &[], &[], &[], &[], &[]).unwrap();
        let air = p.gas.buoyancy.ambient_temperature;
        let mut state = fire.state();
        state.temperature = Array::new(grid.cells(), p.max_temperature as f32);
        fire.set_state(state).unwrap();
        for _ in 0..10 {
            fire.step(0.01).unwrap();
        }
        let k = p.cooling / (p.max_temperature - air);
        let theta = 1.0 / (1.0 + 3.0 * k * 0.1f64).cbrt();
        let expected = air + theta * (p.max_temperature - air);
        let t = f64::from(fire.temperature()[[8, 8]]);
        assert!(
            (t - expected).abs() < 1e-3 * expected,
            "{t} K, expected {expected} K"
        );
    }
}
