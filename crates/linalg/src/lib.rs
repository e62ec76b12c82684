//! Linear algebra that more than one part of meltburn solves with: conjugate
//! gradients generic over the operator and the preconditioner ([`cg`]), and
//! the parallel, reproducible vector kernels they run on ([`vector`]).
//!
//! The pressure projection's Poisson solves (matrix free on the grid stencil,
//! preconditioned by a multigrid V-cycle or MIC(0)) and the solids' Newton
//! steps (a sparse Hessian preconditioned by a single-precision Cholesky
//! factor) are the same iteration with different operators, so it is written
//! once, here.

pub mod cg;
pub mod vector;

pub use cg::{
    Breakdown, Operator, Preconditioner, Settings, Solved, Start, Stop, conjugate_gradients,
};
pub use vector::{Kernels, Parallel, Serial};
