//! The particle level set method of Enright, Fedkiw, Ferziger and Mitchell
//! (2002), "A hybrid particle level set method for improved interface capturing".
//!
//! A level set on the grid carries the interface; Lagrangian marker particles on
//! both sides of it, within a band, record where it was. Each particle has a sign
//! (`-1` inside, where `phi < 0`; `+1` outside) and a radius `r` in `[r_min, r_max]`
//! (0.1 and 0.5 cells) equal to its distance from the interface when placed. Where
//! the grid's level set smears a thin feature, particles *escape*: they end up on
//! the wrong side by more than their radius. Each escaped particle is a small
//! sphere `phi_p(x) = s_p (r_p - |x - x_p|)`, and the level set is rebuilt at the
//! cell centres around it from the two one-sided estimates (section 3.2):
//!
//! ```text
//! phi+ = max(phi, phi_p over escaped positive particles),
//! phi- = min(phi, phi_p over escaped negative particles),
//! phi  = phi+ where |phi+| <= |phi-|, else phi-.
//! ```
//!
//! One step: transport the grid level set and move the particles with the flow
//! (third-order TVD Runge-Kutta), then correct. Periodically (every 20 steps in
//! the validation, with the reseeding): correct, reinitialise, correct again and
//! reset the radii. Reinitialising less often than every step lets fewer
//! corrections be smoothed away: on Zalesak's disk the area lost falls from 2.8%
//! to 0.7% (benches/RESULTS.md). For liquids, particles still escaped by more
//! than 1.5 radii after that and farther than the band from the surface are
//! taken out (after Enright, Marschner and Fedkiw 2002): inside particles
//! become *removed particles* (droplets), outside ones are deleted. Reseeding
//! refills the band now and then.

use crate::advection::{self, Layout};
use crate::barrier::{Barrier, clip};
use crate::random::Stream;
use crate::reinit::reinitialize_keeping_beside_air;
use crate::sample::{self, Boundary};
use crate::{Array, Grid, MacVelocity, weno};
use rayon::prelude::*;

/// The interface cells whose `|grad phi|` is within this of one keep their
/// values when the particle level set is reinitialised: the particles, not the
/// reinitialisation, own the interface's position.
const PARTICLE_KEEP: f64 = 0.25;

/// How the grid level set is transported.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LevelSetScheme {
    /// Semi-Lagrangian with second-order Runge-Kutta back-tracing.
    SemiLagrangian,
    /// Fifth-order HJ-WENO with TVD-RK3 (substepped at CFL 0.5): the
    /// liquid's default, for the area it keeps (benches/RESULTS.md).
    #[default]
    Weno5,
}

impl LevelSetScheme {
    /// The scheme called `name` (`"semi-lagrangian"` or `"weno5"`).
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "semi-lagrangian" => Some(Self::SemiLagrangian),
            "weno5" => Some(Self::Weno5),
            _ => None,
        }
    }

    /// The names [`LevelSetScheme::parse`] knows.
    pub const NAMES: &'static [&'static str] = &["semi-lagrangian", "weno5"];
}

/// Parameters of the particle level set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParticleParameters {
    /// Particles seeded per band cell (Enright et al. use `4^D`).
    pub per_cell: usize,
    /// Half-width of the band that holds particles, in cells (3 in the paper).
    pub band: f64,
    /// Smallest radius, in cells.
    pub radius_min: f64,
    /// Largest radius, in cells.
    pub radius_max: f64,
    /// Seed of the particles' random placement.
    pub seed: u64,
}

impl ParticleParameters {
    /// The paper's defaults for dimension `D`.
    pub fn enright<const D: usize>() -> Self {
        Self {
            per_cell: 4usize.pow(D as u32),
            band: 3.0,
            radius_min: 0.1,
            radius_max: 0.5,
            seed: 1,
        }
    }
}

/// Marker particles, stored by attribute.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Particles<const D: usize> {
    /// Positions, m.
    pub position: Vec<[f64; D]>,
    /// Radii, m.
    pub radius: Vec<f32>,
    /// `-1` inside (`phi < 0`), `+1` outside.
    pub sign: Vec<i8>,
}

impl<const D: usize> Particles<D> {
    /// How many there are.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    fn retain(&mut self, keep: &[bool]) {
        let mut k = keep.iter();
        self.position.retain(|_| *k.next().unwrap_or(&false));
        let mut k = keep.iter();
        self.radius.retain(|_| *k.next().unwrap_or(&false));
        let mut k = keep.iter();
        self.sign.retain(|_| *k.next().unwrap_or(&false));
    }
}

/// Inside particles that left the liquid: `(position, radius)` pairs, for the
/// caller to turn into droplets.
pub type Escapees<const D: usize> = Vec<([f64; D], f32)>;

/// A level set with its marker particles.
#[derive(Clone, Debug)]
pub struct ParticleLevelSet<const D: usize> {
    grid: Grid<D>,
    parameters: ParticleParameters,
    phi: Array<f32, D>,
    particles: Particles<D>,
    reseeds: u64,
    /// Sides of the grid with air beyond them (open walls of a liquid).
    air_beyond: [[bool; 2]; D],
}

impl<const D: usize> ParticleLevelSet<D> {
    /// Wraps `phi` (reinitialised here, keeping it where it already is a
    /// distance) and seeds its band with particles.
    pub fn new(grid: &Grid<D>, phi: Array<f32, D>, parameters: ParticleParameters) -> Self {
        Self::beside_air(grid, phi, parameters, [[false; 2]; D])
    }

    /// [`ParticleLevelSet::new`] with air beyond the sides of the grid
    /// marked in `air_beyond` (per axis, lower and upper): every
    /// reinitialisation keeps the surface there at the edge or inside
    /// ([`crate::reinit::reinitialize_keeping_beside_air`]).
    pub fn beside_air(
        grid: &Grid<D>,
        mut phi: Array<f32, D>,
        parameters: ParticleParameters,
        air_beyond: [[bool; 2]; D],
    ) -> Self {
        reinitialize_keeping_beside_air(
            &mut phi,
            grid,
            (parameters.band + 2.0) * grid.dx(),
            PARTICLE_KEEP,
            air_beyond,
        );
        let mut pls = Self {
            grid: grid.clone(),
            parameters,
            phi,
            particles: Particles::default(),
            reseeds: 0,
            air_beyond,
        };
        pls.reseed();
        pls
    }

    /// A level set without particles: the plain level set method, for comparison.
    pub fn new_without_particles(grid: &Grid<D>, phi: Array<f32, D>) -> Self {
        let parameters = ParticleParameters {
            per_cell: 0,
            ..ParticleParameters::enright::<D>()
        };
        Self {
            grid: grid.clone(),
            parameters,
            phi,
            particles: Particles::default(),
            reseeds: 0,
            air_beyond: [[false; 2]; D],
        }
    }

    /// The grid level set.
    pub fn phi(&self) -> &Array<f32, D> {
        &self.phi
    }

    /// The grid level set, to change it (sources, melting); call
    /// [`ParticleLevelSet::reseed`] after large changes.
    pub fn phi_mut(&mut self) -> &mut Array<f32, D> {
        &mut self.phi
    }

    /// The particles.
    pub fn particles(&self) -> &Particles<D> {
        &self.particles
    }

    /// Adds marker particles `(position, radius, sign)`, as when droplets land
    /// back in the liquid.
    pub fn add_particles(&mut self, particles: &[([f64; D], f32, i8)]) {
        for &(x, r, s) in particles {
            self.particles.position.push(x);
            self.particles.radius.push(r);
            self.particles.sign.push(s);
        }
    }

    /// Deletes the particles for which `gone(position, sign)` holds.
    pub fn remove_particles(&mut self, gone: impl Fn([f64; D], i8) -> bool + Sync) {
        let keep: Vec<bool> = self
            .particles
            .position
            .par_iter()
            .zip(self.particles.sign.par_iter())
            .map(|(x, s)| !gone(*x, *s))
            .collect();
        if keep.iter().any(|k| !k) {
            self.particles.retain(&keep);
        }
    }

    /// The parameters.
    pub fn parameters(&self) -> &ParticleParameters {
        &self.parameters
    }

    /// Replaces the level set and particles, as when resuming a run.
    pub fn set_state(&mut self, phi: Array<f32, D>, particles: Particles<D>, reseeds: u64) {
        self.phi = phi;
        self.particles = particles;
        self.reseeds = reseeds;
    }

    /// How many reseedings have run (part of the state: it keys their random draws).
    pub fn reseeds(&self) -> u64 {
        self.reseeds
    }

    /// `phi` interpolated at `x`.
    #[inline]
    pub fn phi_at(&self, x: [f64; D]) -> f64 {
        f64::from(sample::linear(
            &self.phi,
            self.grid.index_coordinate(x, [0.5; D]),
            [Boundary::Clamp; D],
        ))
    }

    fn gradient_at(&self, x: [f64; D]) -> [f64; D] {
        let h = 0.5 * self.grid.dx();
        std::array::from_fn(|a| {
            let mut hi = x;
            let mut lo = x;
            hi[a] += h;
            lo[a] -= h;
            (self.phi_at(hi) - self.phi_at(lo)) / (2.0 * h)
        })
    }

    /// Moves the level set and the particles by `dt` under `velocity`.
    pub fn advect(&mut self, velocity: &MacVelocity<D>, dt: f64, scheme: LevelSetScheme) {
        self.advect_around(velocity, dt, scheme, None);
    }

    /// [`ParticleLevelSet::advect`] past a `barrier` (thin sheets,
    /// [`crate::barrier`]): no particle moves across it, and near it the
    /// level set takes the semi-Lagrangian step whose characteristics and
    /// samples do not cross it (WENO's stencil would read across).
    pub fn advect_around(
        &mut self,
        velocity: &MacVelocity<D>,
        dt: f64,
        scheme: LevelSetScheme,
        barrier: Option<&dyn Barrier<D>>,
    ) {
        let sheltered = |phi: &Array<f32, D>| {
            let mut next = phi.clone();
            advection::advect_fields(
                advection::AdvectionScheme::SemiLagrangian,
                &mut [advection::Carried::new(phi, &mut next, 0.0)],
                Layout::cells(),
                velocity,
                dt,
                &mut advection::AdvectionScratch::new(phi.shape()),
                barrier,
            );
            next
        };
        match scheme {
            LevelSetScheme::SemiLagrangian => {
                let next = match barrier {
                    Some(_) => sheltered(&self.phi),
                    None => {
                        let mut next = self.phi.clone();
                        advection::semi_lagrangian(
                            &self.phi,
                            Layout::cells(),
                            velocity,
                            dt,
                            &mut next,
                        );
                        next
                    }
                };
                self.phi = next;
            }
            LevelSetScheme::Weno5 => {
                let near_sheets = barrier.map(|b| (b, sheltered(&self.phi)));
                weno::advect_weno(&mut self.phi, &self.grid, velocity, dt, 0.5);
                if let Some((b, near)) = near_sheets {
                    let grid = &self.grid;
                    self.phi.par_update(|c, value| {
                        if b.near(grid.cell_center(c)) {
                            *value = near[c];
                        }
                    });
                }
            }
        }
        let dx = self.grid.dx();
        self.particles
            .position
            .par_iter_mut()
            .with_min_len(1024)
            .for_each(|x| {
                let v0 = velocity.sample(*x);
                let x1: [f64; D] = std::array::from_fn(|a| x[a] + dt * v0[a]);
                let v1 = velocity.sample(x1);
                let x2: [f64; D] =
                    std::array::from_fn(|a| 0.75 * x[a] + 0.25 * (x1[a] + dt * v1[a]));
                let v2 = velocity.sample(x2);
                let end = std::array::from_fn(|a| x[a] / 3.0 + 2.0 / 3.0 * (x2[a] + dt * v2[a]));
                *x = match barrier {
                    Some(b) => clip(b, *x, end, dx),
                    None => end,
                };
            });
    }

    /// Whether particle `p` is on the wrong side by more than `factor` radii.
    fn escaped(&self, p: usize, factor: f64) -> bool {
        let s = f64::from(self.particles.sign[p]);
        let phi = self.phi_at(self.particles.position[p]);
        s * phi < 0.0 && phi.abs() > factor * f64::from(self.particles.radius[p])
    }

    /// The error correction of section 3.2 from all escaped particles. Returns how
    /// many particles were escaped.
    pub fn correct(&mut self) -> usize {
        let escaped: Vec<usize> = (0..self.particles.len())
            .into_par_iter()
            .filter(|&p| self.escaped(p, 1.0))
            .collect();
        if escaped.is_empty() {
            return 0;
        }
        let mut plus = self.phi.clone();
        let mut minus = self.phi.clone();
        let shape = self.phi.shape();
        for &p in &escaped {
            let x = self.particles.position[p];
            let r = f64::from(self.particles.radius[p]);
            let s = self.particles.sign[p];
            let coordinate = self.grid.index_coordinate(x, [0.5; D]);
            let base: [usize; D] = std::array::from_fn(|a| {
                coordinate[a].floor().clamp(0.0, (shape[a] - 1) as f64) as usize
            });
            for corner in 0..(1usize << D) {
                let index: [usize; D] =
                    std::array::from_fn(|a| (base[a] + (corner >> a & 1)).min(shape[a] - 1));
                let centre = self.grid.cell_center(index);
                let distance = (0..D)
                    .map(|a| (centre[a] - x[a]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                let value = (f64::from(s) * (r - distance)) as f32;
                if s > 0 {
                    plus[index] = plus[index].max(value);
                } else {
                    minus[index] = minus[index].min(value);
                }
            }
        }
        self.phi
            .as_mut_slice()
            .par_iter_mut()
            .zip(plus.as_slice().par_iter().zip(minus.as_slice().par_iter()))
            .for_each(|(phi, (p, m))| *phi = if p.abs() <= m.abs() { *p } else { *m });
        escaped.len()
    }

    /// Reinitialises the level set with the corrections before and after and
    /// resets the radii. With `remove_beyond = Some(d)`, the inside particles
    /// that stay escaped by more than 1.5 radii and lie more than `d` (m) past
    /// the surface are taken out and returned (position, radius) for the
    /// caller to make droplets of, and the outside particles that stay
    /// escaped by more than 1.5 radii are deleted wherever they are (as
    /// Enright, Marschner and Fedkiw 2002 do: kept, an air particle caught in
    /// the liquid carves a bubble of its radius at every correction, which the
    /// reinitialisation closes again; a sloshing tank at 96 x 48 lost 10.8%
    /// of its water in 5 s at CFL 0.5 so, 1.2% without). With `None` (pure
    /// interface tracking) escaped particles stay and keep correcting until
    /// they are back or out of the band.
    ///
    /// Escaped inside particles nearer the surface than `d` stay markers: there they
    /// still hold the sub-cell detail the grid has lost (a sheet thinner than
    /// a cell) and restore it when the flow brings it back. Taking them out at
    /// 1.5 radii, as Enright, Marschner and Fedkiw (2002) do, loses 3.6% of the
    /// area on the single vortex at 128^2 and 40% of the volume on the 3D
    /// deformation test at 40^3 (9% when kept within the band;
    /// benches/RESULTS.md).
    pub fn reinitialize(&mut self, remove_beyond: Option<f64>) -> Escapees<D> {
        self.correct();
        reinitialize_keeping_beside_air(
            &mut self.phi,
            &self.grid,
            (self.parameters.band + 2.0) * self.grid.dx(),
            PARTICLE_KEEP,
            self.air_beyond,
        );
        self.correct();
        let (r_min, r_max) = (
            self.parameters.radius_min * self.grid.dx(),
            self.parameters.radius_max * self.grid.dx(),
        );
        // The level set at each particle, once, for both what is taken out
        // and the radii of what stays.
        let phis: Vec<f64> = self
            .particles
            .position
            .par_iter()
            .map(|x| self.phi_at(*x))
            .collect();
        let far: Vec<bool> = (0..self.particles.len())
            .into_par_iter()
            .map(|p| {
                remove_beyond.is_some_and(|d| {
                    let s = f64::from(self.particles.sign[p]);
                    let phi = phis[p];
                    let escaped =
                        s * phi < 0.0 && phi.abs() > 1.5 * f64::from(self.particles.radius[p]);
                    // Outside particles escaped into the liquid go wherever they
                    // are: kept, each would carve a bubble of its radius at every
                    // correction, and the reinitialisation close it again.
                    let d = if s > 0.0 { 0.0 } else { d };
                    escaped && -s * phi > d
                })
            })
            .collect();
        let mut escapees = Vec::new();
        for (p, &gone) in far.iter().enumerate() {
            if gone && self.particles.sign[p] < 0 {
                escapees.push((self.particles.position[p], self.particles.radius[p]));
            }
        }
        let keep: Vec<bool> = far.iter().map(|f| !f).collect();
        self.particles.retain(&keep);
        let kept_phis: Vec<f64> = phis
            .iter()
            .zip(&keep)
            .filter_map(|(phi, k)| k.then_some(*phi))
            .collect();
        let radii: Vec<f32> = (0..self.particles.len())
            .into_par_iter()
            .map(|p| {
                let s = f64::from(self.particles.sign[p]);
                let phi = kept_phis[p];
                if s * phi >= 0.0 {
                    (s * phi).clamp(r_min, r_max) as f32
                } else {
                    self.particles.radius[p]
                }
            })
            .collect();
        self.particles.radius = radii;
        escapees
    }

    /// Deletes particles that drifted out of the band and seeds band cells that
    /// hold fewer than half their share (section 3.4). Returns the number added.
    pub fn reseed(&mut self) -> usize {
        let dx = self.grid.dx();
        let band = self.parameters.band * dx;
        let keep: Vec<bool> = (0..self.particles.len())
            .into_par_iter()
            .map(|p| {
                let s = f64::from(self.particles.sign[p]);
                s * self.phi_at(self.particles.position[p]) <= band
            })
            .collect();
        self.particles.retain(&keep);
        let target = self.parameters.per_cell;
        // Count per cell, deleting beyond twice the share (particles crowd where
        // the flow converges).
        let mut count = vec![0u32; self.grid.cell_count()];
        let cells: Vec<usize> = self
            .particles
            .position
            .par_iter()
            .map(|x| self.cell_of(*x))
            .collect();
        let keep: Vec<bool> = cells
            .iter()
            .map(|&c| {
                let slot = &mut count[c];
                *slot += 1;
                (*slot as usize) <= 2 * target
            })
            .collect();
        self.particles.retain(&keep);
        for c in &mut count {
            *c = (*c).min(2 * target as u32);
        }
        let seed = self.parameters.seed ^ self.reseeds.wrapping_mul(0x1000_0000_01b3);
        let (r_min, r_max) = (
            self.parameters.radius_min * dx,
            self.parameters.radius_max * dx,
        );
        let this = &*self;
        let new: Vec<([f64; D], f32, i8)> = (0..self.grid.cell_count())
            .into_par_iter()
            // Cells whose whole width lies in the band: those at its edge collect
            // only the particles aimed there and would be refilled every time.
            .filter(|&c| {
                this.phi.as_slice()[c].abs() < (band - dx) as f32
                    && (count[c] as usize) < target / 2
            })
            .flat_map_iter(|c| {
                let index = this.phi.unravel(c);
                let corner: [f64; D] =
                    std::array::from_fn(|a| this.grid.lower()[a] + index[a] as f64 * dx);
                let mut random = Stream::new(seed, c as u64);
                let missing = target - count[c] as usize;
                (0..missing)
                    .filter_map(|k| {
                        let sign: i8 = if k % 2 == 0 { -1 } else { 1 };
                        let x: [f64; D] =
                            std::array::from_fn(|a| corner[a] + random.next_f64() * dx);
                        let goal = f64::from(sign) * (r_min + random.next_f64() * (band - r_min));
                        this.attract(x, goal, sign, r_min, band).map(|x| {
                            let r = (f64::from(sign) * this.phi_at(x)).clamp(r_min, r_max) as f32;
                            (x, r, sign)
                        })
                    })
                    .collect::<Vec<_>>()
            })
            .collect();
        let added = new.len();
        for (x, r, s) in new {
            self.particles.position.push(x);
            self.particles.radius.push(r);
            self.particles.sign.push(s);
        }
        self.reseeds += 1;
        added
    }

    /// The linear index of the cell holding `x` (the nearest cell for a
    /// point outside the grid).
    #[inline]
    fn cell_of(&self, x: [f64; D]) -> usize {
        let shape = self.phi.shape();
        let c = self.grid.index_coordinate(x, [0.0; D]);
        // Truncation of a number clamped at zero is its floor.
        let index: [usize; D] = std::array::from_fn(|a| (c[a].max(0.0) as usize).min(shape[a] - 1));
        self.phi.linear(index)
    }

    /// Moves `x` along the normal until `phi(x)` reaches `goal` (section 3.3, at
    /// most 15 iterations, the step halved when it overshoots); the particle is
    /// kept only if it ends on its side within `[low, high]`.
    fn attract(
        &self,
        mut x: [f64; D],
        goal: f64,
        sign: i8,
        low: f64,
        high: f64,
    ) -> Option<[f64; D]> {
        let lower = self.grid.lower();
        let upper = self.grid.upper();
        let mut lambda = 1.0;
        for _ in 0..15 {
            let phi = self.phi_at(x);
            let value = f64::from(sign) * phi;
            if (low..=high).contains(&value) && (phi - goal).abs() < 0.1 * high {
                return Some(x);
            }
            let g = self.gradient_at(x);
            let norm = g.iter().map(|v| v * v).sum::<f64>().sqrt();
            if norm < 1e-12 {
                return None;
            }
            let candidate: [f64; D] = std::array::from_fn(|a| {
                (x[a] + lambda * (goal - phi) * g[a] / norm).clamp(lower[a], upper[a])
            });
            if (self.phi_at(candidate) - goal).abs() < (phi - goal).abs() {
                x = candidate;
            } else {
                lambda *= 0.5;
            }
        }
        let value = f64::from(sign) * self.phi_at(x);
        (low..=high).contains(&value).then_some(x)
    }

    /// The area (2D) or volume (3D) inside, m^2 or m^3.
    pub fn inside_measure(&self) -> f64 {
        crate::measure::negative_measure(&self.phi, &self.grid)
    }
}
