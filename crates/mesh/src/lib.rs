//! Material space for meltburn: the BCS (2D) and BCC (3D) lattices, red-green
//! refinement, and the boundary embedded in the mesh as the zero isocontour of a
//! level set on its vertices (Losasso, Irving, Guendelman and Fedkiw 2006,
//! sections III and IV; Molino, Bridson, Teran and Fedkiw 2003).
//!
//! * [`Lattice`]: the body-centred lattice over a box, with exact integer
//!   coordinates shared by every refinement level;
//! * [`RedGreenMesh`]: the red hierarchy, the closure that keeps it conforming,
//!   and the simulation elements;
//! * [`boundary`]: marching triangles / tetrahedra, the material's measure, and
//!   which elements hold material;
//! * [`components`]: the connected pieces of the material;
//! * [`quality`]: angles and conformity checks;
//! * [`primitives`]: closed triangle meshes of simple solids;
//! * [`memory`]: estimates checked before large allocations;
//! * [`snapshot`]: [`RedGreenMesh::snapshot`] and [`RedGreenMesh::from_snapshot`],
//!   a mesh as bytes and back, exactly (checkpoints of melting bodies).

pub mod boundary;
pub mod components;
mod error;
pub mod lattice;
pub mod memory;
pub mod patterns;
pub mod primitives;
pub mod quality;
pub mod red_green;
pub mod simplex;
pub mod snapshot;

pub use error::MeshError;
pub use lattice::Lattice;
pub use red_green::{Candidate, NewValues, RedGreenMesh, Remesh, inside_boundary, near_boundary};
