//! The fire's physical parameters and the jump conditions they give.

use crate::FluidError;
use crate::GasParameters;
use crate::error::{at_least_one, check};

/// The fire's physics, on top of the gas's.
#[derive(Clone, Debug, PartialEq)]
pub struct FireParameters<const D: usize> {
    /// The gas: buoyancy, vorticity confinement, advection, walls, solver. Its
    /// density is not used: the fuel's and the products' are below.
    pub gas: GasParameters<D>,
    /// Flame speed `S`: how fast the front burns into the fuel, m/s.
    pub flame_speed: f64,
    /// Markstein length `L`, m: the front burns at `S (1 - L kappa)`, `kappa` its
    /// curvature, positive where it bulges into the fuel (Markstein 1951), which
    /// slows the tips and smooths the front. The jump conditions keep `S`. Zero
    /// for a flame speed that does not depend on the shape.
    pub markstein_length: f64,
    /// Density of the gaseous fuel `rho_f`, kg/m^3.
    pub fuel_density: f64,
    /// Density of the hot products `rho_h` (less than the fuel's), kg/m^3.
    pub burnt_density: f64,
    /// Temperature of the fuel, K.
    pub fuel_temperature: f64,
    /// Temperature of the products right behind the front, K.
    pub max_temperature: f64,
    /// Radiative cooling constant `c_T`, K/s.
    pub cooling: f64,
    /// Smoke density the products carry away from the front.
    pub smoke_yield: f64,
    /// Steps between reinitialisations of the fuel level set.
    pub reinitialize_every: u64,
}

impl<const D: usize> FireParameters<D> {
    /// Nguyen et al.'s typical values: `S = 0.5 m/s`, `rho_f = 1`, `rho_h = 0.2`,
    /// fuel at 298 K, products at 2000 K cooling at 3000 K/s.
    pub fn typical(gravity: [f64; D]) -> Self {
        Self {
            gas: GasParameters::air(gravity),
            flame_speed: 0.5,
            markstein_length: 0.0,
            fuel_density: 1.0,
            burnt_density: 0.2,
            fuel_temperature: 298.0,
            max_temperature: 2000.0,
            cooling: 3000.0,
            smoke_yield: 0.2,
            reinitialize_every: 2,
        }
    }

    /// Checks every value, the gas's included, and that the products are
    /// hotter than the air.
    pub fn validate(&self) -> Result<(), FluidError> {
        self.gas.validate()?;
        self.validate_flame()?;
        let ambient = self.gas.buoyancy.ambient_temperature;
        if self.max_temperature <= ambient {
            return Err(FluidError::Relation {
                name: "max_temperature",
                message: format!(
                    "{} K must exceed the ambient temperature {ambient} K",
                    self.max_temperature
                ),
            });
        }
        Ok(())
    }

    /// Checks the flame's own values (not the gas's): the one definition of
    /// what they may be.
    pub fn validate_flame(&self) -> Result<(), FluidError> {
        check(
            "flame_speed",
            self.flame_speed,
            |v| v >= 0.0,
            "must be zero or positive",
        )?;
        check(
            "markstein_length",
            self.markstein_length,
            f64::is_finite,
            "must be a finite length (m)",
        )?;
        check(
            "fuel_density",
            self.fuel_density,
            |v| v > 0.0,
            "must be positive (kg/m^3)",
        )?;
        check(
            "burnt_density",
            self.burnt_density,
            |v| v > 0.0,
            "must be positive (kg/m^3)",
        )?;
        if self.burnt_density >= self.fuel_density {
            return Err(FluidError::Relation {
                name: "burnt_density",
                message: format!(
                    "{} kg/m^3 must be below fuel_density {} kg/m^3: burning expands the gas",
                    self.burnt_density, self.fuel_density
                ),
            });
        }
        check(
            "fuel_temperature",
            self.fuel_temperature,
            |v| v > 0.0,
            "must be positive (kelvin)",
        )?;
        check(
            "max_temperature",
            self.max_temperature,
            |v| v > 0.0,
            "must be positive (kelvin)",
        )?;
        check(
            "cooling",
            self.cooling,
            |v| v >= 0.0,
            "must be zero or positive (K/s)",
        )?;
        check(
            "smoke_yield",
            self.smoke_yield,
            |v| v >= 0.0,
            "must be zero or positive",
        )?;
        at_least_one(
            "reinitialize_every",
            self.reinitialize_every,
            "must be at least 1",
        )
    }

    /// The normal velocity jump `(rho_f / rho_h - 1) S`, m/s.
    pub fn velocity_jump(&self) -> f64 {
        (self.fuel_density / self.burnt_density - 1.0) * self.flame_speed
    }

    /// The pressure jump `rho_f S^2 (rho_f / rho_h - 1)`, Pa.
    pub fn pressure_jump(&self) -> f64 {
        self.fuel_density
            * self.flame_speed
            * self.flame_speed
            * (self.fuel_density / self.burnt_density - 1.0)
    }
}
