//! Scenes from their JSON descriptions: what is accepted, and what is refused.

#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use meltburn_sim::{SceneError, SceneSpec, TriangleMesh, World};

fn spec(obstacles: &str) -> SceneSpec {
    SceneSpec::from_json(&format!(
        r#"{{
        "lower": [0, 0, 0], "upper": [1, 2, 1], "resolution": [8, 16, 8],
        "gravity": [0, -9.81, 0],
        "walls": [["closed", "closed"], ["closed", "open"], ["closed", "closed"]],
        "gas": {{"ambient_temperature": 293.15, "thermal_expansion": null, "smoke_weight": 0.0,
                 "vorticity": 0.1, "density": 1.2, "advection": "maccormack", "solver": "mgpcg",
                 "tolerance": 1e-6, "max_iterations": 1000}},
        "cfl": 1.0, "max_time_step": 0.04,
        "obstacles": [{obstacles}],
        "smoke_sources": [{{"shape": {{"type": "box", "lower": [0.4, 0.0, 0.4], "upper": [0.6, 0.2, 0.6]}},
                            "density": 1.0, "temperature": 500.0}}]
        }}"#
    ))
    .unwrap()
}

fn message(result: Result<World<3>, SceneError>) -> String {
    result.unwrap_err().to_string()
}

#[test]
fn a_plume_scene_runs_and_lands_on_frame_times() {
    let mut world = World::<3>::new(
        spec(r#"{"type": "sphere", "center": [0.5, 1.0, 0.5], "radius": 0.2}"#),
        &[],
    )
    .unwrap();
    let frame = 1.0 / 24.0;
    while world.time() < frame {
        world.step_toward(frame).unwrap();
    }
    assert_eq!(world.time(), frame);
    assert!(world.steps() >= 1);
}

#[test]
fn obstacles_outside_the_domain_or_thinner_than_a_cell_are_refused() {
    let outside = message(World::new(
        spec(r#"{"type": "sphere", "center": [5, 1, 0.5], "radius": 0.2}"#),
        &[],
    ));
    assert!(
        outside.contains("obstacles[0] (sphere)") && outside.contains("wholly outside"),
        "{outside}"
    );
    let thin = message(World::new(
        spec(r#"{"type": "box", "lower": [0.1, 1.0, 0.1], "upper": [0.9, 1.01, 0.9]}"#),
        &[],
    ));
    assert!(thin.contains("covers no cell centre"), "{thin}");
    let negative = message(World::new(
        spec(r#"{"type": "sphere", "center": [0.5, 1, 0.5], "radius": -1}"#),
        &[],
    ));
    assert!(negative.contains("radius = -1"), "{negative}");
}

#[test]
fn open_meshes_are_refused_as_obstacles() {
    // A tetrahedron with one face missing.
    let mesh = TriangleMesh {
        vertices: vec![
            [0.2, 0.2, 0.2],
            [0.8, 0.2, 0.2],
            [0.2, 0.8, 0.2],
            [0.2, 0.2, 0.8],
        ],
        triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2]],
    };
    let err = message(World::new(
        spec(r#"{"type": "mesh", "mesh": 0, "name": "tet.obj"}"#),
        &[mesh],
    ));
    assert!(
        err.contains("not closed") && err.contains("tet.obj"),
        "{err}"
    );
}

#[test]
fn bad_domains_are_refused() {
    let mut s = spec("");
    s.resolution = vec![8, 0, 8];
    assert!(message(World::new(s, &[])).contains("resolution"));
    let mut s = spec("");
    s.upper = vec![1.0, -1.0, 1.0];
    assert!(message(World::new(s, &[])).contains("upper must exceed lower"));
    let mut s = spec("");
    s.gas.vorticity = f64::NAN;
    assert!(message(World::new(s, &[])).contains("gas.vorticity"));
    let mut s = spec("");
    s.gas.solver = "magic".into();
    assert!(message(World::new(s, &[])).contains("gas.solver"));
}
