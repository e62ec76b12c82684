//! The incompressible flow every fluid shares: the MAC grid's face velocities,
//! the cells solids cover and the velocities they impose on their faces, the
//! pressure projection, and the CFL limit (`docs/ARCHITECTURE.md`, "The flow
//! core").
//!
//! The gas, the fire and the liquid each hold one [`Flow`] and add what is
//! theirs: the gas its smoke, heat and forces, the fire its front, the liquid
//! its particle level set. A step of any of them writes the advected velocity
//! into [`Flow::advected_mut`], swaps it in with [`Flow::finish_advection`], adds its
//! forces to [`Flow::velocity_mut`], and ends in [`Flow::project`], which
//! imposes the solid boundary ([`Flow::impose_boundary`], the one place where
//! solids set the fluid's Neumann faces) and makes the velocity divergence free.

use crate::FluidError;
use crate::coupling::{CoupledSolids, CouplingSolve, SurfacePressure};
use meltburn_levelset::advection::{
    AdvectionScheme, AdvectionScratch, Carried, Layout, advect_fields,
};
use meltburn_levelset::array::strides_of;
use meltburn_levelset::barrier::{Barrier, Sheets, visible_stencil};
use meltburn_levelset::extrapolate::extrapolate;
use meltburn_levelset::sample::Boundary;
use meltburn_levelset::velocity_advection::{NodeScratch, advect_velocity_at_nodes};
use meltburn_levelset::{Array, Grid, MacVelocity};
use meltburn_pressure::{
    CellKind, Density, Domain, FaceRole, Front, Projection, ProjectionReport, SolverKind,
    Tolerance, Wall,
};
use std::sync::Arc;
use std::time::Instant;

/// How the flow is solved: what the projection needs to know besides the cells.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlowSettings<const D: usize> {
    /// The domain's sides: `walls[a][0]` at the lower end of axis `a`.
    pub walls: [[Wall; 2]; D],
    /// Density of the fluid in the projection, kg/m^3 (the fuel's for a fire).
    pub density: f64,
    /// Pressure solver.
    pub solver: SolverKind,
    /// When the pressure solve stops.
    pub tolerance: Tolerance,
}

/// What separates two fluids inside the domain, for the projection.
#[derive(Clone, Copy, Debug)]
pub enum Interface<'a, const D: usize> {
    /// A liquid's free surface, the zero level of `phi` (negative in the
    /// liquid): the cells outside are air at zero pressure, with the second
    /// order ghost fluid condition at the surface (Gibou et al. 2002).
    FreeSurface(&'a Array<f32, D>),
    /// A flame front with its jumps (Nguyen et al. 2002, equations 3 and 4).
    Front(Front<'a, D>),
}

/// What a projection did.
#[derive(Clone, Debug, PartialEq)]
pub struct Projected {
    /// The projection's report.
    pub report: ProjectionReport,
    /// Wall-clock seconds of it, assembly included (and the coupled solve's).
    pub seconds: f64,
    /// The coupled solve's report, when solids are coupled two ways.
    pub coupling: Option<ProjectionReport>,
    /// Wall-clock seconds of the coupled solve, assembly and ghost values
    /// included.
    pub coupling_seconds: f64,
}

/// Solids moving through the fluid over a step (Losasso et al. 2006, section
/// VIII, after Guendelman et al. 2005): the cells whose centre they cover,
/// and on the faces of those cells the velocity the projection holds there,
/// the solids' effective velocity over the step (the motion they make from
/// its start to its end, divided by its length).
#[derive(Clone, Debug)]
pub struct MovingSolids<const D: usize> {
    /// Cells whose centre lies inside a moving solid.
    pub cells: Array<bool, D>,
    /// How much of each cell the solids fill, from 0 to 1 (for a liquid's
    /// volume, which does not count them).
    pub fraction: Array<f32, D>,
    /// The velocity of the solids on every face of the cells they cover, m/s
    /// (read only there).
    pub velocity: MacVelocity<D>,
    /// Those of the solids that the fluid pushes back (`None`: none does),
    /// for the coupled solve ([`crate::coupling`]).
    pub coupled: Option<CoupledSolids<D>>,
    /// Thin sheets among the solids (`None`: none is).
    pub sheets: Option<MovingSheets<D>>,
}

/// Thin sheets in the fluid (cloth, shells; Guendelman, Selle, Losasso and
/// Fedkiw 2005): thinner than a cell, they cover no cell but close the faces
/// whose segment between cell centres they cross, and nothing the flow
/// carries passes them.
#[derive(Clone, Debug)]
pub struct MovingSheets<const D: usize> {
    /// Per axis, the faces a sheet closes: Neumann faces of the projection,
    /// at the sheet's velocity ([`MovingSolids::velocity`] holds it there).
    pub closed: [Array<bool, D>; D],
    /// The sheets' triangles where they are at the end of the step, which
    /// the advection's characteristics and samples do not cross
    /// ([`meltburn_levelset::barrier`]).
    pub barrier: Arc<Sheets>,
}

/// The flow on a MAC grid: face velocities, the cells obstacles cover, the
/// face velocities the solids impose, and the pressure projection.
#[derive(Debug)]
pub struct Flow<const D: usize> {
    grid: Grid<D>,
    settings: FlowSettings<D>,
    velocity: MacVelocity<D>,
    /// The velocity at the end of the step, as advection builds it.
    advected: MacVelocity<D>,
    /// Cells whose centre lies inside a static obstacle.
    obstacles: Array<bool, D>,
    /// Cells whose centre lies inside an obstacle or a moving solid.
    solid: Array<bool, D>,
    /// The solids moving through the fluid this step.
    moving: Option<MovingSolids<D>>,
    /// Whether the cells the solids cover changed since the last assembly.
    solids_moved: bool,
    /// Faces of kinematic solids that move the fluid: `(axis, face, velocity)`.
    moving_faces: Vec<(usize, usize, f32)>,
    /// The cells' kinds in the last assembly.
    cells: Array<CellKind, D>,
    projection: Projection<D>,
    /// The coupled solve, once solids coupled two ways have met the fluid.
    coupling: Option<CouplingSolve<D>>,
    /// The coupled solve's initial pressure, kept until it first runs (as
    /// when resuming).
    coupling_guess: Option<Vec<f64>>,
}

impl<const D: usize> Flow<D> {
    /// Fluid at rest on `grid` around the cells `solid` covers, with the
    /// projection assembled for `interface` (none: one fluid fills the domain).
    pub fn new(
        grid: &Grid<D>,
        settings: FlowSettings<D>,
        solid: Array<bool, D>,
        interface: Option<Interface<'_, D>>,
    ) -> Result<Self, FluidError> {
        if solid.shape() != grid.cells() {
            return Err(FluidError::Shape {
                field: "obstacles",
                source: meltburn_levelset::array::ShapeError {
                    shape: grid.cells().to_vec(),
                    expected: grid.cell_count(),
                    actual: solid.len(),
                },
            });
        }
        let cells = kinds(&solid, interface.as_ref());
        let projection = Projection::new(
            grid,
            &domain(&cells, &settings, interface, None),
            settings.solver,
            settings.tolerance,
        )?;
        Ok(Self {
            grid: grid.clone(),
            settings,
            velocity: MacVelocity::zeros(grid),
            advected: MacVelocity::zeros(grid),
            obstacles: solid.clone(),
            solid,
            moving: None,
            solids_moved: false,
            moving_faces: Vec::new(),
            cells,
            projection,
            coupling: None,
            coupling_guess: None,
        })
    }

    /// The grid.
    pub fn grid(&self) -> &Grid<D> {
        &self.grid
    }

    /// Face velocities, m/s.
    pub fn velocity(&self) -> &MacVelocity<D> {
        &self.velocity
    }

    /// Face velocities, to add forces to, m/s.
    pub fn velocity_mut(&mut self) -> &mut MacVelocity<D> {
        &mut self.velocity
    }

    /// Face velocities, to add forces to, with the cells obstacles cover.
    pub fn velocity_and_solid_mut(&mut self) -> (&mut MacVelocity<D>, &Array<bool, D>) {
        (&mut self.velocity, &self.solid)
    }

    /// The velocity being built for the end of the step (advection's output).
    pub fn advected_mut(&mut self) -> &mut MacVelocity<D> {
        &mut self.advected
    }

    /// Makes the velocity built in [`Flow::advected_mut`] the current one.
    pub fn finish_advection(&mut self) {
        std::mem::swap(&mut self.velocity, &mut self.advected);
    }

    /// Which cells are inside obstacles or moving solids.
    pub fn solid(&self) -> &Array<bool, D> {
        &self.solid
    }

    /// Which cells the moving solids cover this step (`None`: no moving
    /// solid covers any).
    pub fn moving_cells(&self) -> Option<&Array<bool, D>> {
        self.moving.as_ref().map(|m| &m.cells)
    }

    /// How much of each cell the moving solids fill this step, 0 to 1.
    pub fn moving_fraction(&self) -> Option<&Array<f32, D>> {
        self.moving.as_ref().map(|m| &m.fraction)
    }

    /// The thin sheets in the fluid this step, as a barrier to what it
    /// carries (`None`: there is none).
    pub fn barrier(&self) -> Option<&dyn Barrier<D>> {
        self.moving
            .as_ref()
            .and_then(|m| m.sheets.as_ref())
            .map(|s| s.barrier.as_ref() as &dyn Barrier<D>)
    }

    /// The last projection's pressure at `point`, Pa: the multilinear blend
    /// of the fluid and air cells around it that it sees past the sheets
    /// ([`MovingSheets`]), reweighted; `None` if it sees none (as inside a
    /// solid).
    pub fn pressure_seen(&self, point: [f64; D]) -> Option<f64> {
        pressure_seen(&self.projection, self.barrier(), point)
    }

    /// [`Flow::pressure_seen`] of the last coupled solve (`None` also before
    /// one ran): what presses on the two-way sheets.
    pub fn coupling_pressure_seen(&self, point: [f64; D]) -> Option<f64> {
        let solve = self.coupling.as_ref()?;
        pressure_seen(&solve.projection, self.barrier(), point)
    }

    /// The fluid's density in the projection, kg/m^3.
    pub fn density(&self) -> f64 {
        self.settings.density
    }

    /// The projection (cell kinds, assembled system, last pressure).
    pub fn projection(&self) -> &Projection<D> {
        &self.projection
    }

    /// Pressure per cell of the last projection, Pa.
    pub fn pressure(&self) -> &[f64] {
        self.projection.pressure()
    }

    /// Which sides of the domain open to the outside, as advection takes them.
    pub fn open_walls(&self) -> [[bool; 2]; D] {
        std::array::from_fn(|a| {
            std::array::from_fn(|side| self.settings.walls[a][side] == Wall::Open)
        })
    }

    /// Sets the solids moving through the fluid over the next step (`None`:
    /// only the static obstacles): the cells they cover join the obstacles'
    /// as solid, and their faces hold the solids' velocity in the
    /// projection. The projection is assembled anew for the cells they
    /// cover.
    pub fn set_moving_solids(&mut self, moving: Option<MovingSolids<D>>) -> Result<(), FluidError> {
        if let Some(m) = &moving {
            if m.cells.shape() != self.grid.cells() {
                return Err(FluidError::Shape {
                    field: "moving solid cells",
                    source: meltburn_levelset::array::ShapeError {
                        shape: self.grid.cells().to_vec(),
                        expected: self.grid.cell_count(),
                        actual: m.cells.len(),
                    },
                });
            }
            if let Some(a) = (0..D)
                .find(|&a| m.velocity.component(a).shape() != self.velocity.component(a).shape())
            {
                let faces = self.velocity.component(a);
                return Err(FluidError::Shape {
                    field: "moving solid velocity",
                    source: meltburn_levelset::array::ShapeError {
                        shape: faces.shape().to_vec(),
                        expected: faces.len(),
                        actual: m.velocity.component(a).len(),
                    },
                });
            }
            if !m.velocity.all_finite() {
                return Err(FluidError::NonFinite("moving solid velocity"));
            }
            if let Some(coupled) = &m.coupled {
                coupled.check(&self.grid)?;
            }
        }
        let closed = |m: &Option<MovingSolids<D>>| {
            m.as_ref()
                .and_then(|m| m.sheets.as_ref())
                .map(|s| s.closed.clone())
        };
        if let Some(sheets) = moving.as_ref().and_then(|m| m.sheets.as_ref())
            && let Some(a) = (0..D).find(|&a| sheets.closed[a].shape() != self.grid.face_shape(a))
        {
            return Err(FluidError::Shape {
                field: "faces closed by sheets",
                source: meltburn_levelset::array::ShapeError {
                    shape: self.grid.face_shape(a).to_vec(),
                    expected: self.grid.face_shape(a).iter().product(),
                    actual: sheets.closed[a].len(),
                },
            });
        }
        self.solids_moved |= closed(&self.moving) != closed(&moving);
        // The mask is updated where it stands: no new array each step.
        let cells = moving.as_ref().map(|m| m.cells.as_slice());
        for (f, (s, &o)) in self
            .solid
            .as_mut_slice()
            .iter_mut()
            .zip(self.obstacles.as_slice())
            .enumerate()
        {
            let now = o || cells.is_some_and(|c| c[f]);
            self.solids_moved |= *s != now;
            *s = now;
        }
        self.moving = moving;
        Ok(())
    }

    /// Sets the faces through which kinematic solids move the fluid, `(axis,
    /// face, velocity)` with `face` the flat index of the face normal to
    /// `axis`: each projection holds them at that velocity.
    pub fn set_moving_faces(&mut self, faces: Vec<(usize, usize, f32)>) {
        self.moving_faces = faces;
    }

    /// Writes into [`Flow::advected_mut`] the velocity carried by itself over `dt`,
    /// advected at the grid nodes (one characteristic per node for all
    /// components; each face adds the mean change of its corner nodes, Losasso
    /// et al. 2006, section VIII).
    pub fn advect_at_nodes(
        &mut self,
        scheme: AdvectionScheme,
        dt: f64,
        nodes: &mut NodeScratch<D>,
    ) {
        let open = self.open_walls();
        let barrier = self
            .moving
            .as_ref()
            .and_then(|m| m.sheets.as_ref())
            .map(|s| s.barrier.as_ref() as &dyn Barrier<D>);
        advect_velocity_at_nodes(
            scheme,
            &self.velocity,
            dt,
            open,
            &mut self.advected,
            nodes,
            barrier,
        );
    }

    /// Writes into [`Flow::advected_mut`] each velocity component carried by the flow
    /// over `dt`, face by face (a liquid's, whose velocity beyond the surface
    /// is an extrapolation).
    pub fn advect_faces(
        &mut self,
        scheme: AdvectionScheme,
        dt: f64,
        scratch: &mut AdvectionScratch<D>,
    ) {
        let barrier = self
            .moving
            .as_ref()
            .and_then(|m| m.sheets.as_ref())
            .map(|s| s.barrier.as_ref() as &dyn Barrier<D>);
        for a in 0..D {
            advect_fields(
                scheme,
                &mut [Carried::new(
                    self.velocity.component(a),
                    self.advected.component_mut(a),
                    0.0,
                )],
                Layout::faces(a),
                &self.velocity,
                dt,
                scratch,
                barrier,
            );
        }
    }

    /// Adds `dt g` to every face.
    pub fn add_gravity(&mut self, gravity: [f64; D], dt: f64) {
        accelerate(&mut self.velocity, gravity, dt);
    }

    /// The solid boundary: every Neumann face, and every face inside a solid
    /// or a closed wall, takes the velocity of the solid it belongs to (zero
    /// for static obstacles and walls, the effective velocity for moving
    /// solids), and the faces of kinematic solids the velocity they move at.
    pub fn impose_boundary(&mut self) {
        match &self.moving {
            None => self
                .projection
                .apply_solid_velocity(&mut self.velocity, |_, _| 0.0),
            Some(moving) => {
                let obstacles = &self.obstacles;
                self.projection
                    .apply_solid_velocity(&mut self.velocity, |a, face| {
                        solid_face_velocity(obstacles, moving, a, face)
                    });
            }
        }
        for &(a, f, v) in &self.moving_faces {
            self.velocity.component_mut(a).as_mut_slice()[f] = v;
        }
    }

    /// The pressure projection of the step: reassembles for `interface` where
    /// it moves (`None`: the domain is as last assembled), imposes the solid
    /// boundary, and makes `div u = source` in every fluid cell (zero without
    /// a source). Fails if the velocity is not finite afterwards.
    pub fn project(
        &mut self,
        dt: f64,
        interface: Option<Interface<'_, D>>,
        source: Option<&Array<f32, D>>,
    ) -> Result<Projected, FluidError> {
        let started = Instant::now();
        // A free surface and moving solids change which cells are fluid.
        if self.solids_moved || matches!(interface, Some(Interface::FreeSurface(_))) {
            self.cells = kinds(&self.solid, interface.as_ref());
        }
        if interface.is_some() || self.solids_moved {
            let closed = self
                .moving
                .as_ref()
                .and_then(|m| m.sheets.as_ref())
                .map(|s| &s.closed);
            self.projection
                .set_domain(&domain(&self.cells, &self.settings, interface, closed))?;
            self.solids_moved = false;
        }
        // The coupled solve reads u* before the boundary overwrites it.
        let coupling_started = Instant::now();
        let coupling = self.solve_coupling(None, dt, interface, source)?;
        let coupling_seconds = coupling_started.elapsed().as_secs_f64();
        self.impose_boundary();
        let report = self.projection.project(&mut self.velocity, dt, source)?;
        let seconds = started.elapsed().as_secs_f64();
        if !self.velocity.all_finite() {
            return Err(FluidError::Unstable("infinite or NaN"));
        }
        Ok(Projected {
            report,
            seconds,
            coupling,
            coupling_seconds,
        })
    }

    /// The coupled solve before the first step (`crate::coupling`): with
    /// `u*` the velocity as it stands plus what `gravity` adds over `dt`,
    /// the pressure the solids set with [`Flow::set_moving_solids`] meet
    /// at the start, so that their first step already has the fluid's
    /// forces (a body at rest in still water starts held, not falling
    /// freely for a step). The velocity does not change.
    pub fn prime_coupling(
        &mut self,
        dt: f64,
        gravity: [f64; D],
        interface: Option<Interface<'_, D>>,
    ) -> Result<Option<ProjectionReport>, FluidError> {
        let mut start = self.velocity.clone();
        accelerate(&mut start, gravity, dt);
        self.solve_coupling(Some(&start), dt, interface, None)
    }

    /// The coupled solve of [`crate::coupling`], if solids coupled two ways
    /// are in the fluid this step: over the fluid and those solids, with
    /// `u*` the velocity as it stands (or `intermediate`).
    fn solve_coupling(
        &mut self,
        intermediate: Option<&MacVelocity<D>>,
        dt: f64,
        interface: Option<Interface<'_, D>>,
        source: Option<&Array<f32, D>>,
    ) -> Result<Option<ProjectionReport>, FluidError> {
        let u_star = intermediate.unwrap_or(&self.velocity);
        let Some(moving) = &self.moving else {
            return Ok(None);
        };
        let Some(coupled) = &moving.coupled else {
            return Ok(None);
        };
        let surface = match interface {
            Some(Interface::FreeSurface(phi)) => Some(phi),
            _ => None,
        };
        // A solid's cells out of the liquid (`crate::coupling`).
        let exposed = |i: [usize; D]| coupled.cells[i] && surface.is_some_and(|phi| phi[i] >= 0.0);
        let obstacles = &self.obstacles;
        let cells = Array::from_fn_par(obstacles.shape(), |i| {
            if obstacles[i] || (moving.cells[i] && !coupled.cells[i]) {
                CellKind::Solid
            } else if exposed(i) {
                CellKind::Air
            } else if coupled.cells[i] || surface.is_none_or(|phi| phi[i] < 0.0) {
                CellKind::Fluid
            } else {
                CellKind::Air
            }
        });
        // The surface runs through the solid's cells out of the liquid at
        // their centres, where their pressure is known.
        let through: Option<Array<f32, D>> = surface
            .map(|phi| Array::from_fn_par(phi.shape(), |i| if exposed(i) { 0.0 } else { phi[i] }));
        let (free_surface, front) = match interface {
            None => (None, None),
            Some(Interface::FreeSurface(_)) => (through.as_ref(), None),
            Some(Interface::Front(front)) => (None, Some(front)),
        };
        let domain = Domain {
            cells: &cells,
            walls: self.settings.walls,
            density: Density::WithSolids {
                fluid: self.settings.density,
                solids: &coupled.density,
            },
            free_surface,
            front,
            closed_faces: moving.sheets.as_ref().map(|s| &s.closed),
        };
        let solve = match &mut self.coupling {
            Some(solve) => {
                solve.projection.set_domain(&domain)?;
                solve
            }
            None => {
                let mut projection = Projection::new(
                    &self.grid,
                    &domain,
                    self.settings.solver,
                    self.settings.tolerance,
                )?;
                if let Some(guess) = self.coupling_guess.take() {
                    projection.set_pressure(&guess)?;
                }
                self.coupling.insert(CouplingSolve {
                    projection,
                    velocity: MacVelocity::zeros(&self.grid),
                    surface: SurfacePressure::zeros(&self.grid),
                })
            }
        };
        // u_cp: u* in the fluid, the solids' own velocity on their faces.
        for a in 0..D {
            let target = solve.velocity.component_mut(a).as_mut_slice();
            target.copy_from_slice(u_star.component(a).as_slice());
            let inside = coupled.velocity.component(a).as_slice();
            for ((u, &v), &rho) in target
                .iter_mut()
                .zip(inside)
                .zip(coupled.density[a].as_slice())
            {
                if rho > 0.0 {
                    *u = v;
                }
            }
        }
        solve
            .projection
            .apply_solid_velocity(&mut solve.velocity, |a, face| {
                solid_face_velocity(obstacles, moving, a, face)
            });
        // Nothing is sourced inside the solids.
        let masked: Option<Array<f32, D>> = source
            .map(|s| Array::from_fn_par(s.shape(), |i| if coupled.cells[i] { 0.0 } else { s[i] }));
        // Beyond a face from the solid's wetted cells into its cells out of
        // the liquid, the weight of the solid above; zero elsewhere.
        let n = self.grid.cells();
        let face_strides: [[usize; D]; D] =
            std::array::from_fn(|a| strides_of(self.grid.face_shape(a)));
        let face_shapes: [[usize; D]; D] = std::array::from_fn(|a| self.grid.face_shape(a));
        let known = |a: usize, f: usize| -> f64 {
            let face = meltburn_levelset::array::unravel(f, &face_shapes[a], &face_strides[a]);
            let mut below = face;
            if face[a] == 0 || face[a] >= n[a] {
                return 0.0;
            }
            below[a] -= 1;
            let (l, u) = (exposed(below), exposed(face));
            match (l, u) {
                (true, false) if coupled.cells[face] => f64::from(coupled.weight[below]),
                (false, true) if coupled.cells[below] => f64::from(coupled.weight[face]),
                _ => 0.0,
            }
        };
        let report = solve.projection.project_with_known(
            &mut solve.velocity,
            dt,
            masked.as_ref(),
            surface
                .is_some()
                .then_some(&known as &(dyn Fn(usize, usize) -> f64 + Sync)),
        )?;
        solve.surface.fill(
            solve.projection.pressure(),
            &cells,
            &self.settings.walls,
            u_star,
            &solve.velocity,
            self.settings.density,
            &coupled.density,
            dt,
        );
        Ok(Some(report))
    }

    /// The pressure of the last coupled solve, with its ghost values, to
    /// sample on the solids' surfaces (`None` before solids coupled two ways
    /// first met the fluid).
    pub fn coupling_pressure(&self) -> Option<&SurfacePressure<D>> {
        self.coupling.as_ref().map(|c| &c.surface)
    }

    /// The coupled solve's last pressure per cell, Pa (its next initial
    /// guess; zeros before it first ran).
    pub fn coupling_guess(&self) -> Vec<f64> {
        match (&self.coupling, &self.coupling_guess) {
            (Some(c), _) => c.projection.pressure().to_vec(),
            (None, Some(guess)) => guess.clone(),
            (None, None) => vec![0.0; self.grid.cell_count()],
        }
    }

    /// Restores the coupled solve's initial guess (as when resuming).
    pub fn restore_coupling_guess(&mut self, pressure: &[f64]) -> Result<(), FluidError> {
        if pressure.len() != self.grid.cell_count() {
            return Err(FluidError::Shape {
                field: "coupling pressure",
                source: meltburn_levelset::array::ShapeError {
                    shape: self.grid.cells().to_vec(),
                    expected: self.grid.cell_count(),
                    actual: pressure.len(),
                },
            });
        }
        if pressure.iter().any(|p| !p.is_finite()) {
            return Err(FluidError::NonFinite("coupling pressure"));
        }
        match &mut self.coupling {
            Some(c) => c.projection.set_pressure(pressure)?,
            None => self.coupling_guess = Some(pressure.to_vec()),
        }
        Ok(())
    }

    /// Carries the velocity from the faces the projection updated `layers`
    /// cells into the air (zero beyond), then imposes the solid boundary again.
    pub fn extrapolate_into_air(&mut self, layers: usize) {
        let assembly = self.projection.assembly();
        for a in 0..D {
            let mut known: Vec<bool> = (0..self.velocity.component(a).len())
                .map(|f| {
                    matches!(
                        assembly.role(a, f),
                        FaceRole::Interior | FaceRole::Dirichlet
                    )
                })
                .collect();
            extrapolate(self.velocity.component_mut(a), &mut known, layers);
            // Beyond the layers the air's velocity is not needed; hold it at zero.
            for (u, k) in self
                .velocity
                .component_mut(a)
                .as_mut_slice()
                .iter_mut()
                .zip(&known)
            {
                if !k {
                    *u = 0.0;
                }
            }
        }
        self.impose_boundary();
    }

    /// The largest step the CFL condition allows for CFL number `cfl`, with
    /// `speed` the fastest the fluid moves or is made to move and
    /// `acceleration` a bound on its body forces: `cfl dx / (speed + sqrt(dx
    /// a))`, the second term the speed the forces add within a step (Bridson,
    /// *Fluid Simulation for Computer Graphics*, section 3.2). Infinite for a
    /// fluid at rest with nothing to move it.
    pub fn stable_dt(&self, cfl: f64, speed: f64, acceleration: f64) -> f64 {
        let dx = self.grid.dx();
        let bound = speed + (dx * acceleration).sqrt();
        if bound > 0.0 {
            cfl * dx / bound
        } else {
            f64::INFINITY
        }
    }

    /// `velocity` as face velocities of this grid, if it has their shapes and
    /// finite values (to restore a state).
    pub fn checked_velocity(&self, velocity: MacVelocity<D>) -> Result<MacVelocity<D>, FluidError> {
        let velocity = MacVelocity::from_components(&self.grid, velocity.into_components())
            .map_err(|source| FluidError::Shape {
                field: "velocity",
                source,
            })?;
        if !velocity.all_finite() {
            return Err(FluidError::NonFinite("velocity"));
        }
        Ok(velocity)
    }

    /// Restores the velocity (from [`Flow::checked_velocity`]) and the kept
    /// pressure; nothing changes if the pressure is refused.
    pub fn restore(
        &mut self,
        velocity: MacVelocity<D>,
        pressure: &[f64],
    ) -> Result<(), FluidError> {
        self.projection.set_pressure(pressure)?;
        self.velocity = velocity;
        Ok(())
    }
}

/// The pressure of `projection` at `point`, Pa, from the fluid and air cells
/// of its stencil that `point` sees past `barrier`, reweighted.
fn pressure_seen<const D: usize>(
    projection: &Projection<D>,
    barrier: Option<&dyn Barrier<D>>,
    point: [f64; D],
) -> Option<f64> {
    struct Open;
    impl<const D: usize> Barrier<D> for Open {
        fn crossing(&self, _: [f64; D], _: [f64; D]) -> Option<f64> {
            None
        }
        fn near(&self, _: [f64; D]) -> bool {
            false
        }
    }
    let grid = projection.grid();
    let x = grid.index_coordinate(point, [0.5; D]);
    let stencil = visible_stencil(
        grid.cells(),
        x,
        [Boundary::Clamp; D],
        point,
        |c| grid.cell_center(c),
        barrier.unwrap_or(&Open),
    )?;
    let kinds = projection.cells();
    let pressure = projection.pressure();
    let (mut sum, mut weight) = (0.0, 0.0);
    for (&c, &w) in stencil.samples[..stencil.count]
        .iter()
        .zip(&stencil.weights)
    {
        if kinds[c] != CellKind::Solid {
            sum += w * pressure[kinds.linear(c)];
            weight += w;
        }
    }
    (weight > 0.0).then(|| sum / weight)
}

/// Adds `dt g` to every face of `velocity`.
fn accelerate<const D: usize>(velocity: &mut MacVelocity<D>, gravity: [f64; D], dt: f64) {
    for (a, g) in gravity.iter().enumerate() {
        let g = (g * dt) as f32;
        if g != 0.0 {
            for u in velocity.component_mut(a).as_mut_slice() {
                *u += g;
            }
        }
    }
}

/// The velocity a face of a solid holds: the moving solids' where one
/// touches it or a sheet closes it, zero where a static obstacle does (a face of a static obstacle
/// keeps still even where a moving solid touches it).
fn solid_face_velocity<const D: usize>(
    obstacles: &Array<bool, D>,
    moving: &MovingSolids<D>,
    a: usize,
    face: [usize; D],
) -> f32 {
    let below = (face[a] > 0).then(|| {
        let mut c = face;
        c[a] -= 1;
        c
    });
    let above = (face[a] < obstacles.shape()[a]).then_some(face);
    let static_side = below.iter().chain(above.iter()).any(|&c| obstacles[c]);
    let sheet = moving.sheets.as_ref().is_some_and(|s| s.closed[a][face]);
    let moving_side = sheet || below.iter().chain(above.iter()).any(|&c| moving.cells[c]);
    if moving_side && !static_side {
        moving.velocity.component(a)[face]
    } else {
        0.0
    }
}

/// The cells' kinds: solid inside obstacles, air outside a free surface, fluid
/// elsewhere.
fn kinds<const D: usize>(
    solid: &Array<bool, D>,
    interface: Option<&Interface<'_, D>>,
) -> Array<CellKind, D> {
    let surface = match interface {
        Some(Interface::FreeSurface(phi)) => Some(*phi),
        _ => None,
    };
    Array::from_fn_par(solid.shape(), |i| {
        if solid[i] {
            CellKind::Solid
        } else if surface.is_none_or(|phi| phi[i] < 0.0) {
            CellKind::Fluid
        } else {
            CellKind::Air
        }
    })
}

fn domain<'a, const D: usize>(
    cells: &'a Array<CellKind, D>,
    settings: &FlowSettings<D>,
    interface: Option<Interface<'a, D>>,
    closed_faces: Option<&'a [Array<bool, D>; D]>,
) -> Domain<'a, D> {
    let (free_surface, front) = match interface {
        None => (None, None),
        Some(Interface::FreeSurface(phi)) => (Some(phi), None),
        Some(Interface::Front(front)) => (None, Some(front)),
    };
    Domain {
        cells,
        walls: settings.walls,
        density: Density::Uniform(settings.density),
        free_surface,
        front,
        closed_faces,
    }
}

/// A fluid's whole step: its `stages` in order, the wall-clock seconds they
/// took written into their report's `seconds`.
pub(crate) fn timed_step<R>(
    stages: impl FnOnce() -> Result<R, FluidError>,
    seconds: impl FnOnce(&mut R) -> &mut f64,
) -> Result<R, FluidError> {
    let started = Instant::now();
    let mut report = stages()?;
    *seconds(&mut report) = started.elapsed().as_secs_f64();
    Ok(report)
}
