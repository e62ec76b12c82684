//! A surrounding fluid's pressure on an elastic volume, as a follower load
//! inside the volume's implicit step (Losasso et al. 2006, section VIII: the
//! pressure on each surface triangle, times its area and normal, pushes the
//! triangle's nodes).
//!
//! With a pressure `p_t` held on each surface triangle `t` over the step, the
//! load's potential is
//!
//! `U(x) = sum_t p_t V_t(x)`, `V_t = (a - c) . ((b - c) x (d - c)) / 6`,
//!
//! the signed volume of the tetrahedron from the body's centre of mass `c(x)`
//! to the triangle `(a, b, d)`. For a uniform pressure `U = p V`, the work
//! the pressure does on the body's volume, and `-dU/da` at each vertex of the
//! closed surface is exactly a third of `p A n` of each face around it. For a
//! pressure that varies, `p_t` is the mean over the cone, which for a linear
//! pressure is its value at the cone's centroid, three quarters of the way
//! from `c` to the face: `p_c + 3/4 (p_f - p_c)` with `p_f` the face's and
//! `p_c` the centre's ([`cone_pressures`]); then `U` is the pressure's
//! integral over the body, `int p dV`, whose variation is the pressure's work
//! on the surface (taking the faces' own pressures instead overweights the
//! squeeze by a third). `U` is unchanged by any rigid
//! motion of the whole body, so its force has no net force and no torque in
//! any configuration: it squeezes and dents the body, and the squeeze turns
//! with the body over the step. The pressure's net force and torque (the
//! buoyancy, the drag) act on the body as on a rigid one, from the barycentre
//! rule evaluated where the pressure was solved for (the coupling's
//! `MassProperties::spread`).
//!
//! Why not hold the triangles' forces fixed over the step (a dead load, the
//! paper's explicit rule): the body's stress carries the squeeze, and stress
//! turns with the body while a dead load does not. A body turning by `theta`
//! over a step then feels a torque of about `theta sum_t p_t A_t |r_t|`
//! along the turn, which feeds the turn: at the default step an elastic cube
//! at rest in water spun up by 1.45 times a step, whatever its stiffness
//! (measured).
//!
//! The load's Hessian is left out of the Newton iteration: against the
//! step's inertia at a vertex, `p h^2 / (rho L^2)` for elements of size `L`,
//! it is about 0.1 under a metre of water with 4 cm elements at 1/240 s,
//! and the iteration converges on the exact residual all the same, a little
//! more slowly.

use crate::contact::SurfacePoint;
use crate::elements::NONE;
use crate::hessian::Pattern;
use nalgebra::Vector3;

/// Each face's cone pressure `p_c + 3/4 (p_f - p_c)` (the module's doc)
/// from the pressures `faces` at the centroids of the faces of the surface
/// (`points`, `faces`) at `x`, with `p_c = sum_t p_f V_t / V`, the pressure
/// at the centre of mass `c` for a linear pressure (there `sum_t V_t (f_t -
/// c) = 0`, `f_t` the face centroids, as `c` is the volume's centroid).
pub(crate) fn cone_pressures(
    points: &[SurfacePoint],
    faces: &[[u32; 3]],
    mass: &[f64],
    x: &[[f64; 3]],
    face_pressures: Vec<f64>,
) -> Vec<f64> {
    if face_pressures.is_empty() {
        return face_pressures;
    }
    let load = PressureLoad {
        points,
        faces,
        pressure: &face_pressures,
        mass,
    };
    let (centre, _) = load.centre(x);
    let volumes: Vec<f64> = faces
        .iter()
        .map(|face| {
            let [a, b, d] = load.corners(face, x, centre);
            a.dot(&b.cross(&d)) / 6.0
        })
        .collect();
    let volume: f64 = volumes.iter().sum();
    let centre_pressure = if volume.abs() > 0.0 {
        volumes
            .iter()
            .zip(&face_pressures)
            .map(|(v, p)| v * p)
            .sum::<f64>()
            / volume
    } else {
        0.0
    };
    face_pressures
        .iter()
        .map(|p| centre_pressure + 0.75 * (p - centre_pressure))
        .collect()
}

/// The pressure on a body's closed surface (`points` embedded in the body's
/// vertices, outward `faces` over them), Pa per face's cone, as the load `U`
/// of the module's doc.
pub(crate) struct PressureLoad<'a> {
    pub points: &'a [SurfacePoint],
    pub faces: &'a [[u32; 3]],
    pub pressure: &'a [f64],
    /// The vertices' lumped masses, kg: the centre of mass is theirs.
    pub mass: &'a [f64],
}

impl PressureLoad<'_> {
    /// The centre of mass of vertices at `x`, and the total mass.
    fn centre(&self, x: &[[f64; 3]]) -> (Vector3<f64>, f64) {
        let total: f64 = self.mass.iter().sum();
        let moment = x
            .iter()
            .zip(self.mass)
            .fold(Vector3::zeros(), |c, (p, &m)| c + m * Vector3::from(*p));
        if total > 0.0 {
            (moment / total, total)
        } else {
            (Vector3::zeros(), 0.0)
        }
    }

    /// The corners of `face` at `x`, less `centre`.
    fn corners(&self, face: &[u32; 3], x: &[[f64; 3]], centre: Vector3<f64>) -> [Vector3<f64>; 3] {
        face.map(|v| self.points[v as usize].position(x) - centre)
    }

    /// `U(x)`, J.
    pub(crate) fn energy(&self, x: &[[f64; 3]]) -> f64 {
        let (centre, _) = self.centre(x);
        self.faces
            .iter()
            .zip(self.pressure)
            .map(|(face, &p)| {
                let [a, b, d] = self.corners(face, x, centre);
                p * a.dot(&b.cross(&d)) / 6.0
            })
            .sum()
    }

    /// `dU/dx` per vertex, N (the load's force is its negative).
    pub(crate) fn gradient(&self, x: &[[f64; 3]]) -> Vec<[f64; 3]> {
        let (centre, total) = self.centre(x);
        let mut out = vec![[0.0; 3]; x.len()];
        // What moving the centre does: minus the corners' sum, a third of
        // each face's `p A n`.
        let mut through_centre = Vector3::zeros();
        for (face, &p) in self.faces.iter().zip(self.pressure) {
            let [a, b, d] = self.corners(face, x, centre);
            let partials = [b.cross(&d), d.cross(&a), a.cross(&b)].map(|g| g * (p / 6.0));
            for (corner, g) in face.iter().zip(partials) {
                through_centre -= g;
                let point = &self.points[*corner as usize];
                for k in 0..4 {
                    let v = point.vertices[k];
                    if v != NONE {
                        for (axis, value) in out[v as usize].iter_mut().enumerate() {
                            *value += point.weights[k] * g[axis];
                        }
                    }
                }
            }
        }
        if total > 0.0 {
            for (row, &m) in out.iter_mut().zip(self.mass) {
                for (axis, value) in row.iter_mut().enumerate() {
                    *value += m / total * through_centre[axis];
                }
            }
        }
        out
    }

    /// Adds `dU/dx` to the compact residual `g` over the free vertices of
    /// `pattern`.
    pub(crate) fn add_gradient(&self, x: &[[f64; 3]], pattern: &Pattern, g: &mut [f64]) {
        for (v, row) in self.gradient(x).iter().enumerate() {
            let compact = pattern.compact(v as u32);
            if compact != NONE {
                for (axis, value) in row.iter().enumerate() {
                    g[3 * compact as usize + axis] += value;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Vector3};

    /// A unit cube's corners and its twelve outward triangles.
    fn cube() -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        meltburn_mesh::primitives::box_surface([0.0; 3], [1.0; 3])
    }

    fn load<'a>(
        points: &'a [SurfacePoint],
        faces: &'a [[u32; 3]],
        pressure: &'a [f64],
        mass: &'a [f64],
    ) -> PressureLoad<'a> {
        PressureLoad {
            points,
            faces,
            pressure,
            mass,
        }
    }

    /// The barycentre rule's force on each vertex: a third of `-p A n` of
    /// each face around it.
    fn barycentre_forces(
        x: &[[f64; 3]],
        faces: &[[u32; 3]],
        pressure: &[f64],
    ) -> Vec<Vector3<f64>> {
        let mut out = vec![Vector3::zeros(); x.len()];
        for (f, &p) in faces.iter().zip(pressure) {
            let [a, b, d] = f.map(|v| Vector3::from(x[v as usize]));
            let area_normal = 0.5 * (b - a).cross(&(d - a));
            for &v in f {
                out[v as usize] -= p * area_normal / 3.0;
            }
        }
        out
    }

    #[test]
    fn a_uniform_pressure_does_the_work_p_v_and_pushes_each_corner_with_a_third_of_p_a_n() {
        // A closed surface under uniform pressure: the work is p V (the
        // divergence theorem) and the force on a vertex is the barycentre
        // rule's, a third of -p A n of each face around it.
        let (x, faces) = cube();
        let points: Vec<_> = (0..8).map(SurfacePoint::vertex).collect();
        let pressure = vec![2500.0; faces.len()];
        let mass = vec![0.3; 8];
        let load = load(&points, &faces, &pressure, &mass);
        assert!((load.energy(&x) - 2500.0).abs() < 1e-9);
        let exact = barycentre_forces(&x, &faces, &pressure);
        for (g, f) in load.gradient(&x).iter().zip(exact) {
            assert!((Vector3::from(*g) + f).norm() < 1e-9, "{g:?} {f}");
        }
    }

    #[test]
    fn a_varying_pressure_neither_moves_nor_turns_the_body_in_any_pose() {
        // U is unchanged by rigid motion, so its force has no resultant and
        // no moment, however the body is turned and moved and however the
        // pressure varies from face to face.
        let (rest, faces) = cube();
        let points: Vec<_> = (0..8).map(SurfacePoint::vertex).collect();
        let pressure: Vec<f64> = (0..faces.len())
            .map(|t| 1000.0 + 370.0 * t as f64)
            .collect();
        let mass: Vec<f64> = (0..8).map(|i| 0.2 + 0.05 * i as f64).collect();
        let load = load(&points, &faces, &pressure, &mass);
        let turn = Rotation3::from_scaled_axis(Vector3::new(0.3, -1.1, 0.7));
        let x: Vec<[f64; 3]> = rest
            .iter()
            .map(|p| (turn * Vector3::from(*p) + Vector3::new(0.4, 2.0, -1.0)).into())
            .collect();
        let g = load.gradient(&x);
        let resultant = g
            .iter()
            .fold(Vector3::zeros(), |s, f| s + Vector3::from(*f));
        let moment = g.iter().zip(&x).fold(Vector3::zeros(), |s, (f, p)| {
            s + Vector3::from(*p).cross(&Vector3::from(*f))
        });
        assert!(resultant.norm() < 1e-9, "{resultant}");
        assert!(moment.norm() < 1e-9, "{moment}");
        assert!((load.energy(&x) - load.energy(&rest)).abs() < 1e-9);
    }

    /// A unit cube's surface with each side split into `n x n` squares, two
    /// outward triangles each, over shared vertices.
    fn split_cube(n: usize) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let mut index = std::collections::HashMap::new();
        let mut x = Vec::new();
        let mut faces = Vec::new();
        let mut vertex = |p: [usize; 3]| -> u32 {
            *index.entry(p).or_insert_with(|| {
                x.push(p.map(|c| c as f64 / n as f64));
                (x.len() - 1) as u32
            })
        };
        for axis in 0..3 {
            for side in [0, n] {
                let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                for i in 0..n {
                    for j in 0..n {
                        let at = |di: usize, dj: usize| {
                            let mut p = [0; 3];
                            p[axis] = side;
                            p[u] = i + di;
                            p[v] = j + dj;
                            p
                        };
                        let q = [at(0, 0), at(1, 0), at(1, 1), at(0, 1)].map(&mut vertex);
                        // (u, v, axis) is right-handed: counter-clockwise
                        // in (u, v) faces +axis, outward on the upper side.
                        let (a, b) = ([q[0], q[1], q[2]], [q[0], q[2], q[3]]);
                        if side == n {
                            faces.extend([a, b]);
                        } else {
                            faces.extend([[a[0], a[2], a[1]], [b[0], b[2], b[1]]]);
                        }
                    }
                }
            }
        }
        (x, faces)
    }

    #[test]
    fn under_a_linear_pressure_the_load_is_the_barycentre_rule_less_its_rigid_part() {
        // What the coupling gives an elastic volume: the barycentre rule's
        // forces (a third of -p A n to each corner, p at the face's
        // centroid) less their resultant and moment spread as over a rigid
        // body, here under a pressure that varies linearly, as a liquid's
        // does with depth. With each cone holding the pressure at its own
        // centroid the load is that remainder to the mesh's resolution;
        // with the faces' own pressures it is a third too strong.
        let (x, faces) = split_cube(8);
        let points: Vec<_> = (0..x.len() as u32).map(SurfacePoint::vertex).collect();
        let mass = vec![0.1; x.len()];
        let pressure = |p: Vector3<f64>| 1000.0 * (0.5 - p.z) + 300.0 * p.y;
        let centroid = |f: &[u32; 3]| {
            f.iter()
                .fold(Vector3::zeros(), |c, &v| c + Vector3::from(x[v as usize]))
                / 3.0
        };
        let on_faces: Vec<f64> = faces.iter().map(|f| pressure(centroid(f))).collect();
        let forces = barycentre_forces(&x, &faces, &on_faces);
        // The rigid part: m (F / M + (I^-1 tau) x r) about the centre.
        let total: f64 = mass.iter().sum();
        let centre = x
            .iter()
            .zip(&mass)
            .fold(Vector3::zeros(), |c, (p, &m)| c + m * Vector3::from(*p))
            / total;
        let r: Vec<Vector3<f64>> = x.iter().map(|p| Vector3::from(*p) - centre).collect();
        let resultant: Vector3<f64> = forces.iter().sum();
        let moment: Vector3<f64> = r.iter().zip(&forces).map(|(r, f)| r.cross(f)).sum();
        let inertia = r
            .iter()
            .zip(&mass)
            .fold(nalgebra::Matrix3::zeros(), |i, (r, &m)| {
                i + m * (nalgebra::Matrix3::identity() * r.norm_squared() - r * r.transpose())
            });
        let turn = inertia
            .try_inverse()
            .unwrap_or_else(nalgebra::Matrix3::zeros)
            * moment;
        let remainder: Vec<Vector3<f64>> = forces
            .iter()
            .zip(&r)
            .zip(&mass)
            .map(|((f, r), &m)| f - m * (resultant / total + turn.cross(r)))
            .collect();
        let error = |cones: Vec<f64>| {
            let load = load(&points, &faces, &cones, &mass);
            let (mut gap, mut size) = (0.0, 0.0);
            for (g, want) in load.gradient(&x).iter().zip(&remainder) {
                gap += (Vector3::from(*g) + want).norm_squared();
                size += want.norm_squared();
            }
            (gap / size).sqrt()
        };
        let with_cones = error(cone_pressures(&points, &faces, &mass, &x, on_faces.clone()));
        let with_faces = error(on_faces);
        println!("load against the remainder: {with_cones:.3} with cones, {with_faces:.3} faces");
        assert!(with_cones < 0.05, "{with_cones}");
        assert!(with_faces > 0.25, "{with_faces}");
    }

    #[test]
    fn the_gradient_is_the_energys_through_embedded_points() {
        // Finite differences of U against dU/dx, with the surface embedded
        // in the vertices (a surface point on an edge, weights 0.3 and 0.7)
        // and the cube squashed out of square.
        let (rest, faces) = cube();
        let mut x = rest.clone();
        x.push([0.5, 0.5, 0.5]);
        let mut points: Vec<_> = (0..8).map(SurfacePoint::vertex).collect();
        points[6] = SurfacePoint::on_edge(6, 8, 0.3);
        for (i, p) in x.iter_mut().enumerate() {
            p[0] += 0.05 * (i as f64).sin();
            p[1] *= 1.0 + 0.1 * (i as f64).cos();
        }
        let pressure: Vec<f64> = (0..faces.len()).map(|t| 800.0 - 61.0 * t as f64).collect();
        let mass = vec![0.25; 9];
        let load = load(&points, &faces, &pressure, &mass);
        let g = load.gradient(&x);
        let h = 1e-6;
        for v in 0..x.len() {
            for a in 0..3 {
                let (mut up, mut down) = (x.clone(), x.clone());
                up[v][a] += h;
                down[v][a] -= h;
                let numeric = (load.energy(&up) - load.energy(&down)) / (2.0 * h);
                assert!(
                    (numeric - g[v][a]).abs() < 1e-5,
                    "{v} {a}: {numeric} {}",
                    g[v][a]
                );
            }
        }
    }
}
