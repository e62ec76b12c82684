//! The world and its time step.

use crate::shapes::shared;
use crate::spec::WallSpec;
use crate::{SceneError, SceneSpec, TriangleMesh, build_shape};
use meltburn_fluid::{AdvectionScheme, GasParameters, Smoke, SmokeSource, SmokeState, StepReport};
use meltburn_levelset::shapes::{Aabb, SignedDistance};
use meltburn_levelset::{Array, Grid};
use meltburn_pressure::{SolverKind, Tolerance, Wall};

/// What one step of the world did.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldStep {
    /// Time after the step, s.
    pub time: f64,
    /// The gas's step.
    pub gas: StepReport,
}

/// Everything that evolves: enough to continue exactly where the world was.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldState<const D: usize> {
    /// Simulated time, s.
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// The gas.
    pub gas: SmokeState<D>,
}

/// A scene being simulated.
#[derive(Debug)]
pub struct World<const D: usize> {
    spec: SceneSpec,
    grid: Grid<D>,
    gas: Smoke<D>,
    obstacles: Vec<Box<dyn SignedDistance<D>>>,
    obstacle_distance: Array<f32, D>,
    time: f64,
    steps: u64,
}

fn array<const D: usize>(at: &str, v: &[f64]) -> Result<[f64; D], SceneError> {
    <[f64; D]>::try_from(v).map_err(|_| {
        SceneError::invalid(
            at,
            format!("has {} entries, the scene has {D} dimensions", v.len()),
        )
    })
}

fn positive(at: &str, v: f64, unit: &str) -> Result<f64, SceneError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(SceneError::invalid(
            at,
            format!("must be a positive number{unit}, got {v}"),
        ))
    }
}

fn non_negative(at: &str, v: f64) -> Result<f64, SceneError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(SceneError::invalid(
            at,
            format!("must be zero or positive, got {v}"),
        ))
    }
}

fn domain_check<const D: usize>(
    at: &str,
    grid: &Grid<D>,
    bounds: &Aabb<D>,
) -> Result<(), SceneError> {
    let domain = Aabb {
        min: grid.lower(),
        max: grid.upper(),
    };
    if bounds.overlaps(&domain) {
        Ok(())
    } else {
        Err(SceneError::invalid(
            at,
            format!(
                "lies wholly outside the domain {:?} to {:?} (its bounding box is {:?} to {:?})",
                domain.min, domain.max, bounds.min, bounds.max
            ),
        ))
    }
}

impl<const D: usize> World<D> {
    /// Validates `spec` and builds its solvers; `meshes` are the triangle meshes
    /// that mesh shapes refer to by index.
    pub fn new(spec: SceneSpec, meshes: &[TriangleMesh]) -> Result<Self, SceneError> {
        let lower = array::<D>("lower", &spec.lower)?;
        let upper = array::<D>("upper", &spec.upper)?;
        if spec.resolution.len() != D {
            return Err(SceneError::invalid(
                "resolution",
                format!(
                    "has {} entries, the scene has {D} dimensions",
                    spec.resolution.len()
                ),
            ));
        }
        let mut cells = [0usize; D];
        for (a, &n) in spec.resolution.iter().enumerate() {
            cells[a] = usize::try_from(n).ok().filter(|&n| n > 0).ok_or_else(|| {
                SceneError::invalid(
                    "resolution",
                    format!(
                        "must be positive along every axis, got {:?}",
                        spec.resolution
                    ),
                )
            })?;
        }
        let grid = Grid::new(lower, upper, cells)
            .map_err(|e| SceneError::invalid("domain", e.to_string()))?;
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
        let gas = &spec.gas;
        let ambient = positive(
            "gas.ambient_temperature",
            gas.ambient_temperature,
            " (kelvin)",
        )?;
        let mut parameters = GasParameters::air(gravity);
        parameters.buoyancy.ambient_temperature = ambient;
        parameters.buoyancy.thermal_expansion = match gas.thermal_expansion {
            Some(beta) => non_negative("gas.thermal_expansion", beta)?,
            None => 1.0 / ambient,
        };
        parameters.buoyancy.smoke_weight = non_negative("gas.smoke_weight", gas.smoke_weight)?;
        parameters.vorticity = non_negative("gas.vorticity", gas.vorticity)?;
        parameters.density = positive("gas.density", gas.density, " (kg/m^3)")?;
        parameters.advection = AdvectionScheme::parse(&gas.advection).ok_or_else(|| {
            SceneError::invalid(
                "gas.advection",
                format!(
                    "{:?} is not one of {:?}",
                    gas.advection,
                    AdvectionScheme::NAMES
                ),
            )
        })?;
        parameters.solver = SolverKind::parse(&gas.solver).ok_or_else(|| {
            SceneError::invalid(
                "gas.solver",
                format!("{:?} is not one of {:?}", gas.solver, SolverKind::NAMES),
            )
        })?;
        if !(gas.tolerance.is_finite() && gas.tolerance > 0.0 && gas.tolerance < 1.0) {
            return Err(SceneError::invalid(
                "gas.tolerance",
                format!("must lie between 0 and 1, got {}", gas.tolerance),
            ));
        }
        let max_iterations = usize::try_from(gas.max_iterations)
            .ok()
            .filter(|&n| n > 0)
            .ok_or_else(|| {
                SceneError::invalid(
                    "gas.max_iterations",
                    format!("must be at least 1, got {}", gas.max_iterations),
                )
            })?;
        parameters.tolerance = Tolerance {
            relative: gas.tolerance,
            absolute: 0.0,
            max_iterations,
        };
        parameters.walls = walls;
        positive("cfl", spec.cfl, "")?;
        positive("max_time_step", spec.max_time_step, " (seconds)")?;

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
            let shape = shared(build_shape::<D>(&s.shape, meshes, &format!("{at}.shape"))?);
            domain_check(
                &format!("{at}.shape ({})", s.shape.kind()),
                &grid,
                &shape.bounds(),
            )?;
            let velocity = s
                .velocity
                .as_deref()
                .map(|v| array::<D>(&format!("{at}.velocity"), v))
                .transpose()?;
            if velocity.is_some_and(|v| v.iter().any(|c| !c.is_finite())) {
                return Err(SceneError::invalid(
                    format!("{at}.velocity"),
                    "must be finite",
                ));
            }
            sources.push(SmokeSource {
                shape,
                density: non_negative(&format!("{at}.density"), s.density)?,
                temperature: positive(&format!("{at}.temperature"), s.temperature, " (kelvin)")?,
                velocity,
            });
        }
        let obstacle_refs: Vec<&dyn SignedDistance<D>> =
            obstacles.iter().map(|o| o.as_ref()).collect();
        let (gas, covered) = Smoke::new(&grid, parameters, &obstacle_refs, &sources)?;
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
        if gas.solid().as_slice().iter().all(|&s| s) {
            return Err(SceneError::invalid(
                "obstacles",
                "fill the whole domain: no cell is left for the gas",
            ));
        }
        let obstacle_distance = meltburn_fluid::obstacles::signed_distance(&grid, &obstacle_refs);
        Ok(Self {
            spec,
            grid,
            gas,
            obstacles,
            obstacle_distance,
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

    /// The gas.
    pub fn gas(&self) -> &Smoke<D> {
        &self.gas
    }

    /// The static obstacles.
    pub fn obstacles(&self) -> &[Box<dyn SignedDistance<D>>] {
        &self.obstacles
    }

    /// Signed distance to the nearest obstacle at each cell centre, m.
    pub fn obstacle_distance(&self) -> &Array<f32, D> {
        &self.obstacle_distance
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
        self.gas
            .max_stable_dt(self.spec.cfl)
            .min(self.spec.max_time_step)
    }

    /// Advances by `dt`, s.
    pub fn step(&mut self, dt: f64) -> Result<WorldStep, SceneError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SceneError::invalid(
                "dt",
                format!("must be a positive number of seconds, got {dt}"),
            ));
        }
        let gas = self.gas.step(dt)?;
        self.time += dt;
        self.steps += 1;
        Ok(WorldStep {
            time: self.time,
            gas,
        })
    }

    /// One stable step toward `target` time that never passes it: when the
    /// remaining time is under two stable steps it is split in halves (so no
    /// sliver of a step is left), and the last step lands on `target` exactly.
    pub fn step_toward(&mut self, target: f64) -> Result<WorldStep, SceneError> {
        let remaining = target - self.time;
        if remaining.is_nan() || remaining <= 0.0 {
            return Err(SceneError::invalid(
                "target time",
                format!("{target} s is not after the current time {} s", self.time),
            ));
        }
        let stable = self.stable_dt();
        let dt = if remaining <= stable {
            remaining
        } else if remaining < 2.0 * stable {
            0.5 * remaining
        } else {
            stable
        };
        let mut report = self.step(dt)?;
        if dt == remaining {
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
            gas: self.gas.state(),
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
        self.gas.set_state(state.gas)?;
        self.time = state.time;
        self.steps = state.steps;
        Ok(())
    }
}
