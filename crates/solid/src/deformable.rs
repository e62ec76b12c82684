//! Deformable volumes: linear tetrahedral finite elements with the corotated
//! model, lumped mass, Rayleigh damping and backward Euler (Baraff and Witkin
//! 1998), solved by Newton's method with faer's sparse Cholesky factorisation
//! (its symbolic analysis kept while the mesh and the pins stay the same).
//!
//! Per element, with rest edge matrix `Dm = [X1 - X0, X2 - X0, X3 - X0]` and
//! rest volume `V = det(Dm) / 6`: `F = Ds Dm^-1`, nodal forces
//! `[f1 f2 f3] = -V P(F) Dm^-T`, `f0 = -(f1 + f2 + f3)`.
//!
//! A backward Euler step finds `x` minimising
//! `|x - x_n - h v_n|^2_M / (2 h^2) + Psi(x) - f_ext . x` with the damping force
//! `-(alpha M + beta K)(x - x_n) / h`; then `v = (x - x_n) / h`.

use crate::SolidError;
use crate::corotated::CorotatedState;
use crate::material::Elastic;
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};
use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

/// The sparsity pattern of the last system and its symbolic factorisation.
type CachedFactor = (Vec<(u32, u32)>, SymbolicLlt<usize>);

/// A backward Euler step being solved: its length, the start positions and
/// `x_n + h v_n`.
#[derive(Clone, Copy)]
struct Increment<'a> {
    h: f64,
    start: &'a [[f64; 3]],
    inertia: &'a [[f64; 3]],
}

/// What one implicit solve did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolveReport {
    /// Newton iterations taken.
    pub iterations: usize,
    /// The final residual force, largest over the vertices, N.
    pub residual: f64,
}

/// A plane the body rests on: `normal . x >= offset` outside it. Contact is a
/// stiff penalty in the implicit solve (`k / 2 d^2` for a vertex at depth `d`,
/// `k = 100 E h` for the typical element size `h`); friction is not modelled yet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Floor {
    /// Unit normal, out of the floor.
    pub normal: [f64; 3],
    /// `normal . x` on the plane, m.
    pub offset: f64,
}

/// A tetrahedral elastic body.
#[derive(Debug)]
pub struct Deformable {
    material: Elastic,
    mu: f64,
    lambda: f64,
    elements: Vec<[u32; 4]>,
    rest_inverse: Vec<Matrix3<f64>>,
    rest_volume: Vec<f64>,
    mass: Vec<f64>,
    /// World positions, m.
    pub positions: Vec<[f64; 3]>,
    /// Velocities, m/s.
    pub velocities: Vec<[f64; 3]>,
    pinned: Vec<bool>,
    floor: Option<Floor>,
    factor: Option<CachedFactor>,
}

fn vector(p: [f64; 3]) -> Vector3<f64> {
    Vector3::new(p[0], p[1], p[2])
}

type ElementData = (Vec<Matrix3<f64>>, Vec<f64>, Vec<f64>);

/// Inverse rest edge matrices, rest volumes and lumped vertex masses
/// (`density V / 4` to each corner).
fn element_data(
    rest: &[[f64; 3]],
    elements: &[[u32; 4]],
    density: f64,
) -> Result<ElementData, SolidError> {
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
    let inverses = elements
        .iter()
        .map(|s| edges(s).try_inverse().unwrap_or_else(Matrix3::zeros))
        .collect();
    let mut mass = vec![0.0; rest.len()];
    for (s, v) in elements.iter().zip(&volumes) {
        for &k in s {
            mass[k as usize] += density * v / 4.0;
        }
    }
    Ok((inverses, volumes, mass))
}

impl Deformable {
    /// The body with rest positions `rest` and tetrahedra `elements`
    /// (positively oriented), at rest.
    pub fn new(
        rest: Vec<[f64; 3]>,
        elements: Vec<[u32; 4]>,
        material: Elastic,
    ) -> Result<Self, SolidError> {
        material.validate()?;
        let n = rest.len();
        for (e, s) in elements.iter().enumerate() {
            if let Some(&v) = s.iter().find(|&&v| v as usize >= n) {
                return Err(SolidError::Index {
                    element: e,
                    vertex: v as usize,
                    count: n,
                });
            }
        }
        if let Some(v) = rest.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
            return Err(SolidError::Parameter {
                parameter: "rest position",
                value: v as f64,
                requirement: "every rest coordinate must be finite (value: the vertex)",
            });
        }
        let (rest_inverse, rest_volume, mass) = element_data(&rest, &elements, material.density)?;
        let (mu, lambda) = material.lame();
        Ok(Self {
            material,
            mu,
            lambda,
            elements,
            rest_inverse,
            rest_volume,
            mass,
            velocities: vec![[0.0; 3]; n],
            positions: rest,
            pinned: vec![false; n],
            floor: None,
            factor: None,
        })
    }

    /// Replaces the elements (after the mesh changed), with rest positions
    /// `rest` for every vertex id; vertices no element uses carry no mass and
    /// stay out of the solve.
    pub(crate) fn set_elements(
        &mut self,
        rest: &[[f64; 3]],
        elements: Vec<[u32; 4]>,
    ) -> Result<(), SolidError> {
        let (rest_inverse, rest_volume, mass) =
            element_data(rest, &elements, self.material.density)?;
        self.elements = elements;
        self.rest_inverse = rest_inverse;
        self.rest_volume = rest_volume;
        self.mass = mass;
        self.factor = None;
        Ok(())
    }

    /// Sets (or removes) the floor the body meets.
    pub fn set_floor(&mut self, floor: Option<Floor>) {
        self.floor = floor;
    }

    /// Depth of vertex position `x` below the floor (zero above it), with the
    /// floor's normal and penalty stiffness.
    fn floor_depth(&self, x: [f64; 3]) -> Option<(f64, [f64; 3], f64)> {
        let floor = self.floor?;
        let n = floor.normal;
        let depth = floor.offset - (n[0] * x[0] + n[1] * x[1] + n[2] * x[2]);
        let typical = self.rest_volume.iter().sum::<f64>() / self.rest_volume.len().max(1) as f64;
        let k = 100.0 * self.material.youngs_modulus * typical.cbrt();
        (depth > 0.0).then_some((depth, n, k))
    }

    /// Releases vertex `v` from its pin.
    pub(crate) fn unpin(&mut self, v: usize) {
        self.pinned[v] = false;
    }

    /// Grows the per-vertex arrays to `count` vertices.
    pub(crate) fn resize(&mut self, count: usize) {
        self.positions.resize(count, [0.0; 3]);
        self.velocities.resize(count, [0.0; 3]);
        self.pinned.resize(count, false);
    }

    /// The tetrahedra.
    pub fn elements(&self) -> &[[u32; 4]] {
        &self.elements
    }

    /// Lumped vertex masses, kg.
    pub fn masses(&self) -> &[f64] {
        &self.mass
    }

    /// Holds `vertices` where they are (their velocity is kept at zero).
    pub fn pin(&mut self, vertices: &[usize]) -> Result<(), SolidError> {
        let count = self.positions.len();
        if let Some(&vertex) = vertices.iter().find(|&&v| v >= count) {
            return Err(SolidError::Pin { vertex, count });
        }
        for &v in vertices {
            self.pinned[v] = true;
            self.velocities[v] = [0.0; 3];
        }
        self.factor = None;
        Ok(())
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

    /// The elastic energy at positions `x`, J.
    pub fn elastic_energy(&self, x: &[[f64; 3]]) -> f64 {
        (0..self.elements.len())
            .into_par_iter()
            .map(|e| {
                let f = self.deformation(e, x);
                self.rest_volume[e] * CorotatedState::new(&f, self.mu, self.lambda).energy()
            })
            .sum()
    }

    /// Elastic forces at positions `x`, N per vertex.
    pub fn elastic_forces(&self, x: &[[f64; 3]]) -> Vec<[f64; 3]> {
        let per_element: Vec<[Vector3<f64>; 4]> = (0..self.elements.len())
            .into_par_iter()
            .map(|e| {
                let f = self.deformation(e, x);
                let p = CorotatedState::new(&f, self.mu, self.lambda).stress();
                let h = -self.rest_volume[e] * p * self.rest_inverse[e].transpose();
                let (f1, f2, f3): (Vector3<f64>, Vector3<f64>, Vector3<f64>) =
                    (h.column(0).into(), h.column(1).into(), h.column(2).into());
                [-(f1 + f2 + f3), f1, f2, f3]
            })
            .collect();
        let mut out = vec![[0.0; 3]; x.len()];
        for (s, forces) in self.elements.iter().zip(per_element) {
            for k in 0..4 {
                for a in 0..3 {
                    out[s[k] as usize][a] += forces[k][a];
                }
            }
        }
        out
    }

    /// The 12 x 12 stiffness `K = -df/dx` of element `e` at `x` (projected to be
    /// positive semidefinite), row and column `3 k + a` for vertex `k`, axis `a`.
    fn element_stiffness(&self, e: usize, x: &[[f64; 3]], exact: bool) -> [[f64; 12]; 12] {
        let f = self.deformation(e, x);
        let state = CorotatedState::new(&f, self.mu, self.lambda);
        let dm_inv = self.rest_inverse[e];
        let volume = self.rest_volume[e];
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
                let dp = if exact {
                    state.exact_stress_differential(&df)
                } else {
                    state.stress_differential(&df)
                };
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

    /// Advances one backward Euler step of `dt` seconds under `gravity`.
    pub fn step(&mut self, dt: f64, gravity: [f64; 3]) -> Result<SolveReport, SolidError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SolidError::Parameter {
                parameter: "dt",
                value: dt,
                requirement: "the time step must be a positive number of seconds",
            });
        }
        let start = self.positions.clone();
        let inertia: Vec<[f64; 3]> = (0..start.len())
            .map(|i| std::array::from_fn(|a| start[i][a] + dt * self.velocities[i][a]))
            .collect();
        let report = self.newton(
            Some(Increment {
                h: dt,
                start: &start,
                inertia: &inertia,
            }),
            gravity,
        )?;
        for i in 0..start.len() {
            for a in 0..3 {
                self.velocities[i][a] = if self.pinned[i] {
                    0.0
                } else {
                    (self.positions[i][a] - start[i][a]) / dt
                };
            }
        }
        Ok(report)
    }

    /// Finds the static equilibrium under `gravity` (pinned vertices hold the
    /// body).
    pub fn solve_static(&mut self, gravity: [f64; 3]) -> Result<SolveReport, SolidError> {
        self.newton(None, gravity)
    }

    /// Newton's method on the (incremental) potential; `dynamic` holds the step,
    /// the start positions and `x_n + h v_n`.
    fn newton(
        &mut self,
        dynamic: Option<Increment<'_>>,
        gravity: [f64; 3],
    ) -> Result<SolveReport, SolidError> {
        let n = self.positions.len();
        let mut compact = vec![u32::MAX; n];
        let mut free = 0u32;
        for i in 0..n {
            if !self.pinned[i] && self.mass[i] > 0.0 {
                compact[i] = free;
                free += 1;
            }
        }
        let size = 3 * free as usize;
        // Forces are judged against the largest load on a vertex (its weight,
        // or the elastic force of a unit strain on a typical element).
        let load = self.mass.iter().fold(0.0f64, |m, &v| m.max(v))
            * gravity.iter().map(|g| g * g).sum::<f64>().sqrt();
        let typical_volume =
            self.rest_volume.iter().sum::<f64>() / self.rest_volume.len().max(1) as f64;
        let scale = load.max(1e-6 * self.material.youngs_modulus * typical_volume.powf(2.0 / 3.0));
        let tolerance = 1e-8 * scale;
        let (alpha, beta) = (self.material.mass_damping, self.material.stiffness_damping);
        let mut report = SolveReport {
            iterations: 0,
            residual: f64::INFINITY,
        };
        // The exact Hessian converges quadratically; where it is not positive
        // definite (far from rest) the projected one takes over.
        let mut exact = true;
        for iteration in 0..100 {
            let x = self.positions.clone();
            let forces = self.elastic_forces(&x);
            // Residual g = dE/dx and the system matrix.
            let mut g = vec![0.0; size];
            for i in 0..n {
                let row = compact[i];
                if row == u32::MAX {
                    continue;
                }
                let contact = self.floor_depth(x[i]);
                for a in 0..3 {
                    let mut value = -forces[i][a] - self.mass[i] * gravity[a];
                    if let Some(Increment { h, start, inertia }) = dynamic {
                        value += self.mass[i] * (x[i][a] - inertia[i][a]) / (h * h)
                            + alpha * self.mass[i] * (x[i][a] - start[i][a]) / h;
                    }
                    if let Some((depth, n, k)) = contact {
                        value -= k * depth * n[a];
                    }
                    g[3 * row as usize + a] = value;
                }
            }
            // The stiffness-proportional damping force -beta K (x - x_n) / h.
            let stiffness: Vec<[[f64; 12]; 12]> = (0..self.elements.len())
                .into_par_iter()
                .map(|e| self.element_stiffness(e, &x, exact))
                .collect();
            if let (Some(Increment { h, start, .. }), true) = (dynamic, beta > 0.0) {
                for (s, k) in self.elements.iter().zip(&stiffness) {
                    for r in 0..12 {
                        let row = compact[s[r / 3] as usize];
                        if row == u32::MAX {
                            continue;
                        }
                        let mut sum = 0.0;
                        for c in 0..12 {
                            let v = s[c / 3] as usize;
                            sum += k[r][c] * (x[v][c % 3] - start[v][c % 3]);
                        }
                        g[3 * row as usize + r % 3] += beta * sum / h;
                    }
                }
            }
            let residual = (0..free as usize)
                .map(|v| (g[3 * v].powi(2) + g[3 * v + 1].powi(2) + g[3 * v + 2].powi(2)).sqrt())
                .fold(0.0, f64::max);
            report = SolveReport {
                iterations: iteration,
                residual,
            };
            if residual <= tolerance {
                return Ok(report);
            }
            let (stiffness_scale, mass_scale) = match dynamic {
                Some(Increment { h, .. }) => (1.0 + beta / h, 1.0 / (h * h) + alpha / h),
                None => (1.0, 0.0),
            };
            let mut triplets = Vec::with_capacity(self.elements.len() * 78 + size);
            for (s, k) in self.elements.iter().zip(&stiffness) {
                for r in 0..12 {
                    let row = compact[s[r / 3] as usize];
                    if row == u32::MAX {
                        continue;
                    }
                    let i = 3 * row as usize + r % 3;
                    for c in 0..12 {
                        let col = compact[s[c / 3] as usize];
                        if col == u32::MAX {
                            continue;
                        }
                        let j = 3 * col as usize + c % 3;
                        if j <= i {
                            triplets.push(Triplet::new(i, j, stiffness_scale * k[r][c]));
                        }
                    }
                }
            }
            for i in 0..n {
                if compact[i] != u32::MAX {
                    for a in 0..3 {
                        let d = 3 * compact[i] as usize + a;
                        // A tiny shift keeps a static system of a floppy mode solvable.
                        let shift = mass_scale * self.mass[i]
                            + 1e-12 * self.material.youngs_modulus * typical_volume.cbrt();
                        triplets.push(Triplet::new(d, d, shift));
                    }
                    if let Some((_, normal, k)) = self.floor_depth(x[i]) {
                        let base = 3 * compact[i] as usize;
                        for a in 0..3 {
                            for b in 0..=a {
                                triplets.push(Triplet::new(
                                    base + a,
                                    base + b,
                                    k * normal[a] * normal[b],
                                ));
                            }
                        }
                    }
                }
            }
            let step = match self.solve_linear(size, &triplets, &g) {
                Ok(step) => step,
                Err(_) if exact => {
                    exact = false;
                    continue;
                }
                Err(e) => return Err(e),
            };
            // Backtracking on the incremental potential (the residual's norm is
            // no guide: a bent beam's linear solution leaves large axial
            // residuals that the next step removes).
            let energy = self.merit(&x, dynamic, gravity);
            let mut fraction = 1.0;
            let mut accepted = false;
            for _ in 0..12 {
                let mut trial = x.clone();
                for i in 0..n {
                    if compact[i] != u32::MAX {
                        for a in 0..3 {
                            trial[i][a] -= fraction * step[3 * compact[i] as usize + a];
                        }
                    }
                }
                let trial_energy = self.merit(&trial, dynamic, gravity);
                if trial_energy <= energy + 1e-12 * energy.abs() || fraction < 1e-3 {
                    self.positions = trial;
                    accepted = true;
                    break;
                }
                fraction *= 0.5;
            }
            if !accepted {
                if exact {
                    exact = false;
                    continue;
                }
                break;
            }
        }
        // The definiteness projection makes Newton's method converge linearly
        // near rest; a residual a millionth of the load is an equilibrium.
        if report.residual.is_finite() && report.residual <= 1e-6 * scale {
            return Ok(report);
        }
        Err(SolidError::Solver(format!(
            "Newton's method left a residual force of {:e} N after {} iterations",
            report.residual, report.iterations
        )))
    }

    /// The incremental potential Newton's method minimises: elastic energy,
    /// minus the work of gravity, plus (for a step) the inertia
    /// `|x - x_n - h v_n|^2_M / (2 h^2)` and the mass damping's
    /// `alpha |x - x_n|^2_M / (2 h)`.
    fn merit(&self, x: &[[f64; 3]], dynamic: Option<Increment<'_>>, gravity: [f64; 3]) -> f64 {
        let alpha = self.material.mass_damping;
        let mut total = self.elastic_energy(x);
        for i in 0..x.len() {
            if self.pinned[i] || self.mass[i] == 0.0 {
                continue;
            }
            if let Some((depth, _, k)) = self.floor_depth(x[i]) {
                total += 0.5 * k * depth * depth;
            }
            for a in 0..3 {
                total -= self.mass[i] * gravity[a] * x[i][a];
                if let Some(Increment { h, start, inertia }) = dynamic {
                    total += self.mass[i] * (x[i][a] - inertia[i][a]).powi(2) / (2.0 * h * h)
                        + alpha * self.mass[i] * (x[i][a] - start[i][a]).powi(2) / (2.0 * h);
                }
            }
        }
        total
    }

    fn solve_linear(
        &mut self,
        size: usize,
        triplets: &[Triplet<usize, usize, f64>],
        rhs: &[f64],
    ) -> Result<Vec<f64>, SolidError> {
        let failed = |e: &dyn std::fmt::Debug| SolidError::Solver(format!("{e:?}"));
        let matrix = SparseColMat::<usize, f64>::try_new_from_triplets(size, size, triplets)
            .map_err(|e| failed(&e))?;
        let pattern: Vec<(u32, u32)> = triplets
            .iter()
            .map(|t| (t.row as u32, t.col as u32))
            .collect();
        let symbolic = match self.factor.take() {
            Some((old, symbolic)) if old == pattern => symbolic,
            _ => SymbolicLlt::try_new(matrix.symbolic(), Side::Lower).map_err(|e| failed(&e))?,
        };
        let numeric = Llt::try_new_with_symbolic(symbolic.clone(), matrix.as_ref(), Side::Lower)
            .map_err(|e| failed(&e))?;
        self.factor = Some((pattern, symbolic));
        let mut x = Mat::<f64>::zeros(size, 1);
        for (i, &v) in rhs.iter().enumerate() {
            x[(i, 0)] = v;
        }
        numeric.solve_in_place(x.as_mut());
        Ok((0..size).map(|i| x[(i, 0)]).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one_tet() -> Deformable {
        let rest = vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let material = Elastic {
            youngs_modulus: 100.0,
            poisson_ratio: 0.3,
            density: 1.0,
            mass_damping: 0.0,
            stiffness_damping: 0.0,
        };
        Deformable::new(rest, vec![[0, 1, 2, 3]], material).expect("tet")
    }

    /// The element stiffness is minus the derivative of the nodal forces.
    #[test]
    fn element_stiffness_matches_finite_differences_of_the_forces() {
        let body = one_tet();
        let x = vec![
            [0.05, -0.02, 0.01],
            [1.1, 0.1, -0.05],
            [0.0, 0.9, 0.1],
            [0.1, 0.05, 1.2],
        ];
        let k = body.element_stiffness(0, &x, true);
        let h = 1e-6;
        for column in 0..12 {
            let mut plus = x.clone();
            plus[column / 3][column % 3] += h;
            let mut minus = x.clone();
            minus[column / 3][column % 3] -= h;
            let (fp, fm) = (body.elastic_forces(&plus), body.elastic_forces(&minus));
            for row in 0..12 {
                let numeric = -(fp[row / 3][row % 3] - fm[row / 3][row % 3]) / (2.0 * h);
                assert!(
                    (numeric - k[row][column]).abs() < 1e-4 * (1.0 + numeric.abs()),
                    "K[{row}][{column}] = {} but finite differences give {numeric}",
                    k[row][column]
                );
            }
        }
    }
}
