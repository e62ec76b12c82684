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
    /// Speed of the fuel leaving its surface, m/s.
    pub rate: f64,
    /// The unit direction the fuel leaves in, like a nozzle's; `None`: along
    /// the surface's outward normal. With a direction `d`, a face of the
    /// surface normal to axis `a` carries `rate d_a` where the fuel leaves
    /// through it (`d . n > 0`, `n` the outward normal) and is a wall
    /// elsewhere.
    pub direction: Option<[f64; D]>,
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

    /// The one definition of what a fuel source's direction may be: finite
    /// and not zero. Returns it scaled to unit length.
    pub fn unit_direction(direction: [f64; D]) -> Result<[f64; D], FluidError> {
        let length = direction.iter().map(|v| v * v).sum::<f64>().sqrt();
        check(
            "fuel source direction's length",
            length,
            |v| v > 0.0,
            "must be a direction: finite and not zero",
        )?;
        Ok(direction.map(|v| v / length))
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
            let velocity = match source.direction {
                None => source.rate * normal,
                Some(d) if d[a] * normal > 0.0 => source.rate * d[a],
                Some(_) => 0.0,
            };
            faces.push((a, f, velocity as f32));
        }
    }
    PreparedFuelSource { phi, faces }
}

#[cfg(test)]
mod tests {
    use super::*;
    use meltburn_levelset::shapes::Cuboid;

    fn nozzle(direction: Option<[f64; 2]>) -> PreparedFuelSource<2> {
        // A block 0.2 m wide and 0.1 m high standing on the floor of a 1 m box.
        let grid = Grid::new([0.0; 2], [1.0, 1.0], [20, 20]).unwrap();
        let shape = Arc::new(Cuboid::new([0.4, -1.0], [0.6, 0.1]).unwrap());
        let solid = Array::from_fn_par(grid.cells(), |i| {
            shape.signed_distance(grid.cell_center(i)) < 0.0
        });
        let source = FuelSource {
            shape,
            rate: 2.0,
            direction,
        };
        prepare_fuel_source(&grid, &solid, &source)
    }

    #[test]
    fn a_source_injects_along_its_normals_or_only_where_its_direction_leaves() {
        // Along the normals: out of the top (+y) and both sides (-x, +x).
        let everywhere = nozzle(None);
        let flux = |faces: &[(usize, usize, f32)], axis: usize| -> f64 {
            faces
                .iter()
                .filter(|f| f.0 == axis)
                .map(|f| f64::from(f.2.abs()))
                .sum()
        };
        assert!(flux(&everywhere.faces, 0) > 0.0 && flux(&everywhere.faces, 1) > 0.0);
        // Upward like a nozzle: the sides are walls, the top carries the rate.
        let up = nozzle(Some([0.0, 1.0]));
        assert_eq!(flux(&up.faces, 0), 0.0);
        // (The floor's faces under the block's edge have no normal to speak of
        // and carry nothing in either mode.)
        let top: Vec<f32> = up.faces.iter().filter(|f| f.0 == 1).map(|f| f.2).collect();
        assert!(top.iter().all(|&v| v == 0.0 || v == 2.0), "{top:?}");
        assert_eq!(top.iter().filter(|&&v| v == 2.0).count(), 4, "{top:?}");
        // Slanted at 45 degrees toward +x: the +x side and the top leave,
        // each with its component of the velocity; the -x side is a wall.
        let slant = FuelSource::<2>::unit_direction([1.0, 1.0]).unwrap();
        let slanted = nozzle(Some(slant));
        let component = (2.0 * std::f64::consts::FRAC_1_SQRT_2) as f32;
        assert!(
            slanted
                .faces
                .iter()
                .all(|f| f.2 == 0.0 || (f.2 - component).abs() < 1e-6),
            "{:?}",
            slanted.faces
        );
        assert!(flux(&slanted.faces, 0) > 0.0);
        assert!(FuelSource::<2>::unit_direction([0.0, 0.0]).is_err());
        assert!(FuelSource::<2>::unit_direction([f64::NAN, 1.0]).is_err());
    }
}
