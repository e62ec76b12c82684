//! The particle level set against the benchmarks of Enright, Fedkiw, Ferziger and
//! Mitchell (2002), section 5: Zalesak's slotted disk through one full rotation
//! and LeVeque's single vortex, reversed at T/2 so the exact answer is the start.
//! The measure is the enclosed area (sub-cell, of the linear interpolant); the
//! plain level set runs the same transport and reinitialisation without
//! particles, so the difference is the particles' alone.

#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use meltburn_levelset::particle_level_set::{LevelSetScheme, ParticleLevelSet, ParticleParameters};
use meltburn_levelset::reinit::reinitialize;
use meltburn_levelset::shapes::{Cuboid, Difference, SignedDistance, Sphere};
use meltburn_levelset::{Array, Grid, MacVelocity, measure};
use std::f64::consts::PI;

/// Steps between reinitialisations (with reseeding), as in Enright et al.'s
/// "periodic reinitialisation and reseeding".
const REINITIALIZE_EVERY: usize = 20;

/// The MAC velocity whose stream function is `psi` (sampled at cell corners), so
/// it is exactly divergence free: `u = d psi / dy`, `v = -d psi / dx`.
fn from_stream_function(grid: &Grid<2>, psi: impl Fn(f64, f64) -> f64 + Sync) -> MacVelocity<2> {
    let mut u = MacVelocity::zeros(grid);
    let (h, lo) = (grid.dx(), grid.lower());
    let node = |i: usize, j: usize| psi(lo[0] + i as f64 * h, lo[1] + j as f64 * h);
    u.component_mut(0)
        .par_update(|[i, j], v| *v = ((node(i, j + 1) - node(i, j)) / h) as f32);
    u.component_mut(1)
        .par_update(|[i, j], v| *v = (-(node(i + 1, j) - node(i, j)) / h) as f32);
    u
}

/// What a run measured: the relative change of the enclosed area, and the area
/// of the region where inside and outside were swapped (relative to the
/// enclosed area: the shape's error), for the standard level set method
/// (reinitialised every step) and for the particle level set.
#[derive(Debug)]
struct Outcome {
    plain_area: f64,
    plain_shape: f64,
    particle_area: f64,
    particle_shape: f64,
}

/// The area, relative to `reference`'s, where `phi` and `reference` disagree
/// on the sign (cell-centre samples).
fn misplaced(phi: &Array<f32, 2>, reference: &Array<f32, 2>) -> f64 {
    let wrong = phi
        .as_slice()
        .iter()
        .zip(reference.as_slice())
        .filter(|(a, b)| (**a < 0.0) != (**b < 0.0))
        .count();
    let inside = reference.as_slice().iter().filter(|v| **v < 0.0).count();
    wrong as f64 / inside as f64
}

/// Runs `steps` steps of `dt` with the velocity of each step from `velocity(t)`;
/// the exact answer is the start.
fn run(
    grid: &Grid<2>,
    phi: Array<f32, 2>,
    steps: usize,
    dt: f64,
    scheme: LevelSetScheme,
    velocity: &dyn Fn(f64) -> MacVelocity<2>,
) -> Outcome {
    let band = 5.0 * grid.dx();
    let mut plain = phi.clone();
    reinitialize(&mut plain, grid, band);
    let start = plain.clone();
    let start_area = measure::negative_measure(&plain, grid);
    let mut pls = ParticleLevelSet::new(grid, phi, ParticleParameters::enright::<2>());
    let pls_start = pls.inside_measure();
    for step in 0..steps {
        let u = velocity((step as f64 + 0.5) * dt);
        // The standard level set method: transport, then reinitialise.
        let mut carrier = ParticleLevelSet::new_without_particles(grid, plain.clone());
        carrier.advect(&u, dt, scheme);
        plain = carrier.phi().clone();
        reinitialize(&mut plain, grid, band);
        // The particle level set: transport, correct; periodically reinitialise
        // (with the corrections around it) and reseed.
        pls.advect(&u, dt, scheme);
        pls.correct();
        if step % REINITIALIZE_EVERY == REINITIALIZE_EVERY - 1 {
            pls.reinitialize(None);
            pls.reseed();
        }
    }
    Outcome {
        plain_area: measure::negative_measure(&plain, grid) / start_area - 1.0,
        plain_shape: misplaced(&plain, &start),
        particle_area: pls.inside_measure() / pls_start - 1.0,
        particle_shape: misplaced(pls.phi(), &start),
    }
}

fn report(name: &str, o: &Outcome) {
    eprintln!(
        "{name}: area change: level set {:+.2}%, particle level set {:+.2}%; misplaced area: level set {:.2}%, particle level set {:.2}%",
        100.0 * o.plain_area,
        100.0 * o.particle_area,
        100.0 * o.plain_shape,
        100.0 * o.particle_shape
    );
}

fn zalesak(scheme: LevelSetScheme) -> Outcome {
    // Enright et al. 2002, section 5.1: a 100 x 100 grid; a disk of radius 15
    // centred at (50, 75) with a slot 5 wide and 25 deep, rotating about (50, 50)
    // once in 628 time units.
    let grid = Grid::new([0.0; 2], [100.0; 2], [100, 100]).unwrap();
    let disk = Difference::new(
        Box::new(Sphere::new([50.0, 75.0], 15.0).unwrap()),
        Box::new(Cuboid::new([47.5, 55.0], [52.5, 85.0]).unwrap()),
    );
    let phi = Array::from_fn_par(grid.cells(), |i| {
        disk.signed_distance(grid.cell_center(i)) as f32
    });
    let omega = PI / 314.0;
    let u = from_stream_function(&grid, |x, y| {
        -0.5 * omega * ((x - 50.0).powi(2) + (y - 50.0).powi(2))
    });
    run(&grid, phi, 628, 1.0, scheme, &|_| u.clone())
}

fn vortex(n: usize, period: f64, scheme: LevelSetScheme) -> Outcome {
    // Enright et al. 2002, section 5.2 (after LeVeque 1996): a circle of radius
    // 0.15 at (0.5, 0.75) in the unit square, stretched by
    // psi = sin^2(pi x) sin^2(pi y) / pi, reversed by cos(pi t / T).
    let grid = Grid::new([0.0; 2], [1.0; 2], [n, n]).unwrap();
    let circle = Sphere::new([0.5, 0.75], 0.15).unwrap();
    let phi = Array::from_fn_par(grid.cells(), |i| {
        circle.signed_distance(grid.cell_center(i)) as f32
    });
    let dt = 0.5 * grid.dx();
    let steps = (period / dt).round() as usize;
    let dt = period / steps as f64;
    run(&grid, phi, steps, dt, scheme, &|t| {
        let reverse = (PI * t / period).cos();
        from_stream_function(&grid, move |x, y| {
            reverse * (PI * x).sin().powi(2) * (PI * y).sin().powi(2) / PI
        })
    })
}

#[test]
fn zalesak_disk_keeps_its_area_with_particles() {
    // At Enright et al.'s resolution (100 x 100).
    let o = zalesak(LevelSetScheme::Weno5);
    report("Zalesak's disk, one revolution, WENO5, 100^2", &o);
    assert!(o.particle_area.abs() < 0.01, "{o:?}");
    assert!(o.plain_area.abs() > 3.0 * o.particle_area.abs(), "{o:?}");
    assert!(o.particle_shape < o.plain_shape, "{o:?}");
}

#[test]
fn single_vortex_at_test_resolution_keeps_its_area_with_particles() {
    // 64 x 64, T = 2: stretched and returned within the test suite's time.
    let o = vortex(64, 2.0, LevelSetScheme::Weno5);
    report("single vortex, T = 2, WENO5, 64^2", &o);
    assert!(o.particle_area.abs() < 0.025, "{o:?}");
    assert!(o.plain_area.abs() > 3.0 * o.particle_area.abs(), "{o:?}");
}

#[test]
#[ignore = "published resolution: run by make validate"]
fn single_vortex_at_the_published_resolution_keeps_its_area_with_particles() {
    // Enright et al.'s: 128 x 128, T = 8.
    let o = vortex(128, 8.0, LevelSetScheme::Weno5);
    report("single vortex, T = 8, WENO5, 128^2", &o);
    assert!(o.particle_area.abs() < 0.01, "{o:?}");
    assert!(o.plain_area.abs() > 3.0 * o.particle_area.abs(), "{o:?}");
}
