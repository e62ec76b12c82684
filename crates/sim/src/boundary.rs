//! The solids as the fluid's moving boundary (Losasso et al. 2006, section
//! VIII; `docs/ARCHITECTURE.md`, "One time step"): the cells each solid
//! covers at the end of its step, and on their faces the effective velocity
//! of its motion over the step, `(x(t + dt) - x(t)) / dt`. The paper takes
//! this velocity, and not the solid's instantaneous one, because it is the
//! motion the solid actually makes while the fluid steps: the fluid made
//! divergence free against it keeps its volume.
//!
//! A cell is covered when its centre lies inside a rigid body's closed
//! surface or inside a tetrahedron of an elastic volume (a voxelised
//! boundary, first order in the solid's position, as the static obstacles
//! are). A covered cell's velocity is that of the solid's material at its
//! centre: the rigid motion of the body over the step, or the barycentric
//! blend of the tetrahedron's vertex motions. A face takes the mean of its
//! covered cells' velocities along its axis.

use meltburn_fluid::MovingSolids;
use meltburn_levelset::{Array, Grid, MacVelocity};
use nalgebra::{Isometry3, Matrix3, Point3, Vector3};

/// The cells the solids cover and the velocity of the solid in each, on a
/// three-dimensional grid, filled one solid at a time.
pub(crate) struct Coverage<'a> {
    grid: &'a Grid<3>,
    covered: Vec<bool>,
    velocity: Vec<[f64; 3]>,
}

impl<'a> Coverage<'a> {
    /// Nothing covered on `grid`.
    pub(crate) fn new(grid: &'a Grid<3>) -> Self {
        let n = grid.cell_count();
        Self {
            grid,
            covered: vec![false; n],
            velocity: vec![[0.0; 3]; n],
        }
    }

    /// The cells whose centres lie in the box `(lower, upper)`.
    fn cells_in(&self, lower: [f64; 3], upper: [f64; 3]) -> impl Iterator<Item = [usize; 3]> {
        let cells = self.grid.cells();
        let first = self.grid.index_coordinate(lower, [0.5; 3]);
        let last = self.grid.index_coordinate(upper, [0.5; 3]);
        let range = |a: usize| {
            let start = first[a].ceil().max(0.0) as usize;
            let end = if last[a] < 0.0 {
                0
            } else {
                (last[a].floor() as usize + 1).min(cells[a])
            };
            start..end.max(start)
        };
        let (ri, rj, rk) = (range(0), range(1), range(2));
        ri.flat_map(move |i| {
            let rk = rk.clone();
            rj.clone()
                .flat_map(move |j| rk.clone().map(move |k| [i, j, k]))
        })
    }

    /// The index of `cell` in the C-order cell arrays.
    fn flat(&self, cell: [usize; 3]) -> usize {
        let [_, ny, nz] = self.grid.cells();
        (cell[0] * ny + cell[1]) * nz + cell[2]
    }

    fn mark(&mut self, cell: [usize; 3], velocity: Vector3<f64>) {
        let flat = self.flat(cell);
        self.covered[flat] = true;
        self.velocity[flat] = velocity.into();
    }

    /// A rigid body whose closed surface is inside where `inside` says, in
    /// the box `bounds`, moved over the step `dt` from the pose `before` to
    /// the pose `after`.
    pub(crate) fn add_rigid(
        &mut self,
        bounds: ([f64; 3], [f64; 3]),
        inside: impl Fn(&Vector3<f64>) -> bool,
        before: &Isometry3<f64>,
        after: &Isometry3<f64>,
        dt: f64,
    ) {
        // The material point now at x was at before * after^-1 * x.
        let back = before * after.inverse();
        let cells: Vec<[usize; 3]> = self.cells_in(bounds.0, bounds.1).collect();
        for cell in cells {
            let x = Vector3::from(self.grid.cell_center(cell));
            if inside(&x) {
                let was = back * Point3::from(x);
                self.mark(cell, (x - was.coords) / dt);
            }
        }
    }

    /// An elastic volume of tetrahedra `elements` over vertices that moved
    /// over the step `dt` from `before` to `after`.
    pub(crate) fn add_tetrahedra(
        &mut self,
        elements: &[[u32; 4]],
        before: &[[f64; 3]],
        after: &[[f64; 3]],
        dt: f64,
    ) {
        let motion: Vec<Vector3<f64>> = before
            .iter()
            .zip(after)
            .map(|(b, a)| (Vector3::from(*a) - Vector3::from(*b)) / dt)
            .collect();
        for tet in elements {
            let x = tet.map(|v| Vector3::from(after[v as usize]));
            let edges = Matrix3::from_columns(&[x[1] - x[0], x[2] - x[0], x[3] - x[0]]);
            let Some(inverse) = edges.try_inverse() else {
                continue; // a flat element covers no cell centre
            };
            let mut lower = [f64::INFINITY; 3];
            let mut upper = [f64::NEG_INFINITY; 3];
            for p in &x {
                for a in 0..3 {
                    lower[a] = lower[a].min(p[a]);
                    upper[a] = upper[a].max(p[a]);
                }
            }
            let cells: Vec<[usize; 3]> = self.cells_in(lower, upper).collect();
            for cell in cells {
                let p = Vector3::from(self.grid.cell_center(cell));
                let w = inverse * (p - x[0]);
                let w0 = 1.0 - w.sum();
                // Centres on a shared face belong to both: either is right.
                let tolerance = -1e-12;
                if w0 >= tolerance && w.iter().all(|&wi| wi >= tolerance) {
                    let v = w0 * motion[tet[0] as usize]
                        + w[0] * motion[tet[1] as usize]
                        + w[1] * motion[tet[2] as usize]
                        + w[2] * motion[tet[3] as usize];
                    self.mark(cell, v);
                }
            }
        }
    }

    /// The moving solids for a fluid on `grid` (this coverage's grid, of
    /// dimension `D`), or `None` if no cell is covered.
    pub(crate) fn into_moving_solids<const D: usize>(
        self,
        grid: &Grid<D>,
    ) -> Option<MovingSolids<D>> {
        if D != 3 || !self.covered.iter().any(|&c| c) {
            return None;
        }
        let cells3 = self.grid.cells();
        let covered = |c: [usize; 3]| self.covered[self.flat(c)];
        let cell_velocity = |c: [usize; 3], a: usize| self.velocity[self.flat(c)][a];
        let components: [Array<f32, 3>; 3] = std::array::from_fn(|a| {
            Array::from_fn_par(self.grid.face_shape(a), |face| {
                let below = (face[a] > 0).then(|| {
                    let mut c = face;
                    c[a] -= 1;
                    c
                });
                let above = (face[a] < cells3[a]).then_some(face);
                let (sum, count) = below
                    .into_iter()
                    .chain(above)
                    .filter(|&c| covered(c))
                    .fold((0.0, 0), |(s, n), c| (s + cell_velocity(c, a), n + 1));
                if count == 0 {
                    0.0
                } else {
                    (sum / f64::from(count)) as f32
                }
            })
        });
        // The same data on the fluid's grid type (D is 3 here).
        let cells = Array::from_vec(grid.cells(), self.covered).ok()?;
        let faces: Vec<Array<f32, D>> = components
            .into_iter()
            .enumerate()
            .map(|(a, c)| Array::from_vec(grid.face_shape(a), c.into_vec()).ok())
            .collect::<Option<_>>()?;
        let faces: [Array<f32, D>; D] = faces.try_into().ok()?;
        let velocity = MacVelocity::from_components(grid, faces).ok()?;
        Some(MovingSolids {
            cells,
            velocity,
            coupled: None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A rigid cube spinning about its centre and a tetrahedron translating:
    /// the covered cells move with the solid's material.
    #[test]
    fn covered_cells_take_the_solid_motion_over_the_step() {
        let grid = Grid::new([0.0; 3], [1.0; 3], [10; 3]).unwrap();
        let mut coverage = Coverage::new(&grid);
        let centre = Vector3::new(0.5, 0.5, 0.5);
        let dt = 0.01;
        let spin = 2.0; // rad/s about z
        let before = Isometry3::translation(centre.x, centre.y, centre.z);
        let after = Isometry3::new(centre, Vector3::z() * spin * dt);
        let inside = |p: &Vector3<f64>| (p - centre).abs().max() < 0.2;
        coverage.add_rigid(([0.3; 3], [0.7; 3]), inside, &before, &after, dt);
        let n = coverage.covered.iter().filter(|&&c| c).count();
        assert_eq!(n, 4 * 4 * 4, "cell centres at 0.35 to 0.65");
        // The cell centre at (0.65, 0.45, 0.45) moved along the chord of its
        // arc: from the point the step's rotation took to it, about omega x r.
        let flat = (6 * 10 + 4) * 10 + 4;
        let v = Vector3::from(coverage.velocity[flat]);
        let r = Vector3::new(0.15, -0.05, -0.05);
        let turned = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), -spin * dt) * r;
        let exact = (r - turned) / dt;
        assert!((v - exact).norm() < 1e-9, "{v} against {exact}");
        let tangent = Vector3::z().cross(&r) * spin;
        assert!((v - tangent).norm() < 0.02 * tangent.norm());

        let mut coverage = Coverage::new(&grid);
        let before = [
            [0.1, 0.1, 0.1],
            [0.9, 0.1, 0.1],
            [0.1, 0.9, 0.1],
            [0.1, 0.1, 0.9],
        ];
        let shift = [0.0, 0.01, 0.0];
        let after: Vec<[f64; 3]> = before
            .iter()
            .map(|p| std::array::from_fn(|a| p[a] + shift[a]))
            .collect();
        coverage.add_tetrahedra(&[[0, 1, 2, 3]], &before, &after, dt);
        let covered: Vec<usize> = (0..1000).filter(|&i| coverage.covered[i]).collect();
        assert!(covered.len() > 50);
        for i in covered {
            assert!((coverage.velocity[i][1] - 1.0).abs() < 1e-9);
        }
        let moving = coverage.into_moving_solids(&grid).unwrap();
        // A face between two covered cells, and one with air above.
        assert!((moving.velocity.component(1)[[2, 2, 2]] - 1.0).abs() < 1e-6);
        assert_eq!(moving.velocity.component(1)[[9, 9, 9]], 0.0);
    }
}
