//! Every solver against the exact one, on irregular domains.

#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use meltburn_levelset::{Array, Grid, MacVelocity};
use meltburn_pressure::{CellKind, Domain, Projection, SolverKind, Tolerance, Wall};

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
    for kind in [SolverKind::Cholesky, SolverKind::Pcg, SolverKind::Mgpcg] {
        let mut projection =
            Projection::new(&grid, &Domain::new(&cells, walls, 1.0), kind, tolerance).unwrap();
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
    for other in &pressures[1..] {
        let difference = pressures[0]
            .iter()
            .zip(other)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(
            difference <= 1e-7 * scale,
            "pressures differ by {difference} (scale {scale})"
        );
    }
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
fn closed_box_with_interior_velocity_that_is_a_gradient_projects_to_rest() {
    // u = G phi, the discrete gradient of any phi, with zero normal velocity on the
    // walls: the discrete Helmholtz decomposition leaves nothing of it, so the
    // projection must return zero flow to the solver's tolerance.
    let grid = Grid::new([0.0; 3], [1.0, 0.75, 0.5], [16, 12, 8]).unwrap();
    let mut rng = Rng(99);
    let cells = random_cells(grid.cells(), &mut rng, 0.15, 0.0);
    let phi: Vec<f64> = (0..grid.cell_count()).map(|_| rng.next()).collect();
    let mut u = MacVelocity::zeros(&grid);
    let strides = cells.strides();
    for a in 0..3 {
        let n = grid.cells()[a];
        let c = &cells;
        let p = &phi;
        u.component_mut(a).par_update(|f, v| {
            if f[a] == 0 || f[a] == n {
                return;
            }
            let mut lower = f;
            lower[a] -= 1;
            if c[f] == CellKind::Fluid && c[lower] == CellKind::Fluid {
                let at = |i: [usize; 3]| p[(0..3).map(|b| i[b] * strides[b]).sum::<usize>()];
                *v = ((at(f) - at(lower)) / 0.0625) as f32;
            }
        });
    }
    let tolerance = Tolerance {
        relative: 1e-10,
        ..Tolerance::default()
    };
    for kind in [SolverKind::Cholesky, SolverKind::Pcg, SolverKind::Mgpcg] {
        let mut projection = Projection::new(
            &grid,
            &Domain::new(&cells, [[Wall::Closed; 2]; 3], 1.0),
            kind,
            tolerance,
        )
        .unwrap();
        let mut v = u.clone();
        projection.apply_solid_velocity(&mut v, |_, _| 0.0);
        projection.project(&mut v, 1.0, None).unwrap();
        // f32 storage of the velocity: rounding of about 1e-7 of the largest speed.
        assert!(
            v.max_speed() < 1e-6 * u.max_speed(),
            "{kind:?}: {} left of {}",
            v.max_speed(),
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
        &Domain::new(&cells, [[Wall::Open; 2]; 2], 1.0),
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

#[test]
fn iterative_solvers_match_cholesky_with_a_ghost_fluid_free_surface() {
    // A rough liquid blob (a sphere with noise on its level set) around a random
    // obstacle field: the ghost fluid coefficients 1/theta vary from 1 to 1000.
    let grid = Grid::new([0.0; 3], [1.0; 3], [20, 20, 20]).unwrap();
    let mut rng = Rng(2024);
    let phi = Array::from_fn_par(grid.cells(), |i| {
        let p = grid.cell_center(i);
        let r = ((p[0] - 0.5).powi(2) + (p[1] - 0.4).powi(2) + (p[2] - 0.5).powi(2)).sqrt();
        (r - 0.35) as f32
    });
    let mut phi = phi;
    for v in phi.as_mut_slice() {
        *v += (0.02 * (rng.next() - 0.5)) as f32;
    }
    let cells = Array::from_vec(
        grid.cells(),
        phi.as_slice()
            .iter()
            .map(|p| {
                if *p < 0.0 {
                    if rng.next() < 0.1 {
                        CellKind::Solid
                    } else {
                        CellKind::Fluid
                    }
                } else {
                    CellKind::Air
                }
            })
            .collect(),
    )
    .unwrap();
    let domain = Domain {
        free_surface: Some(&phi),
        ..Domain::new(&cells, [[Wall::Closed; 2]; 3], 1000.0)
    };
    let velocity = random_velocity(&grid, &mut rng);
    let tolerance = Tolerance {
        relative: 1e-10,
        ..Tolerance::default()
    };
    let mut pressures = Vec::new();
    for kind in [SolverKind::Cholesky, SolverKind::Pcg, SolverKind::Mgpcg] {
        let mut projection = Projection::new(&grid, &domain, kind, tolerance).unwrap();
        let mut u = velocity.clone();
        projection.apply_solid_velocity(&mut u, |_, _| 0.0);
        let report = projection.project(&mut u, 0.01, None).unwrap();
        assert!(
            report.divergence_after <= 1e-6 * report.divergence_before,
            "{kind:?}"
        );
        pressures.push(projection.pressure().to_vec());
    }
    let scale = pressures[0].iter().fold(0.0f64, |m, p| m.max(p.abs()));
    for other in &pressures[1..] {
        let difference = pressures[0]
            .iter()
            .zip(other)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(
            difference <= 1e-7 * scale,
            "pressures differ by {difference} (scale {scale})"
        );
    }
}

#[test]
fn multigrid_handles_a_thin_plate_with_a_hole() {
    // A plate one cell thick splits the box but for a small hole: coarse levels
    // must not leak across it, or the preconditioner is poor and iterations soar.
    let n = 32;
    let grid = Grid::new([0.0; 3], [1.0; 3], [n; 3]).unwrap();
    let cells = Array::from_fn_par(grid.cells(), |[i, j, k]| {
        let in_hole = (14..18).contains(&i) && (14..18).contains(&k);
        if j == 15 && !in_hole {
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
    let mut rng = Rng(5);
    let velocity = random_velocity(&grid, &mut rng);
    let tolerance = Tolerance {
        relative: 1e-10,
        ..Tolerance::default()
    };
    let mut pressures = Vec::new();
    for kind in [SolverKind::Cholesky, SolverKind::Mgpcg] {
        let mut projection =
            Projection::new(&grid, &Domain::new(&cells, walls, 1.0), kind, tolerance).unwrap();
        let mut u = velocity.clone();
        projection.apply_solid_velocity(&mut u, |_, _| 0.0);
        let report = projection.project(&mut u, 1.0, None).unwrap();
        if kind == SolverKind::Mgpcg {
            assert!(
                report.solve.iterations <= 40,
                "{} iterations",
                report.solve.iterations
            );
        }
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
fn solvers_agree_while_a_density_moves_through_a_fixed_domain() {
    // The same cells, a heavy blob (density ratio 10) moving through them step
    // by step, as a flame front does: each step reassembles after the last
    // (reusing its components), and every solver must agree with the exact one.
    let grid = Grid::new([0.0; 3], [1.0; 3], [12, 12, 12]).unwrap();
    let mut rng = Rng(31);
    let cells = random_cells(grid.cells(), &mut rng, 0.1, 0.0);
    let walls = [
        [Wall::Closed, Wall::Closed],
        [Wall::Closed, Wall::Open],
        [Wall::Closed; 2],
    ];
    let tolerance = Tolerance {
        relative: 1e-10,
        ..Tolerance::default()
    };
    let density = |step: usize| -> [Array<f32, 3>; 3] {
        let centre = [0.3 + 0.08 * step as f64, 0.5, 0.5];
        std::array::from_fn(|a| {
            Array::from_fn_par(grid.face_shape(a), |f| {
                let p = grid.face_center(a, f);
                let r2: f64 = (0..3).map(|b| (p[b] - centre[b]).powi(2)).sum();
                if r2 < 0.2 * 0.2 { 10.0 } else { 1.0 }
            })
        })
    };
    let first = density(0);
    fn domain<'a>(
        cells: &'a Array<CellKind, 3>,
        walls: [[Wall; 2]; 3],
        density: &'a [Array<f32, 3>; 3],
    ) -> Domain<'a, 3> {
        Domain {
            density: meltburn_pressure::Density::Faces(density),
            ..Domain::new(cells, walls, 1.0)
        }
    }
    let mut solvers: Vec<Projection<3>> =
        [SolverKind::Cholesky, SolverKind::Pcg, SolverKind::Mgpcg]
            .into_iter()
            .map(|kind| {
                Projection::new(&grid, &domain(&cells, walls, &first), kind, tolerance).unwrap()
            })
            .collect();
    let velocity = random_velocity(&grid, &mut rng);
    for step in 1..5 {
        let d = density(step);
        let mut pressures = Vec::new();
        for projection in &mut solvers {
            projection.set_domain(&domain(&cells, walls, &d)).unwrap();
            let mut u = velocity.clone();
            projection.apply_solid_velocity(&mut u, |_, _| 0.0);
            projection.project(&mut u, 0.01, None).unwrap();
            pressures.push(projection.pressure().to_vec());
        }
        let scale = pressures[0].iter().fold(0.0f64, |m, p| m.max(p.abs()));
        for other in &pressures[1..] {
            let difference = pressures[0]
                .iter()
                .zip(other)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            assert!(
                difference <= 1e-7 * scale,
                "step {step}: differ by {difference}"
            );
        }
    }
}

/// A closed wall of faces through the middle of an open box (a sheet,
/// Guendelman et al. 2005): the faces keep the velocity prescribed on them,
/// the cells on both sides end divergence free, and what drives the flow on
/// one side leaves the other's pressure as it was.
#[test]
fn closed_faces_separate_the_two_sides() {
    let grid = Grid::new([0.0, 0.0], [1.0, 1.0], [16, 16]).unwrap();
    let cells = Array::new(grid.cells(), CellKind::Fluid);
    let walls = [[Wall::Closed, Wall::Open], [Wall::Closed, Wall::Closed]];
    // The column of x faces at index 8, all of it: the left half is sealed.
    let closed: [Array<bool, 2>; 2] = [
        Array::from_fn_par(grid.face_shape(0), |[i, _]| i == 8),
        Array::new(grid.face_shape(1), false),
    ];
    let domain = Domain {
        closed_faces: Some(&closed),
        ..Domain::new(&cells, walls, 1.0)
    };
    let mut rng = Rng(5);
    let start = random_velocity(&grid, &mut rng);
    let mut left_pressures = Vec::new();
    for disturb_right in [false, true] {
        for kind in [SolverKind::Cholesky, SolverKind::Pcg, SolverKind::Mgpcg] {
            let mut projection = Projection::new(&grid, &domain, kind, TOLERANCE).unwrap();
            let mut u = start.clone();
            if disturb_right {
                u.component_mut(0).par_update(|[i, _], v| {
                    if i > 8 {
                        *v += 3.0;
                    }
                });
            }
            projection.apply_solid_velocity(&mut u, |_, _| 0.0);
            let report = projection.project(&mut u, 0.01, None).unwrap();
            assert!(
                report.divergence_after <= 1e-6 * report.divergence_before,
                "{kind:?}: {report:?}"
            );
            for j in 0..16 {
                assert_eq!(u.component(0)[[8, j]], 0.0);
            }
            let p = projection.pressure();
            left_pressures.push((0..8 * 16).map(|c| p[c]).collect::<Vec<f64>>());
        }
    }
    for other in &left_pressures[1..] {
        let difference = left_pressures[0]
            .iter()
            .zip(other)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(difference < 1e-6, "{difference}");
    }
}

const TOLERANCE: Tolerance = Tolerance {
    relative: 1e-10,
    absolute: 0.0,
    max_iterations: 10_000,
};
