//! Two-way coupling of solids and fluid (Losasso et al. 2006, section VIII,
//! after Guendelman, Selle, Losasso and Fedkiw 2005): how each solid couples,
//! and the forces the coupled pressure ([`meltburn_fluid::SurfacePressure`])
//! presses on the solids' surfaces.
//!
//! A surface triangle with barycentre `c`, area `A` and outward normal `n`
//! takes the force `f = -p(c) A n` (the paper's rule). A rigid body sums them
//! into a force and a torque about its centre of mass; an elastic volume
//! gives a third of each to each corner of its triangle, and each corner, a
//! point embedded in the mesh, shares it among the mesh vertices with its
//! barycentric weights. The solids advance their next step with these
//! forces, one step behind the fluid, as the paper staggers them.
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

use crate::SceneError;
use meltburn_solid::SurfacePoint;
use nalgebra::Vector3;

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
    }
}

/// Most pieces a triangle's side is split into.
const MAX_SPLIT: usize = 64;

/// The pressure force on the triangle `corners` as samples of the module's
/// rule, each given to `sample(point, barycentric coordinates, force)`, with
/// triangles split to sides no longer than `spacing` (`A n` is half the
/// cross product of two edges, outward for an outward mesh).
fn triangle_samples(
    corners: [Vector3<f64>; 3],
    spacing: f64,
    pressure: &(impl Fn([f64; 3]) -> f64 + ?Sized),
    mut sample: impl FnMut(Vector3<f64>, [f64; 3], Vector3<f64>),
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
            sample(x, w, -pressure(x.into()) * share);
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
    let (mut force, mut torque) = (Vector3::zeros(), Vector3::zeros());
    for t in triangles {
        let corners = t.map(|v| Vector3::from(points[v as usize]));
        triangle_samples(corners, spacing, pressure, |x, _, f| {
            force += f;
            torque += (x - centre).cross(&f);
        });
    }
    [force.x, force.y, force.z, torque.x, torque.y, torque.z]
}

/// The force of `pressure` on each of `vertices` mesh vertices, N, through
/// the surface whose corners are the embedded `surface` points at
/// `positions`, with `triangles` over them split to `spacing`.
pub(crate) fn vertex_forces(
    surface: &[SurfacePoint],
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    vertices: usize,
    spacing: f64,
    pressure: &(impl Fn([f64; 3]) -> f64 + ?Sized),
) -> Vec<[f64; 3]> {
    let mut forces = vec![[0.0; 3]; vertices];
    for t in triangles {
        let corners = t.map(|v| Vector3::from(positions[v as usize]));
        let mut on_corners = [Vector3::zeros(); 3];
        triangle_samples(corners, spacing, pressure, |_, w, f| {
            for (corner, weight) in on_corners.iter_mut().zip(w) {
                *corner += weight * f;
            }
        });
        for (&corner, f) in t.iter().zip(on_corners) {
            let point = &surface[corner as usize];
            for (&v, &w) in point.vertices.iter().zip(&point.weights) {
                if let Some(target) = forces.get_mut(v as usize) {
                    for a in 0..3 {
                        target[a] += w * f[a];
                    }
                }
            }
        }
    }
    forces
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
            // The same through the vertices: each corner is a vertex of its own.
            let surface: Vec<SurfacePoint> = (0..8).map(SurfacePoint::vertex).collect();
            let per_vertex = vertex_forces(&surface, &points, &triangles, 8, spacing, &pressure);
            let total: f64 = per_vertex.iter().map(|v| v[1]).sum();
            assert!((total - weight).abs() < 1e-9 * weight);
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
}
