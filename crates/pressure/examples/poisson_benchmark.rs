//! One pressure projection timed, for `benches/pressure.py`:
//!
//! ```text
//! cargo run --release -p meltburn-pressure --example poisson_benchmark -- N CASE SOLVER STOP
//! ```
//!
//! `CASE` is `smoke` (a unit cube of gas, open at the top, around a ball and a
//! slab) or `liquid` (a closed tank 60% full of water with a sloshing surface and
//! a ball under it); `STOP` is `relative` (max-norm residual below 1e-6 of the
//! right-hand side) or `absolute` (max divergence left below 1e-3 per cell per
//! step in grid units: the test Mantaflow's default solver stops at). The problem
//! is set in grid units (dx = 1, dt = 1) with velocities of about one cell per
//! step. Prints one JSON line: assembly (with the solver's setup) and solve
//! seconds (the median of three solves from zero), iterations and divergences.

use meltburn_levelset::shapes::{Cuboid, SignedDistance, Sphere};
use meltburn_levelset::{Array, Grid, MacVelocity};
use meltburn_pressure::{CellKind, Domain, Projection, SolverKind, Tolerance, Wall};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).map_or(Ok(64), |a| a.parse())?;
    let case = args.get(2).map_or("smoke", String::as_str).to_string();
    let kind =
        SolverKind::parse(args.get(3).map_or("mgpcg", String::as_str)).ok_or("unknown solver")?;
    let stop = args.get(4).map_or("relative", String::as_str).to_string();
    let size = n as f64;
    let grid = Grid::new([0.0; 3], [size; 3], [n; 3])?;
    let ball = Sphere::new([0.45 * size, 0.4 * size, 0.5 * size], 0.15 * size)?;
    let slab = Cuboid::new(
        [0.5 * size, 0.7 * size, 0.25 * size],
        [0.9 * size, 0.76 * size, 0.75 * size],
    )?;
    let surface = |x: f64, z: f64| {
        size * (0.6 + 0.05 * (2.0 * std::f64::consts::PI * x / size).sin() * (z / size))
    };
    let liquid = case == "liquid";
    let phi = Array::from_fn_par(grid.cells(), |i| {
        let p = grid.cell_center(i);
        (p[1] - surface(p[0], p[2])) as f32
    });
    let g = grid.clone();
    let cells = Array::from_fn_par(grid.cells(), |i| {
        let p = g.cell_center(i);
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
        (
            [
                [Wall::Closed; 2],
                [Wall::Closed, Wall::Open],
                [Wall::Closed; 2],
            ],
            1.0,
        )
    };
    let tolerance = match stop.as_str() {
        // The residual is (dx^2 / dt) times the divergence left: in grid units, the same.
        "absolute" => Tolerance {
            relative: 1e-14,
            absolute: 1e-3,
            max_iterations: 5000,
        },
        _ => Tolerance {
            relative: 1e-6,
            absolute: 0.0,
            max_iterations: 5000,
        },
    };
    let started = Instant::now();
    let domain = Domain {
        free_surface: liquid.then_some(&phi),
        ..Domain::new(&cells, walls, density)
    };
    let mut projection = Projection::new(&grid, &domain, kind, tolerance)?;
    // A plume, or falling liquid, with a swirl: about one cell per step.
    let mut u = MacVelocity::zeros(&grid);
    for a in 0..3 {
        let g = grid.clone();
        u.component_mut(a).par_update(|f, v| {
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
    projection.apply_solid_velocity(&mut u, |_, _| 0.0);
    // The first solve builds the solver's factorisation or hierarchy.
    projection.project(&mut u.clone(), 1.0, None)?;
    let setup = started.elapsed().as_secs_f64();
    let mut times = Vec::new();
    let mut report = None;
    for _ in 0..3 {
        let mut v = u.clone();
        projection.set_pressure(&vec![0.0; grid.cell_count()])?;
        let started = Instant::now();
        report = Some(projection.project(&mut v, 1.0, None)?);
        times.push(started.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    let report = report.ok_or("no solve")?;
    println!(
        "{{\"n\": {n}, \"case\": \"{case}\", \"solver\": \"{}\", \"stop\": \"{stop}\", \"cells\": {}, \"unknowns\": {}, \
         \"setup_s\": {setup:.4}, \"solve_s\": {:.4}, \"iterations\": {}, \"relative_residual\": {:.3e}, \
         \"divergence_before\": {:.4e}, \"divergence_after\": {:.4e}}}",
        report.solve.solver,
        grid.cell_count(),
        projection.system().unknown_count(),
        times[1],
        report.solve.iterations,
        report.solve.relative_residual,
        report.divergence_before,
        report.divergence_after
    );
    Ok(())
}
