//! A deformable body's time step: backward Euler by Newton's method
//! ([`crate::backward_euler`]), with friction rounds after each solve and, for
//! a sheet, its self-collisions answered through the step's Hessian; and the
//! static equilibrium.

use super::{Body, Deformable};
use crate::SolidError;
use crate::backward_euler::{Increment, Problem, SolveReport};
use crate::contact::{ContactPair, Contacts, Reaction, push_out};
use crate::elements::ElementSet;
use crate::friction::FrictionPass;
use crate::hessian::{Factor, Pattern};
use crate::pressure_load::PressureLoad;
use nalgebra::Vector3;

/// Rounds of friction impulses after each solve, at most.
const FRICTION_ROUNDS: usize = 4;

/// Friction impulses that would change no vertex's velocity by more than
/// this are left out, m/s.
const SETTLED_SPEED: f64 = 1e-4;

/// A time step's Newton iteration has converged when a full step moves no
/// vertex farther than this fraction of an element.
const DYNAMIC_TOLERANCE: f64 = 1e-3;

/// The same for a static equilibrium, and for a step in contact with a body
/// that takes the reactions back.
const TIGHT_TOLERANCE: f64 = 1e-5;

/// Rounds of self-collision impulses answered through a step's Hessian, at
/// most.
const ELASTIC_COLLISION_ROUNDS: usize = 4;

/// Each collider's share of the penalty's reactions `reactions` (by the
/// size of its impulse), summing to 1 where any pushes.
fn penalty_shares(reactions: &[Reaction]) -> Vec<f64> {
    let sizes: Vec<f64> = reactions.iter().map(|r| r.impulse.norm()).collect();
    let total: f64 = sizes.iter().sum();
    sizes
        .iter()
        .map(|s| if total > 0.0 { s / total } else { 0.0 })
        .collect()
}

impl Deformable {
    /// Advances one backward Euler step of `dt` seconds under `gravity`, with
    /// contact and friction against the colliders.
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
        let pairs = self.contacts(dt);
        for (&v, target) in &self.targets {
            self.positions[v as usize] = *target;
        }
        let (mut report, checked) = self.solve(
            Some(Increment {
                h: dt,
                start: &start,
                inertia: &inertia,
            }),
            gravity,
            &pairs,
        )?;
        for i in 0..start.len() {
            for a in 0..3 {
                self.velocities[i][a] = (self.positions[i][a] - start[i][a]) / dt;
            }
        }
        for i in 0..start.len() {
            if self.pinned[i] && !self.targets.contains_key(&(i as u32)) {
                self.velocities[i] = [0.0; 3];
            }
        }
        self.targets.clear();
        // A motion the solve's own collision answer found free needs no
        // second search.
        if let Body::Sheet {
            self_collision: Some(self_collision),
            ..
        } = &self.body
            && !checked
        {
            let inverse_mass = self.inverse_masses();
            let delta = self.thickness;
            let collisions = self_collision.resolve(
                &start,
                &mut self.positions,
                &mut self.velocities,
                &inverse_mass,
                dt,
                delta,
            );
            report.self_collisions = collisions.collisions;
        }
        Ok(report)
    }

    /// Finds the static equilibrium under `gravity` (pinned vertices and
    /// colliders hold the body).
    pub fn solve_static(&mut self, gravity: [f64; 3]) -> Result<SolveReport, SolidError> {
        let pairs = self.contacts(0.01);
        self.solve(None, gravity, &pairs).map(|(report, _)| report)
    }

    /// The fluid's pressure on a volume's surface as its step's load, if a
    /// pressure is set ([`Deformable::set_surface_pressure`]).
    fn pressure_load(&self) -> Option<PressureLoad<'_>> {
        let volume = matches!(self.body, Body::Volume { .. });
        (volume && !self.surface_pressure.is_empty()).then(|| PressureLoad {
            points: &self.surface,
            faces: &self.surface_faces,
            pressure: &self.surface_pressure,
            mass: &self.mass,
        })
    }

    /// Answers a sheet's self-collisions at the end `x` of the step
    /// `increment` through its Hessian, as the friction impulses are:
    /// each round gathers the inelastic impulses of the collisions found
    /// along the step and moves the sheet by `H dx = J / h` (through the
    /// factor of its preconditioner, [`Factor::respond`]), so the cloth
    /// around a stopped vertex stops with it instead of stretching away
    /// from it. What is left for the impulses and impact zones of
    /// [`SelfCollision::resolve`] after the step is then small. Whether the
    /// last round found the motion to `x` free of collisions.
    fn answer_self_collisions(
        &self,
        (problem, shares): (&Problem<'_>, &[f64]),
        pattern: &Pattern,
        factor: &mut Option<Factor>,
        Increment { h, start, .. }: Increment<'_>,
        inverse_mass: &[f64],
        (x, reactions): (&mut [[f64; 3]], &mut [Reaction]),
    ) -> Result<bool, SolidError> {
        let Body::Sheet {
            self_collision: Some(self_collision),
            ..
        } = &self.body
        else {
            return Ok(false);
        };
        for _ in 0..ELASTIC_COLLISION_ROUNDS {
            let before: Vec<[f64; 3]> = (0..x.len())
                .map(|i| std::array::from_fn(|a| (x[i][a] - start[i][a]) / h))
                .collect();
            let mut velocities = before.clone();
            let hits = self_collision.impulse_pass(
                start,
                x,
                &mut velocities,
                inverse_mass,
                self.thickness,
            );
            if hits == 0 {
                return Ok(true);
            }
            let forces: Vec<[f64; 3]> = (0..x.len())
                .map(|i| {
                    std::array::from_fn(|a| self.mass[i] * (velocities[i][a] - before[i][a]) / h)
                })
                .collect();
            let dx = problem.respond(x, pattern, factor, &forces)?;
            let impulses: Vec<[f64; 3]> = forces.iter().map(|f| f.map(|c| c * h)).collect();
            self.react_to_response((start, x), &dx, &impulses, h, shares, reactions);
            for (p, d) in x.iter_mut().zip(&dx) {
                for a in 0..3 {
                    p[a] += d[a];
                }
            }
        }
        Ok(false)
    }

    /// Gives the colliders back what moving the step's end by `dx`, the
    /// answer through the step's Hessian to the per-vertex `impulses` (N s),
    /// gave the body beyond those impulses: the Hessian holds the contacts'
    /// penalty stiffness, so the move also changes the penalty's push, by
    /// what the body's momentum shows (`sum m dx / h`, and its angular
    /// momentum `sum m s.cross(dx) / h` about the origin, `s` the start
    /// positions) less the impulses' (their moments taken where the body is,
    /// `x`, as the friction's reaction takes them). Each collider takes its
    /// `shares` of it, as it took of the penalty's reaction. Without this a ball thrown at a free
    /// box with friction 0.5 gave the box 1.6% less momentum than it lost.
    /// A pinned body leaves it to its pins, which hold part of it.
    fn react_to_response(
        &self,
        (start, x): (&[[f64; 3]], &[[f64; 3]]),
        dx: &[[f64; 3]],
        impulses: &[[f64; 3]],
        h: f64,
        shares: &[f64],
        reactions: &mut [Reaction],
    ) {
        if self.pinned.iter().any(|&p| p) {
            return;
        }
        let mut momentum = Vector3::zeros();
        let mut moment = Vector3::zeros();
        for i in 0..dx.len() {
            let moved = self.mass[i] * Vector3::from(dx[i]) / h;
            let impulse = Vector3::from(impulses[i]);
            momentum += moved - impulse;
            moment += Vector3::from(start[i]).cross(&moved) - Vector3::from(x[i]).cross(&impulse);
        }
        for (reaction, &share) in reactions.iter_mut().zip(shares) {
            reaction.impulse -= share * momentum;
            reaction.moment -= share * moment;
        }
    }

    /// The implicit step (`dynamic`) or the equilibrium from the current
    /// positions, with friction and, for a sheet, the answer to its
    /// self-collisions; and whether that answer found the motion to the new
    /// positions free of self-collisions.
    fn solve(
        &mut self,
        dynamic: Option<Increment<'_>>,
        gravity: [f64; 3],
        pairs: &[ContactPair],
    ) -> Result<(SolveReport, bool), SolidError> {
        self.ensure_pattern()?;
        let load = self.mass.iter().fold(0.0f64, |m, &v| m.max(v))
            * gravity.iter().map(|g| g * g).sum::<f64>().sqrt();
        let length = self.typical_length();
        let scale = load.max(1e-6 * self.stiffness() * length * length);
        let (alpha, beta) = self.damping();
        let reacting = pairs
            .iter()
            .any(|p| self.colliders[p.collider as usize].takes_reactions);
        let contacts = Contacts {
            points: &self.surface,
            colliders: &self.colliders,
            pairs,
            thickness: self.thickness,
            smoothing: self.contact_smoothing(),
        };
        let elastic = self.elastic_sets();
        let constraints: [&dyn ElementSet; 1] = [&contacts];
        let problem = Problem {
            mass: &self.mass,
            elastic: &elastic,
            constraints: &constraints,
            gravity,
            pressure: self.pressure_load(),
            dynamic,
            alpha,
            beta,
            scale,
            regularisation: 1e-12 * self.stiffness() * length,
            // A time step ends once a full Newton step moves no vertex a
            // thousandth of an element (the step is still taken; where the
            // iteration converges quadratically what is left is far smaller):
            // 0.03 mm on a torus of 3 cm elements, a hundredth of what it
            // moves in a step at 1.5 m/s. An equilibrium, for validation, and
            // a step touching a body that takes the reactions back are solved
            // to a hundred-thousandth: through the stiff penalty, what is
            // left of the first tolerance would be a force the other body
            // never feels.
            position_tolerance: if dynamic.is_some() && !reacting {
                DYNAMIC_TOLERANCE
            } else {
                TIGHT_TOLERANCE
            } * length,
            iteration_limit: self.newton_iterations,
        };
        let mut x = self.positions.clone();
        let pattern = self
            .pattern
            .as_ref()
            .ok_or_else(|| SolidError::Solver("the sparsity pattern was not built".to_string()))?;
        let free = self.free_vertices();
        if let (Some(increment), Some(_)) = (dynamic, self.newton_iterations) {
            self.start_in_flight(&problem, pattern, increment, &free, &mut x);
        }
        let mut factor = None;
        let report = problem.solve(&mut x, pattern, &mut factor);
        let mut checked = false;
        let mut reactions = vec![Reaction::default(); self.colliders.len()];
        if let (Ok(_), Some(increment @ Increment { h, start, .. })) = (&report, dynamic) {
            contacts.react(&x, h, &mut reactions);
            let shares = penalty_shares(&reactions);
            let inverse_mass = self.inverse_masses();
            let friction = FrictionPass {
                points: &self.surface,
                colliders: &self.colliders,
                thickness: self.thickness,
                smoothing: self.contact_smoothing(),
                inverse_mass: &inverse_mass,
            };
            let mut touches = friction.touches(pairs, h, &x);
            let mut velocities: Vec<[f64; 3]> = (0..x.len())
                .map(|i| std::array::from_fn(|a| (x[i][a] - start[i][a]) / h))
                .collect();
            for _ in 0..FRICTION_ROUNDS {
                if touches.is_empty() {
                    break;
                }
                let impulses = friction.impulses(&mut touches, &x, &velocities);
                // What is left would change no vertex's speed by a tenth of a
                // millimetre per second: not worth another solve.
                let largest = impulses
                    .iter()
                    .zip(&inverse_mass)
                    .map(|(j, w)| w * (j[0] * j[0] + j[1] * j[1] + j[2] * j[2]).sqrt())
                    .fold(0.0, f64::max);
                if largest < SETTLED_SPEED {
                    break;
                }
                let forces: Vec<[f64; 3]> = impulses.iter().map(|j| j.map(|c| c / h)).collect();
                let dx = problem.respond(&x, pattern, &mut factor, &forces)?;
                self.react_to_response((start, &x), &dx, &impulses, h, &shares, &mut reactions);
                for i in 0..x.len() {
                    for a in 0..3 {
                        x[i][a] += dx[i][a];
                        velocities[i][a] += dx[i][a] / h;
                    }
                }
            }
            friction.react(&touches, &x, &mut reactions);
            checked = self.answer_self_collisions(
                (&problem, &shares),
                pattern,
                &mut factor,
                increment,
                &inverse_mass,
                (&mut x, &mut reactions),
            )?;
            // A body whose steps are solved to their tolerance is held out
            // by its penalty: where a hard impact presses points deeper
            // than the tolerance for a moment, the penalty's force, not a
            // push, must stop them (a push there cost the torus a Newton
            // iteration a step).
            if self.newton_iterations.is_some() {
                let pushed = push_out(
                    &self.surface,
                    &self.colliders,
                    &self.mass,
                    &free,
                    start,
                    &mut x,
                    h,
                    problem.position_tolerance,
                    &mut reactions,
                );
                // The motion the self-collision answer checked has changed.
                checked &= pushed == 0;
            }
        }
        for (total, r) in self.reactions.iter_mut().zip(&reactions) {
            total.add_reaction(r);
        }
        self.positions = x;
        report.map(|report| (report, checked))
    }
}
