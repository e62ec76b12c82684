//! Transmittance toward a directional light, per cell.

use meltburn_levelset::sample::{self, Boundary};
use meltburn_levelset::{Array, Grid};
use nalgebra::Vector3;

/// Optical depth given to fully solid material per metre: obstacles are opaque.
pub const SOLID_EXTINCTION: f64 = 1e4;

/// `T(x) = exp(-int_0^inf sigma(x + s l) ds)` at every cell centre, for the unit
/// direction `to_light` toward the light, marched in steps of half a cell until the
/// ray leaves the domain. `sigma = extinction * density`, plus `SOLID_EXTINCTION`
/// inside obstacles (where their signed distance `solid` is negative).
pub fn light_transmittance(
    grid: &Grid<3>,
    density: &Array<f32, 3>,
    solid: Option<&Array<f32, 3>>,
    extinction: f64,
    to_light: Vector3<f64>,
) -> Array<f32, 3> {
    let ds = 0.5 * grid.dx();
    let offset = [0.5; 3];
    Array::from_fn_par(grid.cells(), |index| {
        let start = Vector3::from(grid.cell_center(index));
        let mut depth = 0.0;
        let mut s = ds;
        loop {
            let p: [f64; 3] = (start + s * to_light).into();
            if !grid.contains(p) {
                break;
            }
            let x = grid.index_coordinate(p, offset);
            let mut sigma =
                extinction * f64::from(sample::linear(density, x, [Boundary::Clamp; 3]));
            if solid.is_some_and(|solid| sample::linear(solid, x, [Boundary::Clamp; 3]) < 0.0) {
                sigma += SOLID_EXTINCTION;
            }
            depth += sigma * ds;
            if depth > 30.0 {
                break;
            }
            s += ds;
        }
        (-depth).exp() as f32
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_medium_attenuates_exponentially_with_depth() {
        // Beer-Lambert: T = exp(-sigma d) for light straight from above.
        let grid = Grid::new([0.0; 3], [0.2, 2.0, 0.2], [4, 40, 4]).unwrap();
        let density = Array::new(grid.cells(), 1.0);
        let t = light_transmittance(&grid, &density, None, 2.0, Vector3::y());
        for j in [0, 10, 30] {
            let depth = 2.0 - grid.cell_center([1, j, 1])[1];
            let expected = (-2.0 * depth).exp();
            let got = f64::from(t[[1, j, 1]]);
            // Half-cell steps: the march stops within one step of the boundary.
            assert!(
                (got / expected - 1.0).abs() < 2.0 * 0.5 * grid.dx() * 2.0 + 1e-6,
                "{got} vs {expected}"
            );
        }
    }
}
