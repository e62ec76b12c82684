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

/// Fraction along the edge from a negative `a` to a non-negative `b` at which the
/// linear interpolant vanishes.
#[inline]
fn crossing(a: f64, b: f64) -> f64 {
    a / (a - b)
}

/// The measure of `{f < 0}` in a triangle of area `area` with vertex values `f`.
fn triangle_fraction(f: [f64; 3]) -> f64 {
    let negative = f.iter().filter(|v| **v < 0.0).count();
    match negative {
        0 => 0.0,
        3 => 1.0,
        1 => {
            let i = f.iter().position(|v| *v < 0.0).unwrap_or(0);
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            crossing(f[i], f[j]) * crossing(f[i], f[k])
        }
        _ => {
            let i = f.iter().position(|v| *v >= 0.0).unwrap_or(0);
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            1.0 - crossing(-f[i], -f[j]) * crossing(-f[i], -f[k])
        }
    }
}

fn tet_volume(p: [[f64; 3]; 4]) -> f64 {
    let e: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|a| p[i + 1][a] - p[0][a]));
    let det = e[0][0] * (e[1][1] * e[2][2] - e[1][2] * e[2][1])
        - e[0][1] * (e[1][0] * e[2][2] - e[1][2] * e[2][0])
        + e[0][2] * (e[1][0] * e[2][1] - e[1][1] * e[2][0]);
    det.abs() / 6.0
}

/// The fraction of a tetrahedron where the linear function with vertex values `f`
/// is negative.
fn tetrahedron_fraction(f: [f64; 4]) -> f64 {
    let negative: Vec<usize> = (0..4).filter(|&i| f[i] < 0.0).collect();
    let positive: Vec<usize> = (0..4).filter(|&i| f[i] >= 0.0).collect();
    match negative.len() {
        0 => 0.0,
        4 => 1.0,
        1 => {
            let i = negative[0];
            positive.iter().map(|&j| crossing(f[i], f[j])).product()
        }
        3 => {
            let i = positive[0];
            1.0 - negative
                .iter()
                .map(|&j| crossing(-f[i], -f[j]))
                .product::<f64>()
        }
        _ => {
            // A prism between the negative edge and the four crossing points, in
            // the unit tetrahedron's barycentric frame (volume 1/6 there).
            let corner = |i: usize| -> [f64; 3] {
                let mut p = [0.0; 3];
                if i > 0 {
                    p[i - 1] = 1.0;
                }
                p
            };
            let point = |i: usize, j: usize| -> [f64; 3] {
                let t = crossing(f[i], f[j]);
                let (a, b) = (corner(i), corner(j));
                std::array::from_fn(|k| a[k] + t * (b[k] - a[k]))
            };
            let (a0, b0) = (negative[0], negative[1]);
            let (c, d) = (positive[0], positive[1]);
            let prism = [
                corner(a0),
                point(a0, c),
                point(a0, d),
                corner(b0),
                point(b0, c),
                point(b0, d),
            ];
            let v = tet_volume([prism[0], prism[1], prism[2], prism[3]])
                + tet_volume([prism[1], prism[2], prism[3], prism[4]])
                + tet_volume([prism[2], prism[3], prism[4], prism[5]]);
            v * 6.0
        }
    }
}

/// The area (2D) or volume (3D) of `{phi < 0}`, in m^2 or m^3.
pub fn negative_measure<const D: usize>(phi: &Array<f32, D>, grid: &Grid<D>) -> f64 {
    let shape = phi.shape();
    let strides = phi.strides();
    let dx = grid.dx();
    // Cubes between padded samples: index k along an axis spans from sample k - 1
    // to sample k (samples -1 and n sit on the walls, holding their neighbour's
    // value), so there are n + 1 of them, the first and last half a cell wide.
    let cubes: [usize; D] = shape.map(|n| n + 1);
    let mut index = [0usize; D];
    let mut total = 0.0;
    loop {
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
        let corners: Vec<f64> = (0..1usize << D).map(value).collect();
        if corners.iter().all(|v| *v < 0.0) {
            total += size;
        } else if corners.iter().any(|v| *v < 0.0) {
            // The fraction of a box where its simplices' linear interpolant is
            // negative does not change when the box is stretched along an axis.
            if D == 2 {
                for t in SQUARE_TRIANGLES {
                    total += 0.5 * size * triangle_fraction(t.map(|c| corners[c]));
                }
            } else {
                for t in KUHN_TETRAHEDRA {
                    total += size / 6.0 * tetrahedron_fraction(t.map(|c| corners[c]));
                }
            }
        }
        if !crate::array::next_index(&mut index, &cubes) {
            break;
        }
    }
    total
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
