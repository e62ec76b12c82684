//! The area (2D) or volume (3D) inside a level set, with sub-cell accuracy.
//!
//! The cell-centre samples are joined into simplices (each square of four
//! neighbouring centres into two triangles, each cube of eight into the six
//! tetrahedra around its main diagonal, as in Kuhn's triangulation); within each
//! simplex `phi` is linear, and the part where it is negative is measured exactly.
//! The half cells between the outermost centres and the domain's walls count
//! too, with the boundary cell's values carried out to the wall (constant
//! extension), so a liquid touching a wall is measured up to the wall.

use crate::{Array, Grid};
use meltburn_mesh::boundary::negative_fraction;

/// The six tetrahedra of Kuhn's triangulation of the unit cube, as corner numbers
/// (bit `a` set: the upper corner along axis `a`); they share the diagonal 0-7.
pub(crate) const KUHN_TETRAHEDRA: [[usize; 4]; 6] = [
    [0, 1, 3, 7],
    [0, 3, 2, 7],
    [0, 2, 6, 7],
    [0, 6, 4, 7],
    [0, 4, 5, 7],
    [0, 5, 1, 7],
];

/// The two triangles of a square, as corner numbers.
pub(crate) const SQUARE_TRIANGLES: [[usize; 3]; 2] = [[0, 1, 3], [0, 3, 2]];

/// The area (2D) or volume (3D) of `{phi < 0}`, in m^2 or m^3.
pub fn negative_measure<const D: usize>(phi: &Array<f32, D>, grid: &Grid<D>) -> f64 {
    // Cubes between padded samples: index k along an axis spans from sample k - 1
    // to sample k (samples -1 and n sit on the walls, holding their neighbour's
    // value), so there are n + 1 of them, the first and last half a cell wide.
    let cubes: [usize; D] = phi.shape().map(|n| n + 1);
    let mut index = [0usize; D];
    let mut total = 0.0;
    loop {
        total += cube_measure(phi, grid.dx(), index);
        if !crate::array::next_index(&mut index, &cubes) {
            break;
        }
    }
    total
}

/// The part of [`negative_measure`] in the 2^D cubes around the cell centre
/// `cell`: all that a change of `phi` at that centre alone can change.
pub fn negative_measure_around<const D: usize>(
    phi: &Array<f32, D>,
    grid: &Grid<D>,
    cell: [usize; D],
) -> f64 {
    (0..1usize << D)
        .map(|corner| {
            // The cubes spanning samples (i - 1, i) and (i, i + 1) along each axis.
            let index: [usize; D] = std::array::from_fn(|a| cell[a] + (corner >> a & 1));
            cube_measure(phi, grid.dx(), index)
        })
        .sum()
}

/// The negative measure of the cube `index` between padded samples.
fn cube_measure<const D: usize>(phi: &Array<f32, D>, dx: f64, index: [usize; D]) -> f64 {
    let shape = phi.shape();
    let strides = phi.strides();
    let mut size = 1.0;
    for a in 0..D {
        size *= if index[a] == 0 || index[a] == shape[a] {
            0.5 * dx
        } else {
            dx
        };
    }
    let value = |corner: usize| -> f64 {
        let offset: usize = (0..D)
            .map(|a| {
                let sample = (index[a] + (corner >> a & 1))
                    .saturating_sub(1)
                    .min(shape[a] - 1);
                sample * strides[a]
            })
            .sum();
        f64::from(phi.as_slice()[offset])
    };
    let mut corners = [0.0f64; 8];
    for (c, v) in corners.iter_mut().enumerate().take(1 << D) {
        *v = value(c);
    }
    let corners = &corners[..1 << D];
    if corners.iter().all(|v| *v < 0.0) {
        return size;
    }
    if !corners.iter().any(|v| *v < 0.0) {
        return 0.0;
    }
    // The fraction of a box where its simplices' linear interpolant is
    // negative does not change when the box is stretched along an axis.
    if D == 2 {
        SQUARE_TRIANGLES
            .iter()
            .map(|t| {
                let [p, q, r] = t.map(|c| corners[c]);
                0.5 * size * negative_fraction::<2>(&[p, q, r, 0.0])
            })
            .sum()
    } else {
        KUHN_TETRAHEDRA
            .iter()
            .map(|t| size / 6.0 * negative_fraction::<3>(&t.map(|c| corners[c])))
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planes_are_measured_exactly_up_to_the_walls() {
        // A pool up to y = 0.37 and a tilted one: the interpolant is exact for
        // planes, and the wall strips extend the boundary values.
        let grid = Grid::new([0.0; 2], [1.0; 2], [10, 10]).unwrap();
        let pool = Array::from_fn_par(grid.cells(), |i| (grid.cell_center(i)[1] - 0.37) as f32);
        assert!((negative_measure(&pool, &grid) - 0.37).abs() < 1e-6);
        let grid3 = Grid::new([0.0; 3], [1.0, 1.0, 0.5], [8, 8, 4]).unwrap();
        let tilted = Array::from_fn_par(grid3.cells(), |i| {
            let [x, y, _] = grid3.cell_center(i);
            (y - 0.4 - 0.1 * (x - 0.5)) as f32
        });
        // Between the centres along x the surface is the plane; in the half-cell
        // strips at the walls it is held at the boundary centres' heights.
        let h = 0.125;
        let inner: f64 = 0.4 * (1.0 - h);
        let strips =
            h / 2.0 * (0.4 + 0.1 * (0.5 - h / 2.0)) + h / 2.0 * (0.4 - 0.1 * (0.5 - h / 2.0));
        let exact = 0.5 * (inner + strips);
        let got = negative_measure(&tilted, &grid3);
        assert!((got - exact).abs() < 1e-6, "{got} vs {exact}");
    }

    #[test]
    fn the_measure_around_a_centre_is_what_changing_it_changes() {
        let grid = Grid::new([0.0; 3], [1.2, 1.0, 0.8], [6, 5, 4]).unwrap();
        let mut phi = Array::from_fn_par(grid.cells(), |i| {
            let p = grid.cell_center(i);
            (p.iter().map(|v| (v - 0.4).powi(2)).sum::<f64>().sqrt() - 0.3) as f32
        });
        for cell in [[0, 0, 0], [2, 2, 1], [5, 4, 3]] {
            let (total, around) = (
                negative_measure(&phi, &grid),
                negative_measure_around(&phi, &grid, cell),
            );
            let at = phi.linear(cell);
            phi.as_mut_slice()[at] -= 0.1;
            let change = negative_measure(&phi, &grid) - total;
            let local = negative_measure_around(&phi, &grid, cell) - around;
            assert!((change - local).abs() < 1e-12, "{change} vs {local}");
        }
    }

    #[test]
    fn sphere_volume_converges_at_second_order() {
        let mut errors = Vec::new();
        for n in [16, 32, 64] {
            let grid = Grid::new([0.0; 3], [1.0; 3], [n; 3]).unwrap();
            let phi = Array::from_fn_par(grid.cells(), |i| {
                let p = grid.cell_center(i);
                (p.iter().map(|v| (v - 0.5).powi(2)).sum::<f64>().sqrt() - 0.35) as f32
            });
            let exact = 4.0 / 3.0 * std::f64::consts::PI * 0.35f64.powi(3);
            errors.push((negative_measure(&phi, &grid) - exact).abs() / exact);
        }
        let order = (errors[0] / errors[2]).log2() / 2.0;
        assert!(order > 1.7, "errors {errors:?}");
    }
}
