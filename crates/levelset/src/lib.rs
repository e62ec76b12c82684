//! Uniform grids and level sets for meltburn.
//!
//! This crate holds what every Eulerian solver of meltburn shares:
//!
//! * [`Grid`]: a uniform grid of cubic cells over an axis-aligned box, in two or
//!   three dimensions (the dimension is the const parameter `D`);
//! * [`Array`]: a dense `D`-dimensional array in C order (`[i, j, k]`, `k` fastest),
//!   the storage of every cell-centred and face-centred field;
//! * [`MacVelocity`]: a staggered (MAC) velocity field, one face array per axis;
//! * [`sample`]: multilinear interpolation with clamped or periodic boundaries;
//! * [`advection`]: semi-Lagrangian and limited MacCormack transport of gridded fields;
//! * [`material`]: the material-space tree matched to a red-green mesh, and the
//!   level set equations on it;
//! * [`shapes`]: implicit shapes (signed distance functions), constructive solid
//!   geometry, and closed triangle meshes.
//!
//! Precision: fields are stored as `f32` (half the memory traffic of `f64` in the
//! grid loops); geometry, positions and reductions are `f64`.

pub mod advection;
pub mod array;
pub mod barrier;
pub mod extrapolate;
pub mod geometry;
pub mod grid;
pub mod mac;
pub mod material;
pub mod measure;
pub mod particle_level_set;
pub mod random;
pub mod reinit;
pub mod sample;
pub mod shapes;
pub mod surface;
pub mod velocity_advection;
pub mod weno;

pub use array::Array;
pub use grid::{Grid, GridError};
pub use mac::MacVelocity;
