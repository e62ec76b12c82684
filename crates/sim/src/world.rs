//! The world and its time step.

use crate::build;
use crate::fluid::{Fluid, FluidState};
use crate::melting::MeltReport;
use crate::options;
use crate::parameters::{self, array, domain_check, gas_parameters};
use crate::solids::{Solids, SolidsState, SolidsStep};
use crate::spec::WallSpec;
use crate::{SceneError, SceneSpec, TriangleMesh, build_shape};
use meltburn_fluid::{DivergenceBand, Fire, Liquid, Smoke, SmokeSource};
use meltburn_levelset::sample::{Boundary, linear};
use meltburn_levelset::shapes::SignedDistance;
use meltburn_levelset::{Array, Grid};
use meltburn_pressure::ProjectionReport;
use meltburn_pressure::Wall;
use std::time::Instant;

/// What one step of the world did.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldStep {
    /// Time after the step, s.
    pub time: f64,
    /// The step taken, s.
    pub dt: f64,
    /// The fluid's pressure projection (`None`: the fluid was at rest with
    /// nothing to move it, and was not stepped).
    pub projection: Option<ProjectionReport>,
    /// The coupled solve's (`None`: no solid is coupled two ways, or the
    /// fluid was not stepped).
    pub coupling: Option<ProjectionReport>,
    /// What the solids did (`None`: the scene has none).
    pub solids: Option<SolidsStep>,
    /// Largest fluid speed after the step, m/s.
    pub max_speed: f64,
    /// Marker particles of a liquid's particle level set (0 for a gas or fire).
    pub particles: usize,
    /// A liquid's droplets (0 for a gas or fire).
    pub droplets: usize,
    /// Wall-clock seconds of the step.
    pub seconds: f64,
    /// Wall-clock seconds of its projection (the coupled solve's included).
    pub projection_seconds: f64,
    /// Wall-clock seconds of the two-way coupling: the coupled solve and the
    /// forces on the solids' surfaces.
    pub coupling_seconds: f64,
    /// Wall-clock seconds of taking the state the step would restore if it
    /// failed.
    pub state_seconds: f64,
    /// Wall-clock seconds of melting: erosion, remeshing, releasing liquid.
    pub melt_seconds: f64,
    /// Wall-clock seconds of burning: the sheets' fuel band, their nodes'
    /// heat and reaction, and their erosion and remeshing.
    pub burn_seconds: f64,
}

/// Everything that evolves: enough to continue exactly where the world was.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldState<const D: usize> {
    /// Simulated time, s.
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// The fluid.
    pub fluid: FluidState<D>,
    /// The solids, if the scene has any.
    pub solids: Option<SolidsState>,
    /// The coupled solve's last pressure per cell, Pa (its next initial
    /// guess), if the scene has solids.
    pub coupling_pressure: Option<Vec<f64>>,
}

/// A scene being simulated.
#[derive(Debug)]
pub struct World<const D: usize> {
    spec: SceneSpec,
    grid: Grid<D>,
    fluid: Fluid<D>,
    obstacles: Vec<Box<dyn SignedDistance<D>>>,
    obstacle_distance: Array<f32, D>,
    solids: Option<Solids>,
    /// The fluid is a gas with no sources and nothing moving it: it stays
    /// at rest, and is not stepped.
    fluid_idle: bool,
    /// The liquid's volume at the start, m^3 (for what melting adds).
    initial_liquid: f64,
    /// Whether the heat field the scene names has been given
    /// ([`World::set_heat_field`]).
    heat_field_given: bool,
    /// The divergence band given through [`World::set_divergence_band`]; the
    /// burning sheets' fuel is added to it each step.
    given_band: Option<DivergenceBand<D>>,
    time: f64,
    steps: u64,
}

/// Half the width of the cube over which a burning sheet's vertex takes the
/// mean of the air's temperature, in cells: wider than the fuel it makes.
const AIR_SMOOTHING: f64 = 2.0;

/// How far from a burning sheet's alight vertices its fuel's divergence
/// reaches, in cells, and how deep the fuel it makes is (the authors' code:
/// 1.5 and 1.5).
const SHEET_FUEL_WIDTH: f64 = 1.5;
const SHEET_FUEL_DEPTH: f64 = 1.5;

/// A duration as it reads best: plainly from 1e-4 to 1e6, in exponent
/// notation otherwise.
fn seconds(value: f64) -> String {
    if (1e-4..1e6).contains(&value.abs()) {
        format!("{value}")
    } else {
        format!("{value:.3e}")
    }
}

/// Points in space as points of the grid's dimension (solids live in 3D
/// scenes only, so this drops nothing there).
fn in_grid<const D: usize>(points: &[[f64; 3]]) -> Vec<[f64; D]> {
    points
        .iter()
        .map(|p| std::array::from_fn(|a| p[a]))
        .collect()
}

/// How many times the CFL-limited step a step given explicitly may be: beyond
/// it the level set's and the solids' substeps, not the step, would set the
/// cost, and the flow would be meaningless.
pub const MAX_CFL_MULTIPLE: f64 = 100.0;

/// How much shorter than planned [`World::step_toward`] may make a step
/// whose solid solve failed (halving it each time) before the failure is
/// the frame's.
const SOLID_RETRY_DIVISOR: f64 = 16.0;

/// Refuses a grid whose fluid would not fit in memory. The bytes per cell
/// are the peak resident size of a run's first steps, measured from 48^3 to
/// 96^3 (gas 385, liquid 400 with its particles, fire 610), rounded up.
fn grid_fits<const D: usize>(grid: &Grid<D>, liquid: bool, fire: bool) -> Result<(), SceneError> {
    let (what, bytes_per_cell) = match (liquid, fire) {
        (true, _) => ("liquid", 450.0),
        (false, true) => ("fire", 650.0),
        (false, false) => ("gas", 400.0),
    };
    let cells: f64 = grid.cells().iter().map(|&n| n as f64).product();
    meltburn_mesh::memory::ensure_fits(
        || {
            let sizes: Vec<String> = grid.cells().iter().map(usize::to_string).collect();
            format!("a {} grid of {what}", sizes.join("x"))
        },
        cells * bytes_per_cell,
    )
    .map_err(|e| SceneError::invalid("resolution", format!("{e}: use a coarser resolution")))
}

impl<const D: usize> World<D> {
    /// Validates `spec` and builds its solvers; `meshes` are the triangle meshes
    /// that mesh shapes refer to by index.
    pub fn new(spec: SceneSpec, meshes: &[TriangleMesh]) -> Result<Self, SceneError> {
        let lower = array::<D>("lower", &spec.lower)?;
        let upper = array::<D>("upper", &spec.upper)?;
        let grid = options::domain(lower, upper, &spec.resolution)?;
        let gravity = array::<D>("gravity", &spec.gravity)?;
        if gravity.iter().any(|g| !g.is_finite()) {
            return Err(SceneError::invalid(
                "gravity",
                format!("must be finite, got {gravity:?}"),
            ));
        }
        if spec.walls.len() != D {
            return Err(SceneError::invalid(
                "walls",
                format!("needs a pair of sides for each of the {D} axes"),
            ));
        }
        let walls: [[Wall; 2]; D] = std::array::from_fn(|a| {
            spec.walls[a].map(|w| match w {
                WallSpec::Closed => Wall::Closed,
                WallSpec::Open => Wall::Open,
            })
        });
        let parameters = gas_parameters(&spec, gravity, walls)?;
        options::time_step(spec.cfl, spec.max_time_step, spec.max_steps_per_frame)?;
        // Melting makes liquid: a melting scene's fluid is a liquid.
        let melting = spec.melts();
        let liquid_scene = !spec.liquids.is_empty() || !spec.liquid_sources.is_empty() || melting;
        // A burning sheet makes fuel: its scene's fluid is a fire.
        let fire_scene = spec.fire.is_some()
            || !spec.fuels.is_empty()
            || !spec.ignitions.is_empty()
            || !spec.fuel_sources.is_empty()
            || spec.shells.iter().any(|s| s.burn.is_some());
        grid_fits(&grid, liquid_scene, fire_scene)?;

        let mut obstacles = Vec::with_capacity(spec.obstacles.len());
        for (i, s) in spec.obstacles.iter().enumerate() {
            let at = format!("obstacles[{i}]");
            let shape = build_shape::<D>(s, meshes, &at)?;
            domain_check(&format!("{at} ({})", s.kind()), &grid, &shape.bounds())?;
            obstacles.push(shape);
        }
        let mut sources = Vec::with_capacity(spec.smoke_sources.len());
        for (i, s) in spec.smoke_sources.iter().enumerate() {
            let at = format!("smoke_sources[{i}]");
            let shape = build::source_shape(&s.shape, &at, meshes, &grid)?;
            let velocity = s
                .velocity
                .as_deref()
                .map(|v| array::<D>(&format!("{at}.velocity"), v))
                .transpose()?;
            let source = SmokeSource {
                shape,
                density: s.density,
                temperature: s.temperature,
                velocity,
            };
            source
                .validate()
                .map_err(|e| parameters::of_source(&at, e))?;
            sources.push(source);
        }
        let obstacle_refs: Vec<&dyn SignedDistance<D>> =
            obstacles.iter().map(|o| o.as_ref()).collect();
        let obstacle_distance = meltburn_fluid::obstacles::signed_distance(&grid, &obstacle_refs);
        let (mut fluid, covered) = match (liquid_scene, fire_scene) {
            (true, true) => {
                return Err(SceneError::invalid(
                    "fuels",
                    "a scene cannot hold both liquid and fire yet: remove the liquids (and \
                     melting solids, which make liquid) or the fuel (and burning shells, \
                     which make fuel)",
                ));
            }
            (true, false) => {
                let (liquid, covered) = build::liquid(
                    &spec,
                    meshes,
                    &grid,
                    &parameters,
                    &obstacle_refs,
                    &obstacle_distance,
                )?;
                (Fluid::Liquid(Box::new(liquid)), covered)
            }
            (false, true) => {
                let (fire, covered) =
                    build::fire(&spec, meshes, &grid, &parameters, &obstacle_refs, &sources)?;
                (Fluid::Fire(Box::new(fire)), covered)
            }
            (false, false) => {
                let (gas, covered) = Smoke::new(&grid, parameters, &obstacle_refs, &sources)?;
                (Fluid::Gas(Box::new(gas)), covered)
            }
        };
        if let Some(i) = covered.iter().position(|&n| n == 0) {
            return Err(SceneError::invalid(
                format!("obstacles[{i}] ({})", spec.obstacles[i].kind()),
                format!(
                    "covers no cell centre: it is thinner than a cell (dx = {:.4} m) or lies outside the \
                     domain; enlarge it or raise the resolution",
                    grid.dx()
                ),
            ));
        }
        if fluid.solid().as_slice().iter().all(|&s| s) {
            return Err(SceneError::invalid(
                "obstacles",
                "fill the whole domain: no cell is left for the fluid",
            ));
        }
        let has_solids =
            !(spec.deformables.is_empty() && spec.rigids.is_empty() && spec.shells.is_empty());
        let mut solids = if !has_solids {
            None
        } else if D != 3 {
            return Err(SceneError::invalid(
                "solids",
                format!("deformable, rigid and shell solids live in 3D scenes; this one is {D}D"),
            ));
        } else {
            let g = array::<3>("gravity", &spec.gravity)?;
            if spec.solid_obstacles.len() != spec.obstacles.len() {
                return Err(SceneError::invalid(
                    "solid_obstacles",
                    format!(
                        "has {} entries for {} obstacles: give each obstacle as the solids meet it",
                        spec.solid_obstacles.len(),
                        spec.obstacles.len()
                    ),
                ));
            }
            Solids::new(&spec, meshes, g)?
        };
        if let (Some(solids), Some(liquid)) = (&mut solids, fluid.liquid_mut())
            && solids.any_melting()
        {
            let per_cell = liquid.parameters().particles.per_cell as f64;
            solids.seed_melt(grid.dx(), per_cell)?;
        }
        // A light sheet under water's weight, pressed one step behind, is
        // not stable yet (measured: a cloth catching a falling block of water
        // took 9 kN and flung it away).
        if fluid.liquid_mut().is_some()
            && let Some(i) = spec.shells.iter().position(|s| s.coupling == "two-way")
        {
            return Err(SceneError::invalid(
                format!("shells[{i}].coupling"),
                "a sheet in a liquid is coupled one way for now: give it coupling=\"one-way\" \
                 (it then holds the liquid back and moves it, and feels nothing of it)",
            ));
        }
        let fluid_idle =
            solids.is_some() && matches!(fluid, Fluid::Gas(_)) && spec.smoke_sources.is_empty();
        if let (Some(solids), false) = (&solids, fluid_idle) {
            // The fluid knows from the start where the solids are: a liquid
            // holds none of its volume inside them.
            let density = fluid.flow().density();
            fluid.set_moving_solids(solids.at_start(&grid, 0.0, density))?;
            if let Some(liquid) = fluid.liquid_mut() {
                liquid.continue_through_solids();
            }
        }
        let initial_liquid = fluid.liquid_mut().map_or(0.0, |l| l.volume());
        Ok(Self {
            spec,
            grid,
            fluid,
            obstacles,
            obstacle_distance,
            solids,
            fluid_idle,
            initial_liquid,
            heat_field_given: false,
            given_band: None,
            time: 0.0,
            steps: 0,
        })
    }

    /// The scene description.
    pub fn spec(&self) -> &SceneSpec {
        &self.spec
    }

    /// The grid.
    pub fn grid(&self) -> &Grid<D> {
        &self.grid
    }

    /// The fluid.
    pub fn fluid(&self) -> &Fluid<D> {
        &self.fluid
    }

    /// The fluid, mutable (to inject droplets, say).
    pub fn fluid_mut(&mut self) -> &mut Fluid<D> {
        &mut self.fluid
    }

    /// The gas, if the fluid is one.
    pub fn gas(&self) -> Option<&Smoke<D>> {
        match &self.fluid {
            Fluid::Gas(gas) => Some(gas),
            _ => None,
        }
    }

    /// The fire, if the fluid is one.
    pub fn fire(&self) -> Option<&Fire<D>> {
        match &self.fluid {
            Fluid::Fire(fire) => Some(fire),
            _ => None,
        }
    }

    /// The liquid, if the fluid is one.
    pub fn liquid(&self) -> Option<&Liquid<D>> {
        match &self.fluid {
            Fluid::Liquid(liquid) => Some(liquid),
            _ => None,
        }
    }

    /// Sets (or, with `None`, removes) the fire's divergence band: cells where
    /// `band < 0` become fuel and make gas at `rate` volumes per volume and
    /// second (Nguyen et al. 2002, section 4.2; burning solids feed fire this way).
    pub fn set_divergence_band(
        &mut self,
        band: Option<DivergenceBand<D>>,
    ) -> Result<(), SceneError> {
        match &mut self.fluid {
            Fluid::Fire(fire) => {
                fire.set_divergence_band(band.clone())?;
                self.given_band = band;
                Ok(())
            }
            _ => Err(SceneError::invalid(
                "divergence band",
                "only a fire scene (one with fuel) has a divergence band",
            )),
        }
    }

    /// The static obstacles.
    pub fn obstacles(&self) -> &[Box<dyn SignedDistance<D>>] {
        &self.obstacles
    }

    /// Signed distance to the nearest obstacle at each cell centre, m.
    pub fn obstacle_distance(&self) -> &Array<f32, D> {
        &self.obstacle_distance
    }

    /// The solids, if the scene has any.
    pub fn solids(&self) -> Option<&Solids> {
        self.solids.as_ref()
    }

    /// Whether the fluid is stepped: `false` for a gas with nothing to move it
    /// in a scene of solids.
    pub fn fluid_active(&self) -> bool {
        !self.fluid_idle
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The step the CFL condition and `max_time_step` allow now, s.
    pub fn stable_dt(&self) -> f64 {
        let cfl = self.spec.cfl;
        if self.fluid_idle {
            return self.spec.max_time_step;
        }
        self.fluid.max_stable_dt(cfl).min(self.spec.max_time_step)
    }

    /// Advances by `dt`, s, in the stages of Losasso et al. 2006, section
    /// VIII, one call each (`docs/ARCHITECTURE.md`, "One time step").
    ///
    /// `dt` may be at most the scene's `max_time_step` and at most
    /// [`MAX_CFL_MULTIPLE`] times the step the CFL condition allows now. A
    /// step that fails leaves the world as it was before it, so that it can
    /// be retried (with a shorter `dt`) or saved.
    pub fn step(&mut self, dt: f64) -> Result<WorldStep, SceneError> {
        if self.spec.heat_field.is_some() && !self.heat_field_given {
            return Err(SceneError::invalid(
                "heat_field",
                "the scene names a heat field whose values were never given: \
                 call set_heat_field before stepping",
            ));
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SceneError::invalid(
                "dt",
                format!("must be a positive number of seconds, got {dt}"),
            ));
        }
        let longest = self.spec.max_time_step;
        if dt > longest * (1.0 + 1e-9) {
            return Err(SceneError::invalid(
                "dt",
                format!(
                    "{} s is longer than the scene's max_time_step of {longest} s: \
                     take shorter steps or raise max_time_step",
                    seconds(dt)
                ),
            ));
        }
        let stable = self.stable_dt();
        if dt > MAX_CFL_MULTIPLE * stable {
            return Err(SceneError::invalid(
                "dt",
                format!(
                    "{} s is {:.3e} times the step the CFL condition allows now ({stable:.3e} s \
                     at cfl = {}); a step may be at most {MAX_CFL_MULTIPLE} times that",
                    seconds(dt),
                    dt / stable,
                    self.spec.cfl
                ),
            ));
        }
        self.transaction(dt)
    }

    /// [`World::advance`] once `dt` is known to be allowed, after taking the
    /// state that it restores if the step fails.
    fn transaction(&mut self, dt: f64) -> Result<WorldStep, SceneError> {
        let started = Instant::now();
        let before = self.state();
        let state_seconds = started.elapsed().as_secs_f64();
        match self.advance(dt, started) {
            Ok(report) => Ok(WorldStep {
                state_seconds,
                ..report
            }),
            Err(error) => {
                // The state was taken from this world a moment ago, so it fits.
                let _ = self.set_state(before);
                Err(error)
            }
        }
    }

    /// The stages of one step (begun at `started`, the state taken).
    fn advance(&mut self, dt: f64, started: Instant) -> Result<WorldStep, SceneError> {
        if self.steps == 0 {
            self.prime_coupling(dt)?;
        }
        // Where the solids start matters only to a fluid they move.
        let placement = match (&self.solids, self.fluid_idle) {
            (Some(solids), false) => Some(solids.placement()),
            _ => None,
        };
        let solids = self.advance_solids(dt)?;
        self.solids_into_fluid(placement, dt)?;
        let band_started = Instant::now();
        self.burning_into_fire(dt)?;
        let band_seconds = band_started.elapsed().as_secs_f64();
        let mut projection = match self.moving_fluid() {
            Some(fluid) => {
                fluid.advect_and_force(dt)?;
                Some(fluid.project(dt)?)
            }
            None => None,
        };
        let melt_started = Instant::now();
        let burn_seconds = self.phase_change(dt)?;
        let melt_seconds = melt_started.elapsed().as_secs_f64() - burn_seconds;
        if let Some(liquid) = self.moving_fluid().and_then(Fluid::liquid_mut) {
            liquid.correct_and_reseed(dt);
        }
        let forces_started = Instant::now();
        self.fluid_into_solids();
        if let Some((p, _)) = &mut projection {
            p.coupling_seconds += forces_started.elapsed().as_secs_f64();
        }
        self.time += dt;
        self.steps += 1;
        Ok(WorldStep {
            melt_seconds,
            burn_seconds: band_seconds + burn_seconds,
            ..self.report(dt, solids, projection, started)
        })
    }

    /// Stage 1c: the fuel the burning sheets make over the step, a band of
    /// divergence around their alight vertices in the fire's projection
    /// (section VII; `Solids::fuel_band`), beside any band given. Built from
    /// the state at the step's start, so a resumed run makes the same.
    fn burning_into_fire(&mut self, dt: f64) -> Result<(), SceneError> {
        let (Some(solids), Fluid::Fire(fire)) = (&mut self.solids, &mut self.fluid) else {
            return Ok(());
        };
        if !solids.any_burning() || D != 3 {
            return Ok(());
        }
        let dx = self.grid.dx();
        let grid3 = Grid::<3>::new(
            std::array::from_fn(|a| self.grid.lower()[a]),
            std::array::from_fn(|a| self.grid.upper()[a]),
            std::array::from_fn(|a| self.grid.cells()[a]),
        )
        .map_err(|e| SceneError::invalid("grid", e.to_string()))?;
        let fuel_density = fire.parameters().fuel_density;
        let made = solids.fuel_band(
            &grid3,
            dt,
            fuel_density,
            SHEET_FUEL_WIDTH * dx,
            SHEET_FUEL_DEPTH * dx,
        );
        let band = match (made, &self.given_band) {
            (None, given) => given.clone(),
            (Some((band, rate)), given) => {
                let shape = self.grid.cells();
                let mut band = Array::from_vec(shape, band)
                    .map_err(|e| SceneError::invalid("fuel band", e.to_string()))?;
                let mut rate = Array::from_vec(shape, rate)
                    .map_err(|e| SceneError::invalid("fuel band", e.to_string()))?;
                if let Some(given) = given {
                    for (((b, r), gb), gr) in band
                        .as_mut_slice()
                        .iter_mut()
                        .zip(rate.as_mut_slice())
                        .zip(given.band.as_slice())
                        .zip(given.rate.as_slice())
                    {
                        if *gb < 0.0 {
                            *r += *gr;
                        }
                        *b = b.min(*gb);
                    }
                }
                Some(DivergenceBand { band, rate })
            }
        };
        Ok(fire.set_divergence_band(band)?)
    }

    /// Stage 4, phase change (DESIGN.md, "One time step"): the melting
    /// bodies melt, and what they release joins the liquid
    /// (`crate::melting`), before the liquid's particle correction; the
    /// burning sheets burn first. The seconds the burning took.
    fn phase_change(&mut self, dt: f64) -> Result<f64, SceneError> {
        let burn_started = Instant::now();
        let mut burn_seconds = 0.0;
        if let Some(solids) = &mut self.solids
            && solids.any_burning()
        {
            let air = self.fluid.air_temperature();
            let grid = &self.grid;
            let reach = AIR_SMOOTHING * grid.dx();
            // The mean over a cube around the node, 2 * AIR_SMOOTHING cells
            // wide (the authors' code smooths the air's temperature): a burning
            // vertex sits in the cold fuel it makes, and feels the flame
            // around it.
            let sample = |x: [f64; 3]| {
                air.map(|t| {
                    let mut total = 0.0;
                    for corner in 0..27 {
                        let offset = [corner % 3, (corner / 3) % 3, corner / 9];
                        let p: [f64; D] =
                            std::array::from_fn(|a| x[a] + (offset[a] as f64 - 1.0) * reach);
                        let index = grid.index_coordinate(p, [0.5; D]);
                        total += f64::from(linear(t, index, [Boundary::Clamp; D]));
                    }
                    total / 27.0
                })
            };
            solids.burn(self.time, dt, &sample)?;
            burn_seconds = burn_started.elapsed().as_secs_f64();
        }
        let (Some(solids), Some(liquid)) = (&mut self.solids, self.fluid.liquid_mut()) else {
            return Ok(burn_seconds);
        };
        if !solids.any_melting() {
            return Ok(burn_seconds);
        }
        let hottest = liquid.temperature().map(|t| t.hottest());
        let sample = |x: [f64; 3]| liquid.temperature_at(std::array::from_fn(|a| x[a]));
        let all = solids.melt(dt, &sample, hottest)?;
        for released in all {
            let positions = in_grid::<D>(&released.positions);
            let velocities = in_grid::<D>(&released.velocities);
            liquid.add_melt(&positions, &velocities, &released.radii, released.volume);
        }
        Ok(burn_seconds)
    }

    /// Holds the cells at `values` (K, one per cell, in the cells' flat
    /// order) where they are above the ambient temperature: the scene's heat
    /// field (`Scene.add_heat` with a function). Only 3D solids melt, so a
    /// 2D scene refuses one; without solids it has nothing to heat.
    pub fn set_heat_field(&mut self, values: Vec<f32>) -> Result<(), SceneError> {
        let as3 = |v: &[f64]| -> Option<[f64; 3]> { v.try_into().ok() };
        let (Ok(cells), Some(lower), Some(upper)) = (
            <[usize; 3]>::try_from(self.grid.cells().as_slice()),
            as3(self.grid.lower().as_slice()),
            as3(self.grid.upper().as_slice()),
        ) else {
            return Err(SceneError::invalid(
                "heat_field",
                "needs a 3D scene: only 3D solids melt",
            ));
        };
        if values.len() != cells.iter().product::<usize>() {
            return Err(SceneError::invalid(
                "heat_field",
                format!(
                    "holds {} values; the grid has {cells:?} cells: give one temperature per cell",
                    values.len()
                ),
            ));
        }
        let field = Array::from_vec(cells, values)
            .map_err(|e| SceneError::invalid("heat_field", e.to_string()))?;
        if let Some(solids) = &mut self.solids {
            let grid = Grid::new(lower, upper, cells)
                .map_err(|e| SceneError::invalid("heat_field", e.to_string()))?;
            solids.set_heat_field(grid, field)?;
        }
        self.heat_field_given = true;
        Ok(())
    }

    /// The temperature per cell a melting body would feel there, K
    /// (`crate::melting::Felt`): the hottest heat region holding the cell's
    /// centre, else the liquid's own temperature in the liquid, else the
    /// ambient temperature. `None` unless the fluid is a liquid that carries
    /// a temperature or the scene has heat regions.
    pub fn felt_temperature(&self) -> Option<Array<f32, D>> {
        let liquid = self.liquid()?;
        let heat = self
            .solids
            .as_ref()
            .map(|s| s.heat())
            .filter(|h| !h.is_empty());
        if liquid.temperature().is_none() && heat.is_none() {
            return None;
        }
        let ambient = heat
            .map(|h| h.ambient())
            .or_else(|| liquid.temperature().map(|t| t.ambient()))?;
        let grid = liquid.grid();
        Some(Array::from_fn_par(grid.cells(), |i| {
            let p = grid.cell_center(i);
            let x: [f64; 3] = std::array::from_fn(|a| if a < D { p[a] } else { 0.0 });
            heat.and_then(|h| h.held(x))
                .or_else(|| liquid.temperature_at(p))
                .unwrap_or(ambient) as f32
        }))
    }

    /// What the burning sheets have burnt (`None`: none burns).
    pub fn burn_report(&self) -> Option<crate::BurnReport> {
        self.solids.as_ref()?.burn_report()
    }

    /// What melting has done so far, with the liquid gained since the start
    /// (`None`: nothing melts).
    pub fn melt_report(&self) -> Option<MeltReport> {
        let report = self.solids.as_ref()?.melt_report()?;
        Some(MeltReport {
            liquid_gained: self.liquid().map_or(0.0, |l| l.volume()) - self.initial_liquid,
            ..report
        })
    }

    /// Stage 3, the solids' side: the coupled solve's pressure on the
    /// surfaces of the solids coupled two ways gives the forces of their
    /// next step (`crate::coupling`); none acts where no solve ran.
    fn fluid_into_solids(&mut self) {
        let Some(solids) = &mut self.solids else {
            return;
        };
        let flow = self.fluid.flow();
        let pressure = (!self.fluid_idle)
            .then(|| flow.coupling_pressure())
            .flatten();
        let in_space = |x: [f64; 3]| -> [f64; D] {
            let mut at = [0.0; D];
            at.copy_from_slice(&x[..D]);
            at
        };
        let sample = pressure.map(|p| move |x: [f64; 3]| p.at(in_space(x)));
        let seen = |x: [f64; 3]| flow.coupling_pressure_seen(in_space(x));
        let sheets_pressed = D == 3 && !self.fluid_idle && flow.barrier().is_some();
        solids.take_fluid_forces(
            sample
                .as_ref()
                .filter(|_| D == 3)
                .map(|s| s as &dyn Fn([f64; 3]) -> f64),
            sheets_pressed.then_some(&seen as &dyn Fn([f64; 3]) -> Option<f64>),
            self.grid.dx(),
        );
    }

    /// Stage 1: the solids over the step (DESIGN.md, "One time step").
    fn advance_solids(&mut self, dt: f64) -> Result<Option<SolidsStep>, SceneError> {
        self.solids.as_mut().map(|s| s.step(dt)).transpose()
    }

    /// The solids, moved over the step `dt` from `placement` (none for a
    /// fluid that is not stepped), become the fluid's moving boundary: the cells they cover and their effective
    /// velocity (section VIII; `crate::boundary`).
    fn solids_into_fluid(
        &mut self,
        placement: Option<crate::solids::Placement>,
        dt: f64,
    ) -> Result<(), SceneError> {
        let (Some(solids), Some(placement)) = (&self.solids, placement) else {
            return Ok(());
        };
        let density = self.fluid.flow().density();
        let moving = solids.moving_boundary(&placement, &self.grid, dt, [0.0; 3], density);
        self.fluid.set_moving_solids(moving)
    }

    /// Before the first step, the forces of a coupled solve with the solids
    /// where they start (`Solids::at_start`), so that the solids' first
    /// step, which comes before the fluid's, does not go without them.
    fn prime_coupling(&mut self, dt: f64) -> Result<(), SceneError> {
        let Some(solids) = &self.solids else {
            return Ok(());
        };
        if self.fluid_idle || !solids.any_two_way() {
            return Ok(());
        }
        let moving = solids.at_start(&self.grid, dt, self.fluid.flow().density());
        self.fluid.set_moving_solids(moving)?;
        self.fluid.prime_coupling(dt)?;
        self.fluid_into_solids();
        Ok(())
    }

    /// The fluid, unless it is a gas with nothing to move it.
    fn moving_fluid(&mut self) -> Option<&mut Fluid<D>> {
        (!self.fluid_idle).then_some(&mut self.fluid)
    }

    /// What the step `dt` begun at `started` did, with the fluid's
    /// projection and the largest speed after it (none for a fluid at rest).
    fn report(
        &self,
        dt: f64,
        solids: Option<SolidsStep>,
        projection: Option<(meltburn_fluid::Projected, f64)>,
        started: Instant,
    ) -> WorldStep {
        let liquid = self.liquid();
        WorldStep {
            time: self.time,
            dt,
            projection_seconds: projection.as_ref().map_or(0.0, |(p, _)| p.seconds),
            coupling_seconds: projection.as_ref().map_or(0.0, |(p, _)| p.coupling_seconds),
            max_speed: projection.as_ref().map_or(0.0, |(_, speed)| *speed),
            coupling: projection.as_ref().and_then(|(p, _)| p.coupling.clone()),
            projection: projection.map(|(p, _)| p.report),
            solids,
            particles: liquid.map_or(0, |l| l.particles().len()),
            droplets: liquid.map_or(0, |l| l.droplets().len()),
            seconds: started.elapsed().as_secs_f64(),
            state_seconds: 0.0,
            melt_seconds: 0.0,
            burn_seconds: 0.0,
        }
    }

    /// One stable step toward `target` time that never passes it: when the
    /// remaining time is under two stable steps it is split in halves (so no
    /// sliver of a step is left), and the last step lands on `target` exactly.
    /// A step whose solid solve fails is undone and taken again at half the
    /// length, down to a sixteenth, before the error is returned.
    pub fn step_toward(&mut self, target: f64) -> Result<WorldStep, SceneError> {
        let remaining = target - self.time;
        if remaining.is_nan() || remaining <= 0.0 {
            return Err(SceneError::invalid(
                "target time",
                format!("{target} s is not after the current time {} s", self.time),
            ));
        }
        let stable = self.stable_dt();
        let limit = self.spec.max_steps_per_frame;
        if remaining / stable > limit as f64 {
            let cause = if stable < self.spec.max_time_step {
                let dx = self.grid.dx();
                format!(
                    "the CFL condition (cfl = {}) limits the step to {stable:.3e} s because the \
                     fluid moves at {:.3e} m/s: something drives the flow that fast (a large \
                     thermal_expansion, a hot or fast source, a strong force); lower it",
                    self.spec.cfl,
                    self.spec.cfl * dx / stable
                )
            } else {
                format!("max_time_step = {stable:.3e} s is that short: raise it")
            };
            return Err(SceneError::Stalled(format!(
                "reaching t = {target} s from {} s would take {:.3e} steps, more than \
                 max_steps_per_frame = {limit}: {cause}, or raise max_steps_per_frame",
                self.time,
                remaining / stable
            )));
        }
        let dt = if remaining <= stable {
            remaining
        } else if remaining < 2.0 * stable {
            0.5 * remaining
        } else {
            stable
        };
        // `dt` is at most the stable step, so `step`'s checks would pass.
        // Where a solid's implicit solve fails, the step (undone by the
        // transaction) is tried again shorter: the inertia `M / h^2` then
        // weighs more in its Newton matrix, which a crumpling sheet's
        // wrinkled elements had made too ill-conditioned to converge.
        let mut tried = dt;
        let mut report = loop {
            match self.transaction(tried) {
                Ok(report) => break report,
                Err(SceneError::SolidSolver(_)) if tried > dt / SOLID_RETRY_DIVISOR => {
                    tried *= 0.5;
                }
                Err(error) => return Err(error),
            }
        };
        if tried == remaining {
            self.time = target;
            report.time = target;
        }
        Ok(report)
    }

    /// A copy of the evolving state.
    pub fn state(&self) -> WorldState<D> {
        WorldState {
            time: self.time,
            steps: self.steps,
            fluid: self.fluid.state(),
            solids: self.solids.as_ref().map(Solids::state),
            coupling_pressure: self
                .solids
                .as_ref()
                .map(|_| self.fluid.flow().coupling_guess()),
        }
    }

    /// Continues from `state` (as saved by [`World::state`] for the same scene).
    pub fn set_state(&mut self, state: WorldState<D>) -> Result<(), SceneError> {
        if !(state.time.is_finite() && state.time >= 0.0) {
            return Err(SceneError::invalid(
                "state.time",
                format!("must be a non-negative number, got {}", state.time),
            ));
        }
        self.fluid.set_state(state.fluid)?;
        match (&mut self.solids, state.solids) {
            (Some(solids), Some(s)) => {
                solids.set_state(s)?;
                if let Some(p) = &state.coupling_pressure {
                    self.fluid.flow_mut().restore_coupling_guess(p)?;
                }
            }
            (None, None) => {}
            _ => {
                return Err(SceneError::invalid(
                    "state",
                    "belongs to a scene with other solids",
                ));
            }
        }
        self.time = state.time;
        self.steps = state.steps;
        Ok(())
    }
}
