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
//!
//! A sheet covers no cell: it closes the faces whose segment between cell
//! centres its triangles cross at the end of the step, each at the
//! sheet's motion where it crosses, and is a barrier to what the fluid
//! carries (Guendelman et al. 2005).

use meltburn_fluid::{CoupledSolids, MovingSheets, MovingSolids};
use meltburn_levelset::barrier::Sheets;
use meltburn_levelset::{Array, Grid, MacVelocity};
use nalgebra::{Isometry3, Matrix3, Point3, Vector3};
use rayon::prelude::*;
use std::ops::Range;
use std::sync::Arc;

/// The signed distances at the centres of the cells `[i, j, k]`, `k` in
/// `ks`, or where a centre is more than half a cell from the surface, a
/// distance of the same sign and at least half a cell, which is all a cell's
/// cover needs ([`Coverage::fill`] is 0 or 1 beyond half a cell, and a cell
/// is marked by its sign). A distance function is 1-Lipschitz, so a centre
/// within `|d| - dx / 2` of one where it was `d` has the sign of `d` and a
/// distance of at least `|d| - |x - p|`: the exact distance (a nearest-point
/// query and a winding number on a surface of up to tens of thousands of
/// triangles) is needed only where the last one along the row does not
/// decide it.
fn row_distances(
    grid: &Grid<3>,
    [i, j]: [usize; 2],
    ks: Range<usize>,
    distance: &impl Fn(&Vector3<f64>) -> f64,
) -> Vec<f64> {
    let half = 0.5 * grid.dx();
    let mut anchor: Option<(Vector3<f64>, f64)> = None;
    ks.map(|k| {
        let x = Vector3::from(grid.cell_center([i, j, k]));
        if let Some((p, d)) = anchor {
            let bound = d.abs() - (x - p).norm();
            if bound >= half {
                return bound.copysign(d);
            }
        }
        let d = distance(&x);
        anchor = Some((x, d));
        d
    })
    .collect()
}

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
    /// The sheets' triangles at the end of the step.
    sheet_triangles: Vec<[[f64; 3]; 3]>,
    /// The motion over the step of each sheet triangle's corners, m/s.
    sheet_motion: Vec<[Vector3<f64>; 3]>,
    /// Of each sheet triangle coupled two ways, its mass per area, kg/m^2,
    /// and its corners' velocity for the coupled solve, m/s.
    sheet_coupling: Vec<Option<(f64, [Vector3<f64>; 3])>>,
}

/// Per face of each axis, what the sheets coupled two ways give the coupled
/// solve: the density of the layer the sheet makes of the face's cell of
/// fluid, and its velocity (zero density: no such sheet).
type SheetFaces = ([Array<f32, 3>; 3], [Array<f32, 3>; 3]);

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
            sheet_triangles: Vec::new(),
            sheet_motion: Vec::new(),
            sheet_coupling: Vec::new(),
        }
    }

    /// A sheet of `triangles` over vertices that moved over the step `dt`
    /// from `before` to `after`: it closes the faces whose segment between
    /// cell centres its triangles cross at the end of the step, and those
    /// faces take the motion of the sheet's material where they cross it.
    /// Coupled two ways (`coupled`), it is in the coupled solve a layer of
    /// the faces' cell of fluid carrying its mass (`crate::coupling`).
    pub(crate) fn add_sheet(
        &mut self,
        triangles: &[[u32; 3]],
        before: &[[f64; 3]],
        after: &[[f64; 3]],
        dt: f64,
        coupled: Option<SheetInertia<'_>>,
    ) {
        let at = |points: &[[f64; 3]], v: u32| points.get(v as usize).copied();
        for (e, t) in triangles.iter().enumerate() {
            let (Some(a), Some(b)) = (
                t.map(|v| at(after, v))
                    .into_iter()
                    .collect::<Option<Vec<_>>>(),
                t.map(|v| at(before, v))
                    .into_iter()
                    .collect::<Option<Vec<_>>>(),
            ) else {
                continue;
            };
            self.sheet_triangles.push([a[0], a[1], a[2]]);
            self.sheet_motion.push(std::array::from_fn(|c| {
                (Vector3::from(a[c]) - Vector3::from(b[c])) / dt
            }));
            self.sheet_coupling.push(coupled.as_ref().map(|inertia| {
                let v = |c: usize| {
                    inertia
                        .velocity
                        .get(t[c] as usize)
                        .map_or(Vector3::zeros(), |v| Vector3::from(*v))
                };
                let share = inertia.shares.get(e).copied().unwrap_or(1.0);
                (inertia.areal_density * share, [v(0), v(1), v(2)])
            }));
        }
    }

    /// The ranges of cell indices along each axis whose centres lie in the
    /// box `(lower, upper)`.
    fn ranges_in(&self, lower: [f64; 3], upper: [f64; 3]) -> [Range<usize>; 3] {
        let cells = self.grid.cells();
        let first = self.grid.index_coordinate(lower, [0.5; 3]);
        let last = self.grid.index_coordinate(upper, [0.5; 3]);
        std::array::from_fn(|a| {
            let start = first[a].ceil().max(0.0) as usize;
            let end = if last[a] < 0.0 {
                0
            } else {
                (last[a].floor() as usize + 1).min(cells[a])
            };
            start..end.max(start)
        })
    }

    /// The cells whose centres lie in the box `(lower, upper)`.
    fn cells_in(&self, lower: [f64; 3], upper: [f64; 3]) -> impl Iterator<Item = [usize; 3]> {
        let [ri, rj, rk] = self.ranges_in(lower, upper);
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
        distance: impl Fn(&Vector3<f64>) -> f64 + Sync,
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
        let [ri, rj, rk] = self.ranges_in(lower, upper);
        let rows: Vec<[usize; 2]> = ri.flat_map(|i| rj.clone().map(move |j| [i, j])).collect();
        let grid = &self.grid;
        let distances: Vec<Vec<f64>> = rows
            .par_iter()
            .map(|&[i, j]| row_distances(grid, [i, j], rk.clone(), &distance))
            .collect();
        let cells = rows
            .iter()
            .zip(&distances)
            .flat_map(|(&[i, j], row)| rk.clone().zip(row).map(move |(k, d)| ([i, j, k], *d)));
        for (cell, d) in cells {
            let x = Vector3::from(self.grid.cell_center(cell));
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

    /// An elastic volume of tetrahedra `elements` over vertices now at
    /// `after`, moving at `motion` (per vertex, m/s: the effective velocity
    /// the fluid sees), its material where the level set `phi` (per vertex;
    /// `None`: everywhere) is negative; coupled two ways with `(density,
    /// coupled velocity)`, the velocity per vertex, if given.
    pub(crate) fn add_tetrahedra(
        &mut self,
        elements: &[[u32; 4]],
        phi: Option<&[f64]>,
        after: &[[f64; 3]],
        motion: &[[f64; 3]],
        coupled: Option<(f64, &[[f64; 3]])>,
    ) {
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
                    let v = blend(&|i| Vector3::from(motion[i]));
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

    /// The moving solids for a fluid of `fluid_density`, kg/m^3, on `grid`
    /// (this coverage's grid, of dimension `D`) under `gravity`, or `None`
    /// if no cell is covered and no sheet is there.
    pub(crate) fn into_moving_solids<const D: usize>(
        self,
        grid: &Grid<D>,
        gravity: [f64; 3],
        fluid_density: f64,
    ) -> Option<MovingSolids<D>> {
        let nothing = !self.covered.iter().any(|&c| c) && self.sheet_triangles.is_empty();
        if D != 3 || nothing {
            return None;
        }
        let covered = |c: [usize; 3]| self.covered[self.flat(c)];
        let coupled = |c: [usize; 3]| self.density[self.flat(c)] > 0.0;
        let mut velocity = self.face_means(covered, |c, a| self.velocity[self.flat(c)][a]);
        let sheets = self.close_faces(&mut velocity, fluid_density);
        let sheets_two_way = sheets.as_ref().and_then(|s| s.2.as_ref());
        let two_way =
            (self.density.iter().any(|&d| d > 0.0) || sheets_two_way.is_some()).then(|| {
                let mut velocity =
                    self.face_means(coupled, |c, a| self.coupled_velocity[self.flat(c)][a]);
                let mut density =
                    self.face_means(coupled, |c, _| f64::from(self.density[self.flat(c)]));
                // A sheet's faces carry the sheet, unless a volume covers them.
                if let Some((layer, layer_velocity)) = sheets_two_way {
                    for a in 0..3 {
                        for (f, &rho) in layer[a].as_slice().iter().enumerate() {
                            if rho > 0.0 && density[a].as_slice()[f] == 0.0 {
                                density[a].as_mut_slice()[f] = rho;
                                velocity[a].as_mut_slice()[f] = layer_velocity[a].as_slice()[f];
                            }
                        }
                    }
                }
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
        let sheets = match sheets {
            None => None,
            Some((closed, barrier, _)) => Some(MovingSheets {
                closed: on_grid(grid, closed)?,
                barrier: Arc::new(barrier),
            }),
        };
        Some(MovingSolids {
            cells,
            fraction,
            velocity,
            coupled,
            sheets,
        })
    }

    /// The faces the sheets close, with the sheets' motion where they cross
    /// them written into `velocity` (the mean where triangles meet on a
    /// face's segment), the sheets as a barrier, and what the sheets coupled
    /// two ways give the coupled solve in a fluid of `fluid_density` (none
    /// is: `None`); `None` without sheets.
    ///
    /// A sheet of mass per area `sigma` crossing a face's segment makes the
    /// face's cell-wide slab of fluid a layer of density `rho + sigma / dx`
    /// moving with the sheet: the sheet's inertia then enters the coupled
    /// solve as a volume's does, and the solve's pressure jump across the
    /// layer is the force that accelerates it.
    fn close_faces(
        &self,
        velocity: &mut [Array<f32, 3>; 3],
        fluid_density: f64,
    ) -> Option<([Array<bool, 3>; 3], Sheets, Option<SheetFaces>)> {
        if self.sheet_triangles.is_empty() {
            return None;
        }
        let sheets = Sheets::new(self.grid, self.sheet_triangles.clone());
        let faces = |value| -> [Array<[f64; 4], 3>; 3] {
            std::array::from_fn(|a| Array::new(self.grid.face_shape(a), value))
        };
        // Per face: the sum of the motion, the count, the sum of the mass
        // per area, the sum of the coupled velocity, over the crossings.
        let mut sums = faces([0.0; 4]);
        let mut two_way = false;
        sheets.face_crossings(|a, face, t, w| {
            let blend = |v: &[Vector3<f64>; 3]| w[0] * v[0][a] + w[1] * v[1][a] + w[2] * v[2][a];
            let sum = &mut sums[a][face];
            sum[0] += blend(&self.sheet_motion[t]);
            sum[1] += 1.0;
            if let Some((mass, coupled)) = &self.sheet_coupling[t] {
                sum[2] += mass;
                sum[3] += blend(coupled);
                two_way = true;
            }
        });
        let dx = self.grid.dx();
        let closed: [Array<bool, 3>; 3] = std::array::from_fn(|a| {
            Array::from_vec(
                self.grid.face_shape(a),
                sums[a].as_slice().iter().map(|s| s[1] > 0.0).collect(),
            )
            .unwrap_or_else(|_| Array::new(self.grid.face_shape(a), false))
        });
        for a in 0..3 {
            for (u, s) in velocity[a]
                .as_mut_slice()
                .iter_mut()
                .zip(sums[a].as_slice())
            {
                if s[1] > 0.0 {
                    *u = (s[0] / s[1]) as f32;
                }
            }
        }
        let layer = |f: &dyn Fn(&[f64; 4]) -> f64| -> [Array<f32, 3>; 3] {
            std::array::from_fn(|a| {
                let values = sums[a].as_slice().iter().map(|s| f(s) as f32).collect();
                Array::from_vec(self.grid.face_shape(a), values)
                    .unwrap_or_else(|_| Array::new(self.grid.face_shape(a), 0.0))
            })
        };
        let coupled = two_way.then(|| {
            // The mean mass per area of the crossings, as a layer one cell
            // thick over the fluid's own density; the mean velocity.
            let density = layer(&|s| {
                if s[2] > 0.0 {
                    fluid_density + s[2] / s[1] / dx
                } else {
                    0.0
                }
            });
            let velocity = layer(&|s| if s[2] > 0.0 { s[3] / s[1] } else { 0.0 });
            (density, velocity)
        });
        Some((closed, sheets, coupled))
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
fn on_grid<T, const D: usize>(grid: &Grid<D>, faces: [Array<T, 3>; 3]) -> Option<[Array<T, D>; D]> {
    let faces: Vec<Array<T, D>> = faces
        .into_iter()
        .enumerate()
        .map(|(a, c)| Array::from_vec(grid.face_shape(a), c.into_vec()).ok())
        .collect::<Option<_>>()?;
    faces.try_into().ok()
}

/// What a sheet coupled two ways brings to the coupled solve
/// ([`Coverage::add_sheet`]).
pub(crate) struct SheetInertia<'a> {
    /// Its cloth's mass per area, kg/m^2.
    pub(crate) areal_density: f64,
    /// Each triangle's share of that mass (empty: every triangle whole): a
    /// burning triangle thinned to a share of its mass is as light here as
    /// in its own step, or the fluid's force, sized to move the whole,
    /// throws the char about.
    pub(crate) shares: &'a [f64],
    /// Its velocity per vertex, m/s.
    pub(crate) velocity: &'a [[f64; 3]],
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Along every row through a ball, the distances skipped are of the
    /// exact one's sign and at least half a cell, and the rest are exact, so
    /// that the cells' cover and marks are those of the exact distances.
    #[test]
    fn the_distances_along_a_row_decide_each_cell_as_the_exact_ones_do() {
        let grid = Grid::new([0.0; 3], [1.0; 3], [24; 3]).unwrap();
        let centre = Vector3::new(0.47, 0.52, 0.5);
        let exact = |p: &Vector3<f64>| (p - centre).norm() - 0.3;
        let half = 0.5 * grid.dx();
        let calls = std::sync::atomic::AtomicUsize::new(0);
        let counted = |p: &Vector3<f64>| {
            calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            exact(p)
        };
        for i in 0..24 {
            for j in 0..24 {
                let row = row_distances(&grid, [i, j], 0..24, &counted);
                for (k, d) in row.into_iter().enumerate() {
                    let e = exact(&Vector3::from(grid.cell_center([i, j, k])));
                    assert_eq!(d < 0.0, e < 0.0, "cell {:?}", [i, j, k]);
                    if e.abs() < half {
                        assert_eq!(d, e);
                    } else {
                        assert!(d.abs() >= half && d.abs() <= e.abs() + 1e-12);
                    }
                }
            }
        }
        // Most of the 24^3 centres are decided without a query.
        assert!(calls.into_inner() < 24 * 24 * 24 / 2);
    }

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
        let motion: Vec<[f64; 3]> = vec![shift.map(|c| c / dt); 4];
        coverage.add_tetrahedra(&[[0, 1, 2, 3]], None, &after, &motion, None);
        let covered: Vec<usize> = (0..1000).filter(|&i| coverage.covered[i]).collect();
        assert!(covered.len() > 50);
        for i in covered {
            assert!((coverage.velocity[i][1] - 1.0).abs() < 1e-9);
        }
        let moving = coverage
            .into_moving_solids(&grid, [0.0, -9.81, 0.0], 1000.0)
            .unwrap();
        // A face between two covered cells, and one with air above.
        assert!((moving.velocity.component(1)[[2, 2, 2]] - 1.0).abs() < 1e-6);
        assert_eq!(moving.velocity.component(1)[[9, 9, 9]], 0.0);
    }

    /// A square sheet across the middle of a box, moving up at 0.5 m/s:
    /// every y face whose segment it crosses is closed, at the sheet's
    /// velocity, and, coupled two ways, carries the layer of fluid and
    /// sheet, `rho + s sigma / dx`, at the velocity it is given (`s` the
    /// share of its mass burning has left it).
    #[test]
    fn a_sheet_closes_the_faces_it_crosses_at_its_velocity() {
        let grid = Grid::new([0.0; 3], [1.0; 3], [10; 3]).unwrap();
        let mut coverage = Coverage::new(&grid);
        let after = [
            [0.0, 0.52, 0.0],
            [0.0, 0.52, 1.0],
            [1.0, 0.52, 1.0],
            [1.0, 0.52, 0.0],
        ];
        let before: Vec<[f64; 3]> = after.iter().map(|p| [p[0], p[1] - 0.005, p[2]]).collect();
        let coupled = [[0.0, 0.4, 0.0]; 4];
        coverage.add_sheet(
            &[[0, 1, 2], [0, 2, 3]],
            &before,
            &after,
            0.01,
            Some(SheetInertia {
                areal_density: 0.15,
                shares: &[0.2, 0.2],
                velocity: &coupled,
            }),
        );
        let moving = coverage
            .into_moving_solids(&grid, [0.0, -9.81, 0.0], 1.2)
            .unwrap();
        let sheets = moving.sheets.as_ref().unwrap();
        let coupled = moving.coupled.as_ref().unwrap();
        for i in 0..10 {
            for k in 0..10 {
                // Between the centres at y = 0.45 and 0.55.
                assert!(sheets.closed[1][[i, 5, k]]);
                assert!((moving.velocity.component(1)[[i, 5, k]] - 0.5).abs() < 1e-6);
                // Thinned to a fifth by burning, a fifth as heavy.
                assert!((coupled.density[1][[i, 5, k]] - (1.2 + 0.2 * 0.15 / 0.1)).abs() < 1e-5);
                assert!((coupled.velocity.component(1)[[i, 5, k]] - 0.4).abs() < 1e-6);
                assert!(!sheets.closed[1][[i, 4, k]] && !sheets.closed[1][[i, 6, k]]);
            }
        }
        let closed: usize = sheets
            .closed
            .iter()
            .map(|c| c.as_slice().iter().filter(|&&f| f).count())
            .sum();
        assert_eq!(closed, 100);
        assert!(moving.cells.as_slice().iter().all(|&c| !c));
    }
}
