//! Physical and numerical parameters of a gas simulation.

use crate::error::{at_least_one, check};
use crate::forces::Buoyancy;
use crate::{AdvectionScheme, FluidError};
use meltburn_levelset::shapes::SignedDistance;
use meltburn_pressure::{SolverKind, Tolerance, Wall};
use std::sync::Arc;

/// The gas: its physics and how it is solved.
#[derive(Clone, Debug, PartialEq)]
pub struct GasParameters<const D: usize> {
    /// Buoyancy of temperature and smoke.
    pub buoyancy: Buoyancy<D>,
    /// Vorticity confinement strength `epsilon` (dimensionless; 0 turns it off).
    pub vorticity: f64,
    /// Density of the gas, kg/m^3 (sets the pressure's scale).
    pub density: f64,
    /// Advection scheme for velocity, smoke and temperature.
    pub advection: AdvectionScheme,
    /// The domain's sides: `walls[a][0]` at the lower end of axis `a`.
    pub walls: [[Wall; 2]; D],
    /// Pressure solver.
    pub solver: SolverKind,
    /// When the pressure solve stops.
    pub tolerance: Tolerance,
}

impl<const D: usize> GasParameters<D> {
    /// Air at 20 C under gravity `gravity`, in an open-topped box: ideal-gas
    /// Boussinesq buoyancy (`beta = 1/T_ambient`), light smoke, MacCormack
    /// advection.
    pub fn air(gravity: [f64; D]) -> Self {
        let ambient = 293.15;
        Self {
            buoyancy: Buoyancy {
                gravity,
                smoke_weight: 0.0,
                thermal_expansion: 1.0 / ambient,
                ambient_temperature: ambient,
            },
            vorticity: 0.0,
            density: 1.2,
            advection: AdvectionScheme::MacCormack,
            walls: [[Wall::Closed; 2]; D],
            solver: SolverKind::default(),
            tolerance: Tolerance::default(),
        }
    }

    /// Checks every value for range and finiteness: the one definition of
    /// what a gas's parameters may be.
    pub fn validate(&self) -> Result<(), FluidError> {
        for g in self.buoyancy.gravity {
            check("gravity", g, |_| true, "must be a finite number")?;
        }
        check(
            "ambient_temperature",
            self.buoyancy.ambient_temperature,
            |v| v > 0.0,
            "must be positive (kelvin)",
        )?;
        check(
            "thermal_expansion",
            self.buoyancy.thermal_expansion,
            |v| (0.0..=1.0).contains(&v),
            "must be from 0 to 1 per kelvin (an ideal gas has 1/T: 3.4e-3 at 293 K)",
        )?;
        check(
            "smoke_weight",
            self.buoyancy.smoke_weight,
            |v| v >= 0.0,
            "must be zero or positive",
        )?;
        check(
            "vorticity",
            self.vorticity,
            |v| v >= 0.0,
            "must be zero or positive",
        )?;
        check(
            "density",
            self.density,
            |v| v > 0.0,
            "must be positive (kg/m^3)",
        )?;
        check(
            "tolerance",
            self.tolerance.relative,
            |v| v > 0.0 && v < 1.0,
            "must lie between 0 and 1",
        )?;
        at_least_one(
            "max_iterations",
            self.tolerance.max_iterations as u64,
            "must be at least 1",
        )?;
        check(
            "max_iterations",
            self.tolerance.max_iterations as f64,
            |v| v <= meltburn_pressure::MAX_ITERATIONS as f64,
            "must be at most 100000",
        )
    }
}

/// A region that emits smoke and heat, and optionally pushes the gas.
#[derive(Clone, Debug)]
pub struct SmokeSource<const D: usize> {
    /// Where it emits.
    pub shape: Arc<dyn SignedDistance<D>>,
    /// Smoke density held at least at this value inside (dimensionless, >= 0).
    pub density: f64,
    /// Temperature set inside, K.
    pub temperature: f64,
    /// Velocity set on the faces inside, m/s, if any.
    pub velocity: Option<[f64; D]>,
}

impl<const D: usize> SmokeSource<D> {
    /// Checks the values for range and finiteness ([`SmokeSource::check`]).
    pub fn validate(&self) -> Result<(), FluidError> {
        Self::check(self.density, self.temperature, self.velocity.as_ref())
    }

    /// The one definition of what a source's smoke density, temperature and
    /// velocity may be.
    pub fn check(
        density: f64,
        temperature: f64,
        velocity: Option<&[f64; D]>,
    ) -> Result<(), FluidError> {
        check(
            "smoke source density",
            density,
            |v| v >= 0.0,
            "must be zero or positive",
        )?;
        check(
            "smoke source temperature",
            temperature,
            |v| v > 0.0,
            "must be positive (kelvin)",
        )?;
        for c in velocity.into_iter().flatten() {
            check("smoke source velocity", *c, |_| true, "must be finite")?;
        }
        Ok(())
    }
}
