//! The discrete Poisson equation against manufactured solutions, and the
//! projection against what hydrostatics and conservation demand.
//!
//! Manufactured solutions: pick `p`, compute `f = -div(beta grad p)` by hand, solve
//! `A p_h = h^2 f` and measure `max |p_h - p|` over the fluid cells as `h` halves.
//! Second order in the solution is what cell-centred finite differences give
//! (LeVeque, *Finite Difference Methods for ODEs and PDEs*, chapter 3), and what
//! the ghost fluid method keeps at a curved Dirichlet interface (Gibou, Fedkiw,
//! Cheng and Kang 2002, "A second-order-accurate symmetric discretization of the
//! Poisson equation on irregular domains", section 4).

#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use meltburn_levelset::{Array, Grid, MacVelocity};
use meltburn_pressure::{
    Assembly, CellKind, Density, Domain, FaceRole, Front, Projection, SolverKind, Tolerance, Wall,
};
use std::f64::consts::PI;

const TIGHT: Tolerance = Tolerance {
    relative: 1e-12,
    absolute: 0.0,
    max_iterations: 20_000,
};

/// Solves the manufactured problem on an `n`-cell-wide unit square and returns
/// the max error over the unknowns (after removing the mean when `floating`).
fn manufactured_error(
    n: usize,
    walls: [[Wall; 2]; 2],
    inside: &(dyn Fn([f64; 2]) -> bool + Sync),
    phi: Option<&(dyn Fn([f64; 2]) -> f64 + Sync)>,
    beta: &(dyn Fn([f64; 2]) -> f64 + Sync),
    exact: &(dyn Fn([f64; 2]) -> f64 + Sync),
    source: &(dyn Fn([f64; 2]) -> f64 + Sync),
) -> f64 {
    let grid = Grid::new([0.0; 2], [1.0; 2], [n, n]).unwrap();
    let g = grid.clone();
    let cells = Array::from_fn_par(grid.cells(), |i| {
        if inside(g.cell_center(i)) {
            CellKind::Fluid
        } else {
            CellKind::Air
        }
    });
    let level_set =
        phi.map(|phi| Array::from_fn_par(grid.cells(), |i| phi(grid.cell_center(i)) as f32));
    let densities: [Array<f32, 2>; 2] = std::array::from_fn(|a| {
        Array::from_fn_par(grid.face_shape(a), |f| {
            (1.0 / beta(grid.face_center(a, f))) as f32
        })
    });
    let domain = Domain {
        cells: &cells,
        walls,
        density: Density::Faces(&densities),
        free_surface: level_set.as_ref(),
        front: None,
        closed_faces: None,
    };
    let assembly = Assembly::new(&grid, &domain).unwrap();
    let system = assembly.system();
    let h2 = grid.dx() * grid.dx();
    let mut rhs: Vec<f64> = (0..grid.cell_count())
        .map(|c| {
            if system.is_unknown(c) {
                h2 * source(grid.cell_center(cells.unravel(c)))
            } else {
                0.0
            }
        })
        .collect();
    let mut p = vec![0.0; grid.cell_count()];
    let mut solver = SolverKind::Cholesky.build::<2>();
    solver.solve(system, &mut rhs, &mut p, &TIGHT).unwrap();
    let floating = system.floating_component_count() > 0;
    let unknowns: Vec<usize> = (0..grid.cell_count())
        .filter(|&c| system.is_unknown(c))
        .collect();
    let exact_at: Vec<f64> = unknowns
        .iter()
        .map(|&c| exact(grid.cell_center(cells.unravel(c))))
        .collect();
    let shift = if floating {
        exact_at.iter().sum::<f64>() / exact_at.len() as f64
            - unknowns.iter().map(|&c| p[c]).sum::<f64>() / unknowns.len() as f64
    } else {
        0.0
    };
    unknowns
        .iter()
        .zip(&exact_at)
        .map(|(&c, e)| (p[c] + shift - e).abs())
        .fold(0.0, f64::max)
}

fn orders(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

/// The least-squares slope of `log2(error)` against the number of halvings.
fn fitted_order(errors: &[f64]) -> f64 {
    let n = errors.len() as f64;
    let xs: Vec<f64> = (0..errors.len()).map(|i| i as f64).collect();
    let ys: Vec<f64> = errors.iter().map(|e| -e.log2()).collect();
    let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    sxy / sxx
}

/// Second order: the fitted rate at least 1.8, and no single halving below 1.2
/// (a ghost fluid interface cuts the cells differently at each resolution, which
/// makes single rates scatter about the fitted one).
fn assert_second_order(name: &str, errors: &[f64]) {
    let o = orders(errors);
    let fitted = fitted_order(errors);
    eprintln!("{name}: errors {errors:?}, orders {o:.2?}, fitted {fitted:.2}");
    assert!(
        fitted > 1.8 && o.iter().all(|&k| k > 1.2),
        "{name}: orders {o:?} (errors {errors:?})"
    );
}

const RESOLUTIONS: [usize; 4] = [16, 32, 64, 128];

#[test]
fn dirichlet_walls_converge_at_second_order() {
    let exact = |p: [f64; 2]| (PI * p[0]).sin() * (PI * p[1]).sin();
    let errors: Vec<f64> = RESOLUTIONS
        .iter()
        .map(|&n| {
            manufactured_error(
                n,
                [[Wall::Open; 2]; 2],
                &|_| true,
                None,
                &|_| 1.0,
                &exact,
                &|p| 2.0 * PI * PI * exact(p),
            )
        })
        .collect();
    assert_second_order("Dirichlet", &errors);
}

#[test]
fn neumann_walls_converge_at_second_order() {
    let exact = |p: [f64; 2]| (PI * p[0]).cos() * (PI * p[1]).cos();
    let errors: Vec<f64> = RESOLUTIONS
        .iter()
        .map(|&n| {
            manufactured_error(
                n,
                [[Wall::Closed; 2]; 2],
                &|_| true,
                None,
                &|_| 1.0,
                &exact,
                &|p| 2.0 * PI * PI * exact(p),
            )
        })
        .collect();
    assert_second_order("Neumann", &errors);
}

#[test]
fn variable_density_converges_at_second_order() {
    // beta = 1 + x^2: f = -div(beta grad p) = -2x p_x + 2 pi^2 beta p.
    let exact = |p: [f64; 2]| (PI * p[0]).sin() * (PI * p[1]).sin();
    let beta = |p: [f64; 2]| 1.0 + p[0] * p[0];
    let source = |p: [f64; 2]| {
        let px = PI * (PI * p[0]).cos() * (PI * p[1]).sin();
        -2.0 * p[0] * px + 2.0 * PI * PI * beta(p) * exact(p)
    };
    let errors: Vec<f64> = RESOLUTIONS
        .iter()
        .map(|&n| {
            manufactured_error(
                n,
                [[Wall::Open; 2]; 2],
                &|_| true,
                None,
                &beta,
                &exact,
                &source,
            )
        })
        .collect();
    assert_second_order("variable density", &errors);
}

#[test]
fn ghost_fluid_free_surface_through_a_circle_converges_at_second_order() {
    // Liquid inside r < R, p = (R^2 - r^2)(1 + x) vanishing on the interface;
    // -laplacian p = 8x + 2.
    let r = 0.3;
    let radius = |p: [f64; 2]| ((p[0] - 0.5).powi(2) + (p[1] - 0.5).powi(2)).sqrt();
    let phi = move |p: [f64; 2]| radius(p) - r;
    let exact = move |p: [f64; 2]| (r * r - radius(p).powi(2)) * (1.0 + p[0]);
    let errors: Vec<f64> = [32, 64, 128, 256]
        .iter()
        .map(|&n| {
            manufactured_error(
                n,
                [[Wall::Closed; 2]; 2],
                &|p| phi(p) < 0.0,
                Some(&phi),
                &|_| 1.0,
                &exact,
                &|p| 8.0 * p[0] + 2.0,
            )
        })
        .collect();
    assert_second_order("ghost fluid circle", &errors);
    // Without the ghost fluid condition (the interface moved to the air cell's
    // centre) the error is first order: the test would notice losing it.
    let first_order: Vec<f64> = [32, 64, 128, 256]
        .iter()
        .map(|&n| {
            manufactured_error(
                n,
                [[Wall::Closed; 2]; 2],
                &|p| phi(p) < 0.0,
                None,
                &|_| 1.0,
                &exact,
                &|p| 8.0 * p[0] + 2.0,
            )
        })
        .collect();
    assert!(fitted_order(&first_order) < 1.3, "{first_order:?}");
}

/// Solves `-laplacian p = source` in the ball (disk in 2D) of radius `r` around
/// the domain's centre with `p = 0` on its surface, through the ghost fluid
/// condition, with `solver`; returns the pressure, the cell kinds and the assembly.
fn ball<const D: usize>(
    n: usize,
    r: f64,
    source: f64,
    solver: SolverKind,
) -> (Vec<f64>, Array<CellKind, D>, Assembly<D>, Grid<D>) {
    let grid = Grid::new([0.0; D], [1.0; D], [n; D]).unwrap();
    let rad = |p: [f64; D]| p.iter().map(|x| (x - 0.5).powi(2)).sum::<f64>().sqrt();
    let phi = Array::from_fn_par(grid.cells(), |i| (rad(grid.cell_center(i)) - r) as f32);
    let cells = Array::from_fn_par(grid.cells(), |i| {
        if phi[i] < 0.0 {
            CellKind::Fluid
        } else {
            CellKind::Air
        }
    });
    let domain = Domain {
        free_surface: Some(&phi),
        ..Domain::new(&cells, [[Wall::Closed; 2]; D], 1.0)
    };
    let assembly = Assembly::new(&grid, &domain).unwrap();
    let h2 = grid.dx() * grid.dx();
    let mut rhs: Vec<f64> = (0..grid.cell_count())
        .map(|c| {
            if assembly.system().is_unknown(c) {
                source * h2
            } else {
                0.0
            }
        })
        .collect();
    let mut p = vec![0.0; grid.cell_count()];
    solver
        .build::<D>()
        .solve(
            assembly.system(),
            &mut rhs,
            &mut p,
            &Tolerance {
                relative: 1e-11,
                ..TIGHT
            },
        )
        .unwrap();
    (p, cells, assembly, grid)
}

#[test]
fn ghost_fluid_free_surface_through_a_sphere_converges_at_second_order_in_3d() {
    // p = R^2 - r^2, -laplacian p = 6, p = 0 on the sphere; solved with MGPCG.
    let r = 0.32;
    let errors: Vec<f64> = [16, 32, 64]
        .iter()
        .map(|&n| {
            let (p, cells, assembly, grid) = ball::<3>(n, r, 6.0, SolverKind::Mgpcg);
            (0..grid.cell_count())
                .filter(|&c| assembly.system().is_unknown(c))
                .map(|c| {
                    let x = grid.cell_center(cells.unravel(c));
                    let r2: f64 = x.iter().map(|v| (v - 0.5).powi(2)).sum();
                    (p[c] - (r * r - r2)).abs()
                })
                .fold(0.0, f64::max)
        })
        .collect();
    assert_second_order("ghost fluid sphere", &errors);
}

#[test]
fn ghost_fluid_gradient_converges_at_first_order() {
    // The face gradients (p_upper - p_lower) / h against the exact -2 (x_a - 1/2) at
    // every face between two liquid cells of the disk, p = R^2 - r^2. Near the
    // interface the gradient's error is first order (Gibou et al. 2002, section 4);
    // it reaches that rate only once the cells are a few hundredths of the radius,
    // hence the resolutions.
    let r = 0.3;
    let errors: Vec<f64> = [128, 256, 512]
        .iter()
        .map(|&n| {
            let (p, cells, assembly, grid) = ball::<2>(n, r, 4.0, SolverKind::Cholesky);
            let h = grid.dx();
            let mut worst = 0.0f64;
            for a in 0..2 {
                let shape = grid.face_shape(a);
                let strides = meltburn_levelset::array::strides_of(shape);
                for f in 0..shape.iter().product::<usize>() {
                    if assembly.role(a, f) != FaceRole::Interior {
                        continue;
                    }
                    let face = meltburn_levelset::array::unravel(f, &shape, &strides);
                    let mut lower = face;
                    lower[a] -= 1;
                    let gradient = (p[cells.linear(face)] - p[cells.linear(lower)]) / h;
                    worst =
                        worst.max((gradient + 2.0 * (grid.face_center(a, face)[a] - 0.5)).abs());
                }
            }
            worst
        })
        .collect();
    let o = orders(&errors);
    eprintln!(
        "ghost fluid gradient: errors {errors:?}, orders {o:.2?}, fitted {:.2}",
        fitted_order(&errors)
    );
    assert!(
        fitted_order(&errors) > 0.85 && o[o.len() - 1] > 0.95,
        "orders {o:?}"
    );
}

/// The worst error of the face gradients `beta (p_upper - p_lower) / h` that the
/// projection applies, on every interior and Dirichlet face of a ball with
/// `p = R^2 - r^2`, against the exact `-2 (x_a - 1/2)` at the face centre (the
/// air's pressure is zero).
fn worst_face_gradient_error<const D: usize>(n: usize, r: f64, solver: SolverKind) -> f64 {
    let (p, cells, assembly, grid) = ball::<D>(n, r, 2.0 * D as f64, solver);
    let h = grid.dx();
    let mut worst = 0.0f64;
    for a in 0..D {
        let shape = grid.face_shape(a);
        let strides = meltburn_levelset::array::strides_of(shape);
        for f in 0..shape.iter().product::<usize>() {
            if !matches!(
                assembly.role(a, f),
                FaceRole::Interior | FaceRole::Dirichlet
            ) {
                continue;
            }
            let face = meltburn_levelset::array::unravel(f, &shape, &strides);
            let mut lower = face;
            lower[a] -= 1;
            let pressure = |c: [usize; D]| {
                let i = cells.linear(c);
                if assembly.system().is_unknown(i) {
                    p[i]
                } else {
                    0.0
                }
            };
            let gradient = assembly.coefficient(a, f) * (pressure(face) - pressure(lower)) / h;
            let exact = -2.0 * (grid.face_center(a, face)[a] - 0.5);
            worst = worst.max((gradient - exact).abs());
        }
    }
    worst
}

/// A radius that puts the surface of the ball `offset` cells beyond the
/// centres of the cells at `(m + 1/2, 1/2, ..) h` from the domain's centre
/// (and their mirror images), with `m` the cell nearest `r`.
fn radius_through_centres<const D: usize>(n: usize, r: f64, offset: f64) -> f64 {
    let h = 1.0 / n as f64;
    let m = (r / h - 0.5).round();
    h * (((m + 0.5).powi(2) + 0.25 * (D - 1) as f64).sqrt() + offset)
}

#[test]
fn ghost_fluid_gradient_converges_when_the_surface_passes_next_to_a_cell_centre() {
    // Gibou, Fedkiw, Cheng and Kang 2002 move an interface closer than a small
    // fraction of a cell out to that fraction to bound 1 / theta. Done for a
    // cell whose centre lies closer than that to the surface, all of its faces
    // into the air take the same gradient whatever the surface's normal: with
    // the bound at 1e-3 and the surface 1e-6 of a cell from some centres, the
    // worst face was 0.42 off in 3D at 32^3 and 64^3 and 0.30 in 2D at 128^2
    // to 512^2, not shrinking. The gradient on every face the projection
    // updates must converge at first order in the max norm however close the
    // surface passes.
    for offset in [1e-7, 1e-6, 1e-4, 1e-3, 1e-2, 0.2] {
        let errors_3d: Vec<f64> = [32, 64]
            .iter()
            .map(|&n| {
                let r = radius_through_centres::<3>(n, 0.32, offset);
                worst_face_gradient_error::<3>(n, r, SolverKind::Mgpcg)
            })
            .collect();
        let errors_2d: Vec<f64> = [128, 256, 512]
            .iter()
            .map(|&n| {
                let r = radius_through_centres::<2>(n, 0.3, offset);
                worst_face_gradient_error::<2>(n, r, SolverKind::Cholesky)
            })
            .collect();
        eprintln!(
            "surface {offset:e} cells from a centre: 3D errors {errors_3d:?} (orders {:.2?}), \
             2D errors {errors_2d:?} (orders {:.2?})",
            orders(&errors_3d),
            orders(&errors_2d)
        );
        for errors in [&errors_3d, &errors_2d] {
            // Gradients are of order 0.6 here; first order, with the scatter
            // of an interface that cuts the cells differently at each h.
            assert!(
                errors.iter().all(|&e| e < 0.1) && fitted_order(errors) > 0.8,
                "offset {offset:e}: errors {errors:?}"
            );
        }
    }
}

#[test]
fn hydrostatic_tank_has_exactly_linear_pressure_and_stays_at_rest() {
    // Water (1000 kg/m^3) up to H = 0.61 m in a closed 1 m box; one step of gravity
    // then the projection: the velocity returns to zero and p = rho g (H - y).
    let grid = Grid::new([0.0; 3], [1.0, 1.0, 0.5], [20, 20, 10]).unwrap();
    let (rho, g, level, dt) = (1000.0, 9.81, 0.61, 0.01);
    let phi = Array::from_fn_par(grid.cells(), |i| (grid.cell_center(i)[1] - level) as f32);
    let cells = Array::from_fn_par(grid.cells(), |i| {
        if phi[i] < 0.0 {
            CellKind::Fluid
        } else {
            CellKind::Air
        }
    });
    let domain = Domain {
        free_surface: Some(&phi),
        ..Domain::new(&cells, [[Wall::Closed; 2]; 3], rho)
    };
    for kind in [SolverKind::Cholesky, SolverKind::Mgpcg] {
        let mut projection = Projection::new(
            &grid,
            &domain,
            kind,
            Tolerance {
                relative: 1e-10,
                ..TIGHT
            },
        )
        .unwrap();
        let mut u = MacVelocity::zeros(&grid);
        u.component_mut(1).fill((-g * dt) as f32);
        projection.apply_solid_velocity(&mut u, |_, _| 0.0);
        projection.project(&mut u, dt, None).unwrap();
        let mut worst = 0.0f64;
        for c in 0..grid.cell_count() {
            if cells.as_slice()[c] == CellKind::Fluid {
                let y = grid.cell_center(cells.unravel(c))[1];
                worst = worst.max((projection.pressure()[c] - rho * g * (level - y)).abs());
            }
        }
        // Relative to the bottom pressure, about 6000 Pa.
        assert!(
            worst < 1e-6 * rho * g * level,
            "{kind:?}: pressure off linear by {worst} Pa"
        );
        // Faces inside the liquid (and at its surface) return to rest.
        let v = u.component(1);
        for f in 0..v.len() {
            if projection.assembly().role(1, f) == FaceRole::Interior {
                assert!(
                    v.as_slice()[f].abs() < 1e-5,
                    "{kind:?}: face {f} moves at {}",
                    v.as_slice()[f]
                );
            }
        }
    }
}

#[test]
fn a_moving_solid_pushes_fluid_out_of_an_open_top() {
    // A block rising at 0.5 m/s in a tank open at the top: the prescribed
    // Neumann velocities enter the right-hand side; the result is divergence free
    // and the flux through the open top equals the flux the block's faces push.
    let grid = Grid::new([0.0; 2], [1.0, 1.0], [32, 32]).unwrap();
    let g = grid.clone();
    let cells = Array::from_fn_par(grid.cells(), |i| {
        let [x, y] = g.cell_center(i);
        if (0.4..0.6).contains(&x) && (0.2..0.4).contains(&y) {
            CellKind::Solid
        } else {
            CellKind::Fluid
        }
    });
    let walls = [[Wall::Closed; 2], [Wall::Closed, Wall::Open]];
    let mut projection = Projection::new(
        &grid,
        &Domain::new(&cells, walls, 1.0),
        SolverKind::Mgpcg,
        Tolerance {
            relative: 1e-10,
            ..TIGHT
        },
    )
    .unwrap();
    let mut u = MacVelocity::zeros(&grid);
    let c = cells.clone();
    let speed = 0.5f32;
    projection.apply_solid_velocity(&mut u, |a, f| {
        // Faces touching the block carry its velocity; the tank's walls are still.
        let touches = |i: [usize; 2]| i[0] < 32 && i[1] < 32 && c[i] == CellKind::Solid;
        let mut below = f;
        below[a] = f[a].wrapping_sub(1);
        let block = touches(f) || (f[a] > 0 && touches(below));
        if block && a == 1 { speed } else { 0.0 }
    });
    let report = projection.project(&mut u, 0.1, None).unwrap();
    assert!(report.divergence_after < 1e-6 * report.divergence_before);
    let top: f64 = (0..32)
        .map(|i| f64::from(u.component(1)[[i, 32]]))
        .sum::<f64>()
        * grid.dx();
    // The block's bottom face (0.2 m wide) draws fluid at 0.5 m/s, its top pushes as
    // much: net zero, and nothing leaves through the top.
    assert!(top.abs() < 1e-5, "net outflow {top}");
}

#[test]
fn a_stationary_flame_front_keeps_its_velocity_jump_and_pressure_jump() {
    // Fuel (x < 0.5) at 1 m/s into a front burning it into gas 5 times lighter: with
    // the flame speed S = 1 m/s the burnt gas leaves at 1 + (5 - 1) * 1 = 5 m/s and the
    // pressure drops by rho_f S^2 (rho_f/rho_h - 1) = 4 Pa across the front
    // (Nguyen, Fedkiw and Jensen 2002, equations 3-4). A velocity field that already
    // satisfies the jump is left unchanged, and the pressure jumps by exactly that.
    let n = 32;
    let grid = Grid::new([0.0; 2], [1.0, 0.125], [n, 4]).unwrap();
    let phi = Array::from_fn_par(grid.cells(), |i| (grid.cell_center(i)[0] - 0.5) as f32);
    let cells = Array::new(grid.cells(), CellKind::Fluid);
    let (rho_f, rho_h, s) = (1.0, 0.2, 1.0);
    let velocity_jump = (rho_f / rho_h - 1.0) * s;
    let pressure_jump = rho_f * s * s * (rho_f / rho_h - 1.0);
    let front = Front {
        phi: &phi,
        pressure_jump,
        velocity_jump,
        fuel_density: rho_f,
        burnt_density: rho_h,
    };
    let walls = [[Wall::Closed, Wall::Open], [Wall::Closed; 2]];
    let domain = Domain {
        front: Some(front),
        ..Domain::new(&cells, walls, rho_f)
    };
    let mut projection = Projection::new(&grid, &domain, SolverKind::Cholesky, TIGHT).unwrap();
    let mut u = MacVelocity::zeros(&grid);
    let g = grid.clone();
    u.component_mut(0).par_update(|f, v| {
        let x = g.face_center(0, f)[0];
        *v = if x < 0.5 {
            1.0
        } else {
            (1.0 + velocity_jump) as f32
        };
    });
    let before = u.clone();
    // The inflow wall carries the fuel's velocity.
    projection.apply_solid_velocity(&mut u, |a, _| if a == 0 { 1.0 } else { 0.0 });
    let report = projection.project(&mut u, 0.01, None).unwrap();
    assert!(
        report.divergence_before < 1e-5,
        "the jump-consistent field is divergence free per side"
    );
    for (a, b) in u
        .component(0)
        .as_slice()
        .iter()
        .zip(before.component(0).as_slice())
    {
        assert!((a - b).abs() < 1e-5, "velocity changed from {b} to {a}");
    }
    for c in 0..grid.cell_count() {
        let x = grid.cell_center(cells.unravel(c))[0];
        let expected = if x < 0.5 { pressure_jump } else { 0.0 };
        assert!(
            (projection.pressure()[c] - expected).abs() < 1e-8,
            "p({x}) = {}",
            projection.pressure()[c]
        );
    }
}
