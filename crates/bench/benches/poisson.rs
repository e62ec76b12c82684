//! One pressure projection on a smoke domain with obstacles (MGPCG and MIC(0)-PCG
//! to a relative residual of 1e-6), and the machine's memory bandwidth measured
//! the way STREAM's triad does, to set the solver's time per iteration against.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use meltburn_bench::pressure::{Case, Problem};
use meltburn_levelset::MacVelocity;
use meltburn_pressure::{Domain, Projection, SolverKind, Tolerance};
use rayon::prelude::*;

fn smoke_domain(n: usize, kind: SolverKind) -> (Projection<3>, MacVelocity<3>) {
    let problem = Problem::new(n, Case::Smoke).expect("problem");
    let domain = Domain::new(&problem.cells, problem.walls, problem.density);
    let projection =
        Projection::new(&problem.grid, &domain, kind, Tolerance::default()).expect("projection");
    let mut u = problem.velocity;
    projection.apply_solid_velocity(&mut u, |_, _| 0.0);
    (projection, u)
}

fn projection(c: &mut Criterion) {
    let mut group = c.benchmark_group("projection");
    group.sample_size(10);
    for (n, kind) in [
        (64, SolverKind::Mgpcg),
        (64, SolverKind::Pcg),
        (128, SolverKind::Mgpcg),
    ] {
        let (mut projection, u) = smoke_domain(n, kind);
        let zero = vec![0.0; n * n * n];
        group.bench_function(format!("{kind:?}/{n}^3"), |b| {
            b.iter(|| {
                let mut v = u.clone();
                projection.set_pressure(&zero).expect("pressure");
                projection.project(&mut v, 1.0, None).expect("solve")
            });
        });
    }
    group.finish();
}

fn bandwidth(c: &mut Criterion) {
    // a = b + s c over 2^25 f32 (128 MiB per array): 12 bytes moved per entry.
    let n = 1 << 25;
    let b = vec![1.0f32; n];
    let d = vec![2.0f32; n];
    let mut a = vec![0.0f32; n];
    let mut group = c.benchmark_group("memory");
    group.sample_size(10);
    group.throughput(Throughput::Bytes(12 * n as u64));
    group.bench_function("triad f32", |bench| {
        bench.iter(|| {
            a.par_chunks_mut(1 << 16)
                .zip(b.par_chunks(1 << 16))
                .zip(d.par_chunks(1 << 16))
                .for_each(|((a, b), d)| {
                    for ((a, b), d) in a.iter_mut().zip(b).zip(d) {
                        *a = b + 3.0 * d;
                    }
                });
        });
    });
    group.finish();
}

criterion_group!(benches, projection, bandwidth);
criterion_main!(benches);
