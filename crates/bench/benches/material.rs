//! Red-green BCC meshes of a ball at about 100K and 1M tetrahedra holding
//! material: building (lattice, refinement, closure, matched octree), and one
//! erosion step with remeshing on the 1M mesh. The same cases as
//! `benches/material.py`, without Python.

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use meltburn_levelset::material::{MaterialBody, Resolution};
use meltburn_levelset::shapes::Sphere;
use std::time::Duration;

const RESOLUTION: Resolution = Resolution {
    spacing: 0.1,
    levels: 3,
    band: 1.0,
};

fn ball(radius: f64) -> MaterialBody<3> {
    let shape = Sphere::new([0.0; 3], radius).expect("ball");
    MaterialBody::from_shape(&shape, RESOLUTION).expect("mesh")
}

fn material(c: &mut Criterion) {
    let mut group = c.benchmark_group("material");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(20));
    for (name, radius) in [("100k", 0.182), ("1m", 0.53)] {
        group.bench_function(format!("build_{name}"), |b| b.iter(|| ball(radius)));
    }
    let body = ball(0.53);
    group.bench_function("erode_1m", |b| {
        b.iter_batched(
            || body.clone(),
            |mut body| {
                body.erode(&|_| 0.01, 0.1);
                body
            },
            BatchSize::LargeInput,
        )
    });
    group.finish();
}

criterion_group!(benches, material);
criterion_main!(benches);
