//! Coarsening of the stencil, and the transfers between levels.
//!
//! Cell-centred, after McAdams, Sifakis and Teran (2010), section 4: a coarse cell
//! covers `2^D` fine cells; it has a known pressure if any child does, is an
//! unknown if any child is, and is excluded otherwise. A coarse face's coupling is
//! the mean of the fine couplings across it, so that uniform media give the same
//! stencil on every level, and a thin solid that blocks half a coarse face halves
//! its coupling.
//!
//! Prolongation is trilinear (weights 3/4 and 1/4 per axis), reading mirror
//! images beyond the grid's sides (a Neumann wall); restriction is its exact
//! transpose, scaled by `4 / 2^D` because the coarse equations carry `(2h)^2`
//! where the fine ones carry `h^2`.

use super::level::{Level, mirror_into_ghosts};
use crate::system::CellRole;
use meltburn_levelset::array::{strides_of, unravel};
use rayon::prelude::*;

/// Sum of the fine couplings across the face between coarse cells
/// `upper - e_axis` and `upper` (interior indices).
fn interface<const D: usize>(fine: &Level<D>, axis: usize, upper: [usize; D]) -> f32 {
    let mut sum = 0.0;
    for corner in 0..(1usize << D) {
        if corner >> axis & 1 == 1 {
            continue;
        }
        let f: [usize; D] =
            std::array::from_fn(|b| 2 * upper[b] + if b == axis { 0 } else { corner >> b & 1 });
        if (0..D).all(|b| f[b] < fine.shape[b]) {
            sum += fine.coupling[axis][fine.padded_index(f)];
        }
    }
    sum
}

/// The next coarser level of `fine`.
pub(crate) fn coarsen<const D: usize>(fine: &Level<D>) -> Level<D> {
    let shape: [usize; D] = std::array::from_fn(|a| fine.shape[a].div_ceil(2));
    let padded: [usize; D] = std::array::from_fn(|a| shape[a] + 2);
    let strides = strides_of(padded);
    let len: usize = padded.iter().product();
    let interior = |c: usize| -> Option<[usize; D]> {
        let p = unravel(c, &padded, &strides);
        (0..D)
            .all(|a| p[a] >= 1 && p[a] <= shape[a])
            .then(|| std::array::from_fn(|a| p[a] - 1))
    };
    let roles: Vec<CellRole> = (0..len)
        .into_par_iter()
        .with_min_len(1024)
        .map(|c| {
            let Some(index) = interior(c) else {
                return CellRole::Excluded;
            };
            let mut role = CellRole::Excluded;
            for corner in 0..(1usize << D) {
                let f: [usize; D] = std::array::from_fn(|a| 2 * index[a] + (corner >> a & 1));
                if (0..D).any(|a| f[a] >= fine.shape[a]) {
                    continue;
                }
                match fine.roles[fine.padded_index(f)] {
                    CellRole::Known => return CellRole::Known,
                    CellRole::Unknown => role = CellRole::Unknown,
                    CellRole::Excluded => {}
                }
            }
            role
        })
        .collect();
    let face_children = (1usize << (D - 1)) as f32;
    let coupling: [Vec<f32>; D] = std::array::from_fn(|a| {
        (0..len)
            .into_par_iter()
            .with_min_len(1024)
            .map(|c| match interior(c) {
                Some(index)
                    if index[a] > 0
                        && roles[c] == CellRole::Unknown
                        && roles[c - strides[a]] == CellRole::Unknown =>
                {
                    interface(fine, a, index) / face_children
                }
                _ => 0.0,
            })
            .collect()
    });
    let dirichlet: Vec<f32> = (0..len)
        .into_par_iter()
        .with_min_len(1024)
        .map(|c| {
            if roles[c] != CellRole::Unknown {
                return 0.0;
            }
            let Some(index) = interior(c) else {
                return 0.0;
            };
            let mut total = 0.0;
            for corner in 0..(1usize << D) {
                let f: [usize; D] = std::array::from_fn(|a| 2 * index[a] + (corner >> a & 1));
                if (0..D).all(|a| f[a] < fine.shape[a]) {
                    total += fine.dirichlet[fine.padded_index(f)];
                }
            }
            // Fine couplings into a neighbour that is known at this level.
            for a in 0..D {
                if roles[c - strides[a]] == CellRole::Known {
                    total += interface(fine, a, index);
                }
                if roles[c + strides[a]] == CellRole::Known {
                    let mut upper = index;
                    upper[a] += 1;
                    total += interface(fine, a, upper);
                }
            }
            total / face_children
        })
        .collect();
    Level::assemble(shape, roles, coupling, dirichlet)
}

/// `fine.x += P coarse.x` on the fine unknowns; fills `coarse.x`'s ghost cells
/// with mirror images first.
pub(crate) fn prolong_add<const D: usize>(coarse: &mut Level<D>, fine: &mut Level<D>) {
    mirror_into_ghosts(&mut coarse.x, &coarse.padded, &coarse.strides);
    let coarse = &*coarse;
    let (shape, strides) = (fine.shape, fine.strides);
    let rows = super::level::row_offsets(&fine.padded, &strides);
    let len = shape[D - 1];
    let inverse = &fine.inverse_diagonal;
    let last = D - 1;
    // Per axis, the coarse cell holding fine index f and the one on f's side
    // (padded coarse indices), weighted 3/4 and 1/4.
    let pair = |f: usize| -> [usize; 2] {
        let home = f / 2 + 1;
        [home, if f % 2 == 1 { home + 1 } else { home - 1 }]
    };
    fine.x
        .par_chunks_mut(strides[0])
        .enumerate()
        .skip(1)
        .take(shape[0])
        .for_each(|(plane, xs)| {
            for &row in &rows {
                // The padded index of the row's first cell, and the coarse rows it reads.
                let start = plane * strides[0] + row;
                let p = unravel(start, &fine.padded, &strides);
                let mut bases = [(0usize, 0.0f32); 4];
                let combos = 1usize << (D - 1);
                for (corner, base) in bases.iter_mut().enumerate().take(combos) {
                    let mut c = 0;
                    let mut w = 1.0;
                    for a in 0..last {
                        let side = corner >> a & 1;
                        c += pair(p[a] - 1)[side] * coarse.strides[a];
                        w *= if side == 0 { 0.75 } else { 0.25 };
                    }
                    *base = (c, w);
                }
                let out = &mut xs[row..row + len];
                for (k, x) in out.iter_mut().enumerate() {
                    if inverse[start + k] == 0.0 {
                        continue;
                    }
                    let [home, side] = pair(k);
                    let mut sum = 0.0;
                    for &(base, w) in &bases[..combos] {
                        sum += w * (0.75 * coarse.x[base + home] + 0.25 * coarse.x[base + side]);
                    }
                    *x += sum;
                }
            }
        });
}

/// Work arrays of [`restrict`].
#[derive(Debug, Default)]
pub(crate) struct RestrictionScratch {
    passes: Vec<Vec<f32>>,
}

/// One pass of the transposed trilinear interpolation along `axis`: from `input`
/// (padded shape `from`) to `output` (the same with `axis` coarsened), reading
/// only interior input indices along `axis`, then folding the ghost layers.
fn restrict_axis<const D: usize>(
    input: &[f32],
    from: [usize; D],
    axis: usize,
    output: &mut Vec<f32>,
) -> [usize; D] {
    let fine = from[axis] - 2;
    let coarse = fine.div_ceil(2);
    let mut to = from;
    to[axis] = coarse + 2;
    let in_strides = strides_of(from);
    let out_strides = strides_of(to);
    output.clear();
    output.resize(to.iter().product(), 0.0);
    const WEIGHTS: [f32; 4] = [0.25, 0.75, 0.75, 0.25];
    // Blocks of the arrays in which `axis` is the slowest index.
    let inner = in_strides[axis];
    let in_block = from[axis] * inner;
    let out_block = to[axis] * inner;
    debug_assert_eq!(out_strides[axis], inner);
    if inner == 1 {
        output
            .par_chunks_mut(to[axis])
            .zip(input.par_chunks(from[axis]))
            .for_each(|(out, inp)| {
                for (j, o) in out.iter_mut().enumerate() {
                    let mut sum = 0.0;
                    for (k, w) in WEIGHTS.iter().enumerate() {
                        let f = (2 * j + k).wrapping_sub(2);
                        if f != 0 && f <= fine {
                            sum += w * inp[f];
                        }
                    }
                    *o = sum;
                }
                out[1] += out[0];
                out[0] = 0.0;
                let n = out.len();
                out[n - 2] += out[n - 1];
                out[n - 1] = 0.0;
            });
        return to;
    }
    output
        .par_chunks_mut(out_block)
        .zip(input.par_chunks(in_block))
        .for_each(|(out, inp)| {
            for j in 0..to[axis] {
                let row = &mut out[j * inner..(j + 1) * inner];
                for (k, w) in WEIGHTS.iter().enumerate() {
                    // Padded fine index 2j + k - 2, interior only.
                    let f = (2 * j + k).wrapping_sub(2);
                    if f == 0 || f > fine {
                        continue;
                    }
                    let src = &inp[f * inner..(f + 1) * inner];
                    for (o, s) in row.iter_mut().zip(src) {
                        *o += w * s;
                    }
                }
            }
            // Fold the ghost layers onto the cells they mirror.
            let (low, rest) = out.split_at_mut(inner);
            for (i, g) in rest[..inner].iter_mut().zip(low.iter_mut()) {
                *i += *g;
                *g = 0.0;
            }
            let last = (to[axis] - 1) * inner;
            let (body, high) = out.split_at_mut(last);
            for (i, g) in body[last - inner..].iter_mut().zip(high.iter_mut()) {
                *i += *g;
                *g = 0.0;
            }
        });
    to
}

/// `coarse.b = (4 / 2^D) P^T fine.r` on the coarse unknowns (zero elsewhere).
pub(crate) fn restrict<const D: usize>(
    fine: &Level<D>,
    coarse: &mut Level<D>,
    scratch: &mut RestrictionScratch,
) {
    scratch.passes.resize_with(D, Vec::new);
    let mut shape = fine.padded;
    for (pass, axis) in (0..D).rev().enumerate() {
        let (done, todo) = scratch.passes.split_at_mut(pass);
        let source: &[f32] = if pass == 0 { &fine.r } else { &done[pass - 1] };
        shape = restrict_axis(source, shape, axis, &mut todo[0]);
    }
    debug_assert_eq!(shape, coarse.padded);
    let scale = 4.0 / (1usize << D) as f32;
    let result = &scratch.passes[D - 1];
    coarse
        .b
        .par_iter_mut()
        .zip(result.par_iter().zip(coarse.roles.par_iter()))
        .with_min_len(4096)
        .for_each(|(b, (r, role))| {
            *b = if *role == CellRole::Unknown {
                scale * r
            } else {
                0.0
            }
        });
}
