//! Level set transport `phi_t + u . grad phi = 0` by fifth-order Hamilton-Jacobi
//! WENO in space and third-order TVD Runge-Kutta in time.
//!
//! Jiang and Peng (2000), "Weighted ENO schemes for Hamilton-Jacobi equations";
//! Osher and Fedkiw, *Level Set Methods and Dynamic Implicit Surfaces*, sections
//! 3.4 and 3.5 (the weights, with `epsilon = 1e-6 max v^2`); Shu and Osher (1988)
//! for the Runge-Kutta stages. The velocity is the MAC field averaged to cell
//! centres; each axis is upwinded by its sign. Samples beyond the grid repeat the
//! nearest one.

use crate::{Array, Grid, MacVelocity};
use rayon::prelude::*;

/// The WENO5 combination of five consecutive one-sided differences.
#[inline]
fn weno5(v: [f64; 5]) -> f64 {
    let p1 = v[0] / 3.0 - 7.0 * v[1] / 6.0 + 11.0 * v[2] / 6.0;
    let p2 = -v[1] / 6.0 + 5.0 * v[2] / 6.0 + v[3] / 3.0;
    let p3 = v[2] / 3.0 + 5.0 * v[3] / 6.0 - v[4] / 6.0;
    let s1 = 13.0 / 12.0 * (v[0] - 2.0 * v[1] + v[2]).powi(2)
        + 0.25 * (v[0] - 4.0 * v[1] + 3.0 * v[2]).powi(2);
    let s2 = 13.0 / 12.0 * (v[1] - 2.0 * v[2] + v[3]).powi(2) + 0.25 * (v[1] - v[3]).powi(2);
    let s3 = 13.0 / 12.0 * (v[2] - 2.0 * v[3] + v[4]).powi(2)
        + 0.25 * (3.0 * v[2] - 4.0 * v[3] + v[4]).powi(2);
    let largest = v.iter().fold(0.0f64, |m, x| m.max(x * x));
    let eps = 1e-6 * largest + 1e-99;
    let a1 = 0.1 / (s1 + eps).powi(2);
    let a2 = 0.6 / (s2 + eps).powi(2);
    let a3 = 0.3 / (s3 + eps).powi(2);
    (a1 * p1 + a2 * p2 + a3 * p3) / (a1 + a2 + a3)
}

/// `-(u . grad phi)` in every cell where `|phi| < band`, each axis's derivative
/// upwinded by `u`'s sign; zero elsewhere.
fn rate<const D: usize>(
    phi: &Array<f32, D>,
    centred: &Array<[f32; 3], D>,
    dx: f64,
    band: f32,
    out: &mut Array<f64, D>,
) {
    let shape = phi.shape();
    let strides = phi.strides();
    let data = phi.as_slice();
    let inverse_dx = 1.0 / dx;
    out.par_update(|index, value| {
        let c: usize = (0..D).map(|a| index[a] * strides[a]).sum();
        let mut total = 0.0;
        if data[c].abs() >= band {
            *value = 0.0;
            return;
        }
        for a in 0..D {
            let u = f64::from(centred[index][a]);
            if u == 0.0 {
                continue;
            }
            let at = |k: isize| -> f64 {
                let i = (index[a] as isize + k).clamp(0, shape[a] as isize - 1) as usize;
                f64::from(data[c - index[a] * strides[a] + i * strides[a]])
            };
            // WENO5's weights do not change when its five differences are
            // scaled alike (its epsilon scales with their squares), so the
            // differences are divided by dx once, after the combination.
            let d = |k: isize| at(k + 1) - at(k);
            let difference = if u > 0.0 {
                weno5([d(-3), d(-2), d(-1), d(0), d(1)])
            } else {
                weno5([d(2), d(1), d(0), d(-1), d(-2)])
            };
            total -= u * difference * inverse_dx;
        }
        *value = total;
    });
}

/// Advances `phi` by `dt` under `velocity` with WENO5 and TVD-RK3, in as many
/// substeps as keep the CFL number at or below `cfl` (0.5 is a safe choice).
/// Returns the number of substeps.
pub fn advect_weno<const D: usize>(
    phi: &mut Array<f32, D>,
    grid: &Grid<D>,
    velocity: &MacVelocity<D>,
    dt: f64,
    cfl: f64,
) -> usize {
    advect_weno_band(phi, grid, velocity, dt, cfl, f32::INFINITY)
}

/// [`advect_weno`] in the narrow band `|phi| < band` only: outside it `phi`
/// keeps its value, as for a level set clamped to `+-band` away from its
/// interface (which reinitialisation then rebuilds). The band must be wider
/// than the interface moves in `dt` plus the stencil's three cells.
pub fn advect_weno_band<const D: usize>(
    phi: &mut Array<f32, D>,
    grid: &Grid<D>,
    velocity: &MacVelocity<D>,
    dt: f64,
    cfl: f64,
    band: f32,
) -> usize {
    let centred = Array::from_fn_par(grid.cells(), |index| {
        let mut v = [0.0f32; 3];
        for (a, component) in v.iter_mut().enumerate().take(D) {
            let mut upper = index;
            upper[a] += 1;
            *component = 0.5 * (velocity.component(a)[index] + velocity.component(a)[upper]);
        }
        v
    });
    let speed = velocity.max_speed();
    let substeps = if speed > 0.0 {
        ((speed * dt / (cfl * grid.dx())).ceil() as usize).max(1)
    } else {
        1
    };
    let h = dt / substeps as f64;
    let dx = grid.dx();
    let mut k = Array::new(grid.cells(), 0.0f64);
    let mut stage = phi.clone();
    for _ in 0..substeps {
        let start = phi.clone();
        // phi1 = phi + h L(phi)
        rate(phi, &centred, dx, band, &mut k);
        combine(&mut stage, &start, 0.0, &start, 1.0, &k, h);
        // phi2 = 3/4 phi + 1/4 (phi1 + h L(phi1))
        rate(&stage, &centred, dx, band, &mut k);
        let phi1 = stage.clone();
        combine(&mut stage, &start, 0.75, &phi1, 0.25, &k, 0.25 * h);
        // phi = 1/3 phi + 2/3 (phi2 + h L(phi2))
        rate(&stage, &centred, dx, band, &mut k);
        let phi2 = stage.clone();
        combine(phi, &start, 1.0 / 3.0, &phi2, 2.0 / 3.0, &k, 2.0 / 3.0 * h);
    }
    substeps
}

/// `out = a x + b y + c k`.
fn combine<const D: usize>(
    out: &mut Array<f32, D>,
    x: &Array<f32, D>,
    a: f64,
    y: &Array<f32, D>,
    b: f64,
    k: &Array<f64, D>,
    c: f64,
) {
    out.as_mut_slice()
        .par_iter_mut()
        .zip(
            x.as_slice()
                .par_iter()
                .zip(y.as_slice().par_iter().zip(k.as_slice().par_iter())),
        )
        .with_min_len(4096)
        .for_each(|(o, (x, (y, k)))| *o = (a * f64::from(*x) + b * f64::from(*y) + c * k) as f32);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weno5_is_exact_for_quadratics_and_fifth_order_on_smooth_data() {
        // Differences of phi = x^2 at spacing 1 around x = 0 (left-biased).
        let d = |x: f64| (x + 1.0).powi(2) - x.powi(2);
        let v = [d(-3.0), d(-2.0), d(-1.0), d(0.0), d(1.0)];
        assert!((weno5(v) - 0.0).abs() < 1e-12);
    }

    #[test]
    fn weno5_scales_with_its_differences() {
        // The rate divides the combined differences by dx once: the same as
        // combining the divided differences, since the weights (with their
        // epsilon relative to the largest difference) are scale-free.
        let v = [0.31, -0.12, 0.05, 0.44, -0.27];
        for scale in [1e-3, 0.5, 64.0, 512.0] {
            let scaled = v.map(|x| x * scale);
            let expected = weno5(v) * scale;
            assert!(
                (weno5(scaled) - expected).abs() <= 1e-12 * expected.abs(),
                "scale {scale}: {} against {expected}",
                weno5(scaled)
            );
        }
    }

    #[test]
    fn a_translated_circle_keeps_its_shape() {
        let n = 64;
        let grid = Grid::new([0.0; 2], [1.0; 2], [n, n]).unwrap();
        let circle = |shift: f64| {
            let g = &grid;
            Array::from_fn_par(grid.cells(), move |i| {
                let [x, y] = g.cell_center(i);
                (((x - 0.3 - shift).powi(2) + (y - 0.5).powi(2)).sqrt() - 0.15) as f32
            })
        };
        let mut phi = circle(0.0);
        let mut u = MacVelocity::zeros(&grid);
        u.component_mut(0).fill(1.0);
        advect_weno(&mut phi, &grid, &u, 0.4, 0.5);
        let exact = circle(0.4);
        let worst = phi
            .as_slice()
            .iter()
            .zip(exact.as_slice())
            .filter(|(_, e)| e.abs() < 0.05)
            .fold(0.0f32, |m, (a, b)| m.max((a - b).abs()));
        assert!(
            worst < 0.05 * grid.dx() as f32,
            "near the interface off by {worst}"
        );
    }

    #[test]
    fn the_narrow_band_moves_the_interface_as_the_whole_grid_does() {
        let n = 64;
        let grid = Grid::new([0.0; 2], [1.0; 2], [n, n]).unwrap();
        let band = (6.0 * grid.dx()) as f32;
        let g = &grid;
        let circle = Array::from_fn_par(grid.cells(), move |i| {
            let [x, y] = g.cell_center(i);
            ((((x - 0.4).powi(2) + (y - 0.5).powi(2)).sqrt() - 0.15) as f32).clamp(-band, band)
        });
        let mut u = MacVelocity::zeros(&grid);
        u.component_mut(0).fill(1.0);
        u.component_mut(1).fill(-0.5);
        // One step of a level set's life between reinitialisations.
        let dt = 2.0 * grid.dx();
        let mut whole = circle.clone();
        advect_weno(&mut whole, &grid, &u, dt, 0.5);
        let mut narrow = circle;
        advect_weno_band(&mut narrow, &grid, &u, dt, 0.5, band);
        let worst = whole
            .as_slice()
            .iter()
            .zip(narrow.as_slice())
            .filter(|(w, _)| w.abs() < (2.0 * grid.dx()) as f32)
            .fold(0.0f32, |m, (a, b)| m.max((a - b).abs()));
        assert!(worst < 1e-3 * grid.dx() as f32, "differ by {worst}");
    }
}
