//! In-plane elasticity of thin sheets: constant-strain triangles with the
//! St. Venant-Kirchhoff membrane energy under plane stress, relaxed for
//! compression by tension field theory.
//!
//! A triangle's rest edges, written in an orthonormal frame of its rest plane,
//! give the 2 x 2 matrix `Dm`; the world edges `Ds = [x1 - x0, x2 - x0]`
//! (3 x 2) give `F = Ds Dm^-1`, the Green strain `E = (F^T F - I) / 2` and the
//! energy `W = t A (mu |E|^2 + lambda / 2 tr(E)^2)`, with the plane-stress
//! `lambda = E nu / (1 - nu^2)` and thickness `t`. The stress is
//! `P = F S`, `S = 2 mu E + lambda tr(E) I`.
//!
//! A sheet thinner than the elements cannot carry compression: it wrinkles
//! at a scale below the mesh. Its energy is Pipkin's (1986) relaxed energy
//! `W_r`, the least energy over the wrinkled states of the same mean
//! deformation. With principal strains `e1 >= e2` and principal stresses
//! `s1 >= s2`:
//! - taut (`s2 >= 0`): `W_r = W`;
//! - wrinkled (`s2 < 0 < e1`): the sheet contracts freely across its one
//!   tension line, `W_r = t A Y e1^2 / 2` with the plane-stress modulus
//!   `Y = 4 mu (mu + lambda) / (2 mu + lambda)` and `S_r = Y e1 u u^T`
//!   (`u` the direction of `e1`);
//! - slack (`e1 <= 0`): `W_r = 0`.
//!
//! `W_r` is convex in `F` wherever it is not zero, so its exact Hessian is
//! positive semidefinite and Newton's method converges quadratically through
//! a drape, where the compressed St. Venant-Kirchhoff Hessian is indefinite
//! and its projection converges linearly. A sheet keeps the fraction
//! `compression` of the difference `W - W_r`: 1 is the plate's membrane, a
//! small fraction keeps a slack triangle from collapsing at no cost.
//!
//! The St. Venant-Kirchhoff Hessian `dP = dF S + F dS` splits into `F dS`,
//! always positive semidefinite (`dF : F dS = dE : dS`), and `dF S`,
//! indefinite when the sheet is compressed; its projection replaces `S` there
//! by its positive part. The wrinkled energy's Hessian follows from the
//! derivatives of the largest eigenvalue `c1` of `C = F^T F`:
//! `d2 c1 = u^T d2C u + 2 (u^T dC v)^2 / (c1 - c2)` (`v` the other direction).

use crate::SolidError;
use crate::elements::{ElementSet, Gradient, Local, NONE, Stencil};
use crate::tetrahedra::lumped_shares;
use nalgebra::{Matrix2, Matrix3x2, Vector2, Vector3};

fn vector(p: [f64; 3]) -> Vector3<f64> {
    Vector3::new(p[0], p[1], p[2])
}

/// Triangles of one sheet.
#[derive(Clone, Debug)]
pub(crate) struct Membrane {
    /// `mu t`, N/m.
    mu: f64,
    /// `lambda t` (plane stress), N/m.
    lambda: f64,
    /// The plane-stress modulus `Y t`, N/m.
    modulus: f64,
    /// The fraction of the compressive energy `W - W_r` kept.
    compression: f64,
    pub(crate) triangles: Vec<[u32; 3]>,
    rest_inverse: Vec<Matrix2<f64>>,
    pub(crate) rest_area: Vec<f64>,
    /// Each triangle's rest area times the fraction of the cloth's thickness
    /// its material keeps (see [`Membrane::thin`]): what its energy is
    /// integrated over.
    stiff_area: Vec<f64>,
}

/// The rest edge matrix of triangle `t` in a frame of its own plane, and its area.
pub(crate) fn rest_frame(rest: &[[f64; 3]], t: &[u32; 3]) -> (Matrix2<f64>, f64) {
    let x0 = vector(rest[t[0] as usize]);
    let e1 = vector(rest[t[1] as usize]) - x0;
    let e2 = vector(rest[t[2] as usize]) - x0;
    let normal = e1.cross(&e2);
    let area = 0.5 * normal.norm();
    let length = e1.norm();
    if !(area > 0.0 && length > 0.0) {
        return (Matrix2::zeros(), 0.0);
    }
    let t1 = e1 / length;
    let t2 = normal.cross(&t1).normalize();
    (Matrix2::new(length, e2.dot(&t1), 0.0, e2.dot(&t2)), area)
}

impl Membrane {
    /// The triangles at rest positions `rest`, of thickness `thickness` and
    /// Lamé parameters `mu`, `lambda` (plane stress), keeping the fraction
    /// `compression` of the energy of compression; refuses triangles of
    /// (nearly) no area.
    pub(crate) fn new(
        rest: &[[f64; 3]],
        triangles: Vec<[u32; 3]>,
        (mu, lambda): (f64, f64),
        thickness: f64,
        compression: f64,
    ) -> Result<Self, SolidError> {
        let frames: Vec<(Matrix2<f64>, f64)> =
            triangles.iter().map(|t| rest_frame(rest, t)).collect();
        let typical = frames.iter().map(|f| f.1).sum::<f64>() / frames.len().max(1) as f64;
        if let Some(e) = frames.iter().position(|f| f.1 <= 1e-9 * typical) {
            return Err(SolidError::Degenerate {
                element: e,
                volume: frames[e].1,
                typical,
            });
        }
        Ok(Self {
            mu: mu * thickness,
            lambda: lambda * thickness,
            modulus: 4.0 * mu * (mu + lambda) / (2.0 * mu + lambda) * thickness,
            compression,
            triangles,
            rest_inverse: frames
                .iter()
                .map(|f| f.0.try_inverse().unwrap_or_else(Matrix2::zeros))
                .collect(),
            rest_area: frames.iter().map(|f| f.1).collect(),
            stiff_area: frames.iter().map(|f| f.1).collect(),
        })
    }

    /// Thins each triangle to `thickness[e]` of the cloth's thickness (empty:
    /// all whole): a burning sheet's char stretches as easily as it weighs
    /// little, `mu h s`, `lambda h s`, so its stiffness keeps the proportion
    /// to its mass the whole cloth has, and with it how well the implicit
    /// step's Newton matrix is conditioned.
    pub(crate) fn thin(&mut self, thickness: &[f64]) {
        for (e, (stiff, rest)) in self.stiff_area.iter_mut().zip(&self.rest_area).enumerate() {
            *stiff = rest * thickness.get(e).copied().unwrap_or(1.0);
        }
    }

    /// Adds the lumped masses of a sheet of areal density `areal` (kg/m^2),
    /// a third of each triangle's to its corners; `fill` is the fraction of
    /// each triangle that holds material (empty: all of every triangle) and
    /// `density` how dense its material is relative to `areal` (empty: 1).
    /// The total is the material's, `areal sum s_e fill_e A_e`; as for a volume
    /// ([`crate::tetrahedra::Tetrahedra::add_mass`]), each triangle spreads
    /// at least [`crate::tetrahedra::LEAST_FILL`] of its own mass before the total is scaled to
    /// that, so no corner of a sliver a burning front leaves is nearly
    /// massless beside its full stiffness (which made the Newton matrix lose
    /// its positive pivots).
    pub(crate) fn add_mass(&self, areal: f64, fill: &[f64], density: &[f64], mass: &mut [f64]) {
        // A thinned triangle weighs less, and spreads its least share of what
        // it weighs: the floor is for slivers, not for char.
        let weights: Vec<f64> = (0..self.rest_area.len())
            .map(|e| self.rest_area[e] * density.get(e).copied().unwrap_or(1.0))
            .collect();
        let shares = lumped_shares(fill, &weights);
        for (t, share) in self.triangles.iter().zip(shares) {
            for &k in t {
                mass[k as usize] += areal * share / 3.0;
            }
        }
    }

    fn deformation(&self, e: usize, x: &[[f64; 3]]) -> Matrix3x2<f64> {
        let t = self.triangles[e];
        let x0 = vector(x[t[0] as usize]);
        let ds = Matrix3x2::from_columns(&[
            vector(x[t[1] as usize]) - x0,
            vector(x[t[2] as usize]) - x0,
        ]);
        ds * self.rest_inverse[e]
    }

    /// Green strain and second Piola-Kirchhoff stress of deformation `f`.
    fn strain_stress(&self, f: &Matrix3x2<f64>) -> (Matrix2<f64>, Matrix2<f64>) {
        let strain = 0.5 * (f.transpose() * f - Matrix2::identity());
        let stress = 2.0 * self.mu * strain + self.lambda * strain.trace() * Matrix2::identity();
        (strain, stress)
    }

    /// The St. Venant-Kirchhoff energy density of `strain`, per rest area.
    fn full_energy(&self, strain: &Matrix2<f64>) -> f64 {
        self.mu * strain.norm_squared() + 0.5 * self.lambda * strain.trace().powi(2)
    }

    /// Where deformation `f` lies in the tension field relaxation.
    fn relaxation(&self, f: &Matrix3x2<f64>) -> Relaxation {
        let (strain, stress) = self.strain_stress(f);
        let ([c1, c2], [u, v]) = symmetric_eigen(&(f.transpose() * f));
        let (e1, e2) = (0.5 * (c1 - 1.0), 0.5 * (c2 - 1.0));
        let s2 = 2.0 * self.mu * e2 + self.lambda * (e1 + e2);
        let regime = if s2 >= 0.0 {
            Regime::Taut
        } else if e1 > 0.0 {
            Regime::Wrinkled {
                e1,
                gap: c1 - c2,
                u,
                v,
            }
        } else {
            Regime::Slack
        };
        Relaxation {
            strain,
            stress,
            regime,
        }
    }
}

/// The eigenvalues of a symmetric 2 x 2 matrix, largest first, and their
/// unit eigenvectors, in closed form.
fn symmetric_eigen(m: &Matrix2<f64>) -> ([f64; 2], [Vector2<f64>; 2]) {
    let (a, b, d) = (m[(0, 0)], 0.5 * (m[(0, 1)] + m[(1, 0)]), m[(1, 1)]);
    let mean = 0.5 * (a + d);
    let radius = (0.5 * (a - d)).hypot(b);
    // The eigenvector of the larger eigenvalue from the better conditioned
    // of the two rows of `m - l1 I`.
    let u = if radius == 0.0 {
        Vector2::x()
    } else if a >= d {
        Vector2::new(mean + radius - d, b).normalize()
    } else {
        Vector2::new(b, mean + radius - a).normalize()
    };
    ([mean + radius, mean - radius], [u, Vector2::new(-u.y, u.x)])
}

/// Principal strains and directions of a deformation, as the tension field
/// relaxation classifies it.
enum Regime {
    Taut,
    Wrinkled {
        e1: f64,
        /// `c1 - c2`, the gap of the eigenvalues of `C`.
        gap: f64,
        u: Vector2<f64>,
        v: Vector2<f64>,
    },
    Slack,
}

struct Relaxation {
    strain: Matrix2<f64>,
    stress: Matrix2<f64>,
    regime: Regime,
}

impl Relaxation {
    /// The relaxed energy density `W_r` (`modulus` `Y t`) given the full one.
    fn energy(&self, full: f64, modulus: f64) -> f64 {
        match self.regime {
            Regime::Taut => full,
            Regime::Wrinkled { e1, .. } => 0.5 * modulus * e1 * e1,
            Regime::Slack => 0.0,
        }
    }

    /// The relaxed stress `S_r`.
    fn stress(&self, modulus: f64) -> Matrix2<f64> {
        match self.regime {
            Regime::Taut => self.stress,
            Regime::Wrinkled { e1, u, .. } => modulus * e1 * u * u.transpose(),
            Regime::Slack => Matrix2::zeros(),
        }
    }
}

impl ElementSet for Membrane {
    fn count(&self) -> usize {
        self.triangles.len()
    }

    fn stencil(&self, e: usize) -> Stencil {
        let t = self.triangles[e];
        [t[0], t[1], t[2], NONE]
    }

    fn energy(&self, e: usize, x: &[[f64; 3]]) -> f64 {
        let relaxation = self.relaxation(&self.deformation(e, x));
        let full = self.full_energy(&relaxation.strain);
        let relaxed = relaxation.energy(full, self.modulus);
        self.stiff_area[e] * (relaxed + self.compression * (full - relaxed))
    }

    fn gradient(&self, e: usize, x: &[[f64; 3]]) -> Gradient {
        let f = self.deformation(e, x);
        self.gradient_at(e, &f, &self.relaxation(&f))
    }

    fn hessian(&self, e: usize, x: &[[f64; 3]], exact: bool) -> Local {
        let f = self.deformation(e, x);
        self.hessian_at(e, &f, &self.relaxation(&f), exact)
    }

    fn gradient_and_hessian(&self, e: usize, x: &[[f64; 3]], exact: bool) -> (Gradient, Local) {
        let f = self.deformation(e, x);
        let relaxation = self.relaxation(&f);
        (
            self.gradient_at(e, &f, &relaxation),
            self.hessian_at(e, &f, &relaxation, exact),
        )
    }
}

impl Membrane {
    /// The gradient of element `e` at deformation `f`.
    fn gradient_at(&self, e: usize, f: &Matrix3x2<f64>, relaxation: &Relaxation) -> Gradient {
        let relaxed = relaxation.stress(self.modulus);
        let stress = relaxed + self.compression * (relaxation.stress - relaxed);
        let h = self.stiff_area[e] * f * stress * self.rest_inverse[e].transpose();
        let mut g = [[0.0; 3]; 4];
        for a in 0..3 {
            for k in 1..3 {
                g[k][a] = h[(a, k - 1)];
                g[0][a] -= h[(a, k - 1)];
            }
        }
        g
    }

    /// The Hessian of element `e` at deformation `f`, in closed form.
    ///
    /// Moving vertex `i` along axis `a` changes `F` by `dF = e_a g_i^T`,
    /// with `g_i` the gradient of vertex `i`'s shape function, so with
    /// `f_a` the row `a` of `F` the Green strain changes by
    /// `dE = (g_i f_a^T + f_a g_i^T) / 2`. The St. Venant-Kirchhoff block
    /// coupling `(j, b)` to `(i, a)` is then
    ///
    /// `A (δ_ab g_j^T S g_i + μ ((f_b·g_i)(f_a·g_j) + (f_a·f_b)(g_i·g_j)) + λ (f_a·g_i)(f_b·g_j))`,
    ///
    /// `S` the stress (its positive part unless `exact`) and `A` the rest
    /// area. A wrinkled element adds the relaxed energy `Y (c1 - 1)^2 / 8`'s
    /// Hessian through the first principal stretch `c1 = u^T C u`, whose
    /// derivatives are `dc1 = 2 (u·g_i)(u·f_a)` and, through the turning
    /// of `u`, `2 (u^T dC v)^2 / (c1 - c2)`.
    fn hessian_at(
        &self,
        e: usize,
        f: &Matrix3x2<f64>,
        relaxation: &Relaxation,
        exact: bool,
    ) -> Local {
        let stress = relaxation.stress;
        let geometric = if exact {
            stress
        } else {
            let ([s1, s2], [u, v]) = symmetric_eigen(&stress);
            s1.max(0.0) * u * u.transpose() + s2.max(0.0) * v * v.transpose()
        };
        // The weights of the full and the relaxed energy's Hessians.
        let (full_weight, relaxed_weight) = match relaxation.regime {
            Regime::Taut => (1.0, 0.0),
            _ => (self.compression, 1.0 - self.compression),
        };
        let dm_inv = self.rest_inverse[e];
        let (r0, r1) = (dm_inv.row(0).transpose(), dm_inv.row(1).transpose());
        let g = [-(r0 + r1), r0, r1];
        let rows: [Vector2<f64>; 3] = std::array::from_fn(|a| f.row(a).transpose());
        let fg: [[f64; 3]; 3] =
            std::array::from_fn(|a| std::array::from_fn(|i| rows[a].dot(&g[i])));
        let ff: [[f64; 3]; 3] =
            std::array::from_fn(|a| std::array::from_fn(|b| rows[a].dot(&rows[b])));
        let gg: [[f64; 3]; 3] = std::array::from_fn(|j| std::array::from_fn(|i| g[j].dot(&g[i])));
        let gsg: [[f64; 3]; 3] =
            std::array::from_fn(|j| std::array::from_fn(|i| g[j].dot(&(geometric * g[i]))));
        let full = self.stiff_area[e] * full_weight;
        let (mu, lambda) = (self.mu * full, self.lambda * full);
        let mut k = [[0.0; 12]; 12];
        for j in 0..3 {
            for b in 0..3 {
                for i in 0..3 {
                    for a in 0..3 {
                        let mut value = mu * (fg[b][i] * fg[a][j] + ff[a][b] * gg[j][i])
                            + lambda * fg[a][i] * fg[b][j];
                        if a == b {
                            value += full * gsg[j][i];
                        }
                        k[3 * j + b][3 * i + a] = value;
                    }
                }
            }
        }
        if let Regime::Wrinkled { e1, gap, u, v } = relaxation.regime {
            // W_r = Y (c1 - 1)^2 / 8: phi' = Y e1 / 2, phi'' = Y / 4.
            let relaxed = self.stiff_area[e] * relaxed_weight;
            let (slope, curvature) = (0.5 * self.modulus * e1, 0.25 * self.modulus);
            let (ug, vg) = (g.map(|gi| u.dot(&gi)), g.map(|gi| v.dot(&gi)));
            let (uf, vf) = (rows.map(|fa| u.dot(&fa)), rows.map(|fa| v.dot(&fa)));
            let along: [f64; 9] = std::array::from_fn(|c| 2.0 * ug[c / 3] * uf[c % 3]);
            let across: [f64; 9] =
                std::array::from_fn(|c| ug[c / 3] * vf[c % 3] + uf[c % 3] * vg[c / 3]);
            for r in 0..9 {
                for c in 0..9 {
                    let mut d2 =
                        curvature * along[r] * along[c] + slope * 2.0 * across[r] * across[c] / gap;
                    if r % 3 == c % 3 {
                        d2 += slope * 2.0 * ug[r / 3] * ug[c / 3];
                    }
                    k[r][c] += relaxed * d2;
                }
            }
        }
        k
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sheet's lumped mass is its material's, `areal sum fill_e A_e`,
    /// whatever the fill; a corner held only by a sliver of material still
    /// gets at least a tenth of a full triangle's share, scaled.
    #[test]
    fn a_sliver_corner_keeps_mass_and_the_total_is_the_materials() {
        // Two unit right triangles sharing an edge; the second holds 1e-6 of
        // its area in material.
        let rest = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
        ];
        let membrane =
            Membrane::new(&rest, vec![[0, 1, 2], [1, 3, 2]], (1.0, 1.0), 1e-3, 0.0).unwrap();
        let (areal, fill) = (2.0, [1.0, 1e-6]);
        let mut mass = [0.0; 4];
        membrane.add_mass(areal, &fill, &[], &mut mass);
        let total: f64 = mass.iter().sum();
        let material = areal * 0.5 * (1.0 + 1e-6);
        assert!(
            (total - material).abs() < 1e-12 * material,
            "{total} vs {material}"
        );
        // The corner only the sliver holds: a tenth of a full corner's third,
        // scaled by material / spread = (1 + 1e-6) / 1.1.
        let expected = areal * 0.5 / 3.0 * crate::tetrahedra::LEAST_FILL * (1.0 + 1e-6)
            / (1.0 + crate::tetrahedra::LEAST_FILL);
        assert!(
            (mass[3] - expected).abs() < 1e-12,
            "{} vs {expected}",
            mass[3]
        );
    }

    /// A triangle thinned to a fifth of the cloth weighs a fifth as much
    /// and takes a fifth of the stretching energy, force and Hessian at any
    /// deformation: char keeps the whole cloth's ratio of stiffness to mass.
    #[test]
    fn a_thinned_triangle_is_as_much_less_stiff_as_it_is_lighter() {
        let rest = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let whole = Membrane::new(&rest, vec![[0, 1, 2]], (2.0, 1.0), 1e-3, 0.1).unwrap();
        let mut thin = whole.clone();
        thin.thin(&[0.2]);
        let (mut m_whole, mut m_thin) = ([0.0; 3], [0.0; 3]);
        whole.add_mass(1.0, &[], &[], &mut m_whole);
        thin.add_mass(1.0, &[], &[0.2], &mut m_thin);
        // Stretched along x, compressed along y: taut and wrinkled parts.
        let x = [[0.0, 0.0, 0.0], [1.3, 0.1, 0.0], [0.05, 0.8, 0.2]];
        assert!(whole.energy(0, &x) > 0.0);
        assert!((thin.energy(0, &x) - 0.2 * whole.energy(0, &x)).abs() < 1e-15);
        let (g_whole, k_whole) = whole.gradient_and_hessian(0, &x, true);
        let (g_thin, k_thin) = thin.gradient_and_hessian(0, &x, true);
        for v in 0..3 {
            assert!((m_thin[v] - 0.2 * m_whole[v]).abs() < 1e-15);
            for a in 0..3 {
                assert!((g_thin[v][a] - 0.2 * g_whole[v][a]).abs() < 1e-15);
            }
        }
        for (r_thin, r_whole) in k_thin.iter().zip(&k_whole) {
            for (t, w) in r_thin.iter().zip(r_whole) {
                assert!((t - 0.2 * w).abs() < 1e-12 * (1.0 + w.abs()));
            }
        }
    }

    /// The closed-form eigenpairs satisfy `m u = l u` for diagonal,
    /// repeated, and rotated matrices, largest first, orthonormal.
    #[test]
    fn symmetric_eigenpairs_in_closed_form() {
        let cases = [
            Matrix2::new(2.0, 0.0, 0.0, 1.0),
            Matrix2::new(1.0, 0.0, 0.0, 2.0),
            Matrix2::new(3.0, 0.0, 0.0, 3.0),
            Matrix2::new(0.3, -1.2, -1.2, 0.7),
            Matrix2::new(1.0, 1e-12, 1e-12, 1.0),
            Matrix2::new(-4.0, 2.0, 2.0, -1.0),
        ];
        for m in cases {
            let (l, [u, v]) = symmetric_eigen(&m);
            assert!(l[0] >= l[1]);
            assert!((m * u - l[0] * u).norm() < 1e-12 * (1.0 + m.norm()), "{m}");
            assert!((m * v - l[1] * v).norm() < 1e-12 * (1.0 + m.norm()), "{m}");
            assert!((u.norm() - 1.0).abs() < 1e-14 && u.dot(&v).abs() < 1e-14);
        }
    }
}
