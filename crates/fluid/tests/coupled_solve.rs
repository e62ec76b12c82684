//! The coupled solid-fluid pressure (Guendelman et al. 2005; Losasso et al.
//! 2006, section VIII) against hydrostatics: a fluid and the solids in it at
//! rest under gravity, every velocity without pressure `-g dt`, must give
//! `dp/dy = -rho g` with the density of whatever fills each place.

#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use meltburn_fluid::{CoupledSolids, Flow, FlowSettings, Interface, MovingSolids};
use meltburn_levelset::{Array, Grid, MacVelocity};
use meltburn_pressure::{SolverKind, Tolerance, Wall};

const G: f64 = 9.81;
const DT: f64 = 0.01;

fn settings(walls: [[Wall; 3]; 2], density: f64) -> FlowSettings<3> {
    let walls = [
        [walls[0][0], walls[1][0]],
        [walls[0][1], walls[1][1]],
        [walls[0][2], walls[1][2]],
    ];
    FlowSettings {
        walls,
        density,
        solver: SolverKind::Mgpcg,
        tolerance: Tolerance {
            relative: 1e-10,
            ..Tolerance::default()
        },
    }
}

/// Solids at rest covering `cells`, coupled two ways with `density`, whose
/// velocity without pressure is free fall over the step.
fn at_rest(grid: &Grid<3>, cells: Array<bool, 3>, density: f32) -> MovingSolids<3> {
    let mut fall = MacVelocity::zeros(grid);
    fall.component_mut(1)
        .par_update(|_, u| *u = (-G * DT) as f32);
    let n = grid.cells();
    let faces: [Array<f32, 3>; 3] = std::array::from_fn(|a| {
        Array::from_fn_par(grid.face_shape(a), |face| {
            let below = face[a] > 0 && {
                let mut c = face;
                c[a] -= 1;
                cells[c]
            };
            let above = face[a] < n[a] && cells[face];
            if below || above { density } else { 0.0 }
        })
    });
    MovingSolids {
        fraction: Array::from_fn_par(grid.cells(), |c| f32::from(u8::from(cells[c]))),
        cells: cells.clone(),
        velocity: MacVelocity::zeros(grid),
        coupled: Some(CoupledSolids {
            weight: Array::new(grid.cells(), 0.0),
            cells,
            velocity: fall,
            density: faces,
        }),
        sheets: None,
    }
}

/// A closed box holding a layer of solid across its whole width: the column
/// is the same everywhere across, so nothing moves and the pressure falls
/// at `rho g` per metre in the fluid and at `rho_s g` in the layer.
#[test]
fn a_solid_layer_in_a_closed_box_carries_its_own_hydrostatic_gradient() {
    let grid = Grid::new([0.0; 3], [0.5, 1.0, 0.5], [8, 16, 8]).unwrap();
    let (rho, rho_s) = (1000.0, 400.0);
    let mut flow = Flow::new(
        &grid,
        settings([[Wall::Closed; 3]; 2], rho),
        Array::new(grid.cells(), false),
        None,
    )
    .unwrap();
    // Cells 6 to 9 in y: the layer from y = 0.375 to 0.625.
    let layer = Array::from_fn_par(grid.cells(), |c| (6..10).contains(&c[1]));
    flow.set_moving_solids(Some(at_rest(&grid, layer, rho_s as f32)))
        .unwrap();
    flow.add_gravity([0.0, -G, 0.0], DT);
    let projected = flow.project(DT, None, None).unwrap();
    assert!(projected.coupling.is_some());
    let p = flow.coupling_pressure().unwrap();
    let at = |y: f64| p.at([0.21, y, 0.33]);
    // Within the fluid below, within the layer, within the fluid above; and
    // below the first cell centre, where the floor's ghost cells answer.
    for (y0, y1, density) in [
        (0.05, 0.3, rho),
        (0.42, 0.58, rho_s),
        (0.7, 0.95, rho),
        (0.01, 0.03, rho),
    ] {
        let gradient = (at(y1) - at(y0)) / (y1 - y0);
        let exact = -density * G;
        assert!(
            (gradient - exact).abs() < 1e-6 * rho * G,
            "dp/dy = {gradient} between {y0} and {y1}, exact {exact}"
        );
    }
    // The fluid stays at rest.
    assert!(flow.velocity().max_speed() < 1e-6);
}

/// A tank with a free surface and a block of the liquid's own density in it:
/// the pressure is `rho g (h - y)` everywhere, in the block, near the floor
/// (the wall's ghost cells) and near the walls of an obstacle.
#[test]
fn a_neutrally_buoyant_block_sees_the_hydrostatic_pressure_of_the_tank() {
    let grid = Grid::new([0.0; 3], [1.0, 1.0, 0.5], [20, 20, 10]).unwrap();
    let rho = 1000.0;
    let h = 0.62;
    let phi = Array::from_fn_par(grid.cells(), |c| (grid.cell_center(c)[1] - h) as f32);
    // A static step on the floor at the right.
    let obstacle = Array::from_fn_par(grid.cells(), |c| c[0] >= 16 && c[1] < 4);
    let mut flow = Flow::new(
        &grid,
        settings(
            [[Wall::Closed; 3], [Wall::Closed, Wall::Open, Wall::Closed]],
            rho,
        ),
        obstacle,
        Some(Interface::FreeSurface(&phi)),
    )
    .unwrap();
    let block = Array::from_fn_par(grid.cells(), |c| {
        (6..12).contains(&c[0]) && (3..9).contains(&c[1]) && (3..7).contains(&c[2])
    });
    flow.set_moving_solids(Some(at_rest(&grid, block, rho as f32)))
        .unwrap();
    flow.add_gravity([0.0, -G, 0.0], DT);
    flow.project(DT, Some(Interface::FreeSurface(&phi)), None)
        .unwrap();
    let p = flow.coupling_pressure().unwrap();
    for x in [
        [0.45, 0.2, 0.25],  // inside the block
        [0.3, 0.15, 0.25],  // just below the block's bottom, beside it
        [0.5, 0.01, 0.05],  // between the floor and the first cell centres
        [0.78, 0.15, 0.25], // beside the step, within half a cell of it
        [0.9, 0.21, 0.25],  // on top of the step
        [0.45, 0.55, 0.25], // under the surface
    ] {
        let exact = rho * G * (h - x[1]);
        let got = p.at(x);
        assert!(
            (got - exact).abs() < 1e-6 * rho * G * h,
            "p{x:?} = {got}, hydrostatic {exact}"
        );
    }
}
