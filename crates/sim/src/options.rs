//! The scene's numerical options: the domain's grid, the time step's CFL
//! number and longest step, the walls' friction against solids, and each solid's lattice, step
//! and Newton iterations. Each is checked here, once: by the world as it is
//! built from a scene description, and, through `check_parameters`, by the
//! Python call that sets it, so a bad value is refused where it was written.

use crate::SceneError;
use meltburn_levelset::material::Resolution;
use meltburn_levelset::{Grid, GridError};
use meltburn_solid::{Deformable, SolidError};

/// Most red refinement levels of a volume's material-space lattice toward
/// its surface: four halve the spacing to a sixteenth, which already gives
/// hundreds of thousands of tetrahedra in a body a few cells across.
pub const MAX_LEVELS: i64 = 4;

/// Elements within this many of their own spacings of the boundary are red
/// refined (Molino et al. 2003 refine a band around the surface).
const REFINEMENT_BAND: f64 = 1.5;

/// A temperature (K) that must be finite and positive, reported at `at`.
pub(crate) fn temperature(at: &str, t: f64) -> Result<f64, SceneError> {
    if t.is_finite() && t > 0.0 {
        Ok(t)
    } else {
        Err(SceneError::invalid(
            at,
            format!("must be a positive temperature in K, got {t}"),
        ))
    }
}

fn positive(at: &str, v: f64, unit: &str) -> Result<f64, SceneError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(SceneError::invalid(
            at,
            format!("must be positive{unit}, got {v}"),
        ))
    }
}

/// The grid of the domain from `lower` to `upper` (m) with `resolution`
/// cells along each axis: the grid's own rules (`Grid::new`), reported for
/// the axis at fault.
pub(crate) fn domain<const D: usize>(
    lower: [f64; D],
    upper: [f64; D],
    resolution: &[i64],
) -> Result<Grid<D>, SceneError> {
    if resolution.len() != D {
        return Err(SceneError::invalid(
            "resolution",
            format!("has {} entries, the domain has {D} axes", resolution.len()),
        ));
    }
    let mut cells = [0usize; D];
    for (a, &n) in resolution.iter().enumerate() {
        cells[a] = usize::try_from(n).map_err(|_| {
            SceneError::invalid(
                format!("resolution[{a}]"),
                format!("must be a positive integer, got {n}"),
            )
        })?;
    }
    Grid::new(lower, upper, cells).map_err(|e| match e {
        GridError::EmptyResolution(_) => {
            let a = cells.iter().position(|&n| n == 0).unwrap_or(0);
            SceneError::invalid(
                format!("resolution[{a}]"),
                "must be a positive integer, got 0",
            )
        }
        inverted @ GridError::InvertedBounds { .. } => {
            let a = (0..D).find(|&a| upper[a] <= lower[a]).unwrap_or(0);
            SceneError::invalid(
                format!("upper[{a}]"),
                format!(
                    "= {:?} must exceed lower[{a}] = {:?} ({inverted})",
                    upper[a], lower[a]
                ),
            )
        }
        other => SceneError::invalid("domain", other.to_string()),
    })
}

/// The time step's options: the CFL number `cfl` (how many cells the
/// fastest flow may cross in one step) and the longest step, s, both
/// positive.
pub(crate) fn time_step(
    cfl: f64,
    max_time_step: f64,
    max_steps_per_frame: i64,
) -> Result<(), SceneError> {
    positive("cfl", cfl, "")?;
    positive("max_time_step", max_time_step, " (seconds)")?;
    if !(1..=MAX_STEPS_PER_FRAME_LIMIT).contains(&max_steps_per_frame) {
        return Err(SceneError::invalid(
            "max_steps_per_frame",
            format!(
                "must be a whole number from 1 to {MAX_STEPS_PER_FRAME_LIMIT}, got {max_steps_per_frame}"
            ),
        ));
    }
    Ok(())
}

/// How many steps a frame may take by default before the run stops with
/// an error rather than running for hours.
pub const MAX_STEPS_PER_FRAME: i64 = 10_000;

/// The largest `max_steps_per_frame` a scene may set.
const MAX_STEPS_PER_FRAME_LIMIT: i64 = 100_000_000;

/// The coefficient of friction of the closed walls and the obstacles
/// against solids, zero or more (`None`: 0.5).
pub(crate) fn wall_friction(value: Option<f64>) -> Result<f64, SceneError> {
    let v = value.unwrap_or(0.5);
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(SceneError::invalid(
            "wall_friction",
            format!("must be zero or positive, got {v}"),
        ))
    }
}

/// The material-space lattice of the volume at `at`: cubes of side
/// `spacing` (m, positive), red refined `levels` times (0 to [`MAX_LEVELS`])
/// toward its surface.
pub(crate) fn lattice(at: &str, spacing: f64, levels: i64) -> Result<Resolution, SceneError> {
    let spacing = positive(&path(at, "spacing"), spacing, " (metres)")?;
    let levels = u8::try_from(levels)
        .ok()
        .filter(|&l| i64::from(l) <= MAX_LEVELS)
        .ok_or_else(|| {
            SceneError::invalid(
                path(at, "levels"),
                format!("must be a whole number from 0 to {MAX_LEVELS}, got {levels}"),
            )
        })?;
    Ok(Resolution {
        spacing,
        levels,
        band: REFINEMENT_BAND,
    })
}

/// The longest step of the solver of the solid at `at`, s, positive.
pub(crate) fn max_step(at: &str, value: f64) -> Result<f64, SceneError> {
    positive(&path(at, "max_step"), value, " (seconds)")
}

/// The cap on the Newton iterations of each step of the sheet at `at`:
/// `None` (each step solved to its tolerance) or the sheet solver's range.
pub(crate) fn newton_iterations(at: &str, value: Option<i64>) -> Result<Option<usize>, SceneError> {
    let at = path(at, "newton_iterations");
    let Some(n) = value else { return Ok(None) };
    let refused = |what: String| SceneError::invalid(&at, what);
    let n = usize::try_from(n)
        .map_err(|_| refused(format!("must be a positive whole number or None, got {n}")))?;
    Deformable::check_newton_iterations(Some(n)).map_err(|e| match e {
        SolidError::Parameter { requirement, .. } => refused(format!("{requirement}, got {n}")),
        other => refused(other.to_string()),
    })?;
    Ok(Some(n))
}

/// `name` within the part at `at` (`deformables[0].spacing`), or `name`
/// alone when no part is named (the Python call that sets it).
pub(crate) fn path(at: &str, name: &str) -> String {
    if at.is_empty() {
        name.to_owned()
    } else {
        format!("{at}.{name}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn message(error: SceneError) -> String {
        error.to_string()
    }

    #[test]
    fn a_bad_domain_is_refused_for_the_axis_at_fault() {
        let refused =
            |upper: [f64; 3], cells: &[i64]| message(domain([0.0; 3], upper, cells).unwrap_err());
        assert!(refused([1.0; 3], &[4, -4, 4]).starts_with("resolution[1]: must be a positive"));
        assert!(refused([1.0; 3], &[4, 4, 0]).starts_with("resolution[2]"));
        assert!(refused([1.0; 3], &[4, 4]).contains("2 entries"));
        assert!(refused([1.0, 0.0, 1.0], &[4, 4, 4]).starts_with("upper[1]: = 0.0 must exceed"));
        assert!(refused([1.0, 2.0, 1.0], &[4, 4, 4]).contains("cells must be cubes"));
        let grid = domain([0.0; 2], [1.0, 2.0], &[8, 16]).unwrap();
        assert_eq!(grid.dx(), 0.125);
    }

    #[test]
    fn each_option_names_itself_and_its_range() {
        assert!(message(time_step(-1.0, 0.1, 10).unwrap_err()).contains("cfl"));
        assert!(message(time_step(1.0, f64::NAN, 10).unwrap_err()).contains("max_time_step"));
        assert!(message(time_step(1.0, 0.1, 0).unwrap_err()).contains("max_steps_per_frame"));
        assert!(time_step(0.5, 0.01, 10).is_ok());
        assert_eq!(wall_friction(None).unwrap(), 0.5);
        assert!(message(wall_friction(Some(-0.1)).unwrap_err()).contains("wall_friction"));
        let refused = message(lattice("deformables[1]", 0.1, 5).unwrap_err());
        assert!(refused.contains("deformables[1].levels") && refused.contains("0 to 4"));
        assert!(message(lattice("", 0.0, 1).unwrap_err()).starts_with("spacing"));
        assert_eq!(lattice("", 0.1, 4).unwrap().levels, 4);
        assert!(message(max_step("rigids[0]", 0.0).unwrap_err()).contains("rigids[0].max_step"));
        assert_eq!(newton_iterations("", None).unwrap(), None);
        assert_eq!(newton_iterations("", Some(3)).unwrap(), Some(3));
        assert!(message(newton_iterations("", Some(0)).unwrap_err()).contains("1 to 100"));
        assert!(message(newton_iterations("", Some(-2)).unwrap_err()).contains("whole number"));
    }
}
