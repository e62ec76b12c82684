//! Preconditioned conjugate gradients (Hestenes and Stiefel 1952; Saad,
//! *Iterative Methods for Sparse Linear Systems*, 2003, algorithm 9.1), generic
//! over the operator and the preconditioner.
//!
//! For a symmetric positive definite `A` and preconditioner `M ~ A`, each
//! iteration takes the step along the search direction `s` that minimises the
//! energy norm of the error, `alpha = (r . z) / (s . A s)` with `z = M^-1 r`,
//! and makes the next direction `A`-conjugate to the last, `s <- z + beta s`,
//! `beta = (r' . z') / (r . z)`. The vector kernels are a parameter
//! ([`Kernels`]): the parallel ones for a grid's millions of unknowns, plain
//! loops for a solid's tens of thousands; either gives the same bits on any
//! number of threads.

use crate::vector::Kernels;

/// A symmetric linear operator `A`.
pub trait Operator {
    /// `y = A x`.
    fn apply(&mut self, x: &[f64], y: &mut [f64]);

    /// `r = b - A x`. An operator with a fused kernel overrides it.
    fn residual(&mut self, x: &[f64], b: &[f64], r: &mut [f64]) {
        self.apply(x, r);
        for (r, b) in r.iter_mut().zip(b) {
            *r = b - *r;
        }
    }
}

/// A preconditioner: `z ~ A^-1 r`, symmetric positive definite.
pub trait Preconditioner {
    /// `z = M^-1 r`.
    fn apply(&mut self, r: &[f64], z: &mut [f64]);
}

/// Where the iteration starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Start {
    /// From `x = 0` (whatever `x` holds), which saves a product with `A`.
    Zero,
    /// From the `x` given.
    Guess,
}

/// When the iteration has converged.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stop {
    /// Once `max_i |r_i|` is at most this.
    MaxResidual(f64),
    /// Once the residual's `M^-1` norm, `sqrt(r . M^-1 r)`, is at most this
    /// fraction of the first residual's: an inexact Newton step's criterion
    /// (Dembo, Eisenstat and Steihaug 1982).
    RelativePreconditioned(f64),
}

/// How a solve starts, when it stops, and how long it may take.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Where the iteration starts.
    pub start: Start,
    /// When it has converged.
    pub stop: Stop,
    /// Iterations at most.
    pub max_iterations: usize,
}

/// A converged solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solved {
    /// Iterations taken (0: the start was already converged).
    pub iterations: usize,
    /// The stopping measure at the end: `max |r_i|` or `r . M^-1 r`.
    pub residual: f64,
}

/// Why the iteration stopped short of convergence.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Breakdown {
    /// A search direction with `s . A s <= 0`: `A` is not positive definite
    /// along it, or (for a semi-definite `A`) the residual is below rounding
    /// and the direction vanished. `x` holds the iterate before that step.
    NoCurvature {
        /// The iteration that met it.
        iteration: usize,
    },
    /// The curvature or the residual became NaN or infinite.
    NonFinite {
        /// What did.
        what: &'static str,
    },
    /// No convergence within the iterations allowed.
    NotConverged {
        /// Iterations taken.
        iterations: usize,
        /// The stopping measure at the end.
        residual: f64,
    },
}

/// Solves `A x = b` by conjugate gradients preconditioned by `m`, as
/// `settings` say, on the vector `kernels`. `work` is resized to hold the
/// residual, the preconditioned residual and the search direction (three
/// vectors of `b`'s length); keeping it between solves saves the allocation.
pub fn conjugate_gradients<A: Operator, M: Preconditioner, K: Kernels>(
    a: &mut A,
    m: &mut M,
    b: &[f64],
    x: &mut [f64],
    settings: Settings,
    kernels: K,
    work: &mut Vec<f64>,
) -> Result<Solved, Breakdown> {
    let Settings {
        start,
        stop,
        max_iterations,
    } = settings;
    let n = b.len();
    work.resize(3 * n, 0.0);
    let (r, rest) = work.split_at_mut(n);
    let (z, s) = rest.split_at_mut(n);
    match start {
        Start::Zero => {
            x.fill(0.0);
            r.copy_from_slice(b);
        }
        Start::Guess => a.residual(x, b, r),
    }
    if let Stop::MaxResidual(target) = stop {
        let residual = kernels.max_abs(r);
        if residual <= target {
            return Ok(Solved {
                iterations: 0,
                residual,
            });
        }
    }
    m.apply(r, z);
    s.copy_from_slice(z);
    let mut rho = kernels.dot(r, z);
    let goal = match stop {
        Stop::RelativePreconditioned(relative) => relative * relative * rho,
        Stop::MaxResidual(_) => f64::NAN,
    };
    if rho <= goal {
        return Ok(Solved {
            iterations: 0,
            residual: rho,
        });
    }
    let mut residual = f64::INFINITY;
    for iteration in 1..=max_iterations {
        // `z` holds `A s` until the preconditioner overwrites it.
        a.apply(s, z);
        let curvature = kernels.dot(s, z);
        if curvature.is_nan() {
            return Err(Breakdown::NonFinite {
                what: "the search direction's curvature",
            });
        }
        if curvature <= 0.0 {
            return Err(Breakdown::NoCurvature { iteration });
        }
        let alpha = rho / curvature;
        kernels.axpy(alpha, s, x);
        kernels.axpy(-alpha, z, r);
        if let Stop::MaxResidual(target) = stop {
            residual = kernels.max_abs(r);
            if residual <= target {
                return Ok(Solved {
                    iterations: iteration,
                    residual,
                });
            }
            if !residual.is_finite() {
                return Err(Breakdown::NonFinite {
                    what: "the residual",
                });
            }
        }
        m.apply(r, z);
        let rho_next = kernels.dot(r, z);
        if rho_next <= goal {
            return Ok(Solved {
                iterations: iteration,
                residual: rho_next,
            });
        }
        kernels.xpby(z, rho_next / rho, s);
        rho = rho_next;
        if matches!(stop, Stop::RelativePreconditioned(_)) {
            residual = rho;
        }
    }
    Err(Breakdown::NotConverged {
        iterations: max_iterations,
        residual,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vector::{Kernels, Parallel, Serial};

    /// The 1D Dirichlet Laplacian `tridiag(-1, 2, -1)` of size `n`.
    struct Laplacian;

    impl Operator for Laplacian {
        fn apply(&mut self, x: &[f64], y: &mut [f64]) {
            let n = x.len();
            for i in 0..n {
                let left = if i > 0 { x[i - 1] } else { 0.0 };
                let right = if i + 1 < n { x[i + 1] } else { 0.0 };
                y[i] = 2.0 * x[i] - left - right;
            }
        }
    }

    /// Jacobi: `M = diag(A) = 2 I`.
    struct Jacobi;

    impl Preconditioner for Jacobi {
        fn apply(&mut self, r: &[f64], z: &mut [f64]) {
            for (z, r) in z.iter_mut().zip(r) {
                *z = 0.5 * r;
            }
        }
    }

    /// The Laplacian's solve with Jacobi, in at most 1000 iterations.
    fn solve(b: &[f64], x: &mut [f64], start: Start, stop: Stop) -> Result<Solved, Breakdown> {
        let settings = Settings {
            start,
            stop,
            max_iterations: 1000,
        };
        conjugate_gradients(
            &mut Laplacian,
            &mut Jacobi,
            b,
            x,
            settings,
            Serial,
            &mut Vec::new(),
        )
    }

    /// `-u'' = 1` on (0, 1) with `u(0) = u(1) = 0`: `u = x (1 - x) / 2`,
    /// which the second-order difference reproduces exactly at the nodes.
    #[test]
    fn solves_the_discrete_poisson_problem_exactly() {
        let n = 63;
        let h = 1.0 / (n + 1) as f64;
        let b = vec![h * h; n];
        let mut x = vec![0.0; n];
        let solved = solve(&b, &mut x, Start::Zero, Stop::MaxResidual(1e-14)).unwrap();
        // In exact arithmetic CG ends in at most n iterations; by symmetry in
        // about n / 2 here.
        assert!(solved.iterations <= n, "{solved:?}");
        for (i, xi) in x.iter().enumerate() {
            let p = (i + 1) as f64 * h;
            assert!((xi - 0.5 * p * (1.0 - p)).abs() < 1e-12, "{i}: {xi}");
        }
        // From the answer as a guess, nothing is left to do.
        let again = solve(&b, &mut x, Start::Guess, Stop::MaxResidual(1e-12)).unwrap();
        assert_eq!(again.iterations, 0);
    }

    #[test]
    fn the_relative_criterion_measures_the_preconditioned_residual() {
        let n = 40;
        let b: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        let mut x = vec![1.0; n];
        let solved = solve(&b, &mut x, Start::Zero, Stop::RelativePreconditioned(1e-6)).unwrap();
        let mut ax = vec![0.0; n];
        Laplacian.apply(&x, &mut ax);
        let r: Vec<f64> = b.iter().zip(&ax).map(|(b, a)| b - a).collect();
        let first = 0.5 * Serial.dot(&b, &b);
        let last = 0.5 * Serial.dot(&r, &r);
        assert!(
            last <= 1e-12 * first * (1.0 + 1e-6),
            "{last} against {first}"
        );
        assert!((solved.residual - last).abs() <= 1e-9 * first);
    }

    #[test]
    fn an_indefinite_operator_and_a_short_budget_are_reported() {
        struct Negative;
        impl Operator for Negative {
            fn apply(&mut self, x: &[f64], y: &mut [f64]) {
                for (y, x) in y.iter_mut().zip(x) {
                    *y = -x;
                }
            }
        }
        let settings = |max_iterations| Settings {
            start: Start::Zero,
            stop: Stop::MaxResidual(1e-12),
            max_iterations,
        };
        let b = vec![1.0; 8];
        let mut x = vec![0.0; 8];
        let mut work = Vec::new();
        let negative = conjugate_gradients(
            &mut Negative,
            &mut Jacobi,
            &b,
            &mut x,
            settings(10),
            Parallel,
            &mut work,
        );
        assert_eq!(negative, Err(Breakdown::NoCurvature { iteration: 1 }));
        let b: Vec<f64> = (0..50).map(|i| f64::from(i % 7)).collect();
        let mut x = vec![0.0; 50];
        let short = conjugate_gradients(
            &mut Laplacian,
            &mut Jacobi,
            &b,
            &mut x,
            settings(3),
            Parallel,
            &mut work,
        );
        assert!(matches!(
            short,
            Err(Breakdown::NotConverged { iterations: 3, .. })
        ));
    }
}
