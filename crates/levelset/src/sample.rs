//! Multilinear interpolation of gridded samples.
//!
//! Positions are given in continuous index space (see
//! [`Grid::index_coordinate`](crate::Grid::index_coordinate)): sample `n` of an axis
//! sits at coordinate `n`.

use crate::Array;

/// What a sample position beyond the first or last sample along an axis reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Boundary {
    /// The nearest sample: values are held constant past the ends.
    Clamp,
    /// The samples repeat with period equal to their count along the axis.
    Periodic,
}

/// The two samples bracketing coordinate `x` along an axis of `n` samples, and
/// the weight of the second.
#[inline]
fn bracket(x: f64, n: usize, boundary: Boundary) -> (usize, usize, f64) {
    if n == 1 {
        return (0, 0, 0.0);
    }
    match boundary {
        Boundary::Clamp => {
            let xc = x.clamp(0.0, (n - 1) as f64);
            let lower = (xc.floor() as usize).min(n - 2);
            (lower, lower + 1, xc - lower as f64)
        }
        Boundary::Periodic => {
            let period = n as f64;
            let xw = x.rem_euclid(period);
            let lower = (xw.floor() as usize).min(n - 1);
            (lower, (lower + 1) % n, xw - lower as f64)
        }
    }
}

/// Visits the `2^D` samples around `x` with their multilinear weights.
#[inline]
fn for_each_corner<const D: usize>(
    array: &Array<f32, D>,
    x: [f64; D],
    boundary: [Boundary; D],
    mut visit: impl FnMut(f32, f64),
) {
    let shape = array.shape();
    let strides = array.strides();
    let mut lower = [0usize; D];
    let mut upper = [0usize; D];
    let mut t = [0f64; D];
    for a in 0..D {
        let (l, u, w) = bracket(x[a], shape[a], boundary[a]);
        lower[a] = l * strides[a];
        upper[a] = u * strides[a];
        t[a] = w;
    }
    let data = array.as_slice();
    for corner in 0..(1usize << D) {
        let mut offset = 0;
        let mut weight = 1.0;
        for a in 0..D {
            if corner >> a & 1 == 1 {
                offset += upper[a];
                weight *= t[a];
            } else {
                offset += lower[a];
                weight *= 1.0 - t[a];
            }
        }
        visit(data[offset], weight);
    }
}

/// Multilinear interpolation of `array` at index-space position `x`.
#[inline]
pub fn linear<const D: usize>(array: &Array<f32, D>, x: [f64; D], boundary: [Boundary; D]) -> f32 {
    let mut value = 0.0f64;
    for_each_corner(array, x, boundary, |v, w| value += w * f64::from(v));
    value as f32
}

/// Multilinear interpolation at `x` together with the smallest and largest of the
/// samples it blends: the bounds a limited MacCormack or BFECC step clamps to
/// (Selle, Fedkiw, Kim, Liu, Rossignac 2008, section 3).
#[inline]
pub fn linear_with_range<const D: usize>(
    array: &Array<f32, D>,
    x: [f64; D],
    boundary: [Boundary; D],
) -> (f32, f32, f32) {
    let mut value = 0.0f64;
    let mut min = f32::INFINITY;
    let mut max = f32::NEG_INFINITY;
    for_each_corner(array, x, boundary, |v, w| {
        value += w * f64::from(v);
        min = min.min(v);
        max = max.max(v);
    });
    (value as f32, min, max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproduces_affine_functions_exactly() {
        let a = Array::from_fn_par([6, 5, 4], |[i, j, k]| {
            (1.0 + 2.0 * i as f64 - 0.5 * j as f64 + 3.0 * k as f64) as f32
        });
        let x = [2.3, 1.7, 2.9];
        let expected = 1.0 + 2.0 * 2.3 - 0.5 * 1.7 + 3.0 * 2.9;
        let v = linear(&a, x, [Boundary::Clamp; 3]);
        assert!((f64::from(v) - expected).abs() < 1e-5);
    }

    #[test]
    fn clamps_beyond_the_ends() {
        let a = Array::from_fn_par([4, 4], |[i, _]| i as f32);
        assert_eq!(linear(&a, [-3.0, 1.0], [Boundary::Clamp; 2]), 0.0);
        assert_eq!(linear(&a, [9.0, 1.0], [Boundary::Clamp; 2]), 3.0);
    }

    #[test]
    fn periodic_wraps_around() {
        let a = Array::from_fn_par([4, 1], |[i, _]| i as f32);
        // Halfway between the last sample (3) and the first (0) again.
        assert_eq!(linear(&a, [3.5, 0.0], [Boundary::Periodic; 2]), 1.5);
        assert_eq!(linear(&a, [-0.5, 0.0], [Boundary::Periodic; 2]), 1.5);
        assert_eq!(linear(&a, [5.0, 0.0], [Boundary::Periodic; 2]), 1.0);
    }

    #[test]
    fn range_brackets_the_value() {
        let a = Array::from_fn_par([3, 3], |[i, j]| (i * 3 + j) as f32);
        let (v, lo, hi) = linear_with_range(&a, [0.5, 0.5], [Boundary::Clamp; 2]);
        assert_eq!((v, lo, hi), (2.0, 0.0, 4.0));
    }
}
