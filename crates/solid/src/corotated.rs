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
pub fn rotation_svd(f: &Matrix3<f64>) -> (Matrix3<f64>, Vector3<f64>, Matrix3<f64>) {
    let svd = f.svd(true, true);
    let (Some(mut u), Some(v_t)) = (svd.u, svd.v_t) else {
        return (Matrix3::identity(), Vector3::zeros(), Matrix3::identity());
    };
    let mut v = v_t.transpose();
    let mut sigma = svd.singular_values;
    let smallest = sigma.imin();
    if u.determinant() < 0.0 {
        u.column_mut(smallest).neg_mut();
        sigma[smallest] = -sigma[smallest];
    }
    if v.determinant() < 0.0 {
        v.column_mut(smallest).neg_mut();
        sigma[smallest] = -sigma[smallest];
    }
    (u, sigma, v)
}

/// The corotated material at one deformation gradient, ready for stress and
/// stress differentials.
#[derive(Clone, Copy, Debug)]
pub struct CorotatedState {
    u: Matrix3<f64>,
    v: Matrix3<f64>,
    sigma: Vector3<f64>,
    stress_diagonal: Vector3<f64>,
    diagonal_block: Matrix3<f64>,
    pair_blocks: [Matrix2<f64>; 3],
    exact_diagonal_block: Matrix3<f64>,
    exact_pair_blocks: [Matrix2<f64>; 3],
    energy: f64,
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
        let mut hessian = Matrix3::from_fn(|i, k| {
            if i == k {
                2.0 * mu + lambda * others(i) * others(i)
            } else {
                let third = 3 - i - k;
                lambda * sigma[third] * (2.0 * j - 1.0)
            }
        });
        let exact_diagonal_block = hessian;
        hessian = project_psd(&hessian);
        let exact_pair_blocks = PAIRS.map(|(i, k, third)| {
            let g = lambda * (j - 1.0) * sigma[third];
            let sum = (sigma[i] + sigma[k]).max(1e-6);
            let (l1, l2) = (2.0 * mu - g, 2.0 * mu * (1.0 - 2.0 / sum) + g);
            let (a, b) = (0.5 * (l1 + l2), 0.5 * (l1 - l2));
            Matrix2::new(a, b, b, a)
        });
        let pair_blocks = PAIRS.map(|(i, k, third)| {
            // Eigenvalues of the block on (dF_ik, dF_ki): (p_i - p_k) / (s_i - s_k)
            // and (p_i + p_k) / (s_i + s_k), in closed form (no division by a
            // difference of singular values).
            let g = lambda * (j - 1.0) * sigma[third];
            let symmetric = 2.0 * mu - g;
            let sum = (sigma[i] + sigma[k]).max(1e-6);
            let antisymmetric = 2.0 * mu * (1.0 - 2.0 / sum) + g;
            let (l1, l2) = (symmetric.abs(), antisymmetric.abs());
            let (a, b) = (0.5 * (l1 + l2), 0.5 * (l1 - l2));
            Matrix2::new(a, b, b, a)
        });
        let energy = mu * sigma.iter().map(|s| (s - 1.0).powi(2)).sum::<f64>()
            + 0.5 * lambda * (j - 1.0).powi(2);
        Self {
            u,
            v,
            sigma,
            stress_diagonal,
            diagonal_block: hessian,
            pair_blocks,
            exact_diagonal_block,
            exact_pair_blocks,
            energy,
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

    /// The (definiteness-projected) stress differential `dP` for `dF`.
    pub fn stress_differential(&self, df: &Matrix3<f64>) -> Matrix3<f64> {
        self.differential(df, &self.diagonal_block, &self.pair_blocks)
    }

    /// The exact stress differential, which may be indefinite away from rest.
    pub fn exact_stress_differential(&self, df: &Matrix3<f64>) -> Matrix3<f64> {
        self.differential(df, &self.exact_diagonal_block, &self.exact_pair_blocks)
    }

    fn differential(
        &self,
        df: &Matrix3<f64>,
        diagonal_block: &Matrix3<f64>,
        pair_blocks: &[Matrix2<f64>; 3],
    ) -> Matrix3<f64> {
        let d = self.u.transpose() * df * self.v;
        let mut dp = Matrix3::zeros();
        let diagonal = diagonal_block * Vector3::new(d[(0, 0)], d[(1, 1)], d[(2, 2)]);
        for i in 0..3 {
            dp[(i, i)] = diagonal[i];
        }
        for (block, &(i, k, _)) in pair_blocks.iter().zip(&PAIRS) {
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
        let analytic = state.stress_differential(&df);
        assert!(
            (numeric - analytic).abs().max() < 1e-5,
            "{numeric} {analytic}"
        );
        let exact = state.exact_stress_differential(&df);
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
        for k in 0..9 {
            let mut df = Matrix3::zeros();
            df[(k / 3, k % 3)] = 1.0;
            let dp = state.stress_differential(&df);
            assert!(dp.component_mul(&df).sum() >= -1e-12);
        }
    }
}
