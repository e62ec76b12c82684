//! Free-surface liquid: the particle level set on a MAC grid.
//!
//! After Enright, Marschner and Fedkiw (2002) and Foster and Fedkiw (2001). The
//! liquid is `phi < 0` of a particle level set; one step:
//!
//! 1. sources add liquid (`phi = min(phi, phi_source)`) and set their velocity;
//! 2. the velocity (extrapolated into the air) advects itself, the level set and
//!    its marker particles;
//! 3. the particles correct the level set; periodically it is reinitialised and
//!    the band reseeded, and inside particles that escaped far become droplets;
//! 4. droplets fly ballistically and rejoin where they land in the liquid;
//! 5. gravity; the projection with the second-order ghost fluid condition `p = 0`
//!    on the free surface (Gibou et al. 2002) and Neumann faces at obstacles;
//! 6. the new velocity is extrapolated a few cells into the air.

mod droplets;

pub use droplets::Droplets;

use crate::FluidError;
use crate::error::{check, check_cell_field};
use crate::obstacles::solid_cells;
use meltburn_levelset::advection::{AdvectionScheme, AdvectionScratch, Carried, Layout, advect};
use meltburn_levelset::extrapolate::extrapolate;
use meltburn_levelset::particle_level_set::{
    LevelSetScheme, ParticleLevelSet, ParticleParameters, Particles,
};
use meltburn_levelset::shapes::SignedDistance;
use meltburn_levelset::{Array, Grid, MacVelocity};
use meltburn_pressure::{
    CellKind, Domain, FaceRole, Projection, ProjectionReport, SolverKind, Tolerance, Wall,
};
use std::sync::Arc;
use std::time::Instant;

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
}

impl<const D: usize> LiquidParameters<D> {
    /// Water under `gravity` in a closed tank.
    pub fn water(gravity: [f64; D]) -> Self {
        Self {
            gravity,
            density: 1000.0,
            advection: AdvectionScheme::MacCormack,
            level_set: LevelSetScheme::SemiLagrangian,
            particles: ParticleParameters::enright::<D>(),
            reinitialize_every: 5,
            extrapolation_layers: 4,
            walls: [[Wall::Closed; 2]; D],
            solver: SolverKind::Mgpcg,
            tolerance: Tolerance::default(),
        }
    }

    /// Checks values for range and finiteness.
    pub fn validate(&self) -> Result<(), FluidError> {
        for g in self.gravity {
            check("gravity", g, |_| true, "must be finite")?;
        }
        check(
            "liquid density",
            self.density,
            |v| v > 0.0,
            "must be positive (kg/m^3)",
        )?;
        if self.particles.per_cell == 0 {
            return Err(FluidError::Parameter {
                name: "particles per cell",
                value: 0.0,
                requirement: "must be at least 1 (the particle level set needs particles)",
            });
        }
        check(
            "particle band",
            self.particles.band,
            |v| v >= 1.0,
            "must be at least one cell",
        )?;
        if self.reinitialize_every == 0 {
            return Err(FluidError::Parameter {
                name: "reinitialize_every",
                value: 0.0,
                requirement: "must be at least 1",
            });
        }
        Ok(())
    }
}

/// A region that fills with liquid and pushes it at a velocity.
#[derive(Clone, Debug)]
pub struct LiquidSource<const D: usize> {
    /// Where.
    pub shape: Arc<dyn SignedDistance<D>>,
    /// Velocity of the liquid it makes, m/s.
    pub velocity: [f64; D],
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
    /// Pressure per cell, Pa.
    pub pressure: Vec<f64>,
    /// Steps taken (they time the reinitialisations).
    pub steps: u64,
    /// Reseedings done (they key the particles' random draws).
    pub reseeds: u64,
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
}

/// A liquid simulation.
#[derive(Debug)]
pub struct Liquid<const D: usize> {
    grid: Grid<D>,
    parameters: LiquidParameters<D>,
    velocity: MacVelocity<D>,
    pls: ParticleLevelSet<D>,
    droplets: Droplets<D>,
    solid: Array<bool, D>,
    solid_distance: Array<f32, D>,
    sources: Vec<PreparedSource<D>>,
    projection: Projection<D>,
    cells: Array<CellKind, D>,
    steps: u64,
    scratch: Scratch<D>,
}

#[derive(Debug)]
struct PreparedSource<const D: usize> {
    /// The source's signed distance per cell.
    phi: Array<f32, D>,
    /// Faces inside it.
    faces: [Vec<usize>; D],
    velocity: [f32; D],
}

#[derive(Debug)]
struct Scratch<const D: usize> {
    velocity: MacVelocity<D>,
    face: AdvectionScratch<D>,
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
                Ok(PreparedSource {
                    phi: Array::from_fn_par(grid.cells(), |i| {
                        s.shape.signed_distance(grid.cell_center(i)) as f32
                    }),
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
                })
            })
            .collect::<Result<Vec<_>, FluidError>>()?;
        let pls = ParticleLevelSet::new(grid, phi, parameters.particles);
        let cells = Self::kinds(&solid, pls.phi());
        let projection = Projection::new(
            grid,
            &Domain {
                free_surface: Some(pls.phi()),
                ..Domain::new(&cells, parameters.walls, parameters.density)
            },
            parameters.solver,
            parameters.tolerance,
        )?;
        let liquid = Self {
            grid: grid.clone(),
            velocity: MacVelocity::zeros(grid),
            pls,
            droplets: Droplets::default(),
            solid_distance,
            sources,
            projection,
            cells,
            steps: 0,
            scratch: Scratch {
                velocity: MacVelocity::zeros(grid),
                face: AdvectionScratch::new(grid.face_shape(0)),
            },
            solid,
            parameters,
        };
        Ok((liquid, covered))
    }

    fn kinds(solid: &Array<bool, D>, phi: &Array<f32, D>) -> Array<CellKind, D> {
        Array::from_fn_par(solid.shape(), |i| {
            if solid[i] {
                CellKind::Solid
            } else if phi[i] < 0.0 {
                CellKind::Fluid
            } else {
                CellKind::Air
            }
        })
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
        &self.velocity
    }

    /// The liquid's level set, negative inside, m.
    pub fn phi(&self) -> &Array<f32, D> {
        self.pls.phi()
    }

    /// The marker particles.
    pub fn particles(&self) -> &Particles<D> {
        self.pls.particles()
    }

    /// The droplets.
    pub fn droplets(&self) -> &Droplets<D> {
        &self.droplets
    }

    /// Adds droplets (liquid from elsewhere: melting, sprays).
    pub fn inject_droplets(
        &mut self,
        positions: &[[f64; D]],
        velocities: &[[f64; D]],
        radii: &[f32],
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
        if !finite || radii.iter().any(|r| !(r.is_finite() && *r > 0.0)) {
            return Err(FluidError::NonFinite(
                "a droplet's position, velocity or radius",
            ));
        }
        self.droplets.inject(positions, velocities, radii);
        Ok(())
    }

    /// Pressure per cell of the last projection, Pa.
    pub fn pressure(&self) -> &[f64] {
        self.projection.pressure()
    }

    /// Which cells are inside obstacles.
    pub fn solid(&self) -> &Array<bool, D> {
        &self.solid
    }

    /// The liquid's volume (area in 2D): inside the level set plus the droplets.
    pub fn volume(&self) -> f64 {
        self.pls.inside_measure() + self.droplets.volume()
    }

    /// The largest step the CFL condition allows: `cfl dx / (|u|_max + sqrt(5 dx |g|))`,
    /// the second term bounding the speed gravity adds within a step (Bridson,
    /// *Fluid Simulation for Computer Graphics*, section 3.2).
    pub fn max_stable_dt(&self, cfl: f64) -> f64 {
        let g = self
            .parameters
            .gravity
            .iter()
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt();
        let mut speed = self.velocity.max_speed();
        for v in &self.droplets.velocity {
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
        let dx = self.grid.dx();
        let bound = speed + (5.0 * dx * g).sqrt();
        if bound > 0.0 {
            cfl * dx / bound
        } else {
            f64::INFINITY
        }
    }

    /// A copy of the evolving state.
    pub fn state(&self) -> LiquidState<D> {
        LiquidState {
            velocity: self.velocity.clone(),
            phi: self.pls.phi().clone(),
            particles: self.pls.particles().clone(),
            droplets: self.droplets.clone(),
            pressure: self.projection.pressure().to_vec(),
            steps: self.steps,
            reseeds: self.pls.reseeds(),
        }
    }

    /// Replaces the evolving state, after checking shapes and values.
    pub fn set_state(&mut self, state: LiquidState<D>) -> Result<(), FluidError> {
        let velocity = MacVelocity::from_components(&self.grid, state.velocity.into_components())
            .map_err(|source| FluidError::Shape {
            field: "velocity",
            source,
        })?;
        if !velocity.all_finite() {
            return Err(FluidError::NonFinite("velocity"));
        }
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
            || p.sign.iter().any(|s| *s != 1 && *s != -1)
        {
            return Err(FluidError::NonFinite("a marker particle"));
        }
        let d = &state.droplets;
        if d.position.len() != d.velocity.len() || d.position.len() != d.radius.len() {
            return Err(FluidError::Parameter {
                name: "droplets",
                value: d.position.len() as f64,
                requirement: "need one velocity and one radius per position",
            });
        }
        self.projection.set_pressure(&state.pressure)?;
        self.velocity = velocity;
        self.pls
            .set_state(state.phi, state.particles, state.reseeds);
        self.droplets = state.droplets;
        self.steps = state.steps;
        self.cells = Self::kinds(&self.solid, self.pls.phi());
        Ok(())
    }

    /// Advances the liquid by `dt` seconds.
    pub fn step(&mut self, dt: f64) -> Result<LiquidStep, FluidError> {
        check("dt", dt, |v| v > 0.0, "the time step must be positive")?;
        let started = Instant::now();
        self.apply_sources();
        // Transport: velocity, level set, particles, all by the velocity of time n.
        for a in 0..D {
            advect(
                self.parameters.advection,
                Carried::new(
                    self.velocity.component(a),
                    self.scratch.velocity.component_mut(a),
                    0.0,
                ),
                Layout::faces(a),
                &self.velocity,
                dt,
                &mut self.scratch.face,
            );
        }
        self.pls
            .advect(&self.velocity, dt, self.parameters.level_set);
        std::mem::swap(&mut self.velocity, &mut self.scratch.velocity);
        self.apply_sources();
        self.pls.correct();
        self.steps += 1;
        if self
            .steps
            .is_multiple_of(self.parameters.reinitialize_every)
        {
            let escapees = self.pls.reinitialize(true);
            let velocities: Vec<[f64; D]> = escapees
                .iter()
                .map(|(x, _)| self.velocity.sample(*x))
                .collect();
            let positions: Vec<[f64; D]> = escapees.iter().map(|(x, _)| *x).collect();
            let radii: Vec<f32> = escapees.iter().map(|(_, r)| *r).collect();
            self.droplets.inject(&positions, &velocities, &radii);
            self.pls.reseed();
        }
        // Droplets fly, and those now inside the liquid rejoin it as markers.
        self.droplets.fly(
            &self.grid,
            self.parameters.gravity,
            dt,
            &self.solid_distance,
        );
        let pls = &self.pls;
        let landed = self
            .droplets
            .take_landed(|x, r| pls.phi_at(x) < -f64::from(r));
        let rejoined: Vec<([f64; D], f32, i8)> =
            landed.into_iter().map(|(x, r)| (x, r, -1)).collect();
        self.pls.add_particles(&rejoined);
        // Forces and projection.
        for a in 0..D {
            let g = (self.parameters.gravity[a] * dt) as f32;
            if g != 0.0 {
                for u in self.velocity.component_mut(a).as_mut_slice() {
                    *u += g;
                }
            }
        }
        self.cells = Self::kinds(&self.solid, self.pls.phi());
        let domain = Domain {
            free_surface: Some(self.pls.phi()),
            ..Domain::new(&self.cells, self.parameters.walls, self.parameters.density)
        };
        let projection_started = Instant::now();
        self.projection.set_domain(&domain)?;
        self.projection
            .apply_solid_velocity(&mut self.velocity, |_, _| 0.0);
        let projection = self.projection.project(&mut self.velocity, dt, None)?;
        let projection_seconds = projection_started.elapsed().as_secs_f64();
        self.extrapolate_velocity();
        if !self.velocity.all_finite() {
            return Err(FluidError::Unstable("infinite or NaN"));
        }
        Ok(LiquidStep {
            dt,
            projection,
            max_speed: self.velocity.max_speed(),
            particles: self.pls.particles().len(),
            droplets: self.droplets.len(),
            seconds: started.elapsed().as_secs_f64(),
            projection_seconds,
        })
    }

    fn apply_sources(&mut self) {
        for s in &self.sources {
            for (phi, source) in self
                .pls
                .phi_mut()
                .as_mut_slice()
                .iter_mut()
                .zip(s.phi.as_slice())
            {
                *phi = phi.min(*source);
            }
            for a in 0..D {
                let u = self.velocity.component_mut(a).as_mut_slice();
                for &f in &s.faces[a] {
                    u[f] = s.velocity[a];
                }
            }
        }
    }

    /// Carries the velocity from the faces the projection updated into the air,
    /// then zeroes it in the solids.
    fn extrapolate_velocity(&mut self) {
        let assembly = self.projection.assembly();
        for a in 0..D {
            let mut known: Vec<bool> = (0..self.velocity.component(a).len())
                .map(|f| {
                    matches!(
                        assembly.role(a, f),
                        FaceRole::Interior | FaceRole::Dirichlet
                    )
                })
                .collect();
            extrapolate(
                self.velocity.component_mut(a),
                &mut known,
                self.parameters.extrapolation_layers,
            );
            // Beyond the layers the air's velocity is not needed; hold it at zero.
            for (u, k) in self
                .velocity
                .component_mut(a)
                .as_mut_slice()
                .iter_mut()
                .zip(&known)
            {
                if !k {
                    *u = 0.0;
                }
            }
        }
        self.projection
            .apply_solid_velocity(&mut self.velocity, |_, _| 0.0);
    }
}
