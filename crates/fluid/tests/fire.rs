//! The fire solver against the flame front's jump conditions (Nguyen, Fedkiw and
//! Jensen 2002, section 3) and mass conservation of divergence sources.

#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use meltburn_fluid::{DivergenceBand, Fire, FireParameters, FuelSource};
use meltburn_levelset::shapes::{Cuboid, SignedDistance, Sphere};
use meltburn_levelset::{Array, Grid};
use meltburn_pressure::{Tolerance, Wall};
use std::sync::Arc;

/// Nguyen et al.'s values without gravity or confinement, open on every side.
fn weightless(walls: [[Wall; 2]; 2]) -> FireParameters<2> {
    let mut p = FireParameters::typical([0.0, 0.0]);
    p.gas.vorticity = 0.0;
    p.gas.walls = walls;
    p.gas.tolerance = Tolerance {
        relative: 1e-8,
        ..Tolerance::default()
    };
    p
}

fn everywhere() -> Cuboid<2> {
    Cuboid::new([-10.0, -10.0], [10.0, 10.0]).unwrap()
}

/// Area of the burnt products: the domain's minus the fuel's.
fn burnt_area(fire: &Fire<2>) -> f64 {
    let (lower, upper) = (fire.grid().lower(), fire.grid().upper());
    (upper[0] - lower[0]) * (upper[1] - lower[1]) - fire.fuel_volume()
}

/// Burns a disc of products of radius 0.1 m in still fuel; returns the radius
/// after the flow has settled (at 0.02 s), 0.1 s later, and the exact time between.
fn grow_disc(p: FireParameters<2>) -> (f64, f64, f64) {
    let grid = Grid::new([0.0; 2], [1.0, 1.0], [128, 128]).unwrap();
    let spark = Sphere::new([0.5, 0.5], 0.1).unwrap();
    let (mut fire, _) = Fire::new(&grid, p, &[&everywhere()], &[&spark], &[], &[], &[]).unwrap();
    let radius = |fire: &Fire<2>| (burnt_area(fire) / std::f64::consts::PI).sqrt();
    let mut t = 0.0;
    let dt = 0.5 * fire.max_stable_dt(1.0);
    while t < 0.02 {
        fire.step(dt).unwrap();
        t += dt;
    }
    let (r0, t0) = (radius(&fire), t);
    while t < 0.12 {
        fire.step(dt).unwrap();
        t += dt;
    }
    (r0, radius(&fire), t - t0)
}

#[test]
fn a_burnt_disc_in_still_fuel_grows_at_the_density_ratio_times_the_flame_speed() {
    // Nguyen et al. 2002, section 3: the burnt gas at the centre stays at rest,
    // so the front moves through it at (rho_f / rho_h) S = 2.5 m/s.
    let p = weightless([[Wall::Open; 2]; 2]);
    let expected = p.fuel_density / p.burnt_density * p.flame_speed;
    let (r0, r1, duration) = grow_disc(p);
    let speed = (r1 - r0) / duration;
    eprintln!(
        "burnt disc: radius {r0:.4} -> {r1:.4} m in {duration:.3} s, {speed:.4} m/s (expected {expected})"
    );
    assert!(
        (speed / expected - 1.0).abs() < 0.05,
        "front speed {speed} m/s, expected {expected}"
    );
}

#[test]
fn a_markstein_length_slows_a_convex_front_by_its_curvature() {
    // The front bulges into the fuel with curvature 1/R, so it burns at
    // S (1 - L / R) while the expansion keeps (rho_f / rho_h - 1) S:
    // dR/dt = (rho_f / rho_h - 1) S + S (1 - L / R).
    let mut p = weightless([[Wall::Open; 2]; 2]);
    p.markstein_length = 0.05;
    let (s, jump) = (p.flame_speed, p.velocity_jump());
    let (r0, r1, duration) = grow_disc(p);
    let rate = |r: f64| jump + s * (1.0 - 0.05 / r);
    let (mut r, steps) = (r0, 1000);
    let h = duration / f64::from(steps);
    for _ in 0..steps {
        let k1 = rate(r);
        let k2 = rate(r + 0.5 * h * k1);
        let k3 = rate(r + 0.5 * h * k2);
        let k4 = rate(r + h * k3);
        r += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    let unslowed = r0 + (jump + s) * duration;
    eprintln!(
        "markstein disc: radius {r0:.4} -> {r1:.4} m, predicted {r:.4}, without curvature {unslowed:.4}"
    );
    // The slowing is about 4% of the growth; the prediction holds to 1%.
    assert!(
        ((r1 - r0) / (r - r0) - 1.0).abs() < 0.01,
        "grew {} m, predicted {}",
        r1 - r0,
        r - r0
    );
    assert!((unslowed - r1) > 0.03 * (r1 - r0));
}

/// Height of the front in the middle column of a channel.
fn front_height(fire: &Fire<2>) -> f64 {
    let grid = fire.grid();
    let column = grid.cells()[0] / 2;
    let phi: Vec<f64> = (0..grid.cells()[1])
        .map(|j| f64::from(fire.phi()[[column, j]]))
        .collect();
    let crossing = (0..phi.len() - 1)
        .rev()
        .find(|&j| phi[j] < 0.0 && phi[j + 1] >= 0.0)
        .unwrap();
    let (a, b) = (phi[crossing], phi[crossing + 1]);
    grid.lower()[1] + (crossing as f64 + 0.5 + a / (a - b)) * grid.dx()
}

#[test]
fn a_flame_fed_at_the_flame_speed_holds_still() {
    // Fuel enters a channel from its floor at S; the front burns down into it at S
    // relative to the fuel, so it stays where it is while the products leave at
    // (rho_f / rho_h) S through the open top.
    let grid = Grid::new([0.0; 2], [0.25, 1.0], [16, 64]).unwrap();
    let p = weightless([[Wall::Closed; 2], [Wall::Closed, Wall::Open]]);
    let inflow = FuelSource {
        shape: Arc::new(Cuboid::new([-1.0, -1.0], [1.0, 0.05]).unwrap()),
        rate: p.flame_speed,
        direction: None,
    };
    let fuel = Cuboid::new([-1.0, -1.0], [1.0, 0.4]).unwrap();
    let (mut fire, _) = Fire::new(&grid, p, &[&fuel], &[], &[], &[inflow], &[]).unwrap();
    let dt = 0.5 * fire.max_stable_dt(1.0);
    // The fuel starts at rest: a few steps set it flowing.
    for _ in 0..10 {
        fire.step(dt).unwrap();
    }
    let start = front_height(&fire);
    let mut t = 0.0;
    let mut drift: f64 = 0.0;
    while t < 1.0 {
        fire.step(dt).unwrap();
        t += dt;
        drift = drift.max((front_height(&fire) - start).abs());
    }
    let top = fire.velocity().component(1)[[8, 64]];
    eprintln!(
        "stationary flame: front at {start:.4} m moved at most {drift:.2e} m in 1 s; products leave at {top:.4} m/s"
    );
    // Without the jump the front would have burnt 0.5 m down; it stays within a
    // hundredth of a cell.
    assert!(drift < 0.01 * grid.dx(), "front moved {drift} m");
    let expected = fire.parameters().fuel_density / fire.parameters().burnt_density * 0.5;
    assert!((f64::from(top) / expected - 1.0).abs() < 0.01);
}

#[test]
fn a_divergence_band_makes_as_much_gas_as_its_rate_integrates_to() {
    // A disc band making 4 volumes of fuel per volume and second, no burning: the
    // fuel grows by the band's area times the rate times the time.
    let grid = Grid::new([0.0; 2], [1.0, 1.0], [128, 128]).unwrap();
    let mut p = weightless([[Wall::Open; 2]; 2]);
    p.flame_speed = 0.0;
    let ball = Sphere::new([0.5, 0.5], 0.1).unwrap();
    let (mut fire, _) = Fire::new(&grid, p, &[], &[], &[], &[], &[]).unwrap();
    let band = Array::from_fn_par(grid.cells(), |i| {
        ball.signed_distance(grid.cell_center(i)) as f32
    });
    let rate = Array::new(grid.cells(), 4.0);
    let band_area = band.as_slice().iter().filter(|b| **b < 0.0).count() as f64 * grid.dx().powi(2);
    fire.set_divergence_band(Some(DivergenceBand { band, rate }))
        .unwrap();
    fire.step(1e-4).unwrap();
    let start = fire.fuel_volume();
    let dt = 0.5 * fire.max_stable_dt(1.0);
    let mut t = 0.0;
    while t < 0.1 {
        fire.step(dt).unwrap();
        t += dt;
    }
    let made = fire.fuel_volume() - start;
    let expected = 4.0 * band_area * t;
    eprintln!("divergence band: {made:.5} m^2 of fuel made, {expected:.5} integrated");
    assert!(
        (made / expected - 1.0).abs() < 0.02,
        "made {made}, expected {expected}"
    );
}
