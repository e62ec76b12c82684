//! Building the fluid a scene describes: a gas, a fire or a liquid, each from
//! its own part of the scene description.

use crate::parameters::{array, domain_check, fire_parameters, liquid_parameters, of_source};
use crate::shapes::shared;
use crate::{SceneError, SceneSpec, TriangleMesh, build_shape, options};
use meltburn_fluid::{
    Fire, FluidError, FuelSource, GasParameters, Liquid, LiquidSource, SmokeSource,
};
use meltburn_levelset::shapes::SignedDistance;
use meltburn_levelset::{Array, Grid};
use std::sync::Arc;

/// Shapes built from the scene description, each inside the domain.
fn shapes<const D: usize>(
    list: &[crate::ShapeSpec],
    name: &str,
    meshes: &[TriangleMesh],
    grid: &Grid<D>,
) -> Result<Vec<Box<dyn SignedDistance<D>>>, SceneError> {
    let mut built = Vec::with_capacity(list.len());
    for (i, s) in list.iter().enumerate() {
        let at = format!("{name}[{i}]");
        let shape = build_shape::<D>(s, meshes, &at)?;
        domain_check(&format!("{at} ({})", s.kind()), grid, &shape.bounds())?;
        built.push(shape);
    }
    Ok(built)
}

/// The shape of the source at `at` (`smoke_sources[2]`), inside the domain and
/// shared with the solver that keeps it.
pub(crate) fn source_shape<const D: usize>(
    shape: &crate::ShapeSpec,
    at: &str,
    meshes: &[TriangleMesh],
    grid: &Grid<D>,
) -> Result<Arc<dyn SignedDistance<D>>, SceneError> {
    let built = shared(build_shape::<D>(shape, meshes, &format!("{at}.shape"))?);
    domain_check(
        &format!("{at}.shape ({})", shape.kind()),
        grid,
        &built.bounds(),
    )?;
    Ok(built)
}

fn refs<const D: usize>(shapes: &[Box<dyn SignedDistance<D>>]) -> Vec<&dyn SignedDistance<D>> {
    shapes.iter().map(|s| s.as_ref()).collect()
}

/// The liquid of a liquid scene, and how many cells each obstacle covers.
pub(crate) fn liquid<const D: usize>(
    spec: &SceneSpec,
    meshes: &[TriangleMesh],
    grid: &Grid<D>,
    gas: &GasParameters<D>,
    obstacles: &[&dyn SignedDistance<D>],
    obstacle_distance: &Array<f32, D>,
) -> Result<(Liquid<D>, Vec<usize>), SceneError> {
    if !spec.smoke_sources.is_empty() {
        return Err(SceneError::invalid(
            "smoke_sources",
            "a scene with liquid cannot have smoke sources yet: the gas around a liquid is \
             not simulated",
        ));
    }
    let parameters = liquid_parameters(spec, gas)?;
    let initial = shapes(&spec.liquids, "liquids", meshes, grid)?;
    let mut sources = Vec::with_capacity(spec.liquid_sources.len());
    for (i, s) in spec.liquid_sources.iter().enumerate() {
        let at = format!("liquid_sources[{i}]");
        let shape = source_shape(&s.shape, &at, meshes, grid)?;
        let velocity = array::<D>(&format!("{at}.velocity"), &s.velocity)?;
        if velocity.iter().any(|c| !c.is_finite()) {
            return Err(SceneError::invalid(
                format!("{at}.velocity"),
                "must be finite",
            ));
        }
        sources.push(LiquidSource {
            shape,
            velocity,
            temperature: s.temperature,
        });
    }
    let (mut liquid, covered) = Liquid::new(
        grid,
        parameters,
        &refs(&initial),
        obstacles,
        obstacle_distance.clone(),
        &sources,
    )?;
    carry_temperature(spec, &initial, &mut liquid)?;
    let wet = liquid
        .phi()
        .as_slice()
        .iter()
        .zip(liquid.solid().as_slice())
        .any(|(phi, solid)| *phi < 0.0 && !solid);
    // A melting scene may start dry: its liquid comes from the melt.
    let melting = spec.melts();
    if !wet && sources.is_empty() && !melting {
        return Err(SceneError::invalid(
            "liquids",
            format!(
                "leave no cell of liquid outside the obstacles at this resolution (dx = {:.4} m): \
                 they lie inside obstacles or are thinner than a cell; move or enlarge them",
                grid.dx()
            ),
        ));
    }
    Ok((liquid, covered))
}

/// The liquid's temperature, if the scene gives its liquid or a source
/// one: each of the `initial` liquids at its own, the rest at the gas's
/// ambient temperature.
fn carry_temperature<const D: usize>(
    spec: &SceneSpec,
    initial: &[Box<dyn SignedDistance<D>>],
    liquid: &mut Liquid<D>,
) -> Result<(), SceneError> {
    let sourced = spec.liquid_sources.iter().any(|s| s.temperature.is_some());
    if spec.liquid_temperatures.is_none() && !sourced {
        return Ok(());
    }
    let ambient = spec.gas.ambient_temperature;
    let temperatures = spec
        .liquid_temperatures
        .clone()
        .unwrap_or_else(|| vec![ambient; initial.len()]);
    if temperatures.len() != initial.len() {
        return Err(SceneError::invalid(
            "liquid_temperatures",
            format!(
                "gives {} temperatures for {} liquids: give one per liquid",
                temperatures.len(),
                initial.len()
            ),
        ));
    }
    let mut regions: Vec<(&dyn SignedDistance<D>, f64)> = Vec::with_capacity(initial.len());
    for (i, (shape, &t)) in initial.iter().zip(&temperatures).enumerate() {
        regions.push((
            shape.as_ref(),
            options::temperature(&format!("liquid_temperatures[{i}]"), t)?,
        ));
    }
    for (i, s) in spec.liquid_sources.iter().enumerate() {
        if let Some(t) = s.temperature {
            options::temperature(&format!("liquid_sources[{i}].temperature"), t)?;
        }
    }
    liquid.carry_temperature(ambient, &regions)?;
    Ok(())
}

/// The fire of a fire scene, and how many cells each obstacle covers.
pub(crate) fn fire<const D: usize>(
    spec: &SceneSpec,
    meshes: &[TriangleMesh],
    grid: &Grid<D>,
    gas: &GasParameters<D>,
    obstacles: &[&dyn SignedDistance<D>],
    smoke_sources: &[SmokeSource<D>],
) -> Result<(Fire<D>, Vec<usize>), SceneError> {
    let parameters = fire_parameters(spec, gas)?;
    let fuel = shapes(&spec.fuels, "fuels", meshes, grid)?;
    let ignitions = shapes(&spec.ignitions, "ignitions", meshes, grid)?;
    let mut sources = Vec::with_capacity(spec.fuel_sources.len());
    for (i, s) in spec.fuel_sources.iter().enumerate() {
        let at = format!("fuel_sources[{i}]");
        let shape = source_shape(&s.shape, &at, meshes, grid)?;
        FuelSource::<D>::check(s.rate).map_err(|e| of_source(&at, e))?;
        let direction = s
            .direction
            .as_deref()
            .map(|d| {
                let d = array::<D>(&format!("{at}.direction"), d)?;
                FuelSource::<D>::unit_direction(d).map_err(|e| of_source(&at, e))
            })
            .transpose()?;
        sources.push(FuelSource {
            shape,
            rate: s.rate,
            direction,
        });
    }
    let built = Fire::new(
        grid,
        parameters,
        &refs(&fuel),
        &refs(&ignitions),
        obstacles,
        &sources,
        smoke_sources,
    );
    let (fire, covered) = match built {
        Err(FluidError::EmptySource {
            what: "fuel source",
            index,
        }) => {
            return Err(SceneError::invalid(
                format!(
                    "fuel_sources[{index}] ({})",
                    spec.fuel_sources[index].shape.kind()
                ),
                format!(
                    "has no face on the gas at this resolution (dx = {:.4} m): it lies inside an \
                     obstacle or is thinner than a cell; move or enlarge it",
                    grid.dx()
                ),
            ));
        }
        other => other?,
    };
    let lit = fire.phi().as_slice().iter().any(|&phi| phi < 0.0);
    // A burning sheet makes its own fuel once it is alight.
    let sheets_burn = spec.shells.iter().any(|s| s.burn.is_some());
    if !lit && sources.is_empty() && !sheets_burn {
        return Err(SceneError::invalid(
            "fuels",
            format!(
                "leave no cell of fuel at this resolution (dx = {:.4} m): they are thinner than a \
                 cell, inside obstacles, or burnt entirely by the ignitions; enlarge them or add a \
                 fuel source",
                grid.dx()
            ),
        ));
    }
    Ok((fire, covered))
}
