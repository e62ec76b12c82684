//! Contact and friction with colliders, as energies in the implicit step.
//!
//! Contact is a stiff penalty on the gap `g = thickness - d(p)` of each
//! collision point `p` that comes within the thickness of a collider's surface:
//! `k g^2 / 2`, `k = 10^4 m_p / h^2` for the point's mass `m_p` and the step
//! `h`, so a resting point sinks `g = m_p |gravity| / k`, about `10^-4` of the
//! distance it would fall in one step, and the system stays well conditioned.
//!
//! A sheet's contacts switch on smoothly over the first `delta` of the gap
//! (half its thickness): the stiffness ramps as `k g / delta`, so the energy
//! `k g^3 / (6 delta)`, then `k (g^2 / 2 - delta g / 2 + delta^2 / 6)`, is
//! twice differentiable. Newton's method on the sharp penalty cycles where
//! points of a draped sheet cross `g = 0` back and forth; a resting point now
//! sits `delta / 2` deeper, still inside the margin.
//!
//! Friction acts on the velocities after the solve ([`crate::friction`]).

use crate::collider::Collider;
use crate::elements::{ElementSet, Gradient, Local, NONE, Stencil};
use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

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

/// The penalty of gap `gap` (> 0: in contact) with stiffness `k`, switched
/// on over the first `delta` of the gap: its energy, force and stiffness.
pub(crate) fn penalty(k: f64, delta: f64, gap: f64) -> (f64, f64, f64) {
    if gap <= 0.0 {
        (0.0, 0.0, 0.0)
    } else if gap < delta {
        (
            k * gap.powi(3) / (6.0 * delta),
            k * gap * gap / (2.0 * delta),
            k * gap / delta,
        )
    } else {
        (
            k * (0.5 * gap * gap - 0.5 * delta * gap + delta * delta / 6.0),
            k * (gap - 0.5 * delta),
            k,
        )
    }
}

/// What a body's contacts gave one collider: the impulse, N s, and its
/// moment about the world origin, N m s (summed over the contact points
/// `p_k` with impulses `j_k`: `sum j_k` and `sum p_k x j_k`). A rigid body
/// takes it back as the equal and opposite reaction of Newton's third law.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Reaction {
    /// The impulse on the collider, N s.
    pub impulse: Vector3<f64>,
    /// Its moment about the world origin, N m s.
    pub moment: Vector3<f64>,
}

impl Reaction {
    /// Adds impulse `j` given at point `at`.
    pub(crate) fn add(&mut self, j: Vector3<f64>, at: Vector3<f64>) {
        self.impulse += j;
        self.moment += at.cross(&j);
    }

    /// Adds another reaction to this one.
    pub(crate) fn add_reaction(&mut self, other: &Reaction) {
        self.impulse += other.impulse;
        self.moment += other.moment;
    }

    /// The moment about point `centre`, N m s.
    pub fn moment_about(&self, centre: &Vector3<f64>) -> Vector3<f64> {
        self.moment - centre.cross(&self.impulse)
    }
}

/// Moves every surface point that ends a move from `from` to `x` more than
/// `tolerance` inside a collider back onto the collider's surface: a time
/// step cut short after a few Newton iterations ends before its penalty has
/// pushed every point out. A point that started outside goes back to where
/// its way entered (so a thin collider is never left by its far side); one
/// that started inside goes to the nearest surface point, by `-d n` for
/// signed distance `d` and outward normal `n`. The move is shared over the
/// point's free vertices as the least-norm change (`w_k / sum w_j^2` of it
/// to vertex `k` of weight `w_k`). Over a step of `h` the body gains the
/// impulse `sum m_k dx_k / h`, and the collider gets it back as its
/// reaction. Returns the number of points moved.
#[allow(clippy::too_many_arguments)]
pub(crate) fn push_out(
    points: &[SurfacePoint],
    colliders: &[Collider],
    mass: &[f64],
    free: &[bool],
    from: &[[f64; 3]],
    x: &mut [[f64; 3]],
    h: f64,
    tolerance: f64,
    reactions: &mut [Reaction],
) -> usize {
    let mut moved = 0;
    for (c, collider) in colliders.iter().enumerate() {
        let inside: Vec<usize> = points
            .par_iter()
            .enumerate()
            .filter(|(_, point)| collider.signed_distance(&point.position(x)).0 < -tolerance)
            .map(|(i, _)| i)
            .collect();
        for i in inside {
            // Again at the current positions: a point sharing a vertex with
            // one moved before it has moved with it.
            let p = points[i].position(x);
            let (d, n) = collider.signed_distance(&p);
            if d >= -tolerance {
                continue;
            }
            let start = points[i].position(from);
            let entry = (collider.signed_distance(&start).0 > 0.0)
                .then(|| collider.first_hit(&start, &p))
                .flatten();
            let offset = match entry {
                Some(t) => start + t * (p - start) - p,
                None => -d * n,
            };
            let point = &points[i];
            let vertices = (0..4).filter(|&k| {
                let v = point.vertices[k];
                v != NONE && free[v as usize] && point.weights[k] != 0.0
            });
            let norm: f64 = vertices.clone().map(|k| point.weights[k].powi(2)).sum();
            if norm == 0.0 {
                continue;
            }
            let mut impulse = Vector3::zeros();
            for k in vertices {
                let v = point.vertices[k] as usize;
                let dx = offset * (point.weights[k] / norm);
                for a in 0..3 {
                    x[v][a] += dx[a];
                }
                impulse += mass[v] * dx / h;
            }
            reactions[c].add(-impulse, p);
            moved += 1;
        }
    }
    moved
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
    pub pairs: &'a [ContactPair],
    pub thickness: f64,
    /// The gap over which the penalty switches on, m.
    pub smoothing: f64,
}

impl Contacts<'_> {
    /// Adds to `out` (one per collider) what each pair's penalty force at
    /// `x` gives its collider over a step of `h`: `-lambda h n` at the point.
    pub(crate) fn react(&self, x: &[[f64; 3]], h: f64, out: &mut [Reaction]) {
        for (e, pair) in self.pairs.iter().enumerate() {
            let (gap, n) = self.gap(e, x);
            let (_, force, _) = penalty(pair.stiffness, self.smoothing, gap);
            if force > 0.0 {
                let p = self.points[pair.point as usize].position(x);
                out[pair.collider as usize].add(-force * h * n, p);
            }
        }
    }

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
        penalty(self.pairs[e].stiffness, self.smoothing, gap).0
    }

    fn gradient(&self, e: usize, x: &[[f64; 3]]) -> Gradient {
        let (gap, n) = self.gap(e, x);
        let point = &self.points[self.pairs[e].point as usize];
        let (_, force, _) = penalty(self.pairs[e].stiffness, self.smoothing, gap);
        spread(point, -force * n)
    }

    fn hessian(&self, e: usize, x: &[[f64; 3]], _exact: bool) -> Local {
        let (gap, n) = self.gap(e, x);
        let point = &self.points[self.pairs[e].point as usize];
        let (_, _, stiffness) = penalty(self.pairs[e].stiffness, self.smoothing, gap);
        spread_block(point, &(stiffness * n * n.transpose()))
    }

    /// A point outside its collider that the move would take into it and
    /// out again, or past the middle to where the nearest surface is the
    /// far one (whose penalty would push it on through), goes only as far
    /// as the surface it meets.
    fn crossing_free_fraction(&self, e: usize, x: &[[f64; 3]], direction: &[[f64; 3]]) -> f64 {
        let pair = self.pairs[e];
        let point = &self.points[pair.point as usize];
        let collider = &self.colliders[pair.collider as usize];
        let from = point.position(x);
        let to = from + point.position(direction);
        if collider.signed_distance(&from).0 <= 0.0 {
            return 1.0;
        }
        let Some(t) = collider.first_hit(&from, &to) else {
            return 1.0;
        };
        let (d, n) = collider.signed_distance(&to);
        if d > 0.0 || n.dot(&(to - from)) > 0.0 {
            t
        } else {
            1.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A vertex that ended a step inside a ball is put back on its surface
    /// along the normal, and the ball takes back the impulse `m dx / h` that
    /// the move gives the body; a point between two vertices moves both
    /// equally (the least-norm change), and a pinned vertex stays put.
    #[test]
    fn points_inside_a_collider_are_pushed_onto_its_surface() {
        let ball = Collider::ball([0.0, 0.0, 0.0], 1.0).expect("ball");
        let mut x = vec![
            [0.0, 0.9, 0.0],
            [0.3, 0.8, 0.0],
            [-0.3, 0.8, 0.0],
            [0.0, 0.5, 0.0],
        ];
        let mass = [2.0, 1.0, 1.0, 1.0];
        let free = [true, true, true, false];
        let points = [
            SurfacePoint::vertex(0),
            SurfacePoint::on_edge(1, 2, 0.5),
            SurfacePoint::vertex(3),
            SurfacePoint::vertex(1),
        ];
        let h = 0.01;
        let mut reactions = vec![Reaction::default()];
        let from = x.clone();
        // Vertex 1 is also a point of its own, inside the ball where it
        // started, but the edge's move has taken it out.
        let moved = push_out(
            &points,
            &[ball],
            &mass,
            &free,
            &from,
            &mut x,
            h,
            1e-9,
            &mut reactions,
        );
        assert_eq!(moved, 2);
        assert!((x[0][1] - 1.0).abs() < 1e-12 && x[0][0] == 0.0);
        // The edge's midpoint was at 0.8 along y: each end moved 0.2 up.
        assert!((x[2][1] - 1.0).abs() < 1e-12 && x[2][0] == -0.3);
        assert!((x[1][1] - 1.0).abs() < 1e-12 && x[1][0] == 0.3);
        assert_eq!(x[3], [0.0, 0.5, 0.0]);
        // The ball's reaction is minus the momentum the moves gave the body.
        let before = [[0.0, 0.9, 0.0], [0.3, 0.8, 0.0], [-0.3, 0.8, 0.0]];
        let mut gained = Vector3::zeros();
        for v in 0..3 {
            gained += mass[v] * (Vector3::from(x[v]) - Vector3::from(before[v])) / h;
        }
        assert!((reactions[0].impulse + gained).norm() < 1e-9 * gained.norm());
    }

    /// A point that came down into a thin slab past its middle goes back out
    /// of the top, where it came in, not out of the nearer bottom.
    #[test]
    fn a_point_goes_back_out_where_it_came_in() {
        let slab = Collider::cuboid([0.0, 0.5, 0.0], [1.0, 0.005, 1.0]).expect("slab");
        let from = [[0.1, 0.52, 0.0]];
        let mut x = [[0.1, 0.497, 0.0]];
        let mut reactions = vec![Reaction::default()];
        let moved = push_out(
            &[SurfacePoint::vertex(0)],
            &[slab],
            &[1.0],
            &[true],
            &from,
            &mut x,
            0.01,
            0.0,
            &mut reactions,
        );
        assert_eq!(moved, 1);
        assert!((x[0][1] - 0.505).abs() < 1e-12, "{:?}", x[0]);
        assert!(reactions[0].impulse.y < 0.0);
    }
}
