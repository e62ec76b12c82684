//! The multigrid preconditioner of McAdams, Sifakis and Teran (2010), "A parallel
//! multigrid Poisson solver for fluids simulation on large grids".
//!
//! One V-cycle approximates `A^-1 r`: on each level damped Jacobi smoothing
//! from a zero guess, the residual restricted to the next coarser
//! level, the coarse correction prolonged back, and as many smoothing sweeps
//! again; the coarsest level is smoothed many times. Jacobi is symmetric in the
//! energy inner product, the pre- and post-smoothing match, and prolongation is
//! the transpose of restriction, so the cycle is a fixed symmetric positive
//! operator: a valid preconditioner for conjugate gradients. Every sweep updates
//! all cells independently, so the cycle runs in parallel and gives the same
//! result however the threads are scheduled.
//!
//! The hierarchy follows the domain's shape (obstacles, a free surface, thin
//! solids) through the coarsening of cell roles in [`transfer`]; levels are
//! stored in `f32`.

mod level;
mod transfer;

use crate::PoissonSystem;
use crate::preconditioner::Preconditioner;
use level::Level;
use transfer::{RestrictionScratch, coarsen, prolong_add, restrict};

/// Jacobi damping `2D / (2D + 1)`: it minimises the amplification of the
/// high-frequency modes (those with eigenvalues of `D^-1 A` in `[1/D, 2]`), to
/// 0.6 in 2D and 5/7 in 3D.
fn omega<const D: usize>() -> f32 {
    (2 * D) as f32 / (2 * D + 1) as f32
}

/// Smoothing sweeps before and after the coarse correction.
const SWEEPS: usize = 3;
/// Sweeps on the coarsest level.
const BOTTOM_SWEEPS: usize = 40;
/// Coarsening stops at levels with fewer unknowns than this, or with an axis of
/// four cells or fewer.
const COARSEST_UNKNOWNS: usize = 256;

/// The multigrid V-cycle as a preconditioner.
#[derive(Debug)]
pub struct Multigrid<const D: usize> {
    system_id: u64,
    levels: Vec<Level<D>>,
    scratch: RestrictionScratch,
}

impl<const D: usize> Multigrid<D> {
    /// Number of levels in the hierarchy.
    pub fn depth(&self) -> usize {
        self.levels.len()
    }

    fn cycle(levels: &mut [Level<D>], scratch: &mut RestrictionScratch) {
        let Some((fine, rest)) = levels.split_first_mut() else {
            return;
        };
        if rest.is_empty() {
            fine.jacobi_from_zero(omega::<D>());
            for _ in 1..BOTTOM_SWEEPS {
                fine.jacobi(omega::<D>());
            }
            return;
        }
        fine.jacobi_from_zero(omega::<D>());
        for _ in 1..SWEEPS {
            fine.jacobi(omega::<D>());
        }
        fine.residual();
        restrict(fine, &mut rest[0], scratch);
        Self::cycle(rest, scratch);
        prolong_add(&mut rest[0], fine);
        for _ in 0..SWEEPS {
            fine.jacobi(omega::<D>());
        }
    }
}

impl<const D: usize> Preconditioner<D> for Multigrid<D> {
    const NAME: &'static str = "mgpcg";

    fn build(system: &PoissonSystem<D>) -> Self {
        let mut levels = vec![Level::finest(system)];
        loop {
            let last = &levels[levels.len() - 1];
            if last.unknown_count() < COARSEST_UNKNOWNS || last.shape.iter().any(|&n| n <= 4) {
                break;
            }
            let next = coarsen(last);
            levels.push(next);
        }
        Self {
            system_id: system.id(),
            levels,
            scratch: RestrictionScratch::default(),
        }
    }

    fn system_id(&self) -> u64 {
        self.system_id
    }

    fn apply(&mut self, system: &PoissonSystem<D>, r: &[f64], z: &mut [f64]) {
        debug_assert_eq!(r.len(), system.cell_count());
        self.levels[0].load_rhs(r);
        Self::cycle(&mut self.levels, &mut self.scratch);
        // Off the unknowns the V-cycle's result is already zero.
        self.levels[0].store_solution(z);
    }
}
