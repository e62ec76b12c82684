//! Linear tetrahedra with the invertible corotated model.
//!
//! Per element, with rest edge matrix `Dm = [X1 - X0, X2 - X0, X3 - X0]` and
//! rest volume `V = det(Dm) / 6`: `F = Ds Dm^-1`, energy `V psi(F)`, nodal
//! forces `[f1 f2 f3] = -V P(F) Dm^-T`, `f0 = -(f1 + f2 + f3)`.
//!
//! An element that a body's embedded surface cuts holds material in only a
//! part `phi_e` of it: its energy is `max(phi_e, LEAST_FILL) V psi(F)`, as
//! its mass is, so that the elements around a body's surface add no
//! stiffness of their own: the finite cell method (Parvizian, Düster and
//! Rank 2007) integrates the energy over the material in the same way,
//! keeping a small share of the stiffness outside it.

use crate::SolidError;
use crate::corotated::CorotatedState;
use crate::elements::{ElementSet, Gradient, Local, Stencil};
use crate::material::Elastic;
use nalgebra::{Matrix3, Vector3};

fn vector(p: [f64; 3]) -> Vector3<f64> {
    Vector3::new(p[0], p[1], p[2])
}

/// Tetrahedral elements of one material.
#[derive(Clone, Debug)]
pub(crate) struct Tetrahedra {
    mu: f64,
    lambda: f64,
    pub(crate) elements: Vec<[u32; 4]>,
    rest_inverse: Vec<Matrix3<f64>>,
    pub(crate) rest_volume: Vec<f64>,
    /// The volume each element's energy is weighted by: its rest volume
    /// times the share of it that holds material, at least [`LEAST_FILL`]
    /// ([`Tetrahedra::embed`]), m^3.
    stiff_volume: Vec<f64>,
}

/// The least fraction of its own mass an element spreads to its vertices
/// (see [`Tetrahedra::add_mass`]).
pub(crate) const LEAST_FILL: f64 = 0.1;

/// Each element's share of the material, to spread over its vertices:
/// `scale max(fill_e, LEAST_FILL) size_e`, with `scale` making the total the
/// material's, `sum fill_e size_e` (`fill` empty: every element full).
pub(crate) fn lumped_shares(fill: &[f64], sizes: &[f64]) -> Vec<f64> {
    let fill_of = |e: usize| fill.get(e).copied().unwrap_or(1.0);
    let material: f64 = sizes.iter().enumerate().map(|(e, v)| fill_of(e) * v).sum();
    let spread: f64 = sizes
        .iter()
        .enumerate()
        .map(|(e, v)| fill_of(e).max(LEAST_FILL) * v)
        .sum();
    let scale = if spread > 0.0 { material / spread } else { 0.0 };
    sizes
        .iter()
        .enumerate()
        .map(|(e, v)| scale * fill_of(e).max(LEAST_FILL) * v)
        .collect()
}

impl Tetrahedra {
    /// The elements at rest positions `rest`; refuses elements of (nearly) no
    /// or negative volume.
    pub(crate) fn new(
        rest: &[[f64; 3]],
        elements: Vec<[u32; 4]>,
        material: &Elastic,
    ) -> Result<Self, SolidError> {
        let edges = |s: &[u32; 4]| {
            let x0 = vector(rest[s[0] as usize]);
            Matrix3::from_columns(&[
                vector(rest[s[1] as usize]) - x0,
                vector(rest[s[2] as usize]) - x0,
                vector(rest[s[3] as usize]) - x0,
            ])
        };
        let volumes: Vec<f64> = elements
            .iter()
            .map(|s| edges(s).determinant() / 6.0)
            .collect();
        let typical = volumes.iter().map(|v| v.abs()).sum::<f64>() / volumes.len().max(1) as f64;
        if let Some(e) = volumes.iter().position(|&v| v <= 1e-9 * typical) {
            return Err(SolidError::Degenerate {
                element: e,
                volume: volumes[e],
                typical,
            });
        }
        let rest_inverse = elements
            .iter()
            .map(|s| edges(s).try_inverse().unwrap_or_else(Matrix3::zeros))
            .collect();
        let (mu, lambda) = material.lame();
        Ok(Self {
            mu,
            lambda,
            elements,
            rest_inverse,
            stiff_volume: volumes.clone(),
            rest_volume: volumes,
        })
    }

    /// Weighs each element's energy by `max(fill_e, LEAST_FILL)`, the share
    /// of it that holds material (`fill` empty: every element full). With
    /// its whole stiffness, an element the surface cuts stiffened a
    /// cantilever under its own weight to half of Euler-Bernoulli's sag at
    /// four elements through its thickness. The floor is the one the
    /// masses take, so that no element mostly outside the material is
    /// left far softer than it is light.
    pub(crate) fn embed(&mut self, fill: &[f64]) {
        for (e, (stiff, rest)) in self
            .stiff_volume
            .iter_mut()
            .zip(&self.rest_volume)
            .enumerate()
        {
            *stiff = rest * fill.get(e).copied().unwrap_or(1.0).max(LEAST_FILL);
        }
    }

    /// Adds the lumped masses of the elements at `density`, each a quarter
    /// of its element's to every vertex. With `fill` (per element, the
    /// fraction of it that holds material) the total is the material's,
    /// `density sum fill_e V_e`; each element spreads at least
    /// [`LEAST_FILL`] of its own mass before the total is scaled to that, so
    /// no vertex of a sliver of material is left nearly massless.
    pub(crate) fn add_mass(&self, density: f64, fill: &[f64], mass: &mut [f64]) {
        let shares = lumped_shares(fill, &self.rest_volume);
        for (s, share) in self.elements.iter().zip(shares) {
            for &k in s {
                mass[k as usize] += density * share / 4.0;
            }
        }
    }

    /// The mean rest volume, m^3.
    pub(crate) fn typical_volume(&self) -> f64 {
        self.rest_volume.iter().sum::<f64>() / self.rest_volume.len().max(1) as f64
    }

    fn deformation(&self, e: usize, x: &[[f64; 3]]) -> Matrix3<f64> {
        let s = self.elements[e];
        let x0 = vector(x[s[0] as usize]);
        let ds = Matrix3::from_columns(&[
            vector(x[s[1] as usize]) - x0,
            vector(x[s[2] as usize]) - x0,
            vector(x[s[3] as usize]) - x0,
        ]);
        ds * self.rest_inverse[e]
    }
}

impl ElementSet for Tetrahedra {
    fn count(&self) -> usize {
        self.elements.len()
    }

    /// The signed volume along `x + t d` is a cubic in `t`; its first root in
    /// `[0, 1]`, for an element upright at `x` (Smith and Schaefer 2015, an
    /// inversion-free line search).
    fn inversion_free_fraction(&self, e: usize, x: &[[f64; 3]], direction: &[[f64; 3]]) -> f64 {
        let [a, b, c, d] = self.elements[e].map(|v| v as usize);
        let volume = |t: f64| {
            let at = |v: usize| {
                nalgebra::Vector3::new(
                    x[v][0] + t * direction[v][0],
                    x[v][1] + t * direction[v][1],
                    x[v][2] + t * direction[v][2],
                )
            };
            let o = at(a);
            (at(b) - o).dot(&(at(c) - o).cross(&(at(d) - o)))
        };
        let samples = [
            volume(0.0),
            volume(1.0 / 3.0),
            volume(2.0 / 3.0),
            volume(1.0),
        ];
        if samples[0] <= 0.0 {
            return 1.0;
        }
        crate::self_collision::roots_in_unit_interval(samples)
            .as_slice()
            .iter()
            .copied()
            .find(|&t| t > 0.0)
            .unwrap_or(1.0)
    }

    fn stencil(&self, e: usize) -> Stencil {
        self.elements[e]
    }

    fn energy(&self, e: usize, x: &[[f64; 3]]) -> f64 {
        let f = self.deformation(e, x);
        self.stiff_volume[e] * CorotatedState::new(&f, self.mu, self.lambda).energy()
    }

    fn gradient(&self, e: usize, x: &[[f64; 3]]) -> Gradient {
        let state = CorotatedState::new(&self.deformation(e, x), self.mu, self.lambda);
        self.state_gradient(e, &state)
    }

    fn hessian(&self, e: usize, x: &[[f64; 3]], exact: bool) -> Local {
        let state = CorotatedState::new(&self.deformation(e, x), self.mu, self.lambda);
        self.state_hessian(e, &state, exact)
    }

    fn gradient_and_hessian(&self, e: usize, x: &[[f64; 3]], exact: bool) -> (Gradient, Local) {
        let state = CorotatedState::new(&self.deformation(e, x), self.mu, self.lambda);
        (
            self.state_gradient(e, &state),
            self.state_hessian(e, &state, exact),
        )
    }
}

impl Tetrahedra {
    fn state_gradient(&self, e: usize, state: &CorotatedState) -> Gradient {
        let h = self.stiff_volume[e] * state.stress() * self.rest_inverse[e].transpose();
        let mut g = [[0.0; 3]; 4];
        for a in 0..3 {
            for k in 1..4 {
                g[k][a] = h[(a, k - 1)];
                g[0][a] -= h[(a, k - 1)];
            }
        }
        g
    }

    fn state_hessian(&self, e: usize, state: &CorotatedState, exact: bool) -> Local {
        let stiffness = state.stiffness(exact);
        let dm_inv = self.rest_inverse[e];
        let volume = self.stiff_volume[e];
        let mut k = [[0.0; 12]; 12];
        for node in 0..4 {
            for axis in 0..3 {
                let mut dds = Matrix3::zeros();
                if node == 0 {
                    for c in 0..3 {
                        dds[(axis, c)] = -1.0;
                    }
                } else {
                    dds[(axis, node - 1)] = 1.0;
                }
                let df = dds * dm_inv;
                let dp = state.stress_differential(&stiffness, &df);
                let dh = volume * dp * dm_inv.transpose();
                let column = 3 * node + axis;
                for a in 0..3 {
                    let (d1, d2, d3) = (dh[(a, 0)], dh[(a, 1)], dh[(a, 2)]);
                    k[a][column] = -(d1 + d2 + d3);
                    k[3 + a][column] = d1;
                    k[6 + a][column] = d2;
                    k[9 + a][column] = d3;
                }
            }
        }
        k
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An element holding a share `phi` of material has `max(phi,
    /// LEAST_FILL)` of a full element's energy, forces and stiffness at any
    /// deformation; a full one is unchanged.
    #[test]
    fn a_cut_element_is_as_stiff_as_the_material_it_holds() {
        let rest = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let material = Elastic {
            youngs_modulus: 1e5,
            poisson_ratio: 0.3,
            density: 1000.0,
            mass_damping: 0.0,
            stiffness_damping: 0.0,
        };
        let whole = Tetrahedra::new(&rest, vec![[0, 1, 2, 3]], &material).unwrap();
        let x = [
            [0.1, 0.0, -0.05],
            [1.2, 0.1, 0.0],
            [0.0, 0.7, 0.3],
            [0.2, 0.1, 1.1],
        ];
        for (fill, weight) in [(1.0, 1.0), (0.35, 0.35), (0.02, LEAST_FILL)] {
            let mut cut = whole.clone();
            cut.embed(&[fill]);
            assert!(whole.energy(0, &x) > 0.0);
            assert!((cut.energy(0, &x) - weight * whole.energy(0, &x)).abs() < 1e-9);
            let (g_whole, k_whole) = whole.gradient_and_hessian(0, &x, true);
            let (g_cut, k_cut) = cut.gradient_and_hessian(0, &x, true);
            for (c, w) in g_cut.iter().flatten().zip(g_whole.iter().flatten()) {
                assert!((c - weight * w).abs() < 1e-9 * (1.0 + w.abs()));
            }
            for (c, w) in k_cut.iter().flatten().zip(k_whole.iter().flatten()) {
                assert!((c - weight * w).abs() < 1e-9 * (1.0 + w.abs()));
            }
        }
    }
}
