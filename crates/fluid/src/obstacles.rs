//! Static obstacles on the grid.

use meltburn_levelset::shapes::SignedDistance;
use meltburn_levelset::{Array, Grid};

/// Marks the cells whose centre lies inside any of `shapes`; returns the mask and,
/// for each shape, how many cells it covers. A cell is either fluid or solid, so
/// obstacle faces are the faces between the two (a voxelised boundary, first
/// order in the obstacle's position).
pub fn solid_cells<const D: usize>(
    grid: &Grid<D>,
    shapes: &[&dyn SignedDistance<D>],
) -> (Array<bool, D>, Vec<usize>) {
    let bounds: Vec<_> = shapes.iter().map(|s| s.bounds()).collect();
    let owner = Array::from_fn_par(grid.cells(), |index| {
        let p = grid.cell_center(index);
        shapes
            .iter()
            .zip(&bounds)
            .position(|(s, b)| b.contains(p) && s.contains(p))
    });
    let mut covered = vec![0; shapes.len()];
    for s in owner.as_slice().iter().flatten() {
        covered[*s] += 1;
    }
    let mask = Array::from_vec(
        grid.cells(),
        owner.as_slice().iter().map(Option::is_some).collect(),
    )
    .expect("the mask has the grid's shape");
    (mask, covered)
}

/// The signed distance to the nearest obstacle at every cell centre, m (negative
/// inside; the domain's diagonal where there are no obstacles). For renderers and
/// for output: the solver itself uses [`solid_cells`].
pub fn signed_distance<const D: usize>(
    grid: &Grid<D>,
    shapes: &[&dyn SignedDistance<D>],
) -> Array<f32, D> {
    let diagonal = {
        let (lo, hi) = (grid.lower(), grid.upper());
        (0..D).map(|a| (hi[a] - lo[a]).powi(2)).sum::<f64>().sqrt()
    };
    Array::from_fn_par(grid.cells(), |index| {
        let p = grid.cell_center(index);
        shapes
            .iter()
            .map(|s| s.signed_distance(p))
            .fold(diagonal, f64::min) as f32
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use meltburn_levelset::shapes::{Cuboid, Sphere};

    #[test]
    fn voxelised_volume_approaches_the_shape() {
        let grid = Grid::new([0.0; 3], [1.0; 3], [48; 3]).unwrap();
        let ball = Sphere::new([0.5; 3], 0.3).unwrap();
        let slab = Cuboid::new([0.0, 0.0, 0.0], [1.0, 0.1, 1.0]).unwrap();
        let (mask, covered) = solid_cells(&grid, &[&ball, &slab]);
        let cell = grid.dx().powi(3);
        let ball_volume = covered[0] as f64 * cell;
        let exact = 4.0 / 3.0 * std::f64::consts::PI * 0.3f64.powi(3);
        assert!(
            (ball_volume - exact).abs() < 0.02 * exact,
            "{ball_volume} vs {exact}"
        );
        // The slab holds 0.1 / dx = 4.8 layers of cell centres: 5 of them.
        assert_eq!(covered[1], 5 * 48 * 48);
        assert!(mask[[24, 24, 24]] && !mask[[24, 40, 24]]);
        let distance = signed_distance(&grid, &[&ball, &slab]);
        let centre = grid.cell_center([24, 24, 24]);
        let expected = ((centre[0] - 0.5).powi(2) * 3.0).sqrt() - 0.3;
        assert!((f64::from(distance[[24, 24, 24]]) - expected).abs() < 1e-6);
        for (inside, d) in mask.as_slice().iter().zip(distance.as_slice()) {
            assert_eq!(*inside, *d <= 0.0);
        }
    }
}
