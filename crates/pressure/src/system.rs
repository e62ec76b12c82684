//! The Poisson matrix as a stencil on the grid.

use crate::PressureError;
use meltburn_levelset::array::strides_of;
use rayon::prelude::*;
use std::collections::VecDeque;
use std::sync::atomic::{AtomicU64, Ordering};

/// Identifies each assembled system, so solvers know when their cached
/// factorisation or preconditioner is stale.
static NEXT_SYSTEM_ID: AtomicU64 = AtomicU64::new(1);

/// What a cell is in the Poisson problem.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CellRole {
    /// Carries a pressure unknown (fluid).
    Unknown,
    /// Its pressure is known (Dirichlet: air beyond a free surface).
    Known,
    /// Takes no part (Neumann: inside a solid).
    Excluded,
}

/// Rows per parallel work item in the stencil loops.
pub(crate) const ROWS_PER_TASK: usize = 4096;

/// The matrix `A` of the discrete Poisson equation `A p = b`, stored as a stencil
/// on the cells of a grid of shape `shape` (C order):
///
/// ```text
/// (A p)_c = d_c p_c - sum_a ( w_a(c) p_{c - e_a} + w_a(c + e_a) p_{c + e_a} ),
/// d_c     = sum of the couplings of c + its Dirichlet coupling,
/// ```
///
/// for every *unknown* cell `c`; `w_a(c)` is the coupling across the face between
/// `c - e_a` and `c` (zero unless both cells are unknown). Entries of vectors at
/// cells that are not unknown are ignored on input and zero on output.
///
/// A connected set of unknown cells with no Dirichlet coupling (a closed box) has
/// the constants in its null space: such a *floating* component needs a right-hand
/// side of zero mean, and its solution is defined up to a constant, fixed here by
/// zero mean ([`PoissonSystem::remove_null_space`]).
#[derive(Debug, Clone)]
pub struct PoissonSystem<const D: usize> {
    shape: [usize; D],
    strides: [usize; D],
    roles: Vec<CellRole>,
    unknown: Vec<bool>,
    coupling: [Vec<f64>; D],
    diagonal: Vec<f64>,
    dirichlet: Vec<f64>,
    component: Vec<u32>,
    floating: Vec<FloatingComponent>,
    unknown_count: usize,
    id: u64,
}

/// A connected set of unknowns with only Neumann boundaries.
#[derive(Debug, Clone)]
pub(crate) struct FloatingComponent {
    /// Label in `component`.
    pub label: u32,
    /// The first cell of the component, in C order.
    pub first: usize,
    /// Number of cells.
    pub size: usize,
}

/// Label of cells that are not unknowns.
pub(crate) const NO_COMPONENT: u32 = u32::MAX;

impl<const D: usize> PoissonSystem<D> {
    /// Builds the system on a grid of `shape` cells.
    ///
    /// * `roles[c]`: whether cell `c` carries a pressure unknown, has a known
    ///   pressure, or takes no part;
    /// * `face_weights[a]`: the coefficient of each face normal to `a`, in the
    ///   face layout (one more entry along `a`); used only between two unknowns;
    /// * `dirichlet[c]`: the total coefficient of the faces joining unknown `c` to
    ///   cells or ghost cells of known pressure (whose values go into the
    ///   right-hand side).
    pub fn new(
        shape: [usize; D],
        roles: Vec<CellRole>,
        face_weights: [Vec<f64>; D],
        dirichlet: Vec<f64>,
    ) -> Result<Self, PressureError> {
        Self::build(shape, roles, face_weights, dirichlet, None)
    }

    /// [`PoissonSystem::new`] for a system that often differs from `previous`
    /// only in the values of its coefficients (a flame front moving through a
    /// fixed domain): where the cells couple is unchanged, the connected
    /// components are taken from `previous` instead of being searched again.
    pub fn new_after(
        previous: &Self,
        shape: [usize; D],
        roles: Vec<CellRole>,
        face_weights: [Vec<f64>; D],
        dirichlet: Vec<f64>,
    ) -> Result<Self, PressureError> {
        Self::build(shape, roles, face_weights, dirichlet, Some(previous))
    }

    fn build(
        shape: [usize; D],
        roles: Vec<CellRole>,
        face_weights: [Vec<f64>; D],
        dirichlet: Vec<f64>,
        previous: Option<&Self>,
    ) -> Result<Self, PressureError> {
        let cells: usize = shape.iter().product();
        check_len("the cell roles", cells, roles.len())?;
        let unknown: Vec<bool> = roles.par_iter().map(|r| *r == CellRole::Unknown).collect();
        check_len("the Dirichlet coefficients", cells, dirichlet.len())?;
        let strides = strides_of(shape);
        let mut coupling: [Vec<f64>; D] = std::array::from_fn(|_| vec![0.0; cells]);
        for a in 0..D {
            let mut face_shape = shape;
            face_shape[a] += 1;
            let face_strides = strides_of(face_shape);
            check_len(
                "a face coefficient array",
                face_shape.iter().product(),
                face_weights[a].len(),
            )?;
            if let Some(index) = face_weights[a].iter().position(|w| !w.is_finite()) {
                return Err(PressureError::NonFinite {
                    what: "a face coefficient",
                    index,
                });
            }
            if let Some((index, &value)) =
                face_weights[a].iter().enumerate().find(|(_, w)| **w < 0.0)
            {
                return Err(PressureError::NegativeCoefficient {
                    axis: a,
                    index,
                    value,
                });
            }
            let weights = &face_weights[a];
            coupling[a]
                .par_chunks_mut(strides[0])
                .enumerate()
                .for_each(|(i0, row)| {
                    let mut index = [0usize; D];
                    index[0] = i0;
                    for (offset, w) in row.iter_mut().enumerate() {
                        let mut rest = offset;
                        for b in 1..D {
                            index[b] = rest / strides[b];
                            rest -= index[b] * strides[b];
                        }
                        if index[a] == 0 {
                            continue;
                        }
                        let c = i0 * strides[0] + offset;
                        if unknown[c] && unknown[c - strides[a]] {
                            let face: usize = (0..D).map(|b| index[b] * face_strides[b]).sum();
                            *w = weights[face];
                        }
                    }
                });
        }
        if let Some(index) = dirichlet.iter().position(|w| !w.is_finite()) {
            return Err(PressureError::NonFinite {
                what: "a Dirichlet coefficient",
                index,
            });
        }
        let diagonal: Vec<f64> = (0..cells)
            .into_par_iter()
            .map(|c| {
                if !unknown[c] {
                    return 0.0;
                }
                let mut d = dirichlet[c].max(0.0);
                for a in 0..D {
                    d += coupling[a][c];
                    if c + strides[a] < cells {
                        d += coupling[a][c + strides[a]];
                    }
                }
                d
            })
            .collect();
        let unknown_count = unknown.par_iter().filter(|&&u| u).count();
        let same_pattern = previous.is_some_and(|p| {
            p.shape == shape
                && p.unknown.par_iter().zip(&unknown).all(|(a, b)| a == b)
                && (0..D).all(|a| {
                    p.coupling[a]
                        .par_iter()
                        .zip(&coupling[a])
                        .all(|(x, y)| (*x > 0.0) == (*y > 0.0))
                })
                && p.dirichlet
                    .par_iter()
                    .zip(&dirichlet)
                    .zip(&unknown)
                    .all(|((x, y), u)| !u || (*x > 0.0) == (*y > 0.0))
        });
        let (component, floating) = match previous {
            Some(p) if same_pattern => (p.component.clone(), p.floating.clone()),
            _ => components(&unknown, &coupling, &strides, &dirichlet),
        };
        let dirichlet = dirichlet
            .par_iter()
            .zip(&unknown)
            .map(|(w, u)| if *u { w.max(0.0) } else { 0.0 })
            .collect();
        Ok(Self {
            shape,
            strides,
            roles,
            unknown,
            coupling,
            diagonal,
            dirichlet,
            component,
            floating,
            unknown_count,
            id: NEXT_SYSTEM_ID.fetch_add(1, Ordering::Relaxed),
        })
    }

    /// Cells along each axis.
    pub fn shape(&self) -> [usize; D] {
        self.shape
    }

    /// C-order strides of the cell layout.
    pub fn strides(&self) -> [usize; D] {
        self.strides
    }

    /// Number of cells (the length of every vector).
    pub fn cell_count(&self) -> usize {
        self.unknown.len()
    }

    /// Number of unknowns.
    pub fn unknown_count(&self) -> usize {
        self.unknown_count
    }

    /// Whether cell `c` carries an unknown.
    pub fn is_unknown(&self, c: usize) -> bool {
        self.unknown[c]
    }

    /// The unknown mask.
    pub fn unknowns(&self) -> &[bool] {
        &self.unknown
    }

    /// What each cell is.
    pub fn roles(&self) -> &[CellRole] {
        &self.roles
    }

    /// The total Dirichlet coupling of each unknown cell (zero elsewhere).
    pub fn dirichlet(&self) -> &[f64] {
        &self.dirichlet
    }

    /// Coupling `w_a(c)` between `c - e_a` and `c`, for every cell `c`.
    pub fn coupling(&self, axis: usize) -> &[f64] {
        &self.coupling[axis]
    }

    /// The diagonal `d_c`.
    pub fn diagonal(&self) -> &[f64] {
        &self.diagonal
    }

    /// A number unique to this assembly: equal ids mean equal matrices.
    pub fn id(&self) -> u64 {
        self.id
    }

    /// Number of connected components that have only Neumann boundaries.
    pub fn floating_component_count(&self) -> usize {
        self.floating.len()
    }

    pub(crate) fn floating(&self) -> &[FloatingComponent] {
        &self.floating
    }

    /// `(A x)_c` for one unknown cell.
    #[inline]
    pub(crate) fn apply_row(&self, x: &[f64], c: usize) -> f64 {
        let n = x.len();
        let mut y = self.diagonal[c] * x[c];
        for a in 0..D {
            let s = self.strides[a];
            if c >= s {
                y -= self.coupling[a][c] * x[c - s];
            }
            if c + s < n {
                y -= self.coupling[a][c + s] * x[c + s];
            }
        }
        y
    }

    /// `y = A x` (zero at cells without an unknown).
    pub fn apply(&self, x: &[f64], y: &mut [f64]) {
        y.par_chunks_mut(ROWS_PER_TASK)
            .enumerate()
            .for_each(|(chunk, ys)| {
                let start = chunk * ROWS_PER_TASK;
                for (offset, yc) in ys.iter_mut().enumerate() {
                    let c = start + offset;
                    *yc = if self.unknown[c] {
                        self.apply_row(x, c)
                    } else {
                        0.0
                    };
                }
            });
    }

    /// `r = b - A x`; returns the max norm of `r` over the unknowns.
    pub fn residual(&self, x: &[f64], b: &[f64], r: &mut [f64]) -> f64 {
        r.par_chunks_mut(ROWS_PER_TASK)
            .enumerate()
            .map(|(chunk, rs)| {
                let start = chunk * ROWS_PER_TASK;
                let mut max = 0.0f64;
                for (offset, rc) in rs.iter_mut().enumerate() {
                    let c = start + offset;
                    *rc = if self.unknown[c] {
                        b[c] - self.apply_row(x, c)
                    } else {
                        0.0
                    };
                    max = max.max(rc.abs());
                }
                max
            })
            .reduce(|| 0.0, f64::max)
    }

    /// Subtracts from `v` its mean over each floating component, which removes the
    /// null-space part of a solution and makes a right-hand side compatible
    /// (sum zero over the component). Returns the largest mean removed.
    pub fn remove_null_space(&self, v: &mut [f64]) -> f64 {
        if self.floating.is_empty() {
            return 0.0;
        }
        if let [only] = self.floating.as_slice()
            && only.size == self.unknown_count
        {
            // The common case of a closed domain: one component, every unknown.
            let sum = meltburn_linalg::vector::masked_sum(v, &self.unknown);
            let mean = sum / only.size as f64;
            v.par_iter_mut()
                .zip(self.unknown.par_iter())
                .filter(|(_, u)| **u)
                .for_each(|(x, _)| *x -= mean);
            return mean.abs();
        }
        let mut sums = vec![0.0f64; self.floating.len()];
        let slot: std::collections::HashMap<u32, usize> = self
            .floating
            .iter()
            .enumerate()
            .map(|(i, f)| (f.label, i))
            .collect();
        for (c, x) in v.iter().enumerate() {
            if let Some(&i) = slot.get(&self.component[c]) {
                sums[i] += x;
            }
        }
        let means: Vec<f64> = sums
            .iter()
            .zip(&self.floating)
            .map(|(s, f)| s / f.size as f64)
            .collect();
        for (c, x) in v.iter_mut().enumerate() {
            if let Some(&i) = slot.get(&self.component[c]) {
                *x -= means[i];
            }
        }
        means.iter().fold(0.0f64, |m, v| m.max(v.abs()))
    }
}

fn check_len(what: &'static str, expected: usize, actual: usize) -> Result<(), PressureError> {
    if expected == actual {
        Ok(())
    } else {
        Err(PressureError::Shape {
            what,
            expected,
            actual,
        })
    }
}

/// Labels the connected components of the unknowns (joined by nonzero
/// couplings) and lists those without any Dirichlet coupling.
fn components<const D: usize>(
    unknown: &[bool],
    coupling: &[Vec<f64>; D],
    strides: &[usize; D],
    dirichlet: &[f64],
) -> (Vec<u32>, Vec<FloatingComponent>) {
    let n = unknown.len();
    let mut label = vec![NO_COMPONENT; n];
    let mut floating = Vec::new();
    let mut queue = VecDeque::new();
    let mut next = 0u32;
    for start in 0..n {
        if !unknown[start] || label[start] != NO_COMPONENT {
            continue;
        }
        let mut size = 0;
        let mut anchored = false;
        label[start] = next;
        queue.push_back(start);
        while let Some(c) = queue.pop_front() {
            size += 1;
            anchored |= dirichlet[c] > 0.0;
            for a in 0..D {
                let s = strides[a];
                if c >= s && coupling[a][c] > 0.0 && label[c - s] == NO_COMPONENT {
                    label[c - s] = next;
                    queue.push_back(c - s);
                }
                if c + s < n && coupling[a][c + s] > 0.0 && label[c + s] == NO_COMPONENT {
                    label[c + s] = next;
                    queue.push_back(c + s);
                }
            }
        }
        if !anchored {
            floating.push(FloatingComponent {
                label: next,
                first: start,
                size,
            });
        }
        next += 1;
    }
    (label, floating)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 1D-like chain of four cells with unit faces, closed at both ends.
    fn closed_strip() -> PoissonSystem<2> {
        let shape = [4, 1];
        let faces = [vec![1.0; 5], vec![1.0; 8]];
        PoissonSystem::new(shape, vec![CellRole::Unknown; 4], faces, vec![0.0; 4]).unwrap()
    }

    #[test]
    fn stencil_of_a_closed_strip() {
        let a = closed_strip();
        assert_eq!(a.diagonal(), &[1.0, 2.0, 2.0, 1.0]);
        let mut y = vec![0.0; 4];
        a.apply(&[1.0, 1.0, 1.0, 1.0], &mut y);
        assert_eq!(y, vec![0.0; 4]);
        a.apply(&[0.0, 1.0, 0.0, 0.0], &mut y);
        assert_eq!(y, vec![-1.0, 2.0, -1.0, 0.0]);
        assert_eq!(a.floating_component_count(), 1);
    }

    #[test]
    fn null_space_removal_gives_zero_mean() {
        let a = closed_strip();
        let mut v = vec![1.0, 2.0, 3.0, 6.0];
        let removed = a.remove_null_space(&mut v);
        assert_eq!(removed, 3.0);
        assert_eq!(v, vec![-2.0, -1.0, 0.0, 3.0]);
    }

    #[test]
    fn separate_components_are_found() {
        // Cells 0-1 and 3 are unknowns, cell 2 is a solid: two components; the
        // second touches a Dirichlet boundary.
        use CellRole::{Excluded, Unknown};
        let unknown = vec![Unknown, Unknown, Excluded, Unknown];
        let dirichlet = vec![0.0, 0.0, 0.0, 1.0];
        let a =
            PoissonSystem::new([4, 1], unknown, [vec![1.0; 5], vec![1.0; 8]], dirichlet).unwrap();
        assert_eq!(a.floating_component_count(), 1);
        assert_eq!(a.diagonal(), &[1.0, 1.0, 0.0, 1.0]);
        let mut v = vec![1.0, 3.0, 7.0, 5.0];
        a.remove_null_space(&mut v);
        assert_eq!(v, vec![-1.0, 1.0, 7.0, 5.0]);
    }

    #[test]
    fn a_system_after_another_finds_its_own_components() {
        use CellRole::{Excluded, Unknown};
        let first = PoissonSystem::new(
            [4, 1],
            vec![Unknown; 4],
            [vec![1.0; 5], vec![1.0; 8]],
            vec![0.0; 4],
        )
        .unwrap();
        assert_eq!(first.floating_component_count(), 1);
        // New coefficients, same coupling: the same single floating component.
        let reweighted = PoissonSystem::new_after(
            &first,
            [4, 1],
            vec![Unknown; 4],
            [vec![1.0, 0.2, 5.0, 0.2, 1.0], vec![1.0; 8]],
            vec![0.0; 4],
        )
        .unwrap();
        assert_eq!(reweighted.floating_component_count(), 1);
        assert_eq!(reweighted.diagonal(), &[0.2, 5.2, 5.2, 0.2]);
        assert_ne!(reweighted.id(), first.id());
        // A solid splits the strip and a Dirichlet face anchors one part: the
        // components are searched again.
        let split = PoissonSystem::new_after(
            &reweighted,
            [4, 1],
            vec![Unknown, Unknown, Excluded, Unknown],
            [vec![1.0; 5], vec![1.0; 8]],
            vec![0.0, 0.0, 0.0, 1.0],
        )
        .unwrap();
        assert_eq!(split.floating_component_count(), 1);
        let mut v = vec![1.0, 3.0, 7.0, 5.0];
        split.remove_null_space(&mut v);
        assert_eq!(v, vec![-1.0, 1.0, 7.0, 5.0]);
    }

    #[test]
    fn bad_coefficients_are_refused() {
        let faces = [vec![1.0, -1.0, 1.0], vec![1.0; 4]];
        assert!(matches!(
            PoissonSystem::new([2, 1], vec![CellRole::Unknown; 2], faces, vec![0.0; 2]),
            Err(PressureError::NegativeCoefficient { .. })
        ));
        let faces = [vec![1.0, f64::NAN, 1.0], vec![1.0; 4]];
        assert!(matches!(
            PoissonSystem::new([2, 1], vec![CellRole::Unknown; 2], faces, vec![0.0; 2]),
            Err(PressureError::NonFinite { .. })
        ));
    }
}
