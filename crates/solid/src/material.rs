//! Elastic materials.

use crate::SolidError;

/// An isotropic elastic material with Rayleigh damping.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Elastic {
    /// Young's modulus `E`, Pa.
    pub youngs_modulus: f64,
    /// Poisson's ratio `nu`, in `(-1, 0.5)`.
    pub poisson_ratio: f64,
    /// Density, kg/m^3.
    pub density: f64,
    /// Mass-proportional Rayleigh damping `alpha`, 1/s.
    pub mass_damping: f64,
    /// Stiffness-proportional Rayleigh damping `beta`, s.
    pub stiffness_damping: f64,
}

impl Elastic {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), SolidError> {
        check(
            "poisson_ratio",
            self.poisson_ratio,
            self.poisson_ratio > -1.0 && self.poisson_ratio < 0.5,
            "must lie in (-1, 0.5): 0.5 is incompressible, which linear tetrahedra cannot \
             represent",
        )?;
        check_common(
            self.youngs_modulus,
            self.density,
            self.mass_damping,
            self.stiffness_damping,
        )
    }

    /// The Lamé parameters `(mu, lambda)`:
    /// `mu = E / (2 (1 + nu))`, `lambda = E nu / ((1 + nu) (1 - 2 nu))`.
    pub fn lame(&self) -> (f64, f64) {
        let (e, nu) = (self.youngs_modulus, self.poisson_ratio);
        (
            e / (2.0 * (1.0 + nu)),
            e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
        )
    }
}

/// A rigid body's material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidMaterial {
    /// Density, kg/m^3.
    pub density: f64,
    /// Coefficient of restitution: the share of the approach speed a
    /// collision leaves, in `[0, 1]`.
    pub restitution: f64,
    /// Coefficient of Coulomb friction.
    pub friction: f64,
}

impl RigidMaterial {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), SolidError> {
        check_density(self.density)?;
        check(
            "restitution",
            self.restitution,
            (0.0..=1.0).contains(&self.restitution),
            "must lie in [0, 1]",
        )?;
        check(
            "friction",
            self.friction,
            self.friction >= 0.0,
            "must be zero or positive",
        )
    }
}

/// The one rule for a density: positive, in kg/m^3.
pub(crate) fn check_density(density: f64) -> Result<(), SolidError> {
    check(
        "density",
        density,
        density > 0.0,
        "must be positive (kg/m^3)",
    )
}

fn check(
    parameter: &'static str,
    value: f64,
    ok: bool,
    requirement: &'static str,
) -> Result<(), SolidError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(SolidError::Parameter {
            parameter,
            value,
            requirement,
        })
    }
}

/// The checks volumes and sheets share: stiffness, density and damping.
fn check_common(
    youngs_modulus: f64,
    density: f64,
    mass_damping: f64,
    stiffness_damping: f64,
) -> Result<(), SolidError> {
    check(
        "youngs_modulus",
        youngs_modulus,
        youngs_modulus > 0.0,
        "must be positive (Pa)",
    )?;
    check_density(density)?;
    check(
        "mass_damping",
        mass_damping,
        mass_damping >= 0.0,
        "must be zero or positive (1/s)",
    )?;
    check(
        "stiffness_damping",
        stiffness_damping,
        stiffness_damping >= 0.0,
        "must be zero or positive (s)",
    )
}

/// A thin elastic sheet (cloth, paper, a shell): its membrane, bending and
/// mass, with Rayleigh damping.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cloth {
    /// Young's modulus of the sheet's material `E`, Pa.
    pub youngs_modulus: f64,
    /// Poisson's ratio `nu`, in `(-1, 0.5]` (plane stress allows 0.5).
    pub poisson_ratio: f64,
    /// Thickness `t`, m.
    pub thickness: f64,
    /// Density of the sheet's material, kg/m^3 (areal density `density t`).
    pub density: f64,
    /// Flexural rigidity `D`, N m; `None`: the plate's `E t^3 / (12 (1 - nu^2))`.
    pub bending_stiffness: Option<f64>,
    /// Mass-proportional Rayleigh damping `alpha`, 1/s.
    pub mass_damping: f64,
    /// Stiffness-proportional Rayleigh damping `beta`, s.
    pub stiffness_damping: f64,
    /// The fraction of the membrane's energy of compression the sheet keeps,
    /// in `[0, 1]`: 1 is a plate's St. Venant-Kirchhoff membrane, 0 a
    /// fabric that wrinkles at no cost (tension field theory, see
    /// [`crate::membrane`]).
    pub compression: f64,
}

impl Cloth {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), SolidError> {
        check(
            "poisson_ratio",
            self.poisson_ratio,
            self.poisson_ratio > -1.0 && self.poisson_ratio <= 0.5,
            "must lie in (-1, 0.5]",
        )?;
        check(
            "thickness",
            self.thickness,
            self.thickness > 0.0,
            "must be positive (m)",
        )?;
        check(
            "compression",
            self.compression,
            (0.0..=1.0).contains(&self.compression),
            "must lie in [0, 1] (the fraction of the energy of compression kept)",
        )?;
        if let Some(d) = self.bending_stiffness {
            check(
                "bending_stiffness",
                d,
                d >= 0.0,
                "must be zero or positive (N m)",
            )?;
        }
        check_common(
            self.youngs_modulus,
            self.density,
            self.mass_damping,
            self.stiffness_damping,
        )
    }

    /// The plane-stress Lamé parameters `(mu, lambda)`:
    /// `mu = E / (2 (1 + nu))`, `lambda = E nu / (1 - nu^2)`.
    pub fn lame(&self) -> (f64, f64) {
        let (e, nu) = (self.youngs_modulus, self.poisson_ratio);
        (e / (2.0 * (1.0 + nu)), e * nu / (1.0 - nu * nu))
    }

    /// The flexural rigidity `D`, N m.
    pub fn rigidity(&self) -> f64 {
        let (e, nu, t) = (self.youngs_modulus, self.poisson_ratio, self.thickness);
        self.bending_stiffness
            .unwrap_or(e * t.powi(3) / (12.0 * (1.0 - nu * nu)))
    }

    /// Mass per unit area, kg/m^2.
    pub fn areal_density(&self) -> f64 {
        self.density * self.thickness
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rubber() -> Elastic {
        Elastic {
            youngs_modulus: 1e6,
            poisson_ratio: 0.45,
            density: 1100.0,
            mass_damping: 0.0,
            stiffness_damping: 0.0,
        }
    }

    #[test]
    fn lame_parameters_follow_e_and_nu() {
        let (mu, lambda) = rubber().lame();
        assert!((mu - 1e6 / 2.9).abs() < 1e-6);
        assert!((lambda - 1e6 * 0.45 / (1.45 * 0.1)).abs() < 1e-3);
    }

    #[test]
    fn bad_materials_are_refused() {
        for bad in [
            Elastic {
                poisson_ratio: 0.5,
                ..rubber()
            },
            Elastic {
                youngs_modulus: -1.0,
                ..rubber()
            },
            Elastic {
                density: f64::NAN,
                ..rubber()
            },
        ] {
            assert!(matches!(bad.validate(), Err(SolidError::Parameter { .. })));
        }
        assert!(rubber().validate().is_ok());
    }
}
