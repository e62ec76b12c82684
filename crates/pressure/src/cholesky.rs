//! The direct reference solver: faer's sparse Cholesky factorisation.

use crate::solver::{PoissonSolver, StopReason, Tolerance};
use crate::{PoissonSystem, PressureError};
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};

/// Solves `A p = b` exactly (to rounding) by `A = L L^T` with faer's supernodal
/// sparse Cholesky under AMD ordering.
///
/// The symbolic factorisation is kept while the sparsity pattern stays the same,
/// and the numeric one while the system does ([`PoissonSystem::id`]); a smoke
/// simulation with static obstacles factorises once and then only substitutes.
///
/// On a floating component (pure Neumann) the matrix is singular. The right-hand
/// side has been made compatible by then, so every solution differs by a constant;
/// the first cell of the component is held at zero (dropping its row and column
/// leaves a positive definite matrix whose solution also satisfies the dropped
/// equation), and the caller then fixes the constant by zero mean.
///
/// Fill grows about as `N^1.5` for a 3D grid: this is the reference for tests and
/// small grids, not a solver for large ones.
#[derive(Debug, Default)]
pub struct CholeskySolver {
    cache: Option<Factorization>,
    symbolic_factorizations: usize,
}

#[derive(Debug)]
struct Factorization {
    system_id: u64,
    /// Compact index of every cell (`u32::MAX`: not in the matrix).
    compact: Vec<u32>,
    /// The lower-triangular pattern, for reuse of the symbolic factorisation.
    pattern: Vec<(u32, u32)>,
    symbolic: SymbolicLlt<usize>,
    numeric: Llt<usize, f64>,
}

const NOT_IN_MATRIX: u32 = u32::MAX;

impl CholeskySolver {
    /// How many symbolic factorisations it has computed: one per sparsity pattern.
    pub fn symbolic_factorizations(&self) -> usize {
        self.symbolic_factorizations
    }

    fn factorize<const D: usize>(
        &mut self,
        system: &PoissonSystem<D>,
    ) -> Result<(), PressureError> {
        if self
            .cache
            .as_ref()
            .is_some_and(|f| f.system_id == system.id())
        {
            return Ok(());
        }
        let n = system.cell_count();
        let mut pinned = vec![false; n];
        for f in system.floating() {
            pinned[f.first] = true;
        }
        let mut compact = vec![NOT_IN_MATRIX; n];
        let mut size = 0u32;
        for c in 0..n {
            if system.is_unknown(c) && !pinned[c] {
                compact[c] = size;
                size += 1;
            }
        }
        let strides = system.strides();
        let mut triplets = Vec::with_capacity(size as usize * (D + 1));
        let mut pattern = Vec::with_capacity(size as usize * (D + 1));
        for c in 0..n {
            let i = compact[c];
            if i == NOT_IN_MATRIX {
                continue;
            }
            triplets.push(Triplet::new(i as usize, i as usize, system.diagonal()[c]));
            pattern.push((i, i));
            for (a, &s) in strides.iter().enumerate() {
                let w = system.coupling(a)[c];
                if c >= s && w > 0.0 && compact[c - s] != NOT_IN_MATRIX {
                    let j = compact[c - s];
                    triplets.push(Triplet::new(i as usize, j as usize, -w));
                    pattern.push((i, j));
                }
            }
        }
        let size = size as usize;
        let matrix = SparseColMat::<usize, f64>::try_new_from_triplets(size, size, &triplets)
            .map_err(|e| PressureError::Factorization(format!("{e:?}")))?;
        let symbolic = match self.cache.take() {
            Some(old) if old.pattern == pattern => old.symbolic,
            _ => {
                self.symbolic_factorizations += 1;
                SymbolicLlt::try_new(matrix.symbolic(), Side::Lower)
                    .map_err(|e| PressureError::Factorization(format!("{e:?}")))?
            }
        };
        let numeric = Llt::try_new_with_symbolic(symbolic.clone(), matrix.as_ref(), Side::Lower)
            .map_err(|e| PressureError::Factorization(format!("{e:?}")))?;
        self.cache = Some(Factorization {
            system_id: system.id(),
            compact,
            pattern,
            symbolic,
            numeric,
        });
        Ok(())
    }
}

impl<const D: usize> PoissonSolver<D> for CholeskySolver {
    fn name(&self) -> &'static str {
        "cholesky"
    }

    fn solve_compatible(
        &mut self,
        system: &PoissonSystem<D>,
        rhs: &[f64],
        solution: &mut [f64],
        _tolerance: &Tolerance,
    ) -> Result<(usize, StopReason), PressureError> {
        self.factorize(system)?;
        let Some(f) = self.cache.as_ref() else {
            return Err(PressureError::Factorization(
                "no factorisation was kept".into(),
            ));
        };
        let size = f.compact.iter().filter(|&&i| i != NOT_IN_MATRIX).count();
        let mut x = Mat::<f64>::zeros(size, 1);
        for (c, &i) in f.compact.iter().enumerate() {
            if i != NOT_IN_MATRIX {
                x[(i as usize, 0)] = rhs[c];
            }
        }
        f.numeric.solve_in_place(x.as_mut());
        for (c, &i) in f.compact.iter().enumerate() {
            solution[c] = if i == NOT_IN_MATRIX {
                0.0
            } else {
                x[(i as usize, 0)]
            };
        }
        Ok((0, StopReason::Direct))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::CellRole;

    fn strip(weight: f64) -> PoissonSystem<2> {
        let faces = [vec![weight; 9], vec![0.0; 16]];
        let mut dirichlet = vec![0.0; 8];
        dirichlet[7] = weight;
        PoissonSystem::new([8, 1], vec![CellRole::Unknown; 8], faces, dirichlet).unwrap()
    }

    #[test]
    fn the_symbolic_factorisation_is_reused_while_the_pattern_stays() {
        let mut solver = CholeskySolver::default();
        let tolerance = Tolerance::default();
        for weight in [1.0, 2.5, 0.1] {
            let system = strip(weight);
            let mut rhs = vec![1.0; 8];
            let mut p = vec![0.0; 8];
            let report = solver.solve(&system, &mut rhs, &mut p, &tolerance).unwrap();
            assert!(report.relative_residual < 1e-12);
        }
        assert_eq!(solver.symbolic_factorizations(), 1);
        // A new pattern (a cell removed) needs a new one.
        let mut roles = vec![CellRole::Unknown; 8];
        roles[3] = CellRole::Excluded;
        let mut dirichlet = vec![0.0; 8];
        dirichlet[7] = 1.0;
        dirichlet[0] = 1.0;
        let system =
            PoissonSystem::new([8, 1], roles, [vec![1.0; 9], vec![0.0; 16]], dirichlet).unwrap();
        solver
            .solve(&system, &mut [1.0; 8], &mut [0.0; 8], &tolerance)
            .unwrap();
        assert_eq!(solver.symbolic_factorizations(), 2);
    }
}
