//! Cloth against the behaviour it must show: it hangs, drapes and folds
//! without passing through itself or what it lands on.

#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use meltburn_solid::{Cloth, Collider, Deformable};
use nalgebra::Vector3;

/// A square sheet of `n x n` cells of side `size` in the plane `y = height`,
/// each cell split into two triangles (alternating diagonals), normals up.
fn square(n: usize, size: f64, height: f64) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let id = |i: usize, j: usize| (i * (n + 1) + j) as u32;
    let h = size / n as f64;
    let mut vertices = Vec::new();
    for i in 0..=n {
        for j in 0..=n {
            vertices.push([i as f64 * h - 0.5 * size, height, j as f64 * h - 0.5 * size]);
        }
    }
    let mut triangles = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if (i + j) % 2 == 0 {
                triangles.push([a, c, b]);
                triangles.push([a, d, c]);
            } else {
                triangles.push([a, d, b]);
                triangles.push([b, d, c]);
            }
        }
    }
    (vertices, triangles)
}

fn cotton() -> Cloth {
    Cloth {
        youngs_modulus: 5e5,
        poisson_ratio: 0.3,
        thickness: 1e-3,
        density: 300.0,
        bending_stiffness: Some(1e-5),
        mass_damping: 3.0,
        stiffness_damping: 0.0,
        compression: 0.1,
    }
}

fn v(p: [f64; 3]) -> Vector3<f64> {
    Vector3::from(p)
}

/// Whether segment `pq` crosses triangle `abc` (Möller-Trumbore, open ranges).
fn segment_crosses(p: Vector3<f64>, q: Vector3<f64>, t: [Vector3<f64>; 3]) -> bool {
    let d = q - p;
    let (e1, e2) = (t[1] - t[0], t[2] - t[0]);
    let h = d.cross(&e2);
    let det = e1.dot(&h);
    if det.abs() < 1e-15 {
        return false;
    }
    let s = p - t[0];
    let u = s.dot(&h) / det;
    let w = d.dot(&s.cross(&e1)) / det;
    let along = e2.dot(&s.cross(&e1)) / det;
    u > 0.0 && w > 0.0 && u + w < 1.0 && along > 0.0 && along < 1.0
}

/// Pairs of an edge and a triangle sharing no vertex that cross.
fn self_intersections(x: &[[f64; 3]], triangles: &[[u32; 3]]) -> usize {
    let mut edges: Vec<[u32; 2]> = triangles
        .iter()
        .flat_map(|t| (0..3).map(move |k| [t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3])]))
        .collect();
    edges.sort_unstable();
    edges.dedup();
    let mut count = 0;
    for e in &edges {
        for t in triangles {
            if t.contains(&e[0]) || t.contains(&e[1]) {
                continue;
            }
            let tri = t.map(|k| v(x[k as usize]));
            if segment_crosses(v(x[e[0] as usize]), v(x[e[1] as usize]), tri) {
                count += 1;
            }
        }
    }
    count
}

/// The largest stretch of an edge over its rest length, `|e| / |e_0| - 1`.
fn largest_stretch(x: &[[f64; 3]], rest: &[[f64; 3]], triangles: &[[u32; 3]]) -> f64 {
    let length = |p: &[[f64; 3]], a: u32, b: u32| (v(p[a as usize]) - v(p[b as usize])).norm();
    triangles
        .iter()
        .flat_map(|t| (0..3).map(move |k| (t[k], t[(k + 1) % 3])))
        .map(|(a, b)| length(x, a, b) / length(rest, a, b) - 1.0)
        .fold(0.0, f64::max)
}

fn max_speed(body: &Deformable) -> f64 {
    body.velocities
        .iter()
        .map(|u| v(*u).norm())
        .fold(0.0, f64::max)
}

/// A square pinned at two corners of one side falls, swings and folds onto
/// itself (Bridson et al. 2002's pinned-cloth test): it settles, and no edge
/// ever passes through a triangle.
#[test]
fn a_pinned_cloth_square_settles_without_self_intersection() {
    let n = 16;
    let (rest, triangles) = square(n, 1.0, 1.0);
    let mut body = Deformable::sheet(rest, triangles.clone(), cotton()).unwrap();
    body.pin(&[0, n]).unwrap();
    let mut collisions = 0;
    for step in 0..400 {
        let report = body.step(1.0 / 100.0, [0.0, -9.81, 0.0]).unwrap();
        collisions += report.self_collisions;
        if step % 25 == 24 {
            assert_eq!(
                self_intersections(&body.positions, &triangles),
                0,
                "the cloth passed through itself by step {step}"
            );
        }
    }
    let lowest = body
        .positions
        .iter()
        .map(|p| p[1])
        .fold(f64::INFINITY, f64::min);
    println!(
        "self-collisions resolved {collisions}, lowest point {lowest:.3} m, speed {:.3e} m/s",
        max_speed(&body)
    );
    // It hangs about its own length below the pins, and has come to rest.
    assert!(lowest < 0.1 && lowest > -0.2, "lowest point {lowest}");
    assert!(
        max_speed(&body) < 0.05,
        "still moving at {}",
        max_speed(&body)
    );
}

/// Cloth dropped on a ball drapes over it and never passes into it, nor
/// through itself (Bridson et al. 2002, figure 1's sphere).
#[test]
fn cloth_dropped_on_a_sphere_does_not_pass_through_it() {
    let n = 20;
    let (rest, triangles) = square(n, 1.2, 0.6);
    let mut body = Deformable::sheet(rest, triangles.clone(), cotton()).unwrap();
    let radius = 0.3;
    let centre = [0.0, 0.25, 0.0];
    body.set_colliders(vec![
        Collider::ball(centre, radius)
            .unwrap()
            .with_friction(0.3)
            .unwrap(),
        Collider::plane([0.0, 1.0, 0.0], -0.2)
            .unwrap()
            .with_friction(0.5)
            .unwrap(),
    ]);
    let mut deepest = f64::INFINITY;
    for _ in 0..150 {
        body.step(1.0 / 100.0, [0.0, -9.81, 0.0]).unwrap();
        for p in &body.positions {
            deepest = deepest.min((v(*p) - v(centre)).norm() - radius);
        }
    }
    let top = body
        .positions
        .iter()
        .map(|p| p[1])
        .fold(f64::NEG_INFINITY, f64::max);
    println!("closest approach to the ball {deepest:.2e} m, top {top:.3} m");
    assert!(deepest > -1e-4, "the cloth went {deepest} m into the ball");
    assert!(
        (top - (centre[1] + radius)).abs() < 0.02,
        "the cloth is not on the ball (top {top})"
    );
    assert_eq!(self_intersections(&body.positions, &triangles), 0);
}

/// Stiff cloth thrown onto a ball folds onto itself as it drapes: each
/// collision is inelastic, and the cloth around a vertex that is stopped
/// follows it through the membrane (the impulses go through the step's
/// Hessian) instead of that vertex alone tearing away from its neighbours.
/// No edge stretches by 15% (impulses at the vertices alone stretch some by
/// 46% here), and nothing passes through.
#[test]
fn cloth_folding_onto_itself_does_not_tear_at_the_collisions() {
    let n = 32;
    let (rest, triangles) = square(n, 0.8, 0.45);
    // A stiff membrane (E t = 2.5 kN/m): it hardly stretches elastically.
    let canvas = Cloth {
        youngs_modulus: 5e6,
        thickness: 5e-4,
        mass_damping: 0.2,
        ..cotton()
    };
    let mut body = Deformable::sheet(rest.clone(), triangles.clone(), canvas).unwrap();
    body.set_colliders(vec![Collider::ball([0.0, 0.2, 0.0], 0.2).unwrap()]);
    for u in &mut body.velocities {
        *u = [0.0, -2.0, 0.0];
    }
    let mut collisions = 0;
    let mut stretch = 0.0f64;
    for _ in 0..60 {
        let report = body.step(1.0 / 240.0, [0.0, -9.81, 0.0]).unwrap();
        collisions += report.self_collisions;
        stretch = stretch.max(largest_stretch(&body.positions, &rest, &triangles));
    }
    println!("collisions {collisions}, largest stretch {stretch:.3e}");
    assert_eq!(self_intersections(&body.positions, &triangles), 0);
    assert!(stretch < 0.15, "an edge stretched by {stretch}");
}

/// A step cut short after a few Newton iterations starts from where each
/// vertex would fly freely, which for a sheet falling without strain is the
/// step's exact solution: backward Euler's free fall with mass damping
/// `alpha`, `v' = (v + h g) / (1 + alpha h)`, `x' = x + h v'`, reached with
/// no Newton iteration at all.
#[test]
fn a_sheet_falling_freely_in_capped_steps_follows_backward_euler_exactly() {
    let (rest, triangles) = square(8, 0.5, 1.0);
    let mut body = Deformable::sheet(rest.clone(), triangles, cotton()).unwrap();
    body.set_newton_iterations(Some(2)).unwrap();
    let (h, g, alpha) = (0.01, -9.81, cotton().mass_damping);
    let (mut fall, mut speed) = (0.0, 0.0);
    for _ in 0..20 {
        let report = body.step(h, [0.0, g, 0.0]).unwrap();
        assert_eq!(report.iterations, 0);
        speed = (speed + h * g) / (1.0 + alpha * h);
        fall += h * speed;
    }
    for (p, r) in body.positions.iter().zip(&rest) {
        assert!((p[0] - r[0]).abs() < 1e-12 && (p[2] - r[2]).abs() < 1e-12);
        assert!(
            (p[1] - (r[1] + fall)).abs() < 1e-12,
            "{} against {}",
            p[1],
            r[1] + fall
        );
    }
    for u in &body.velocities {
        assert!((u[1] - speed).abs() < 1e-9, "{} against {speed}", u[1]);
    }
}

/// Cloth dropped on a ball in steps cut short after two Newton iterations
/// (Baraff and Witkin 1998's truncated backward Euler, with one more
/// iteration) never passes into the ball nor through itself, and comes to
/// rest draped where the converged cloth does.
#[test]
fn cloth_in_capped_steps_drapes_over_a_sphere_like_converged_cloth() {
    let n = 20;
    let (rest, triangles) = square(n, 1.2, 0.6);
    let radius = 0.3;
    let centre = [0.0, 0.25, 0.0];
    let drape = |iterations: Option<usize>| {
        let mut body = Deformable::sheet(rest.clone(), triangles.clone(), cotton()).unwrap();
        body.set_newton_iterations(iterations).unwrap();
        body.set_colliders(vec![
            Collider::ball(centre, radius)
                .unwrap()
                .with_friction(0.3)
                .unwrap(),
        ]);
        let mut deepest = f64::INFINITY;
        let mut iterations = 0;
        for _ in 0..150 {
            iterations += body
                .step(1.0 / 100.0, [0.0, -9.81, 0.0])
                .unwrap()
                .iterations;
            for p in &body.positions {
                deepest = deepest.min((v(*p) - v(centre)).norm() - radius);
            }
        }
        (body.positions, deepest, iterations)
    };
    let (converged, _, converged_iterations) = drape(None);
    let (capped, deepest, capped_iterations) = drape(Some(2));
    let apart = converged
        .iter()
        .zip(&capped)
        .map(|(a, b)| (v(*a) - v(*b)).norm())
        .collect::<Vec<_>>();
    let mean = apart.iter().sum::<f64>() / apart.len() as f64;
    let extent = |x: &[[f64; 3]]| {
        let heights = x.iter().map(|p| p[1]);
        (
            heights.clone().fold(f64::NEG_INFINITY, f64::max),
            heights.fold(f64::INFINITY, f64::min),
        )
    };
    let ((top, lowest), (converged_top, converged_lowest)) = (extent(&capped), extent(&converged));
    println!(
        "Newton iterations {capped_iterations} capped, {converged_iterations} converged; \
         closest approach {deepest:.2e} m; apart by {mean:.2e} m on average; top {top:.4} \
         against {converged_top:.4} m, lowest {lowest:.4} against {converged_lowest:.4} m"
    );
    assert!(deepest > -1e-4, "the cloth went {deepest} m into the ball");
    assert_eq!(self_intersections(&capped, &triangles), 0);
    assert!(capped_iterations < converged_iterations);
    // It rests on the ball's top and hangs as far down its sides (3.7 mm
    // higher); its folds fall where they may (1.7 cm from the converged ones
    // on average on this 1.2 m sheet).
    assert!(
        (top - converged_top).abs() < 5e-3,
        "top {top} against {converged_top}"
    );
    assert!(
        (lowest - converged_lowest).abs() < 5e-3,
        "lowest {lowest} against {converged_lowest}"
    );
    assert!(
        mean < 0.05,
        "the capped drape is {mean} m from the converged one"
    );
}

/// A sheet thrown at a slab a centimetre thick at 6 m/s would cross it
/// whole in one 1/120 s step (5 cm). Its capped steps' flight stops where
/// each vertex's way meets the slab, so the sheet lands on it instead of
/// passing through, whether its steps are capped or converged.
#[test]
fn a_fast_sheet_does_not_pass_through_a_thin_slab() {
    let (rest, triangles) = square(8, 0.3, 0.6);
    let top = 0.505;
    for iterations in [Some(2), None] {
        let mut body = Deformable::sheet(rest.clone(), triangles.clone(), cotton()).unwrap();
        body.set_newton_iterations(iterations).unwrap();
        body.set_colliders(vec![
            Collider::cuboid([0.0, 0.5, 0.0], [1.0, 0.005, 1.0]).unwrap(),
        ]);
        for u in &mut body.velocities {
            *u = [0.0, -6.0, 0.0];
        }
        let mut lowest = f64::INFINITY;
        for _ in 0..30 {
            body.step(1.0 / 120.0, [0.0, -9.81, 0.0]).unwrap();
            lowest = body.positions.iter().map(|p| p[1]).fold(lowest, f64::min);
        }
        println!("{iterations:?} iterations: lowest point {lowest:.4} m");
        assert!(
            lowest > top - 1e-4,
            "with {iterations:?} iterations the sheet reached {lowest} m, below the slab's top {top} m"
        );
    }
}

/// Bad sheets are refused with what to fix.
#[test]
fn bad_sheets_are_refused() {
    let (rest, triangles) = square(2, 1.0, 0.0);
    let mut material = cotton();
    material.thickness = -1.0;
    assert!(Deformable::sheet(rest.clone(), triangles.clone(), material).is_err());
    let mut collapsed = rest.clone();
    collapsed[4] = collapsed[0];
    assert!(Deformable::sheet(collapsed, triangles.clone(), cotton()).is_err());
    let mut body = Deformable::sheet(rest, triangles, cotton()).unwrap();
    let error = body.pin(&[100]).unwrap_err().to_string();
    assert!(error.contains("100"), "{error}");
    assert!(body.set_newton_iterations(Some(0)).is_err());
    assert!(body.set_newton_iterations(Some(101)).is_err());
}
