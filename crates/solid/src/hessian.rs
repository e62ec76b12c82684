//! The sparse Hessian of an implicit step: the pattern of its lower
//! triangle over the free vertices, fixed by the elastic elements' stencils,
//! with each element's slots in it, the symbolic Cholesky factorisation
//! (AMD order) computed once per mesh, and the numeric factors built on it.
//!
//! A volume's Hessian is factored as it is: exactly for a static
//! equilibrium, and in a time step in single precision, as the
//! preconditioner of conjugate gradients with the Hessian in double
//! precision, which converge in a few iterations because the inertia keeps
//! the Hessian well conditioned ([`Purpose`]). A sheet's is not: its hinges
//! couple the tips of neighbouring triangles, two vertices apart, which
//! doubles the width of every separator of the elimination and nearly
//! triples the factor (3.57 million values against 1.38 million on the
//! 6,561-vertex cloth benchmark). Those couplings are weak beside the
//! membrane and the inertia, so the sheet factors a preconditioner `P` that
//! leaves them out (moved onto the diagonal, keeping `P >= H`), in single
//! precision, and solves `H x = b` by conjugate gradients with it: a few
//! iterations of a triangular solve pair and a product with `H` each, in
//! place of a factorisation of `H` three times as costly.

use crate::SolidError;
use crate::elements::{ElementSet, Local, NONE};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{
    LltRef, SymbolicCholesky, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::traits::ComplexField;
use faer::{Conj, MatMut, Par, Side};
use meltburn_linalg::{self as linalg, Serial, Settings, Start, Stop};
use rayon::prelude::*;
use std::ops::Range;

/// The sparsity pattern of the lower triangle of the Hessian over the free
/// vertices, its symbolic factorisation, and each elastic element's slots.
pub(crate) struct Pattern {
    compact: Vec<u32>,
    free: usize,
    lower: Lower,
    /// Where the elements have weak couplings: the preconditioner factored
    /// in place of the Hessian.
    sparsified: Option<Sparsified>,
    /// The symbolic factorisation of the Hessian, or of its preconditioner.
    symbolic: SymbolicCholesky<usize>,
    slots: Vec<Vec<ElementSlots>>,
}

impl std::fmt::Debug for Pattern {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Pattern")
            .field("free", &self.free)
            .field("nonzeros", &self.lower.row_idx.len())
            .field("factored", &self.symbolic.len_val())
            .finish()
    }
}

fn failed(e: &dyn std::fmt::Debug) -> SolidError {
    SolidError::Solver(format!("{e:?}"))
}

/// The lower triangle's structure, compressed by columns.
struct Lower {
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
}

impl Lower {
    /// The structure coupling the vertices of each stencil of `elastic`
    /// (in compact numbering) in all three axes; without the elements' weak
    /// couplings unless `weak`.
    fn new(compact: &[u32], n: usize, elastic: &[&dyn ElementSet], weak: bool) -> Self {
        let mut below: Vec<Vec<u32>> = (0..n as u32).map(|v| vec![v]).collect();
        for set in elastic {
            let skipped = if weak { None } else { set.weak_coupling() };
            for e in 0..set.count() {
                let s = set
                    .stencil(e)
                    .map(|v| if v == NONE { NONE } else { compact[v as usize] });
                for (k, &a) in s.iter().enumerate() {
                    for (l, &b) in s.iter().enumerate() {
                        let is_weak =
                            skipped.is_some_and(|(p, q)| (k, l) == (p, q) || (k, l) == (q, p));
                        if a != NONE && b != NONE && a > b && !is_weak {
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
        Self { col_ptr, row_idx }
    }

    fn structure(&self) -> SymbolicSparseColMatRef<'_, usize> {
        let size = self.col_ptr.len() - 1;
        SymbolicSparseColMatRef::new_checked(size, size, &self.col_ptr, None, &self.row_idx)
    }
}

/// The Hessian less its weak couplings (a sheet's hinges between the tips
/// of their two triangles), with each dropped entry `v` at `(i, j)` moved
/// onto the diagonal as `|v|` at `(i, i)` and `(j, j)`. That adds the
/// positive semidefinite `[[|v|, -v], [-v, |v|]]` to the Hessian, so the
/// result `P` bounds it from above (`P >= H`) and is positive definite
/// wherever `H` is. On a sheet the couplings left out are those that make
/// the factor's separators two vertices wide: the factor of `P` holds about
/// a third of the values of `H`'s and costs a third of the time.
struct Sparsified {
    lower: Lower,
    /// For each value of the Hessian, its slot in `P` ([`NONE`]: dropped).
    target: Vec<u32>,
    /// For each dropped value, its slot in the Hessian and the slots of
    /// the two diagonal entries of `P` it moves to.
    dropped: Vec<[u32; 3]>,
}

impl Sparsified {
    fn new(full: &Lower, lower: Lower) -> Self {
        let mut target = vec![NONE; full.row_idx.len()];
        let mut dropped = Vec::new();
        for j in 0..full.col_ptr.len() - 1 {
            let kept = &lower.row_idx[lower.col_ptr[j]..lower.col_ptr[j + 1]];
            for s in full.col_ptr[j]..full.col_ptr[j + 1] {
                let i = full.row_idx[s];
                match kept.binary_search(&i) {
                    Ok(k) => target[s] = (lower.col_ptr[j] + k) as u32,
                    // Each column's first entry is its diagonal.
                    Err(_) => {
                        dropped.push([s as u32, lower.col_ptr[i] as u32, lower.col_ptr[j] as u32])
                    }
                }
            }
        }
        Self {
            lower,
            target,
            dropped,
        }
    }

    /// The values of `P` from those of the Hessian.
    fn values(&self, hessian: &[f64]) -> Vec<f64> {
        let mut values = vec![0.0; self.lower.row_idx.len()];
        for (&t, &v) in self.target.iter().zip(hessian) {
            if t != NONE {
                values[t as usize] += v;
            }
        }
        for &[s, a, b] in &self.dropped {
            let v = hessian[s as usize].abs();
            values[a as usize] += v;
            values[b as usize] += v;
        }
        values
    }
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
        let lower = Lower::new(&compact, n, elastic, true);
        let sparsified = elastic
            .iter()
            .any(|set| set.weak_coupling().is_some())
            .then(|| Sparsified::new(&lower, Lower::new(&compact, n, elastic, false)));
        let factored = sparsified.as_ref().map_or(&lower, |p| &p.lower);
        let symbolic = factorize_symbolic_cholesky(
            factored.structure(),
            Side::Lower,
            SymmetricOrdering::Amd,
            Default::default(),
        )
        .map_err(|e| failed(&e))?;
        let mut pattern = Self {
            compact,
            free: n,
            lower,
            sparsified,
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

    /// Whether a chord step, a solve with the last factor before a new
    /// one is made, is worth trying at every iteration that took a full
    /// step. Where the factor is of the Hessian itself a factorisation costs
    /// many times the few triangular solves of a solve. A sheet's
    /// conjugate-gradient solve costs about as much as the factorisation of
    /// its preconditioner, and on a draping sheet most chord steps fail the
    /// contraction test (334 of 415 over the first eight frames of the
    /// cloth benchmark), each failure a solve lost.
    pub(crate) fn chord_steps_pay(&self) -> bool {
        self.sparsified.is_none()
    }

    /// How many values the lower triangle stores.
    pub(crate) fn value_count(&self) -> usize {
        self.lower.row_idx.len()
    }

    /// The slots of element `e` of elastic set `set`.
    pub(crate) fn slots(&self, set: usize, e: usize) -> &ElementSlots {
        &self.slots[set][e]
    }

    /// Where entry `(row, col)` of the lower triangle lives, if it is in the
    /// pattern.
    pub(crate) fn slot(&self, row: usize, col: usize) -> Option<usize> {
        let (start, end) = (self.lower.col_ptr[col], self.lower.col_ptr[col + 1]);
        self.lower.row_idx[start..end]
            .binary_search(&row)
            .ok()
            .map(|k| start + k)
    }

    pub(crate) fn element_slots(&self, stencil: &[u32; 4]) -> ElementSlots {
        debug_assert!(
            (0..4).all(|a| (a + 1..4).all(|b| stencil[a] == NONE || stencil[a] != stencil[b])),
            "a stencil lists a vertex twice: {stencil:?}"
        );
        let mut slots = [NONE; LOCAL_LOWER.len()];
        for (slot, &(r, c)) in slots.iter_mut().zip(&LOCAL_LOWER) {
            let (r, c) = (r as usize, c as usize);
            let (a, b) = (self.compact(stencil[r / 3]), self.compact(stencil[c / 3]));
            if a == NONE || b == NONE {
                continue;
            }
            let (i, j) = (3 * a as usize + r % 3, 3 * b as usize + c % 3);
            *slot = self.slot(i.max(j), i.min(j)).map_or(NONE, |s| s as u32);
        }
        slots
    }

    /// Adds `scale` times the element Hessian `k` (symmetric) into the lower
    /// triangle `values` through the element's `slots`.
    pub(crate) fn add_element(slots: &ElementSlots, k: &Local, scale: f64, values: &mut [f64]) {
        for (&slot, &(r, c)) in slots.iter().zip(&LOCAL_LOWER) {
            if slot != NONE {
                values[slot as usize] += scale * k[r as usize][c as usize];
            }
        }
    }
}

/// The lower triangle of a 12 x 12 element Hessian, `(row, column)` with
/// `column <= row`, row by row. An element's Hessian is symmetric, so each
/// of its entries below the diagonal, or its mirror image, lands in the
/// global lower triangle: the 78 entries are all an element adds.
const LOCAL_LOWER: [(u8, u8); 78] = {
    let mut pairs = [(0u8, 0u8); 78];
    let (mut r, mut n) = (0u8, 0);
    while r < 12 {
        let mut c = 0u8;
        while c <= r {
            pairs[n] = (r, c);
            n += 1;
            c += 1;
        }
        r += 1;
    }
    pairs
};

/// Where each entry of [`LOCAL_LOWER`] of one element goes among the
/// Hessian's values ([`NONE`]: a fixed vertex). The element's stencil must
/// list each vertex once: an entry off the diagonal that lands on the
/// global diagonal would need its mirror image too.
pub(crate) type ElementSlots = [u32; 78];

/// The factorisations run on one thread: at these sizes (tens of thousands
/// of unknowns) faer's parallel supernodal kernels spend more time
/// synchronising than they save on two cores.
const PARALLELISM: Par = Par::Seq;

/// A step's Hessian `H` made ready to solve with, kept to answer later
/// forces.
pub(crate) enum Factor {
    /// The Cholesky factor `L` of `H`, its values in the pattern's symbolic
    /// factorisation.
    Exact(Vec<f64>),
    /// The factor, in single precision, of a preconditioner `P`: `H` itself
    /// for a volume in a time step, the Hessian less its weak couplings
    /// where the pattern sparsifies it; and the values of `H` for the
    /// conjugate gradients that solve `H x = b` with it. Rounding `L` to
    /// single precision halves the factorisation's work and what each
    /// triangular solve reads, and costs the conjugate gradients nothing
    /// they do not already correct.
    Preconditioner { l: Vec<f32>, hessian: Vec<f64> },
}

/// What a Hessian is factored for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Purpose {
    /// A Newton step of a time step: the inertia `M / h^2` bounds the
    /// Hessian's condition number, and a volume's single-precision factor
    /// preconditions it to a few conjugate-gradient iterations (the
    /// 22,524-tetrahedron torus: the same 4.0 Newton iterations a step,
    /// 27% less time per frame than with the exact factor).
    Step,
    /// A static equilibrium: no inertia, a stiff body's Hessian as
    /// ill-conditioned as its elements make it, so a volume's is factored
    /// exactly, in double precision.
    Equilibrium,
}

/// Why the conjugate gradients stopped short.
enum Breakdown {
    /// A direction of no positive curvature: `H` is not positive definite.
    Indefinite,
    /// No convergence in [`MAX_ITERATIONS`].
    Stalled,
}

/// The conjugate gradients stop once the residual's `P^-1` norm is this
/// fraction of the right-hand side's: an inexact Newton step (Dembo,
/// Eisenstat and Steihaug 1982) close enough to the exact one that Newton's
/// iterations barely change (7.5 a step on the cloth benchmark with the
/// exact solve, 7.5 to 7.9 with this).
const RELATIVE_RESIDUAL: f64 = 1e-2;

/// Conjugate-gradient iterations at most; with `P >= H` and the two close,
/// a solve takes a few.
const MAX_ITERATIONS: usize = 200;

impl Factor {
    /// The factor of the Hessian with `values` in `pattern` (keeping them
    /// where the factor is of a preconditioner), for `purpose`. Where
    /// rounding to single precision makes a volume's Hessian lose its
    /// positive pivots, it is factored exactly instead, which then tells a
    /// Hessian that is not positive definite from one that is.
    pub(crate) fn new(
        pattern: &Pattern,
        values: Vec<f64>,
        purpose: Purpose,
    ) -> Result<Self, SolidError> {
        match &pattern.sparsified {
            None => {
                if purpose == Purpose::Step
                    && let Ok(l) = factorise_numeric::<f32>(pattern, &pattern.lower, &values)
                {
                    return Ok(Self::Preconditioner { l, hessian: values });
                }
                Ok(Self::Exact(factorise_numeric(
                    pattern,
                    &pattern.lower,
                    &values,
                )?))
            }
            Some(sparsified) => {
                let preconditioner = sparsified.values(&values);
                Ok(Self::Preconditioner {
                    l: preconditioner_factor(pattern, &sparsified.lower, &preconditioner)?,
                    hessian: values,
                })
            }
        }
    }

    /// The solution of `H x = rhs`: `L`'s triangular solves, or conjugate
    /// gradients preconditioned by them. Fails where `H` shows a direction of
    /// negative curvature (it is not positive definite) or, for a sheet, the
    /// iteration does not converge; a volume's Hessian that defeats its
    /// single-precision factor is factored exactly.
    pub(crate) fn solve(&self, pattern: &Pattern, rhs: &[f64]) -> Result<Vec<f64>, SolidError> {
        match self {
            Self::Exact(l) => Ok(solve_exactly(pattern, l, rhs)),
            Self::Preconditioner { l, hessian } => {
                match conjugate_gradients(pattern, hessian, l, rhs) {
                    Ok(x) => Ok(x),
                    Err(Breakdown::Stalled) if pattern.sparsified.is_none() => Ok(solve_exactly(
                        pattern,
                        &factorise_numeric(pattern, &pattern.lower, hessian)?,
                        rhs,
                    )),
                    Err(Breakdown::Stalled) => Err(SolidError::Solver(format!(
                        "the preconditioned conjugate gradients did not converge in \
                         {MAX_ITERATIONS} iterations"
                    ))),
                    Err(Breakdown::Indefinite) => Err(SolidError::Solver(
                        "the Hessian is not positive definite".to_string(),
                    )),
                }
            }
        }
    }

    /// An approximate solution of `H x = rhs`, for the body's answer to
    /// impulses after a solve: `L`'s triangular solves, which are `H^-1`
    /// itself for a volume (to single-precision rounding in a time step) and
    /// `P^-1` for a sheet. An answer from a single-precision factor is then
    /// moved by a uniform translation to carry the impulses' momentum
    /// exactly ([`Pattern::translate_to_balance`]). `P` leaves out only the
    /// couplings of the hinges' tips, so `P^-1` spreads an impulse through
    /// the membrane nearly as `H^-1` does (within 8% in the energy norm on
    /// a rippled test sheet), for one pair of triangular solves and one
    /// product with `H` in place of the conjugate gradients' several: the
    /// friction and self-collision rounds that use it measure and correct
    /// what each answer left.
    pub(crate) fn respond(&self, pattern: &Pattern, rhs: &[f64]) -> Vec<f64> {
        match self {
            Self::Exact(l) => solve_exactly(pattern, l, rhs),
            Self::Preconditioner { l, hessian } => {
                let mut x = vec![0.0; rhs.len()];
                let mut single = vec![0.0f32; rhs.len()];
                let mut scratch = Scratch::new(pattern);
                solve_in_single(pattern, l, rhs, &mut x, &mut single, &mut scratch);
                pattern.translate_to_balance(hessian, rhs, &mut x);
                x
            }
        }
    }
}

/// Solves `H x = rhs` for the Hessian with values `hessian` by conjugate
/// gradients ([`meltburn_linalg::conjugate_gradients`]) preconditioned with
/// the factor `l`, from zero.
fn conjugate_gradients(
    pattern: &Pattern,
    hessian: &[f64],
    l: &[f32],
    rhs: &[f64],
) -> Result<Vec<f64>, Breakdown> {
    let size = rhs.len();
    let mut x = vec![0.0; size];
    let solved = linalg::conjugate_gradients(
        &mut Product {
            pattern,
            values: hessian,
            spare: vec![0.0; size],
        },
        &mut SingleFactor {
            pattern,
            l,
            single: vec![0.0; size],
            scratch: Scratch::new(pattern),
        },
        rhs,
        &mut x,
        Settings {
            start: Start::Zero,
            stop: Stop::RelativePreconditioned(RELATIVE_RESIDUAL),
            max_iterations: MAX_ITERATIONS,
        },
        Serial,
        &mut Vec::new(),
    );
    match solved {
        Ok(_) => Ok(x),
        // NaN included: a direction of no positive curvature.
        Err(linalg::Breakdown::NoCurvature { .. } | linalg::Breakdown::NonFinite { .. }) => {
            Err(Breakdown::Indefinite)
        }
        Err(linalg::Breakdown::NotConverged { .. }) => Err(Breakdown::Stalled),
    }
}

/// The Hessian with values `values` in `pattern`, as an operator.
struct Product<'a> {
    pattern: &'a Pattern,
    values: &'a [f64],
    spare: Vec<f64>,
}

impl linalg::Operator for Product<'_> {
    fn apply(&mut self, x: &[f64], y: &mut [f64]) {
        self.pattern.multiply(self.values, x, y, &mut self.spare);
    }
}

/// `L^-T L^-1` for a single-precision factor `l`, as a preconditioner.
struct SingleFactor<'a> {
    pattern: &'a Pattern,
    l: &'a [f32],
    single: Vec<f32>,
    scratch: Scratch,
}

impl linalg::Preconditioner for SingleFactor<'_> {
    fn apply(&mut self, r: &[f64], z: &mut [f64]) {
        solve_in_single(
            self.pattern,
            self.l,
            r,
            z,
            &mut self.single,
            &mut self.scratch,
        );
    }
}

/// Workspace for the triangular solves.
struct Scratch(MemBuffer);

impl Scratch {
    fn new(pattern: &Pattern) -> Self {
        // The single-precision solves need no more than the double.
        Self(MemBuffer::new(
            pattern
                .symbolic
                .solve_in_place_scratch::<f64>(1, PARALLELISM),
        ))
    }
}

/// `x` with `L L^T x = rhs` for the factor `l`, in place.
fn substitute<T: ComplexField>(pattern: &Pattern, l: &[T], x: &mut [T], scratch: &mut Scratch) {
    let size = x.len();
    LltRef::new(&pattern.symbolic, l).solve_in_place_with_conj(
        Conj::No,
        MatMut::from_column_major_slice_mut(x, size, 1),
        PARALLELISM,
        MemStack::new(&mut scratch.0),
    );
}

/// `L^-T L^-1 rhs` for a double-precision factor `l`.
fn solve_exactly(pattern: &Pattern, l: &[f64], rhs: &[f64]) -> Vec<f64> {
    let mut x = rhs.to_vec();
    substitute(pattern, l, &mut x, &mut Scratch::new(pattern));
    x
}

/// `x = L^-T L^-1 rhs` for a single-precision factor `l`, through `single`.
fn solve_in_single(
    pattern: &Pattern,
    l: &[f32],
    rhs: &[f64],
    x: &mut [f64],
    single: &mut [f32],
    scratch: &mut Scratch,
) {
    for (s, v) in single.iter_mut().zip(rhs) {
        *s = *v as f32;
    }
    substitute(pattern, l, single, scratch);
    for (v, s) in x.iter_mut().zip(single.iter()) {
        *v = f64::from(*s);
    }
}

impl Pattern {
    /// Moves `x` by the uniform translation that makes `H x` and `b` agree
    /// in their sums over each axis: the Galerkin correction of `H x = b`
    /// on the three translations `Z` (a coarse space), `x += Z (Z^T H Z)^-1
    /// Z^T (b - H x)`. The elastic forces sum to zero under translation,
    /// so `Z^T H` holds only the inertia (and any contact's stiffness), and
    /// the correction gives the answer to an impulse the impulse's momentum.
    fn translate_to_balance(&self, values: &[f64], b: &[f64], x: &mut [f64]) {
        let size = x.len();
        let (mut hx, mut spare) = (vec![0.0; size], vec![0.0; size]);
        self.multiply(values, x, &mut hx, &mut spare);
        // `Z^T H Z`, from the entries coupling two unknowns of one axis.
        let mut coarse = [[0.0; 3]; 3];
        let lower = &self.lower;
        for j in 0..size {
            for s in lower.col_ptr[j]..lower.col_ptr[j + 1] {
                let i = lower.row_idx[s];
                coarse[i % 3][j % 3] += values[s];
                if i != j {
                    coarse[j % 3][i % 3] += values[s];
                }
            }
        }
        let mut defect = [0.0; 3];
        for k in 0..size {
            defect[k % 3] += b[k] - hx[k];
        }
        let Some(shift) = nalgebra::Matrix3::from_fn(|r, c| coarse[r][c])
            .try_inverse()
            .map(|inverse| inverse * nalgebra::Vector3::from(defect))
        else {
            return;
        };
        for (k, v) in x.iter_mut().enumerate() {
            *v += shift[k % 3];
        }
    }

    /// `y = H x` for the Hessian with `values` (its lower triangle). The
    /// columns are split in two parts of about equal stored values, one
    /// summed into `y` and the other into `spare` on a second thread, and
    /// the two added: the same sums on any number of threads.
    fn multiply(&self, values: &[f64], x: &[f64], y: &mut [f64], spare: &mut [f64]) {
        let lower = &self.lower;
        let columns = x.len();
        let half = lower.col_ptr[columns] / 2;
        let middle = lower.col_ptr.partition_point(|&s| s < half).min(columns);
        rayon::join(
            || self.multiply_columns(values, x, 0..middle, y),
            || self.multiply_columns(values, x, middle..columns, spare),
        );
        for (a, b) in y[middle..].iter_mut().zip(&spare[middle..]) {
            *a += b;
        }
    }

    /// The part of `H x` that the lower triangle's `columns` store, in `y`
    /// from the first of them on (no other entry of `y` is touched).
    fn multiply_columns(&self, values: &[f64], x: &[f64], columns: Range<usize>, y: &mut [f64]) {
        y[columns.start..].fill(0.0);
        let lower = &self.lower;
        for j in columns {
            let (start, end) = (lower.col_ptr[j], lower.col_ptr[j + 1]);
            let mut column = 0.0;
            for s in start..end {
                let i = lower.row_idx[s];
                let v = values[s];
                if i == j {
                    column += v * x[j];
                } else {
                    y[i] += v * x[j];
                    column += v * x[i];
                }
            }
            y[j] += column;
        }
    }
}

/// The floating-point types the factors are kept in.
trait Precision: ComplexField + Copy {
    /// `v` rounded to this precision.
    fn round(v: f64) -> Self;
}

impl Precision for f64 {
    fn round(v: f64) -> Self {
        v
    }
}

impl Precision for f32 {
    fn round(v: f64) -> Self {
        v as f32
    }
}

/// The single-precision factor of the preconditioner `P` with values
/// `values` in `lower`, or, where rounding to single precision loses its
/// positive pivots (a Hessian whose entries span more than single
/// precision's 1e7, such as a crumpling sheet's nearly equal principal
/// stretches give), of `P + mu diag(P)` for the least `mu` of 1e-6, 1e-5,
/// ..., 1e-2 that keeps them. A shift of a few single-precision roundings
/// of each pivot restores definiteness (Higham, "Accuracy and Stability of
/// Numerical Algorithms", 2002, section 10.1) and barely changes `P`: the
/// conjugate gradients, which multiply by `H` itself, correct the rest.
fn preconditioner_factor(
    pattern: &Pattern,
    lower: &Lower,
    values: &[f64],
) -> Result<Vec<f32>, SolidError> {
    let mut failure = match factorise_numeric::<f32>(pattern, lower, values) {
        Ok(l) => return Ok(l),
        Err(e) => e,
    };
    let mut shifted = values.to_vec();
    for k in 0..5 {
        let mu = 10f64.powi(-6 + k);
        for j in 0..lower.col_ptr.len() - 1 {
            // Each column's first entry is its diagonal.
            let d = lower.col_ptr[j];
            shifted[d] = values[d] + mu * values[d].abs();
        }
        match factorise_numeric::<f32>(pattern, lower, &shifted) {
            Ok(l) => return Ok(l),
            Err(e) => failure = e,
        }
    }
    Err(failure)
}

/// The numeric Cholesky factor, in precision `T`, of the matrix with
/// structure `lower` and `values`, in the pattern's symbolic factorisation.
fn factorise_numeric<T: Precision>(
    pattern: &Pattern,
    lower: &Lower,
    values: &[f64],
) -> Result<Vec<T>, SolidError> {
    let values: Vec<T> = values.iter().map(|&v| T::round(v)).collect();
    let matrix = SparseColMatRef::new(lower.structure(), &values);
    let symbolic = &pattern.symbolic;
    let mut factor = vec![T::round(0.0); symbolic.len_val()];
    let mut scratch = MemBuffer::new(
        symbolic.factorize_numeric_llt_scratch::<T>(PARALLELISM, Default::default()),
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
    Ok(factor)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bending::Hinges;
    use crate::membrane::Membrane;
    use nalgebra::{DMatrix, DVector};

    /// A square sheet of `n x n` vertices, 1 cm apart, with alternating
    /// diagonals, bent and rippled out of its plane to `x`.
    struct Sheet {
        x: Vec<[f64; 3]>,
        membrane: Membrane,
        hinges: Hinges,
    }

    impl Sheet {
        fn new(n: usize) -> Self {
            let (x, membrane, hinges) = sheet(n);
            Self {
                x,
                membrane,
                hinges,
            }
        }

        fn sets(&self) -> [&dyn ElementSet; 2] {
            [&self.membrane, &self.hinges]
        }

        fn pattern(&self) -> Pattern {
            Pattern::new(&vec![true; self.x.len()], &self.sets()).expect("pattern")
        }
    }

    fn sheet(n: usize) -> (Vec<[f64; 3]>, Membrane, Hinges) {
        let spacing = 0.01;
        let mut rest = Vec::new();
        for j in 0..n {
            for i in 0..n {
                rest.push([i as f64 * spacing, 0.0, j as f64 * spacing]);
            }
        }
        let mut triangles = Vec::new();
        for j in 0..n - 1 {
            for i in 0..n - 1 {
                let v = (j * n + i) as u32;
                let (a, b, c, d) = (v, v + 1, v + n as u32, v + n as u32 + 1);
                if (i + j) % 2 == 0 {
                    triangles.extend([[a, c, b], [b, c, d]]);
                } else {
                    triangles.extend([[a, c, d], [a, d, b]]);
                }
            }
        }
        let membrane = Membrane::new(&rest, triangles, (1.9e6, 1.6e6), 5e-4, 0.01).expect("sheet");
        let hinges = Hinges::new(&rest, &membrane.triangles, &membrane.rest_area, &[], 5.7e-5);
        let x = rest
            .iter()
            .map(|p| {
                let (u, w) = (p[0] / spacing, p[2] / spacing);
                [
                    p[0] * 0.98,
                    0.3 * spacing * (0.7 * u).sin() * (0.4 * w).cos(),
                    p[2] + 0.05 * spacing * (1.3 * u + w).sin(),
                ]
            })
            .collect();
        (x, membrane, hinges)
    }

    /// The Hessian's values in the pattern: the projected element Hessians
    /// of `sets` plus the inertia `m / h^2` on the diagonal.
    fn step_hessian(
        pattern: &Pattern,
        sets: &[&dyn ElementSet],
        x: &[[f64; 3]],
        inertia: f64,
    ) -> Vec<f64> {
        let mut values = vec![0.0; pattern.value_count()];
        for d in 0..3 * pattern.free() {
            values[pattern.slot(d, d).expect("diagonal")] += inertia;
        }
        for (index, set) in sets.iter().enumerate() {
            for e in 0..set.count() {
                let k = set.hessian(e, x, false);
                Pattern::add_element(pattern.slots(index, e), &k, 1.0, &mut values);
            }
        }
        values
    }

    /// A sheet's [`step_hessian`] in a step of 1/240 s (vertex masses of
    /// 15 mg).
    fn hessian(pattern: &Pattern, sets: &[&dyn ElementSet], x: &[[f64; 3]]) -> Vec<f64> {
        step_hessian(pattern, sets, x, 1.5e-5 * 240.0 * 240.0)
    }

    fn dense(lower: &Lower, values: &[f64]) -> DMatrix<f64> {
        let size = lower.col_ptr.len() - 1;
        let mut m = DMatrix::zeros(size, size);
        for j in 0..size {
            for s in lower.col_ptr[j]..lower.col_ptr[j + 1] {
                let i = lower.row_idx[s];
                m[(i, j)] = values[s];
                m[(j, i)] = values[s];
            }
        }
        m
    }

    /// `H^-1 b` by a dense Cholesky factorisation.
    fn exact_solution(h: &DMatrix<f64>, b: &[f64]) -> DVector<f64> {
        h.clone()
            .cholesky()
            .expect("H is positive definite")
            .solve(&DVector::from_column_slice(b))
    }

    /// The energy norm of the error of `solved`, against the solution's.
    fn relative_energy_error(h: &DMatrix<f64>, solved: &DVector<f64>, exact: &DVector<f64>) -> f64 {
        let energy = |v: &DVector<f64>| v.dot(&(h * v)).sqrt();
        energy(&(solved - exact)) / energy(exact)
    }

    #[test]
    fn a_sheets_preconditioner_bounds_its_hessian_from_above() {
        let sheet = Sheet::new(7);
        let (x, sets, pattern) = (&sheet.x, sheet.sets(), sheet.pattern());
        let values = hessian(&pattern, &sets, x);
        let sparsified = pattern.sparsified.as_ref().expect("a sheet is sparsified");
        let h = dense(&pattern.lower, &values);
        let p = dense(&sparsified.lower, &sparsified.values(&values));
        let gap = (&p - &h).symmetric_eigen().eigenvalues.min();
        assert!(gap > -1e-9 * h.norm(), "P - H has the eigenvalue {gap}");
        // The hinges' couplings were there to leave out.
        assert!(sparsified.lower.row_idx.len() < pattern.lower.row_idx.len());
    }

    #[test]
    fn a_sheets_factor_holds_under_half_the_values_of_its_hessians() {
        let pattern = Sheet::new(30).pattern();
        let full = factorize_symbolic_cholesky(
            pattern.lower.structure(),
            Side::Lower,
            SymmetricOrdering::Amd,
            Default::default(),
        )
        .expect("symbolic");
        let ratio = pattern.symbolic.len_val() as f64 / full.len_val() as f64;
        assert!(
            ratio < 0.5,
            "the preconditioner's factor holds {ratio} of the values"
        );
    }

    /// The product with the Hessian from its lower triangle, in two column
    /// parts, is the dense product.
    #[test]
    fn the_product_with_the_hessian_is_the_dense_product() {
        let sheet = Sheet::new(7);
        let (x, sets, pattern) = (&sheet.x, sheet.sets(), sheet.pattern());
        let values = hessian(&pattern, &sets, x);
        let h = dense(&pattern.lower, &values);
        let v: Vec<f64> = (0..h.nrows()).map(|k| (0.61 * k as f64).cos()).collect();
        let expected = &h * DVector::from_column_slice(&v);
        let (mut y, mut spare) = (vec![f64::NAN; v.len()], vec![f64::NAN; v.len()]);
        pattern.multiply(&values, &v, &mut y, &mut spare);
        let error = (DVector::from_vec(y) - &expected).amax();
        assert!(
            error < 1e-12 * expected.amax(),
            "largest difference {error}"
        );
    }

    #[test]
    fn conjugate_gradients_solve_a_sheets_hessian() {
        let sheet = Sheet::new(7);
        let (x, sets, pattern) = (&sheet.x, sheet.sets(), sheet.pattern());
        let values = hessian(&pattern, &sets, x);
        let b: Vec<f64> = (0..3 * pattern.free())
            .map(|k| (0.37 * k as f64).sin())
            .collect();
        solve_by_conjugate_gradients(&pattern, values, &b);
    }

    /// Solves `H x = b` in a time step through the pattern's
    /// preconditioner, and checks the energy norm of the error against the
    /// solution's, what the preconditioned residual bounds; the factor,
    /// `H` dense and the exact solution.
    fn solve_by_conjugate_gradients(
        pattern: &Pattern,
        values: Vec<f64>,
        b: &[f64],
    ) -> (Factor, DMatrix<f64>, DVector<f64>) {
        let h = dense(&pattern.lower, &values);
        let exact = exact_solution(&h, b);
        let factor = Factor::new(pattern, values, Purpose::Step).expect("factor");
        assert!(matches!(factor, Factor::Preconditioner { .. }));
        let solved = DVector::from_vec(factor.solve(pattern, b).expect("solve"));
        let relative = relative_energy_error(&h, &solved, &exact);
        assert!(
            relative < 5.0 * RELATIVE_RESIDUAL,
            "relative error {relative}"
        );
        (factor, h, exact)
    }

    /// A sheet answers an impulse through its preconditioner: near the
    /// exact answer `H^-1 f`, and with the same momentum, which `P`'s extra
    /// diagonal alone would lose (by 30% of this impulse's).
    #[test]
    fn a_sheets_answer_to_an_impulse_is_near_the_exact_one() {
        let sheet = Sheet::new(9);
        let (x, sets, pattern) = (&sheet.x, sheet.sets(), sheet.pattern());
        let values = hessian(&pattern, &sets, x);
        let h = dense(&pattern.lower, &values);
        // A sideways push on the middle vertex, and a smaller one on the
        // next.
        let mut f = vec![0.0; h.nrows()];
        f[3 * 40] = 1e-3;
        f[3 * 41 + 2] = -4e-4;
        let exact = exact_solution(&h, &f);
        let factor = Factor::new(&pattern, values, Purpose::Step).expect("factor");
        let answer = DVector::from_vec(factor.respond(&pattern, &f));
        let relative = relative_energy_error(&h, &answer, &exact);
        let inertia = 1.5e-5 * 240.0 * 240.0;
        let momentum = |dx: &DVector<f64>, a: usize| -> f64 {
            (0..x.len()).map(|v| inertia * dx[3 * v + a]).sum()
        };
        let drift = (0..3)
            .map(|a| (momentum(&answer, a) - momentum(&exact, a)).abs())
            .fold(0.0, f64::max);
        assert!(relative < 0.12, "relative error {relative}");
        assert!(drift < 1e-12 * 1e-3, "momentum differs by {drift}");
    }

    #[test]
    fn an_indefinite_hessian_is_refused() {
        let sheet = Sheet::new(5);
        let (x, sets, pattern) = (&sheet.x, sheet.sets(), sheet.pattern());
        let mut values = hessian(&pattern, &sets, x);
        // A diagonal entry pulled far below zero: the preconditioner, which
        // bounds the matrix only from above, factors or it does not, and
        // either way the solve must not return a step.
        values[pattern.slot(10, 10).expect("diagonal")] = -1e6;
        let solved = Factor::new(&pattern, values, Purpose::Step)
            .and_then(|f| f.solve(&pattern, &vec![1.0; 3 * x.len()]));
        assert!(solved.is_err());
    }

    /// In a time step a volume's Hessian is factored in single precision,
    /// and the conjugate gradients bring its solve to their tolerance: a
    /// cube of five stiff tetrahedra, stretched and sheared, with the
    /// inertia of a step of 1/48 s.
    #[test]
    fn a_volumes_step_solves_through_its_single_precision_factor() {
        let rest: Vec<[f64; 3]> = (0..8)
            .map(|k| [(k & 1) as f64, ((k >> 1) & 1) as f64, ((k >> 2) & 1) as f64])
            .map(|p| p.map(|c| 0.1 * c))
            .collect();
        // The five tetrahedra of a cube, each turned to positive volume.
        let p = |v: u32| nalgebra::Vector3::from(rest[v as usize]);
        let cube: Vec<[u32; 4]> = [
            [0, 1, 2, 4],
            [1, 2, 3, 7],
            [1, 4, 5, 7],
            [2, 4, 6, 7],
            [1, 2, 4, 7],
        ]
        .into_iter()
        .map(|[a, b, c, d]: [u32; 4]| {
            let volume = (p(b) - p(a)).cross(&(p(c) - p(a))).dot(&(p(d) - p(a)));
            if volume > 0.0 {
                [a, b, c, d]
            } else {
                [b, a, c, d]
            }
        })
        .collect();
        let material = crate::Elastic {
            youngs_modulus: 1e6,
            poisson_ratio: 0.45,
            density: 1000.0,
            mass_damping: 0.0,
            stiffness_damping: 0.0,
        };
        let tets = crate::tetrahedra::Tetrahedra::new(&rest, cube, &material).expect("tets");
        let sets: [&dyn ElementSet; 1] = [&tets];
        let pattern = Pattern::new(&[true; 8], &sets).expect("pattern");
        let x: Vec<[f64; 3]> = rest
            .iter()
            .map(|p| [1.1 * p[0] + 0.02 * p[1], p[1] - 0.03 * p[2], 0.95 * p[2]])
            .collect();
        let values = step_hessian(&pattern, &sets, &x, 0.125 * 48.0 * 48.0);
        let b: Vec<f64> = (0..24).map(|k| (0.7 * k as f64).sin()).collect();
        let (factor, h, exact) = solve_by_conjugate_gradients(&pattern, values, &b);
        // The answer to an impulse is the single-precision solve itself.
        let answer = DVector::from_vec(factor.respond(&pattern, &b));
        let relative = relative_energy_error(&h, &answer, &exact);
        assert!(relative < 1e-4, "relative error of the answer {relative}");
    }

    /// The pattern of one tetrahedron's four free vertices.
    fn one_tetrahedron() -> Pattern {
        let rest = vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let material = crate::Elastic {
            youngs_modulus: 100.0,
            poisson_ratio: 0.3,
            density: 1.0,
            mass_damping: 0.0,
            stiffness_damping: 0.0,
        };
        let tets =
            crate::tetrahedra::Tetrahedra::new(&rest, vec![[0, 1, 2, 3]], &material).expect("tet");
        let sets: [&dyn ElementSet; 1] = [&tets];
        Pattern::new(&[true; 4], &sets).expect("pattern")
    }

    /// A positive definite matrix whose entries span more than single
    /// precision (a stiff rank-one coupling of two unknowns beside unit
    /// ones) loses its positive pivots rounded to `f32`; the shifted
    /// preconditioner keeps them, and the conjugate gradients with `H`
    /// itself still solve `H x = b`.
    #[test]
    fn a_preconditioner_beyond_single_precision_is_shifted_until_definite() {
        let pattern = one_tetrahedron();
        let mut values = vec![0.0; pattern.value_count()];
        for d in 0..12 {
            values[pattern.slot(d, d).expect("diagonal")] = 1.0;
        }
        // [[1 + k, k], [k, 1 + k]] on the first two unknowns: eigenvalues 1
        // and 1 + 2k, with k = 1e12 beyond f32's 24 bits.
        let k = 1e12;
        values[pattern.slot(0, 0).expect("slot")] += k;
        values[pattern.slot(1, 1).expect("slot")] += k;
        values[pattern
            .slot(1, 0)
            .or_else(|| pattern.slot(0, 1))
            .expect("slot")] = k;
        assert!(factorise_numeric::<f32>(&pattern, &pattern.lower, &values).is_err());
        let l = preconditioner_factor(&pattern, &pattern.lower, &values).expect("shifted");
        let b: Vec<f64> = (0..12).map(|i| 1.0 + i as f64).collect();
        let x = conjugate_gradients(&pattern, &values, &l, &b)
            .unwrap_or_else(|_| panic!("the conjugate gradients broke down"));
        // It stops where the residual's P^-1 norm is RELATIVE_RESIDUAL of
        // the right-hand side's, and its answer is a descent direction of
        // the quadratic model (what a Newton step needs).
        let mut hx = vec![0.0; 12];
        pattern.multiply(&values, &x, &mut hx, &mut [0.0; 12]);
        let r: Vec<f64> = b.iter().zip(&hx).map(|(b, h)| b - h).collect();
        let p_norm = |v: &[f64]| {
            let mut z = vec![0.0; 12];
            let mut scratch = Scratch::new(&pattern);
            solve_in_single(&pattern, &l, v, &mut z, &mut [0.0f32; 12], &mut scratch);
            v.iter().zip(&z).map(|(a, b)| a * b).sum::<f64>().sqrt()
        };
        assert!(p_norm(&r) <= 1.01 * RELATIVE_RESIDUAL * p_norm(&b));
        assert!(x.iter().zip(&b).map(|(x, b)| x * b).sum::<f64>() > 0.0);
        // Away from the stiff pair it is the exact answer.
        for i in 2..12 {
            assert!((x[i] - b[i]).abs() < 1e-2 * b[i], "{} vs {}", x[i], b[i]);
        }
    }

    #[test]
    fn a_volumes_hessian_is_factored_exactly() {
        let pattern = one_tetrahedron();
        assert!(pattern.sparsified.is_none());
        let mut values = vec![0.0; pattern.value_count()];
        for d in 0..12 {
            values[pattern.slot(d, d).expect("diagonal")] = 2.0;
        }
        let factor = Factor::new(&pattern, values, Purpose::Equilibrium).expect("factor");
        assert!(matches!(factor, Factor::Exact(_)));
        let solved = factor.solve(&pattern, &[1.0; 12]).expect("solve");
        assert!(solved.iter().all(|v| (v - 0.5).abs() < 1e-14));
    }
}
