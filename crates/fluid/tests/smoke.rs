//! The smoke solver against what physics says it must do.

#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use meltburn_fluid::{GasParameters, Smoke, SmokeSource};
use meltburn_levelset::shapes::{Cuboid, Sphere};
use meltburn_levelset::{Array, Grid};
use meltburn_pressure::{Tolerance, Wall};
use std::sync::Arc;

fn plume_parameters() -> GasParameters<3> {
    let mut p = GasParameters::air([0.0, -9.81, 0.0]);
    p.vorticity = 0.2;
    p.walls = [
        [Wall::Closed; 2],
        [Wall::Closed, Wall::Open],
        [Wall::Closed; 2],
    ];
    p.tolerance = Tolerance {
        relative: 1e-8,
        ..Tolerance::default()
    };
    p
}

fn plume() -> (Smoke<3>, Vec<usize>) {
    let grid = Grid::new([0.0; 3], [1.0, 2.0, 1.0], [12, 24, 12]).unwrap();
    let ball = Sphere::new([0.5, 0.9, 0.5], 0.2).unwrap();
    let source = SmokeSource {
        shape: Arc::new(Cuboid::new([0.35, 0.05, 0.35], [0.65, 0.2, 0.65]).unwrap()),
        density: 1.0,
        temperature: 600.0,
        velocity: None,
    };
    Smoke::new(&grid, plume_parameters(), &[&ball], &[source]).unwrap()
}

#[test]
fn projected_velocity_is_divergence_free_to_the_solver_tolerance() {
    let (mut smoke, covered) = plume();
    assert!(covered[0] > 0);
    for _ in 0..10 {
        let dt = smoke.max_stable_dt(1.0).min(0.05);
        let report = smoke.step(dt).unwrap();
        // |r|_inf <= 1e-8 |b|_inf with b = dx^2/dt div u*, plus f32 rounding of
        // the stored velocity (about 1e-7 |u| / dx).
        let dx = smoke.grid().dx();
        let bound = 1e-8 * report.projection.divergence_before + 1e-6 * report.max_speed / dx;
        assert!(
            report.projection.divergence_after <= bound,
            "divergence {} after projection (before {}, bound {bound})",
            report.projection.divergence_after,
            report.projection.divergence_before
        );
    }
}

#[test]
fn obstacle_faces_carry_no_flow() {
    let (mut smoke, _) = plume();
    for _ in 0..15 {
        let dt = smoke.max_stable_dt(1.0).min(0.05);
        smoke.step(dt).unwrap();
    }
    assert!(
        smoke.velocity().max_speed() > 0.05,
        "the plume should be moving"
    );
    let solid = smoke.solid();
    let shape = solid.shape();
    let mut checked = 0;
    for a in 0..3 {
        let u = smoke.velocity().component(a);
        for f in 0..u.len() {
            let face = u.unravel(f);
            let upper = face[a] < shape[a] && solid[face];
            let lower = face[a] > 0 && {
                let mut l = face;
                l[a] -= 1;
                solid[l]
            };
            if upper || lower {
                assert_eq!(
                    u.as_slice()[f],
                    0.0,
                    "flow through obstacle face {face:?} of axis {a}"
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 100);
}

#[test]
fn closed_box_of_uniform_warm_smoke_stays_at_rest() {
    // Uniform smoke and temperature: buoyancy is a uniform field, i.e. a pure
    // gradient, and the closed box's pressure balances it exactly (hydrostatics).
    let grid = Grid::new([0.0; 3], [1.0; 3], [10, 10, 10]).unwrap();
    let mut p = GasParameters::air([0.0, -9.81, 0.0]);
    p.buoyancy.smoke_weight = 0.3;
    p.vorticity = 0.5;
    p.tolerance = Tolerance {
        relative: 1e-10,
        ..Tolerance::default()
    };
    let (mut smoke, _) = Smoke::new(&grid, p, &[], &[]).unwrap();
    let mut state = smoke.state();
    state.density = Array::new(grid.cells(), 0.7);
    state.temperature = Array::new(grid.cells(), 350.0);
    smoke.set_state(state).unwrap();
    for _ in 0..20 {
        smoke.step(0.02).unwrap();
    }
    // One step's buoyancy is 9.81 * 57/293 * 0.02 = 0.04 m/s; what is left is rounding.
    assert!(
        smoke.velocity().max_speed() < 1e-5,
        "speed {}",
        smoke.velocity().max_speed()
    );
    let d = smoke.density().as_slice();
    assert!(d.iter().all(|v| (v - 0.7).abs() < 1e-5));
}

#[test]
fn hot_smoke_rises() {
    let (mut smoke, _) = plume();
    let centroid = |s: &Smoke<3>| -> f64 {
        let d = s.density();
        let (mut m, mut my) = (0.0, 0.0);
        for (c, v) in d.as_slice().iter().enumerate() {
            let y = s.grid().cell_center(d.unravel(c))[1];
            m += f64::from(*v);
            my += f64::from(*v) * y;
        }
        my / m
    };
    smoke.step(0.02).unwrap();
    let start = centroid(&smoke);
    let mut t = 0.0;
    while t < 0.6 {
        let dt = smoke.max_stable_dt(1.0).min(0.05);
        smoke.step(dt).unwrap();
        t += dt;
    }
    assert!(
        centroid(&smoke) > start + 0.1,
        "centroid {} from {start}",
        centroid(&smoke)
    );
}

#[test]
fn bad_parameters_are_refused_with_their_names() {
    let grid = Grid::new([0.0; 2], [1.0; 2], [8, 8]).unwrap();
    let mut p = GasParameters::air([0.0, -9.81]);
    p.density = -1.0;
    let err = Smoke::new(&grid, p, &[], &[]).unwrap_err().to_string();
    assert!(err.contains("density = -1"), "{err}");
    let mut p = GasParameters::air([0.0, -9.81]);
    p.vorticity = f64::NAN;
    let err = Smoke::new(&grid, p, &[], &[]).unwrap_err().to_string();
    assert!(err.contains("vorticity"), "{err}");
    let source = SmokeSource {
        shape: Arc::new(Sphere::new([0.5, 0.5], 0.1).unwrap()),
        density: 1.0,
        temperature: -5.0,
        velocity: None,
    };
    let err = Smoke::new(&grid, GasParameters::air([0.0, -9.81]), &[], &[source])
        .unwrap_err()
        .to_string();
    assert!(err.contains("temperature = -5"), "{err}");
}

/// A hot plume in a box open only at the top must draw in the air that
/// replaces it through that same opening. The speeds stay of the order buoyancy
/// can give over the height `H` of the box, `sqrt(2 g beta (T - T_air) H)`: a
/// parcel's rise from rest with the plume's acceleration (products at 2000 K,
/// about 5.8 g); the turbulent plume's peaks reach about one and a half times
/// that. This bounds the speeds only: with the velocity advected at the nodes
/// the plume stays under the bound even with the open wall clamped, so the
/// inflow of still air itself is tested beside the advection schemes.
#[test]
fn a_box_open_at_the_top_breathes_without_running_away() {
    let grid = Grid::new([0.0; 2], [0.6, 1.2], [24, 48]).unwrap();
    let mut p = GasParameters::air([0.0, -9.81]);
    p.vorticity = 0.3;
    p.walls = [[Wall::Closed; 2], [Wall::Closed, Wall::Open]];
    let source = SmokeSource {
        shape: Arc::new(Cuboid::new([0.24, 0.0], [0.36, 0.08]).unwrap()),
        density: 1.0,
        temperature: 2000.0,
        velocity: None,
    };
    let b = p.buoyancy;
    let scale = (2.0 * 9.81 * b.thermal_expansion * (2000.0 - b.ambient_temperature) * 1.2).sqrt();
    let (mut smoke, _) = Smoke::new(&grid, p, &[], &[source]).unwrap();
    let (mut time, mut fastest) = (0.0, 0.0f64);
    while time < 3.0 {
        let dt = smoke.max_stable_dt(1.0);
        let report = smoke.step(dt).unwrap();
        fastest = fastest.max(report.max_speed);
        time += dt;
    }
    eprintln!("fastest {fastest:.2} m/s against the buoyant speed {scale:.2} m/s");
    assert!(
        fastest < 2.0 * scale,
        "{fastest} m/s, buoyant speed {scale}"
    );
}
