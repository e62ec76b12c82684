//! Backward Euler by Newton's method on the incremental potential (Baraff and
//! Witkin 1998; Martin et al. 2011's variational form), shared by every
//! deformable body: volumes, sheets and the contacts and friction they feel.
//!
//! A step of length `h` finds the positions `x` minimising
//! `|x - x_n - h v_n|^2_M / (2 h^2) + alpha |x - x_n|^2_M / (2 h) + E(x) - M g . x`
//! (`E` the sum of the element energies), with the stiffness-proportional
//! damping force `-beta K (x - x_n) / h` of the elastic elements added to the
//! residual, and, for a volume in a fluid, the potential of the fluid's
//! pressure on its surface ([`crate::pressure_load`]). Each Newton step
//! solves the sparse system of the Hessian with faer's Cholesky
//! factorisation: exactly for an equilibrium, and in a time step by
//! conjugate gradients preconditioned with a single-precision
//! factor, of the Hessian itself for a volume and of a sparser matrix for a
//! sheet ([`crate::hessian::Purpose`]); the sparsity pattern and its
//! symbolic analysis ([`crate::hessian`]) are built once per mesh and
//! reused, and every element's entries go straight to their slots in the
//! matrix.
//!
//! Once the iteration contracts, the last factor is kept for a chord step
//! (the modified Newton method: the new residual against the old Hessian)
//! as long as each such step is under a quarter of the one before; a time
//! step's last iteration, which only confirms convergence, then costs a
//! solve with the kept factor instead of a factorisation. Static solves always
//! refactor, for Newton's quadratic precision.

use crate::SolidError;
use crate::elements::{ElementSet, Gradient, NONE};
use crate::hessian::{Factor, Pattern, Purpose};
use crate::pressure_load::PressureLoad;
use rayon::prelude::*;

/// A backward Euler step being solved: its length, the start positions and
/// `x_n + h v_n`.
#[derive(Clone, Copy)]
pub(crate) struct Increment<'a> {
    pub h: f64,
    pub start: &'a [[f64; 3]],
    pub inertia: &'a [[f64; 3]],
}

/// What one implicit solve did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolveReport {
    /// Newton iterations taken.
    pub iterations: usize,
    /// The final residual force, largest over the vertices, N.
    pub residual: f64,
    /// Self-collisions of a sheet found (and resolved) after the solve.
    pub self_collisions: usize,
}

/// One implicit solve: the lumped masses, the free vertices, the energies.
pub(crate) struct Problem<'a> {
    pub mass: &'a [f64],
    /// The elastic elements (damped by `beta`); their stencils fix the pattern.
    pub elastic: &'a [&'a dyn ElementSet],
    /// Contacts and friction: stencils inside those of the elastic elements.
    pub constraints: &'a [&'a dyn ElementSet],
    pub gravity: [f64; 3],
    /// A surrounding fluid's pressure on a volume's surface, if any.
    pub pressure: Option<PressureLoad<'a>>,
    pub dynamic: Option<Increment<'a>>,
    pub alpha: f64,
    pub beta: f64,
    /// The force scale residuals are judged against, N.
    pub scale: f64,
    /// A tiny diagonal shift that keeps a floppy static system solvable.
    pub regularisation: f64,
    /// A full Newton step that moves no vertex farther than this has
    /// converged, m.
    pub position_tolerance: f64,
    /// A time step ends after this many Newton steps, converged or not
    /// (`None`: it runs to the tolerance).
    pub iteration_limit: Option<usize>,
}

/// The parts a linearisation's elements are split into, each scattered by
/// one task into its own copy of the residual and the Hessian.
const SCATTER_PARTS: usize = 4;

/// `a += b`, entry by entry.
fn add(a: &mut [f64], b: &[f64]) {
    for (x, y) in a.iter_mut().zip(b) {
        *x += y;
    }
}

/// Adds `scale` times an element gradient to the compact residual.
fn scatter_gradient(
    pattern: &Pattern,
    stencil: &[u32; 4],
    g: &Gradient,
    scale: f64,
    out: &mut [f64],
) {
    for k in 0..4 {
        let row = pattern.compact(stencil[k]);
        if row != NONE {
            for a in 0..3 {
                out[3 * row as usize + a] += scale * g[k][a];
            }
        }
    }
}

impl Problem<'_> {
    /// What this solve's Hessians are factored for.
    fn purpose(&self) -> Purpose {
        if self.dynamic.is_some() {
            Purpose::Step
        } else {
            Purpose::Equilibrium
        }
    }

    /// The incremental potential at `x`.
    pub(crate) fn merit(&self, x: &[[f64; 3]], pattern: &Pattern) -> f64 {
        let sets = self.elastic.iter().chain(self.constraints);
        let mut total: f64 = sets
            .map(|set| {
                (0..set.count())
                    .into_par_iter()
                    .map(|e| set.energy(e, x))
                    .sum::<f64>()
            })
            .sum();
        if let Some(load) = &self.pressure {
            total += load.energy(x);
        }
        for (i, p) in x.iter().enumerate() {
            if pattern.compact(i as u32) == NONE {
                continue;
            }
            let m = self.mass[i];
            for a in 0..3 {
                total -= m * self.gravity[a] * p[a];
                if let Some(Increment { h, start, inertia }) = self.dynamic {
                    total += m * (p[a] - inertia[i][a]).powi(2) / (2.0 * h * h)
                        + self.alpha * m * (p[a] - start[i][a]).powi(2) / (2.0 * h);
                }
            }
        }
        total
    }

    /// The residual (gradient plus damping force) over the free vertices,
    /// and, where `hessian` asks for it (exact or projected), the Hessian's
    /// values in the pattern's slots (empty otherwise).
    fn linearise(
        &self,
        x: &[[f64; 3]],
        pattern: &Pattern,
        hessian: Option<bool>,
    ) -> (Vec<f64>, Vec<f64>) {
        let size = 3 * pattern.free();
        let mut g = vec![0.0; size];
        let mut values = vec![
            0.0;
            if hessian.is_some() {
                pattern.value_count()
            } else {
                0
            }
        ];
        let exact = hessian.unwrap_or(true);
        let (stiffness_scale, mass_scale) = match self.dynamic {
            Some(Increment { h, .. }) => (1.0 + self.beta / h, 1.0 / (h * h) + self.alpha / h),
            None => (1.0, 0.0),
        };
        for (i, p) in x.iter().enumerate() {
            let row = pattern.compact(i as u32);
            if row == NONE {
                continue;
            }
            let m = self.mass[i];
            for a in 0..3 {
                let mut value = -m * self.gravity[a];
                if let Some(Increment { h, start, inertia }) = self.dynamic {
                    value += m * (p[a] - inertia[i][a]) / (h * h)
                        + self.alpha * m * (p[a] - start[i][a]) / h;
                }
                let d = 3 * row as usize + a;
                g[d] = value;
                if hessian.is_some()
                    && let Some(s) = pattern.slot(d, d)
                {
                    values[s] += mass_scale * m + self.regularisation;
                }
            }
        }
        let damped = self.dynamic.is_some() && self.beta > 0.0;
        let sets: Vec<(&dyn ElementSet, bool)> = self
            .elastic
            .iter()
            .map(|&set| (set, true))
            .chain(self.constraints.iter().map(|&set| (set, false)))
            .collect();
        // Part `part` of `parts` of every set's elements, scattered into
        // `g` and `values`.
        let scatter = |part: usize, parts: usize, g: &mut [f64], values: &mut [f64]| {
            for (set_index, &(set, elastic)) in sets.iter().enumerate() {
                let count = set.count();
                let stiffness = (hessian.is_some() || (elastic && damped)).then_some(exact);
                for e in part * count / parts..(part + 1) * count / parts {
                    let (grad, k) = match stiffness {
                        Some(exact) => {
                            let (g, k) = set.gradient_and_hessian(e, x, exact);
                            (g, Some(k))
                        }
                        None => (set.gradient(e, x), None),
                    };
                    let stencil = set.stencil(e);
                    scatter_gradient(pattern, &stencil, &grad, 1.0, g);
                    let Some(k) = k else { continue };
                    if let (Some(Increment { h, start, .. }), true) =
                        (self.dynamic, elastic && damped)
                    {
                        let mut damping = [[0.0; 3]; 4];
                        for r in 0..12 {
                            for c in 0..12 {
                                let v = stencil[c / 3];
                                if v != NONE {
                                    let v = v as usize;
                                    damping[r / 3][r % 3] +=
                                        k[r][c] * (x[v][c % 3] - start[v][c % 3]);
                                }
                            }
                        }
                        scatter_gradient(pattern, &stencil, &damping, self.beta / h, g);
                    }
                    if hessian.is_none() {
                        continue;
                    }
                    let (scale, constraint_slots);
                    let slots = if elastic {
                        scale = stiffness_scale;
                        pattern.slots(set_index, e)
                    } else {
                        scale = 1.0;
                        constraint_slots = pattern.element_slots(&stencil);
                        &constraint_slots
                    };
                    Pattern::add_element(slots, &k, scale, values);
                }
            }
        };
        // Each of a fixed number of parts (so that the sums do not depend on
        // the threads) scatters its share of the elements into its own copy
        // of the residual and the Hessian, and the copies are summed in
        // order: no element's 12 x 12 block is stored between computing it
        // and adding it in.
        let value_count = values.len();
        let ((), others) = rayon::join(
            || scatter(0, SCATTER_PARTS, &mut g, &mut values),
            || {
                (1..SCATTER_PARTS)
                    .into_par_iter()
                    .map(|part| {
                        let mut own = (vec![0.0; size], vec![0.0; value_count]);
                        scatter(part, SCATTER_PARTS, &mut own.0, &mut own.1);
                        own
                    })
                    .collect::<Vec<_>>()
            },
        );
        for (other_g, other_values) in &others {
            add(&mut g, other_g);
            add(&mut values, other_values);
        }
        if let Some(load) = &self.pressure {
            load.add_gradient(x, pattern, &mut g);
        }
        (g, values)
    }

    /// The largest fraction of the move `direction` from `x` that turns no
    /// elastic element inside out.
    fn inversion_free_fraction(&self, x: &[[f64; 3]], direction: &[[f64; 3]]) -> f64 {
        smallest_fraction(self.elastic, |set, e| {
            set.inversion_free_fraction(e, x, direction)
        })
    }

    /// The largest fraction of the move `direction` from `x` that carries no
    /// contact point through its collider.
    fn crossing_free_fraction(&self, x: &[[f64; 3]], direction: &[[f64; 3]]) -> f64 {
        smallest_fraction(self.constraints, |set, e| {
            set.crossing_free_fraction(e, x, direction)
        })
    }

    /// Minimises the potential from `x`, in place.
    /// The factor of the last Hessian factored is left in `last_factor`.
    pub(crate) fn solve(
        &self,
        x: &mut Vec<[f64; 3]>,
        pattern: &Pattern,
        last_factor: &mut Option<Factor>,
    ) -> Result<SolveReport, SolidError> {
        let tolerance = 1e-8 * self.scale;
        let mut report = SolveReport {
            iterations: 0,
            residual: f64::INFINITY,
            self_collisions: 0,
        };
        let mut last_move = f64::INFINITY;
        // The exact Hessian converges quadratically; where it is not positive
        // definite (far from rest, a compressed sheet) the projected one takes
        // one step and the exact one is tried again, up to a few failures.
        let mut failures = 0;
        let mut retry_projected = false;
        // The factor of this solve's last Hessian, and whether a chord step
        // (with that factor, on the current residual) may be tried.
        let mut factor: Option<Factor> = None;
        let mut chord_allowed = false;
        let mut blocked = false;
        let mut merit = self.merit(x, pattern);
        let damped = self.dynamic.is_some() && self.beta > 0.0;
        let iteration_limit = self.iteration_limit.filter(|_| self.dynamic.is_some());
        let mut steps_accepted = 0;
        for iteration in 0..MAX_NEWTON_ITERATIONS {
            // After a few failures the exact Hessian is tried again every
            // few iterations: the projected one converges only linearly,
            // and the state that defeated the exact one may have passed.
            let exact = !retry_projected && (failures < 3 || iteration % RETRY_EXACT == 0);
            retry_projected = false;
            // Unless a chord step may be tried, this iteration factors a
            // new Hessian: it is assembled in the same pass as the residual,
            // where that leaves the residual as it is (the damping force
            // takes the exact stiffness, not its projection).
            let assemble_now = !(chord_allowed && factor.is_some()) && (exact || !damped);
            let (g, mut values) = self.linearise(x, pattern, assemble_now.then_some(exact));
            let residual = g
                .chunks_exact(3)
                .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
                .fold(0.0, f64::max);
            report = SolveReport {
                iterations: iteration,
                residual,
                self_collisions: 0,
            };
            if residual <= tolerance {
                break;
            }
            // Near the solution the last factor still models the Hessian
            // well: its step costs a solve with it, not a
            // factorisation, and it ends the solve once it moves nothing.
            let chord = factor
                .as_ref()
                .filter(|_| chord_allowed)
                .and_then(|f| f.solve(pattern, &g).ok())
                .filter(|step| {
                    let moved = largest_move(step);
                    moved <= CHORD_CONTRACTION * last_move || moved <= self.position_tolerance
                });
            let is_chord = chord.is_some();
            let step = match chord {
                Some(step) => step,
                None => {
                    if !assemble_now {
                        values = self.linearise(x, pattern, Some(exact)).1;
                    }
                    let factored = Factor::new(pattern, values, self.purpose())
                        .and_then(|f| f.solve(pattern, &g).map(|step| (f, step)));
                    match factored {
                        Ok((f, step)) => {
                            factor = Some(f);
                            step
                        }
                        Err(_) if exact => {
                            failures += 1;
                            retry_projected = true;
                            continue;
                        }
                        Err(e) => return Err(e),
                    }
                }
            };
            let full_move = largest_move(&step);
            // An element already nearly flat along the last step would hold
            // every other vertex still: the invertible model lets it pass
            // through this time, and its energy brings it back.
            let let_through = blocked;
            let Some(fraction) =
                self.line_search(x, &mut merit, pattern, &step, let_through, &mut blocked)
            else {
                if is_chord {
                    chord_allowed = false;
                    continue;
                }
                if exact {
                    failures += 1;
                    retry_projected = true;
                    continue;
                }
                break;
            };
            last_move = fraction * full_move;
            steps_accepted += 1;
            if fraction == 1.0 && full_move <= self.position_tolerance {
                *last_factor = factor;
                return Ok(report);
            }
            if iteration_limit.is_some_and(|limit| steps_accepted >= limit) {
                report.iterations = iteration + 1;
                *last_factor = factor;
                return Ok(report);
            }
            chord_allowed = fraction == 1.0
                && self.dynamic.is_some()
                && (pattern.chord_steps_pay()
                    || last_move <= FINAL_CHORD * self.position_tolerance);
            // An exact step the energy had to cut short is a poor model (an
            // element near collapse makes it nearly singular): the projected
            // Hessian takes the next step.
            if !is_chord && exact && fraction < 1.0 {
                failures += 1;
                retry_projected = true;
            }
        }
        *last_factor = factor;
        if report.residual <= tolerance {
            return Ok(report);
        }
        // The definiteness projection makes Newton's method converge linearly
        // near rest; a residual a millionth of the load is an equilibrium.
        if report.residual.is_finite() && report.residual <= 1e-6 * self.scale {
            return Ok(report);
        }
        // Linear convergence that has slowed below a thousandth of an element
        // per iteration (a sheet folding onto an obstacle) has stopped where
        // nothing shows any more.
        if report.residual.is_finite() && last_move <= STALLED * self.position_tolerance {
            return Ok(report);
        }
        Err(SolidError::Solver(format!(
            "Newton's method left a residual force of {:e} N after {} iterations",
            report.residual, report.iterations
        )))
    }

    /// Backtracks along `-step` from `x` on the incremental potential, moving
    /// `x` to the first point that lowers it (`merit`, the potential at
    /// `x`, follows it); the fraction of the step taken, or `None` when none
    /// does. The residual's norm is no guide: a bent beam's linear solution
    /// leaves large axial residuals that the next step removes. Unless
    /// `let_through`, no element turns inside out along the step; `blocked`
    /// is set when one nearly flat already held the step to a sliver. No
    /// contact point passes through its collider along the step, blocked or
    /// not.
    fn line_search(
        &self,
        x: &mut Vec<[f64; 3]>,
        merit: &mut f64,
        pattern: &Pattern,
        step: &[f64],
        let_through: bool,
        blocked: &mut bool,
    ) -> Option<f64> {
        let energy = *merit;
        // No element may turn inside out along the step: the penalty of a
        // contact would otherwise push a layer of elements through itself
        // rather than compress it.
        let direction: Vec<[f64; 3]> = (0..x.len())
            .map(|i| {
                let row = pattern.compact(i as u32);
                if row == NONE {
                    [0.0; 3]
                } else {
                    std::array::from_fn(|a| -step[3 * row as usize + a])
                }
            })
            .collect();
        let safe = if let_through {
            1.0
        } else {
            self.inversion_free_fraction(x, &direction)
        };
        *blocked = safe < BLOCKING;
        // Not even a blocked element lets a point through a collider.
        let safe = safe.min(self.crossing_free_fraction(x, &direction));
        let mut fraction = if safe < 1.0 { 0.9 * safe } else { 1.0 };
        for _ in 0..12 {
            let trial: Vec<[f64; 3]> = x
                .iter()
                .zip(&direction)
                .map(|(p, d)| std::array::from_fn(|a| p[a] + fraction * d[a]))
                .collect();
            let trial_energy = self.merit(&trial, pattern);
            let converged = fraction == 1.0 && largest_move(step) <= self.position_tolerance;
            // A step below the position tolerance has converged to round-off
            // in the energy.
            if trial_energy <= energy + 1e-12 * energy.abs() || fraction < 1e-3 || converged {
                *x = trial;
                *merit = trial_energy;
                return Some(fraction);
            }
            fraction *= 0.5;
        }
        None
    }
}

/// Newton iterations a solve takes at most.
pub(crate) const MAX_NEWTON_ITERATIONS: usize = 100;

/// Once the exact Hessian has failed a few times it is tried every this
/// many iterations.
const RETRY_EXACT: usize = 4;

/// A step that an element lets go no further than this fraction without
/// turning inside out is blocked: the next may turn it.
const BLOCKING: f64 = 1e-2;

/// A chord step (with the last factor) is taken when it moves the vertices
/// at most this fraction of the step before it: the iteration is then
/// contracting fast enough to need no new factorisation.
const CHORD_CONTRACTION: f64 = 0.25;

/// Where chord steps do not pay at every iteration (see
/// [`Pattern::chord_steps_pay`]), one is still tried once a full step has
/// moved no vertex more than this many times the position tolerance: the
/// next step is then usually the last, which only confirms convergence, and
/// the last factor does that as well as a new one.
const FINAL_CHORD: f64 = 3.0;

impl Problem<'_> {
    /// How the step's end `x` moves under the extra forces `forces` (per
    /// vertex, N), to first order: `H dx = f` with the step's Hessian `H`
    /// (inertia, elasticity and contact together), factored as `factor` at
    /// the solve's last iterate, or afresh (projected) when there is none;
    /// a sheet answers through its preconditioner ([`Factor::respond`]).
    /// Impulses applied after a solve go through this, so the body answers
    /// them elastically within the step instead of at the vertices alone.
    pub(crate) fn respond(
        &self,
        x: &[[f64; 3]],
        pattern: &Pattern,
        factor: &mut Option<Factor>,
        forces: &[[f64; 3]],
    ) -> Result<Vec<[f64; 3]>, SolidError> {
        if factor.is_none() {
            let (_, values) = self.linearise(x, pattern, Some(false));
            *factor = Some(Factor::new(pattern, values, self.purpose())?);
        }
        let mut rhs = vec![0.0; 3 * pattern.free()];
        for (i, f) in forces.iter().enumerate() {
            let row = pattern.compact(i as u32);
            if row != NONE {
                rhs[3 * row as usize..3 * row as usize + 3].copy_from_slice(f);
            }
        }
        let dx = factor
            .as_ref()
            .map(|f| f.respond(pattern, &rhs))
            .unwrap_or_default();
        Ok((0..x.len())
            .map(|i| {
                let row = pattern.compact(i as u32);
                if row == NONE {
                    [0.0; 3]
                } else {
                    std::array::from_fn(|a| dx[3 * row as usize + a])
                }
            })
            .collect())
    }
}

/// Iterations moving vertices less than this many position tolerances end
/// a solve that has run out of iterations.
const STALLED: f64 = 100.0;

/// The smallest of `fraction(set, e)` over every element `e` of the sets,
/// and 1.
fn smallest_fraction(
    sets: &[&dyn ElementSet],
    fraction: impl Fn(&dyn ElementSet, usize) -> f64 + Sync,
) -> f64 {
    sets.iter()
        .map(|&set| {
            (0..set.count())
                .into_par_iter()
                .map(|e| fraction(set, e))
                .reduce(|| 1.0, f64::min)
        })
        .fold(1.0, f64::min)
}

/// The largest vertex displacement of a Newton step.
fn largest_move(step: &[f64]) -> f64 {
    step.chunks_exact(3)
        .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
        .fold(0.0, f64::max)
}
