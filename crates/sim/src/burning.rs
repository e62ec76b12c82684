//! Burning shells (Losasso et al. 2006, section VII): each node of a sheet
//! carries a temperature that relaxes toward the air around it,
//!
//! ```text
//! dT/dt = k (T_air - T),
//! ```
//!
//! ignites when it reaches the ignition temperature, and from then on
//! advances a reaction coordinate at one per second, `dY/dt = 1`, until the
//! material there is gone at `Y = burn_time`: its material level set is
//! `phi = Y - burn_time`, burnt where positive. A prescore, where given,
//! marks what can burn: a node outside it never ignites (the paper's
//! Figure 12).
//!
//! The temperature is integrated exactly over a step with the air's
//! temperature held, `T(t + s) = T_air + (T - T_air) e^{-k s}`, so a node in
//! air at `T_air > T_ign` ignites at `s = ln((T_air - T) / (T_air - T_ign)) /
//! k` into the step, found inside it (the authors' code interpolates a
//! forward Euler step linearly to the same end), and burns for the rest of
//! the step.

use crate::spec::BurnSpec;
use crate::{SceneError, options};

/// How a shell burns: the parameters of the module's model, checked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BurnLaw {
    /// The temperature at which a node ignites, K.
    pub ignition_temperature: f64,
    /// `k`: the rate at which a node's temperature relaxes toward the air's, 1/s.
    pub heating: f64,
    /// Seconds from ignition until the material at a node is gone.
    pub burn_time: f64,
    /// The mass of fuel gas made per mass of sheet burnt, in (0, 1].
    pub fuel_yield: f64,
    /// The share of a node's mass left as char once its burn has run its
    /// course, in (0, 1], until the erosion takes it with the node
    /// ([`BurnLaw::thinning`]). 1: the material keeps its mass until it
    /// burns through, as in the paper.
    pub char_fraction: f64,
}

/// One node's burning.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodeBurn {
    /// Its temperature, K.
    pub temperature: f64,
    /// The reaction coordinate `Y`: seconds since it ignited (0 before).
    pub reaction: f64,
    /// When it ignited, s (`None`: not yet).
    pub ignited_at: Option<f64>,
}

impl NodeBurn {
    /// A node at `temperature` that has not ignited.
    pub fn new(temperature: f64) -> Self {
        Self {
            temperature,
            reaction: 0.0,
            ignited_at: None,
        }
    }
}

impl BurnLaw {
    /// The law `spec` describes (at `at` in the scene, such as
    /// `shells[0].burn`; empty for the law alone), checked against the
    /// scene's `ambient` temperature, K: an ignition temperature above it
    /// (else the sheet would be on fire before anything lit it), a positive
    /// heating rate and burn time, and a fuel yield and a char fraction in
    /// (0, 1].
    pub fn parse(at: &str, spec: &BurnSpec, ambient: f64) -> Result<Self, SceneError> {
        let path = |name: &str| options::path(at, name);
        let positive = |name: &str, value: f64, unit: &str| {
            if value.is_finite() && value > 0.0 {
                Ok(value)
            } else {
                Err(SceneError::invalid(
                    path(name),
                    format!("must be a positive number of {unit}, got {value}"),
                ))
            }
        };
        let ignition_temperature =
            positive("ignition_temperature", spec.ignition_temperature, "kelvin")?;
        if ignition_temperature <= ambient {
            return Err(SceneError::invalid(
                path("ignition_temperature"),
                format!(
                    "{ignition_temperature} K is not above the ambient temperature of \
                     {ambient} K: the sheet would be alight before anything lit it; raise it \
                     above the ambient"
                ),
            ));
        }
        let heating = positive("heating", spec.heating, "1/s")?;
        let burn_time = positive("burn_time", spec.burn_time, "seconds")?;
        let fraction = |name: &str, value: f64, meaning: &str| {
            if value.is_finite() && value > 0.0 && value <= 1.0 {
                Ok(value)
            } else {
                Err(SceneError::invalid(
                    path(name),
                    format!("must be in (0, 1], {meaning}, got {value}"),
                ))
            }
        };
        let fuel_yield = fraction(
            "fuel_yield",
            spec.fuel_yield,
            "the fuel made per mass of sheet burnt",
        )?;
        let char_fraction = fraction(
            "char_fraction",
            spec.char_fraction,
            "the share of its mass a burnt node keeps as char until it burns through",
        )?;
        Ok(Self {
            ignition_temperature,
            heating,
            burn_time,
            fuel_yield,
            char_fraction,
        })
    }

    /// Advances `node` over `dt` seconds from time `t` in air at `air`, K;
    /// `can_burn` is false outside the prescore.
    pub fn advance(&self, node: &mut NodeBurn, air: f64, can_burn: bool, t: f64, dt: f64) {
        let start = node.temperature;
        let decay = (-self.heating * dt).exp();
        node.temperature = air + (start - air) * decay;
        if node.ignited_at.is_none() && can_burn {
            let ignite = self.ignition_temperature;
            let into_step = if start >= ignite {
                Some(0.0)
            } else if node.temperature >= ignite {
                // start < ignite <= T(dt) < air: the crossing of the exact curve.
                Some((((air - start) / (air - ignite)).ln() / self.heating).clamp(0.0, dt))
            } else {
                None
            };
            if let Some(s) = into_step {
                node.ignited_at = Some(t + s);
                node.reaction = dt - s;
            }
        } else if node.ignited_at.is_some() {
            node.reaction += dt;
        }
    }

    /// How much a node's material thins, relative to unburnt, as its
    /// reaction coordinate goes from `from` to `to`: `(1 - char_fraction)
    /// (burnt_fraction(to) - burnt_fraction(from))`, so the mass a sheet
    /// in material space loses while it burns follows the trapezoid of the
    /// authors' fuel source (cellulose leaves a few to a few tens of percent
    /// of its mass as char, depending on how it is heated), and what is
    /// left, the char, goes with the erosion at `Y = burn_time`.
    pub fn thinning(&self, from: f64, to: f64) -> f64 {
        (1.0 - self.char_fraction)
            * (burnt_fraction(to, self.burn_time) - burnt_fraction(from, self.burn_time))
    }

    /// Whether the material at `node` is gone: `phi = Y - burn_time > 0`.
    pub fn burnt(&self, node: &NodeBurn) -> bool {
        node.reaction > self.burn_time
    }
}

/// The fraction of a node's material burnt by reaction coordinate `y`, of a
/// burn lasting `burn_time`: the integral of a trapezoid in `Y` that rises
/// over the first quarter of the burn, holds, and falls over the last (the
/// authors' code shapes its fuel source so, with breakpoints 0, 0.5, 1.5
/// and 2 of a burn of 2), normalised to burn it all.
pub fn burnt_fraction(y: f64, burn_time: f64) -> f64 {
    let x = (y / burn_time).clamp(0.0, 1.0);
    // The trapezoid's area is 3/4 of the burn.
    let area = if x < 0.25 {
        2.0 * x * x
    } else if x <= 0.75 {
        0.125 + (x - 0.25)
    } else {
        0.75 - 2.0 * (1.0 - x) * (1.0 - x)
    };
    area / 0.75
}

/// A burning sheet's nodes (one per vertex), under its law.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct SheetBurning {
    pub(crate) law: BurnLaw,
    /// Per vertex: whether it lies inside the prescore (all, without one).
    pub(crate) can_burn: Vec<bool>,
    pub(crate) nodes: Vec<NodeBurn>,
    /// Vertices lit at a time whatever their temperature (the scene's
    /// ignitions), and that time, s.
    pub(crate) ignitions: Vec<(Vec<usize>, f64)>,
}

impl SheetBurning {
    /// The nodes of a sheet of `vertices` at rest, at `ambient` K, able to
    /// burn where `can_burn` says.
    pub(crate) fn new(law: BurnLaw, can_burn: Vec<bool>, ambient: f64) -> Self {
        let nodes = vec![NodeBurn::new(ambient); can_burn.len()];
        Self {
            law,
            can_burn,
            nodes,
            ignitions: Vec::new(),
        }
    }

    /// Advances every node over `dt` from time `t`, node `i` in air at
    /// `air(i)` K; a node an ignition lights within the step (or before it)
    /// and not yet alight is lit then, if it can burn.
    pub(crate) fn advance(&mut self, t: f64, dt: f64, air: impl Fn(usize) -> f64) {
        for (i, (node, &can_burn)) in self.nodes.iter_mut().zip(&self.can_burn).enumerate() {
            self.law.advance(node, air(i), can_burn, t, dt);
        }
        for (vertices, time) in &self.ignitions {
            if *time >= t + dt {
                continue;
            }
            let lit_at = time.max(t);
            for &v in vertices {
                let node = &mut self.nodes[v];
                let sooner = node.ignited_at.is_none_or(|at| at > lit_at);
                if self.can_burn[v] && sooner {
                    node.ignited_at = Some(lit_at);
                    node.reaction = t + dt - lit_at;
                }
            }
        }
    }

    /// The mass of the sheet burnt so far, kg, with `masses` its vertices'.
    pub(crate) fn burnt_mass(&self, masses: &[f64]) -> f64 {
        self.nodes
            .iter()
            .zip(masses)
            .map(|(n, m)| m * burnt_fraction(n.reaction, self.law.burn_time))
            .sum()
    }

    /// Per vertex, the mass it burns over the next `dt` seconds if it burns
    /// on, kg (zero where it is not alight or already burnt through).
    pub(crate) fn burning_over(&self, masses: &[f64], dt: f64) -> Vec<f64> {
        let burn_time = self.law.burn_time;
        self.nodes
            .iter()
            .zip(masses)
            .map(|(n, m)| match n.ignited_at {
                Some(_) => {
                    m * (burnt_fraction(n.reaction + dt, burn_time)
                        - burnt_fraction(n.reaction, burn_time))
                }
                None => 0.0,
            })
            .collect()
    }

    /// Per node `[temperature, Y, ignition time]`, the last `-1` before it
    /// ignites: the checkpoint's and the output's rows.
    pub(crate) fn rows(&self) -> Vec<[f64; 3]> {
        self.nodes
            .iter()
            .map(|n| [n.temperature, n.reaction, n.ignited_at.unwrap_or(-1.0)])
            .collect()
    }

    /// Continues from `rows` as [`SheetBurning::rows`] gave them, checked.
    pub(crate) fn set_rows(&mut self, at: &str, rows: &[[f64; 3]]) -> Result<(), SceneError> {
        if rows.len() != self.nodes.len() {
            return Err(SceneError::invalid(
                at,
                format!(
                    "has {} burning nodes, the sheet has {}",
                    rows.len(),
                    self.nodes.len()
                ),
            ));
        }
        let valid = |r: &[f64; 3]| {
            r.iter().all(|c| c.is_finite()) && r[0] > 0.0 && r[1] >= 0.0 && r[2] >= -1.0
        };
        if !rows.iter().all(valid) {
            return Err(SceneError::invalid(
                at,
                "needs positive temperatures, reaction coordinates of at least 0 and ignition                  times of at least 0 (-1: not lit)",
            ));
        }
        for (node, r) in self.nodes.iter_mut().zip(rows) {
            *node = NodeBurn {
                temperature: r[0],
                reaction: r[1],
                ignited_at: (r[2] >= 0.0).then_some(r[2]),
            };
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law() -> BurnLaw {
        BurnLaw {
            ignition_temperature: 500.0,
            heating: 2.0,
            burn_time: 1.5,
            fuel_yield: 1.0,
            char_fraction: 1.0,
        }
    }

    /// In air held at `T_air > T_ign`, a node from `T0` ignites at
    /// `ln((T_air - T0) / (T_air - T_ign)) / k` (the solution of
    /// `dT/dt = k (T_air - T)`), found inside the step whatever its length,
    /// and its reaction coordinate is then the time since.
    #[test]
    fn a_node_in_hot_air_ignites_when_the_heat_equation_says() {
        let law = law();
        let (t0, air) = (293.0, 900.0);
        let exact = ((air - t0) / (air - law.ignition_temperature)).ln() / law.heating;
        for dt in [0.1, 1.0 / 24.0, 1e-3] {
            let mut node = NodeBurn::new(t0);
            let mut t = 0.0;
            while t < 1.0 {
                law.advance(&mut node, air, true, t, dt);
                t += dt;
            }
            let ignited = node.ignited_at.expect("it ignites");
            assert!((ignited - exact).abs() < 1e-9, "{ignited} against {exact}");
            assert!((node.reaction - (t - exact)).abs() < 1e-9);
            let temperature = air + (t0 - air) * (-law.heating * t).exp();
            assert!((node.temperature - temperature).abs() < 1e-9);
        }
    }

    /// Air below the ignition temperature heats a node toward itself and
    /// never lights it; outside the prescore nothing lights.
    #[test]
    fn cool_air_and_the_prescore_keep_a_node_from_burning() {
        let law = law();
        let mut cool = NodeBurn::new(293.0);
        let mut outside = NodeBurn::new(293.0);
        for step in 0..1000 {
            let t = f64::from(step) * 0.01;
            law.advance(&mut cool, 499.0, true, t, 0.01);
            law.advance(&mut outside, 2000.0, false, t, 0.01);
        }
        assert!(cool.ignited_at.is_none() && cool.temperature < 499.0);
        assert!(outside.ignited_at.is_none() && outside.temperature > 1999.0);
        assert_eq!(outside.reaction, 0.0);
    }

    /// Once lit a node burns on whatever the air does, and its material is
    /// gone `burn_time` after it lit.
    #[test]
    fn a_lit_node_burns_away_after_its_burn_time() {
        let law = law();
        let mut node = NodeBurn::new(600.0);
        law.advance(&mut node, 293.0, true, 2.0, 0.5);
        assert_eq!(node.ignited_at, Some(2.0));
        law.advance(&mut node, 293.0, true, 2.5, 0.5);
        law.advance(&mut node, 293.0, true, 3.0, 0.5);
        assert!(!law.burnt(&node));
        law.advance(&mut node, 293.0, true, 3.5, 0.25);
        assert!(law.burnt(&node), "{node:?}");
    }

    /// The trapezoid's integral runs from nothing to everything, evenly in
    /// its middle half, and is what a fine Riemann sum of the trapezoid gives.
    #[test]
    fn the_burnt_fraction_integrates_the_trapezoid() {
        let t = 2.0;
        assert_eq!(burnt_fraction(0.0, t), 0.0);
        assert!((burnt_fraction(t, t) - 1.0).abs() < 1e-15);
        assert!((burnt_fraction(t / 2.0, t) - 0.5).abs() < 1e-15);
        let n = 100_000;
        let h = t / f64::from(n);
        let mut sum = 0.0;
        for k in 0..n {
            let x = (f64::from(k) + 0.5) * h / t;
            let w = if x < 0.25 {
                x / 0.25
            } else if x <= 0.75 {
                1.0
            } else {
                (1.0 - x) / 0.25
            };
            sum += w * h;
            if k % 10_000 == 9_999 {
                let y = f64::from(k + 1) * h;
                assert!((sum / (0.75 * t) - burnt_fraction(y, t)).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn bad_burning_parameters_are_refused_by_name() {
        let good = BurnSpec {
            ignition_temperature: 500.0,
            heating: 2.0,
            burn_time: 1.5,
            fuel_yield: 0.5,
            char_fraction: 0.2,
            prescore: None,
            ignitions: Vec::new(),
        };
        assert!(BurnLaw::parse("shells[0].burn", &good, 293.0).is_ok());
        let cases = [
            (
                BurnSpec {
                    ignition_temperature: 280.0,
                    ..good.clone()
                },
                "ignition_temperature",
            ),
            (
                BurnSpec {
                    heating: 0.0,
                    ..good.clone()
                },
                "heating",
            ),
            (
                BurnSpec {
                    burn_time: f64::NAN,
                    ..good.clone()
                },
                "burn_time",
            ),
            (
                BurnSpec {
                    fuel_yield: 1.5,
                    ..good.clone()
                },
                "fuel_yield",
            ),
            (
                BurnSpec {
                    fuel_yield: 0.0,
                    ..good.clone()
                },
                "fuel_yield",
            ),
            (
                BurnSpec {
                    char_fraction: 0.0,
                    ..good.clone()
                },
                "char_fraction",
            ),
            (
                BurnSpec {
                    char_fraction: f64::INFINITY,
                    ..good.clone()
                },
                "char_fraction",
            ),
        ];
        for (spec, name) in cases {
            let e = BurnLaw::parse("shells[0].burn", &spec, 293.0)
                .expect_err(name)
                .to_string();
            assert!(e.contains(&format!("shells[0].burn.{name}")), "{e}");
        }
    }
}
