//! Implicit shapes: signed distance functions, negative inside.
//!
//! Every shape reports a signed distance and a bounding box. Primitives give the
//! exact Euclidean distance; the CSG combinations give the usual min / max bound,
//! which is exact outside a union and inside an intersection and a lower bound on
//! |distance| elsewhere (enough for inside tests and for narrow bands that are
//! reinitialised afterwards). Closed triangle meshes (3D) go through parry.

mod csg;
mod mesh;
mod polygon;
mod primitives;

pub use csg::{Difference, Intersection, Union};
pub use mesh::{MeshError, TriangleMeshShape};
pub use polygon::Polygon;
pub use primitives::{Capsule, Cuboid, Cylinder, Sphere, Torus};

use std::fmt::Debug;
use thiserror::Error;

/// An axis-aligned box, `min <= max` on every axis unless empty.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb<const D: usize> {
    /// Lower corner.
    pub min: [f64; D],
    /// Upper corner.
    pub max: [f64; D],
}

impl<const D: usize> Aabb<D> {
    /// The smallest box holding both.
    pub fn union(&self, other: &Self) -> Self {
        Self {
            min: std::array::from_fn(|a| self.min[a].min(other.min[a])),
            max: std::array::from_fn(|a| self.max[a].max(other.max[a])),
        }
    }

    /// The overlap of both (empty when `min > max` somewhere).
    pub fn intersection(&self, other: &Self) -> Self {
        Self {
            min: std::array::from_fn(|a| self.min[a].max(other.min[a])),
            max: std::array::from_fn(|a| self.max[a].min(other.max[a])),
        }
    }

    /// Whether the box holds no point.
    pub fn is_empty(&self) -> bool {
        (0..D).any(|a| self.min[a] > self.max[a])
    }

    /// Whether the two boxes overlap with positive volume.
    pub fn overlaps(&self, other: &Self) -> bool {
        (0..D).all(|a| self.min[a] < other.max[a] && other.min[a] < self.max[a])
    }

    /// Whether `point` is inside the closed box.
    pub fn contains(&self, point: [f64; D]) -> bool {
        (0..D).all(|a| point[a] >= self.min[a] && point[a] <= self.max[a])
    }
}

/// A shape given implicitly by a signed distance function, negative inside.
pub trait SignedDistance<const D: usize>: Send + Sync + Debug {
    /// Signed distance from `point` to the surface: negative inside.
    fn signed_distance(&self, point: [f64; D]) -> f64;

    /// A box holding the whole shape.
    fn bounds(&self) -> Aabb<D>;

    /// Whether `point` is inside or on the surface.
    fn contains(&self, point: [f64; D]) -> bool {
        self.signed_distance(point) <= 0.0
    }
}

/// A shape parameter is out of range.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("{shape}: {parameter} = {value} is invalid: {requirement}")]
pub struct ParameterError {
    /// The kind of shape.
    pub shape: &'static str,
    /// The parameter's name.
    pub parameter: &'static str,
    /// The value given.
    pub value: f64,
    /// What the value must satisfy.
    pub requirement: &'static str,
}

/// Fails unless `value` is finite.
pub(crate) fn require_finite(
    shape: &'static str,
    parameter: &'static str,
    values: &[f64],
) -> Result<(), ParameterError> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(&value) => Err(ParameterError {
            shape,
            parameter,
            value,
            requirement: "must be a finite number",
        }),
        None => Ok(()),
    }
}

/// Fails unless `value` is finite and positive.
pub(crate) fn require_positive(
    shape: &'static str,
    parameter: &'static str,
    value: f64,
) -> Result<(), ParameterError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ParameterError {
            shape,
            parameter,
            value,
            requirement: "must be a positive finite number",
        })
    }
}

#[inline]
pub(crate) fn norm<const D: usize>(v: [f64; D]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}
