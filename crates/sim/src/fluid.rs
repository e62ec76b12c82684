//! The fluid that fills the domain, and its stages of the world's time step.

use crate::SceneError;
use meltburn_fluid::{
    Fire, FireState, Flow, Liquid, LiquidState, MovingSolids, Projected, Smoke, SmokeState,
};
use meltburn_levelset::Array;

/// The fluid that fills the domain.
#[derive(Debug)]
pub enum Fluid<const D: usize> {
    /// Air with smoke and heat.
    Gas(Box<Smoke<D>>),
    /// Burning gaseous fuel in air: a blue core, hot products and smoke.
    Fire(Box<Fire<D>>),
    /// A liquid with a free surface (the rest is air at rest, at zero pressure).
    Liquid(Box<Liquid<D>>),
}

/// What the fluid evolves.
#[derive(Clone, Debug, PartialEq)]
pub enum FluidState<const D: usize> {
    /// A gas's state.
    Gas(SmokeState<D>),
    /// A fire's state.
    Fire(Box<FireState<D>>),
    /// A liquid's state.
    Liquid(Box<LiquidState<D>>),
}

impl<const D: usize> Fluid<D> {
    /// The air's temperature per cell, K: a gas's or a fire's (`None` for a
    /// liquid, whose air is not simulated).
    pub fn air_temperature(&self) -> Option<&Array<f32, D>> {
        match self {
            Self::Gas(smoke) => Some(smoke.temperature()),
            Self::Fire(fire) => Some(fire.temperature()),
            Self::Liquid(_) => None,
        }
    }

    /// `"gas"`, `"fire"` or `"liquid"`.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Gas(_) => "gas",
            Self::Fire(_) => "fire",
            Self::Liquid(_) => "liquid",
        }
    }

    /// Which cells are inside obstacles or moving solids.
    pub fn solid(&self) -> &Array<bool, D> {
        match self {
            Self::Gas(gas) => gas.solid(),
            Self::Fire(fire) => fire.solid(),
            Self::Liquid(liquid) => liquid.solid(),
        }
    }

    /// The flow core every fluid holds.
    pub fn flow(&self) -> &Flow<D> {
        match self {
            Self::Gas(gas) => gas.flow(),
            Self::Fire(fire) => fire.flow(),
            Self::Liquid(liquid) => liquid.flow(),
        }
    }

    /// The flow core, mutable.
    pub fn flow_mut(&mut self) -> &mut Flow<D> {
        match self {
            Self::Gas(gas) => gas.flow_mut(),
            Self::Fire(fire) => fire.flow_mut(),
            Self::Liquid(liquid) => liquid.flow_mut(),
        }
    }

    /// Sets the solids moving through the fluid over the next step (`None`:
    /// only the static obstacles).
    pub fn set_moving_solids(&mut self, moving: Option<MovingSolids<D>>) -> Result<(), SceneError> {
        Ok(match self {
            Self::Gas(gas) => gas.set_moving_solids(moving),
            Self::Fire(fire) => fire.set_moving_solids(moving),
            Self::Liquid(liquid) => liquid.set_moving_solids(moving),
        }?)
    }

    /// The coupled solve before the first step, with the solids set where
    /// they start (`meltburn_fluid::Flow::prime_coupling`).
    pub fn prime_coupling(&mut self, dt: f64) -> Result<(), SceneError> {
        Ok(match self {
            Self::Gas(gas) => gas.prime_coupling(dt),
            Self::Fire(fire) => fire.prime_coupling(dt),
            Self::Liquid(liquid) => liquid.prime_coupling(dt),
        }?)
    }

    /// The largest step the fluid's CFL condition allows, s.
    pub fn max_stable_dt(&self, cfl: f64) -> f64 {
        match self {
            Self::Gas(gas) => gas.max_stable_dt(cfl),
            Self::Fire(fire) => fire.max_stable_dt(cfl),
            Self::Liquid(liquid) => liquid.max_stable_dt(cfl),
        }
    }

    /// Stage 2 of the step: transport by the velocity of time n and body
    /// forces (buoyancy and confinement for the gases, gravity for a liquid).
    pub fn advect_and_force(&mut self, dt: f64) -> Result<(), SceneError> {
        match self {
            Self::Gas(gas) => gas.advect_and_force(dt)?,
            Self::Fire(fire) => fire.advect_and_force(dt)?,
            Self::Liquid(liquid) => liquid.advect_and_force(dt)?,
        }
        Ok(())
    }

    /// Stage 3: the pressure projection, with the solids' boundary on its
    /// Neumann faces, a fire's front and divergence bands, a liquid's free
    /// surface; and the largest speed after it, m/s.
    pub fn project(&mut self, dt: f64) -> Result<(Projected, f64), SceneError> {
        let (report, seconds, coupling, coupling_seconds, max_speed) = match self {
            Self::Gas(gas) => {
                let r = gas.project(dt)?;
                (
                    r.projection,
                    r.projection_seconds,
                    r.coupling,
                    r.coupling_seconds,
                    r.max_speed,
                )
            }
            Self::Fire(fire) => {
                let r = fire.project(dt)?;
                (
                    r.projection,
                    r.projection_seconds,
                    r.coupling,
                    r.coupling_seconds,
                    r.max_speed,
                )
            }
            Self::Liquid(liquid) => {
                let r = liquid.project(dt)?;
                (
                    r.projection,
                    r.projection_seconds,
                    r.coupling,
                    r.coupling_seconds,
                    r.max_speed,
                )
            }
        };
        Ok((
            Projected {
                report,
                seconds,
                coupling,
                coupling_seconds,
            },
            max_speed,
        ))
    }

    /// The liquid, if the fluid is one.
    pub fn liquid_mut(&mut self) -> Option<&mut Liquid<D>> {
        match self {
            Self::Liquid(liquid) => Some(liquid),
            _ => None,
        }
    }

    /// A copy of the evolving state.
    pub fn state(&self) -> FluidState<D> {
        match self {
            Self::Gas(gas) => FluidState::Gas(gas.state()),
            Self::Fire(fire) => FluidState::Fire(Box::new(fire.state())),
            Self::Liquid(liquid) => FluidState::Liquid(Box::new(liquid.state())),
        }
    }

    /// Continues from `state`, which must be of the same kind of fluid.
    pub fn set_state(&mut self, state: FluidState<D>) -> Result<(), SceneError> {
        match (self, state) {
            (Self::Gas(gas), FluidState::Gas(s)) => gas.set_state(s)?,
            (Self::Fire(fire), FluidState::Fire(s)) => fire.set_state(*s)?,
            (Self::Liquid(liquid), FluidState::Liquid(s)) => liquid.set_state(*s)?,
            _ => {
                return Err(SceneError::invalid(
                    "state",
                    "belongs to a scene with another fluid (gas, fire and liquid differ)",
                ));
            }
        }
        Ok(())
    }
}
