//! Where a step starts and what it may touch: the contact pairs a step can
//! meet, and the free-flight start of a step cut short.

use super::Deformable;
use crate::backward_euler::{Increment, Problem};
use crate::contact::{ContactPair, Reaction, push_out};
use crate::elements::NONE;
use crate::hessian::Pattern;
use rayon::prelude::*;

impl Deformable {
    /// The contact pairs a step of `dt` from the current state may meet, with
    /// their penalty stiffness.
    pub(super) fn contacts(&self, dt: f64) -> Vec<ContactPair> {
        let margin = 0.5 * self.typical_length();
        let mut pairs = Vec::new();
        for (i, point) in self.surface.iter().enumerate() {
            let p = point.position(&self.positions);
            let v = point.position(&self.velocities);
            let m = point.mass(&self.contact_mass);
            if m <= 0.0 {
                continue;
            }
            let stiffness = 1e4 * m / (dt * dt);
            for (c, collider) in self.colliders.iter().enumerate() {
                let (d, _) = collider.signed_distance(&p);
                let reach =
                    self.thickness + 3.0 * (v - collider.velocity_at(&p)).norm() * dt + margin;
                if d > reach {
                    continue;
                }
                pairs.push(ContactPair {
                    point: i as u32,
                    collider: c as u32,
                    stiffness,
                });
            }
        }
        pairs
    }

    /// Moves the start `x` of a truncated step's Newton iteration to where
    /// each free vertex would be in free flight, `x = (x_n + h v_n + alpha h
    /// x_n + h^2 g) / (1 + alpha h)` (the step's exact solution for a body
    /// moving without strain), stopping each surface point where its way
    /// first meets a collider (so that none crosses a thin one whole) and
    /// putting one that started inside back on its surface, and only where
    /// that lowers the incremental potential. From `x_n`, a line
    /// search that cuts the first Newton step where the sheet meets an
    /// obstacle would cut it for the whole sheet, and an iteration stopped
    /// after a few steps would hold back the parts still falling freely.
    pub(super) fn start_in_flight(
        &self,
        problem: &Problem<'_>,
        pattern: &Pattern,
        Increment { h, start, inertia }: Increment<'_>,
        free: &[bool],
        x: &mut [[f64; 3]],
    ) {
        let alpha = problem.alpha;
        let mut flight = x.to_vec();
        for (i, p) in flight.iter_mut().enumerate() {
            if free[i] {
                *p = std::array::from_fn(|a| {
                    (inertia[i][a] + alpha * h * start[i][a] + h * h * problem.gravity[a])
                        / (1.0 + alpha * h)
                });
            }
        }
        // The fraction of its way each surface point may fly: as far as
        // where it first meets a collider. One inside already flies, and is
        // put back on the surface below.
        let reach: Vec<f64> = self
            .surface
            .par_iter()
            .map(|point| {
                let (from, to) = (point.position(x), point.position(&flight));
                self.colliders
                    .iter()
                    .map(|c| {
                        if c.signed_distance(&from).0 <= 0.0 {
                            1.0
                        } else {
                            c.first_hit(&from, &to).unwrap_or(1.0)
                        }
                    })
                    .fold(1.0, f64::min)
            })
            .collect();
        for (point, &t) in self.surface.iter().zip(&reach) {
            if t < 1.0 {
                for k in 0..4 {
                    let v = point.vertices[k];
                    if v != NONE && free[v as usize] {
                        let v = v as usize;
                        flight[v] = std::array::from_fn(|a| x[v][a] + t * (flight[v][a] - x[v][a]));
                    }
                }
            }
        }
        let mut ignored = vec![Reaction::default(); self.colliders.len()];
        push_out(
            &self.surface,
            &self.colliders,
            &self.mass,
            free,
            x,
            &mut flight,
            h,
            0.0,
            &mut ignored,
        );
        if problem.merit(&flight, pattern) < problem.merit(x, pattern) {
            x.copy_from_slice(&flight);
        }
    }
}
