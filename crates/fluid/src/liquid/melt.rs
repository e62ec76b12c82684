//! Liquid made by melting solids (Losasso et al. 2006, section VI).
//!
//! A melting solid releases the particles seeded in its material as the
//! boundary passes them. Those that land inside the liquid join its particle
//! level set as inside markers: the liquid there already runs on through the
//! solid, and the solid's shrinking is what adds its volume. The others fly
//! ballistically as *melt droplets*, each carrying its share of the melted
//! volume as a sphere of that volume, until they reach the liquid's surface or
//! gather densely enough (half a cell of liquid in one cell, a pool forming on
//! the floor); then their volume goes into the level set by lowering `phi` at
//! the cell's centre just as far as the level set's measure ([`negative_measure`])
//! grows by that volume. Melting keeps its volume exactly up to this point;
//! the level set's own transport loses what it loses.
//!
//! [`negative_measure`]: meltburn_levelset::measure::negative_measure

use meltburn_levelset::measure::negative_measure_around;
use meltburn_levelset::{Array, Grid};

/// The volume of a sphere (a disc in 2D) of radius `r`, m^3 (m^2).
pub(crate) fn sphere_volume<const D: usize>(r: f64) -> f64 {
    if D == 2 {
        std::f64::consts::PI * r * r
    } else {
        4.0 / 3.0 * std::f64::consts::PI * r.powi(3)
    }
}

/// The radius of a sphere (a disc in 2D) of `volume`, m: the inverse of
/// [`sphere_volume`].
pub(crate) fn radius_of<const D: usize>(volume: f64) -> f64 {
    if D == 2 {
        (volume / std::f64::consts::PI).sqrt()
    } else {
        (3.0 * volume / (4.0 * std::f64::consts::PI)).cbrt()
    }
}

/// Lowers `phi` at the centre of `cell` so that the measure inside the level
/// set grows by as much of `volume` as it can without taking the centre below
/// one cell inside the liquid; returns the volume it grew by (at most
/// `volume`).
pub(crate) fn deposit<const D: usize>(
    phi: &mut Array<f32, D>,
    grid: &Grid<D>,
    cell: [usize; D],
    volume: f64,
) -> f64 {
    let at = phi.linear(cell);
    let original = phi.as_slice()[at];
    let lowest = -(grid.dx() as f32);
    if original <= lowest || volume <= 0.0 {
        return 0.0;
    }
    let before = negative_measure_around(phi, grid, cell);
    let gained_at = |value: f32, phi: &mut Array<f32, D>| {
        phi.as_mut_slice()[at] = value;
        negative_measure_around(phi, grid, cell) - before
    };
    let most = gained_at(lowest, phi);
    if most <= volume {
        return most;
    }
    // The measure grows monotonically as the centre's value falls: bisect
    // for the value that adds `volume`, ending on the side that adds no more.
    let (mut high, mut low) = (original, lowest);
    for _ in 0..40 {
        let middle = 0.5 * (high + low);
        if middle == high || middle == low {
            break;
        }
        if gained_at(middle, phi) > volume {
            low = middle;
        } else {
            high = middle;
        }
    }
    gained_at(high, phi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use meltburn_levelset::measure::negative_measure;

    #[test]
    fn a_deposit_grows_the_measure_by_its_volume() {
        let grid = Grid::new([0.0; 3], [1.0; 3], [10; 3]).expect("grid");
        let mut phi = Array::from_fn_par(grid.cells(), |i| (grid.cell_center(i)[1] - 0.3) as f32);
        let cell_volume = 0.1f64.powi(3);
        for (cell, volume) in [
            ([4, 3, 4], 0.3 * cell_volume),
            ([0, 5, 9], 0.05 * cell_volume),
        ] {
            let before = negative_measure(&phi, &grid);
            let gained = deposit(&mut phi, &grid, cell, volume);
            let after = negative_measure(&phi, &grid);
            assert!(
                (gained - volume).abs() < 1e-6 * volume,
                "{gained} vs {volume}"
            );
            assert!(
                (after - before - gained).abs() < 1e-12,
                "{after} - {before}"
            );
        }
        // A centre already a cell deep takes nothing; one alone in the air
        // takes what lowering it to a cell inside gives, and says so.
        assert_eq!(deposit(&mut phi, &grid, [4, 0, 4], cell_volume), 0.0);
        let before = negative_measure(&phi, &grid);
        let gained = deposit(&mut phi, &grid, [5, 8, 5], 10.0 * cell_volume);
        assert!(gained > 0.0 && gained < 10.0 * cell_volume, "{gained}");
        assert!((negative_measure(&phi, &grid) - before - gained).abs() < 1e-12);
    }

    #[test]
    fn a_sphere_of_the_radius_holds_the_volume() {
        let r = radius_of::<3>(2.0);
        assert!((4.0 / 3.0 * std::f64::consts::PI * r.powi(3) - 2.0).abs() < 1e-12);
        let r = radius_of::<2>(2.0);
        assert!((std::f64::consts::PI * r * r - 2.0).abs() < 1e-12);
    }
}
