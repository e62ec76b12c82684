//! One pressure projection's problem on an n^3 grid in grid units (dx = 1,
//! dt = 1), with velocities of about one cell per step.

use meltburn_levelset::shapes::{Cuboid, SignedDistance, Sphere};
use meltburn_levelset::{Array, Grid, MacVelocity};
use meltburn_pressure::{CellKind, Wall};
use std::error::Error;

/// Which fluid fills the cube.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Case {
    /// A unit cube of gas, open at the top, around a ball and a slab, with a
    /// swirling plume rising through it.
    Smoke,
    /// A closed tank 60% full of water with a sloshing surface and a ball
    /// under it, the water falling with a swirl.
    Liquid,
}

/// The grid, the cells' kinds, the liquid's level set (`Case::Liquid`), the
/// walls, the fluid's density and the velocity to project.
pub struct Problem {
    /// The n^3 grid of unit cells.
    pub grid: Grid<3>,
    /// Each cell's kind: fluid, solid or (above the water) air.
    pub cells: Array<CellKind, 3>,
    /// The liquid's signed distance, negative in the water.
    pub phi: Option<Array<f32, 3>>,
    /// Closed walls, and an open top for smoke.
    pub walls: [[Wall; 2]; 3],
    /// The fluid's density: 1 for gas, 1000 for water.
    pub density: f64,
    /// The velocity to make divergence free.
    pub velocity: MacVelocity<3>,
}

impl Problem {
    /// The problem of `case` on an `n`^3 grid.
    pub fn new(n: usize, case: Case) -> Result<Self, Box<dyn Error>> {
        let size = n as f64;
        let grid = Grid::new([0.0; 3], [size; 3], [n; 3])?;
        let ball = Sphere::new([0.45 * size, 0.4 * size, 0.5 * size], 0.15 * size)?;
        let slab = Cuboid::new(
            [0.5 * size, 0.7 * size, 0.25 * size],
            [0.9 * size, 0.76 * size, 0.75 * size],
        )?;
        let liquid = case == Case::Liquid;
        let surface = |x: f64, z: f64| {
            size * (0.6 + 0.05 * (2.0 * std::f64::consts::PI * x / size).sin() * (z / size))
        };
        let phi = Array::from_fn_par(grid.cells(), |i| {
            let p = grid.cell_center(i);
            (p[1] - surface(p[0], p[2])) as f32
        });
        let cells = Array::from_fn_par(grid.cells(), |i| {
            let p = grid.cell_center(i);
            if ball.contains(p) || (!liquid && slab.contains(p)) {
                CellKind::Solid
            } else if liquid && phi[i] >= 0.0 {
                CellKind::Air
            } else {
                CellKind::Fluid
            }
        });
        let (walls, density) = if liquid {
            ([[Wall::Closed; 2]; 3], 1000.0)
        } else {
            let open_top = [
                [Wall::Closed; 2],
                [Wall::Closed, Wall::Open],
                [Wall::Closed; 2],
            ];
            (open_top, 1.0)
        };
        let mut velocity = MacVelocity::zeros(&grid);
        for a in 0..3 {
            let g = grid.clone();
            velocity.component_mut(a).par_update(|f, v| {
                let [x, y, z] = g.face_center(a, f).map(|c| c / size);
                let r2 = (x - 0.5).powi(2) + (z - 0.5).powi(2);
                *v = match (a, liquid) {
                    (1, false) => (-r2 / 0.02).exp() * (1.0 + 0.3 * (7.0 * y).sin()),
                    (1, true) => -0.3 + 0.2 * (5.0 * x).sin() * (3.0 * z).cos(),
                    (0, _) => 0.3 * (z - 0.5) * (5.0 * y).cos(),
                    _ => -0.3 * (x - 0.5) * (5.0 * y).cos(),
                } as f32;
            });
        }
        Ok(Self {
            grid,
            cells,
            phi: liquid.then_some(phi),
            walls,
            density,
            velocity,
        })
    }
}
