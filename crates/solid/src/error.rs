//! What can go wrong building or advancing a solid.

use thiserror::Error;

/// A solid that cannot be built or advanced.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SolidError {
    /// A material or integration parameter is out of range.
    #[error("{parameter} = {value} is invalid: {requirement}")]
    Parameter {
        /// Its name.
        parameter: &'static str,
        /// The value given.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// An element refers to a vertex that does not exist.
    #[error("element {element} refers to vertex {vertex}, but there are {count} vertices")]
    Index {
        /// The element.
        element: usize,
        /// The vertex it names.
        vertex: usize,
        /// How many vertices there are.
        count: usize,
    },
    /// An element has (nearly) no volume at rest.
    #[error(
        "element {element} has rest volume {volume:e} (of a typical {typical:e}): remove \
         degenerate or inverted tetrahedra from the rest mesh"
    )]
    Degenerate {
        /// The element.
        element: usize,
        /// Its signed rest volume.
        volume: f64,
        /// The mean volume, for scale.
        typical: f64,
    },
    /// A vertex to pin does not exist.
    #[error("pinned vertex {vertex} does not exist: the mesh has {count} vertices")]
    Pin {
        /// The vertex named.
        vertex: usize,
        /// How many vertices there are.
        count: usize,
    },
    /// The collision library refused a shape.
    #[error("the collision library refused the shape: {0}")]
    Collision(String),
    /// The implicit solve failed.
    #[error("the implicit solve failed: {0}")]
    Solver(String),
}
