//! One pressure projection timed, for `benches/pressure.py`:
//!
//! ```text
//! cargo run --release -p meltburn-bench --example poisson_benchmark -- N CASE SOLVER STOP
//! ```
//!
//! `CASE` is `smoke` or `liquid` (`meltburn_bench::pressure::Case`); `STOP` is `relative` (max-norm residual below 1e-6 of the
//! right-hand side) or `absolute` (max divergence left below 1e-3 per cell per
//! step in grid units: the test Mantaflow's default solver stops at). Prints one JSON line: assembly (with the solver's setup) and solve
//! seconds (the median of three solves from zero), iterations and divergences.

use meltburn_bench::pressure::{Case, Problem};
use meltburn_pressure::{Domain, Projection, SolverKind, Tolerance};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).map_or(Ok(64), |a| a.parse())?;
    let name = args.get(2).map_or("smoke", String::as_str).to_string();
    let kind =
        SolverKind::parse(args.get(3).map_or("mgpcg", String::as_str)).ok_or("unknown solver")?;
    let stop = args.get(4).map_or("relative", String::as_str).to_string();
    let case = match name.as_str() {
        "smoke" => Case::Smoke,
        "liquid" => Case::Liquid,
        other => return Err(format!("unknown case {other}: smoke or liquid").into()),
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
    let problem = Problem::new(n, case)?;
    let grid = &problem.grid;
    let started = Instant::now();
    let domain = Domain {
        free_surface: problem.phi.as_ref(),
        ..Domain::new(&problem.cells, problem.walls, problem.density)
    };
    let mut projection = Projection::new(grid, &domain, kind, tolerance)?;
    let mut u = problem.velocity.clone();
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
        "{{\"n\": {n}, \"case\": \"{name}\", \"solver\": \"{}\", \"stop\": \"{stop}\", \"cells\": {}, \"unknowns\": {}, \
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
