//! Errors of the fluid solvers.

use meltburn_levelset::array::ShapeError;
use meltburn_pressure::PressureError;
use thiserror::Error;

/// Why a fluid solver could not be built or stepped.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum FluidError {
    /// A physical parameter is out of range.
    #[error("{name} = {value} is invalid: {requirement}")]
    Parameter {
        /// The parameter.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// A parameter out of range for another's value.
    #[error("{name} {message}")]
    Relation {
        /// The parameter.
        name: &'static str,
        /// Its value, the other's, and why they do not go together.
        message: String,
    },
    /// A named choice that is not one of those offered.
    #[error("{name} must be one of {choices:?}, got {value:?}")]
    Choice {
        /// The parameter.
        name: &'static str,
        /// The name given.
        value: String,
        /// The names offered.
        choices: &'static [&'static str],
    },
    /// A state array does not match the grid.
    #[error("{field}: {source}")]
    Shape {
        /// Which field.
        field: &'static str,
        /// The mismatch.
        source: ShapeError,
    },
    /// A state array holds NaN or infinity.
    #[error("{0} holds values that are not finite numbers")]
    NonFinite(&'static str),
    /// A source that can add nothing: no face of it borders the gas.
    #[error(
        "{what} {index} has no face on the fluid at this resolution: it lies outside the domain, \
         inside an obstacle, or is thinner than a cell; move or enlarge it"
    )]
    EmptySource {
        /// What kind of source.
        what: &'static str,
        /// Its position in the list of sources.
        index: usize,
    },
    /// The simulation blew up.
    #[error(
        "the velocity became {0} during the step; the time step is too large for the forces \
         (lower the CFL number or the source velocities)"
    )]
    Unstable(&'static str),
    /// A solver's arrays would not fit in memory; the message gives the
    /// estimate and what to change.
    #[error("{0}")]
    Memory(String),
    /// The pressure solve failed.
    #[error(transparent)]
    Pressure(#[from] PressureError),
}

/// Fails unless `array` holds one finite value per cell of `grid` (`field`
/// names it in the error).
pub(crate) fn check_cell_field<const D: usize>(
    field: &'static str,
    array: &meltburn_levelset::Array<f32, D>,
    grid: &meltburn_levelset::Grid<D>,
) -> Result<(), FluidError> {
    if array.shape() != grid.cells() {
        return Err(FluidError::Shape {
            field,
            source: ShapeError {
                shape: grid.cells().to_vec(),
                expected: grid.cell_count(),
                actual: array.len(),
            },
        });
    }
    if !array.all_finite() {
        return Err(FluidError::NonFinite(field));
    }
    Ok(())
}

impl FluidError {
    /// For an error in a parameter, its name and what is wrong with it, in
    /// words that follow the name (`"must be positive (kg/m^3), got -1"`).
    pub fn parameter(&self) -> Option<(&'static str, String)> {
        match self {
            Self::Parameter {
                name,
                value,
                requirement,
            } => Some((name, format!("{requirement}, got {value}"))),
            Self::Relation { name, message } => Some((name, message.clone())),
            Self::Choice {
                name,
                value,
                choices,
            } => Some((name, format!("must be one of {choices:?}, got {value:?}"))),
            _ => None,
        }
    }
}

/// `name` parsed by `parse`, or the error that lists the `choices`.
pub fn choice<T>(
    name: &'static str,
    value: &str,
    parse: impl Fn(&str) -> Option<T>,
    choices: &'static [&'static str],
) -> Result<T, FluidError> {
    parse(value).ok_or_else(|| FluidError::Choice {
        name,
        value: value.to_string(),
        choices,
    })
}

/// Fails unless the count `value` is at least 1 (`requirement` says why).
pub(crate) fn at_least_one(
    name: &'static str,
    value: u64,
    requirement: &'static str,
) -> Result<(), FluidError> {
    if value >= 1 {
        Ok(())
    } else {
        Err(FluidError::Parameter {
            name,
            value: 0.0,
            requirement,
        })
    }
}

/// Fails unless `value` is finite and satisfies `ok` (a value that is not
/// finite is told so, whatever `requirement` says).
pub(crate) fn check(
    name: &'static str,
    value: f64,
    ok: impl Fn(f64) -> bool,
    requirement: &'static str,
) -> Result<(), FluidError> {
    if value.is_finite() && ok(value) {
        Ok(())
    } else {
        Err(FluidError::Parameter {
            name,
            value,
            requirement: if value.is_finite() {
                requirement
            } else {
                "must be a finite number"
            },
        })
    }
}
