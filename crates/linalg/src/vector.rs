//! Vector kernels of the iterative solvers, parallel and reproducible: every
//! reduction adds fixed chunks in a fixed order, so results do not depend on how
//! threads were scheduled (a resumed run must repeat an uninterrupted one bit for
//! bit).

use rayon::prelude::*;

/// Entries per parallel work item; also the reduction's chunk length.
const CHUNK: usize = 1 << 14;

/// `sum_i x_i y_i`.
#[inline]
pub fn dot(x: &[f64], y: &[f64]) -> f64 {
    let partials: Vec<f64> = x
        .par_chunks(CHUNK)
        .zip(y.par_chunks(CHUNK))
        .map(|(a, b)| a.iter().zip(b).map(|(p, q)| p * q).sum::<f64>())
        .collect();
    partials.iter().sum()
}

/// `sum_i x_i` over the entries where `mask` holds.
#[inline]
pub fn masked_sum(x: &[f64], mask: &[bool]) -> f64 {
    let partials: Vec<f64> = x
        .par_chunks(CHUNK)
        .zip(mask.par_chunks(CHUNK))
        .map(|(a, m)| {
            a.iter()
                .zip(m)
                .filter(|(_, m)| **m)
                .map(|(v, _)| *v)
                .sum::<f64>()
        })
        .collect();
    partials.iter().sum()
}

/// `max_i |x_i|`.
#[inline]
pub fn max_abs(x: &[f64]) -> f64 {
    x.par_chunks(CHUNK)
        .map(|a| a.iter().fold(0.0f64, |m, v| m.max(v.abs())))
        .reduce(|| 0.0, f64::max)
}

/// `y += alpha x`.
#[inline]
pub fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    y.par_chunks_mut(CHUNK)
        .zip(x.par_chunks(CHUNK))
        .for_each(|(ys, xs)| {
            for (yi, xi) in ys.iter_mut().zip(xs) {
                *yi += alpha * xi;
            }
        });
}

/// `y = x + beta y`.
#[inline]
pub fn xpby(x: &[f64], beta: f64, y: &mut [f64]) {
    y.par_chunks_mut(CHUNK)
        .zip(x.par_chunks(CHUNK))
        .for_each(|(ys, xs)| {
            for (yi, xi) in ys.iter_mut().zip(xs) {
                *yi = xi + beta * *yi;
            }
        });
}

/// The vector kernels conjugate gradients runs on.
pub trait Kernels {
    /// `sum_i x_i y_i`.
    fn dot(&self, x: &[f64], y: &[f64]) -> f64;
    /// `max_i |x_i|`.
    fn max_abs(&self, x: &[f64]) -> f64;
    /// `y += alpha x`.
    fn axpy(&self, alpha: f64, x: &[f64], y: &mut [f64]);
    /// `y = x + beta y`.
    fn xpby(&self, x: &[f64], beta: f64, y: &mut [f64]);
}

/// The parallel kernels above, for systems of a grid's size: their
/// reductions add fixed chunks in a fixed order.
#[derive(Clone, Copy, Debug, Default)]
pub struct Parallel;

impl Kernels for Parallel {
    #[inline]
    fn dot(&self, x: &[f64], y: &[f64]) -> f64 {
        dot(x, y)
    }
    #[inline]
    fn max_abs(&self, x: &[f64]) -> f64 {
        max_abs(x)
    }
    #[inline]
    fn axpy(&self, alpha: f64, x: &[f64], y: &mut [f64]) {
        axpy(alpha, x, y);
    }
    #[inline]
    fn xpby(&self, x: &[f64], beta: f64, y: &mut [f64]) {
        xpby(x, beta, y);
    }
}

/// Plain loops in order on one thread, for systems a few tens of thousands
/// of unknowns in size (a solid's Newton step, whose products and
/// triangular solves take the threads), where the parallel kernels' work
/// items are too few to pay for themselves.
#[derive(Clone, Copy, Debug, Default)]
pub struct Serial;

impl Kernels for Serial {
    #[inline]
    fn dot(&self, x: &[f64], y: &[f64]) -> f64 {
        x.iter().zip(y).map(|(a, b)| a * b).sum()
    }
    #[inline]
    fn max_abs(&self, x: &[f64]) -> f64 {
        x.iter().fold(0.0f64, |m, v| m.max(v.abs()))
    }
    #[inline]
    fn axpy(&self, alpha: f64, x: &[f64], y: &mut [f64]) {
        for (yi, xi) in y.iter_mut().zip(x) {
            *yi += alpha * xi;
        }
    }
    #[inline]
    fn xpby(&self, x: &[f64], beta: f64, y: &mut [f64]) {
        for (yi, xi) in y.iter_mut().zip(x) {
            *yi = xi + beta * *yi;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernels() {
        let x: Vec<f64> = (0..100_000).map(|i| (i % 7) as f64 - 3.0).collect();
        let y: Vec<f64> = (0..100_000).map(|i| (i % 5) as f64).collect();
        let exact: f64 = x.iter().zip(&y).map(|(a, b)| a * b).sum();
        assert_eq!(dot(&x, &y), exact);
        assert_eq!(max_abs(&x), 3.0);
        let mut z = y.clone();
        axpy(2.0, &x, &mut z);
        assert_eq!(z[10], y[10] + 2.0 * x[10]);
        xpby(&x, 0.5, &mut z);
        assert_eq!(z[10], x[10] + 0.5 * (y[10] + 2.0 * x[10]));
        // The serial kernels agree, the sum to rounding (it is added in
        // another order).
        assert!((Serial.dot(&x, &y) - exact).abs() <= 1e-12 * exact.abs().max(1.0));
        assert_eq!(Serial.max_abs(&x), 3.0);
        let (mut parallel, mut serial) = (y.clone(), y.clone());
        Parallel.axpy(0.5, &x, &mut parallel);
        Serial.axpy(0.5, &x, &mut serial);
        Parallel.xpby(&x, 0.25, &mut parallel);
        Serial.xpby(&x, 0.25, &mut serial);
        assert_eq!(parallel, serial);
        let mask: Vec<bool> = (0..100_000).map(|i| i % 2 == 0).collect();
        let even: f64 = x.iter().step_by(2).sum();
        assert_eq!(masked_sum(&x, &mask), even);
    }
}
