//! Free-surface liquid: the particle level set on a MAC grid.
//!
//! After Enright, Marschner and Fedkiw (2002) and Foster and Fedkiw (2001). The
//! liquid is `phi < 0` of a particle level set; one step:
//!
//! 1. sources add liquid (`phi = min(phi, phi_source)`) and set their velocity;
//! 2. the velocity (extrapolated into the air) advects itself, the level set and
//!    its marker particles; gravity;
//! 3. the projection with the second-order ghost fluid condition `p = 0` on the
//!    free surface (Gibou et al. 2002) and Neumann faces at obstacles; the new
//!    velocity is extrapolated a few cells into the air;
//! 4. the particles correct the level set; periodically it is reinitialised and
//!    the band reseeded, and inside particles that escaped beyond the band
//!    become droplets;
//!    droplets fly ballistically and rejoin where they land in the liquid;
//! 5. with volume control, the volume's error at the end of the step sets
//!    the divergence the next projection gives the liquid
//!    ([`volume_control`]).
//!
//! These are the stages [`Liquid::advect_and_force`], [`Liquid::project`] and
//! [`Liquid::correct_and_reseed`], in the order of Losasso et al. 2006,
//! section VIII: the correction comes last, after the projection, so that
//! liquid released into the particle level set by other parts of the world
//! (melting) is corrected with it.

mod droplets;
mod melt;
mod surface;
pub mod temperature;
pub mod volume_control;

pub use droplets::Droplets;
pub use surface::{LiquidSurface, SurfaceParameters};
pub use temperature::LiquidTemperature;
pub use volume_control::VolumeControl;

use crate::FluidError;
use crate::error::{at_least_one, check, check_cell_field};
use crate::flow::{Flow, FlowSettings, Interface, MovingSolids, timed_step};
use crate::obstacles::solid_cells;
use meltburn_levelset::advection::{AdvectionScheme, AdvectionScratch};
use meltburn_levelset::particle_level_set::{LevelSetScheme, ParticleParameters, Particles};
use meltburn_levelset::shapes::SignedDistance;
use meltburn_levelset::{Array, Grid, MacVelocity};
use meltburn_pressure::{ProjectionReport, SolverKind, Tolerance, Wall};
use std::sync::Arc;

/// Droplets' values as [`Liquid::inject_droplets`] and a saved state must
/// give them: as many velocities and radii as positions, all finite, each
/// radius positive and at most a cell (more liquid than that belongs in the
/// level set) unless `any_size` (melt droplets carry what they melted).
fn check_droplets<const D: usize>(
    grid: &Grid<D>,
    positions: &[[f64; D]],
    velocities: &[[f64; D]],
    radii: &[f32],
    any_size: bool,
) -> Result<(), FluidError> {
    if positions.len() != velocities.len() || positions.len() != radii.len() {
        return Err(FluidError::Parameter {
            name: "droplets",
            value: positions.len() as f64,
            requirement: "need as many velocities and radii as positions",
        });
    }
    let finite = positions
        .iter()
        .chain(velocities)
        .all(|p| p.iter().all(|v| v.is_finite()));
    if !finite || radii.iter().any(|r| !r.is_finite()) {
        return Err(FluidError::NonFinite(
            "a droplet's position, velocity or radius",
        ));
    }
    if let Some(r) = radii
        .iter()
        .find(|r| !(**r > 0.0 && (any_size || f64::from(**r) <= grid.dx())))
    {
        return Err(FluidError::Relation {
            name: "droplet radius",
            message: format!(
                "must be positive and at most a cell ({} m), got {r} m: add more liquid \
                 than that as a shape (add_liquid)",
                grid.dx()
            ),
        });
    }
    Ok(())
}

/// The liquid's physics and numerics.
#[derive(Clone, Debug, PartialEq)]
pub struct LiquidParameters<const D: usize> {
    /// Gravity, m/s^2.
    pub gravity: [f64; D],
    /// Density, kg/m^3.
    pub density: f64,
    /// Velocity advection.
    pub advection: AdvectionScheme,
    /// Level set transport.
    pub level_set: LevelSetScheme,
    /// Marker particles.
    pub particles: ParticleParameters,
    /// Steps between reinitialisations (with reseeding).
    pub reinitialize_every: u64,
    /// Cells into the air the velocity is extrapolated.
    pub extrapolation_layers: usize,
    /// Sides of the domain.
    pub walls: [[Wall; 2]; D],
    /// Pressure solver.
    pub solver: SolverKind,
    /// When the pressure solve stops.
    pub tolerance: Tolerance,
    /// Whether the liquid's volume error feeds back into the projection
    /// ([`volume_control`]).
    pub volume_control: bool,
}

impl<const D: usize> LiquidParameters<D> {
    /// Water under `gravity` in a closed tank.
    pub fn water(gravity: [f64; D]) -> Self {
        Self {
            gravity,
            density: 1000.0,
            advection: AdvectionScheme::MacCormack,
            level_set: LevelSetScheme::Weno5,
            particles: ParticleParameters::enright::<D>(),
            reinitialize_every: 5,
            extrapolation_layers: 4,
            walls: [[Wall::Closed; 2]; D],
            solver: SolverKind::Mgpcg,
            tolerance: Tolerance::default(),
            volume_control: true,
        }
    }

    /// The numerics of the liquid's surface.
    pub fn surface(&self) -> SurfaceParameters {
        SurfaceParameters {
            level_set: self.level_set,
            particles: self.particles,
            reinitialize_every: self.reinitialize_every,
        }
    }

    /// Checks values for range and finiteness: the one definition of what a
    /// liquid's parameters may be.
    pub fn validate(&self) -> Result<(), FluidError> {
        for g in self.gravity {
            check("gravity", g, |_| true, "must be finite")?;
        }
        check(
            "density",
            self.density,
            |v| v > 0.0,
            "must be positive (kg/m^3)",
        )?;
        surface::check_particles(&self.particles)?;
        at_least_one(
            "reinitialize_every",
            self.reinitialize_every,
            "must be at least 1",
        )
    }
}

/// A region that fills with liquid and pushes it at a velocity.
#[derive(Clone, Debug)]
pub struct LiquidSource<const D: usize> {
    /// Where.
    pub shape: Arc<dyn SignedDistance<D>>,
    /// Velocity of the liquid it makes, m/s.
    pub velocity: [f64; D],
    /// Temperature of the liquid it makes, K (`None`: the ambient one),
    /// where the liquid carries a temperature
    /// ([`Liquid::carry_temperature`]).
    pub temperature: Option<f64>,
}

/// Everything a liquid simulation evolves: enough to continue it exactly.
#[derive(Clone, Debug, PartialEq)]
pub struct LiquidState<const D: usize> {
    /// Face velocities, m/s.
    pub velocity: MacVelocity<D>,
    /// The level set, m.
    pub phi: Array<f32, D>,
    /// Marker particles.
    pub particles: Particles<D>,
    /// Droplets.
    pub droplets: Droplets<D>,
    /// Melt droplets (liquid melted from solids, in flight).
    pub melt: Droplets<D>,
    /// Pressure per cell, Pa.
    pub pressure: Vec<f64>,
    /// Steps taken (they time the reinitialisations).
    pub steps: u64,
    /// Reseedings done (they key the particles' random draws).
    pub reseeds: u64,
    /// The volume the liquid should hold, its error and its summed errors.
    pub volume_control: VolumeControl,
    /// Its temperature per cell, K, if it carries one.
    pub temperature: Option<Array<f32, D>>,
}

/// What one liquid step did.
#[derive(Clone, Debug, PartialEq)]
pub struct LiquidStep {
    /// The step, s.
    pub dt: f64,
    /// The projection.
    pub projection: ProjectionReport,
    /// Largest speed after the step, m/s.
    pub max_speed: f64,
    /// Marker particles after the step.
    pub particles: usize,
    /// Droplets after the step.
    pub droplets: usize,
    /// Wall-clock seconds of the step.
    pub seconds: f64,
    /// Wall-clock seconds of the projection.
    pub projection_seconds: f64,
    /// Wall-clock time of the coupled solid-fluid solve within it (zero
    /// without solids coupled two ways), s.
    pub coupling_seconds: f64,
    /// The coupled solve's report (`None`: no solid is coupled two ways).
    pub coupling: Option<ProjectionReport>,
}

/// A liquid simulation.
#[derive(Debug)]
pub struct Liquid<const D: usize> {
    grid: Grid<D>,
    parameters: LiquidParameters<D>,
    flow: Flow<D>,
    surface: LiquidSurface<D>,
    solid_distance: Array<f32, D>,
    sources: Vec<PreparedSource<D>>,
    /// Work arrays of the velocity's advection.
    advection: AdvectionScratch<D>,
    /// What the liquid should hold.
    control: VolumeControl,
    /// The faces of the open walls ([`open_wall_faces`]).
    open_faces: Vec<OpenFace<D>>,
    /// Its temperature, if it carries one ([`Liquid::carry_temperature`]).
    temperature: Option<LiquidTemperature<D>>,
}

/// A face of an open wall: its axis, its flat index among that axis's
/// faces, the cell behind it, and the sign that makes its velocity outward.
type OpenFace<const D: usize> = (usize, usize, [usize; D], f64);

/// The faces of the sides of `grid` that `walls` leaves open.
fn open_wall_faces<const D: usize>(grid: &Grid<D>, walls: &[[Wall; 2]; D]) -> Vec<OpenFace<D>> {
    let shape = grid.cells();
    let mut faces = Vec::new();
    for (a, sides) in walls.iter().enumerate() {
        let open = sides.map(|w| w == Wall::Open);
        if !open[0] && !open[1] {
            continue;
        }
        let face_shape = grid.face_shape(a);
        let strides = meltburn_levelset::array::strides_of(face_shape);
        for f in 0..face_shape.iter().product() {
            let face = meltburn_levelset::array::unravel(f, &face_shape, &strides);
            if face[a] == 0 && open[0] {
                faces.push((a, f, face, -1.0));
            } else if face[a] == shape[a] && open[1] {
                let mut cell = face;
                cell[a] -= 1;
                faces.push((a, f, cell, 1.0));
            }
        }
    }
    faces
}

#[derive(Debug)]
struct PreparedSource<const D: usize> {
    /// The source's signed distance per cell.
    phi: Array<f32, D>,
    /// Faces inside it.
    faces: [Vec<usize>; D],
    /// The faces between its cells and the others: axis and the sign that
    /// makes the velocity there outward.
    rim: Vec<(usize, f64)>,
    velocity: [f32; D],
    temperature: Option<f32>,
}

impl<const D: usize> PreparedSource<D> {
    /// The liquid it sends out over `dt`, m^3: its velocity's outward
    /// flux through its rim (the rate a nozzle of that section pours at).
    fn inflow(&self, grid: &Grid<D>, dt: f64) -> f64 {
        let area = grid.dx().powi(D as i32 - 1);
        self.rim
            .iter()
            .map(|&(a, outward)| (outward * f64::from(self.velocity[a])).max(0.0))
            .sum::<f64>()
            * area
            * dt
    }
}

/// The faces between the cells inside `phi < 0` and those outside, each
/// as its axis and the sign that makes its velocity point out of the
/// inside.
fn rim_of<const D: usize>(grid: &Grid<D>, phi: &Array<f32, D>) -> Vec<(usize, f64)> {
    let cells = grid.cells();
    let mut rim = Vec::new();
    for a in 0..D {
        let shape = grid.face_shape(a);
        let strides = meltburn_levelset::array::strides_of(shape);
        for f in 0..shape.iter().product() {
            let face = meltburn_levelset::array::unravel(f, &shape, &strides);
            if face[a] == 0 || face[a] == cells[a] {
                continue;
            }
            let mut below = face;
            below[a] -= 1;
            match (phi[below] < 0.0, phi[face] < 0.0) {
                (true, false) => rim.push((a, 1.0)),
                (false, true) => rim.push((a, -1.0)),
                _ => {}
            }
        }
    }
    rim
}

impl<const D: usize> Liquid<D> {
    /// Liquid at rest filling `initial` (a union of shapes), around `obstacles`,
    /// fed by `sources`. `solid_distance` is the signed distance to the obstacles
    /// per cell (for the droplets' collisions). Returns the solver and how many
    /// cells each obstacle covers.
    pub fn new(
        grid: &Grid<D>,
        parameters: LiquidParameters<D>,
        initial: &[&dyn SignedDistance<D>],
        obstacles: &[&dyn SignedDistance<D>],
        solid_distance: Array<f32, D>,
        sources: &[LiquidSource<D>],
    ) -> Result<(Self, Vec<usize>), FluidError> {
        parameters.validate()?;
        let (solid, covered) = solid_cells(grid, obstacles);
        let far = (grid.upper()[0] - grid.lower()[0]) as f32 + 1.0;
        let phi = Array::from_fn_par(grid.cells(), |i| {
            let p = grid.cell_center(i);
            initial
                .iter()
                .map(|s| s.signed_distance(p) as f32)
                .fold(far, f32::min)
        });
        let sources = sources
            .iter()
            .map(|s| {
                for v in s.velocity {
                    check("liquid source velocity", v, |_| true, "must be finite")?;
                }
                if let Some(t) = s.temperature {
                    check(
                        "liquid source temperature",
                        t,
                        |t| t > 0.0,
                        "must be a positive temperature in K",
                    )?;
                }
                let phi = Array::from_fn_par(grid.cells(), |i| {
                    s.shape.signed_distance(grid.cell_center(i)) as f32
                });
                Ok(PreparedSource {
                    rim: rim_of(grid, &phi),
                    phi,
                    faces: std::array::from_fn(|a| {
                        let shape = grid.face_shape(a);
                        let strides = meltburn_levelset::array::strides_of(shape);
                        (0..shape.iter().product())
                            .filter(|&f| {
                                s.shape.contains(grid.face_center(
                                    a,
                                    meltburn_levelset::array::unravel(f, &shape, &strides),
                                ))
                            })
                            .collect()
                    }),
                    velocity: s.velocity.map(|v| v as f32),
                    temperature: s.temperature.map(|t| t as f32),
                })
            })
            .collect::<Result<Vec<_>, FluidError>>()?;
        let surface = LiquidSurface::beside_air(
            grid,
            phi,
            parameters.surface(),
            parameters.walls.map(|sides| sides.map(|w| w == Wall::Open)),
        )?;
        let settings = FlowSettings {
            walls: parameters.walls,
            density: parameters.density,
            solver: parameters.solver,
            tolerance: parameters.tolerance,
        };
        let flow = Flow::new(
            grid,
            settings,
            solid,
            Some(Interface::FreeSurface(surface.phi())),
        )?;
        let open_faces = open_wall_faces(grid, &parameters.walls);
        let mut liquid = Self {
            grid: grid.clone(),
            flow,
            surface,
            solid_distance,
            sources,
            advection: AdvectionScratch::new(grid.face_shape(0)),
            parameters,
            control: VolumeControl::new(0.0),
            open_faces,
            temperature: None,
        };
        liquid.control = VolumeControl::new(liquid.volume());
        Ok((liquid, covered))
    }

    /// The grid.
    pub fn grid(&self) -> &Grid<D> {
        &self.grid
    }

    /// The parameters.
    pub fn parameters(&self) -> &LiquidParameters<D> {
        &self.parameters
    }

    /// Face velocities, m/s (extrapolated into the air).
    pub fn velocity(&self) -> &MacVelocity<D> {
        self.flow.velocity()
    }

    /// The liquid's level set, negative inside, m.
    pub fn phi(&self) -> &Array<f32, D> {
        self.surface.phi()
    }

    /// The marker particles.
    pub fn particles(&self) -> &Particles<D> {
        self.surface.particles()
    }

    /// The droplets.
    pub fn droplets(&self) -> &Droplets<D> {
        self.surface.droplets()
    }

    /// The surface: the particle level set and its droplets.
    pub fn surface(&self) -> &LiquidSurface<D> {
        &self.surface
    }

    /// Adds droplets (liquid from elsewhere: melting, sprays).
    pub fn inject_droplets(
        &mut self,
        positions: &[[f64; D]],
        velocities: &[[f64; D]],
        radii: &[f32],
    ) -> Result<(), FluidError> {
        check_droplets(&self.grid, positions, velocities, radii, false)?;
        let (lower, upper) = (self.grid.lower(), self.grid.upper());
        if let Some(x) = positions
            .iter()
            .find(|x| (0..D).any(|a| !(lower[a]..=upper[a]).contains(&x[a])))
        {
            return Err(FluidError::Relation {
                name: "droplets",
                message: format!("must lie in the domain: one is at {x:?}"),
            });
        }
        self.surface
            .droplets_mut()
            .inject(positions, velocities, radii);
        self.control.give(
            radii
                .iter()
                .map(|r| melt::sphere_volume::<D>(f64::from(*r)))
                .sum(),
        );
        Ok(())
    }

    /// The flow core: velocity, projections, the coupled solve's pressure.
    pub fn flow(&self) -> &Flow<D> {
        &self.flow
    }

    /// The flow core, to restore the coupled solve's initial guess.
    pub fn flow_mut(&mut self) -> &mut Flow<D> {
        &mut self.flow
    }

    /// Pressure per cell of the last projection, Pa.
    pub fn pressure(&self) -> &[f64] {
        self.flow.pressure()
    }

    /// Sets the solids moving through the liquid over the next step
    /// ([`crate::Flow::set_moving_solids`]).
    /// Before the first step, the solids' volume under the surface is
    /// theirs, not the liquid's: the volume the liquid should keep is taken
    /// again with them in place.
    pub fn set_moving_solids(&mut self, moving: Option<MovingSolids<D>>) -> Result<(), FluidError> {
        self.flow.set_moving_solids(moving)?;
        if self.surface.steps() == 0 {
            self.continue_through_solids();
            self.control = VolumeControl::new(self.volume());
        }
        Ok(())
    }

    /// Which cells are inside obstacles.
    pub fn solid(&self) -> &Array<bool, D> {
        self.flow.solid()
    }

    /// The liquid's volume (area in 2D): inside the level set plus the droplets.
    pub fn volume(&self) -> f64 {
        self.surface.volume() - self.volume_in_moving_solids()
    }

    /// The liquid the level set, continued through the moving solids, puts
    /// inside them, m^3: over the cells, the share the solids fill times
    /// the smoothed Heaviside of the centre's `-phi / dx`. A solid holds no
    /// liquid; this is the part of the level set's measure that is the
    /// solids' own submerged volume.
    fn volume_in_moving_solids(&self) -> f64 {
        let Some(fraction) = self.flow.moving_fraction() else {
            return 0.0;
        };
        let dx = self.grid.dx();
        let cell = dx.powi(D as i32);
        fraction
            .as_slice()
            .iter()
            .zip(self.surface.phi().as_slice())
            .filter(|(f, _)| **f > 0.0)
            .map(|(&f, &phi)| {
                let x = (-f64::from(phi) / dx).clamp(-0.5, 0.5);
                f64::from(f) * (x + 0.5) * cell
            })
            .sum()
    }

    /// Continues the level set through the cells the moving solids cover
    /// from the liquid and air around them (each covered cell the mean of
    /// its neighbours, layer by layer inward): the surface runs on through a
    /// floating body as it does beside it, and what the body carries inside
    /// it is never liquid of its own.
    pub fn continue_through_solids(&mut self) {
        let Some(cells) = self.flow.moving_cells() else {
            return;
        };
        // Only the covered cells are visited, layer by layer: the solids are
        // a small part of the grid.
        let mut known: Vec<bool> = cells.as_slice().iter().map(|c| !c).collect();
        let mut unknown: Vec<usize> = (0..known.len()).filter(|&c| !known[c]).collect();
        let phi = self.surface.phi_mut();
        let shape = phi.shape();
        let strides = phi.strides();
        let mut layer: Vec<(usize, f32)> = Vec::new();
        while !unknown.is_empty() {
            layer.clear();
            let values = phi.as_slice();
            for &c in &unknown {
                let index = meltburn_levelset::array::unravel(c, &shape, &strides);
                let (mut sum, mut count) = (0.0f64, 0u32);
                for a in 0..D {
                    if index[a] > 0 && known[c - strides[a]] {
                        sum += f64::from(values[c - strides[a]]);
                        count += 1;
                    }
                    if index[a] + 1 < shape[a] && known[c + strides[a]] {
                        sum += f64::from(values[c + strides[a]]);
                        count += 1;
                    }
                }
                if count > 0 {
                    layer.push((c, (sum / f64::from(count)) as f32));
                }
            }
            if layer.is_empty() {
                break; // solids fill the rest: nothing to continue from
            }
            let values = phi.as_mut_slice();
            for &(c, v) in &layer {
                values[c] = v;
                known[c] = true;
            }
            unknown.retain(|&c| !known[c]);
        }
    }

    /// The largest step the CFL condition allows
    /// ([`Flow::stable_dt`](crate::Flow::stable_dt)) for the fastest of the
    /// liquid, its droplets and its sources, with `5 |g|` bounding the speed
    /// gravity adds within a step.
    pub fn max_stable_dt(&self, cfl: f64) -> f64 {
        let g = self
            .parameters
            .gravity
            .iter()
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt();
        let mut speed = self.flow.velocity().max_speed();
        for v in &self.surface.droplets().velocity {
            speed = speed.max(v.iter().map(|c| c * c).sum::<f64>().sqrt());
        }
        for s in &self.sources {
            speed = speed.max(
                s.velocity
                    .iter()
                    .map(|c| f64::from(*c).powi(2))
                    .sum::<f64>()
                    .sqrt(),
            );
        }
        self.flow.stable_dt(cfl, speed, 5.0 * g)
    }

    /// A copy of the evolving state.
    pub fn state(&self) -> LiquidState<D> {
        LiquidState {
            velocity: self.flow.velocity().clone(),
            phi: self.surface.phi().clone(),
            particles: self.surface.particles().clone(),
            droplets: self.surface.droplets().clone(),
            melt: self.surface.melt_droplets().clone(),
            pressure: self.flow.pressure().to_vec(),
            steps: self.surface.steps(),
            reseeds: self.surface.reseeds(),
            volume_control: self.control,
            temperature: self.temperature.as_ref().map(|t| t.field().clone()),
        }
    }

    /// Replaces the evolving state, after checking shapes and values.
    pub fn set_state(&mut self, state: LiquidState<D>) -> Result<(), FluidError> {
        let velocity = self.flow.checked_velocity(state.velocity)?;
        check_cell_field("liquid level set", &state.phi, &self.grid)?;
        let p = &state.particles;
        if p.position.len() != p.radius.len() || p.position.len() != p.sign.len() {
            return Err(FluidError::Parameter {
                name: "particles",
                value: p.position.len() as f64,
                requirement: "need one radius and one sign per position",
            });
        }
        if p.position.iter().any(|x| x.iter().any(|v| !v.is_finite()))
            || p.radius.iter().any(|r| !(r.is_finite() && *r > 0.0))
            || p.radius.iter().any(|r| f64::from(*r) > self.grid.dx())
            || p.sign.iter().any(|s| *s != 1 && *s != -1)
        {
            return Err(FluidError::NonFinite("a marker particle"));
        }
        let d = &state.droplets;
        check_droplets(&self.grid, &d.position, &d.velocity, &d.radius, false)?;
        let m = &state.melt;
        check_droplets(&self.grid, &m.position, &m.velocity, &m.radius, true)?;
        let control = state.volume_control;
        check(
            "volume_control target",
            control.target,
            |v| v >= 0.0,
            "must be a volume (m^3)",
        )?;
        check(
            "volume_control error",
            control.error,
            |_| true,
            "must be finite",
        )?;
        check(
            "volume_control error sum",
            control.error_sum,
            |_| true,
            "must be finite",
        )?;
        match (&mut self.temperature, state.temperature) {
            (Some(carried), Some(field)) => {
                check_cell_field("liquid temperature", &field, &self.grid)?;
                if field
                    .as_slice()
                    .iter()
                    .any(|t| !(t.is_finite() && *t > 0.0))
                {
                    return Err(FluidError::NonFinite("the liquid's temperature"));
                }
                carried.set_field(field);
            }
            (None, None) => {}
            (carried, _) => {
                return Err(FluidError::Parameter {
                    name: "temperature",
                    value: f64::from(u8::from(carried.is_some())),
                    requirement: "the state must carry a temperature exactly when the liquid does",
                });
            }
        }
        self.flow.restore(velocity, &state.pressure)?;
        self.surface.set_state(
            state.phi,
            state.particles,
            state.droplets,
            state.melt,
            state.steps,
            state.reseeds,
        );
        self.control = control;
        Ok(())
    }

    /// Advances the liquid by `dt` seconds: [`Liquid::advect_and_force`],
    /// [`Liquid::project`], then [`Liquid::correct_and_reseed`].
    pub fn step(&mut self, dt: f64) -> Result<LiquidStep, FluidError> {
        timed_step(
            || {
                self.advect_and_force(dt)?;
                let mut report = self.project(dt)?;
                self.correct_and_reseed(dt);
                report.particles = self.surface.particles().len();
                report.droplets = self.surface.droplets().len();
                Ok(report)
            },
            |report| &mut report.seconds,
        )
    }

    /// Sources, then the transport of the velocity, the level set and its
    /// particles, all by the velocity of time n, then gravity.
    pub fn advect_and_force(&mut self, dt: f64) -> Result<(), FluidError> {
        check("dt", dt, |v| v > 0.0, "the time step must be positive")?;
        // What the liquid is given this step: the sources' regions, filled
        // on the first step; what they send out over the step (the refills
        // replace it, and with it what the scheme eroded there, which is its
        // error); less what leaves through open walls.
        let filled = self.apply_sources();
        let filled = if self.surface.steps() == 0 {
            filled
        } else {
            0.0
        };
        let sent: f64 = self.sources.iter().map(|s| s.inflow(&self.grid, dt)).sum();
        self.control.give(filled + sent - self.outflow(dt));
        self.flow
            .advect_faces(self.parameters.advection, dt, &mut self.advection);
        let edge = self.air_coming_in(dt);
        self.surface
            .advect(self.flow.velocity(), dt, self.flow.barrier());
        self.admit_air(&edge);
        if let Some(t) = &mut self.temperature {
            t.advect(
                self.parameters.advection,
                self.flow.velocity(),
                dt,
                self.flow.open_walls(),
                self.flow.barrier(),
            );
        }
        self.continue_through_solids();
        self.flow.finish_advection();
        self.apply_sources();
        self.flow.add_gravity(self.parameters.gravity, dt);
        Ok(())
    }

    /// The projection with the free surface where the level set now is; the
    /// new velocity is then extrapolated into the air.
    pub fn project(&mut self, dt: f64) -> Result<LiquidStep, FluidError> {
        let source = self.control_divergence(dt);
        let projected = self.flow.project(
            dt,
            Some(Interface::FreeSurface(self.surface.phi())),
            source.as_ref(),
        )?;
        self.flow
            .extrapolate_into_air(self.parameters.extrapolation_layers);
        Ok(LiquidStep {
            dt,
            projection: projected.report,
            max_speed: self.flow.velocity().max_speed(),
            particles: self.surface.particles().len(),
            droplets: self.surface.droplets().len(),
            seconds: projected.seconds,
            projection_seconds: projected.seconds,
            coupling_seconds: projected.coupling_seconds,
            coupling: projected.coupling,
        })
    }

    /// The particle level set's correction by its escaped particles
    /// (Enright et al. 2002); every `reinitialize_every` steps its
    /// reinitialisation and reseeding, with inside particles escaped beyond the band
    /// turned into droplets at the liquid's velocity; then the droplets'
    /// flight over `dt`, and those now inside the liquid rejoin it as markers.
    pub fn correct_and_reseed(&mut self, dt: f64) {
        self.surface.correct_and_reseed(
            self.flow.velocity(),
            dt,
            self.parameters.gravity,
            &self.solid_distance,
            self.flow.barrier(),
        );
        self.surface.deposit_melt(self.flow.solid());
        self.continue_through_solids();
        let volume = self.volume();
        self.control.measure(volume);
    }

    /// The volume the liquid should hold and its error at the end of the
    /// last step ([`VolumeControl`]).
    pub fn volume_control(&self) -> &VolumeControl {
        &self.control
    }

    /// Makes the liquid carry a temperature ([`LiquidTemperature`]): every
    /// cell at `ambient` (K), those inside each of `regions` at its
    /// temperature, the sources' cells at theirs.
    pub fn carry_temperature(
        &mut self,
        ambient: f64,
        regions: &[(&dyn SignedDistance<D>, f64)],
    ) -> Result<(), FluidError> {
        check(
            "liquid ambient temperature",
            ambient,
            |t| t > 0.0,
            "must be a positive temperature in K",
        )?;
        for (_, t) in regions {
            check(
                "liquid temperature",
                *t,
                |t| t > 0.0,
                "must be a positive temperature in K",
            )?;
        }
        let mut carried = LiquidTemperature::new(&self.grid, ambient, regions);
        for s in &self.sources {
            carried.hold(&s.phi, s.temperature.map_or(ambient as f32, |t| t));
        }
        self.temperature = Some(carried);
        Ok(())
    }

    /// The liquid's temperature, if it carries one.
    pub fn temperature(&self) -> Option<&LiquidTemperature<D>> {
        self.temperature.as_ref()
    }

    /// The liquid's temperature at `x` (m), K, where `x` is in the liquid
    /// (`None` elsewhere, or if it carries none).
    pub fn temperature_at(&self, x: [f64; D]) -> Option<f64> {
        let carried = self.temperature.as_ref()?;
        let index = self.grid.index_coordinate(x, [0.5; D]);
        let phi = meltburn_levelset::sample::linear(
            self.surface.phi(),
            index,
            [meltburn_levelset::sample::Boundary::Clamp; D],
        );
        (phi < 0.0).then(|| carried.at(&self.grid, x))
    }

    /// The divergence of [`VolumeControl::divergence`] in every liquid
    /// cell, if the control is on, the volume is off its target and some
    /// cell is air (a liquid filling a closed domain cannot change).
    fn control_divergence(&self, dt: f64) -> Option<Array<f32, D>> {
        if !self.parameters.volume_control || self.control.error == 0.0 {
            return None;
        }
        let solid = self.flow.solid();
        let phi = self.surface.phi();
        let (mut liquid, mut air) = (0usize, 0usize);
        for (p, s) in phi.as_slice().iter().zip(solid.as_slice()) {
            match (*s, *p < 0.0) {
                (true, _) => {}
                (false, true) => liquid += 1,
                (false, false) => air += 1,
            }
        }
        if air == 0 || liquid == 0 {
            return None;
        }
        let fluid_volume = liquid as f64 * self.grid.dx().powi(D as i32);
        let divergence = self.control.divergence(fluid_volume, dt) as f32;
        Some(Array::new(self.grid.cells(), divergence))
    }

    /// The liquid volume leaving through open walls over `dt` at the
    /// present velocity, m^3: per wall face, the outward speed times the
    /// face's area, times the share of liquid in the cell behind it (the
    /// smoothed Heaviside of its `-phi / dx`). What comes in is air.
    fn outflow(&self, dt: f64) -> f64 {
        let dx = self.grid.dx();
        let area = dx.powi(D as i32 - 1);
        let phi = self.surface.phi();
        let velocity = self.flow.velocity();
        self.open_faces
            .iter()
            .map(|&(a, f, cell, outward)| {
                let speed = (outward * f64::from(velocity.component(a).as_slice()[f])).max(0.0);
                let share = (-f64::from(phi[cell]) / dx).clamp(-0.5, 0.5) + 0.5;
                speed * share * area * dt
            })
            .sum()
    }

    /// Beyond an open wall is air: where the flow comes in through one, the
    /// level set of the cell behind it after a step `dt`, as the air
    /// arriving makes it (per such cell, with the cell). The surface runs at
    /// the wall or inside it, so the cell's centre is at most half a cell
    /// deep, `phi_b = max(phi, -dx / 2)`, the wall has `phi_w = phi_b + dx /
    /// 2`, and beyond it `phi` grows as the distance; the value at the foot
    /// of the characteristic, `w dt`
    /// back from the centre (`w` the inward speed), is this step's
    /// semi-Lagrangian value. The level set's schemes repeat the edge value
    /// beyond the grid, which would bring in liquid instead: a ball of
    /// water splashing against an open lid at 24 x 36 x 24 drew in 130% of
    /// its volume in two seconds.
    fn air_coming_in(&self, dt: f64) -> Vec<([usize; D], f32)> {
        if self.open_faces.is_empty() {
            return Vec::new();
        }
        let half = 0.5 * self.grid.dx();
        let phi = self.surface.phi();
        self.open_faces
            .iter()
            .filter_map(|&(a, f, cell, outward)| {
                let speed = -outward * f64::from(self.flow.velocity().component(a).as_slice()[f]);
                if speed <= 0.0 {
                    return None;
                }
                let at_centre = f64::from(phi[cell]).max(-half);
                let at_wall = at_centre + half;
                let back = speed * dt;
                let foot = if back < half {
                    at_wall + (at_centre - at_wall) * (half - back) / half
                } else {
                    at_wall + (back - half)
                };
                Some((cell, foot as f32))
            })
            .collect()
    }

    /// Gives the cells of [`Liquid::air_coming_in`] at least the air it
    /// found for them.
    fn admit_air(&mut self, edge: &[([usize; D], f32)]) {
        let phi = self.surface.phi_mut();
        for &(cell, air) in edge {
            phi[cell] = phi[cell].max(air);
        }
    }

    /// Liquid released by a melting solid ([`LiquidSurface::add_melt`]):
    /// particles with marker radii `radii`, each carrying `volume` of melt.
    pub fn add_melt(
        &mut self,
        positions: &[[f64; D]],
        velocities: &[[f64; D]],
        radii: &[f64],
        volume: f64,
    ) {
        self.surface.add_melt(positions, velocities, radii, volume);
        self.control.give(volume * positions.len() as f64);
    }

    /// The coupled solve before the first step ([`Flow::prime_coupling`]),
    /// with gravity and the free surface where the level set is.
    pub fn prime_coupling(&mut self, dt: f64) -> Result<(), FluidError> {
        self.flow.prime_coupling(
            dt,
            self.parameters.gravity,
            Some(Interface::FreeSurface(self.surface.phi())),
        )?;
        Ok(())
    }

    /// Fills the sources' regions with liquid at their velocity; returns
    /// the volume that took, m^3.
    fn apply_sources(&mut self) -> f64 {
        if self.sources.is_empty() {
            return 0.0;
        }
        let before = self.volume();
        for s in &self.sources {
            self.surface.add_liquid(&s.phi);
            if let Some(t) = &mut self.temperature {
                let held = s.temperature.unwrap_or(t.ambient() as f32);
                t.hold(&s.phi, held);
            }
            for a in 0..D {
                let u = self.flow.velocity_mut().component_mut(a).as_mut_slice();
                for &f in &s.faces[a] {
                    u[f] = s.velocity[a];
                }
            }
        }
        self.volume() - before
    }
}
