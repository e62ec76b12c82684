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
#[inline(always)]
pub(crate) fn bracket(x: f64, n: usize, boundary: Boundary) -> (usize, usize, f64) {
    if n == 1 {
        return (0, 0, 0.0);
    }
    match boundary {
        Boundary::Clamp => {
            let xc = x.clamp(0.0, (n - 1) as f64);
            // xc >= 0, so truncation is the floor (and needs no libm call).
            let lower = (xc as usize).min(n - 2);
            (lower, lower + 1, xc - lower as f64)
        }
        Boundary::Periodic => {
            let period = n as f64;
            let xw = x.rem_euclid(period);
            let lower = (xw as usize).min(n - 1);
            (lower, (lower + 1) % n, xw - lower as f64)
        }
    }
}

/// The `2^D` samples around `x`, corner `c` holding the sample whose index is
/// the upper one along axis `a` when bit `a` of `c` is set, and the weights of
/// the upper samples along each axis.
#[inline(always)]
fn corners<const D: usize>(
    array: &Array<f32, D>,
    x: [f64; D],
    boundary: [Boundary; D],
) -> ([f32; 8], [f64; D]) {
    debug_assert!(D <= 3, "interpolation is for two and three dimensions");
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
    let mut values = [0f32; 8];
    for (corner, value) in values.iter_mut().enumerate().take(1 << D) {
        let mut offset = 0;
        for a in 0..D {
            offset += if corner >> a & 1 == 1 {
                upper[a]
            } else {
                lower[a]
            };
        }
        *value = data[offset];
    }
    (values, t)
}

/// [`corners`] with each axis's bracket ([`bracket`]) already found: the
/// lower and upper sample indices and the upper one's weight.
#[inline(always)]
fn corners_bracketed<const D: usize>(
    array: &Array<f32, D>,
    brackets: [(usize, usize, f64); D],
) -> ([f32; 8], [f64; D]) {
    let strides = array.strides();
    let data = array.as_slice();
    let mut values = [0f32; 8];
    for (corner, value) in values.iter_mut().enumerate().take(1 << D) {
        let mut offset = 0;
        for a in 0..D {
            let (lower, upper, _) = brackets[a];
            offset += strides[a] * if corner >> a & 1 == 1 { upper } else { lower };
        }
        *value = data[offset];
    }
    (values, std::array::from_fn(|a| brackets[a].2))
}

/// [`linear`] with each axis's bracket already found, for callers that
/// sample several arrays on shared brackets (the components of a MAC
/// velocity share half of theirs).
#[inline(always)]
pub(crate) fn linear_bracketed<const D: usize>(
    array: &Array<f32, D>,
    brackets: [(usize, usize, f64); D],
) -> f32 {
    let (values, t) = corners_bracketed(array, brackets);
    blend(&values, &t) as f32
}

/// Blends the corners of [`corners`] axis by axis.
#[inline(always)]
fn blend<const D: usize>(values: &[f32; 8], t: &[f64; D]) -> f64 {
    let mut v = [0f64; 8];
    for (blended, value) in v.iter_mut().zip(values) {
        *blended = f64::from(*value);
    }
    let mut count = 1 << D;
    for ta in t {
        count /= 2;
        for c in 0..count {
            v[c] = v[2 * c] + ta * (v[2 * c + 1] - v[2 * c]);
        }
    }
    v[0]
}

/// Multilinear interpolation of `array` at index-space position `x`.
#[inline]
pub fn linear<const D: usize>(array: &Array<f32, D>, x: [f64; D], boundary: [Boundary; D]) -> f32 {
    let (values, t) = corners(array, x, boundary);
    blend(&values, &t) as f32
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
    let (values, t) = corners(array, x, boundary);
    let used = &values[..1 << D];
    let min = used.iter().copied().fold(f32::INFINITY, f32::min);
    let max = used.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    (blend(&values, &t) as f32, min, max)
}

/// Multilinear interpolation of an array of `C`-vectors at index-space position
/// `x`, each component blended alike, with the smallest and largest of the
/// samples it blends per component (the bounds of a limited MacCormack step).
#[inline]
pub fn linear_vector_with_range<const D: usize, const C: usize>(
    array: &Array<[f32; C], D>,
    x: [f64; D],
    boundary: [Boundary; D],
) -> ([f32; C], [f32; C], [f32; C]) {
    debug_assert!(D <= 3, "interpolation is for two and three dimensions");
    let shape = array.shape();
    let strides = array.strides();
    let mut base = 0;
    let mut step = [0usize; D];
    let mut t = [0f32; D];
    for a in 0..D {
        let (l, u, w) = bracket(x[a], shape[a], boundary[a]);
        base += l * strides[a];
        // Periodic brackets can wrap, so the upper sample is stored as an offset
        // from the lower one along this axis.
        step[a] = (u * strides[a]).wrapping_sub(l * strides[a]);
        t[a] = w as f32;
    }
    let data = array.as_slice();
    let mut values = [[0f32; C]; 8];
    for (corner, value) in values.iter_mut().enumerate().take(1 << D) {
        let mut offset = base;
        for a in 0..D {
            if corner >> a & 1 == 1 {
                offset = offset.wrapping_add(step[a]);
            }
        }
        *value = data[offset];
    }
    let mut min = values[0];
    let mut max = values[0];
    for value in &values[1..1 << D] {
        for c in 0..C {
            min[c] = min[c].min(value[c]);
            max[c] = max[c].max(value[c]);
        }
    }
    let mut count = 1 << D;
    for ta in t {
        count /= 2;
        for corner in 0..count {
            for c in 0..C {
                let (lo, hi) = (values[2 * corner][c], values[2 * corner + 1][c]);
                values[corner][c] = lo + ta * (hi - lo);
            }
        }
    }
    (values[0], min, max)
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
