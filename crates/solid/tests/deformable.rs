//! Tetrahedral elastic bodies against analytic answers.

#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use meltburn_solid::{Deformable, Elastic, SolidError};
use nalgebra::{Matrix3, Rotation3, Vector3};

/// A box of `n` cubes of side `h`, six tetrahedra per cube along the six paths
/// from corner (0,0,0) to (1,1,1) (Kuhn's subdivision, conforming across cubes).
fn box_mesh(n: [usize; 3], h: f64) -> (Vec<[f64; 3]>, Vec<[u32; 4]>) {
    let id = |i: usize, j: usize, k: usize| ((i * (n[1] + 1) + j) * (n[2] + 1) + k) as u32;
    let mut vertices = Vec::new();
    for i in 0..=n[0] {
        for j in 0..=n[1] {
            for k in 0..=n[2] {
                vertices.push([i as f64 * h, j as f64 * h, k as f64 * h]);
            }
        }
    }
    let mut elements = Vec::new();
    let orders = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    for i in 0..n[0] {
        for j in 0..n[1] {
            for k in 0..n[2] {
                for order in orders {
                    let mut c = [0usize; 3];
                    let mut tet = [id(i, j, k); 4];
                    for (slot, &axis) in order.iter().enumerate() {
                        c[axis] = 1;
                        tet[slot + 1] = id(i + c[0], j + c[1], k + c[2]);
                    }
                    let p = |v: u32| Vector3::from(vertices[v as usize]);
                    let volume = (p(tet[1]) - p(tet[0]))
                        .cross(&(p(tet[2]) - p(tet[0])))
                        .dot(&(p(tet[3]) - p(tet[0])));
                    if volume < 0.0 {
                        tet.swap(2, 3);
                    }
                    elements.push(tet);
                }
            }
        }
    }
    (vertices, elements)
}

/// The height of a body's lowest vertex, m.
fn lowest_point(body: &Deformable) -> f64 {
    body.positions
        .iter()
        .map(|p| p[1])
        .fold(f64::INFINITY, f64::min)
}

fn steel_like(e: f64, nu: f64) -> Elastic {
    Elastic {
        youngs_modulus: e,
        poisson_ratio: nu,
        density: 1000.0,
        mass_damping: 0.0,
        stiffness_damping: 0.0,
    }
}

/// The patch test (Irons): with the boundary displaced by an affine map, the
/// interior at equilibrium follows the same map exactly, for any homogeneous
/// material, here a large stretch and shear of the corotated model.
#[test]
fn the_patch_test_holds_exactly() {
    let (rest, elements) = box_mesh([3, 3, 3], 1.0 / 3.0);
    let mut body = Deformable::new(rest.clone(), elements, steel_like(1e5, 0.3)).unwrap();
    let a = Matrix3::new(1.3, 0.2, 0.0, -0.1, 0.9, 0.15, 0.05, 0.0, 1.1);
    let b = Vector3::new(0.1, -0.2, 0.3);
    let map = |x: [f64; 3]| -> [f64; 3] { (a * Vector3::from(x) + b).into() };
    let boundary: Vec<usize> = (0..rest.len())
        .filter(|&v| {
            rest[v]
                .iter()
                .any(|&c| c.abs() < 1e-12 || (c - 1.0).abs() < 1e-12)
        })
        .collect();
    for &v in &boundary {
        body.positions[v] = map(rest[v]);
    }
    body.pin(&boundary).unwrap();
    let report = body.solve_static([0.0; 3]).unwrap();
    let mut worst: f64 = 0.0;
    for v in 0..rest.len() {
        let exact = map(rest[v]);
        for d in 0..3 {
            worst = worst.max((body.positions[v][d] - exact[d]).abs());
        }
    }
    println!(
        "patch test: {} Newton iterations, worst error {worst:e}",
        report.iterations
    );
    assert!(worst < 1e-9);
}

/// A rigid motion stores no energy and makes no force.
#[test]
fn rigid_rotation_makes_no_elastic_force() {
    let (rest, elements) = box_mesh([2, 2, 2], 0.5);
    let body = Deformable::new(rest.clone(), elements, steel_like(1e6, 0.4)).unwrap();
    let r = Rotation3::from_euler_angles(0.7, -0.4, 2.2);
    let moved: Vec<[f64; 3]> = rest
        .iter()
        .map(|&x| (r * Vector3::from(x) + Vector3::new(3.0, -1.0, 2.0)).into())
        .collect();
    assert!(body.elastic_energy(&moved).abs() < 1e-6);
    let forces = body.elastic_forces(&moved);
    let worst = forces.iter().flatten().fold(0.0f64, |m, f| m.max(f.abs()));
    assert!(worst < 1e-7, "{worst}");
}

/// An element turned inside out is pushed back (Irving, Teran and Fedkiw 2004):
/// after a few implicit steps every element has positive volume again.
#[test]
fn an_inverted_element_recovers() {
    let (rest, elements) = box_mesh([1, 1, 1], 1.0);
    let mut material = steel_like(1e4, 0.3);
    material.mass_damping = 10.0;
    let mut body = Deformable::new(rest.clone(), elements.clone(), material).unwrap();
    // Push the far corner through the body to the opposite side.
    body.positions[7] = [-0.3, -0.2, -0.4];
    let volume = |x: &[[f64; 3]], s: &[u32; 4]| {
        let p = |v: u32| Vector3::from(x[v as usize]);
        (p(s[1]) - p(s[0]))
            .cross(&(p(s[2]) - p(s[0])))
            .dot(&(p(s[3]) - p(s[0])))
            / 6.0
    };
    let inverted = elements
        .iter()
        .filter(|s| volume(&body.positions, s) < 0.0)
        .count();
    assert!(inverted > 0);
    let initial = body.elastic_energy(&body.positions);
    for _ in 0..100 {
        body.step(0.01, [0.0; 3]).unwrap();
    }
    for s in &elements {
        assert!(volume(&body.positions, s) > 0.0, "still inverted");
    }
    // On its way back to (a rigid motion of) the rest shape.
    let last = body.elastic_energy(&body.positions);
    println!("elastic energy {initial:.3e} J inverted, {last:.3e} J after 1 s");
    assert!(last < 1e-2 * initial);
}

fn cantilever_tip(cells_across: usize) -> (f64, f64) {
    let (length, side) = (1.0, 0.1);
    let h = side / cells_across as f64;
    let along = (length / h).round() as usize;
    let (rest, elements) = box_mesh([along, cells_across, cells_across], h);
    let material = steel_like(1e8, 0.3);
    let mut body = Deformable::new(rest.clone(), elements, material).unwrap();
    let clamped: Vec<usize> = (0..rest.len()).filter(|&v| rest[v][0] < 1e-12).collect();
    body.pin(&clamped).unwrap();
    let g = 9.81;
    body.solve_static([0.0, -g, 0.0]).unwrap();
    let tip: Vec<usize> = (0..rest.len())
        .filter(|&v| (rest[v][0] - length).abs() < 1e-9)
        .collect();
    let deflection = -tip
        .iter()
        .map(|&v| body.positions[v][1] - rest[v][1])
        .sum::<f64>()
        / tip.len() as f64;
    // Euler-Bernoulli: a uniform load q = rho g A gives delta = q L^4 / (8 E I).
    let q = material.density * g * side * side;
    let inertia = side.powi(4) / 12.0;
    let exact = q * length.powi(4) / (8.0 * material.youngs_modulus * inertia);
    (deflection, exact)
}

/// A cantilever under its own weight deflects as Euler-Bernoulli beam theory
/// says, within 15% at moderate resolution, converging as the mesh is refined
/// (linear tetrahedra are too stiff in bending at coarse resolution).
#[test]
fn a_cantilever_deflects_as_euler_bernoulli_predicts() {
    let mut errors = Vec::new();
    for cells in [2, 4, 6] {
        let (deflection, exact) = cantilever_tip(cells);
        let error = (deflection - exact).abs() / exact;
        println!(
            "{cells} cells across: tip {deflection:.5e} m, Euler-Bernoulli {exact:.5e}, error {:.1}%",
            100.0 * error
        );
        errors.push(error);
    }
    assert!(errors[2] < 0.15, "{errors:?}");
    assert!(errors[2] < errors[1] && errors[1] < errors[0], "{errors:?}");
}

#[test]
fn bad_bodies_are_refused() {
    let (rest, mut elements) = box_mesh([1, 1, 1], 1.0);
    assert!(matches!(
        Deformable::new(rest.clone(), elements.clone(), steel_like(1e5, 0.5)),
        Err(SolidError::Parameter { .. })
    ));
    assert!(matches!(
        Deformable::new(rest.clone(), elements.clone(), steel_like(-1e5, 0.3)),
        Err(SolidError::Parameter { .. })
    ));
    let mut flat = rest.clone();
    for p in &mut flat {
        p[2] = 0.0;
    }
    assert!(matches!(
        Deformable::new(flat, elements.clone(), steel_like(1e5, 0.3)),
        Err(SolidError::Degenerate { .. })
    ));
    let mut body = Deformable::new(rest.clone(), elements.clone(), steel_like(1e5, 0.3)).unwrap();
    assert!(matches!(
        body.pin(&[99]),
        Err(SolidError::Pin { vertex: 99, .. })
    ));
    // Only a sheet's steps can be cut short.
    assert!(matches!(
        body.set_newton_iterations(Some(2)),
        Err(SolidError::Parameter {
            parameter: "newton_iterations",
            ..
        })
    ));
    elements[0][1] = 42;
    assert!(matches!(
        Deformable::new(rest, elements, steel_like(1e5, 0.3)),
        Err(SolidError::Index { vertex: 42, .. })
    ));
}

/// A body on a material-space mesh follows the mesh as it is refined: the
/// vertices created take the interpolated motion (exact for an affine motion),
/// the others keep theirs, and the body simulates on.
#[test]
fn a_body_follows_its_material_mesh_through_refinement() {
    use meltburn_mesh::{Lattice, NewValues, RedGreenMesh, inside_boundary};
    let ball = |x: [f64; 3]| {
        ((x[0] - 0.5).powi(2) + (x[1] - 0.5).powi(2) + (x[2] - 0.5).powi(2)).sqrt() - 0.3
    };
    let lattice = Lattice::new([0.0; 3], 0.125, [8; 3], 2).unwrap();
    let mut mesh = RedGreenMesh::new(lattice, &ball);
    mesh.adapt(&inside_boundary::<3>(0.5), NewValues::Exact(&ball));
    let mut body = Deformable::from_material(&mesh, steel_like(1e5, 0.3)).unwrap();
    let a = Matrix3::new(1.1, 0.1, 0.0, 0.0, 0.95, 0.05, -0.05, 0.0, 1.0);
    let motion = |x: [f64; 3]| -> [f64; 3] { (a * Vector3::from(x)).into() };
    for v in mesh.vertex_ids() {
        body.positions[v as usize] = motion(mesh.position(v));
        body.velocities[v as usize] = [0.0, -1.0, 0.0];
    }
    let before: Vec<(u32, [f64; 3])> = mesh
        .vertex_ids()
        .map(|v| (v, body.positions[v as usize]))
        .collect();
    let remesh = mesh.adapt(&inside_boundary::<3>(1.5), NewValues::Exact(&ball));
    assert!(!remesh.born.is_empty());
    body.follow_remesh(&mesh, &remesh).unwrap();
    for &(v, _) in &remesh.born {
        let expected = motion(mesh.position(v));
        let got = body.positions[v as usize];
        assert!((0..3).all(|d| (got[d] - expected[d]).abs() < 1e-12));
        assert_eq!(body.velocities[v as usize], [0.0, -1.0, 0.0]);
    }
    for (v, x) in before {
        if mesh.is_vertex(v) {
            assert_eq!(body.positions[v as usize], x);
        }
    }
    let elements = body.elements().len();
    assert_eq!(
        elements,
        meltburn_mesh::boundary::material_elements(&mesh).len()
    );
    body.step(1e-3, [0.0, -9.81, 0.0]).unwrap();
    assert!(
        body.positions
            .iter()
            .all(|p| p.iter().all(|c| c.is_finite()))
    );
}

/// An elastic cube dropped on the floor lands and comes to rest on it, without
/// passing through: the implicit contact penalty holds it within a small
/// fraction of its size.
#[test]
fn a_dropped_elastic_cube_comes_to_rest_on_the_floor() {
    use meltburn_solid::Collider;
    let (rest, elements) = box_mesh([2, 2, 2], 0.1);
    let mut material = steel_like(1e5, 0.3);
    material.mass_damping = 5.0;
    let mut body = Deformable::new(rest, elements, material).unwrap();
    for p in &mut body.positions {
        p[1] += 0.3;
    }
    body.set_colliders(vec![Collider::plane([0.0, 1.0, 0.0], 0.0).unwrap()]);
    let mut lowest = f64::INFINITY;
    for _ in 0..150 {
        body.step(1.0 / 100.0, [0.0, -9.81, 0.0]).unwrap();
        lowest = lowest.min(lowest_point(&body));
    }
    let speed = body
        .velocities
        .iter()
        .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
        .fold(0.0, f64::max);
    let bottom = lowest_point(&body);
    println!("lowest point {lowest:.2e} m, resting bottom {bottom:.2e} m, speed {speed:.2e} m/s");
    assert!(lowest > -0.01 * 0.2, "passed {lowest} m into the floor");
    assert!(bottom.abs() < 0.002 && speed < 0.01);
}

/// A soft block (E = 0.1 MPa) thrown down and sideways onto a rough floor at
/// 2.5 m/s, with steps of a 48th of a second: every step converges, the
/// block does not pass through the floor, and it keeps its volume.
#[test]
fn a_soft_block_thrown_onto_the_floor_lands_at_frame_sized_steps() {
    use meltburn_solid::Collider;
    let size = 0.2;
    let (rest, elements) = box_mesh([5, 5, 5], size / 5.0);
    let volume = |x: &[[f64; 3]]| -> f64 {
        elements
            .iter()
            .map(|t| {
                let [a, b, c, d] = t.map(|v| nalgebra::Vector3::from(x[v as usize]));
                (b - a).dot(&(c - a).cross(&(d - a))).abs() / 6.0
            })
            .sum()
    };
    let rest_volume = volume(&rest);
    let mut body = Deformable::new(rest, elements.clone(), steel_like(1e5, 0.3)).unwrap();
    for (p, v) in body.positions.iter_mut().zip(body.velocities.iter_mut()) {
        p[1] += 0.05;
        *v = [1.5, -2.0, 0.0];
    }
    body.set_colliders(vec![
        Collider::plane([0.0, 1.0, 0.0], 0.0)
            .unwrap()
            .with_friction(0.5)
            .unwrap(),
    ]);
    let mut lowest = f64::INFINITY;
    for step in 0..48 {
        let report = body.step(1.0 / 48.0, [0.0, -9.81, 0.0]);
        assert!(report.is_ok(), "step {step}: {report:?}");
        lowest = lowest.min(lowest_point(&body));
    }
    let change = volume(&body.positions) / rest_volume - 1.0;
    println!("lowest point {lowest:.2e} m, volume change {change:.2e}");
    assert!(lowest > -0.02 * size, "passed {lowest} m into the floor");
    assert!(change.abs() < 0.05, "volume changed by {change}");
}

/// An elastic block on an incline with Coulomb friction `mu = 0.5` (applied
/// to the velocities after each step): it stays put where `tan(theta) < mu` and
/// otherwise slides at `g (sin(theta) - mu cos(theta))`.
#[test]
fn an_elastic_block_on_an_incline_sticks_or_slides_as_coulomb_says() {
    use meltburn_solid::Collider;
    let g = 9.81;
    let mu = 0.5;
    for degrees in [20.0f64, 35.0] {
        let theta = degrees.to_radians();
        let (rest, elements) = box_mesh([2, 2, 2], 0.05);
        let material = steel_like(1e6, 0.3);
        let mut body = Deformable::new(rest, elements, material).unwrap();
        let (s, c) = theta.sin_cos();
        // Rotate the block onto the incline through the origin (normal
        // (-sin, cos, 0)), its bottom face on it.
        for p in &mut body.positions {
            let (x, y) = (p[0], p[1]);
            *p = [c * x - s * y, s * x + c * y, p[2]];
        }
        body.set_colliders(vec![
            Collider::plane([-s, c, 0.0], 0.0)
                .unwrap()
                .with_friction(mu)
                .unwrap(),
        ]);
        let dt = 1.0 / 200.0;
        let down_slope = Vector3::new(-c, -s, 0.0);
        let centre = |body: &Deformable| {
            let m: f64 = body.masses().iter().sum();
            body.positions
                .iter()
                .zip(body.masses())
                .map(|(p, &w)| Vector3::from(*p) * w)
                .sum::<Vector3<f64>>()
                / m
        };
        let start = centre(&body);
        let mut travelled = Vec::new();
        for _ in 0..200 {
            body.step(dt, [0.0, -g, 0.0]).unwrap();
            travelled.push((centre(&body) - start).dot(&down_slope));
        }
        if theta.tan() < mu {
            println!("{degrees} degrees: moved {:.2e} m in 1 s", travelled[199]);
            // Only the block's elastic settling moves it.
            assert!(travelled[199].abs() < 1e-3, "slid {} m", travelled[199]);
        } else {
            // s(t) = a t^2 / 2 fitted between 0.5 s and 1 s.
            let (t1, t2) = (0.5, 1.0);
            let (s1, s2) = (travelled[99], travelled[199]);
            let accel = 2.0 * (s2 / t2 - s1 / t1) / (t2 - t1);
            let expected = g * (theta.sin() - mu * theta.cos());
            println!("{degrees} degrees: {accel:.4} m/s^2 against Coulomb's {expected:.4}");
            assert!(
                (accel - expected).abs() < 0.05 * expected,
                "{accel} vs {expected}"
            );
        }
    }
}

/// The angular momentum of a body about its centre of mass, kg m^2/s.
fn spin(body: &Deformable) -> Vector3<f64> {
    let m = body.masses();
    let total: f64 = m.iter().sum();
    let centre = body
        .positions
        .iter()
        .zip(m)
        .fold(Vector3::zeros(), |c, (x, &w)| c + w * Vector3::from(*x))
        / total;
    body.positions
        .iter()
        .zip(&body.velocities)
        .zip(m)
        .fold(Vector3::zeros(), |l, ((x, v), &w)| {
            l + (Vector3::from(*x) - centre).cross(&(w * Vector3::from(*v)))
        })
}

/// Linear elasticity under hydrostatic pressure (Timoshenko and Goodier,
/// Theory of Elasticity, section 3): a free body under a uniform pressure
/// `p` strains uniformly and loses `p / K` of its volume, `K = E / (3 (1 -
/// 2 nu))`; linear tetrahedra hold a uniform strain exactly, so only the
/// corotated model's second order (the strain, 1e-3) is left.
#[test]
fn a_body_under_uniform_pressure_loses_p_over_k_of_its_volume() {
    let (rest, elements) = box_mesh([3, 3, 3], 0.05);
    let (e, nu, p) = (1e6, 0.3, 1000.0);
    let mut body = Deformable::new(rest, elements, steel_like(e, nu)).unwrap();
    let before = body.enclosed_volume();
    let faces = body.surface().1.len();
    body.set_surface_pressure(vec![p; faces]).unwrap();
    body.solve_static([0.0; 3]).unwrap();
    let lost = 1.0 - body.enclosed_volume() / before;
    let exact = p * 3.0 * (1.0 - 2.0 * nu) / e;
    println!("volume lost {lost:.4e}, p / K {exact:.4e}");
    assert!((lost / exact - 1.0).abs() < 5e-3, "{lost} against {exact}");
}

/// How fast a spinning cube spins after a second of steps of 1/240 s
/// squeezed by a pressure that varies over its surface, as a fluid's does,
/// against how fast it started, kg m^2/s: as the body's follower load
/// ([`Deformable::set_surface_pressure`]), or with each triangle's force
/// `-p A n / 3` on its corners held fixed over each step (`dead`).
fn spin_under_pressure(dead: bool) -> (f64, f64) {
    let (rest, elements) = box_mesh([3, 3, 3], 0.05);
    let mut body = Deformable::new(rest.clone(), elements, steel_like(1e6, 0.3)).unwrap();
    let faces = body.surface().1.to_vec();
    let pressure: Vec<f64> = (0..faces.len())
        .map(|t| 2000.0 + 400.0 * (t % 7) as f64)
        .collect();
    if !dead {
        body.set_surface_pressure(pressure.clone()).unwrap();
    }
    let omega = Vector3::new(0.2, 1.0, -0.3);
    let centre = Vector3::new(0.075, 0.075, 0.075);
    for (v, x) in body.velocities.iter_mut().zip(&rest) {
        *v = omega.cross(&(Vector3::from(*x) - centre)).into();
    }
    let start = spin(&body).norm();
    let h = 1.0 / 240.0;
    // The surface points of a plain tetrahedral mesh are its vertices.
    let vertex: Vec<usize> = body
        .surface_points()
        .iter()
        .map(|p| p.vertices[0] as usize)
        .collect();
    for _ in 0..240 {
        if dead {
            let (points, _) = body.surface();
            let masses = body.masses().to_vec();
            for (f, &p) in faces.iter().zip(&pressure) {
                let [a, b, c] = f.map(|v| Vector3::from(points[v as usize]));
                let area_normal = 0.5 * (b - a).cross(&(c - a));
                for &corner in f {
                    let v = vertex[corner as usize];
                    for k in 0..3 {
                        body.velocities[v][k] -= h * p * area_normal[k] / 3.0 / masses[v];
                    }
                }
            }
        }
        body.step(h, [0.0; 3]).unwrap();
    }
    (start, spin(&body).norm())
}

/// A spinning body squeezed by a pressure keeps its spin when the pressure
/// turns with it (a follower load, as a fluid's pressure is): backward
/// Euler's own damping takes some of it at this step (16%, 0.4% at a
/// quarter of the step). Held fixed in direction over each step, the same
/// pressure spins the body up tens of times over in the second: the stress
/// that carries the squeeze turns with the body and the load does not, a
/// torque along the turn (the dead load's negative rotational stiffness).
#[test]
fn a_spinning_body_squeezed_by_a_pressure_keeps_its_spin() {
    let (start, follower) = spin_under_pressure(false);
    let (_, dead) = spin_under_pressure(true);
    println!("spin {start:.4e}: follower load {follower:.4e}, dead load {dead:.4e}");
    assert!(
        follower <= start && follower > 0.75 * start,
        "{follower} from {start}"
    );
    assert!(dead > 3.0 * start, "{dead} from {start}");
}

/// A pressure on the wrong number of faces, or not finite, is refused.
#[test]
fn a_surface_pressure_of_the_wrong_shape_is_refused() {
    let (rest, elements) = box_mesh([1, 1, 1], 0.1);
    let mut body = Deformable::new(rest, elements, steel_like(1e5, 0.3)).unwrap();
    let faces = body.surface().1.len();
    assert!(body.set_surface_pressure(vec![1.0; faces + 1]).is_err());
    assert!(body.set_surface_pressure(vec![f64::NAN; faces]).is_err());
    assert!(body.set_surface_pressure(vec![1.0; faces]).is_ok());
    assert!(body.set_surface_pressure(Vec::new()).is_ok());
}
