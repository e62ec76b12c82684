//! Dense `D`-dimensional arrays in C order.

use rayon::prelude::*;
use std::ops::{Index, IndexMut};
use thiserror::Error;

/// The data given does not fit the shape asked for.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[error("an array of shape {shape:?} needs {expected} values, got {actual}")]
pub struct ShapeError {
    /// The shape asked for.
    pub shape: Vec<usize>,
    /// The number of values the shape holds.
    pub expected: usize,
    /// The number of values given.
    pub actual: usize,
}

/// A dense array of shape `shape`, stored in C order: the last index varies
/// fastest, so entry `[i, j, k]` of a 3D array sits at `(i ny + j) nz + k`, as in
/// a C-contiguous numpy array.
#[derive(Clone, Debug, PartialEq)]
pub struct Array<T, const D: usize> {
    shape: [usize; D],
    strides: [usize; D],
    data: Vec<T>,
}

/// C-order strides of `shape`.
pub fn strides_of<const D: usize>(shape: [usize; D]) -> [usize; D] {
    let mut strides = [1; D];
    for a in (0..D.saturating_sub(1)).rev() {
        strides[a] = strides[a + 1] * shape[a + 1];
    }
    strides
}

/// Advances a multi-index in C order within `shape`; returns false after the last.
#[inline]
pub fn next_index<const D: usize>(index: &mut [usize; D], shape: &[usize; D]) -> bool {
    for a in (0..D).rev() {
        index[a] += 1;
        if index[a] < shape[a] {
            return true;
        }
        index[a] = 0;
    }
    false
}

impl<T: Clone, const D: usize> Array<T, D> {
    /// An array of `shape` with every entry `value`.
    pub fn new(shape: [usize; D], value: T) -> Self {
        Self {
            shape,
            strides: strides_of(shape),
            data: vec![value; shape.iter().product()],
        }
    }

    /// Sets every entry to `value`.
    pub fn fill(&mut self, value: T) {
        self.data.fill(value);
    }

    /// Makes this an array of `shape`, keeping its storage where it is large
    /// enough (work arrays shared by fields of different shapes). The entries
    /// are unspecified afterwards, `value` where storage was added.
    pub fn reshape(&mut self, shape: [usize; D], value: T) {
        if shape != self.shape {
            self.data.resize(shape.iter().product(), value);
            self.shape = shape;
            self.strides = strides_of(shape);
        }
    }
}

impl<T, const D: usize> Array<T, D> {
    /// Wraps `data`, laid out in C order, as an array of `shape`.
    pub fn from_vec(shape: [usize; D], data: Vec<T>) -> Result<Self, ShapeError> {
        let expected: usize = shape.iter().product();
        if data.len() != expected {
            return Err(ShapeError {
                shape: shape.to_vec(),
                expected,
                actual: data.len(),
            });
        }
        Ok(Self {
            shape,
            strides: strides_of(shape),
            data,
        })
    }

    /// The array of `shape` whose entry at each index is `value(index)`, filled in
    /// parallel over the first axis.
    pub fn from_fn_par<F>(shape: [usize; D], value: F) -> Self
    where
        T: Send,
        F: Fn([usize; D]) -> T + Sync,
    {
        let strides = strides_of(shape);
        let len: usize = shape.iter().product();
        let row = strides[0].max(1);
        let mut data = Vec::with_capacity(len);
        (0..len)
            .into_par_iter()
            .with_min_len(row)
            .map(|linear| value(unravel(linear, &shape, &strides)))
            .collect_into_vec(&mut data);
        Self {
            shape,
            strides,
            data,
        }
    }

    /// Entries along each axis.
    pub fn shape(&self) -> [usize; D] {
        self.shape
    }

    /// C-order strides.
    pub fn strides(&self) -> [usize; D] {
        self.strides
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.data.len()
    }

    /// Whether the array holds no entries.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Linear position of `index` in the data.
    #[inline]
    pub fn linear(&self, index: [usize; D]) -> usize {
        let mut offset = 0;
        for a in 0..D {
            debug_assert!(index[a] < self.shape[a]);
            offset += index[a] * self.strides[a];
        }
        offset
    }

    /// Multi-index of linear position `linear`.
    #[inline]
    pub fn unravel(&self, linear: usize) -> [usize; D] {
        unravel(linear, &self.shape, &self.strides)
    }

    /// The data in C order.
    pub fn as_slice(&self) -> &[T] {
        &self.data
    }

    /// The data in C order, mutable.
    pub fn as_mut_slice(&mut self) -> &mut [T] {
        &mut self.data
    }

    /// The data in C order, by value.
    pub fn into_vec(self) -> Vec<T> {
        self.data
    }

    /// Calls `update(index, entry)` for every entry, in parallel over the first axis.
    pub fn par_update<F>(&mut self, update: F)
    where
        T: Send,
        F: Fn([usize; D], &mut T) + Sync,
    {
        let shape = self.shape;
        let row = self.strides[0].max(1);
        self.data
            .par_chunks_mut(row)
            .enumerate()
            .for_each(|(first, chunk)| {
                let mut index = [0; D];
                index[0] = first;
                for entry in chunk.iter_mut() {
                    update(index, entry);
                    next_index_within_row(&mut index, &shape);
                }
            });
    }
}

/// Multi-index of linear position `linear` for C-order `strides`.
#[inline]
pub fn unravel<const D: usize>(
    linear: usize,
    shape: &[usize; D],
    strides: &[usize; D],
) -> [usize; D] {
    let mut index = [0; D];
    let mut rest = linear;
    for a in 0..D {
        index[a] = rest / strides[a];
        rest -= index[a] * strides[a];
        debug_assert!(index[a] < shape[a] || shape[a] == 0);
    }
    index
}

/// Advances `index` over every axis but the first (which the caller owns).
#[inline]
fn next_index_within_row<const D: usize>(index: &mut [usize; D], shape: &[usize; D]) {
    for a in (1..D).rev() {
        index[a] += 1;
        if index[a] < shape[a] {
            return;
        }
        index[a] = 0;
    }
}

impl<T, const D: usize> Index<[usize; D]> for Array<T, D> {
    type Output = T;
    #[inline]
    fn index(&self, index: [usize; D]) -> &T {
        &self.data[self.linear(index)]
    }
}

impl<T, const D: usize> IndexMut<[usize; D]> for Array<T, D> {
    #[inline]
    fn index_mut(&mut self, index: [usize; D]) -> &mut T {
        let linear = self.linear(index);
        &mut self.data[linear]
    }
}

impl<const D: usize> Array<f32, D> {
    /// Largest absolute value, or 0 for an empty array.
    pub fn max_abs(&self) -> f32 {
        self.data
            .par_iter()
            .with_min_len(4096)
            .map(|v| v.abs())
            .reduce(|| 0.0, f32::max)
    }

    /// Whether every entry is finite.
    pub fn all_finite(&self) -> bool {
        self.data
            .par_iter()
            .with_min_len(4096)
            .all(|v| v.is_finite())
    }

    /// Sum of all entries, accumulated in `f64` in a fixed order so that the result
    /// does not depend on how the work was split between threads.
    pub fn sum(&self) -> f64 {
        deterministic_sum(&self.data, |v| f64::from(*v))
    }
}

/// Chunk length of [`deterministic_sum`]: the partial sums are fixed by the data
/// alone, never by scheduling.
const SUM_CHUNK: usize = 1 << 14;

/// `sum_i term(values[i])` in `f64`, parallel over fixed chunks whose partial sums
/// are added in order, so the result is bit-for-bit reproducible.
pub fn deterministic_sum<T: Sync>(values: &[T], term: impl Fn(&T) -> f64 + Sync) -> f64 {
    let partials: Vec<f64> = values
        .par_chunks(SUM_CHUNK)
        .map(|chunk| chunk.iter().map(&term).sum::<f64>())
        .collect();
    partials.iter().sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn c_order_matches_numpy() {
        let a = Array::from_vec([2, 3, 4], (0..24).collect::<Vec<i32>>()).unwrap();
        assert_eq!(a[[1, 2, 3]], 23);
        assert_eq!(a[[1, 0, 2]], 14);
        assert_eq!(a.strides(), [12, 4, 1]);
        assert_eq!(a.unravel(14), [1, 0, 2]);
    }

    #[test]
    fn from_vec_checks_length() {
        let err = Array::from_vec([2, 2], vec![1.0f32; 3]).unwrap_err();
        assert_eq!(err.expected, 4);
    }

    #[test]
    fn parallel_fill_and_update_visit_every_index_once() {
        let a = Array::from_fn_par([5, 7, 3], |[i, j, k]| (i * 100 + j * 10 + k) as u32);
        for (linear, v) in a.as_slice().iter().enumerate() {
            let [i, j, k] = a.unravel(linear);
            assert_eq!(*v, (i * 100 + j * 10 + k) as u32);
        }
        let mut b = Array::new([5, 7, 3], 0u32);
        b.par_update(|[i, j, k], v| *v = (i * 100 + j * 10 + k) as u32);
        assert_eq!(a, b);
    }

    #[test]
    fn sum_is_reproducible_and_exact_for_integers() {
        let a = Array::from_fn_par([64, 64, 64], |[i, j, k]| (i + j + k) as f32);
        let expected = 3.0 * 64.0 * 64.0 * (63.0 * 64.0 / 2.0);
        assert_eq!(a.sum(), expected);
        assert_eq!(a.sum(), a.sum());
    }
}
