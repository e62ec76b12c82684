//! Two-way coupling of solids and fluid (Losasso et al. 2006, section VIII,
//! after Guendelman, Selle, Losasso and Fedkiw 2005): how each solid couples,
//! and the forces the coupled pressure ([`meltburn_fluid::SurfacePressure`])
//! presses on the solids' surfaces.
//!
//! A surface triangle with barycentre `c`, area `A` and outward normal `n`
//! takes the force `f = -p(c) A n` (the paper's rule). A rigid body sums them
//! into a force and a torque about its centre of mass. The solids advance
//! their next step with these forces, one step behind the fluid, as the
//! paper staggers them.
//!
//! An elastic volume takes the paper's force on its nodes in two parts. Its
//! resultant and moment, summed over its embedded surface as a rigid body's
//! are, act on its vertices as they would accelerate a rigid body: each
//! vertex `m (F / M + a x r)`, with `a = I^-1 tau`
//! ([`MassProperties::spread`]). What is left of the triangles' forces has
//! no resultant and no moment: it squeezes and dents the body, and it is
//! given as each face's pressure (the mean of its samples,
//! [`surface_load`]) to the body's implicit step, where it presses the
//! faces as they turn with the body
//! ([`meltburn_solid::Deformable::set_surface_pressure`]; under a linear
//! pressure on a cube of 8 x 8 squares a side, within 1.8% of that
//! remainder). Held fixed in
//! direction over the step instead, as the paper's explicit rule holds
//! them, the squeeze spins a body up: its stress turns with it and a dead
//! load does not (an elastic cube at rest in water spun up 1.45 times a
//! step, whatever its stiffness; measured). The fluid and the coupled
//! solve see the rigid part of the volume's motion
//! ([`MassProperties::rigid_part`]). The coupled solve holds the fluid to
//! that motion, and where the fluid moved with the body's deformation as
//! well, the solve's pressure pulls a surface moving outward further out:
//! a soft torus resting in a tank vibrated ever harder and blew up within a
//! second (measured), where with its rigid motion alone it floats up and
//! rights itself. So the pressure deforms a two-way volume and its
//! deformation does not push the fluid; coupled one way, or held in part
//! by pins (whose rigid part would move the clamp), it does.
//!
//! The paper's surfaces have triangles much smaller than a grid cell; a
//! coarse mesh (a box of twelve triangles) does not, and one sample per
//! triangle then misses how the pressure varies across it: the torque of
//! even a linear pressure, whose integrand is quadratic, comes out wrong by
//! the face's second moment, enough to spin a box at rest. So a triangle
//! longer than a cell is split regularly into `k^2` triangles no longer
//! than one, and each of those is sampled at its three edge midpoints (a
//! rule exact for quadratics): for a triangle smaller than a cell this is
//! the barycentre rule to second order, and for a linear pressure the
//! force and torque are exact whatever the mesh. A sample's force goes to
//! the triangle's corners by its barycentric coordinates (a third each,
//! over a triangle under uniform pressure).
//!
//! A sheet has two sides and no volume: a triangle takes `(p_- - p_+) A n`,
//! the pressure read a quarter of a cell to each side of it past the sheet
//! ([`sheet_forces`]). Read from the Neumann projection, one step behind,
//! that force is explicit in the sheet's added mass, and a light sheet in
//! air (0.15 kg/m^2, its added mass several times its own) takes forces
//! that grow threefold each step. So a two-way sheet is also in the coupled
//! solve: the faces it closes there carry a layer of the fluid and the
//! sheet, `rho + sigma / dx`, at the sheet's velocity, and the solve's
//! pressure jump across the layer is what moves the sheet's mass with the
//! fluid's. That velocity is the sheet's own, not less the last forces'
//! effect: a sheet's pins and stretching hold against those forces, and
//! taking them off its velocity made a pinned tent's force grow step by step
//! (measured).

use crate::SceneError;
use nalgebra::{Matrix3, Vector3};

/// How a solid and the fluid act on each other.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Coupling {
    /// The solid moves the fluid and the fluid's pressure moves the solid.
    TwoWay,
    /// The solid moves the fluid and feels nothing of it.
    OneWay,
    /// The fluid does not see the solid.
    None,
}

impl Coupling {
    /// The names a scene spells them with.
    pub const NAMES: [&'static str; 3] = ["two-way", "one-way", "none"];

    /// The mode named `name`, for the solid at `at`.
    pub fn parse(at: &str, name: &str) -> Result<Self, SceneError> {
        match name {
            "two-way" => Ok(Self::TwoWay),
            "one-way" => Ok(Self::OneWay),
            "none" => Ok(Self::None),
            other => Err(SceneError::invalid(
                format!("{at}.coupling"),
                format!(
                    "{other:?} is not a coupling mode: use one of {:?}",
                    Self::NAMES
                ),
            )),
        }
    }

    /// Whether the solid is a boundary of the fluid.
    pub fn moves_fluid(self) -> bool {
        self != Self::None
    }

    /// Whether the fluid's pressure acts on the solid.
    pub fn feels_fluid(self) -> bool {
        self == Self::TwoWay
    }
}

/// The fluid's forces on the solids from the last coupled solve, which the
/// solids' next step applies.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct FluidForces {
    /// Per rigid body: the force, N, then the torque about its centre of
    /// mass, N m.
    pub rigid: Vec<[f64; 6]>,
    /// Per elastic volume, then per sheet: a force per mesh vertex, N.
    pub bodies: Vec<Vec<[f64; 3]>>,
    /// Per elastic volume: the pressure on each face of its surface, Pa
    /// (empty: none), which squeezes it over its next step.
    pub squeeze: Vec<Vec<f64>>,
}

impl FluidForces {
    /// Whether every force is finite.
    pub fn all_finite(&self) -> bool {
        self.rigid.iter().flatten().all(|f| f.is_finite())
            && self
                .bodies
                .iter()
                .flatten()
                .flatten()
                .all(|f| f.is_finite())
            && self.squeeze.iter().flatten().all(|p| p.is_finite())
    }
}

/// Most pieces a triangle's side is split into.
const MAX_SPLIT: usize = 64;

/// The pressure on the triangle `corners` as samples of the module's rule,
/// each given to `sample(point, barycentric coordinates, pressure, A n)`
/// with the sample's share `A n` of the triangle's area and normal (its
/// force is `-p A n`), with triangles split to sides no longer than
/// `spacing` (`A n` is half the cross product of two edges, outward for an
/// outward mesh).
fn triangle_samples(
    corners: [Vector3<f64>; 3],
    spacing: f64,
    pressure: &(impl Fn([f64; 3]) -> f64 + ?Sized),
    mut sample: impl FnMut(Vector3<f64>, [f64; 3], f64, Vector3<f64>),
) {
    let [a, b, c] = corners;
    let area_normal = 0.5 * (b - a).cross(&(c - a));
    let longest = (b - a).norm().max((c - b).norm()).max((a - c).norm());
    let k = if spacing > 0.0 && longest.is_finite() {
        ((longest / spacing).ceil() as usize).clamp(1, MAX_SPLIT)
    } else {
        1
    };
    let share = area_normal / (3 * k * k) as f64;
    let kf = k as f64;
    // A point of the split's lattice, (i, j) steps along b - a and c - a,
    // in barycentric coordinates.
    let lattice = |i: f64, j: f64| [1.0 - (i + j) / kf, i / kf, j / kf];
    let mut midpoints = |p: [(f64, f64); 3]| {
        for (s, t) in [(0, 1), (1, 2), (2, 0)] {
            let (i, j) = (0.5 * (p[s].0 + p[t].0), 0.5 * (p[s].1 + p[t].1));
            let w = lattice(i, j);
            let x = w[0] * a + w[1] * b + w[2] * c;
            sample(x, w, pressure(x.into()), share);
        }
    };
    for i in 0..k {
        for j in 0..k - i {
            let (i, j) = (i as f64, j as f64);
            midpoints([(i, j), (i + 1.0, j), (i, j + 1.0)]);
            if i + j + 2.0 <= kf {
                midpoints([(i + 1.0, j), (i + 1.0, j + 1.0), (i, j + 1.0)]);
            }
        }
    }
}

/// The force, N, and torque about `centre`, N m, of `pressure` on the closed
/// surface (`points`, `triangles`), its triangles split to `spacing`.
pub(crate) fn rigid_force(
    points: &[[f64; 3]],
    triangles: &[[u32; 3]],
    centre: Vector3<f64>,
    spacing: f64,
    pressure: &(impl Fn([f64; 3]) -> f64 + ?Sized),
) -> [f64; 6] {
    surface_load(points, triangles, centre, spacing, pressure).0
}

/// [`rigid_force`]'s force and torque, and the mean of the pressure's
/// samples on each triangle, Pa (an elastic volume's squeeze,
/// [`meltburn_solid::Deformable::set_surface_pressure`]).
pub(crate) fn surface_load(
    points: &[[f64; 3]],
    triangles: &[[u32; 3]],
    centre: Vector3<f64>,
    spacing: f64,
    pressure: &(impl Fn([f64; 3]) -> f64 + ?Sized),
) -> ([f64; 6], Vec<f64>) {
    let (mut force, mut torque) = (Vector3::zeros(), Vector3::zeros());
    let means = triangles
        .iter()
        .map(|t| {
            let corners = t.map(|v| Vector3::from(points[v as usize]));
            let (mut sum, mut count) = (0.0, 0usize);
            triangle_samples(corners, spacing, pressure, |x, _, p, share| {
                let f = -p * share;
                force += f;
                torque += (x - centre).cross(&f);
                sum += p;
                count += 1;
            });
            sum / count.max(1) as f64
        })
        .collect();
    (
        [force.x, force.y, force.z, torque.x, torque.y, torque.z],
        means,
    )
}

/// How far from a sheet, in cells, its pressure is read on either side.
pub(crate) const SHEET_READ_DISTANCE: f64 = 0.25;

/// The fluid's force on each vertex of a sheet of `triangles` over
/// `points`, N (Guendelman et al. 2005): a triangle of area `A` and unit
/// normal `n` takes `(p_- - p_+) A n`, the pressure read a quarter of a
/// cell (`spacing`) to each side by `pressure_seen` (which sees past the
/// sheet only what lies on the side it reads from), sampled as
/// [`triangle_samples`] samples a volume's pressure. Where either side sees
/// no fluid the sample presses nothing: only the difference across the
/// sheet is a force (in a closed domain the pressure's level is arbitrary).
/// A triangle's force is scaled by `fill`, the fraction of it holding
/// material (empty: all of every triangle).
pub(crate) fn sheet_forces(
    points: &[[f64; 3]],
    triangles: &[[u32; 3]],
    fill: &[f64],
    spacing: f64,
    pressure_seen: &(impl Fn([f64; 3]) -> Option<f64> + ?Sized),
) -> Vec<[f64; 3]> {
    let mut forces = vec![[0.0; 3]; points.len()];
    let reach = SHEET_READ_DISTANCE * spacing;
    for (e, t) in triangles.iter().enumerate() {
        // Only the part of a triangle that holds material is pushed, as only
        // it weighs (a sheet in material space, partly burnt).
        let share = fill.get(e).copied().unwrap_or(1.0);
        let corners = t.map(|v| Vector3::from(points[v as usize]));
        let Some(normal) = (corners[1] - corners[0])
            .cross(&(corners[2] - corners[0]))
            .try_normalize(0.0)
        else {
            continue;
        };
        // The pressure on the side the normal points to, less the other's.
        let net = |x: [f64; 3]| {
            let x = Vector3::from(x);
            let side = |s: f64| pressure_seen((x + s * reach * normal).into());
            match (side(1.0), side(-1.0)) {
                (Some(front), Some(back)) => front - back,
                _ => 0.0,
            }
        };
        triangle_samples(corners, spacing, &net, |_, w, p, area_normal| {
            let f = -p * area_normal;
            for (c, &v) in t.iter().enumerate() {
                for a in 0..3 {
                    forces[v as usize][a] += share * w[c] * f[a];
                }
            }
        });
    }
    forces
}

/// The mass, centre of mass and inverse inertia tensor of a body of point
/// masses: what its rigid motion needs.
pub(crate) struct MassProperties<'a> {
    positions: &'a [[f64; 3]],
    masses: &'a [f64],
    mass: f64,
    /// Centre of mass, m.
    pub centre: Vector3<f64>,
    inverse_inertia: Matrix3<f64>,
}

impl<'a> MassProperties<'a> {
    /// Of vertices at `positions` with `masses`, kg.
    pub(crate) fn new(positions: &'a [[f64; 3]], masses: &'a [f64]) -> Self {
        let mass: f64 = masses.iter().sum();
        let centre = if mass > 0.0 {
            positions
                .iter()
                .zip(masses)
                .fold(Vector3::zeros(), |c, (x, &m)| c + m * Vector3::from(*x))
                / mass
        } else {
            Vector3::zeros()
        };
        let inertia = positions
            .iter()
            .zip(masses)
            .fold(Matrix3::zeros(), |i, (x, &m)| {
                let r = Vector3::from(*x) - centre;
                i + m * (Matrix3::identity() * r.norm_squared() - r * r.transpose())
            });
        Self {
            positions,
            masses,
            mass,
            centre,
            inverse_inertia: inertia.try_inverse().unwrap_or_else(Matrix3::zeros),
        }
    }

    /// `V + w x r` at each vertex: the rigid motion with the linear and
    /// angular momentum of `velocities`, `V = P / M`, `w = I^-1 L`.
    pub(crate) fn rigid_part(&self, velocities: &[[f64; 3]]) -> Vec<[f64; 3]> {
        if self.mass <= 0.0 {
            return vec![[0.0; 3]; self.positions.len()];
        }
        let (momentum, angular) = self.positions.iter().zip(self.masses).zip(velocities).fold(
            (Vector3::zeros(), Vector3::zeros()),
            |(p, l), ((x, &m), v)| {
                let mv = m * Vector3::from(*v);
                (p + mv, l + (Vector3::from(*x) - self.centre).cross(&mv))
            },
        );
        self.rigid_field(momentum / self.mass, self.inverse_inertia * angular)
    }

    /// `m (F / M + a x r)` at each vertex, `a = I^-1 tau`: the force
    /// `[F, tau]` (`tau` about the centre of mass) spread as it would
    /// accelerate a rigid body.
    pub(crate) fn spread(&self, force: [f64; 6]) -> Vec<[f64; 3]> {
        if self.mass <= 0.0 {
            return vec![[0.0; 3]; self.positions.len()];
        }
        let linear = Vector3::new(force[0], force[1], force[2]) / self.mass;
        let angular = self.inverse_inertia * Vector3::new(force[3], force[4], force[5]);
        self.rigid_field(linear, angular)
            .into_iter()
            .zip(self.masses)
            .map(|(a, &m)| a.map(|c| m * c))
            .collect()
    }

    fn rigid_field(&self, linear: Vector3<f64>, angular: Vector3<f64>) -> Vec<[f64; 3]> {
        self.positions
            .iter()
            .map(|x| (linear + angular.cross(&(Vector3::from(*x) - self.centre))).into())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A closed box, outward triangles.
    fn cube(lower: [f64; 3], upper: [f64; 3]) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let points: Vec<[f64; 3]> = (0..8)
            .map(|i| {
                std::array::from_fn(|a| {
                    if (i >> a) & 1 == 1 {
                        upper[a]
                    } else {
                        lower[a]
                    }
                })
            })
            .collect();
        // Each face as two triangles, outward (corner bits: x = 1, y = 2, z = 4).
        let quads = [
            [0, 4, 6, 2],
            [1, 3, 7, 5],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 2, 3, 1],
            [4, 5, 7, 6],
        ];
        let triangles = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        (points, triangles)
    }

    /// Archimedes' principle: the hydrostatic pressure `rho g (h - y)` on a
    /// submerged box gives a force up equal to the weight of the water it
    /// displaces, and no torque about its centre, on twelve triangles, split
    /// or not (the edge-midpoint rule is exact for the quadratic integrand
    /// of the torque; one sample per triangle is not).
    #[test]
    fn hydrostatic_pressure_on_a_box_is_the_displaced_weight() {
        let (rho, g, h) = (1000.0, 9.81, 2.0);
        let pressure = |x: [f64; 3]| rho * g * (h - x[1]);
        let (lower, upper) = ([0.1, 0.2, 0.3], [0.5, 0.45, 0.6]);
        let (points, triangles) = cube(lower, upper);
        let volume: f64 = (0..3).map(|a| upper[a] - lower[a]).product();
        let centre = Vector3::from(std::array::from_fn(|a| 0.5 * (lower[a] + upper[a])));
        let weight = rho * g * volume;
        for spacing in [1.0, 0.07, 0.013] {
            let f = rigid_force(&points, &triangles, centre, spacing, &pressure);
            assert!(
                (f[1] - weight).abs() < 1e-9 * weight,
                "lift {} against {weight}",
                f[1]
            );
            for c in [f[0], f[2], f[3], f[4], f[5]] {
                assert!(c.abs() < 1e-9 * weight, "{f:?}");
            }
        }
    }

    /// A force and a torque spread over point masses accelerate them as one
    /// rigid body: the total force and the moment about the centre come back,
    /// and a velocity field that is already rigid is its own rigid part.
    #[test]
    fn a_spread_force_moves_point_masses_as_a_rigid_body() {
        let positions = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 2.0, 0.0],
            [0.0, 0.0, 1.5],
        ];
        let masses = [1.0, 2.0, 0.5, 1.5];
        let body = MassProperties::new(&positions, &masses);
        let load = [0.3, -2.0, 0.7, 0.2, 0.1, -0.4];
        let forces = body.spread(load);
        let total = forces
            .iter()
            .fold(Vector3::zeros(), |t, f| t + Vector3::from(*f));
        let moment = positions
            .iter()
            .zip(&forces)
            .fold(Vector3::zeros(), |t, (x, f)| {
                t + (Vector3::from(*x) - body.centre).cross(&Vector3::from(*f))
            });
        for a in 0..3 {
            assert!((total[a] - load[a]).abs() < 1e-12);
            assert!((moment[a] - load[3 + a]).abs() < 1e-12, "{moment} {load:?}");
        }
        let spin = Vector3::new(0.2, -1.0, 0.5);
        let drift = Vector3::new(1.0, 2.0, 3.0);
        let rigid: Vec<[f64; 3]> = positions
            .iter()
            .map(|x| (drift + spin.cross(&(Vector3::from(*x) - body.centre))).into())
            .collect();
        for (a, b) in body.rigid_part(&rigid).iter().zip(&rigid) {
            for c in 0..3 {
                assert!((a[c] - b[c]).abs() < 1e-12);
            }
        }
    }

    /// A pressure that is not linear (`p = x^2` across the top face of a
    /// unit box): splitting to the grid's spacing converges to the exact
    /// force, `-1/3` down on the top, where one sample per triangle is off.
    #[test]
    fn split_triangles_follow_a_pressure_that_varies_across_them() {
        let (points, triangles) = cube([0.0; 3], [1.0; 3]);
        // Only the top face (y = 1) is pressed.
        let pressure = |x: [f64; 3]| if x[1] > 0.999 { x[0] * x[0] } else { 0.0 };
        let f = rigid_force(&points, &triangles, Vector3::zeros(), 0.05, &pressure);
        assert!((f[1] + 1.0 / 3.0).abs() < 1e-3, "{}", f[1]);
    }

    #[test]
    fn an_unknown_coupling_mode_is_refused_by_name() {
        let e = Coupling::parse("rigids[0]", "twoway")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("rigids[0].coupling") && e.contains("two-way"),
            "{e}"
        );
        assert_eq!(Coupling::parse("x", "one-way").ok(), Some(Coupling::OneWay));
    }

    /// A square sheet across a pressure step, 10 Pa on the side its normal
    /// points to and 3 Pa behind: it takes `-(10 - 3) A n` (Guendelman et
    /// al. 2005), whatever the size of its triangles against the cell, and
    /// nothing where one side sees no fluid.
    #[test]
    fn a_sheet_takes_the_pressure_difference_across_it() {
        let points = [
            [0.0, 0.5, 0.0],
            [0.0, 0.5, 0.4],
            [0.4, 0.5, 0.4],
            [0.4, 0.5, 0.0],
        ];
        let triangles = [[0, 1, 2], [0, 2, 3]];
        // (0, 0, 0.4) x (0.4, 0, 0.4) points up: the normal is +y.
        let step = |x: [f64; 3]| Some(if x[1] > 0.5 { 10.0 } else { 3.0 });
        for spacing in [1.0, 0.05] {
            let forces = sheet_forces(&points, &triangles, &[], spacing, &step);
            let total: Vector3<f64> = forces.iter().map(|f| Vector3::from(*f)).sum();
            let expected = Vector3::new(0.0, -7.0 * 0.16, 0.0);
            assert!((total - expected).norm() < 1e-12, "{total}");
            // Uniform across it: a quarter at each corner of the square's
            // diagonal triangles (a sixth of each triangle's to its corners).
            let shares: Vec<f64> = forces.iter().map(|f| f[1] / expected.y).collect();
            let sum: f64 = shares.iter().sum();
            assert!((sum - 1.0).abs() < 1e-12 && shares.iter().all(|&s| s > 0.1));
        }
        let one_sided = |x: [f64; 3]| (x[1] > 0.5).then_some(10.0);
        let forces = sheet_forces(&points, &triangles, &[], 0.1, &one_sided);
        assert!(forces.iter().flatten().all(|&f| f == 0.0));
    }
}
