//! Normals and curvature of a level set.

use crate::{Array, Grid};

/// `grad phi / |grad phi|` at cell `index` (central differences, one-sided at the
/// walls); zero where the gradient vanishes.
pub fn normal<const D: usize>(phi: &Array<f32, D>, grid: &Grid<D>, index: [usize; D]) -> [f64; D] {
    let g = gradient(phi, grid, index);
    let length = g.iter().map(|v| v * v).sum::<f64>().sqrt();
    if length > 0.0 {
        g.map(|v| v / length)
    } else {
        [0.0; D]
    }
}

/// `grad phi` at cell `index` by central differences (one-sided at the walls).
pub fn gradient<const D: usize>(
    phi: &Array<f32, D>,
    grid: &Grid<D>,
    index: [usize; D],
) -> [f64; D] {
    let shape = phi.shape();
    std::array::from_fn(|a| {
        let mut lo = index;
        let mut hi = index;
        lo[a] = index[a].saturating_sub(1);
        hi[a] = (index[a] + 1).min(shape[a] - 1);
        let span = (hi[a] - lo[a]) as f64 * grid.dx();
        if span > 0.0 {
            (f64::from(phi[hi]) - f64::from(phi[lo])) / span
        } else {
            0.0
        }
    })
}

/// Mean curvature `kappa = div(grad phi / |grad phi|)` at interior cell `index`,
/// from the standard second-order central formula (Osher and Fedkiw, *Level Set
/// Methods and Dynamic Implicit Surfaces*, equation 1.8 and its 3D form): the sum
/// of the principal curvatures (1/R for a circle, 2/R for a sphere). Cells on the
/// walls use their interior neighbour's stencil.
pub fn curvature<const D: usize>(phi: &Array<f32, D>, grid: &Grid<D>, index: [usize; D]) -> f64 {
    let shape = phi.shape();
    let h = grid.dx();
    let c: [usize; D] =
        std::array::from_fn(|a| index[a].clamp(1, shape[a].saturating_sub(2).max(1)));
    let at = |offset: [isize; D]| -> f64 {
        let i: [usize; D] = std::array::from_fn(|a| {
            (c[a] as isize + offset[a]).clamp(0, shape[a] as isize - 1) as usize
        });
        f64::from(phi[i])
    };
    let unit =
        |a: usize, s: isize| -> [isize; D] { std::array::from_fn(|b| if b == a { s } else { 0 }) };
    let first: [f64; D] = std::array::from_fn(|a| (at(unit(a, 1)) - at(unit(a, -1))) / (2.0 * h));
    let second = |a: usize, b: usize| -> f64 {
        if a == b {
            (at(unit(a, 1)) - 2.0 * at([0; D]) + at(unit(a, -1))) / (h * h)
        } else {
            let both = |sa: isize, sb: isize| -> [isize; D] {
                std::array::from_fn(|k| {
                    if k == a {
                        sa
                    } else if k == b {
                        sb
                    } else {
                        0
                    }
                })
            };
            (at(both(1, 1)) - at(both(1, -1)) - at(both(-1, 1)) + at(both(-1, -1))) / (4.0 * h * h)
        }
    };
    let g2: f64 = first.iter().map(|v| v * v).sum();
    if g2 == 0.0 {
        return 0.0;
    }
    // kappa = (|g|^2 tr(H) - g^T H g) / |g|^3.
    let mut trace = 0.0;
    let mut quadratic = 0.0;
    for a in 0..D {
        trace += second(a, a);
        for b in 0..D {
            quadratic += first[a] * second(a, b) * first[b];
        }
    }
    (g2 * trace - quadratic) / g2.powf(1.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_normals_point_outward_and_curvature_is_two_over_the_radius() {
        let grid = Grid::new([0.0; 3], [1.0; 3], [64; 3]).unwrap();
        let phi = Array::from_fn_par(grid.cells(), |i| {
            let p = grid.cell_center(i);
            (p.iter().map(|v| (v - 0.5).powi(2)).sum::<f64>().sqrt() - 0.3) as f32
        });
        let index = [50, 40, 30];
        let n = normal(&phi, &grid, index);
        let p = grid.cell_center(index);
        let r = p.iter().map(|v| (v - 0.5).powi(2)).sum::<f64>().sqrt();
        for a in 0..3 {
            assert!(
                (n[a] - (p[a] - 0.5) / r).abs() < 1e-3,
                "normal {n:?} at {p:?}"
            );
        }
        let k = curvature(&phi, &grid, index);
        assert!(
            (k - 2.0 / r).abs() < 0.02 * 2.0 / r,
            "curvature {k} vs {}",
            2.0 / r
        );
        let grid2 = Grid::new([0.0; 2], [1.0; 2], [64; 2]).unwrap();
        let circle = Array::from_fn_par(grid2.cells(), |i| {
            let p = grid2.cell_center(i);
            (((p[0] - 0.5).powi(2) + (p[1] - 0.5).powi(2)).sqrt() - 0.3) as f32
        });
        let k2 = curvature(&circle, &grid2, [51, 32]);
        let r2 = grid2.cell_center([51, 32])[0] - 0.5;
        assert!((k2 - 1.0 / r2).abs() < 0.02 / r2, "{k2}");
    }
}
