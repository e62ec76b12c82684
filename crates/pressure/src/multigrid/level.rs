//! One level of the multigrid hierarchy: the stencil in `f32` on a padded grid,
//! and its work vectors.

use crate::system::{CellRole, PoissonSystem};
use meltburn_levelset::array::strides_of;
use rayon::prelude::*;

/// A Poisson stencil like [`PoissonSystem`]'s, stored in `f32` (the preconditioner
/// needs no more, and half the bytes halve its memory traffic) on a grid padded by
/// one ghost cell on every side, so that every interior cell has all its
/// neighbours in memory and the sweeps run branch free along contiguous rows.
/// Ghost cells are excluded: zero coupling, zero values.
#[derive(Debug)]
pub(crate) struct Level<const D: usize> {
    /// Interior cells along each axis.
    pub shape: [usize; D],
    /// Padded extent, `shape + 2`.
    pub padded: [usize; D],
    /// Strides of the padded layout.
    pub strides: [usize; D],
    pub roles: Vec<CellRole>,
    /// Coupling across the face between `c - e_a` and `c`.
    pub coupling: [Vec<f32>; D],
    pub dirichlet: Vec<f32>,
    pub diagonal: Vec<f32>,
    /// `1 / diagonal` on unknowns with a nonzero row, else 0.
    pub inverse_diagonal: Vec<f32>,
    /// Solution, right-hand side, and residual (also the Jacobi sweeps' target).
    pub x: Vec<f32>,
    pub b: Vec<f32>,
    pub r: Vec<f32>,
}

/// Offsets, within one padded plane (first index fixed), of the first interior
/// cell of each interior row (last index running).
pub(crate) fn row_offsets<const D: usize>(padded: &[usize; D], strides: &[usize; D]) -> Vec<usize> {
    let mut rows = vec![1usize];
    for a in 1..D.saturating_sub(1) {
        rows = rows
            .iter()
            .flat_map(|r| (1..padded[a] - 1).map(move |i| r + i * strides[a]))
            .collect();
    }
    rows
}

impl<const D: usize> Level<D> {
    /// The finest level: the system itself, rounded to `f32` and padded.
    pub fn finest(system: &PoissonSystem<D>) -> Self {
        let shape = system.shape();
        let padded: [usize; D] = std::array::from_fn(|a| shape[a] + 2);
        let strides = strides_of(shape);
        let padded_strides = strides_of(padded);
        let len: usize = padded.iter().product();
        let mut roles = vec![CellRole::Excluded; len];
        let mut dirichlet = vec![0.0f32; len];
        let mut coupling: [Vec<f32>; D] = std::array::from_fn(|_| vec![0.0; len]);
        for c in 0..system.cell_count() {
            let mut p = 0;
            let mut rest = c;
            for a in 0..D {
                let i = rest / strides[a];
                rest -= i * strides[a];
                p += (i + 1) * padded_strides[a];
            }
            roles[p] = system.roles()[c];
            dirichlet[p] = system.dirichlet()[c] as f32;
            for a in 0..D {
                coupling[a][p] = system.coupling(a)[c] as f32;
            }
        }
        Self::assemble(shape, roles, coupling, dirichlet)
    }

    /// A level from its padded roles, couplings and Dirichlet couplings.
    pub fn assemble(
        shape: [usize; D],
        roles: Vec<CellRole>,
        coupling: [Vec<f32>; D],
        dirichlet: Vec<f32>,
    ) -> Self {
        let padded: [usize; D] = std::array::from_fn(|a| shape[a] + 2);
        let strides = strides_of(padded);
        let len = roles.len();
        let diagonal: Vec<f32> = (0..len)
            .into_par_iter()
            .with_min_len(4096)
            .map(|c| {
                if roles[c] != CellRole::Unknown {
                    return 0.0;
                }
                // Unknowns are interior, so both neighbours exist.
                let mut d = dirichlet[c];
                for a in 0..D {
                    d += coupling[a][c] + coupling[a][c + strides[a]];
                }
                d
            })
            .collect();
        let inverse_diagonal = diagonal
            .iter()
            .map(|d| if *d > 0.0 { 1.0 / d } else { 0.0 })
            .collect();
        Self {
            shape,
            padded,
            strides,
            roles,
            coupling,
            dirichlet,
            diagonal,
            inverse_diagonal,
            x: vec![0.0; len],
            b: vec![0.0; len],
            r: vec![0.0; len],
        }
    }

    /// Copies the unpadded vector `r` (of the system's layout) into `b`.
    pub fn load_rhs(&mut self, r: &[f64]) {
        let row = self.shape[D - 1];
        let unpadded_plane = r.len() / self.shape[0];
        let plane = self.strides[0];
        let rows = row_offsets(&self.padded, &self.strides);
        self.b
            .par_chunks_mut(plane)
            .enumerate()
            .skip(1)
            .take(self.shape[0])
            .for_each(|(i, chunk)| {
                let source = &r[(i - 1) * unpadded_plane..i * unpadded_plane];
                for (n, &offset) in rows.iter().enumerate() {
                    for (b, r) in chunk[offset..offset + row]
                        .iter_mut()
                        .zip(&source[n * row..(n + 1) * row])
                    {
                        *b = *r as f32;
                    }
                }
            });
    }

    /// Copies the interior of `x` into the unpadded vector `z`.
    pub fn store_solution(&self, z: &mut [f64]) {
        let row = self.shape[D - 1];
        let unpadded_plane = z.len() / self.shape[0];
        let plane = self.strides[0];
        let rows = row_offsets(&self.padded, &self.strides);
        z.par_chunks_mut(unpadded_plane)
            .enumerate()
            .for_each(|(i, target)| {
                let source = &self.x[(i + 1) * plane..(i + 2) * plane];
                for (n, &offset) in rows.iter().enumerate() {
                    for (z, x) in target[n * row..(n + 1) * row]
                        .iter_mut()
                        .zip(&source[offset..offset + row])
                    {
                        *z = f64::from(*x);
                    }
                }
            });
    }

    pub fn unknown_count(&self) -> usize {
        self.roles
            .iter()
            .filter(|r| **r == CellRole::Unknown)
            .count()
    }

    /// Padded linear index of interior index `index`.
    pub fn padded_index(&self, index: [usize; D]) -> usize {
        (0..D).map(|a| (index[a] + 1) * self.strides[a]).sum()
    }

    /// Runs `kernel(start, len, out_row)` on every interior row, in parallel over
    /// planes, where `out_row` is that row of `out` and `start` its first cell.
    fn for_rows(&self, out: &mut [f32], kernel: impl Fn(usize, &mut [f32]) + Sync) {
        let rows = row_offsets(&self.padded, &self.strides);
        let len = self.shape[D - 1];
        let plane = self.strides[0];
        let interior = self.shape[0];
        out.par_chunks_mut(plane)
            .enumerate()
            .skip(1)
            .take(interior)
            .for_each(|(i, chunk)| {
                for &row in &rows {
                    kernel(i * plane + row, &mut chunk[row..row + len]);
                }
            });
    }

    /// The couplings and neighbour values of the row `start..start + len`.
    #[inline(always)]
    fn row<'a>(&'a self, x: &'a [f32], start: usize, len: usize) -> Row<'a, D> {
        let s = self.strides;
        Row {
            lower_w: std::array::from_fn(|a| &self.coupling[a][start..start + len]),
            upper_w: std::array::from_fn(|a| &self.coupling[a][start + s[a]..start + s[a] + len]),
            lower_x: std::array::from_fn(|a| &x[start - s[a]..start - s[a] + len]),
            upper_x: std::array::from_fn(|a| &x[start + s[a]..start + s[a] + len]),
        }
    }

    /// One damped Jacobi sweep, `x <- x + omega (D^-1 (b + N x) - x)` (with `N`
    /// the off-diagonal couplings), from `x` into `r`, then swapped. Cells off the
    /// unknowns have a zero inverse diagonal and stay zero.
    pub fn jacobi(&mut self, omega: f32) {
        let mut next = std::mem::take(&mut self.r);
        {
            let this = &*self;
            let x = &this.x;
            let len = this.shape[D - 1];
            this.for_rows(&mut next, |start, out| {
                let row = this.row(x, start, len);
                let xc = &x[start..start + len];
                let b = &this.b[start..start + len];
                let inverse = &this.inverse_diagonal[start..start + len];
                for k in 0..len {
                    let sum = b[k] + row.neighbours(k);
                    out[k] = xc[k] + omega * (inverse[k] * sum - xc[k]);
                }
            });
        }
        self.r = std::mem::replace(&mut self.x, next);
    }

    /// The first sweep from a zero guess: `x = omega D^-1 b`.
    pub fn jacobi_from_zero(&mut self, omega: f32) {
        let (b, inverse) = (&self.b, &self.inverse_diagonal);
        self.x
            .par_iter_mut()
            .zip(b.par_iter().zip(inverse.par_iter()))
            .with_min_len(4096)
            .for_each(|(x, (b, d))| *x = omega * d * b);
    }

    /// `r = b - A x` on the unknowns (zero elsewhere).
    pub fn residual(&mut self) {
        let mut r = std::mem::take(&mut self.r);
        {
            let this = &*self;
            let x = &this.x;
            let len = this.shape[D - 1];
            this.for_rows(&mut r, |start, out| {
                let row = this.row(x, start, len);
                let xc = &x[start..start + len];
                let b = &this.b[start..start + len];
                let d = &this.diagonal[start..start + len];
                let inverse = &this.inverse_diagonal[start..start + len];
                for k in 0..len {
                    let value = b[k] - d[k] * xc[k] + row.neighbours(k);
                    out[k] = if inverse[k] == 0.0 { 0.0 } else { value };
                }
            });
        }
        self.r = r;
    }
}

/// The couplings and neighbour values along one interior row.
pub(crate) struct Row<'a, const D: usize> {
    lower_w: [&'a [f32]; D],
    upper_w: [&'a [f32]; D],
    lower_x: [&'a [f32]; D],
    upper_x: [&'a [f32]; D],
}

impl<const D: usize> Row<'_, D> {
    /// `sum_a w_a(c) x_{c-e_a} + w_a(c+e_a) x_{c+e_a}` at position `k` of the row.
    #[inline(always)]
    fn neighbours(&self, k: usize) -> f32 {
        let mut sum = 0.0;
        for a in 0..D {
            sum +=
                self.lower_w[a][k] * self.lower_x[a][k] + self.upper_w[a][k] * self.upper_x[a][k];
        }
        sum
    }
}

/// Copies the values next to each side of a padded grid into its ghost cells,
/// axis by axis (edges and corners included): the mirror image a Neumann wall
/// would give.
pub(crate) fn mirror_into_ghosts<const D: usize>(
    values: &mut [f32],
    padded: &[usize; D],
    strides: &[usize; D],
) {
    for a in 0..D {
        let (n, s) = (padded[a], strides[a]);
        for block in values.chunks_mut(n * s) {
            block.copy_within(s..2 * s, 0);
            block.copy_within((n - 2) * s..(n - 1) * s, (n - 1) * s);
        }
    }
}
