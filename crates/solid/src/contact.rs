//! Contact and friction with colliders, as energies in the implicit step.
//!
//! Contact is a stiff penalty on the gap `g = thickness - d(p)` of each
//! collision point `p` that comes within the thickness of a collider's surface:
//! `k g^2 / 2`, `k = 10^4 m_p / h^2` for the point's mass `m_p` and the step
//! `h`, so a resting point sinks `g = m_p |gravity| / k`, about `10^-4` of the
//! distance it would fall in one step, and the system stays well conditioned.
//!
//! Friction is the lagged smoothed Coulomb potential of incremental potential
//! contact (Li et al. 2020, section 5): with the normal force `lambda` and the
//! tangent plane `T` of a contact at the start of the step, and the point's
//! slip `u = T^T (p - p_n - h v_collider)`, the energy `mu lambda f0(|u|)` has
//! `f0' = 1` beyond `eps = eps_v h` (sliding: force `mu lambda` against the
//! slip) and a smooth, convex start below it (sticking, for slips slower than
//! `eps_v`).

use crate::collider::Collider;
use crate::elements::{ElementSet, Gradient, Local, NONE, Stencil};
use nalgebra::{Matrix3, Vector3};

/// Slip speed below which friction holds a point (IPC's `eps_v`), m/s.
pub(crate) const STICKING_SPEED: f64 = 1e-3;

/// A point of a body's collision surface: a fixed combination of up to four
/// vertices (a vertex, or a point of the embedded boundary inside an element).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// The vertices ([`u32::MAX`] for unused slots).
    pub vertices: [u32; 4],
    /// Their weights, summing to one.
    pub weights: [f64; 4],
}

impl SurfacePoint {
    /// The vertex `v` itself.
    pub fn vertex(v: u32) -> Self {
        Self {
            vertices: [v, NONE, NONE, NONE],
            weights: [1.0, 0.0, 0.0, 0.0],
        }
    }

    /// The point `(1 - t) a + t b` of an edge.
    pub fn on_edge(a: u32, b: u32, t: f64) -> Self {
        Self {
            vertices: [a, b, NONE, NONE],
            weights: [1.0 - t, t, 0.0, 0.0],
        }
    }

    /// Its position at vertex positions `x`.
    pub fn position(&self, x: &[[f64; 3]]) -> Vector3<f64> {
        let mut p = Vector3::zeros();
        for k in 0..4 {
            if self.vertices[k] != NONE {
                p += self.weights[k] * Vector3::from(x[self.vertices[k] as usize]);
            }
        }
        p
    }

    /// Its mass, from the vertices' lumped masses, kg.
    pub(crate) fn mass(&self, mass: &[f64]) -> f64 {
        (0..4)
            .filter(|&k| self.vertices[k] != NONE)
            .map(|k| self.weights[k] * mass[self.vertices[k] as usize])
            .sum()
    }
}

/// Spreads a force at a surface point over its stencil.
fn spread(point: &SurfacePoint, force: Vector3<f64>) -> Gradient {
    std::array::from_fn(|k| (point.weights[k] * force).into())
}

/// Spreads a 3 x 3 block at a surface point over its stencil.
fn spread_block(point: &SurfacePoint, block: &Matrix3<f64>) -> Local {
    let mut k = [[0.0; 12]; 12];
    for r in 0..12 {
        for c in 0..12 {
            k[r][c] = point.weights[r / 3] * point.weights[c / 3] * block[(r % 3, c % 3)];
        }
    }
    k
}

/// A point that may touch a collider during a step.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ContactPair {
    pub point: u32,
    pub collider: u32,
    pub stiffness: f64,
}

/// The penalty contacts of one step.
pub(crate) struct Contacts<'a> {
    pub points: &'a [SurfacePoint],
    pub colliders: &'a [Collider],
    pub pairs: Vec<ContactPair>,
    pub thickness: f64,
}

impl Contacts<'_> {
    /// The gap and normal of pair `e` at `x` (gap <= 0: apart).
    pub(crate) fn gap(&self, e: usize, x: &[[f64; 3]]) -> (f64, Vector3<f64>) {
        let pair = self.pairs[e];
        let p = self.points[pair.point as usize].position(x);
        let (d, n) = self.colliders[pair.collider as usize].signed_distance(&p);
        (self.thickness - d, n)
    }
}

impl ElementSet for Contacts<'_> {
    fn count(&self) -> usize {
        self.pairs.len()
    }

    fn stencil(&self, e: usize) -> Stencil {
        self.points[self.pairs[e].point as usize].vertices
    }

    fn energy(&self, e: usize, x: &[[f64; 3]]) -> f64 {
        let (gap, _) = self.gap(e, x);
        if gap > 0.0 {
            0.5 * self.pairs[e].stiffness * gap * gap
        } else {
            0.0
        }
    }

    fn gradient(&self, e: usize, x: &[[f64; 3]]) -> Gradient {
        let (gap, n) = self.gap(e, x);
        let point = &self.points[self.pairs[e].point as usize];
        if gap > 0.0 {
            spread(point, -self.pairs[e].stiffness * gap * n)
        } else {
            [[0.0; 3]; 4]
        }
    }

    fn hessian(&self, e: usize, x: &[[f64; 3]], _exact: bool) -> Local {
        let (gap, n) = self.gap(e, x);
        let point = &self.points[self.pairs[e].point as usize];
        if gap > 0.0 {
            spread_block(point, &(self.pairs[e].stiffness * n * n.transpose()))
        } else {
            [[0.0; 12]; 12]
        }
    }
}

/// One lagged friction contact.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FrictionTerm {
    pub point: u32,
    /// `mu lambda`, N.
    pub limit: f64,
    /// The tangent plane.
    pub tangents: [Vector3<f64>; 2],
    /// Where the point would be if it moved with the collider, m.
    pub origin: Vector3<f64>,
    /// The slip below which it sticks, m.
    pub epsilon: f64,
}

/// The friction of one step.
pub(crate) struct Friction<'a> {
    pub points: &'a [SurfacePoint],
    pub terms: Vec<FrictionTerm>,
}

/// A unit vector pair spanning the plane normal to unit `n`.
pub(crate) fn tangent_basis(n: &Vector3<f64>) -> [Vector3<f64>; 2] {
    let helper = if n.x.abs() < 0.6 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let t1 = n.cross(&helper).normalize();
    [t1, n.cross(&t1)]
}

impl Friction<'_> {
    /// The slip `u` in the tangent plane and its length.
    fn slip(&self, e: usize, x: &[[f64; 3]]) -> ([f64; 2], f64) {
        let term = &self.terms[e];
        let d = self.points[term.point as usize].position(x) - term.origin;
        let u = [term.tangents[0].dot(&d), term.tangents[1].dot(&d)];
        (u, (u[0] * u[0] + u[1] * u[1]).sqrt())
    }
}

impl ElementSet for Friction<'_> {
    fn count(&self) -> usize {
        self.terms.len()
    }

    fn stencil(&self, e: usize) -> Stencil {
        self.points[self.terms[e].point as usize].vertices
    }

    fn energy(&self, e: usize, x: &[[f64; 3]]) -> f64 {
        let (_, y) = self.slip(e, x);
        let eps = self.terms[e].epsilon;
        let f0 = if y < eps {
            -y * y * y / (3.0 * eps * eps) + y * y / eps + eps / 3.0
        } else {
            y
        };
        self.terms[e].limit * f0
    }

    fn gradient(&self, e: usize, x: &[[f64; 3]]) -> Gradient {
        let term = &self.terms[e];
        let (u, y) = self.slip(e, x);
        let eps = term.epsilon;
        // f0'(y) / y, finite at y = 0.
        let ratio = if y < eps {
            2.0 / eps - y / (eps * eps)
        } else {
            1.0 / y
        };
        let force = term.limit * ratio * (u[0] * term.tangents[0] + u[1] * term.tangents[1]);
        spread(&self.points[term.point as usize], force)
    }

    fn hessian(&self, e: usize, x: &[[f64; 3]], _exact: bool) -> Local {
        let term = &self.terms[e];
        let (u, y) = self.slip(e, x);
        let eps = term.epsilon;
        let [t1, t2] = term.tangents;
        let plane = t1 * t1.transpose() + t2 * t2.transpose();
        let (ratio, along) = if y < eps {
            (
                2.0 / eps - y / (eps * eps),
                2.0 / eps - 2.0 * y / (eps * eps),
            )
        } else {
            (1.0 / y, 0.0)
        };
        let mut block = ratio * plane;
        if y > 0.0 {
            let direction = (u[0] * t1 + u[1] * t2) / y;
            block += (along - ratio) * direction * direction.transpose();
        }
        spread_block(&self.points[term.point as usize], &(term.limit * block))
    }
}
