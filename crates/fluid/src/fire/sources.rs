//! Where fuel comes from: kinematic objects injecting it through their surface,
//! and divergence bands.

use crate::FluidError;
use crate::error::check;
use meltburn_levelset::array::{strides_of, unravel};
use meltburn_levelset::shapes::SignedDistance;
use meltburn_levelset::{Array, Grid};
use std::sync::Arc;

/// A kinematic object that injects gaseous fuel through its surface.
#[derive(Clone, Debug)]
pub struct FuelSource<const D: usize> {
    /// The object.
    pub shape: Arc<dyn SignedDistance<D>>,
    /// Speed of the fuel leaving its surface, along the outward normal, m/s.
    pub rate: f64,
}

impl<const D: usize> FuelSource<D> {
    /// The one definition of what a fuel source's rate may be.
    pub fn check(rate: f64) -> Result<(), FluidError> {
        check(
            "fuel source rate",
            rate,
            |v| v >= 0.0,
            "must be zero or positive (m/s)",
        )
    }
}

/// A band that makes new fuel: `div u = rate` in the cells where `band < 0`,
/// which also become fuel.
#[derive(Clone, Debug, PartialEq)]
pub struct DivergenceBand<const D: usize> {
    /// The band's level set (negative inside), m.
    pub band: Array<f32, D>,
    /// Volume of gas made per volume and second, 1/s, per cell.
    pub rate: Array<f32, D>,
}

#[derive(Debug)]
pub(crate) struct PreparedFuelSource<const D: usize> {
    /// The source's level set pushed out by two cells: where new fuel appears.
    pub(crate) phi: Array<f32, D>,
    /// `(axis, face, velocity)` of the faces on its surface.
    pub(crate) faces: Vec<(usize, usize, f32)>,
}

/// The source's surface faces with their injection velocity, and its fuel region.
pub(crate) fn prepare_fuel_source<const D: usize>(
    grid: &Grid<D>,
    solid: &Array<bool, D>,
    source: &FuelSource<D>,
) -> PreparedFuelSource<D> {
    let width = 2.0 * grid.dx();
    let phi = Array::from_fn_par(grid.cells(), |i| {
        (source.shape.signed_distance(grid.cell_center(i)) - width) as f32
    });
    let h = 0.5 * grid.dx();
    let mut faces = Vec::new();
    for a in 0..D {
        let shape = grid.face_shape(a);
        let strides = strides_of(shape);
        let n = grid.cells()[a];
        for f in 0..shape.iter().product() {
            let face = unravel(f, &shape, &strides);
            let below = face[a] > 0 && {
                let mut c = face;
                c[a] -= 1;
                solid[c]
            };
            let above = face[a] < n && solid[face];
            if below == above {
                continue;
            }
            // Only faces between the source and the gas: the source must own the
            // solid side (its distance negative there).
            let x = grid.face_center(a, face);
            let d = source.shape.signed_distance(x);
            if d > h || d < -3.0 * h {
                continue;
            }
            let mut hi = x;
            let mut lo = x;
            hi[a] += h;
            lo[a] -= h;
            let normal = ((source.shape.signed_distance(hi) - source.shape.signed_distance(lo))
                / (2.0 * h))
                .clamp(-1.0, 1.0);
            faces.push((a, f, (source.rate * normal) as f32));
        }
    }
    PreparedFuelSource { phi, faces }
}
