//! Physical parameters from the scene description, each checked with the path
//! of the value that is wrong.

use crate::{SceneError, SceneSpec};
use meltburn_fluid::{AdvectionScheme, FireParameters, GasParameters, LiquidParameters};
use meltburn_levelset::Grid;
use meltburn_levelset::particle_level_set::LevelSetScheme;
use meltburn_levelset::shapes::Aabb;
use meltburn_pressure::{SolverKind, Tolerance, Wall};

pub(crate) fn array<const D: usize>(at: &str, v: &[f64]) -> Result<[f64; D], SceneError> {
    <[f64; D]>::try_from(v).map_err(|_| {
        SceneError::invalid(
            at,
            format!("has {} entries, the scene has {D} dimensions", v.len()),
        )
    })
}

pub(crate) fn positive(at: &str, v: f64, unit: &str) -> Result<f64, SceneError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(SceneError::invalid(
            at,
            format!("must be a positive number{unit}, got {v}"),
        ))
    }
}

pub(crate) fn non_negative(at: &str, v: f64) -> Result<f64, SceneError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(SceneError::invalid(
            at,
            format!("must be zero or positive, got {v}"),
        ))
    }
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

/// The gas's parameters from the scene.
pub(crate) fn gas_parameters<const D: usize>(
    spec: &SceneSpec,
    gravity: [f64; D],
    walls: [[Wall; 2]; D],
) -> Result<GasParameters<D>, SceneError> {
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
    Ok(parameters)
}

/// The liquid's parameters from the scene; the pressure solver's settings are
/// the gas's (one solver for the scene).
pub(crate) fn liquid_parameters<const D: usize>(
    spec: &SceneSpec,
    gravity: [f64; D],
    walls: [[Wall; 2]; D],
    gas: &GasParameters<D>,
) -> Result<LiquidParameters<D>, SceneError> {
    let mut p = LiquidParameters::water(gravity);
    p.walls = walls;
    p.solver = gas.solver;
    p.tolerance = gas.tolerance;
    if let Some(l) = &spec.liquid {
        p.density = positive("liquid.density", l.density, " (kg/m^3)")?;
        p.advection = AdvectionScheme::parse(&l.advection).ok_or_else(|| {
            SceneError::invalid(
                "liquid.advection",
                format!(
                    "{:?} is not one of {:?}",
                    l.advection,
                    AdvectionScheme::NAMES
                ),
            )
        })?;
        p.level_set = match l.level_set.as_str() {
            "semi-lagrangian" => LevelSetScheme::SemiLagrangian,
            "weno5" => LevelSetScheme::Weno5,
            other => {
                return Err(SceneError::invalid(
                    "liquid.level_set",
                    format!("{other:?} is not one of [\"semi-lagrangian\", \"weno5\"]"),
                ));
            }
        };
        if let Some(n) = l.particles_per_cell {
            p.particles.per_cell = usize::try_from(n).ok().filter(|&n| n > 0).ok_or_else(|| {
                SceneError::invalid(
                    "liquid.particles_per_cell",
                    format!("must be at least 1, got {n}"),
                )
            })?;
        }
        p.reinitialize_every = u64::try_from(l.reinitialize_every)
            .ok()
            .filter(|&n| n > 0)
            .ok_or_else(|| {
                SceneError::invalid(
                    "liquid.reinitialize_every",
                    format!("must be at least 1, got {}", l.reinitialize_every),
                )
            })?;
        p.particles.seed = l.seed;
    }
    Ok(p)
}

/// The fire's parameters from the scene; the gas's settings (buoyancy,
/// confinement, walls, solver) are the scene's gas.
pub(crate) fn fire_parameters<const D: usize>(
    spec: &SceneSpec,
    gas: &GasParameters<D>,
) -> Result<FireParameters<D>, SceneError> {
    let mut p = FireParameters::typical(gas.buoyancy.gravity);
    p.gas = gas.clone();
    if let Some(f) = &spec.fire {
        p.flame_speed = non_negative("fire.flame_speed", f.flame_speed)?;
        if !f.markstein_length.is_finite() {
            return Err(SceneError::invalid(
                "fire.markstein_length",
                format!(
                    "must be a finite length in metres, got {}",
                    f.markstein_length
                ),
            ));
        }
        p.markstein_length = f.markstein_length;
        p.fuel_density = positive("fire.fuel_density", f.fuel_density, " (kg/m^3)")?;
        p.burnt_density = positive("fire.burnt_density", f.burnt_density, " (kg/m^3)")?;
        if p.burnt_density >= p.fuel_density {
            return Err(SceneError::invalid(
                "fire.burnt_density",
                format!(
                    "{} kg/m^3 must be below the fuel's density {} kg/m^3: burning expands the gas",
                    p.burnt_density, p.fuel_density
                ),
            ));
        }
        p.fuel_temperature = positive("fire.fuel_temperature", f.fuel_temperature, " (kelvin)")?;
        p.max_temperature = positive("fire.max_temperature", f.max_temperature, " (kelvin)")?;
        if p.max_temperature <= gas.buoyancy.ambient_temperature {
            return Err(SceneError::invalid(
                "fire.max_temperature",
                format!(
                    "{} K must exceed the ambient temperature {} K",
                    p.max_temperature, gas.buoyancy.ambient_temperature
                ),
            ));
        }
        p.cooling = non_negative("fire.cooling", f.cooling)?;
        p.smoke_yield = non_negative("fire.smoke_yield", f.smoke_yield)?;
        p.reinitialize_every = u64::try_from(f.reinitialize_every)
            .ok()
            .filter(|&n| n > 0)
            .ok_or_else(|| {
                SceneError::invalid(
                    "fire.reinitialize_every",
                    format!("must be at least 1, got {}", f.reinitialize_every),
                )
            })?;
    }
    p.validate()?;
    Ok(p)
}
