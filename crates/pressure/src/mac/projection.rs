//! The pressure projection of a MAC velocity field.

use super::assembly::{Assembly, FaceRole};
use super::domain::{CellKind, Domain};
use crate::solver::{PoissonSolver, SolveReport, SolverKind, Tolerance};
use crate::{PoissonSystem, PressureError};
use meltburn_levelset::array::strides_of;
use meltburn_levelset::{Array, Grid, MacVelocity};
use rayon::prelude::*;

/// The result of one projection.
#[derive(Clone, Debug, PartialEq)]
pub struct ProjectionReport {
    /// What the linear solve did.
    pub solve: SolveReport,
    /// Largest `|div u - s|` over fluid cells before the projection, 1/s.
    pub divergence_before: f64,
    /// Largest `|div u - s|` over fluid cells after the projection, 1/s.
    pub divergence_after: f64,
}

/// The pressure projection of a MAC-grid fluid: `u <- u* - dt/rho grad p`, with
/// `p` solving the Poisson equation of the crate documentation, so that
/// `div u = s` in every fluid cell (with the flame front's velocity jump, on each
/// side of it).
///
/// The system is assembled by [`Projection::set_domain`] (once for static
/// obstacles, every step for a moving free surface), and the solver's
/// factorisation or preconditioner is kept while the system stays the same. The
/// last pressure is the next solve's initial guess.
#[derive(Debug)]
pub struct Projection<const D: usize> {
    grid: Grid<D>,
    assembly: Assembly<D>,
    solver: Box<dyn PoissonSolver<D>>,
    tolerance: Tolerance,
    pressure: Vec<f64>,
    rhs: Vec<f64>,
}

impl<const D: usize> Projection<D> {
    /// The projection of `domain` on `grid`, solved by `solver` to `tolerance`.
    pub fn new(
        grid: &Grid<D>,
        domain: &Domain<'_, D>,
        solver: SolverKind,
        tolerance: Tolerance,
    ) -> Result<Self, PressureError> {
        Ok(Self {
            grid: grid.clone(),
            assembly: Assembly::new(grid, domain)?,
            solver: solver.build(),
            tolerance,
            pressure: vec![0.0; grid.cell_count()],
            rhs: vec![0.0; grid.cell_count()],
        })
    }

    /// Reassembles for a new `domain` (the pressure is kept as initial guess).
    pub fn set_domain(&mut self, domain: &Domain<'_, D>) -> Result<(), PressureError> {
        self.assembly = Assembly::new_after(&self.assembly, &self.grid, domain)?;
        Ok(())
    }

    /// The grid.
    pub fn grid(&self) -> &Grid<D> {
        &self.grid
    }

    /// The cell kinds.
    pub fn cells(&self) -> &Array<CellKind, D> {
        self.assembly.cells()
    }

    /// The assembled system.
    pub fn system(&self) -> &PoissonSystem<D> {
        self.assembly.system()
    }

    /// The assembly (roles and coefficients of the faces).
    pub fn assembly(&self) -> &Assembly<D> {
        &self.assembly
    }

    /// The last pressure, Pa, per cell (zero outside the fluid).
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
        let strides = strides_of(self.grid.face_shape(axis));
        self.assembly
            .role(axis, (0..D).map(|b| face[b] * strides[b]).sum())
    }

    /// Sets every Neumann face, and every face inside a solid or a closed wall, to
    /// the velocity `solid(axis, face)` (zero for static obstacles and walls; the
    /// solid's velocity for moving ones).
    pub fn apply_solid_velocity(
        &self,
        velocity: &mut MacVelocity<D>,
        solid: impl Fn(usize, [usize; D]) -> f32 + Sync,
    ) {
        let cells = self.assembly.cells();
        for a in 0..D {
            let n = self.grid.cells()[a];
            let strides = strides_of(self.grid.face_shape(a));
            let roles = &self.assembly.roles[a];
            velocity.component_mut(a).par_update(|face, u| {
                let f: usize = (0..D).map(|b| face[b] * strides[b]).sum();
                let role = roles[f];
                let touches_solid = || {
                    let below = face[a] > 0 && {
                        let mut c = face;
                        c[a] -= 1;
                        cells[c] == CellKind::Solid
                    };
                    let above = face[a] < n && cells[face] == CellKind::Solid;
                    below || above
                };
                if role == FaceRole::Neumann || (role == FaceRole::Inactive && touches_solid()) {
                    *u = solid(a, face);
                }
            });
        }
    }

    /// `sum over faces of the outward normal velocity / dx` in fluid cell `c`,
    /// with the face velocities carried to the cell's side of a flame front.
    #[inline]
    fn divergence(&self, velocity: &MacVelocity<D>, c: usize) -> f64 {
        let index = self.assembly.cells().unravel(c);
        let mut flux = 0.0;
        let fuel = self.assembly.fuel_cells.as_ref().map(|f| f[c]);
        for a in 0..D {
            let strides = velocity.component(a).strides();
            let lower: usize = (0..D).map(|b| index[b] * strides[b]).sum();
            let upper = lower + strides[a];
            let u = velocity.component(a).as_slice();
            let (mut ul, mut uu) = (f64::from(u[lower]), f64::from(u[upper]));
            if let (Some(front), Some(fuel)) = (&self.assembly.front, fuel) {
                for (face, value) in [(lower, &mut ul), (upper, &mut uu)] {
                    let ff = front[a][face];
                    if ff.face_in_fuel != fuel {
                        // Fuel velocity + jump = burnt velocity.
                        let jump = f64::from(ff.velocity_jump);
                        *value += if fuel { -jump } else { jump };
                    }
                }
            }
            flux += uu - ul;
        }
        flux / self.grid.dx()
    }

    /// Largest `|div u - s|` over the fluid cells, 1/s (`s` in 1/s per cell).
    pub fn max_divergence(&self, velocity: &MacVelocity<D>, source: Option<&Array<f32, D>>) -> f64 {
        let system = self.assembly.system();
        (0..self.grid.cell_count())
            .into_par_iter()
            .with_min_len(4096)
            .filter(|&c| system.is_unknown(c))
            .map(|c| {
                let s = source.map_or(0.0, |s| f64::from(s.as_slice()[c]));
                (self.divergence(velocity, c) - s).abs()
            })
            .reduce(|| 0.0, f64::max)
    }

    /// Solves `A p = rhs` with the kept pressure as initial guess; `rhs` is the
    /// right-hand side of the crate documentation, in the cell layout.
    pub fn solve(&mut self, rhs: &mut [f64]) -> Result<SolveReport, PressureError> {
        self.solver.solve(
            self.assembly.system(),
            rhs,
            &mut self.pressure,
            &self.tolerance,
        )
    }

    /// Projects `velocity` (with Neumann faces already holding the solid
    /// velocity) so that `div u = source` in every fluid cell, for a step `dt`.
    pub fn project(
        &mut self,
        velocity: &mut MacVelocity<D>,
        dt: f64,
        source: Option<&Array<f32, D>>,
    ) -> Result<ProjectionReport, PressureError> {
        self.project_with_known(velocity, dt, source, None)
    }

    /// [`Projection::project`] with the pressure beyond each Dirichlet face
    /// `known(axis, face)`, Pa (`face` the linear index of the face normal
    /// to `axis`; `None`: zero beyond every one, as in air and beyond open
    /// walls). At a free surface the value is the interface's.
    pub fn project_with_known(
        &mut self,
        velocity: &mut MacVelocity<D>,
        dt: f64,
        source: Option<&Array<f32, D>>,
        known: Option<&(dyn Fn(usize, usize) -> f64 + Sync)>,
    ) -> Result<ProjectionReport, PressureError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(PressureError::Invalid {
                what: "the time step",
                value: dt,
                requirement: "must be a positive number of seconds",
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
        let dx = self.grid.dx();
        let scale = dx * dx / dt;
        let mut rhs = std::mem::take(&mut self.rhs);
        {
            let this = &*self;
            let system = this.assembly.system();
            let u = &*velocity;
            rhs.par_iter_mut()
                .enumerate()
                .with_min_len(4096)
                .for_each(|(c, b)| {
                    *b = if system.is_unknown(c) {
                        let s = source.map_or(0.0, |s| f64::from(s.as_slice()[c]));
                        scale * (s - this.divergence(u, c))
                    } else {
                        0.0
                    };
                });
        }
        self.rhs = rhs;
        let divergence_before = meltburn_linalg::vector::max_abs(&self.rhs) / scale;
        self.add_jump_terms();
        if let Some(known) = known {
            self.add_known_terms(known);
        }
        let solve = self.solver.solve(
            self.assembly.system(),
            &mut self.rhs,
            &mut self.pressure,
            &self.tolerance,
        )?;
        self.update_velocity(velocity, dt, known);
        let divergence_after = self.max_divergence(velocity, source);
        Ok(ProjectionReport {
            solve,
            divergence_before,
            divergence_after,
        })
    }

    /// `b_lower += beta s J`, `b_upper -= beta s J` on faces crossing the front.
    fn add_jump_terms(&mut self) {
        let Some(front) = &self.assembly.front else {
            return;
        };
        let cell_strides = self.assembly.cells().strides();
        for a in 0..D {
            let shape = self.grid.face_shape(a);
            let strides = strides_of(shape);
            for (f, ff) in front[a].iter().enumerate() {
                if ff.jump == 0.0 {
                    continue;
                }
                let face = meltburn_levelset::array::unravel(f, &shape, &strides);
                let upper: usize = (0..D).map(|b| face[b] * cell_strides[b]).sum();
                let lower = upper - cell_strides[a];
                let term = self.assembly.coefficients[a][f] * ff.jump;
                self.rhs[lower] += term;
                self.rhs[upper] -= term;
            }
        }
    }

    /// `b += beta p_known` in the fluid cell beside each Dirichlet face: the
    /// known pressure's part of `beta (p - p_known)`.
    fn add_known_terms(&mut self, known: &(dyn Fn(usize, usize) -> f64 + Sync)) {
        let cells = self.assembly.cells();
        let cell_strides = cells.strides();
        for a in 0..D {
            let n = self.grid.cells()[a];
            let shape = self.grid.face_shape(a);
            let strides = strides_of(shape);
            for (f, role) in self.assembly.roles[a].iter().enumerate() {
                if *role != FaceRole::Dirichlet {
                    continue;
                }
                let value = known(a, f);
                if value == 0.0 {
                    continue;
                }
                let face = meltburn_levelset::array::unravel(f, &shape, &strides);
                let upper = face[a] < n && cells[face] == CellKind::Fluid;
                let mut c = face;
                if !upper {
                    c[a] -= 1;
                }
                let cell: usize = (0..D).map(|b| c[b] * cell_strides[b]).sum();
                self.rhs[cell] += self.assembly.coefficients[a][f] * value;
            }
        }
    }

    /// `u -= dt/dx beta (p_upper - p_lower + s J)` on interior and Dirichlet
    /// faces, with `known` beyond the Dirichlet ones (zero without).
    fn update_velocity(
        &self,
        velocity: &mut MacVelocity<D>,
        dt: f64,
        known: Option<&(dyn Fn(usize, usize) -> f64 + Sync)>,
    ) {
        let pressure = &self.pressure;
        let cells = self.assembly.cells();
        let cell_strides = cells.strides();
        let scale = dt / self.grid.dx();
        for a in 0..D {
            let n = self.grid.cells()[a];
            let roles = &self.assembly.roles[a];
            let coefficients = &self.assembly.coefficients[a];
            let front = self.assembly.front.as_ref().map(|f| &f[a]);
            let face_strides = strides_of(self.grid.face_shape(a));
            // The pressure of a cell: the unknown in fluid, the known value (zero
            // without) in air and beyond an open wall.
            let at = |index: [usize; D], inside: bool, f: usize| -> f64 {
                if !inside || cells[index] != CellKind::Fluid {
                    return known.map_or(0.0, |k| k(a, f));
                }
                pressure[(0..D).map(|b| index[b] * cell_strides[b]).sum::<usize>()]
            };
            velocity.component_mut(a).par_update(|face, u| {
                let f: usize = (0..D).map(|b| face[b] * face_strides[b]).sum();
                if !matches!(roles[f], FaceRole::Interior | FaceRole::Dirichlet) {
                    return;
                }
                let upper = at(face, face[a] < n, f);
                let mut below = face;
                below[a] = face[a].saturating_sub(1);
                let lower = at(below, face[a] > 0, f);
                let jump = front.map_or(0.0, |front| front[f].jump);
                *u -= (scale * coefficients[f] * (upper - lower + jump)) as f32;
            });
        }
    }
}
