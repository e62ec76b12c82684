//! In-plane elasticity of thin sheets: constant-strain triangles with the
//! St. Venant-Kirchhoff membrane energy under plane stress.
//!
//! A triangle's rest edges, written in an orthonormal frame of its rest plane,
//! give the 2 x 2 matrix `Dm`; the world edges `Ds = [x1 - x0, x2 - x0]`
//! (3 x 2) give `F = Ds Dm^-1`, the Green strain `E = (F^T F - I) / 2` and the
//! energy `t A (mu |E|^2 + lambda / 2 tr(E)^2)`, with the plane-stress
//! `lambda = E nu / (1 - nu^2)` and thickness `t`. The stress is
//! `P = F S`, `S = 2 mu E + lambda tr(E) I`.
//!
//! Its Hessian `dP = dF S + F dS` splits into `F dS`, always positive
//! semidefinite (`dF : F dS = dE : dS`), and `dF S`, indefinite when the sheet
//! is compressed; replacing `S` there by its positive part gives the
//! semidefinite Hessian cloth needs, since cloth buckles rather than compresses.

use crate::SolidError;
use crate::elements::{ElementSet, Gradient, Local, NONE, Stencil};
use nalgebra::{Matrix2, Matrix3x2, SymmetricEigen, Vector3};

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
    pub(crate) triangles: Vec<[u32; 3]>,
    rest_inverse: Vec<Matrix2<f64>>,
    pub(crate) rest_area: Vec<f64>,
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
    /// Lamé parameters `mu`, `lambda` (plane stress); refuses triangles of
    /// (nearly) no area.
    pub(crate) fn new(
        rest: &[[f64; 3]],
        triangles: Vec<[u32; 3]>,
        mu: f64,
        lambda: f64,
        thickness: f64,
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
            triangles,
            rest_inverse: frames
                .iter()
                .map(|f| f.0.try_inverse().unwrap_or_else(Matrix2::zeros))
                .collect(),
            rest_area: frames.iter().map(|f| f.1).collect(),
        })
    }

    /// Adds the lumped masses of a sheet of areal density `areal` (kg/m^2),
    /// a third of each triangle's to its corners.
    pub(crate) fn add_mass(&self, areal: f64, mass: &mut [f64]) {
        for (t, a) in self.triangles.iter().zip(&self.rest_area) {
            for &k in t {
                mass[k as usize] += areal * a / 3.0;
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
        let (strain, _) = self.strain_stress(&self.deformation(e, x));
        self.rest_area[e]
            * (self.mu * strain.norm_squared() + 0.5 * self.lambda * strain.trace().powi(2))
    }

    fn gradient(&self, e: usize, x: &[[f64; 3]]) -> Gradient {
        let f = self.deformation(e, x);
        let (_, stress) = self.strain_stress(&f);
        let h = self.rest_area[e] * f * stress * self.rest_inverse[e].transpose();
        let mut g = [[0.0; 3]; 4];
        for a in 0..3 {
            for k in 1..3 {
                g[k][a] = h[(a, k - 1)];
                g[0][a] -= h[(a, k - 1)];
            }
        }
        g
    }

    fn hessian(&self, e: usize, x: &[[f64; 3]], exact: bool) -> Local {
        let f = self.deformation(e, x);
        let (_, stress) = self.strain_stress(&f);
        let geometric = if exact {
            stress
        } else {
            let eigen = SymmetricEigen::new(stress);
            let clamped = eigen.eigenvalues.map(|v| v.max(0.0));
            eigen.eigenvectors * Matrix2::from_diagonal(&clamped) * eigen.eigenvectors.transpose()
        };
        let dm_inv = self.rest_inverse[e];
        let area = self.rest_area[e];
        let mut k = [[0.0; 12]; 12];
        for node in 0..3 {
            for axis in 0..3 {
                let mut dds = Matrix3x2::zeros();
                if node == 0 {
                    dds[(axis, 0)] = -1.0;
                    dds[(axis, 1)] = -1.0;
                } else {
                    dds[(axis, node - 1)] = 1.0;
                }
                let df = dds * dm_inv;
                let dstrain = 0.5 * (df.transpose() * f + f.transpose() * df);
                let dstress =
                    2.0 * self.mu * dstrain + self.lambda * dstrain.trace() * Matrix2::identity();
                let dp = df * geometric + f * dstress;
                let dh = area * dp * dm_inv.transpose();
                let column = 3 * node + axis;
                for a in 0..3 {
                    let (d1, d2) = (dh[(a, 0)], dh[(a, 1)]);
                    k[a][column] = -(d1 + d2);
                    k[3 + a][column] = d1;
                    k[6 + a][column] = d2;
                }
            }
        }
        k
    }
}
