//! The sparse Hessian of an implicit step: the pattern of its lower
//! triangle over the free vertices, fixed by the elastic elements' stencils,
//! with each element's slots in it, the symbolic Cholesky factorisation
//! (AMD order) computed once per mesh, and the numeric factors built on it.

use crate::SolidError;
use crate::elements::{ElementSet, NONE};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{
    LltRef, SymbolicCholesky, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};
use rayon::prelude::*;

/// The sparsity pattern of the lower triangle of the Hessian over the free
/// vertices, its symbolic factorisation, and each elastic element's slots.
pub(crate) struct Pattern {
    compact: Vec<u32>,
    free: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    symbolic: SymbolicCholesky<usize>,
    slots: Vec<Vec<[u32; 144]>>,
}

impl std::fmt::Debug for Pattern {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Pattern")
            .field("free", &self.free)
            .field("nonzeros", &self.row_idx.len())
            .finish()
    }
}

fn failed(e: &dyn std::fmt::Debug) -> SolidError {
    SolidError::Solver(format!("{e:?}"))
}

impl Pattern {
    /// The pattern of `elastic` over the vertices with `free[v]`.
    pub(crate) fn new(free: &[bool], elastic: &[&dyn ElementSet]) -> Result<Self, SolidError> {
        let mut compact = vec![NONE; free.len()];
        let mut count = 0u32;
        for (v, &f) in free.iter().enumerate() {
            if f {
                compact[v] = count;
                count += 1;
            }
        }
        let n = count as usize;
        let mut below: Vec<Vec<u32>> = (0..n as u32).map(|v| vec![v]).collect();
        for set in elastic {
            for e in 0..set.count() {
                let s = set
                    .stencil(e)
                    .map(|v| if v == NONE { NONE } else { compact[v as usize] });
                for &a in &s {
                    for &b in &s {
                        if a != NONE && b != NONE && a > b {
                            below[b as usize].push(a);
                        }
                    }
                }
            }
        }
        let mut col_ptr = Vec::with_capacity(3 * n + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0);
        for (j, rows) in below.iter_mut().enumerate() {
            rows.sort_unstable();
            rows.dedup();
            for b in 0..3 {
                for &i in rows.iter() {
                    let first = if i as usize == j { b } else { 0 };
                    for a in first..3 {
                        row_idx.push(3 * i as usize + a);
                    }
                }
                col_ptr.push(row_idx.len());
            }
        }
        let structure =
            SymbolicSparseColMatRef::new_checked(3 * n, 3 * n, &col_ptr, None, &row_idx);
        let symbolic = factorize_symbolic_cholesky(
            structure,
            Side::Lower,
            SymmetricOrdering::Amd,
            Default::default(),
        )
        .map_err(|e| failed(&e))?;
        let mut pattern = Self {
            compact,
            free: n,
            col_ptr,
            row_idx,
            symbolic,
            slots: Vec::new(),
        };
        pattern.slots = elastic
            .iter()
            .map(|set| {
                (0..set.count())
                    .into_par_iter()
                    .map(|e| pattern.element_slots(&set.stencil(e)))
                    .collect()
            })
            .collect();
        Ok(pattern)
    }

    /// The compact index of vertex `v` ([`NONE`] if it is not free).
    pub(crate) fn compact(&self, v: u32) -> u32 {
        if v == NONE {
            NONE
        } else {
            self.compact[v as usize]
        }
    }

    /// How many vertices are free (the Hessian has three times as many rows).
    pub(crate) fn free(&self) -> usize {
        self.free
    }

    /// How many values the lower triangle stores.
    pub(crate) fn value_count(&self) -> usize {
        self.row_idx.len()
    }

    /// The slots of element `e` of elastic set `set`, row-major over its
    /// 12 x 12 Hessian ([`NONE`] above the diagonal and at fixed vertices).
    pub(crate) fn slots(&self, set: usize, e: usize) -> &[u32; 144] {
        &self.slots[set][e]
    }

    /// Where entry `(row, col)` of the lower triangle lives, if it is in the
    /// pattern.
    pub(crate) fn slot(&self, row: usize, col: usize) -> Option<usize> {
        let (start, end) = (self.col_ptr[col], self.col_ptr[col + 1]);
        self.row_idx[start..end]
            .binary_search(&row)
            .ok()
            .map(|k| start + k)
    }

    pub(crate) fn element_slots(&self, stencil: &[u32; 4]) -> [u32; 144] {
        let mut slots = [NONE; 144];
        for r in 0..12 {
            let a = self.compact(stencil[r / 3]);
            if a == NONE {
                continue;
            }
            for c in 0..12 {
                let b = self.compact(stencil[c / 3]);
                if b == NONE {
                    continue;
                }
                let (i, j) = (3 * a as usize + r % 3, 3 * b as usize + c % 3);
                if i >= j {
                    slots[12 * r + c] = self.slot(i, j).map_or(NONE, |s| s as u32);
                }
            }
        }
        slots
    }
}

/// The Cholesky factor of a step's Hessian, kept to answer later forces:
/// the values of `L` in the pattern's symbolic factorisation.
pub(crate) struct Factor(Vec<f64>);

/// The factorisations run on one thread: at these sizes (tens of thousands
/// of unknowns) faer's parallel supernodal kernels spend more time
/// synchronising than they save on two cores.
const PARALLELISM: Par = Par::Seq;

impl Factor {
    pub(crate) fn solve(&self, pattern: &Pattern, rhs: &[f64]) -> Vec<f64> {
        let mut x = rhs.to_vec();
        let size = x.len();
        let symbolic = &pattern.symbolic;
        let mut scratch = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(1, PARALLELISM));
        LltRef::new(symbolic, &self.0).solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(&mut x, size, 1),
            PARALLELISM,
            MemStack::new(&mut scratch),
        );
        x
    }
}

pub(crate) fn factorise(pattern: &Pattern, values: &[f64]) -> Result<Factor, SolidError> {
    let size = 3 * pattern.free;
    let structure =
        SymbolicSparseColMatRef::new_checked(size, size, &pattern.col_ptr, None, &pattern.row_idx);
    let matrix = SparseColMatRef::new(structure, values);
    let symbolic = &pattern.symbolic;
    let mut factor = vec![0.0; symbolic.len_val()];
    let mut scratch = MemBuffer::new(
        symbolic.factorize_numeric_llt_scratch::<f64>(PARALLELISM, Default::default()),
    );
    symbolic
        .factorize_numeric_llt(
            &mut factor,
            matrix,
            Side::Lower,
            Default::default(),
            PARALLELISM,
            MemStack::new(&mut scratch),
            Default::default(),
        )
        .map_err(|e| failed(&e))?;
    Ok(Factor(factor))
}
