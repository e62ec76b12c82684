//! Particles in material space (Losasso et al. 2006, section V): seeded inside
//! the material near its boundary with the particle level set's distribution,
//! embedded in the mesh elements by barycentric weights, and released when the
//! eroding level set passes them by their radius.

use super::MaterialTree;
use crate::random::{Stream, mix};
use meltburn_mesh::RedGreenMesh;
use rayon::prelude::*;

/// How particles are seeded in material space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Seeding {
    /// Particles per cell of the fluid grid (the particle level set's density;
    /// 4^d near the interface in Enright et al. 2002).
    pub per_cell: f64,
    /// The fluid grid's cell size, metres: radii are drawn in `[0.1, 0.5] dx`.
    pub fluid_dx: f64,
    /// How deep inside the boundary particles are seeded, metres.
    pub depth: f64,
    /// The seed: the same seed gives the same particles.
    pub seed: u64,
}

/// Particles embedded in a red-green mesh.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MaterialParticles<const D: usize> {
    /// Material positions.
    pub positions: Vec<[f64; D]>,
    /// Radii, metres.
    pub radii: Vec<f64>,
    /// Vertex ids of the element holding each particle (first `D + 1` used).
    pub vertices: Vec<[u32; 4]>,
    /// Barycentric weights in that element.
    pub weights: Vec<[f64; 4]>,
}

impl<const D: usize> MaterialParticles<D> {
    /// How many particles there are.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Seeds particles in every tree leaf that reaches into the material within
    /// `depth` of the boundary: `per_cell (side / dx)^D` uniform draws per leaf
    /// (the fraction drawn at random), kept where `-depth < phi < 0`. Each leaf
    /// draws from its own random stream keyed by its place in the tree, so the
    /// result does not depend on the order of the work.
    pub fn seed(
        mesh: &RedGreenMesh<D>,
        tree: &MaterialTree<D>,
        tree_phi: &[f64],
        seeding: Seeding,
    ) -> Self {
        let lattice = tree.lattice();
        let unit = lattice.unit();
        let per_leaf: Vec<Vec<([f64; D], f64)>> = tree
            .leaves()
            .par_iter()
            .map(|&(level, lower)| {
                let side = tree.side(level);
                let mut low = f64::INFINITY;
                let mut high = f64::NEG_INFINITY;
                for corner in 0..1usize << D {
                    let p: [i64; D] = std::array::from_fn(|a| {
                        lower[a] + if corner >> a & 1 == 1 { side } else { 0 }
                    });
                    if let Some(n) = tree.node_at(p) {
                        low = low.min(tree_phi[n as usize]);
                        high = high.max(tree_phi[n as usize]);
                    }
                }
                // Linear interpolation stays within the corner values, give or
                // take the cell's diagonal where the leaf borders finer ones.
                let diagonal = side as f64 * unit * (D as f64).sqrt();
                if low >= 0.0 || high < -seeding.depth - diagonal {
                    return Vec::new();
                }
                let mut key = mix(u64::from(level));
                for &c in &lower {
                    key = mix(key ^ c as u64);
                }
                let mut random = Stream::new(seeding.seed, key);
                let expected =
                    seeding.per_cell * (side as f64 * unit / seeding.fluid_dx).powi(D as i32);
                let mut count = expected.floor() as usize;
                if random.next_f64() < expected - expected.floor() {
                    count += 1;
                }
                let mut out = Vec::new();
                for _ in 0..count {
                    let u: [f64; D] =
                        std::array::from_fn(|a| lower[a] as f64 + side as f64 * random.next_f64());
                    let radius = seeding.fluid_dx * (0.1 + 0.4 * random.next_f64());
                    let x: [f64; D] = std::array::from_fn(|a| lattice.origin()[a] + u[a] * unit);
                    let phi = tree.sample(tree_phi, x);
                    if phi < 0.0 && phi > -seeding.depth {
                        out.push((x, radius));
                    }
                }
                out
            })
            .collect();
        let mut particles = Self::default();
        for (x, radius) in per_leaf.into_iter().flatten() {
            if let Some((e, w)) = mesh.locate(x) {
                particles.positions.push(x);
                particles.radii.push(radius);
                particles.vertices.push(mesh.elements()[e as usize]);
                particles.weights.push(w);
            }
        }
        particles
    }

    /// The mesh level set at particle `i`, interpolated in its element.
    pub fn phi(&self, mesh_phi: &[f64], i: usize) -> f64 {
        (0..=D)
            .map(|k| self.weights[i][k] * mesh_phi[self.vertices[i][k] as usize])
            .sum()
    }

    /// Removes and returns the particles that the level set has passed by more
    /// than their radius (`phi > radius`), with their embedding in the current
    /// mesh (so their world positions and velocities can be interpolated before
    /// the mesh changes).
    pub fn release(&mut self, mesh_phi: &[f64]) -> Self {
        let mut released = Self::default();
        let mut kept = Self::default();
        for i in 0..self.len() {
            let target = if self.phi(mesh_phi, i) > self.radii[i] {
                &mut released
            } else {
                &mut kept
            };
            target.positions.push(self.positions[i]);
            target.radii.push(self.radii[i]);
            target.vertices.push(self.vertices[i]);
            target.weights.push(self.weights[i]);
        }
        *self = kept;
        released
    }

    /// Embeds every particle again after the mesh changed (its material
    /// position does not move); a particle no element holds any more is dropped.
    pub fn embed(&mut self, mesh: &RedGreenMesh<D>) {
        let found: Vec<Option<(u32, [f64; 4])>> =
            self.positions.par_iter().map(|&x| mesh.locate(x)).collect();
        let old = std::mem::take(self);
        for (i, f) in found.into_iter().enumerate() {
            if let Some((e, w)) = f {
                self.positions.push(old.positions[i]);
                self.radii.push(old.radii[i]);
                self.vertices.push(mesh.elements()[e as usize]);
                self.weights.push(w);
            }
        }
    }
}
