//! Every solver against the exact one, on irregular domains.

#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use meltburn_levelset::{Array, Grid, MacVelocity};
use meltburn_pressure::{CellKind, Projection, SolverKind, Tolerance, Wall};

/// A small deterministic generator (xorshift64*), so the domains are reproducible.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn random_cells<const D: usize>(
    shape: [usize; D],
    rng: &mut Rng,
    solid: f64,
    air: f64,
) -> Array<CellKind, D> {
    let n: usize = shape.iter().product();
    let kinds = (0..n)
        .map(|_| {
            let x = rng.next();
            if x < solid {
                CellKind::Solid
            } else if x < solid + air {
                CellKind::Air
            } else {
                CellKind::Fluid
            }
        })
        .collect();
    Array::from_vec(shape, kinds).unwrap()
}

fn random_velocity<const D: usize>(grid: &Grid<D>, rng: &mut Rng) -> MacVelocity<D> {
    let mut u = MacVelocity::zeros(grid);
    for a in 0..D {
        for v in u.component_mut(a).as_mut_slice() {
            *v = (2.0 * rng.next() - 1.0) as f32;
        }
    }
    u
}

fn compare<const D: usize>(grid: Grid<D>, walls: [[Wall; 2]; D], solid: f64, air: f64, seed: u64) {
    let mut rng = Rng(seed);
    let cells = random_cells(grid.cells(), &mut rng, solid, air);
    let tolerance = Tolerance {
        relative: 1e-10,
        ..Tolerance::default()
    };
    let velocity = random_velocity(&grid, &mut rng);
    let mut pressures = Vec::new();
    for kind in [SolverKind::Cholesky, SolverKind::Pcg] {
        let mut projection =
            Projection::new(&grid, cells.clone(), walls, 1.0, kind, tolerance).unwrap();
        let mut u = velocity.clone();
        projection.apply_solid_velocity(&mut u, |_, _| 0.0);
        let report = projection.project(&mut u, 0.01, None).unwrap();
        assert!(
            report.divergence_after <= 1e-6 * report.divergence_before.max(1.0),
            "{kind:?}: divergence {} after (before {})",
            report.divergence_after,
            report.divergence_before
        );
        pressures.push(projection.pressure().to_vec());
    }
    let scale = pressures[0].iter().fold(0.0f64, |m, p| m.max(p.abs()));
    let difference = pressures[0]
        .iter()
        .zip(&pressures[1])
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(
        difference <= 1e-7 * scale,
        "pressures differ by {difference} (scale {scale})"
    );
}

#[test]
fn pcg_matches_cholesky_on_random_2d_domains_with_air_and_solids() {
    for seed in 1..6 {
        let grid = Grid::new([0.0, 0.0], [1.0, 0.75], [32, 24]).unwrap();
        compare(
            grid,
            [[Wall::Closed, Wall::Open], [Wall::Closed, Wall::Closed]],
            0.2,
            0.05,
            seed,
        );
    }
}

#[test]
fn pcg_matches_cholesky_on_random_closed_3d_domains() {
    // Closed walls and no air: many floating components, each a pure Neumann problem.
    for seed in 7..10 {
        let grid = Grid::new([0.0; 3], [1.0, 1.0, 0.5], [14, 14, 7]).unwrap();
        compare(grid, [[Wall::Closed; 2]; 3], 0.25, 0.0, seed);
    }
}

#[test]
fn pcg_matches_cholesky_on_open_3d_domains() {
    for seed in 11..13 {
        let grid = Grid::new([0.0; 3], [1.0, 1.0, 1.0], [12, 12, 12]).unwrap();
        compare(
            grid,
            [
                [Wall::Open, Wall::Closed],
                [Wall::Closed, Wall::Open],
                [Wall::Open; 2],
            ],
            0.15,
            0.0,
            seed,
        );
    }
}

#[test]
fn closed_box_with_interior_velocity_projects_to_rest_when_flow_is_a_gradient() {
    // u = grad(phi) with zero normal component on the walls: the projection
    // removes all of it (the Helmholtz decomposition has no solenoidal part).
    let grid = Grid::new([0.0; 2], [1.0, 1.0], [32, 32]).unwrap();
    let cells = Array::new(grid.cells(), CellKind::Fluid);
    let mut u = MacVelocity::zeros(&grid);
    let pi = std::f64::consts::PI;
    // phi = cos(pi x) cos(pi y): grad phi . n = 0 on the walls of the unit square.
    for a in 0..2 {
        let g = grid.clone();
        u.component_mut(a).par_update(|f, v| {
            let [x, y] = g.face_center(a, f);
            *v = if a == 0 {
                -pi * (pi * x).sin() * (pi * y).cos()
            } else {
                -pi * (pi * x).cos() * (pi * y).sin()
            } as f32;
        });
    }
    // Use the discrete gradient exactly: project once, then what remains is
    // the discretely divergence-free part; project the discrete gradient field.
    let tolerance = Tolerance {
        relative: 1e-10,
        ..Tolerance::default()
    };
    for kind in [SolverKind::Cholesky, SolverKind::Pcg] {
        let mut projection = Projection::new(
            &grid,
            cells.clone(),
            [[Wall::Closed; 2]; 2],
            1.0,
            kind,
            tolerance,
        )
        .unwrap();
        let mut v = u.clone();
        projection.apply_solid_velocity(&mut v, |_, _| 0.0);
        let report = projection.project(&mut v, 1.0, None).unwrap();
        // Velocities are stored in f32: rounding leaves about 1e-7 |u| / dx.
        assert!(report.divergence_after < 1e-5 * report.divergence_before);
        // The field was a (continuous) gradient: what is left is the O(dx^2)
        // difference between the continuous and discrete gradients.
        let left = v.max_speed();
        assert!(
            left < 0.02 * u.max_speed(),
            "{kind:?}: {left} left of {}",
            u.max_speed()
        );
    }
}

#[test]
fn poisson_solvers_report_zero_rhs() {
    let grid = Grid::new([0.0; 2], [1.0, 1.0], [8, 8]).unwrap();
    let cells = Array::new(grid.cells(), CellKind::Fluid);
    let mut p = Projection::new(
        &grid,
        cells,
        [[Wall::Open; 2]; 2],
        1.0,
        SolverKind::Pcg,
        Tolerance::default(),
    )
    .unwrap();
    let mut u = MacVelocity::zeros(&grid);
    let report = p.project(&mut u, 0.1, None).unwrap();
    assert_eq!(
        report.solve.stop,
        meltburn_pressure::StopReason::ZeroRightHandSide
    );
    let solver = SolverKind::Pcg.build::<2>();
    assert_eq!(solver.name(), "mic-pcg");
}
