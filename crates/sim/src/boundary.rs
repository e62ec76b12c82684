//! The solids as the fluid's moving boundary (Losasso et al. 2006, section
//! VIII; `docs/ARCHITECTURE.md`, "One time step"): the cells each solid
//! covers at the end of its step, and on their faces the effective velocity
//! of its motion over the step, `(x(t + dt) - x(t)) / dt`. The paper takes
//! this velocity, and not the solid's instantaneous one, because it is the
//! motion the solid actually makes while the fluid steps: the fluid made
//! divergence free against it keeps its volume.
//!
//! A cell is covered when its centre lies inside a rigid body's closed
//! surface, or inside a tetrahedron of an elastic volume where the
//! material's level set, linear in the element, is negative: inside the
//! embedded surface, not in the parts of boundary elements beyond it (a voxelised
//! boundary, first order in the solid's position, as the static obstacles
//! are). A covered cell's velocity is that of the solid's material at its
//! centre: the rigid motion of the body over the step, or the barycentric
//! blend of the tetrahedron's vertex motions. A face takes the mean of its
//! covered cells' velocities along its axis.
//!
//! A solid coupled two ways also gives the coupled solve
//! ([`meltburn_fluid::CoupledSolids`]) its density on the faces of its cells
//! and its velocity there: the velocity its material ends the step with
//! (like the fluid's `u*`, a velocity at the end of the step: the solids
//! take several steps of their own within the fluid's, and their mean
//! velocity over it lags the end one by half of what gravity adds), less
//! what the last coupling forces gave it over the step (section VIII's
//! improved `u_old`).

use meltburn_fluid::{CoupledSolids, MovingSolids};
use meltburn_levelset::{Array, Grid, MacVelocity};
use nalgebra::{Isometry3, Matrix3, Point3, Vector3};

/// The cells the solids cover and the velocity of the solid in each, on a
/// three-dimensional grid, filled one solid at a time.
pub(crate) struct Coverage<'a> {
    grid: &'a Grid<3>,
    covered: Vec<bool>,
    /// How much of each cell the solids fill, from 0 to 1: `1/2 - d / dx`
    /// clamped, with `d` the signed distance of its centre to a solid's
    /// surface (a linear profile across the cell).
    fraction: Vec<f32>,
    velocity: Vec<[f64; 3]>,
    /// The density of a two-way solid covering the cell, kg/m^3 (zero for
    /// one-way solids and uncovered cells).
    density: Vec<f32>,
    /// The velocity of a two-way solid's material at the cell centre for
    /// the coupled solve, m/s.
    coupled_velocity: Vec<[f64; 3]>,
}

/// A rigid body coupled two ways: its density, and its motion for the
/// coupled solve, linear and angular (about `centre`, its centre of mass
/// now).
pub(crate) struct RigidCoupling {
    pub density: f64,
    pub linear: Vector3<f64>,
    pub angular: Vector3<f64>,
    pub centre: Vector3<f64>,
}

impl<'a> Coverage<'a> {
    /// Nothing covered on `grid`.
    pub(crate) fn new(grid: &'a Grid<3>) -> Self {
        let n = grid.cell_count();
        Self {
            grid,
            covered: vec![false; n],
            fraction: vec![0.0; n],
            velocity: vec![[0.0; 3]; n],
            density: vec![0.0; n],
            coupled_velocity: vec![[0.0; 3]; n],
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

    /// Covers `cell` with a solid moving at `velocity`, coupled two ways
    /// with `(density, coupled velocity)` if given.
    fn mark(
        &mut self,
        cell: [usize; 3],
        velocity: Vector3<f64>,
        coupled: Option<(f64, Vector3<f64>)>,
    ) {
        let flat = self.flat(cell);
        self.covered[flat] = true;
        self.velocity[flat] = velocity.into();
        let (density, coupled_velocity) = coupled.unwrap_or((0.0, Vector3::zeros()));
        self.density[flat] = density as f32;
        self.coupled_velocity[flat] = coupled_velocity.into();
    }

    /// Records the share of `cell` a solid whose surface is `distance` from
    /// its centre (negative inside) fills; where solids meet, the larger.
    fn fill(&mut self, cell: [usize; 3], distance: f64) {
        let share = (0.5 - distance / self.grid.dx()).clamp(0.0, 1.0) as f32;
        let flat = self.flat(cell);
        self.fraction[flat] = self.fraction[flat].max(share);
    }

    /// A rigid body at signed distance `distance` (negative inside its
    /// closed surface), in the box `bounds`, moved over the step `dt` from
    /// the pose `before` to the pose `after`, coupled two ways if `coupled`
    /// says how.
    pub(crate) fn add_rigid(
        &mut self,
        bounds: ([f64; 3], [f64; 3]),
        distance: impl Fn(&Vector3<f64>) -> f64,
        before: &Isometry3<f64>,
        after: &Isometry3<f64>,
        dt: f64,
        coupled: Option<RigidCoupling>,
    ) {
        // The material point now at x was at before * after^-1 * x.
        let back = before * after.inverse();
        // A cell beyond the box each way, for the fraction the surface fills.
        let dx = self.grid.dx();
        let lower = bounds.0.map(|c| c - dx);
        let upper = bounds.1.map(|c| c + dx);
        let cells: Vec<[usize; 3]> = self.cells_in(lower, upper).collect();
        for cell in cells {
            let x = Vector3::from(self.grid.cell_center(cell));
            let d = distance(&x);
            self.fill(cell, d);
            if d < 0.0 {
                let was = back * Point3::from(x);
                let two_way = coupled
                    .as_ref()
                    .map(|c| (c.density, c.linear + c.angular.cross(&(x - c.centre))));
                self.mark(cell, (x - was.coords) / dt, two_way);
            }
        }
    }

    /// An elastic volume of tetrahedra `elements` over vertices that moved
    /// over the step `dt` from `before` to `after`, its material where the
    /// level set `phi` (per vertex; `None`: everywhere) is negative; coupled
    /// two ways with `(density, coupled velocity)`, the velocity per vertex,
    /// if given.
    pub(crate) fn add_tetrahedra(
        &mut self,
        elements: &[[u32; 4]],
        phi: Option<&[f64]>,
        before: &[[f64; 3]],
        after: &[[f64; 3]],
        dt: f64,
        coupled: Option<(f64, &[[f64; 3]])>,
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
                    let blend = |values: &dyn Fn(usize) -> Vector3<f64>| {
                        w0 * values(tet[0] as usize)
                            + w[0] * values(tet[1] as usize)
                            + w[1] * values(tet[2] as usize)
                            + w[2] * values(tet[3] as usize)
                    };
                    // The material's level set here (a distance in the rest
                    // shape), or a centre deep inside.
                    let level = phi.map_or(-self.grid.dx(), |phi| {
                        let at = |i: u32| phi.get(i as usize).copied().unwrap_or(-1.0);
                        w0 * at(tet[0]) + w[0] * at(tet[1]) + w[1] * at(tet[2]) + w[2] * at(tet[3])
                    });
                    self.fill(cell, level);
                    if level >= 0.0 {
                        continue;
                    }
                    let v = blend(&|i| motion[i]);
                    let two_way = coupled.map(|(density, velocity)| {
                        (density, blend(&|i| Vector3::from(velocity[i])))
                    });
                    self.mark(cell, v, two_way);
                }
            }
        }
    }

    /// Per cell covered by a two-way solid, the weight per area of the
    /// two-way solids above its centre along `gravity`, Pa: down the column
    /// of cells from the top of each run of covered cells, the sum of
    /// `rho |g| dx` over the cells above and half of its own.
    fn weight(&self, gravity: [f64; 3]) -> Vec<f32> {
        let mut weight = vec![0.0f32; self.density.len()];
        let g = gravity.iter().map(|c| c * c).sum::<f64>().sqrt();
        let Some(axis) = (0..3).max_by(|&a, &b| gravity[a].abs().total_cmp(&gravity[b].abs()))
        else {
            return weight;
        };
        if g == 0.0 {
            return weight;
        }
        let cells = self.grid.cells();
        let dx = self.grid.dx();
        // Walking against gravity's direction along `axis`: from the top down.
        let down_is_lower = gravity[axis] < 0.0;
        let others: Vec<usize> = (0..3).filter(|&a| a != axis).collect();
        for i in 0..cells[others[0]] {
            for j in 0..cells[others[1]] {
                let mut above = 0.0;
                for step in 0..cells[axis] {
                    let along = if down_is_lower {
                        cells[axis] - 1 - step
                    } else {
                        step
                    };
                    let mut c = [0usize; 3];
                    c[axis] = along;
                    c[others[0]] = i;
                    c[others[1]] = j;
                    let flat = self.flat(c);
                    let rho = f64::from(self.density[flat]);
                    if rho > 0.0 {
                        let own = rho * g * dx;
                        weight[flat] = (above + 0.5 * own) as f32;
                        above += own;
                    } else {
                        above = 0.0;
                    }
                }
            }
        }
        weight
    }

    /// The moving solids for a fluid on `grid` (this coverage's grid, of
    /// dimension `D`) under `gravity`, or `None` if no cell is covered.
    pub(crate) fn into_moving_solids<const D: usize>(
        self,
        grid: &Grid<D>,
        gravity: [f64; 3],
    ) -> Option<MovingSolids<D>> {
        if D != 3 || !self.covered.iter().any(|&c| c) {
            return None;
        }
        let covered = |c: [usize; 3]| self.covered[self.flat(c)];
        let coupled = |c: [usize; 3]| self.density[self.flat(c)] > 0.0;
        let velocity = self.face_means(covered, |c, a| self.velocity[self.flat(c)][a]);
        let two_way = self.density.iter().any(|&d| d > 0.0).then(|| {
            let velocity = self.face_means(coupled, |c, a| self.coupled_velocity[self.flat(c)][a]);
            let density = self.face_means(coupled, |c, _| f64::from(self.density[self.flat(c)]));
            let cells: Vec<bool> = self.density.iter().map(|&d| d > 0.0).collect();
            (cells, velocity, density, self.weight(gravity))
        });
        // The same data on the fluid's grid type (D is 3 here).
        let cells = Array::from_vec(grid.cells(), self.covered).ok()?;
        let fraction = Array::from_vec(grid.cells(), self.fraction).ok()?;
        let coupled = match two_way {
            None => None,
            Some((cells, velocity, density, weight)) => Some(CoupledSolids {
                cells: Array::from_vec(grid.cells(), cells).ok()?,
                weight: Array::from_vec(grid.cells(), weight).ok()?,
                velocity: MacVelocity::from_components(grid, on_grid(grid, velocity)?).ok()?,
                density: on_grid(grid, density)?,
            }),
        };
        let velocity = MacVelocity::from_components(grid, on_grid(grid, velocity)?).ok()?;
        Some(MovingSolids {
            cells,
            fraction,
            velocity,
            coupled,
            sheets: None,
        })
    }

    /// Per face of each axis, the mean of `value(cell, axis)` over the cells
    /// beside it that `counted` selects (zero where none is).
    fn face_means(
        &self,
        counted: impl Fn([usize; 3]) -> bool + Sync,
        value: impl Fn([usize; 3], usize) -> f64 + Sync,
    ) -> [Array<f32, 3>; 3] {
        let cells = self.grid.cells();
        std::array::from_fn(|a| {
            Array::from_fn_par(self.grid.face_shape(a), |face| {
                let below = (face[a] > 0).then(|| {
                    let mut c = face;
                    c[a] -= 1;
                    c
                });
                let above = (face[a] < cells[a]).then_some(face);
                let (sum, count) = below
                    .into_iter()
                    .chain(above)
                    .filter(|&c| counted(c))
                    .fold((0.0, 0), |(s, n), c| (s + value(c, a), n + 1));
                if count == 0 {
                    0.0
                } else {
                    (sum / f64::from(count)) as f32
                }
            })
        })
    }
}

/// Face arrays of a three-dimensional grid as those of `grid`, of dimension
/// `D` (three here).
fn on_grid<const D: usize>(
    grid: &Grid<D>,
    faces: [Array<f32, 3>; 3],
) -> Option<[Array<f32, D>; D]> {
    let faces: Vec<Array<f32, D>> = faces
        .into_iter()
        .enumerate()
        .map(|(a, c)| Array::from_vec(grid.face_shape(a), c.into_vec()).ok())
        .collect::<Option<_>>()?;
    faces.try_into().ok()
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
        let distance = |p: &Vector3<f64>| (p - centre).abs().max() - 0.2;
        coverage.add_rigid(([0.3; 3], [0.7; 3]), distance, &before, &after, dt, None);
        let n = coverage.covered.iter().filter(|&&c| c).count();
        assert_eq!(n, 4 * 4 * 4, "cell centres at 0.35 to 0.65");
        // What the cube fills: its volume, 0.4^3 (the rotation is too small
        // to move a centre across its surface).
        let filled: f64 = coverage.fraction.iter().map(|&f| f64::from(f) * 1e-3).sum();
        assert!((filled - 0.064).abs() < 1e-9, "{filled}");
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
        coverage.add_tetrahedra(&[[0, 1, 2, 3]], None, &before, &after, dt, None);
        let covered: Vec<usize> = (0..1000).filter(|&i| coverage.covered[i]).collect();
        assert!(covered.len() > 50);
        for i in covered {
            assert!((coverage.velocity[i][1] - 1.0).abs() < 1e-9);
        }
        let moving = coverage
            .into_moving_solids(&grid, [0.0, -9.81, 0.0])
            .unwrap();
        // A face between two covered cells, and one with air above.
        assert!((moving.velocity.component(1)[[2, 2, 2]] - 1.0).abs() < 1e-6);
        assert_eq!(moving.velocity.component(1)[[9, 9, 9]], 0.0);
    }
}
