//! Physical parameters from the scene description. Each is defined and
//! checked once, by the solver that uses it (`GasParameters::validate`,
//! `LiquidParameters::validate`, `FireParameters::validate`); here the
//! description's values become those parameters (names into choices, whole
//! numbers into counts), and the solver's error gains the path of the value
//! at fault.

use crate::spec::{ClothSpec, ElasticSpec, FireSpec, GasSpec, LiquidSpec};
use crate::{SceneError, SceneSpec};
use crate::{options, solids};
use meltburn_fluid::{
    AdvectionScheme, FireParameters, FluidError, FuelSource, GasParameters, LiquidParameters,
    SmokeSource, choice,
};
use meltburn_levelset::Grid;
use meltburn_levelset::particle_level_set::LevelSetScheme;
use meltburn_levelset::shapes::Aabb;
use meltburn_pressure::{SolverKind, Tolerance, Wall};
use meltburn_solid::{RigidMaterial, SolidError};

pub(crate) fn array<const D: usize>(at: &str, v: &[f64]) -> Result<[f64; D], SceneError> {
    <[f64; D]>::try_from(v).map_err(|_| {
        SceneError::invalid(
            at,
            format!("has {} entries, the scene has {D} dimensions", v.len()),
        )
    })
}

pub(crate) fn domain_check<const D: usize>(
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

/// A whole number from the description as a count, or the error that says
/// it must be one.
fn count<T: TryFrom<i64>>(name: &'static str, value: i64) -> Result<T, FluidError> {
    T::try_from(value).map_err(|_| FluidError::Parameter {
        name,
        value: value as f64,
        requirement: "must be a whole number from 0 up",
    })
}

/// `error` with the path `part.name` of the parameter at fault (just its
/// name without a `part`), where it is one.
fn at(part: Option<&str>, error: FluidError) -> SceneError {
    match (error.parameter(), part) {
        (Some((name, what)), Some(part)) => SceneError::invalid(format!("{part}.{name}"), what),
        (Some((name, what)), None) => SceneError::invalid(name, what),
        (None, _) => SceneError::from(error),
    }
}

/// `error` from the source at `at` (`smoke_sources[2]`), naming the value.
pub(crate) fn of_source(at: &str, error: FluidError) -> SceneError {
    match error.parameter() {
        Some((name, what)) => SceneError::invalid(at, format!("{name} {what}")),
        None => SceneError::from(error),
    }
}

/// The gas's parameters from its description (not yet checked).
fn gas<const D: usize>(
    gas: &GasSpec,
    gravity: [f64; D],
    walls: [[Wall; 2]; D],
) -> Result<GasParameters<D>, FluidError> {
    let mut p = GasParameters::air(gravity);
    p.buoyancy.ambient_temperature = gas.ambient_temperature;
    p.buoyancy.thermal_expansion = gas
        .thermal_expansion
        .unwrap_or(1.0 / gas.ambient_temperature);
    p.buoyancy.smoke_weight = gas.smoke_weight;
    p.vorticity = gas.vorticity;
    p.density = gas.density;
    p.advection = choice(
        "advection",
        &gas.advection,
        AdvectionScheme::parse,
        AdvectionScheme::NAMES,
    )?;
    p.solver = choice("solver", &gas.solver, SolverKind::parse, SolverKind::NAMES)?;
    p.tolerance = Tolerance {
        relative: gas.tolerance,
        absolute: 0.0,
        max_iterations: count("max_iterations", gas.max_iterations)?,
    };
    p.walls = walls;
    Ok(p)
}

/// The liquid's parameters from its description (not yet checked); the
/// pressure solver's settings are the gas's (one solver for the scene).
fn liquid<const D: usize>(
    spec: Option<&LiquidSpec>,
    gas: &GasParameters<D>,
) -> Result<LiquidParameters<D>, FluidError> {
    let mut p = LiquidParameters::water(gas.buoyancy.gravity);
    p.walls = gas.walls;
    p.solver = gas.solver;
    p.tolerance = gas.tolerance;
    if let Some(l) = spec {
        p.density = l.density;
        p.advection = choice(
            "advection",
            &l.advection,
            AdvectionScheme::parse,
            AdvectionScheme::NAMES,
        )?;
        p.level_set = choice(
            "level_set",
            &l.level_set,
            LevelSetScheme::parse,
            LevelSetScheme::NAMES,
        )?;
        if let Some(n) = l.particles_per_cell {
            p.particles.per_cell = count("particles_per_cell", n)?;
        }
        p.reinitialize_every = count("reinitialize_every", l.reinitialize_every)?;
        p.particles.seed = count("seed", l.seed)?;
        p.volume_control = l.volume_control;
    }
    Ok(p)
}

/// The fire's parameters from its description (not yet checked), in `gas`.
fn fire<const D: usize>(
    spec: Option<&FireSpec>,
    gas: &GasParameters<D>,
) -> Result<FireParameters<D>, FluidError> {
    let mut p = FireParameters::typical(gas.buoyancy.gravity);
    p.gas = gas.clone();
    if let Some(f) = spec {
        p.flame_speed = f.flame_speed;
        p.markstein_length = f.markstein_length;
        p.fuel_density = f.fuel_density;
        p.burnt_density = f.burnt_density;
        p.fuel_temperature = f.fuel_temperature;
        p.max_temperature = f.max_temperature;
        p.cooling = f.cooling;
        p.smoke_yield = f.smoke_yield;
        p.reinitialize_every = count("reinitialize_every", f.reinitialize_every)?;
    }
    Ok(p)
}

/// The scene's gas, checked.
pub(crate) fn gas_parameters<const D: usize>(
    spec: &SceneSpec,
    gravity: [f64; D],
    walls: [[Wall; 2]; D],
) -> Result<GasParameters<D>, SceneError> {
    let p = gas(&spec.gas, gravity, walls).map_err(|e| at(Some("gas"), e))?;
    p.validate().map_err(|e| at(Some("gas"), e))?;
    Ok(p)
}

/// The scene's liquid, checked, with the gas's pressure solver.
pub(crate) fn liquid_parameters<const D: usize>(
    spec: &SceneSpec,
    gas: &GasParameters<D>,
) -> Result<LiquidParameters<D>, SceneError> {
    let p = liquid(spec.liquid.as_ref(), gas).map_err(|e| at(Some("liquid"), e))?;
    p.validate().map_err(|e| at(Some("liquid"), e))?;
    Ok(p)
}

/// The scene's fire, checked, in the scene's gas.
pub(crate) fn fire_parameters<const D: usize>(
    spec: &SceneSpec,
    gas: &GasParameters<D>,
) -> Result<FireParameters<D>, SceneError> {
    let p = fire(spec.fire.as_ref(), gas).map_err(|e| at(Some("fire"), e))?;
    p.validate().map_err(|e| at(Some("fire"), e))?;
    Ok(p)
}

/// The parts of a scene [`check_parameters`] checks.
pub const PARTS: [&str; 15] = [
    "gas",
    "liquid",
    "fire",
    "elastic",
    "cloth",
    "rigid",
    "smoke_source",
    "fuel_source",
    "domain",
    "time_step",
    "deformable",
    "rigid_body",
    "shell",
    "melt",
    "burn",
];

/// A source's values, as a user sets them.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct SourceValues {
    #[serde(default)]
    density: f64,
    #[serde(default)]
    temperature: f64,
    #[serde(default)]
    rate: f64,
    /// A fuel source's direction (a nozzle's), if it has one.
    #[serde(default)]
    direction: Option<Vec<f64>>,
}

/// A domain's box and resolution, as a user sets them.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct DomainValues {
    lower: Vec<f64>,
    upper: Vec<f64>,
    resolution: Vec<i64>,
}

/// The options of a scene's time step, or of one solid, as a user sets them.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct OptionValues {
    #[serde(default = "one")]
    cfl: f64,
    #[serde(default = "one")]
    max_time_step: f64,
    #[serde(default = "max_steps_per_frame")]
    max_steps_per_frame: i64,
    #[serde(default)]
    wall_friction: Option<f64>,
    #[serde(default = "one")]
    spacing: f64,
    #[serde(default)]
    levels: i64,
    #[serde(default = "one")]
    max_step: f64,
    #[serde(default)]
    newton_iterations: Option<i64>,
}

fn one() -> f64 {
    1.0
}

fn max_steps_per_frame() -> i64 {
    options::MAX_STEPS_PER_FRAME
}

/// A rigid body's material, as a user sets it.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RigidValues {
    density: f64,
    restitution: f64,
    friction: f64,
}

/// Checks a gas's, a liquid's or a fire's parameters, a solid's material, a
/// smoke or fuel source's values, or the options of the time step or of a
/// solid, on their own (`part` one of [`PARTS`], `json` its description), as
/// a user sets them: the error's `at` names the parameter. A fire is checked
/// without the gas around it (a scene checks that its products are hotter
/// than its air).
pub fn check_parameters(part: &str, json: &str) -> Result<(), SceneError> {
    if !PARTS.contains(&part) {
        return Err(SceneError::invalid(
            "part",
            format!("{part:?} is not one of {PARTS:?}"),
        ));
    }
    let format = |e: serde_json::Error| SceneError::Format(e.to_string());
    let named = |e: FluidError| at(None, e);
    let walls = [[Wall::Closed; 2]; 3];
    let air = GasParameters::air([0.0; 3]);
    match part {
        "gas" => {
            let spec: GasSpec = serde_json::from_str(json).map_err(format)?;
            gas(&spec, [0.0; 3], walls)
                .and_then(|p| p.validate())
                .map_err(named)
        }
        "liquid" => {
            let spec: LiquidSpec = serde_json::from_str(json).map_err(format)?;
            liquid(Some(&spec), &air)
                .and_then(|p| p.validate())
                .map_err(named)
        }
        "fire" => {
            let spec: FireSpec = serde_json::from_str(json).map_err(format)?;
            fire(Some(&spec), &air)
                .and_then(|p| p.validate_flame())
                .map_err(named)
        }
        "elastic" | "cloth" | "rigid" => {
            let checked = match part {
                "elastic" => {
                    let spec: ElasticSpec = serde_json::from_str(json).map_err(format)?;
                    solids::elastic_material(&spec).validate()
                }
                "cloth" => {
                    let spec: ClothSpec = serde_json::from_str(json).map_err(format)?;
                    solids::cloth_material(&spec).validate()
                }
                _ => {
                    let values: RigidValues = serde_json::from_str(json).map_err(format)?;
                    RigidMaterial {
                        density: values.density,
                        restitution: values.restitution,
                        friction: values.friction,
                    }
                    .validate()
                }
            };
            checked.map_err(|e| match e {
                SolidError::Parameter {
                    parameter,
                    value,
                    requirement,
                } => SceneError::invalid(parameter, format!("{requirement}, got {value}")),
                other => SceneError::SolidSolver(other.to_string()),
            })
        }
        "smoke_source" | "fuel_source" => {
            let values: SourceValues = serde_json::from_str(json).map_err(format)?;
            match part {
                "smoke_source" => SmokeSource::<3>::check(values.density, values.temperature, None),
                _ => FuelSource::<3>::check(values.rate).and_then(|()| {
                    match values.direction.as_deref() {
                        Some(&[x, y]) => FuelSource::<2>::unit_direction([x, y]).map(|_| ()),
                        Some(&[x, y, z]) => FuelSource::<3>::unit_direction([x, y, z]).map(|_| ()),
                        _ => Ok(()),
                    }
                }),
            }
            .map_err(named)
        }
        "domain" => {
            let values: DomainValues = serde_json::from_str(json).map_err(format)?;
            match values.lower.len() {
                2 => options::domain::<2>(
                    array("lower", &values.lower)?,
                    array("upper", &values.upper)?,
                    &values.resolution,
                )
                .map(|_| ()),
                _ => options::domain::<3>(
                    array("lower", &values.lower)?,
                    array("upper", &values.upper)?,
                    &values.resolution,
                )
                .map(|_| ()),
            }
        }
        "melt" => {
            let spec: crate::MeltSpec = serde_json::from_str(json).map_err(format)?;
            crate::MeltLaw::parse("", &spec).map(|_| ())
        }
        "burn" => {
            // The law alone: its ignition temperature is held against the
            // scene's ambient when the scene is built.
            let spec: crate::BurnSpec = serde_json::from_str(json).map_err(format)?;
            crate::BurnLaw::parse("", &spec, 0.0).map(|_| ())
        }
        "time_step" => {
            let values: OptionValues = serde_json::from_str(json).map_err(format)?;
            options::time_step(values.cfl, values.max_time_step, values.max_steps_per_frame)
                .and(options::wall_friction(values.wall_friction).map(|_| ()))
        }
        _ => {
            let values: OptionValues = serde_json::from_str(json).map_err(format)?;
            if part == "deformable" {
                options::lattice("", values.spacing, values.levels)?;
            }
            options::newton_iterations("", values.newton_iterations)?;
            options::max_step("", values.max_step).map(|_| ())
        }
    }
}
