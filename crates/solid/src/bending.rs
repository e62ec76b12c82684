//! Bending of thin sheets: the discrete shell energy of Grinspun, Hirani,
//! Desbrun and Schröder (2003), one hinge per interior edge.
//!
//! A hinge is the edge `x1 x2` with `x0` opposite in one triangle and `x3` in
//! the other; its signed dihedral angle `theta` is zero when the two are flat.
//! The energy is `k (theta - theta_rest)^2` with `k = D |e|^2 / (2 (A1 + A2))`
//! (rest edge length and areas) and the plate's flexural rigidity
//! `D = E t^3 / (12 (1 - nu^2))`. On a mesh of equilateral triangles bent to a
//! cylinder of curvature `kappa` this sums to `D kappa^2 / 2` per unit area,
//! Kirchhoff's plate energy (the test `a_cylinder_bends_like_a_plate` checks it).
//!
//! The angle's gradient is the classical one (Bridson, Marino and Fedkiw
//! 2003): `-|e| n0 / |n0|^2` at `x0`, `-|e| n3 / |n3|^2` at `x3` with the
//! triangles' unnormalised normals, and for the edge's ends the mixtures that
//! make it invariant under translation and rotation. The Hessian kept is the
//! Gauss-Newton `2 k grad(theta) grad(theta)^T`, positive semidefinite.

use crate::elements::{ElementSet, Gradient, Local, Stencil};
use std::collections::HashMap;

use nalgebra::Vector3;

fn vector(p: [f64; 3]) -> Vector3<f64> {
    Vector3::new(p[0], p[1], p[2])
}

/// The bending hinges of one sheet.
#[derive(Clone, Debug)]
pub(crate) struct Hinges {
    /// `[x0, x1, x2, x3]` per hinge.
    hinges: Vec<[u32; 4]>,
    stiffness: Vec<f64>,
    rest_angle: Vec<f64>,
}

/// A hinge's points, its edge `x2 - x1`, its triangles' unnormalised
/// normals with their squared lengths, and its signed dihedral angle.
struct HingeFrame {
    points: [Vector3<f64>; 4],
    e: Vector3<f64>,
    n0: Vector3<f64>,
    n3: Vector3<f64>,
    length: f64,
    s0: f64,
    s3: f64,
    theta: f64,
}

/// The frame of hinge `h` at `x`; `None` where an edge or a triangle has
/// collapsed (its angle is then taken as zero).
fn hinge_frame(h: &[u32; 4], x: &[[f64; 3]]) -> Option<HingeFrame> {
    let points = h.map(|v| vector(x[v as usize]));
    let [p0, p1, p2, p3] = points;
    let e = p2 - p1;
    let n0 = (p1 - p0).cross(&(p2 - p0));
    let n3 = (p2 - p3).cross(&(p1 - p3));
    let length = e.norm();
    let (s0, s3) = (n0.norm_squared(), n3.norm_squared());
    if !(length > 0.0 && s0 > 0.0 && s3 > 0.0) {
        return None;
    }
    let (u0, u3) = (n0 / s0.sqrt(), n3 / s3.sqrt());
    let theta = (u0.cross(&u3).dot(&e) / length).atan2(u0.dot(&u3));
    Some(HingeFrame {
        points,
        e,
        n0,
        n3,
        length,
        s0,
        s3,
        theta,
    })
}

/// The signed dihedral angle of hinge `h` at `x` (zero where degenerate).
fn angle(h: &[u32; 4], x: &[[f64; 3]]) -> f64 {
    hinge_frame(h, x).map_or(0.0, |f| f.theta)
}

/// The signed dihedral angle of hinge `h` at `x` and its gradient.
fn angle_and_gradient(h: &[u32; 4], x: &[[f64; 3]]) -> (f64, [Vector3<f64>; 4]) {
    let Some(f) = hinge_frame(h, x) else {
        return (0.0, [Vector3::zeros(); 4]);
    };
    let [p0, p1, _, p3] = f.points;
    let g0 = -f.length * f.n0 / f.s0;
    let g3 = -f.length * f.n3 / f.s3;
    let a0 = (p0 - p1).dot(&f.e) / (f.length * f.length);
    let a3 = (p3 - p1).dot(&f.e) / (f.length * f.length);
    let g1 = -(1.0 - a0) * g0 - (1.0 - a3) * g3;
    let g2 = -a0 * g0 - a3 * g3;
    (f.theta, [g0, g1, g2, g3])
}

impl Hinges {
    /// The hinges of `triangles` (consistently oriented) at rest positions
    /// `rest`, with flexural rigidity `rigidity` (N m); `areas` are the rest
    /// triangle areas and `thickness` the fraction of the cloth's thickness
    /// each keeps (empty: all whole), which scales a hinge by the mean of its
    /// two triangles' as [`crate::membrane::Membrane::thin`] scales the
    /// stretching.
    pub(crate) fn new(
        rest: &[[f64; 3]],
        triangles: &[[u32; 3]],
        areas: &[f64],
        thickness: &[f64],
        rigidity: f64,
    ) -> Self {
        let kept = |t: usize| thickness.get(t).copied().unwrap_or(1.0);
        let mut by_edge: HashMap<(u32, u32), (usize, u32)> = HashMap::new();
        let mut hinges = Vec::new();
        let mut stiffness = Vec::new();
        let mut rest_angle = Vec::new();
        for (t, tri) in triangles.iter().enumerate() {
            for k in 0..3 {
                let (a, b, opposite) = (tri[k], tri[(k + 1) % 3], tri[(k + 2) % 3]);
                let key = (a.min(b), a.max(b));
                match by_edge.remove(&key) {
                    Some((other, other_opposite)) => {
                        // This triangle runs a -> b, so with x1 = a, x2 = b its
                        // opposite vertex is x0 and the neighbour's is x3.
                        let hinge = [opposite, a, b, other_opposite];
                        let e2 = (0..3)
                            .map(|d| (rest[b as usize][d] - rest[a as usize][d]).powi(2))
                            .sum::<f64>();
                        hinges.push(hinge);
                        stiffness.push(
                            0.25 * (kept(t) + kept(other)) * rigidity * e2
                                / (areas[t] + areas[other]),
                        );
                        rest_angle.push(angle_and_gradient(&hinge, rest).0);
                    }
                    None => {
                        by_edge.insert(key, (t, opposite));
                    }
                }
            }
        }
        Self {
            hinges,
            stiffness,
            rest_angle,
        }
    }
}

impl ElementSet for Hinges {
    fn count(&self) -> usize {
        self.hinges.len()
    }

    fn stencil(&self, e: usize) -> Stencil {
        self.hinges[e]
    }

    fn weak_coupling(&self) -> Option<(usize, usize)> {
        Some((0, 3))
    }

    fn energy(&self, e: usize, x: &[[f64; 3]]) -> f64 {
        let theta = angle(&self.hinges[e], x);
        self.stiffness[e] * (theta - self.rest_angle[e]).powi(2)
    }

    fn gradient(&self, e: usize, x: &[[f64; 3]]) -> Gradient {
        let (theta, g) = angle_and_gradient(&self.hinges[e], x);
        self.scaled_gradient(e, theta, &g)
    }

    fn hessian(&self, e: usize, x: &[[f64; 3]], _exact: bool) -> Local {
        let (_, g) = angle_and_gradient(&self.hinges[e], x);
        self.gauss_newton(e, &g)
    }

    fn gradient_and_hessian(&self, e: usize, x: &[[f64; 3]], _exact: bool) -> (Gradient, Local) {
        let (theta, g) = angle_and_gradient(&self.hinges[e], x);
        (self.scaled_gradient(e, theta, &g), self.gauss_newton(e, &g))
    }
}

impl Hinges {
    /// `dE/dx = 2 k (theta - theta_rest) grad(theta)`.
    fn scaled_gradient(&self, e: usize, theta: f64, g: &[Vector3<f64>; 4]) -> Gradient {
        let scale = 2.0 * self.stiffness[e] * (theta - self.rest_angle[e]);
        g.map(|v| [scale * v.x, scale * v.y, scale * v.z])
    }

    /// `2 k grad(theta) grad(theta)^T`.
    fn gauss_newton(&self, e: usize, g: &[Vector3<f64>; 4]) -> Local {
        let scale = 2.0 * self.stiffness[e];
        let mut k = [[0.0; 12]; 12];
        for r in 0..12 {
            for c in 0..12 {
                k[r][c] = scale * g[r / 3][r % 3] * g[c / 3][c % 3];
            }
        }
        k
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sheet of equilateral triangles (side `a`, `columns x rows`) in the
    /// plane `y = 0`, each counter-clockwise in `(x, z)`.
    fn equilateral(columns: usize, rows: usize, a: f64) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let id = |i: usize, j: usize| (j * (columns + 1) + i) as u32;
        let h = a * 3f64.sqrt() / 2.0;
        let mut x = Vec::new();
        for j in 0..=rows {
            for i in 0..=columns {
                let shift = if j % 2 == 1 { 0.5 * a } else { 0.0 };
                x.push([i as f64 * a + shift, 0.0, j as f64 * h]);
            }
        }
        let mut t = Vec::new();
        for j in 0..rows {
            for i in 0..columns {
                if j % 2 == 0 {
                    t.push([id(i, j), id(i + 1, j), id(i, j + 1)]);
                    t.push([id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
                } else {
                    t.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                    t.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
                }
            }
        }
        (x, t)
    }

    /// Bent isometrically onto a cylinder of curvature `kappa`, the interior
    /// hinges hold Kirchhoff's plate energy `D kappa^2 / 2` per unit area
    /// (each edge of the lattice stands for 2/3 of a triangle's area).
    #[test]
    fn a_cylinder_bends_like_a_plate() {
        let a = 0.02;
        let (rest, triangles) = equilateral(40, 40, a);
        let areas: Vec<f64> = triangles
            .iter()
            .map(|_| a * a * 3f64.sqrt() / 4.0)
            .collect();
        let rigidity = 2.0e-3;
        let hinges = Hinges::new(&rest, &triangles, &areas, &[], rigidity);
        let radius = 0.25;
        let bent: Vec<[f64; 3]> = rest
            .iter()
            .map(|p| {
                let angle = p[0] / radius;
                [radius * angle.sin(), radius * (1.0 - angle.cos()), p[2]]
            })
            .collect();
        let (width, depth) = (40.0 * a, 40.0 * a * 3f64.sqrt() / 2.0);
        let mut energy = 0.0;
        let mut count = 0;
        for (e, hinge) in hinges.hinges.iter().enumerate() {
            let mid = |k: usize| rest[hinge[k] as usize];
            let (mx, mz) = (0.5 * (mid(1)[0] + mid(2)[0]), 0.5 * (mid(1)[2] + mid(2)[2]));
            if (0.25 * width..0.75 * width).contains(&mx)
                && (0.25 * depth..0.75 * depth).contains(&mz)
            {
                energy += hinges.energy(e, &bent);
                count += 1;
            }
        }
        let area = count as f64 * areas[0] / 1.5;
        let expected = 0.5 * rigidity / (radius * radius) * area;
        let error = (energy - expected).abs() / expected;
        println!(
            "bending energy {energy:.6e} J against the plate's {expected:.6e} J: {:.2}%",
            100.0 * error
        );
        assert!(error < 0.03, "relative error {error}");
    }

    /// A hinge's gradient and Hessian computed together are those computed
    /// apart.
    #[test]
    fn the_gradient_and_hessian_together_are_those_apart() {
        let (rest, triangles) = equilateral(3, 2, 0.1);
        let areas: Vec<f64> = triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| vector(rest[v as usize]));
                0.5 * (b - a).cross(&(c - a)).norm()
            })
            .collect();
        let hinges = Hinges::new(&rest, &triangles, &areas, &[], 1e-3);
        let bent: Vec<[f64; 3]> = rest
            .iter()
            .map(|p| [p[0], 0.3 * (7.0 * p[0]).sin() * p[2], p[2]])
            .collect();
        for e in 0..hinges.count() {
            let (g, k) = hinges.gradient_and_hessian(e, &bent, true);
            assert_eq!(g, hinges.gradient(e, &bent));
            assert_eq!(k, hinges.hessian(e, &bent, true));
        }
    }

    /// The angle's gradient matches central differences of the angle.
    #[test]
    fn the_angle_gradient_matches_finite_differences() {
        let x = vec![
            [-1.0, 0.1, 0.4],
            [0.05, 0.0, -0.1],
            [0.0, 0.1, 1.0],
            [0.9, 0.5, 0.6],
        ];
        let hinge = [0, 1, 2, 3];
        let (theta, g) = angle_and_gradient(&hinge, &x);
        assert!(theta.abs() > 0.1);
        assert_eq!(theta, angle(&hinge, &x));
        let h = 1e-6;
        for v in 0..4 {
            for a in 0..3 {
                let mut plus = x.clone();
                plus[v][a] += h;
                let mut minus = x.clone();
                minus[v][a] -= h;
                let numeric = (angle(&hinge, &plus) - angle(&hinge, &minus)) / (2.0 * h);
                assert!(
                    (numeric - g[v][a]).abs() < 1e-6,
                    "d theta / d x{v}[{a}] = {} but finite differences give {numeric}",
                    g[v][a]
                );
            }
        }
    }
}
