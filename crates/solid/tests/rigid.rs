//! Rigid bodies against analytic answers.

#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use meltburn_solid::{Collider, Ground, RigidBody, RigidWorld};
use nalgebra::{Rotation3, Vector3};

fn cube(side: f64) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    meltburn_mesh::primitives::box_surface([0.0; 3], [side; 3])
}

/// An octahedron subdivided `levels` times and pushed onto the sphere.
fn ball(radius: f64, levels: usize) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let mut v: Vec<Vector3<f64>> = [
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ]
    .map(Vector3::from)
    .to_vec();
    let mut t: Vec<[u32; 3]> = vec![
        [0, 2, 4],
        [2, 1, 4],
        [1, 3, 4],
        [3, 0, 4],
        [2, 0, 5],
        [1, 2, 5],
        [3, 1, 5],
        [0, 3, 5],
    ];
    for _ in 0..levels {
        let mut mids = std::collections::HashMap::new();
        let mut mid = |a: u32, b: u32, v: &mut Vec<Vector3<f64>>| -> u32 {
            *mids.entry((a.min(b), a.max(b))).or_insert_with(|| {
                v.push(((v[a as usize] + v[b as usize]) / 2.0).normalize());
                (v.len() - 1) as u32
            })
        };
        let mut next = Vec::new();
        for [a, b, c] in t {
            let (ab, bc, ca) = (mid(a, b, &mut v), mid(b, c, &mut v), mid(c, a, &mut v));
            next.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
        }
        t = next;
    }
    (v.iter().map(|p| (p * radius).into()).collect(), t)
}

#[test]
fn mass_and_inertia_of_a_cube_are_exact() {
    let (v, t) = cube(0.5);
    let body = RigidBody::from_mesh(&v, &t, 800.0).unwrap();
    let mass = 800.0 * 0.125;
    assert!((body.mass() - mass).abs() < 1e-12);
    let expected = mass * 0.25 / 6.0;
    let inertia = body.inertia();
    for i in 0..3 {
        for j in 0..3 {
            let e = if i == j { expected } else { 0.0 };
            assert!((inertia[(i, j)] - e).abs() < 1e-12, "{inertia}");
        }
    }
    assert!((body.position - Vector3::new(0.25, 0.25, 0.25)).norm() < 1e-12);
}

/// A ball dropped from height h with restitution e rebounds to e^2 h.
#[test]
fn a_dropped_ball_rebounds_to_e_squared_of_its_height() {
    let (v, t) = ball(0.1, 3);
    let mut body = RigidBody::from_mesh(&v, &t, 1000.0).unwrap();
    let height = 1.0;
    body.position = Vector3::new(0.0, height + 0.1, 0.0);
    let e = 0.6;
    let ground = Ground {
        normal: Vector3::y(),
        offset: 0.0,
        restitution: e,
        friction: 0.3,
    };
    let g = Vector3::new(0.0, -9.81, 0.0);
    let dt = 2e-4;
    let mut bounced = false;
    let mut peak: f64 = 0.0;
    for _ in 0..(1.2 / dt) as usize {
        body.step(dt, g, &ground);
        if body.velocity.y > 0.0 {
            bounced = true;
        }
        if bounced {
            peak = peak.max(body.position.y - 0.1);
        }
    }
    println!("rebound {peak:.4} m, e^2 h = {:.4} m", e * e * height);
    assert!(bounced);
    assert!(
        (peak - e * e * height).abs() < 0.02 * e * e * height,
        "{peak}"
    );
    assert!(body.angular_velocity.norm() < 1e-9);
}

/// Coulomb friction on an incline (slope theta, friction mu): a box stays put
/// when tan(theta) < mu and otherwise slides with acceleration
/// g (sin theta - mu cos theta).
#[test]
fn a_box_on_an_incline_sticks_or_slides_as_coulomb_says() {
    let mu = 0.5;
    for degrees in [20.0f64, 35.0] {
        let theta = degrees.to_radians();
        let (v, t) = cube(0.2);
        let mut body = RigidBody::from_mesh(&v, &t, 500.0).unwrap();
        // Rest the box on the slope: rotate it by theta about z, its bottom on
        // the plane through the origin.
        let r = Rotation3::from_axis_angle(&Vector3::z_axis(), theta);
        let normal = r * Vector3::y();
        body.orientation = r.into();
        body.position = normal * 0.1 + 1e-9 * normal;
        let ground = Ground {
            normal,
            offset: 0.0,
            restitution: 0.0,
            friction: mu,
        };
        let g = Vector3::new(0.0, -9.81, 0.0);
        let dt = 1e-3;
        let start = body.position;
        let steps = 1000;
        for _ in 0..steps {
            body.step(dt, g, &ground);
        }
        let downhill = -(r * Vector3::x());
        let travelled = (body.position - start).dot(&downhill);
        let time = steps as f64 * dt;
        if theta.tan() < mu {
            println!("{degrees} degrees: moved {travelled:.2e} m");
            assert!(travelled.abs() < 1e-6, "{travelled}");
        } else {
            let a = 9.81 * (theta.sin() - mu * theta.cos());
            let measured = 2.0 * travelled / (time * time);
            println!("{degrees} degrees: acceleration {measured:.4}, Coulomb {a:.4}");
            assert!((measured - a).abs() < 0.03 * a, "{measured} vs {a}");
        }
        assert!(body.angular_velocity.norm() < 1e-6, "the box tumbles");
    }
}

#[test]
fn bad_rigid_bodies_are_refused() {
    let (v, t) = cube(1.0);
    assert!(RigidBody::from_mesh(&v, &t, -1.0).is_err());
    let inside_out: Vec<[u32; 3]> = t.iter().map(|&[a, b, c]| [a, c, b]).collect();
    assert!(RigidBody::from_mesh(&v, &inside_out, 1000.0).is_err());
}

fn floor(friction: f64) -> Ground {
    Ground {
        normal: Vector3::y(),
        offset: 0.0,
        restitution: 0.0,
        friction,
    }
}

/// A ball thrown sliding along the ground without spin skids until friction
/// makes it roll, at 5/7 of its speed (a solid sphere: I = 2/5 m r^2; here
/// the faceted ball's own inertia). Once rolling, a polyhedron loses a little
/// speed at each facet it rolls over, so the speed is taken as skidding ends.
#[test]
fn a_sliding_ball_starts_rolling_at_five_sevenths_of_its_speed() {
    let radius = 0.1;
    let (v, t) = ball(radius, 5);
    let mut world = RigidWorld::new(Some(floor(0.4)));
    let mut body = RigidBody::from_mesh(&v, &t, 1000.0).unwrap();
    let lowest = v.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min);
    body.position = Vector3::new(0.0, -lowest, 0.0);
    let v0 = 2.0;
    body.velocity = Vector3::new(v0, 0.0, 0.0);
    world.add(body);
    let g = Vector3::new(0.0, -9.81, 0.0);
    let dt = 5e-4;
    let mut rolling_speed = None;
    for _ in 0..1000 {
        world.step(dt, g);
        let b = &world.bodies()[0];
        if b.velocity.x + b.angular_velocity.z * radius < 1e-3 * v0 {
            rolling_speed = Some(b.velocity.x);
            break;
        }
    }
    let body = &world.bodies()[0];
    let ratio = body.inertia()[(2, 2)] / (body.mass() * radius * radius);
    let expected = v0 / (1.0 + ratio);
    let speed = rolling_speed.expect("the ball never rolled");
    println!(
        "rolling at {speed:.4} m/s (5/7 v0 = {:.4}, with the polyhedron's inertia {expected:.4})",
        5.0 / 7.0 * v0
    );
    assert!(
        (speed - expected).abs() < 0.03 * expected,
        "{speed} vs {expected}"
    );
}

/// A kinematic paddle sweeping across the ground pushes a box ahead of it at
/// its own speed.
#[test]
fn a_kinematic_object_pushes_a_box() {
    let side = 0.2;
    let mut world = RigidWorld::new(Some(floor(0.2)));
    let (v, t) = cube(side);
    let mut body = RigidBody::from_mesh(&v, &t, 500.0).unwrap();
    body.position = Vector3::new(0.0, 0.5 * side, 0.0);
    world.add(body);
    let mut paddle = Collider::cuboid([-0.25, 0.15, 0.0], [0.05, 0.15, 0.3]).unwrap();
    paddle.velocity = Vector3::new(0.5, 0.0, 0.0);
    world.colliders.push(paddle);
    let g = Vector3::new(0.0, -9.81, 0.0);
    let dt = 1.0 / 500.0;
    for _ in 0..1000 {
        world.step(dt, g);
    }
    let body = &world.bodies()[0];
    let paddle_front = world.colliders[0].pose.translation.x + 0.05;
    println!(
        "box at {:.4} m moving {:.4} m/s; paddle front at {paddle_front:.4} m",
        body.position.x, body.velocity.x
    );
    assert!((body.velocity.x - 0.5).abs() < 0.05, "{}", body.velocity.x);
    assert!(body.position.x - 0.5 * side >= paddle_front - 0.01);
}

/// A heavy ball rolled into the base of a tower of boxes stacked exactly
/// flush (no gaps, no offsets) pushes the base out: the side contact
/// exchanges momentum, though the base's centre is below the ball's and shock
/// propagation takes it first. Until the ball arrives the tower stands.
#[test]
fn a_ball_rolled_into_a_box_pushes_it() {
    const TOWER: usize = 3;
    let (radius, side) = (0.15, 0.2);
    let mut world = RigidWorld::new(Some(floor(0.3)));
    let (v, t) = ball(radius, 4);
    let mut heavy = RigidBody::from_mesh(&v, &t, 2000.0).unwrap();
    let lowest = v.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min);
    heavy.position = Vector3::new(-0.4, -lowest, 0.0);
    heavy.velocity = Vector3::new(2.0, 0.0, 0.0);
    heavy.angular_velocity = Vector3::new(0.0, 0.0, -2.0 / radius);
    world.add(heavy);
    for level in 0..TOWER {
        let (v, t) = cube(side);
        let mut cube_body = RigidBody::from_mesh(&v, &t, 500.0).unwrap();
        cube_body.position = Vector3::new(0.0, side * (level as f64 + 0.5), 0.0);
        world.add(cube_body);
    }
    let momentum = world.bodies()[0].mass() * 2.0;
    let g = Vector3::new(0.0, -9.81, 0.0);
    let mut pushed = 0.0f64;
    for _ in 0..100 {
        world.step(1.0 / 400.0, g);
        let [ball, cube] = [&world.bodies()[0], &world.bodies()[1]];
        pushed = pushed.max(cube.velocity.x);
        if ball.position.x + radius < -0.5 * side - 0.01 {
            // Before the ball arrives the flush tower stands still.
            for body in &world.bodies()[1..] {
                assert!(body.velocity.norm() < 1e-3, "the tower moves by itself");
            }
        }
    }
    let [ball, cube] = [&world.bodies()[0], &world.bodies()[1]];
    println!(
        "box moved {:.3} m, fastest {pushed:.3} m/s; ball at {:.3} m/s",
        cube.position.x, ball.velocity.x
    );
    // A perfectly inelastic exchange would give the box 2 m / (m + M).
    let shared_speed = momentum / (ball.mass() + cube.mass());
    assert!(
        pushed > 0.8 * shared_speed,
        "the box reached only {pushed} m/s"
    );
    assert!(
        cube.position.x > 0.05,
        "the box moved {} m",
        cube.position.x
    );
}

/// `boxes` cubes dropped onto one another, `offset` apart sideways and each
/// turned `yaw` about the vertical from the one below; the world after 3 s.
fn drop_stack(boxes: usize, offset: f64, yaw: f64) -> (f64, RigidWorld) {
    let side = 0.2;
    let mut world = RigidWorld::new(Some(floor(0.5)));
    for level in 0..boxes {
        let (v, t) = cube(side);
        let mut body = RigidBody::from_mesh(&v, &t, 500.0).unwrap();
        body.position = Vector3::new(
            offset * (level % 2) as f64,
            side * (level as f64 + 0.5) + 0.002 * (level + 1) as f64,
            0.0,
        );
        body.orientation =
            nalgebra::UnitQuaternion::from_scaled_axis(Vector3::y() * yaw * level as f64);
        world.add(body);
    }
    let g = Vector3::new(0.0, -9.81, 0.0);
    for _ in 0..600 {
        world.step(1.0 / 200.0, g);
    }
    (side, world)
}

/// A stack of boxes comes to rest, each on the one below (Guendelman,
/// Bridson and Fedkiw 2003, section 7: contact with shock propagation):
/// flush sides (where a corner lies on the side of the box below as much as
/// on its top), and boxes turned on each other.
#[test]
fn a_stack_of_boxes_comes_to_rest() {
    for (offset, yaw) in [(0.002, 0.0), (0.01, 0.3)] {
        let (side, world) = drop_stack(5, offset, yaw);
        for (level, body) in world.bodies().iter().enumerate() {
            let expected = side * (level as f64 + 0.5);
            println!(
                "offset {offset}, yaw {yaw}: box {level} at {:.4?} m (expected height {expected:.4}), speed {:.2e} m/s, spin {:.2e} rad/s",
                body.position.as_slice(),
                body.velocity.norm(),
                body.angular_velocity.norm()
            );
            assert!(
                (body.position.y - expected).abs() < 1e-3 * side,
                "box {level} at {}",
                body.position.y
            );
            assert!((body.position.x - offset * (level % 2) as f64).abs() < 1e-3);
            assert!(body.velocity.norm() < 1e-4 && body.angular_velocity.norm() < 1e-3);
        }
    }
}

/// A box resting with its centre of mass beyond the edge of the box below
/// tips over and falls: the contacts stay within the area the boxes share.
#[test]
fn an_overhanging_box_tips_over() {
    let (side, world) = drop_stack(2, 0.6 * 0.2, 0.0);
    let top = &world.bodies()[1];
    println!("top box at {:.4?}", top.position.as_slice());
    assert!(top.position.y < 0.5 * side + 0.01, "{}", top.position.y);
}

/// Guendelman, Bridson and Fedkiw (2003), section 4: with collisions resolved
/// before the velocity update and contact after it, a ball with restitution e
/// returns to e^2 of its drop height, here at the scenes' default step, 1/240
/// s, through the world's step (within 0.5%).
#[test]
fn a_ball_in_the_world_rebounds_to_e_squared_of_its_height_at_the_default_step() {
    let (v, t) = ball(0.1, 3);
    let g = Vector3::new(0.0, -9.81, 0.0);
    let dt = 1.0 / 240.0;
    for e in [0.5, 0.8, 1.0] {
        let mut body = RigidBody::from_mesh(&v, &t, 1000.0).unwrap();
        body.restitution = e;
        let lowest = v.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min);
        let height = 1.0;
        body.position = Vector3::new(0.0, height - lowest, 0.0);
        let mut world = RigidWorld::new(Some(Ground {
            normal: Vector3::y(),
            offset: 0.0,
            restitution: e,
            friction: 0.0,
        }));
        world.add(body);
        let mut bounced = false;
        let mut peak: f64 = 0.0;
        for _ in 0..(1.5 / dt) as usize {
            world.step(dt, g);
            let b = &world.bodies()[0];
            if b.velocity.y > 0.0 {
                bounced = true;
            }
            if bounced {
                peak = peak.max(b.position.y + lowest);
                if b.velocity.y <= 0.0 {
                    break;
                }
            }
        }
        let expected = e * e * height;
        println!("e = {e}: rebound {peak:.5} m, e^2 h = {expected:.5} m");
        assert!(bounced);
        assert!(
            (peak - expected).abs() < 0.005 * expected,
            "e = {e}: {peak}"
        );
    }
}

/// A spinning, tumbling box that loses its upper part (a melting body, in
/// its material frame) keeps the motion of every point of what remains:
/// rigid kinematics, `v(x) = v_cm + omega x (x - x_cm)`; its mass,
/// centre and inertia are the remaining box's (the parallel-axis theorem
/// moves the centre by half the height lost).
#[test]
fn a_reshaped_body_keeps_the_motion_of_what_remains() {
    let (v, t) = cube(0.4);
    let mut body = RigidBody::from_mesh(&v, &t, 900.0).unwrap();
    let material_centre = body.position;
    body.position = Vector3::new(1.0, 2.0, 3.0);
    body.orientation = nalgebra::UnitQuaternion::from_euler_angles(0.3, -0.7, 1.1);
    body.velocity = Vector3::new(0.5, -1.0, 0.25);
    body.angular_velocity = Vector3::new(2.0, -1.0, 3.0);
    let to_world = |b: &RigidBody, centre: Vector3<f64>, x: [f64; 3]| {
        b.position + b.orientation * (Vector3::from(x) - centre)
    };
    let velocity_at =
        |b: &RigidBody, p: Vector3<f64>| b.velocity + b.angular_velocity.cross(&(p - b.position));
    // The remaining box: the lower 0.3 m of the 0.4 m.
    let (left, lt) = meltburn_mesh::primitives::box_surface([0.0; 3], [0.4, 0.3, 0.4]);
    let corner = [0.4, 0.3, 0.0];
    let before_place = to_world(&body, material_centre, corner);
    let before_speed = velocity_at(&body, before_place);
    let spin = body.angular_velocity;
    let centre = body.reshape(&left, &lt, 900.0, material_centre).unwrap();
    assert!((centre - Vector3::new(0.2, 0.15, 0.2)).norm() < 1e-12);
    let after_place = to_world(&body, centre, corner);
    assert!((after_place - before_place).norm() < 1e-12);
    assert!((velocity_at(&body, after_place) - before_speed).norm() < 1e-12);
    assert_eq!(body.angular_velocity, spin);
    let mass = 900.0 * 0.4 * 0.3 * 0.4;
    assert!((body.mass() - mass).abs() < 1e-10);
    // A box's inertia about its centre: m (b^2 + c^2) / 12 about each axis.
    let expected = [
        mass * (0.3f64.powi(2) + 0.4f64.powi(2)) / 12.0,
        mass * (0.4f64.powi(2) + 0.4f64.powi(2)) / 12.0,
        mass * (0.4f64.powi(2) + 0.3f64.powi(2)) / 12.0,
    ];
    for (a, e) in expected.iter().enumerate() {
        assert!(
            (body.inertia()[(a, a)] - e).abs() < 1e-12,
            "{}",
            body.inertia()
        );
    }
}

/// A body taken out of play neither falls nor holds anything up: a box
/// dropped onto a retired one hanging in the air falls through it to the
/// floor.
#[test]
fn a_retired_body_neither_moves_nor_meets_anything() {
    let mut world = RigidWorld::new(Some(floor(0.5)));
    for height in [0.2, 0.5] {
        let (v, t) = cube(0.2);
        let mut body = RigidBody::from_mesh(&v, &t, 500.0).unwrap();
        body.position = Vector3::new(0.0, height, 0.0);
        world.add(body);
    }
    let hanging = world.bodies()[0].position;
    world.retire(0);
    assert!(world.is_retired(0) && !world.is_retired(1));
    assert!(world.collider(0).is_none());
    for _ in 0..300 {
        world.step(1.0 / 200.0, Vector3::new(0.0, -9.81, 0.0));
    }
    assert_eq!(world.bodies()[0].position, hanging);
    let resting = world.bodies()[1].position.y;
    assert!((resting - 0.1).abs() < 2e-3, "{resting}");
}
