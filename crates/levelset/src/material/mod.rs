//! Level sets in material space (Losasso et al. 2006, sections III and IV): the
//! tree whose nodes are the red-green mesh's vertices, the level set equations on
//! it, bodies meshed from shapes, and the particles seeded in the material.

mod body;
mod evolve;
mod particles;
mod tree;

pub use body::{Erosion, MaterialBody, MaterialError, Resolution};
pub use evolve::{erode, extrapolate, reinitialize};
pub use particles::{MaterialParticles, Seeding};
pub use tree::{KeptValues, MaterialTree};
