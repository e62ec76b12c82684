//! Iterations and seconds of one pressure solve on a smoke domain with obstacles:
//! `cargo run --release -p meltburn-pressure --example solve_smoke_domain -- 128 mgpcg`.

use meltburn_levelset::shapes::{Cuboid, SignedDistance, Sphere};
use meltburn_levelset::{Array, Grid, MacVelocity};
use meltburn_pressure::{CellKind, Domain, Projection, SolverKind, Tolerance, Wall};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).map_or(Ok(64), |a| a.parse())?;
    let kind =
        SolverKind::parse(args.get(2).map_or("mgpcg", String::as_str)).ok_or("unknown solver")?;
    let grid = Grid::new([0.0; 3], [1.0; 3], [n; 3])?;
    let ball = Sphere::new([0.45, 0.45, 0.5], 0.15)?;
    let slab = Cuboid::new([0.5, 0.7, 0.25], [0.9, 0.76, 0.75])?;
    let g = grid.clone();
    let cells = Array::from_fn_par(grid.cells(), move |i| {
        let p = g.cell_center(i);
        if ball.contains(p) || slab.contains(p) {
            CellKind::Solid
        } else {
            CellKind::Fluid
        }
    });
    let walls = [
        [Wall::Closed; 2],
        [Wall::Closed, Wall::Open],
        [Wall::Closed; 2],
    ];
    let started = Instant::now();
    let mut projection = Projection::new(
        &grid,
        &Domain::new(&cells, walls, 1.0),
        kind,
        Tolerance::default(),
    )?;
    let assembled = started.elapsed().as_secs_f64();
    // A plume-like velocity: an upward jet with a swirl.
    let mut u = MacVelocity::zeros(&grid);
    for a in 0..3 {
        let g = grid.clone();
        u.component_mut(a).par_update(|f, v| {
            let [x, y, z] = g.face_center(a, f);
            let r2 = (x - 0.5).powi(2) + (z - 0.5).powi(2);
            *v = match a {
                1 => (2.0 * (-r2 / 0.02).exp() * (1.0 + 0.3 * (7.0 * y).sin())) as f32,
                0 => (0.3 * (z - 0.5) * (5.0 * y).cos()) as f32,
                _ => (-0.3 * (x - 0.5) * (5.0 * y).cos()) as f32,
            };
        });
    }
    projection.apply_solid_velocity(&mut u, |_, _| 0.0);
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..3 {
        let mut v = u.clone();
        projection.set_pressure(&vec![0.0; grid.cell_count()])?;
        let started = Instant::now();
        last = Some(projection.project(&mut v, 1.0, None)?);
        times.push(started.elapsed().as_secs_f64());
    }
    let report = last.ok_or("no solve")?;
    println!(
        "{n}^3 {:?}: assembly {assembled:.3} s, solves {:.3} / {:.3} / {:.3} s (the first builds the solver), {} iterations, {:.1} ms per iteration, relative residual {:.2e}, max divergence {:.2e} -> {:.2e}",
        kind,
        times[0],
        times[1],
        times[2],
        report.solve.iterations,
        1e3 * times[2] / report.solve.iterations.max(1) as f64,
        report.solve.relative_residual,
        report.divergence_before,
        report.divergence_after
    );
    Ok(())
}
