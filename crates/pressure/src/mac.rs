//! Assembly of the Poisson system on the MAC grid, and the projection.

use crate::solver::{PoissonSolver, SolveReport, SolverKind, Tolerance};
use crate::{PoissonSystem, PressureError};
use meltburn_levelset::array::{strides_of, unravel};
use meltburn_levelset::{Array, Grid, MacVelocity};
use rayon::prelude::*;

/// What occupies a cell, for the pressure solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CellKind {
    /// Fluid: a pressure unknown.
    Fluid,
    /// Inside a solid: faces to fluid are Neumann (prescribed velocity).
    Solid,
    /// Known pressure (zero): the air of a free surface.
    Air,
}

/// A side of the domain box.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wall {
    /// A solid wall: no flow through it (Neumann).
    Closed,
    /// Open to the outside at zero pressure (Dirichlet): fluid may leave or enter.
    Open,
}

/// How the projection treats a face.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FaceRole {
    /// Between two fluid cells: updated by the pressure gradient.
    Interior,
    /// Between fluid and a known pressure (open wall, air): updated by the gradient.
    Dirichlet,
    /// Between fluid and a solid or closed wall: the velocity is prescribed.
    Neumann,
    /// Touches no fluid: the projection leaves it alone.
    Inactive,
}

/// The result of one projection.
#[derive(Clone, Debug, PartialEq)]
pub struct ProjectionReport {
    /// What the linear solve did.
    pub solve: SolveReport,
    /// Largest `|div u - s|` over fluid cells before the projection, in 1/s.
    pub divergence_before: f64,
    /// Largest `|div u - s|` over fluid cells after the projection, in 1/s.
    pub divergence_after: f64,
}

/// The pressure projection of a MAC-grid fluid with static cell kinds:
/// `u <- u* - dt/rho grad p` with `p` solving the Poisson equation of the crate
/// documentation, so that `div u = s` in every fluid cell.
///
/// The system is assembled once for the cell kinds, walls and density given, and
/// the solver's factorisation or preconditioner is reused across steps. The last
/// pressure is kept as the next solve's initial guess.
#[derive(Debug)]
pub struct Projection<const D: usize> {
    grid: Grid<D>,
    cells: Array<CellKind, D>,
    walls: [[Wall; 2]; D],
    density: f64,
    system: PoissonSystem<D>,
    solver: Box<dyn PoissonSolver<D>>,
    tolerance: Tolerance,
    pressure: Vec<f64>,
    rhs: Vec<f64>,
}

impl<const D: usize> Projection<D> {
    /// Assembles the projection for `cells` on `grid` with domain `walls`
    /// (`walls[a][0]` at the lower end of axis `a`, `walls[a][1]` at the upper) and a
    /// uniform fluid `density` in kg/m^3.
    pub fn new(
        grid: &Grid<D>,
        cells: Array<CellKind, D>,
        walls: [[Wall; 2]; D],
        density: f64,
        solver: SolverKind,
        tolerance: Tolerance,
    ) -> Result<Self, PressureError> {
        if cells.shape() != grid.cells() {
            return Err(PressureError::Shape {
                what: "the cell kinds",
                expected: grid.cell_count(),
                actual: cells.len(),
            });
        }
        if !(density.is_finite() && density > 0.0) {
            return Err(PressureError::NegativeCoefficient {
                axis: 0,
                index: 0,
                value: density,
            });
        }
        let weight = 1.0 / density;
        let unknown: Vec<bool> = cells
            .as_slice()
            .iter()
            .map(|k| *k == CellKind::Fluid)
            .collect();
        let faces: [Vec<f64>; D] = std::array::from_fn(|a| {
            let shape = grid.face_shape(a);
            let strides = strides_of(shape);
            (0..shape.iter().product())
                .into_par_iter()
                .map(
                    |f| match face_role(&cells, &walls, a, unravel(f, &shape, &strides)) {
                        FaceRole::Interior => weight,
                        _ => 0.0,
                    },
                )
                .collect()
        });
        let dirichlet: Vec<f64> = (0..grid.cell_count())
            .into_par_iter()
            .map(|c| {
                let index = cells.unravel(c);
                let mut faces = 0;
                for a in 0..D {
                    let mut upper = index;
                    upper[a] += 1;
                    for face in [index, upper] {
                        if face_role(&cells, &walls, a, face) == FaceRole::Dirichlet {
                            faces += 1;
                        }
                    }
                }
                weight * f64::from(faces)
            })
            .collect();
        let system = PoissonSystem::new(grid.cells(), unknown, faces, dirichlet)?;
        Ok(Self {
            grid: grid.clone(),
            cells,
            walls,
            density,
            system,
            solver: solver.build(),
            tolerance,
            pressure: vec![0.0; grid.cell_count()],
            rhs: vec![0.0; grid.cell_count()],
        })
    }

    /// The grid.
    pub fn grid(&self) -> &Grid<D> {
        &self.grid
    }

    /// The cell kinds.
    pub fn cells(&self) -> &Array<CellKind, D> {
        &self.cells
    }

    /// The assembled system.
    pub fn system(&self) -> &PoissonSystem<D> {
        &self.system
    }

    /// The fluid density.
    pub fn density(&self) -> f64 {
        self.density
    }

    /// The last pressure, in Pa, per cell (zero outside the fluid).
    pub fn pressure(&self) -> &[f64] {
        &self.pressure
    }

    /// Replaces the kept pressure (the next initial guess), as when resuming.
    pub fn set_pressure(&mut self, pressure: &[f64]) -> Result<(), PressureError> {
        if pressure.len() != self.pressure.len() {
            return Err(PressureError::Shape {
                what: "the pressure",
                expected: self.pressure.len(),
                actual: pressure.len(),
            });
        }
        if let Some(index) = pressure.iter().position(|p| !p.is_finite()) {
            return Err(PressureError::NonFinite {
                what: "the pressure",
                index,
            });
        }
        self.pressure.copy_from_slice(pressure);
        Ok(())
    }

    /// The role of face `face` normal to `axis`.
    pub fn face_role(&self, axis: usize, face: [usize; D]) -> FaceRole {
        face_role(&self.cells, &self.walls, axis, face)
    }

    /// Sets every Neumann face, and every face inside a solid, to the velocity
    /// `solid(axis, face)` (zero for static obstacles and closed walls).
    pub fn apply_solid_velocity(
        &self,
        velocity: &mut MacVelocity<D>,
        solid: impl Fn(usize, [usize; D]) -> f32 + Sync,
    ) {
        for a in 0..D {
            velocity.component_mut(a).par_update(|face, u| {
                let role = self.face_role(a, face);
                if role == FaceRole::Neumann
                    || (role == FaceRole::Inactive && self.touches_solid(a, face))
                {
                    *u = solid(a, face);
                }
            });
        }
    }

    fn touches_solid(&self, axis: usize, face: [usize; D]) -> bool {
        let n = self.grid.cells()[axis];
        let lower_solid = face[axis] > 0 && {
            let mut c = face;
            c[axis] -= 1;
            self.cells[c] == CellKind::Solid
        };
        let upper_solid = face[axis] < n && self.cells[face] == CellKind::Solid;
        let wall_closed = (face[axis] == 0 && self.walls[axis][0] == Wall::Closed)
            || (face[axis] == n && self.walls[axis][1] == Wall::Closed);
        lower_solid || upper_solid || wall_closed
    }

    /// Largest `|div u - s|` over the fluid cells, in 1/s (`s` in 1/s per cell).
    pub fn max_divergence(&self, velocity: &MacVelocity<D>, source: Option<&Array<f32, D>>) -> f64 {
        (0..self.grid.cell_count())
            .into_par_iter()
            .with_min_len(4096)
            .filter(|&c| self.system.is_unknown(c))
            .map(|c| {
                let index = self.cells.unravel(c);
                let s = source.map_or(0.0, |s| f64::from(s.as_slice()[c]));
                (velocity.divergence(index) - s).abs()
            })
            .reduce(|| 0.0, f64::max)
    }

    /// Projects `velocity` (with Neumann faces already holding the solid
    /// velocity) so that `div u = source` in every fluid cell, for a step `dt`.
    pub fn project(
        &mut self,
        velocity: &mut MacVelocity<D>,
        dt: f64,
        source: Option<&Array<f32, D>>,
    ) -> Result<ProjectionReport, PressureError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(PressureError::NonFinite {
                what: "the time step",
                index: 0,
            });
        }
        if let Some(s) = source
            && s.shape() != self.grid.cells()
        {
            return Err(PressureError::Shape {
                what: "the divergence source",
                expected: self.grid.cell_count(),
                actual: s.len(),
            });
        }
        let scale = self.grid.dx() * self.grid.dx() / dt;
        let system = &self.system;
        let cells = &self.cells;
        let u = &*velocity;
        self.rhs
            .par_iter_mut()
            .enumerate()
            .with_min_len(4096)
            .for_each(|(c, b)| {
                *b = if system.is_unknown(c) {
                    let s = source.map_or(0.0, |s| f64::from(s.as_slice()[c]));
                    scale * (s - u.divergence(cells.unravel(c)))
                } else {
                    0.0
                };
            });
        let divergence_before = crate::vector::max_abs(&self.rhs) / scale;
        let solve = self.solver.solve(
            &self.system,
            &mut self.rhs,
            &mut self.pressure,
            &self.tolerance,
        )?;
        let gradient_scale = dt / (self.density * self.grid.dx());
        let pressure = &self.pressure;
        let strides = self.cells.strides();
        // Pressure on either side of a face: the unknown in a fluid cell, zero in
        // air and beyond an open wall.
        let pressure_at = |index: [usize; D], inside: bool| -> f64 {
            if !inside || cells[index] != CellKind::Fluid {
                return 0.0;
            }
            pressure[(0..D).map(|b| index[b] * strides[b]).sum::<usize>()]
        };
        for a in 0..D {
            let n = self.grid.cells()[a];
            velocity.component_mut(a).par_update(|face, u| {
                if matches!(
                    face_role(cells, &self.walls, a, face),
                    FaceRole::Interior | FaceRole::Dirichlet
                ) {
                    let upper = pressure_at(face, face[a] < n);
                    let mut lower_index = face;
                    lower_index[a] = face[a].saturating_sub(1);
                    let lower = pressure_at(lower_index, face[a] > 0);
                    *u -= (gradient_scale * (upper - lower)) as f32;
                }
            });
        }
        let divergence_after = self.max_divergence(velocity, source);
        Ok(ProjectionReport {
            solve,
            divergence_before,
            divergence_after,
        })
    }
}

/// What lies on one side of a face.
#[derive(Clone, Copy)]
enum Neighbor {
    Cell(CellKind),
    Wall(Wall),
}

/// The role of face `face` normal to `axis` for cell kinds `cells` and `walls`.
fn face_role<const D: usize>(
    cells: &Array<CellKind, D>,
    walls: &[[Wall; 2]; D],
    axis: usize,
    face: [usize; D],
) -> FaceRole {
    let n = cells.shape()[axis];
    let lower = if face[axis] > 0 {
        let mut c = face;
        c[axis] -= 1;
        Neighbor::Cell(cells[c])
    } else {
        Neighbor::Wall(walls[axis][0])
    };
    let upper = if face[axis] < n {
        Neighbor::Cell(cells[face])
    } else {
        Neighbor::Wall(walls[axis][1])
    };
    let other = match (lower, upper) {
        (Neighbor::Cell(CellKind::Fluid), other) | (other, Neighbor::Cell(CellKind::Fluid)) => {
            other
        }
        _ => return FaceRole::Inactive,
    };
    match other {
        Neighbor::Cell(CellKind::Fluid) => FaceRole::Interior,
        Neighbor::Cell(CellKind::Solid) | Neighbor::Wall(Wall::Closed) => FaceRole::Neumann,
        Neighbor::Cell(CellKind::Air) | Neighbor::Wall(Wall::Open) => FaceRole::Dirichlet,
    }
}
