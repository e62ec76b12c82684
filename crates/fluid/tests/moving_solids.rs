//! Solids moving through the fluid as its moving boundary (Losasso et al.
//! 2006, section VIII; Guendelman et al. 2005): the projection holds the
//! faces of the cells a solid covers at its velocity, and incompressibility
//! carries that motion into the fluid.

#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use meltburn_fluid::{GasParameters, MovingSolids, Smoke};
use meltburn_levelset::shapes::{Cuboid, SignedDistance, Sphere};
use meltburn_levelset::{Array, Grid, MacVelocity};
use meltburn_pressure::{Tolerance, Wall};

fn still_air<const D: usize>(walls: [[Wall; 2]; D]) -> GasParameters<D> {
    let mut p = GasParameters::air([0.0; D]);
    p.walls = walls;
    p.tolerance = Tolerance {
        relative: 1e-10,
        ..Tolerance::default()
    };
    p
}

/// The cells whose centre lies inside `shape`, all moving at `velocity`.
fn moving<const D: usize>(
    grid: &Grid<D>,
    shape: &dyn SignedDistance<D>,
    velocity: [f64; D],
) -> MovingSolids<D> {
    let cells = Array::from_fn_par(grid.cells(), |c| shape.contains(grid.cell_center(c)));
    let mut faces = MacVelocity::zeros(grid);
    for (a, &v) in velocity.iter().enumerate() {
        faces.component_mut(a).par_update(|_, u| *u = v as f32);
    }
    MovingSolids {
        fraction: Array::from_fn_par(grid.cells(), |c| f32::from(u8::from(cells[c]))),
        cells,
        velocity: faces,
        coupled: None,
        sheets: None,
    }
}

/// A piston filling a channel open at both ends: the fluid ahead of it and
/// behind it can only move with it, so every face of the channel carries the
/// piston's velocity (mass conservation across each cross-section).
#[test]
fn a_piston_in_an_open_channel_moves_all_the_fluid_at_its_speed() {
    let grid = Grid::new([0.0; 2], [2.0, 0.25], [64, 8]).unwrap();
    let walls = [[Wall::Open; 2], [Wall::Closed; 2]];
    let (mut gas, _) = Smoke::new(&grid, still_air(walls), &[], &[]).unwrap();
    let piston = Cuboid::new([0.6, -1.0], [0.8, 1.0]).unwrap();
    let speed = 0.4;
    gas.set_moving_solids(Some(moving(&grid, &piston, [speed, 0.0])))
        .unwrap();
    gas.step(0.01).unwrap();
    let u = gas.velocity();
    for f in u.component(0).as_slice() {
        assert!((f64::from(*f) - speed).abs() < 1e-5, "x velocity {f}");
    }
    for f in u.component(1).as_slice() {
        assert!(f.abs() < 1e-5, "y velocity {f}");
    }
    // The solid gone, the cells it covered are fluid again.
    gas.set_moving_solids(None).unwrap();
    assert!(gas.solid().as_slice().iter().all(|s| !s));
    gas.step(0.01).unwrap();
}

/// A ball moving through air in a box open at the top: the normal velocity
/// on each face between the ball's cells and the fluid is the ball's, the
/// fluid is divergence free, and what the ball pushes out through the open
/// top balances the flux through its boundary, zero: the air's volume is
/// kept. The still obstacle beside it keeps its faces at rest.
#[test]
fn a_moving_ball_holds_its_faces_and_the_fluid_stays_divergence_free() {
    let grid = Grid::new([0.0; 3], [1.0; 3], [20; 3]).unwrap();
    let walls = [
        [Wall::Closed; 2],
        [Wall::Closed, Wall::Open],
        [Wall::Closed; 2],
    ];
    let block = Cuboid::new([0.7, 0.0, 0.0], [1.0, 0.3, 1.0]).unwrap();
    let (mut gas, _) = Smoke::new(&grid, still_air(walls), &[&block], &[]).unwrap();
    let ball = Sphere::new([0.45, 0.4, 0.5], 0.2).unwrap();
    let velocity = [0.3, -0.2, 0.1];
    let solids = moving(&grid, &ball, velocity);
    let covered = solids.cells.clone();
    gas.set_moving_solids(Some(solids)).unwrap();
    gas.step(0.01).unwrap();
    let u = gas.velocity();
    let n = grid.cells();
    let obstacle = gas.solid();
    let mut ball_faces = 0;
    for a in 0..3 {
        for (f, value) in u.component(a).as_slice().iter().enumerate() {
            let shape = u.component(a).shape();
            let mut face = [0usize; 3];
            let mut rest = f;
            for b in (0..3).rev() {
                face[b] = rest % shape[b];
                rest /= shape[b];
            }
            let below = (face[a] > 0).then(|| {
                let mut c = face;
                c[a] -= 1;
                c
            });
            let above = (face[a] < n[a]).then_some(face);
            let sides: Vec<[usize; 3]> = below.into_iter().chain(above).collect();
            let in_ball = sides.iter().filter(|&&c| covered[c]).count();
            let in_block = sides
                .iter()
                .filter(|&&c| obstacle[c] && !covered[c])
                .count();
            if in_ball == 1 && in_block == 0 && sides.len() == 2 {
                ball_faces += 1;
                assert!(
                    (f64::from(*value) - velocity[a]).abs() < 1e-6,
                    "face {face:?} of axis {a}: {value} against {}",
                    velocity[a]
                );
            }
            if in_block == 1 && in_ball == 0 && sides.len() == 2 {
                assert_eq!(*value, 0.0, "a face of the still block moved");
            }
        }
    }
    assert!(ball_faces > 100, "{ball_faces} faces between ball and air");
    let dx = grid.dx();
    let mut largest = 0.0f64;
    for i in 0..n[0] {
        for j in 0..n[1] {
            for k in 0..n[2] {
                if !obstacle[[i, j, k]] {
                    largest = largest.max(u.divergence([i, j, k]).abs());
                }
            }
        }
    }
    assert!(largest * dx < 1e-5, "divergence {largest} 1/s");
    // Volume: the flux out through the open top equals the flux the
    // ball's faces push into the fluid, which for a rigid motion is zero.
    let top: f64 = (0..n[0])
        .flat_map(|i| (0..n[2]).map(move |k| [i, n[1], k]))
        .map(|f| f64::from(u.component(1)[f]))
        .sum::<f64>()
        * dx
        * dx;
    assert!(top.abs() < 1e-6, "net outflow {top} m^3/s");
}

/// The twelve triangles of the closed box `(lower, upper)`.
fn box_sheet(lower: [f64; 3], upper: [f64; 3]) -> Vec<[[f64; 3]; 3]> {
    let corner = |c: usize| -> [f64; 3] {
        std::array::from_fn(|a| if c >> a & 1 == 1 { upper[a] } else { lower[a] })
    };
    let mut triangles = Vec::new();
    for a in 0..3 {
        let (b, c) = ((a + 1) % 3, (a + 2) % 3);
        for side in 0..2 {
            let q = [0, 1 << b, (1 << b) | (1 << c), 1 << c].map(|k| corner(k | side << a));
            triangles.push([q[0], q[1], q[2]]);
            triangles.push([q[0], q[2], q[3]]);
        }
    }
    triangles
}

/// Hot smoke inside a closed box of sheets (Guendelman et al. 2005, the
/// crossing test): it rises and swirls against the sheet but not one part of
/// it passes, though the box's sides fall between grid lines and cell
/// centres at no particular place; the faces the sheet closes stay at its
/// velocity, rest.
#[test]
fn hot_smoke_stays_inside_a_closed_sheet() {
    use meltburn_fluid::MovingSheets;
    use meltburn_levelset::barrier::Sheets;
    use std::sync::Arc;
    let grid = Grid::new([0.0; 3], [1.0; 3], [20; 3]).unwrap();
    let walls = [
        [Wall::Closed; 2],
        [Wall::Closed, Wall::Open],
        [Wall::Closed; 2],
    ];
    let mut parameters = GasParameters::air([0.0, -9.81, 0.0]);
    parameters.walls = walls;
    let (mut gas, _) = Smoke::new(&grid, parameters, &[], &[]).unwrap();
    let sheets = Sheets::new(&grid, box_sheet([0.27, 0.18, 0.31], [0.74, 0.66, 0.69]));
    let mut closed: [Array<bool, 3>; 3] =
        std::array::from_fn(|a| Array::new(grid.face_shape(a), false));
    sheets.face_crossings(|a, face, _, _| closed[a][face] = true);
    assert!(closed.iter().all(|c| c.as_slice().iter().any(|&f| f)));
    let cells = Array::new(grid.cells(), false);
    gas.set_moving_solids(Some(MovingSolids {
        fraction: Array::new(grid.cells(), 0.0),
        cells,
        velocity: MacVelocity::zeros(&grid),
        coupled: None,
        sheets: Some(MovingSheets {
            closed: closed.clone(),
            barrier: Arc::new(sheets),
        }),
    }))
    .unwrap();
    let inside = |c: [usize; 3]| {
        let x = grid.cell_center(c);
        (x[0] > 0.27 && x[0] < 0.74) && (x[1] > 0.18 && x[1] < 0.66) && (x[2] > 0.31 && x[2] < 0.69)
    };
    let mut state = gas.state();
    state.density = Array::from_fn_par(grid.cells(), |c| {
        let x = grid.cell_center(c);
        f32::from(u8::from(inside(c) && x[1] < 0.35 && x[0] < 0.45))
    });
    state.temperature = Array::from_fn_par(grid.cells(), |c| 290.0 + 310.0 * state.density[c]);
    let total: f64 = state.density.as_slice().iter().map(|&d| f64::from(d)).sum();
    gas.set_state(state).unwrap();
    for _ in 0..60 {
        gas.step(0.01).unwrap();
    }
    let density = gas.density();
    let outside: f64 = (0..grid.cell_count())
        .map(|c| density.unravel(c))
        .filter(|&c| !inside(c))
        .map(|c| f64::from(density[c]))
        .sum();
    assert_eq!(outside, 0.0, "smoke outside the sheet");
    let moved: f64 = (0..grid.cell_count())
        .map(|c| density.unravel(c))
        .map(|c| f64::from(density[c]) * grid.cell_center(c)[1])
        .sum::<f64>()
        / total;
    assert!(moved > 0.3, "the smoke rose to {moved}");
    for a in 0..3 {
        for (u, &c) in gas
            .velocity()
            .component(a)
            .as_slice()
            .iter()
            .zip(closed[a].as_slice())
        {
            if c {
                assert_eq!(*u, 0.0);
            }
        }
    }
    // The flow inside ran: the hot gas moves.
    let fastest = gas
        .velocity()
        .component(1)
        .as_slice()
        .iter()
        .fold(0.0f32, |m, u| m.max(u.abs()));
    assert!(fastest > 0.05, "{fastest}");
}
