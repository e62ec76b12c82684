//! The corotated model with inversion handling (Irving, Teran and Fedkiw 2004;
//! Stomakhin, Howes, Schroeder and Teran 2012):
//!
//! `psi(F) = mu sum_i (sigma_i - 1)^2 + lambda / 2 (J - 1)^2`, `J = sigma_1 sigma_2 sigma_3`,
//!
//! over the singular values of `F = U Sigma V^T` taken with `U` and `V`
//! rotations, so that an inverted element has one negative singular value and
//! the energy still pushes it back. The stress is `P = U diag(dpsi / dsigma) V^T`.
//! Its differential is assembled in the diagonal space of the SVD (Teran,
//! Sifakis, Irving and Fedkiw 2005): a 3 x 3 block on the diagonal entries and a
//! 2 x 2 block on each pair of off-diagonal entries. Where Newton's method
//! needs a definite Hessian, each block's negative eigenvalues are replaced by
//! their absolute values (Chen, Kim and Sun 2024, "absolute eigenvalue
//! filtering"), which converges faster under compression than clamping them
//! to zero.

use nalgebra::{Matrix2, Matrix3, SymmetricEigen, Vector3};

/// `F = U diag(sigma) V^T` with `U`, `V` proper rotations: the smallest singular
/// value carries the sign of `det F`.
///
/// `V` holds the eigenvectors of `F^T F` (cyclic Jacobi rotations), ordered
/// by decreasing eigenvalue; `U` follows from the columns `b_i` of `F V` by
/// Gram-Schmidt, `u_3 = u_1 x u_2`, and `sigma_i = u_i . b_i`, which
/// keeps the singular values accurate to round-off of `|F|` instead of
/// the square root of that of `F^T F`.
pub fn rotation_svd(f: &Matrix3<f64>) -> (Matrix3<f64>, Vector3<f64>, Matrix3<f64>) {
    let scale = f.norm();
    if !scale.is_finite() {
        // Positions that left the numbers give an energy that says so.
        return (
            Matrix3::identity(),
            Vector3::repeat(f64::NAN),
            Matrix3::identity(),
        );
    }
    if scale == 0.0 {
        return (Matrix3::identity(), Vector3::zeros(), Matrix3::identity());
    }
    let (eigenvalues, mut v) = jacobi_eigen(&(f.transpose() * f));
    let mut order = [0, 1, 2];
    order.sort_by(|&a, &b| eigenvalues[b].total_cmp(&eigenvalues[a]));
    v = Matrix3::from_columns(&order.map(|k| v.column(k).into_owned()));
    if v.determinant() < 0.0 {
        v.column_mut(2).neg_mut();
    }
    let b = f * v;
    let b1 = b.column(0).into_owned();
    let u1 = if b1.norm() > 1e-300 {
        b1.normalize()
    } else {
        Vector3::x()
    };
    let mut w = b.column(1) - u1 * u1.dot(&b.column(1));
    if w.norm() <= 1e-14 * scale {
        // Rank one or less: any direction across u1.
        let axis = if u1.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        w = axis - u1 * u1.dot(&axis);
    }
    let u2 = w.normalize();
    let u3 = u1.cross(&u2);
    let u = Matrix3::from_columns(&[u1, u2, u3]);
    let sigma = Vector3::new(
        u1.dot(&b.column(0)),
        u2.dot(&b.column(1)),
        u3.dot(&b.column(2)),
    );
    (u, sigma, v)
}

/// The eigenvalues and eigenvectors (columns) of a symmetric 3 x 3 matrix by
/// cyclic Jacobi rotations, each zeroing one off-diagonal entry; converges
/// quadratically, to round-off in a few sweeps.
fn jacobi_eigen(m: &Matrix3<f64>) -> (Vector3<f64>, Matrix3<f64>) {
    let mut a = *m;
    let mut v = Matrix3::identity();
    let size = a.norm();
    for _ in 0..12 {
        let off = a[(0, 1)].powi(2) + a[(0, 2)].powi(2) + a[(1, 2)].powi(2);
        if off <= (1e-16 * size).powi(2) {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            let apq = a[(p, q)];
            if apq == 0.0 {
                continue;
            }
            let theta = (a[(q, q)] - a[(p, p)]) / (2.0 * apq);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            // A <- J^T A J and V <- V J with the rotation J in the (p, q) plane.
            for k in 0..3 {
                let (akp, akq) = (a[(k, p)], a[(k, q)]);
                a[(k, p)] = c * akp - s * akq;
                a[(k, q)] = s * akp + c * akq;
            }
            for k in 0..3 {
                let (apk, aqk) = (a[(p, k)], a[(q, k)]);
                a[(p, k)] = c * apk - s * aqk;
                a[(q, k)] = s * apk + c * aqk;
            }
            a[(p, q)] = 0.0;
            a[(q, p)] = 0.0;
            for k in 0..3 {
                let (vkp, vkq) = (v[(k, p)], v[(k, q)]);
                v[(k, p)] = c * vkp - s * vkq;
                v[(k, q)] = s * vkp + c * vkq;
            }
        }
    }
    (Vector3::new(a[(0, 0)], a[(1, 1)], a[(2, 2)]), v)
}

/// The corotated material at one deformation gradient: its singular values,
/// energy and stress; [`CorotatedState::stiffness`] adds the differential.
#[derive(Clone, Copy, Debug)]
pub struct CorotatedState {
    u: Matrix3<f64>,
    v: Matrix3<f64>,
    sigma: Vector3<f64>,
    stress_diagonal: Vector3<f64>,
    energy: f64,
    mu: f64,
    lambda: f64,
}

/// The stress differential at one deformation gradient, in the diagonal
/// space of its SVD: a 3 x 3 block on the diagonal entries and a 2 x 2 block
/// on each pair of off-diagonal entries.
#[derive(Clone, Copy, Debug)]
pub struct CorotatedStiffness {
    diagonal_block: Matrix3<f64>,
    pair_blocks: [Matrix2<f64>; 3],
}

/// Index pairs of the off-diagonal blocks and the third index.
const PAIRS: [(usize, usize, usize); 3] = [(0, 1, 2), (0, 2, 1), (1, 2, 0)];

impl CorotatedState {
    /// The state at `f` for Lamé parameters `mu`, `lambda`.
    pub fn new(f: &Matrix3<f64>, mu: f64, lambda: f64) -> Self {
        let (u, sigma, v) = rotation_svd(f);
        let j = sigma[0] * sigma[1] * sigma[2];
        let others = |i: usize| sigma[(i + 1) % 3] * sigma[(i + 2) % 3];
        let stress_diagonal =
            Vector3::from_fn(|i, _| 2.0 * mu * (sigma[i] - 1.0) + lambda * (j - 1.0) * others(i));
        let energy = mu * sigma.iter().map(|s| (s - 1.0).powi(2)).sum::<f64>()
            + 0.5 * lambda * (j - 1.0).powi(2);
        Self {
            u,
            v,
            sigma,
            stress_diagonal,
            energy,
            mu,
            lambda,
        }
    }

    /// The energy density `psi`, J/m^3.
    pub fn energy(&self) -> f64 {
        self.energy
    }

    /// The signed singular values of `F`.
    pub fn singular_values(&self) -> Vector3<f64> {
        self.sigma
    }

    /// The first Piola-Kirchhoff stress `P = dpsi / dF`.
    pub fn stress(&self) -> Matrix3<f64> {
        self.u * Matrix3::from_diagonal(&self.stress_diagonal) * self.v.transpose()
    }

    /// The stress differential: exact where `exact` (it may be indefinite
    /// away from rest), otherwise with each block's negative eigenvalues
    /// replaced by their absolute values.
    pub fn stiffness(&self, exact: bool) -> CorotatedStiffness {
        let (mu, lambda, sigma) = (self.mu, self.lambda, self.sigma);
        let j = sigma[0] * sigma[1] * sigma[2];
        let others = |i: usize| sigma[(i + 1) % 3] * sigma[(i + 2) % 3];
        let diagonal_block = Matrix3::from_fn(|i, k| {
            if i == k {
                2.0 * mu + lambda * others(i) * others(i)
            } else {
                let third = 3 - i - k;
                lambda * sigma[third] * (2.0 * j - 1.0)
            }
        });
        let pair_blocks = PAIRS.map(|(i, k, third)| {
            // Eigenvalues of the block on (dF_ik, dF_ki): (p_i - p_k) / (s_i - s_k)
            // and (p_i + p_k) / (s_i + s_k), in closed form (no division by a
            // difference of singular values).
            let g = lambda * (j - 1.0) * sigma[third];
            let sum = (sigma[i] + sigma[k]).max(1e-6);
            let (symmetric, antisymmetric) = (2.0 * mu - g, 2.0 * mu * (1.0 - 2.0 / sum) + g);
            let (l1, l2) = if exact {
                (symmetric, antisymmetric)
            } else {
                (symmetric.abs(), antisymmetric.abs())
            };
            let (a, b) = (0.5 * (l1 + l2), 0.5 * (l1 - l2));
            Matrix2::new(a, b, b, a)
        });
        CorotatedStiffness {
            diagonal_block: if exact {
                diagonal_block
            } else {
                project_psd(&diagonal_block)
            },
            pair_blocks,
        }
    }

    /// `dP` for `dF`, with the differential `stiffness` of this state.
    pub fn stress_differential(
        &self,
        stiffness: &CorotatedStiffness,
        df: &Matrix3<f64>,
    ) -> Matrix3<f64> {
        let d = self.u.transpose() * df * self.v;
        let mut dp = Matrix3::zeros();
        let diagonal = stiffness.diagonal_block * Vector3::new(d[(0, 0)], d[(1, 1)], d[(2, 2)]);
        for i in 0..3 {
            dp[(i, i)] = diagonal[i];
        }
        for (block, &(i, k, _)) in stiffness.pair_blocks.iter().zip(&PAIRS) {
            let x = block * nalgebra::Vector2::new(d[(i, k)], d[(k, i)]);
            dp[(i, k)] = x[0];
            dp[(k, i)] = x[1];
        }
        self.u * dp * self.v.transpose()
    }
}

fn project_psd(m: &Matrix3<f64>) -> Matrix3<f64> {
    let eigen = SymmetricEigen::new(*m);
    if eigen.eigenvalues.iter().all(|&l| l >= 0.0) {
        return *m;
    }
    let clamped = eigen.eigenvalues.map(f64::abs);
    eigen.eigenvectors * Matrix3::from_diagonal(&clamped) * eigen.eigenvectors.transpose()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    const MU: f64 = 3.0;
    const LAMBDA: f64 = 5.0;

    fn sample_f() -> Matrix3<f64> {
        Matrix3::new(1.1, 0.2, -0.1, 0.05, 0.9, 0.3, -0.2, 0.1, 1.2)
    }

    /// The SVD reconstructs `F` with proper rotations, singular values in
    /// decreasing order of magnitude and the sign of `det F` on the last,
    /// for general, inverted, repeated and rank-deficient matrices.
    #[test]
    fn the_svd_reconstructs_f_with_rotations() {
        let r = Rotation3::from_euler_angles(0.3, -1.1, 2.0).into_inner();
        let cases = [
            sample_f(),
            Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -0.5)),
            r,
            r * Matrix3::from_diagonal(&Vector3::new(2.0, 2.0, 1e-9)) * r.transpose(),
            Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 1.0, 2.0, 3.0),
            Matrix3::zeros(),
            -sample_f(),
        ];
        let (_, sigma, _) = rotation_svd(&Matrix3::repeat(f64::NAN));
        assert!(sigma.iter().all(|s| s.is_nan()));
        for f in cases {
            let (u, sigma, v) = rotation_svd(&f);
            let rebuilt = u * Matrix3::from_diagonal(&sigma) * v.transpose();
            assert!(
                (rebuilt - f).norm() < 1e-12 * (1.0 + f.norm()),
                "{f} -> {rebuilt}"
            );
            for q in [u, v] {
                assert!((q.transpose() * q - Matrix3::identity()).norm() < 1e-12);
                assert!((q.determinant() - 1.0).abs() < 1e-12);
            }
            let slack = 1e-12 * (1.0 + f.norm());
            assert!(
                sigma[0] >= sigma[1] - slack && sigma[1] >= sigma[2].abs() - slack,
                "{sigma}"
            );
            assert!(
                sigma[2] * f.determinant() >= -1e-24,
                "{sigma} {}",
                f.determinant()
            );
        }
    }

    #[test]
    fn a_rotation_has_no_energy_and_no_stress() {
        let r = Rotation3::from_euler_angles(0.3, -1.1, 2.0).into_inner();
        let state = CorotatedState::new(&r, MU, LAMBDA);
        assert!(state.energy().abs() < 1e-24);
        assert!(state.stress().abs().max() < 1e-12);
    }

    #[test]
    fn the_stress_is_the_gradient_of_the_energy() {
        let f = sample_f();
        let p = CorotatedState::new(&f, MU, LAMBDA).stress();
        let h = 1e-6;
        for r in 0..3 {
            for c in 0..3 {
                let mut plus = f;
                plus[(r, c)] += h;
                let mut minus = f;
                minus[(r, c)] -= h;
                let numeric = (CorotatedState::new(&plus, MU, LAMBDA).energy()
                    - CorotatedState::new(&minus, MU, LAMBDA).energy())
                    / (2.0 * h);
                assert!(
                    (numeric - p[(r, c)]).abs() < 1e-6,
                    "{numeric} vs {}",
                    p[(r, c)]
                );
            }
        }
    }

    /// Where the energy is convex the projection changes nothing, and the
    /// differential matches finite differences of the stress.
    #[test]
    fn the_differential_matches_finite_differences_where_convex() {
        let f = sample_f();
        let state = CorotatedState::new(&f, MU, LAMBDA);
        let df = Matrix3::new(0.3, -0.1, 0.2, 0.05, 0.4, -0.3, 0.1, 0.2, -0.2);
        let h = 1e-6;
        let numeric = (CorotatedState::new(&(f + df * h), MU, LAMBDA).stress()
            - CorotatedState::new(&(f - df * h), MU, LAMBDA).stress())
            / (2.0 * h);
        let analytic = state.stress_differential(&state.stiffness(false), &df);
        assert!(
            (numeric - analytic).abs().max() < 1e-5,
            "{numeric} {analytic}"
        );
        let exact = state.stress_differential(&state.stiffness(true), &df);
        assert!((numeric - exact).abs().max() < 1e-5, "{numeric} {exact}");
    }

    #[test]
    fn an_inverted_element_has_one_negative_singular_value_and_a_restoring_stress() {
        let f = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -0.5));
        let state = CorotatedState::new(&f, MU, LAMBDA);
        let s = state.singular_values();
        assert_eq!(s.iter().filter(|&&x| x < 0.0).count(), 1);
        // The stress pushes the inverted direction back toward +1.
        assert!(state.stress()[(2, 2)] < 0.0);
        // The projected differential is positive semidefinite.
        let stiffness = state.stiffness(false);
        for k in 0..9 {
            let mut df = Matrix3::zeros();
            df[(k / 3, k % 3)] = 1.0;
            let dp = state.stress_differential(&stiffness, &df);
            assert!(dp.component_mul(&df).sum() >= -1e-12);
        }
    }
}
