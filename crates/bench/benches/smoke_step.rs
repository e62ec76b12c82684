//! Seconds per smoke step of a plume past a sphere, after the plume has formed.

use criterion::{Criterion, criterion_group, criterion_main};
use meltburn_fluid::{GasParameters, Smoke, SmokeSource};
use meltburn_levelset::Grid;
use meltburn_levelset::shapes::{Cylinder, Sphere};
use meltburn_pressure::Wall;
use std::sync::Arc;

fn plume(n: usize) -> Smoke<3> {
    let grid = Grid::new([0.0; 3], [1.0, 2.0, 1.0], [n, 2 * n, n]).expect("grid");
    let mut parameters = GasParameters::air([0.0, -9.81, 0.0]);
    parameters.vorticity = 0.25;
    parameters.walls = [
        [Wall::Closed; 2],
        [Wall::Closed, Wall::Open],
        [Wall::Closed; 2],
    ];
    let ball = Sphere::new([0.44, 0.75, 0.5], 0.15).expect("sphere");
    let source = SmokeSource {
        shape: Arc::new(Cylinder::new([0.5, 0.06, 0.5], 0.12, 0.08, 1).expect("cylinder")),
        density: 1.0,
        temperature: 700.0,
        velocity: Some([0.0, 0.6, 0.0]),
    };
    let (mut smoke, _) = Smoke::new(&grid, parameters, &[&ball], &[source]).expect("smoke");
    for _ in 0..20 {
        let dt = smoke.max_stable_dt(1.0).min(0.04);
        smoke.step(dt).expect("step");
    }
    smoke
}

fn smoke_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("smoke_step");
    group.sample_size(10);
    for n in [32, 48] {
        let mut smoke = plume(n);
        group.bench_function(format!("{n}x{}x{n}", 2 * n), |b| {
            b.iter(|| smoke.step(0.01).expect("step"));
        });
    }
    group.finish();
}

criterion_group!(benches, smoke_step);
criterion_main!(benches);
