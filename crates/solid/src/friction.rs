//! Coulomb friction against colliders, as impulses after the implicit solve
//! (after Bridson, Fedkiw and Anderson 2002, section 7.2).
//!
//! A surface point in contact at the end of the step has pressed on its
//! collider with the penalty force `lambda` ([`crate::contact::penalty`]
//! of its gap), so over the step `h` the
//! normal impulse `lambda h`. Friction removes its velocity relative to the
//! collider in the tangent plane, `v_t`, by at most `mu lambda h / m_p`:
//!
//! `v_t <- max(0, 1 - mu lambda h / (m_p |v_t|)) v_t`,
//!
//! with `m_p = 1 / sum_i w_i^2 / m_i` the effective mass of the point at
//! weights `w_i` of its vertices; a point that would stop sticks. The
//! impulses `J` reach the body through the step's own linearisation,
//! `H dx = J / h` (a sheet's through the factor of its preconditioner, with
//! the impulses' momentum: `Factor::respond`), so that the whole body answers
//! them (a layer of elements stopped alone would shear through itself), and
//! the positions and velocities move by `dx` and `dx / h`. Later rounds take
//! what the body's answer left of each point's slip, within what is left of
//! its budget, sized by how far the last impulse moved the point (a secant
//! estimate of the point's share of the body's inertia).
//!
//! The implicit solve itself is frictionless: friction's kink between
//! sticking and sliding, inside Newton's method, slows it to a crawl where
//! many points roll or come to rest.

use crate::collider::Collider;
use crate::contact::{ContactPair, Reaction, SurfacePoint};
use crate::elements::NONE;
use nalgebra::Vector3;

/// What friction acts on: the body's collision points and colliders.
pub(crate) struct FrictionPass<'a> {
    pub points: &'a [SurfacePoint],
    pub colliders: &'a [Collider],
    pub thickness: f64,
    /// The gap over which the contact penalty switches on, m.
    pub smoothing: f64,
    /// Lumped masses; zero for pinned vertices (they take no impulse).
    pub inverse_mass: &'a [f64],
}

/// A point touching a collider at the end of the step.
pub(crate) struct Touch {
    point: u32,
    collider: u32,
    normal: Vector3<f64>,
    /// Friction impulse still available, N s.
    budget: f64,
    /// How much the point's slip speed changes per unit impulse on it,
    /// 1/kg: at first its own inverse effective mass, then what the body's
    /// answer to the last impulse showed.
    compliance: f64,
    /// The last impulse on the point and its slip velocity before it.
    last: Option<(Vector3<f64>, Vector3<f64>)>,
    /// The impulses given so far, N s.
    given: Vector3<f64>,
}

impl FrictionPass<'_> {
    /// The points of `pairs` that touch their collider at `positions` after a
    /// step of `dt`, with their friction budgets.
    pub fn touches(&self, pairs: &[ContactPair], dt: f64, positions: &[[f64; 3]]) -> Vec<Touch> {
        let mut touches = Vec::new();
        for pair in pairs {
            let collider = &self.colliders[pair.collider as usize];
            if collider.friction <= 0.0 {
                continue;
            }
            let point = &self.points[pair.point as usize];
            let p = point.position(positions);
            let (d, normal) = collider.signed_distance(&p);
            let gap = self.thickness - d;
            let inverse: f64 = (0..4)
                .filter(|&k| point.vertices[k] != NONE)
                .map(|k| point.weights[k].powi(2) * self.inverse_mass[point.vertices[k] as usize])
                .sum();
            if gap <= 0.0 || inverse <= 0.0 {
                continue;
            }
            touches.push(Touch {
                point: pair.point,
                collider: pair.collider,
                normal,
                budget: collider.friction
                    * crate::contact::penalty(pair.stiffness, self.smoothing, gap).1
                    * dt,
                compliance: inverse,
                last: None,
                given: Vector3::zeros(),
            });
        }
        touches
    }

    /// Adds to `out` (one per collider) the friction the touches at
    /// `positions` gave their colliders: the reverse of what they took.
    pub fn react(&self, touches: &[Touch], positions: &[[f64; 3]], out: &mut [Reaction]) {
        for touch in touches {
            let p = self.points[touch.point as usize].position(positions);
            out[touch.collider as usize].add(-touch.given, p);
        }
    }

    /// The impulses (per vertex, N s) that would stop each touching point's
    /// slip at `velocities`, within its budget, which they use up.
    pub fn impulses(
        &self,
        touches: &mut [Touch],
        positions: &[[f64; 3]],
        velocities: &[[f64; 3]],
    ) -> Vec<[f64; 3]> {
        let mut out = vec![[0.0; 3]; positions.len()];
        for touch in touches.iter_mut() {
            let point = &self.points[touch.point as usize];
            let p = point.position(positions);
            let collider = &self.colliders[touch.collider as usize];
            let relative = point.position(velocities) - collider.velocity_at(&p);
            let n = touch.normal;
            let tangential = relative - relative.dot(&n) * n;
            if let Some((impulse, before)) = touch.last.take() {
                // The body spread the last impulse: the slip changed by less
                // than at a lone point. The measured ratio sizes the next one.
                let change = (tangential - before).dot(&impulse).abs();
                let size = impulse.norm_squared();
                if size > 0.0 && change > 0.0 {
                    touch.compliance = (change / size).min(touch.compliance);
                }
            }
            let speed = tangential.norm();
            if speed < 1e-14 || touch.budget <= 0.0 {
                continue;
            }
            let magnitude = (speed / touch.compliance).min(touch.budget);
            touch.budget -= magnitude;
            let impulse = -tangential * (magnitude / speed);
            touch.last = Some((impulse, tangential));
            touch.given += impulse;
            for k in 0..4 {
                let v = point.vertices[k];
                if v != NONE && self.inverse_mass[v as usize] > 0.0 {
                    for a in 0..3 {
                        out[v as usize][a] += point.weights[k] * impulse[a];
                    }
                }
            }
        }
        out
    }
}
