//! The liquid's surface: its particle level set and the droplets the level
//! set sheds, evolved together by whatever velocity the caller gives.
//!
//! This is the part of a liquid's step that does not depend on where the
//! velocity came from, so the same code runs inside a simulation (with the
//! projected, extrapolated velocity) and in the interface-tracking benchmarks
//! with a prescribed velocity (Enright, Fedkiw, Ferziger and Mitchell 2002,
//! section 5), which is how its volume is validated.

use super::Droplets;
use crate::FluidError;
use crate::error::{at_least_one, check};
use meltburn_levelset::barrier::Barrier;
use meltburn_levelset::particle_level_set::{
    LevelSetScheme, ParticleLevelSet, ParticleParameters, Particles,
};
use meltburn_levelset::sample::{self, Boundary};
use meltburn_levelset::{Array, Grid, MacVelocity};

/// The numerics of a liquid's surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceParameters {
    /// Level set transport.
    pub level_set: LevelSetScheme,
    /// Marker particles.
    pub particles: ParticleParameters,
    /// Steps between reinitialisations (with reseeding and the removal of
    /// particles escaped far).
    pub reinitialize_every: u64,
}

/// A particle level set with its droplets.
#[derive(Clone, Debug)]
pub struct LiquidSurface<const D: usize> {
    grid: Grid<D>,
    parameters: SurfaceParameters,
    pls: ParticleLevelSet<D>,
    droplets: Droplets<D>,
    steps: u64,
}

/// The most marker particles a band cell may be seeded with.
pub const MAX_PARTICLES_PER_CELL: usize = 512;

/// Refuses a liquid whose marker particles would not fit in memory: one
/// particle takes a position, a radius and a sign, seeded `per_cell` to each
/// cell within the band of the initial surface `phi`.
/// The marker particles' parameters: from 1 to [`MAX_PARTICLES_PER_CELL`]
/// per cell, in a band of at least one cell.
pub(crate) fn check_particles(particles: &ParticleParameters) -> Result<(), FluidError> {
    at_least_one(
        "particles_per_cell",
        particles.per_cell as u64,
        "must be at least 1 (the particle level set needs particles)",
    )?;
    check(
        "particles_per_cell",
        particles.per_cell as f64,
        |v| v <= MAX_PARTICLES_PER_CELL as f64,
        "must be at most 512 (Enright et al. use 16 in 2D and 64 in 3D)",
    )?;
    check(
        "particle band",
        particles.band,
        |v| v >= 1.0,
        "must be at least one cell",
    )
}

fn particles_fit<const D: usize>(
    grid: &Grid<D>,
    phi: &Array<f32, D>,
    particles: &ParticleParameters,
) -> Result<(), FluidError> {
    check_particles(particles)?;
    let band = (particles.band * grid.dx()) as f32;
    let cells = phi.as_slice().iter().filter(|p| p.abs() <= band).count();
    let bytes_per_particle = (std::mem::size_of::<[f64; D]>() + 5) as f64;
    // The vectors grow by doubling while the band is seeded.
    let bytes = 2.0 * cells as f64 * particles.per_cell as f64 * bytes_per_particle;
    meltburn_mesh::memory::ensure_fits(
        || {
            format!(
                "seeding {} marker particles in each of {cells} cells near the liquid's surface",
                particles.per_cell
            )
        },
        bytes,
    )
    .map_err(|e| FluidError::Memory(format!("{e}: lower particles_per_cell")))
}

impl<const D: usize> LiquidSurface<D> {
    /// The surface `phi = 0` (reinitialised here), its band seeded with
    /// marker particles, without droplets. Refuses from 1 to 512 particles
    /// per cell and a band under a cell, and particles that would not fit
    /// in memory.
    pub fn new(
        grid: &Grid<D>,
        phi: Array<f32, D>,
        parameters: SurfaceParameters,
    ) -> Result<Self, FluidError> {
        particles_fit(grid, &phi, &parameters.particles)?;
        Ok(Self {
            grid: grid.clone(),
            pls: ParticleLevelSet::new(grid, phi, parameters.particles),
            parameters,
            droplets: Droplets::default(),
            steps: 0,
        })
    }

    /// The grid.
    pub fn grid(&self) -> &Grid<D> {
        &self.grid
    }

    /// The parameters.
    pub fn parameters(&self) -> &SurfaceParameters {
        &self.parameters
    }

    /// The level set, negative inside, m.
    pub fn phi(&self) -> &Array<f32, D> {
        self.pls.phi()
    }

    /// The level set, to change it (sources, melting, continuing it through
    /// solids).
    pub fn phi_mut(&mut self) -> &mut Array<f32, D> {
        self.pls.phi_mut()
    }

    /// `phi` interpolated at `x`, m.
    pub fn phi_at(&self, x: [f64; D]) -> f64 {
        self.pls.phi_at(x)
    }

    /// The marker particles.
    pub fn particles(&self) -> &Particles<D> {
        self.pls.particles()
    }

    /// The droplets.
    pub fn droplets(&self) -> &Droplets<D> {
        &self.droplets
    }

    /// The droplets, to add some.
    pub fn droplets_mut(&mut self) -> &mut Droplets<D> {
        &mut self.droplets
    }

    /// Steps taken (they time the reinitialisations).
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Reseedings done (they key the particles' random draws).
    pub fn reseeds(&self) -> u64 {
        self.pls.reseeds()
    }

    /// Replaces the evolving state, as when resuming a run.
    pub fn set_state(
        &mut self,
        phi: Array<f32, D>,
        particles: Particles<D>,
        droplets: Droplets<D>,
        steps: u64,
        reseeds: u64,
    ) {
        self.pls.set_state(phi, particles, reseeds);
        self.droplets = droplets;
        self.steps = steps;
    }

    /// Makes liquid wherever `region` (a level set per cell, negative inside)
    /// is: `phi = min(phi, region)`, and the outside markers in it are
    /// deleted, since they would carve the new liquid out again.
    pub fn add_liquid(&mut self, region: &Array<f32, D>) {
        for (phi, r) in self
            .pls
            .phi_mut()
            .as_mut_slice()
            .iter_mut()
            .zip(region.as_slice())
        {
            *phi = phi.min(*r);
        }
        let grid = &self.grid;
        self.pls.remove_particles(|x, sign| {
            sign > 0
                && sample::linear(
                    region,
                    grid.index_coordinate(x, [0.5; D]),
                    [Boundary::Clamp; D],
                ) < 0.0
        });
    }

    /// The volume (area in 2D) inside the level set, m^3.
    pub fn inside_measure(&self) -> f64 {
        self.pls.inside_measure()
    }

    /// The liquid's volume: inside the level set plus the droplets, m^3.
    pub fn volume(&self) -> f64 {
        self.pls.inside_measure() + self.droplets.volume()
    }

    /// Transports the level set and its particles by `velocity` over `dt`,
    /// without crossing `barrier`.
    pub fn advect(&mut self, velocity: &MacVelocity<D>, dt: f64, barrier: Option<&dyn Barrier<D>>) {
        self.pls
            .advect_around(velocity, dt, self.parameters.level_set, barrier);
    }

    /// The particle level set's correction by its escaped particles
    /// (Enright et al. 2002, section 3.2); every `reinitialize_every` steps
    /// its reinitialisation and reseeding, with inside particles that stay
    /// escaped beyond the particle band turned into droplets at `velocity`; then the droplets'
    /// flight over `dt` under `gravity` (kept out of obstacles by
    /// `solid_distance` and off `barrier`), and those now inside the liquid
    /// rejoin it as inside markers.
    pub fn correct_and_reseed(
        &mut self,
        velocity: &MacVelocity<D>,
        dt: f64,
        gravity: [f64; D],
        solid_distance: &Array<f32, D>,
        barrier: Option<&dyn Barrier<D>>,
    ) {
        self.pls.correct();
        self.steps += 1;
        if self
            .steps
            .is_multiple_of(self.parameters.reinitialize_every)
        {
            let band = self.parameters.particles.band * self.grid.dx();
            let escapees = self.pls.reinitialize(Some(band));
            let velocities: Vec<[f64; D]> =
                escapees.iter().map(|(x, _)| velocity.sample(*x)).collect();
            let positions: Vec<[f64; D]> = escapees.iter().map(|(x, _)| *x).collect();
            let radii: Vec<f32> = escapees.iter().map(|(_, r)| *r).collect();
            self.droplets.inject(&positions, &velocities, &radii);
            self.pls.reseed();
        }
        self.droplets
            .fly(&self.grid, gravity, dt, solid_distance, barrier);
        let pls = &self.pls;
        let landed = self
            .droplets
            .take_landed(|x, r| pls.phi_at(x) < -f64::from(r));
        let rejoined: Vec<([f64; D], f32, i8)> =
            landed.into_iter().map(|(x, r)| (x, r, -1)).collect();
        self.pls.add_particles(&rejoined);
    }
}
