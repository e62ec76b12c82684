//! Why a material-space mesh cannot be built.

use thiserror::Error;

/// A lattice or refinement request that cannot be honoured.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum MeshError {
    /// The lattice spacing is not a positive finite number.
    #[error("the lattice spacing is {0}; it must be a positive finite length")]
    Spacing(f64),
    /// The lattice origin has a coordinate that is NaN or infinite.
    #[error("the lattice origin {0:?} has a coordinate that is not a finite number")]
    Origin(Vec<f64>),
    /// Too few cells along an axis.
    #[error(
        "the lattice has {cells} cells along axis {axis}; it needs at least {minimum} \
         (a BCC lattice needs two cubes along an axis to hold one octahedron)"
    )]
    Cells {
        /// The axis.
        axis: usize,
        /// The cells asked for.
        cells: usize,
        /// The fewest allowed.
        minimum: usize,
    },
    /// The refinement depth cannot be represented.
    #[error(
        "{levels} refinement levels over {cells} cells need {bits} bits of lattice \
         coordinate; at most {limit} are supported: use fewer levels or a coarser lattice"
    )]
    Depth {
        /// The levels asked for.
        levels: u8,
        /// The most cells along an axis.
        cells: usize,
        /// Bits those need.
        bits: u32,
        /// Bits supported.
        limit: u32,
    },
    /// The mesh would not fit in memory; the message gives the estimate.
    #[error("{0}: use a coarser spacing or a smaller shape")]
    Memory(String),
    /// A mesh snapshot cannot be read back; the message says why.
    #[error("the material mesh's snapshot cannot be read: {0}")]
    Snapshot(String),
}
