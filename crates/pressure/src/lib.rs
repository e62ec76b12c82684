//! The pressure Poisson equation on the MAC grid, and its solvers.
//!
//! The projection step of an incompressible flow solver (Chorin 1968) makes an
//! intermediate face velocity `u*` divergence free (or gives it a prescribed
//! divergence `s`):
//!
//! ```text
//! u = u* - dt/rho grad p,   div u = s   =>   -div(dt/rho grad p) = s - div u*.
//! ```
//!
//! Discretised on cell-centred pressures and face velocities, every fluid cell `c`
//! gets one equation
//!
//! ```text
//! sum_faces w_f (p_c - p_nb) = (dx^2 / dt) (s_c - div u*_c),     w_f = 1 / rho_f,
//! ```
//!
//! where faces against a solid (Neumann: the face velocity is prescribed) have no
//! term and faces against a Dirichlet cell (open boundary, later a free surface)
//! have `p_nb` known. The matrix is symmetric positive (semi)definite.
//!
//! * [`PoissonSystem`] holds the matrix as a stencil on the grid (matrix free);
//! * [`PoissonSolver`] is the trait every solver implements: [`CholeskySolver`]
//!   (faer's sparse Cholesky, the exact reference), [`PcgSolver`] (conjugate
//!   gradients with a modified incomplete Cholesky preconditioner) and
//!   [`MgpcgSolver`] (conjugate gradients with a multigrid V-cycle, McAdams et al.
//!   2010, the default);
//! * [`mac`] assembles the system from cell kinds and domain walls and applies the
//!   projection to a [`MacVelocity`](meltburn_levelset::MacVelocity).
//!
//! Precision: the solve runs in `f64` (vectors and coefficients); velocities stay
//! `f32` in storage.

mod cholesky;
mod error;
pub mod mac;
mod mic0;
pub mod multigrid;
mod pcg;
mod preconditioner;
mod solver;
mod system;

pub use cholesky::CholeskySolver;
pub use error::PressureError;
pub use mac::{
    Assembly, CellKind, Density, Domain, FaceRole, Front, Projection, ProjectionReport, Wall,
};
pub use mic0::Mic0;
pub use multigrid::Multigrid;
pub use pcg::{MgpcgSolver, Pcg, PcgSolver};
pub use preconditioner::Preconditioner;
pub use solver::{MAX_ITERATIONS, PoissonSolver, SolveReport, SolverKind, StopReason, Tolerance};
pub use system::{CellRole, PoissonSystem};
