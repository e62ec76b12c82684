//! Sheets on a material-space red-green triangle mesh (Losasso et al. 2006,
//! sections III and VII): the BCS lattice of the sheet's flat rest shape,
//! refined toward where it burns, is placed in space by a chart, and the
//! triangles holding material are simulated as cloth.
//!
//! As for volumes ([`crate::embedded`]), vertex data are indexed by the
//! mesh's own stable vertex ids; a vertex remeshing creates is the midpoint
//! of a material edge and takes the mean position and velocity of its ends,
//! exact for any affine motion of the edge (on a bent sheet it is then
//! lifted off the chord onto the surface, see [`SheetChart::normal_at`]). A
//! triangle's mass is its material's alone, `s rho_A A f` with `f` the
//! fraction of it where the level set is negative and `s` how dense that
//! material still is (the mean of its corners' densities relative to the
//! cloth's: a sheet burning to a char lighter than itself thins), a third
//! to each corner: a burnt triangle weighs nothing and goes, a half-burnt
//! one weighs half.

use crate::{Cloth, Deformable, SolidError};
use meltburn_mesh::boundary::{material_elements, negative_fraction};
use meltburn_mesh::{RedGreenMesh, Remesh};
use nalgebra::Vector3;

/// How a sheet's material plane sits in space at rest: flat,
/// `x = origin + u a_u + v a_v` for material point `(u, v)`, or bent about
/// an axis along `a_v` to a cylinder of radius `R` toward `n = a_u x a_v`,
/// tangent to the plane along the line `u = c`,
///
/// ```text
/// x = origin + (c + R sin((u - c) / R)) a_u + R (1 - cos((u - c) / R)) n + v a_v,
/// ```
///
/// with `a_u` and `a_v` orthonormal. Either way the chart is an isometry:
/// lengths and areas on the sheet are those of material space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SheetChart {
    origin: [f64; 3],
    axes: [[f64; 3]; 2],
    /// The bend's radius and the line `u = c` where it touches the plane.
    bend: Option<(f64, f64)>,
}

impl SheetChart {
    /// The chart with material origin at `origin` and material axes `axes`
    /// (orthonormal within 1e-9; refused otherwise).
    pub fn new(origin: [f64; 3], axes: [[f64; 3]; 2]) -> Result<Self, SolidError> {
        let [u, v] = axes.map(Vector3::from);
        let orthonormal = (u.norm() - 1.0).abs() < 1e-9
            && (v.norm() - 1.0).abs() < 1e-9
            && u.dot(&v).abs() < 1e-9;
        if !(orthonormal && origin.iter().all(|c| c.is_finite())) {
            return Err(SolidError::Parameter {
                parameter: "chart",
                value: u.dot(&v),
                requirement: "a sheet's material axes must be orthonormal and its origin finite \
                              (value: the axes' dot product)",
            });
        }
        Ok(Self {
            origin,
            axes,
            bend: None,
        })
    }

    /// This chart bent to a cylinder of `radius` (m; positive and finite)
    /// about an axis along `a_v`, touching the plane along `u = about`.
    pub fn bent(self, radius: f64, about: f64) -> Result<Self, SolidError> {
        if !(radius.is_finite() && radius > 0.0 && about.is_finite()) {
            return Err(SolidError::Parameter {
                parameter: "radius",
                value: radius,
                requirement: "a bent sheet's radius must be a positive length",
            });
        }
        Ok(Self {
            bend: Some((radius, about)),
            ..self
        })
    }

    /// The rest position of material point `p`.
    pub fn place(&self, p: [f64; 2]) -> [f64; 3] {
        let (along, out) = match self.bend {
            None => (p[0], 0.0),
            Some((r, c)) => {
                let angle = (p[0] - c) / r;
                (c + r * angle.sin(), r * (1.0 - angle.cos()))
            }
        };
        let n = self.normal();
        std::array::from_fn(|d| {
            self.origin[d] + along * self.axes[0][d] + out * n[d] + p[1] * self.axes[1][d]
        })
    }

    /// The unit normal `a_u x a_v` of the material plane (the sheet's at
    /// `u = c`, where a bent sheet bends toward it).
    pub fn normal(&self) -> [f64; 3] {
        let [u, v] = self.axes.map(Vector3::from);
        u.cross(&v).into()
    }

    /// The sheet's unit normal at rest at material point `p`, on the side of
    /// [`SheetChart::normal`]: `x_u x x_v`, which for the bent chart is
    /// `cos(theta) n - sin(theta) a_u` with `theta = (u - c) / R`.
    pub fn normal_at(&self, p: [f64; 2]) -> [f64; 3] {
        let n = self.normal();
        match self.bend {
            None => n,
            Some((r, c)) => {
                let theta = (p[0] - c) / r;
                std::array::from_fn(|d| theta.cos() * n[d] - theta.sin() * self.axes[0][d])
            }
        }
    }

    /// Whether the chart is a plane (not bent).
    pub fn is_flat(&self) -> bool {
        self.bend.is_none()
    }
}

fn rest_positions(mesh: &RedGreenMesh<2>, chart: &SheetChart) -> Vec<[f64; 3]> {
    (0..mesh.vertex_capacity() as u32)
        .map(|v| chart.place(mesh.position(v)))
        .collect()
}

/// The triangles holding material (positively oriented in material space,
/// so all facing the chart's normal), the fraction of each that does, and
/// the mean of its corners' `density` (per vertex id, relative to the
/// cloth's; empty or short: 1).
fn material_triangles(
    mesh: &RedGreenMesh<2>,
    density: &[f64],
) -> (Vec<[u32; 3]>, Vec<f64>, Vec<f64>) {
    let phi = mesh.phi();
    let density_at = |v: u32| density.get(v as usize).copied().unwrap_or(1.0);
    let mut triangles = Vec::new();
    let mut fill = Vec::new();
    let mut scale = Vec::new();
    for e in material_elements::<2>(mesh) {
        let s = mesh.elements()[e as usize];
        triangles.push([s[0], s[1], s[2]]);
        fill.push(negative_fraction::<2>(
            &s.map(|v| phi.get(v as usize).copied().unwrap_or(0.0)),
        ));
        scale.push(s[..3].iter().map(|&v| density_at(v)).sum::<f64>() / 3.0);
    }
    (triangles, fill, scale)
}

impl Deformable {
    /// The sheet of the material of `mesh` placed by `chart`, at rest.
    pub fn sheet_from_material(
        mesh: &RedGreenMesh<2>,
        chart: &SheetChart,
        material: Cloth,
    ) -> Result<Self, SolidError> {
        let rest = rest_positions(mesh, chart);
        let (triangles, fill, scale) = material_triangles(mesh, &[]);
        if triangles.is_empty() {
            return Err(SolidError::Parameter {
                parameter: "sheet",
                value: 0.0,
                requirement: "a sheet's material space must hold material",
            });
        }
        let mut body = Self::sheet(rest.clone(), triangles.clone(), material)?;
        body.set_triangles(&rest, triangles, fill, scale)?;
        Ok(body)
    }

    /// Takes `mesh` as it now is (a burning sheet restored from a
    /// checkpoint): one entry per vertex id, the triangles holding material
    /// and their masses afresh, with `density` per vertex id relative to the
    /// cloth's (empty: 1). Positions and velocities are the caller's.
    pub fn rebuild_sheet_on(
        &mut self,
        mesh: &RedGreenMesh<2>,
        chart: &SheetChart,
        density: &[f64],
    ) -> Result<(), SolidError> {
        self.resize(mesh.vertex_capacity());
        let (triangles, fill, scale) = material_triangles(mesh, density);
        self.set_triangles(&rest_positions(mesh, chart), triangles, fill, scale)
    }

    /// Follows a sheet's `mesh` after it changed by `remesh`, or after its
    /// level set did (an empty `remesh`): new vertices take the mean
    /// position and velocity of the edge they bisect, in creation order,
    /// free (the caller pins what it holds), and on a bent sheet are lifted
    /// onto its surface ([`Deformable::lift_off_chords`]). Freed vertices
    /// stop, unpinned. The triangles holding material and their masses are
    /// taken afresh, with `density` per vertex id relative to the cloth's
    /// (empty: 1).
    pub fn follow_sheet_remesh(
        &mut self,
        mesh: &RedGreenMesh<2>,
        chart: &SheetChart,
        remesh: &Remesh,
        density: &[f64],
    ) -> Result<(), SolidError> {
        let normals = (!chart.is_flat() && !remesh.born.is_empty()).then(|| {
            let rest = rest_positions(mesh, chart);
            (
                self.vertex_normals(&self.positions),
                self.vertex_normals(&rest),
            )
        });
        self.follow_vertices(mesh.vertex_capacity(), remesh);
        if let Some(normals) = normals {
            self.lift_off_chords(mesh, chart, remesh, normals);
        }
        let (triangles, fill, scale) = material_triangles(mesh, density);
        self.set_triangles(&rest_positions(mesh, chart), triangles, fill, scale)
    }

    /// Per vertex, the sum of its triangles' area vectors with vertices at
    /// `x` (zero for a vertex no triangle uses).
    fn vertex_normals(&self, x: &[[f64; 3]]) -> Vec<Vector3<f64>> {
        let mut normals = vec![Vector3::zeros(); x.len()];
        for t in self.triangles() {
            let [a, b, c] = t.map(|v| Vector3::from(x[v as usize]));
            let area = (b - a).cross(&(c - a));
            for &v in t {
                normals[v as usize] += area;
            }
        }
        normals
    }

    /// Places each vertex `remesh` made at the middle of its edge's chord
    /// plus the chord's offset from the bent rest surface, `delta =
    /// X(m) - (X_a + X_b) / 2` (about `h^2 / 8R` along the rest normal for
    /// an edge of length `h` across a bend of radius `R`), turned as the
    /// sheet has turned there: by the least rotation taking its normal at
    /// rest to its normal now, each the mean of the edge's ends' (`normals`,
    /// now and at rest, from before the remesh, passed on to the new
    /// vertices in creation order). A sheet at rest keeps its rest shape
    /// through a remesh; a moved one has its new vertices on its surface to
    /// second order, whatever way it has turned.
    fn lift_off_chords(
        &mut self,
        mesh: &RedGreenMesh<2>,
        chart: &SheetChart,
        remesh: &Remesh,
        (mut now, mut rest): (Vec<Vector3<f64>>, Vec<Vector3<f64>>),
    ) {
        let count = self.positions.len();
        now.resize(count, Vector3::zeros());
        rest.resize(count, Vector3::zeros());
        let unit = |n: Vector3<f64>| n.try_normalize(0.0).unwrap_or_else(Vector3::zeros);
        for &(v, [a, b]) in &remesh.born {
            let (v, a, b) = (v as usize, a as usize, b as usize);
            now[v] = unit(now[a]) + unit(now[b]);
            rest[v] = unit(rest[a]) + unit(rest[b]);
            let [xa, xb, xm] =
                [a, b, v].map(|i| Vector3::from(chart.place(mesh.position(i as u32))));
            let delta = xm - 0.5 * (xa + xb);
            let turned = match (rest[v].try_normalize(1e-12), now[v].try_normalize(1e-12)) {
                (Some(from), Some(to)) => {
                    match nalgebra::UnitQuaternion::rotation_between(&from, &to) {
                        Some(turn) => turn * delta,
                        // Turned right over: the offset flips with the normal.
                        None => -delta,
                    }
                }
                // A vertex no triangle held: it carries no mass, and stays.
                _ => continue,
            };
            // From its ends as they now are: those made before it are lifted.
            let (pa, pb) = (self.positions[a], self.positions[b]);
            self.positions[v] = std::array::from_fn(|d| 0.5 * (pa[d] + pb[d]) + turned[d]);
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

    use super::*;
    use meltburn_mesh::{Lattice, NewValues};

    fn paper() -> Cloth {
        Cloth {
            youngs_modulus: 1e6,
            poisson_ratio: 0.3,
            thickness: 1e-3,
            density: 500.0,
            bending_stiffness: None,
            mass_damping: 0.0,
            stiffness_damping: 0.0,
            compression: 0.01,
        }
    }

    /// A 0.4 x 0.2 m sheet in the plane z = 0.5, on a lattice of 0.1 m.
    fn sheet(phi: &(dyn Fn([f64; 2]) -> f64 + Sync)) -> (RedGreenMesh<2>, SheetChart) {
        let lattice = Lattice::new([0.0, 0.0], 0.1, [4, 2], 2).unwrap();
        let mesh = RedGreenMesh::new(lattice, phi);
        let chart = SheetChart::new([1.0, 2.0, 0.5], [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]).unwrap();
        (mesh, chart)
    }

    #[test]
    fn a_sheet_weighs_the_material_its_level_set_holds() {
        // Everything left of u = 0.25 is material: the left quarter of the
        // third column of squares is cut through its triangles.
        let cut = |p: [f64; 2]| p[0] - 0.25;
        let (mesh, chart) = sheet(&cut);
        let body = Deformable::sheet_from_material(&mesh, &chart, paper()).unwrap();
        let mass: f64 = body.masses().iter().sum();
        let expected = 0.25 * 0.2 * paper().areal_density();
        assert!(
            (mass - expected).abs() < 1e-12 * expected,
            "{mass} against {expected}"
        );
        // Rest positions are placed by the chart.
        let v = mesh.vertex_at([0, 0]).unwrap() as usize;
        assert_eq!(body.positions[v], [1.0, 2.0, 0.5]);
        let normal = chart.normal();
        for t in body.triangles() {
            let [a, b, c] = t.map(|v| Vector3::from(body.positions[v as usize]));
            assert!((b - a).cross(&(c - a)).dot(&Vector3::from(normal)) > 0.0);
        }
    }

    #[test]
    fn refining_a_moving_sheet_keeps_its_momentum_and_mass() {
        let whole = |_: [f64; 2]| -1.0;
        let (mut mesh, chart) = sheet(&whole);
        let mut body = Deformable::sheet_from_material(&mesh, &chart, paper()).unwrap();
        // A rigid motion: translation plus a spin about z.
        for (x, v) in body.positions.iter().zip(body.velocities.iter_mut()) {
            *v = [0.3 - 2.0 * (x[1] - 2.1), 2.0 * (x[0] - 1.2) - 0.1, 0.05];
        }
        let momentum = |b: &Deformable| -> Vector3<f64> {
            b.masses()
                .iter()
                .zip(&b.velocities)
                .map(|(m, v)| *m * Vector3::from(*v))
                .sum()
        };
        let (before, mass) = (momentum(&body), body.masses().iter().sum::<f64>());
        let refine = |c: &meltburn_mesh::Candidate<2>| c.positions[0][0] < 0.2;
        let remesh = mesh.adapt(&refine, NewValues::Interpolated);
        assert!(!remesh.born.is_empty());
        body.follow_sheet_remesh(&mesh, &chart, &remesh, &[])
            .unwrap();
        let after = momentum(&body);
        assert!(
            (after - before).norm() < 1e-12 * before.norm(),
            "{before} -> {after}"
        );
        assert!((body.masses().iter().sum::<f64>() - mass).abs() < 1e-12 * mass);
    }

    #[test]
    fn a_bent_chart_lays_the_sheet_on_its_cylinder_with_its_lengths() {
        let flat = SheetChart::new([0.0, 1.0, 0.0], [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]).unwrap();
        let chart = flat.bent(0.5, 0.2).unwrap();
        // Bent toward a_u x a_v = -y, about the axis x = 0.2, y = 0.5.
        let axis = Vector3::new(0.2, 0.5, 0.0);
        for k in 0..20 {
            let p = [0.1 * f64::from(k), 0.05 * f64::from(k)];
            let x = Vector3::from(chart.place(p));
            let radial = Vector3::new(x[0], x[1], 0.0) - axis;
            assert!((radial.norm() - 0.5).abs() < 1e-12);
            assert!((x[2] - p[1]).abs() < 1e-15);
        }
        // Arc length along u is material length.
        let (a, b) = (chart.place([0.3, 0.0]), chart.place([0.3 + 1e-6, 0.0]));
        let step = (Vector3::from(b) - Vector3::from(a)).norm();
        assert!((step - 1e-6).abs() < 1e-12, "{step}");
        assert!(flat.bent(0.0, 0.0).is_err() && flat.bent(f64::NAN, 0.0).is_err());
    }

    /// A bent sheet refined where it rests, and refined again after a
    /// rigid turn: its new vertices lie on its cylinder (moved with it), not
    /// on the chords of their edges, `h^2 / 8R` inside (2.5 mm here).
    #[test]
    fn vertices_refinement_makes_on_a_bent_sheet_lie_on_its_surface() {
        let whole = |_: [f64; 2]| -1.0;
        let lattice = Lattice::new([0.0, 0.0], 0.1, [6, 2], 2).unwrap();
        let flat = SheetChart::new([0.0, 0.0, 0.0], [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]).unwrap();
        let chart = flat.bent(0.5, 0.3).unwrap();
        let turn = nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), 2.0);
        for turned in [false, true] {
            let mut mesh = RedGreenMesh::new(lattice.clone(), &whole);
            let mut body = Deformable::sheet_from_material(&mesh, &chart, paper()).unwrap();
            let moved = |x: [f64; 3]| -> [f64; 3] {
                if turned {
                    (turn * Vector3::from(x) + Vector3::new(0.2, -0.1, 0.4)).into()
                } else {
                    x
                }
            };
            for x in &mut body.positions {
                *x = moved(*x);
            }
            let refine = |c: &meltburn_mesh::Candidate<2>| c.positions[0][0] < 0.35;
            let remesh = mesh.adapt(&refine, NewValues::Interpolated);
            assert!(remesh.born.len() > 10);
            body.follow_sheet_remesh(&mesh, &chart, &remesh, &[])
                .unwrap();
            let mut worst: f64 = 0.0;
            for &(v, _) in &remesh.born {
                let exact = Vector3::from(moved(chart.place(mesh.position(v))));
                worst = worst.max((Vector3::from(body.positions[v as usize]) - exact).norm());
            }
            // Measured: 0 at rest; turned, 8.8e-6 m (the normals from the
            // corners' mean are not the midpoint's exactly), against the
            // chord's 2.5e-3.
            let bound = if turned { 5e-5 } else { 1e-12 };
            assert!(worst < bound, "turned {turned}: {worst}");
        }
    }

    #[test]
    fn a_chart_must_be_orthonormal() {
        assert!(SheetChart::new([0.0; 3], [[1.0, 0.0, 0.0], [0.5, 1.0, 0.0]]).is_err());
        assert!(SheetChart::new([0.0; 3], [[2.0, 0.0, 0.0], [0.0, 1.0, 0.0]]).is_err());
        assert!(SheetChart::new([f64::NAN, 0.0, 0.0], [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]).is_err());
    }
}
