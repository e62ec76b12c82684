//! Rigid bodies in contact with the ground, kinematic colliders and each
//! other, after Guendelman, Bridson and Fedkiw (2003).
//!
//! Each step
//! 1. resolves collisions with restitution, at the positions the current
//!    velocities would reach;
//! 2. adds gravity to the velocities;
//! 3. resolves contact (restitution zero) at the positions the new velocities
//!    would reach, by sequential impulses with accumulated, non-negative
//!    normal impulses and Coulomb friction within `mu` times them;
//! 4. propagates shocks: bodies are taken from the bottom of the stack up
//!    (along gravity), and each level's contacts with the levels below are
//!    resolved again with the lower bodies held still (infinite mass), so the
//!    weight of a stack reaches the ground in one pass and stacks rest;
//! 5. moves the bodies.
//!
//! Contacts are the surface vertices and face centroids of one body inside
//! another body's closed mesh (parry's signed distance), inside a collider, or below the
//! ground, each with the normal of the surface it is in.

use crate::collider::Collider;
use crate::rigid::{Ground, RigidBody};
use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

/// Who a contact is against.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Other {
    Ground,
    Collider(usize),
    Body(usize),
}

/// One contact point of body `body` against `other`.
#[derive(Clone, Copy, Debug)]
struct Contact {
    body: usize,
    other: Other,
    /// The point, where it is now, m.
    point: Vector3<f64>,
    /// Unit normal out of `other`, toward `body`.
    normal: Vector3<f64>,
    restitution: f64,
    friction: f64,
}

/// Rigid bodies, the ground and kinematic colliders.
#[derive(Debug, Default)]
pub struct RigidWorld {
    bodies: Vec<RigidBody>,
    shapes: Vec<Option<Collider>>,
    /// Points of each body's surface tested for contact (body frame): its
    /// vertices and its triangles' centroids, so that flat faces resting on
    /// flat faces meet at points inside both.
    samples: Vec<Vec<Vector3<f64>>>,
    ground: Option<Ground>,
    /// Kinematic objects: they move at their own velocities, unaffected.
    pub colliders: Vec<Collider>,
}

/// A body's state during the impulse passes.
#[derive(Clone, Copy)]
struct Motion {
    inverse_mass: f64,
    inverse_inertia: Matrix3<f64>,
    centre: Vector3<f64>,
}

impl RigidWorld {
    /// An empty world above `ground` (none: no ground).
    pub fn new(ground: Option<Ground>) -> Self {
        Self {
            ground,
            ..Self::default()
        }
    }

    /// Adds a body; returns its index.
    pub fn add(&mut self, body: RigidBody) -> usize {
        let local: Vec<[f64; 3]> = body.points.iter().map(|p| [p.x, p.y, p.z]).collect();
        // A mesh parry refuses (it was validated as closed) only loses
        // body-body contact for this body; ground and colliders still work.
        let shape = Collider::mesh(&local, &body.triangles, Isometry3::identity()).ok();
        let mut samples = body.points.clone();
        samples.extend(body.triangles.iter().map(|t| {
            (body.points[t[0] as usize] + body.points[t[1] as usize] + body.points[t[2] as usize])
                / 3.0
        }));
        self.samples.push(samples);
        self.bodies.push(body);
        self.shapes.push(shape);
        self.bodies.len() - 1
    }

    /// The bodies.
    pub fn bodies(&self) -> &[RigidBody] {
        &self.bodies
    }

    /// The bodies, mutable (to set velocities).
    pub fn bodies_mut(&mut self) -> &mut [RigidBody] {
        &mut self.bodies
    }

    /// Body `b` as a collider where it is now, moving as it moves (for
    /// deformable bodies and cloth to collide with).
    pub fn collider(&self, b: usize) -> Option<Collider> {
        let body = &self.bodies[b];
        let mut c = self.shapes[b].clone()?;
        c.pose = Isometry3::from_parts(Translation3::from(body.position), body.orientation);
        c.velocity = body.velocity;
        c.angular_velocity = body.angular_velocity;
        c.friction = body.friction;
        Some(c)
    }

    /// Contacts at the poses a step of `dt` with the current velocities reaches.
    fn contacts(&self, dt: f64) -> Vec<Contact> {
        let predicted: Vec<(Vector3<f64>, UnitQuaternion<f64>)> = self
            .bodies
            .iter()
            .map(|b| {
                (
                    b.position + b.velocity * dt,
                    UnitQuaternion::from_scaled_axis(b.angular_velocity * dt) * b.orientation,
                )
            })
            .collect();
        let moved: Vec<Collider> = self
            .colliders
            .iter()
            .map(|c| {
                let mut c = c.clone();
                c.advance(dt);
                c
            })
            .collect();
        let mut out = Vec::new();
        for (i, body) in self.bodies.iter().enumerate() {
            let (centre, orientation) = predicted[i];
            for q in &self.samples[i] {
                let p = centre + orientation * q;
                let now = body.position + body.orientation * q;
                if let Some(g) = &self.ground
                    && g.normal.dot(&p) < g.offset
                {
                    out.push(Contact {
                        body: i,
                        other: Other::Ground,
                        point: now,
                        normal: g.normal,
                        restitution: g.restitution,
                        friction: g.friction,
                    });
                }
                for (c, (collider, moved)) in self.colliders.iter().zip(&moved).enumerate() {
                    let (d, n) = moved.signed_distance(&p);
                    if d < 0.0 {
                        out.push(Contact {
                            body: i,
                            other: Other::Collider(c),
                            point: now,
                            normal: n,
                            restitution: 0.0,
                            friction: collider.friction,
                        });
                    }
                }
                // Against other bodies the point is drawn 1% toward the
                // centre of mass: a corner level with a neighbour's side
                // (boxes stacked flush) would otherwise sit on that side, and
                // take its normal. Bodies rest that much into each other.
                let inset = centre + orientation * (0.99 * q);
                for (j, other) in self.bodies.iter().enumerate() {
                    let Some(shape) = &self.shapes[j] else {
                        continue;
                    };
                    if j == i {
                        continue;
                    }
                    let (oc, oo) = predicted[j];
                    let (d, n) = shape.signed_distance(&(oo.inverse() * (inset - oc)));
                    if d < 0.0 {
                        out.push(Contact {
                            body: i,
                            other: Other::Body(j),
                            point: now,
                            normal: oo * n,
                            restitution: body.restitution.max(other.restitution),
                            friction: (body.friction * other.friction).sqrt(),
                        });
                    }
                }
            }
        }
        out
    }

    fn motions(&self) -> Vec<Motion> {
        self.bodies
            .iter()
            .map(|b| Motion {
                inverse_mass: 1.0 / b.mass(),
                inverse_inertia: b.inverse_inertia_world(&b.orientation),
                centre: b.position,
            })
            .collect()
    }

    /// Velocity of the material of `other` at `p`.
    fn other_velocity(&self, other: Other, p: &Vector3<f64>) -> Vector3<f64> {
        match other {
            Other::Ground => Vector3::zeros(),
            Other::Collider(c) => self.colliders[c].velocity_at(p),
            Other::Body(j) => {
                let b = &self.bodies[j];
                b.velocity + b.angular_velocity.cross(&(p - b.position))
            }
        }
    }

    /// Sequential impulses over `contacts` until they settle: each contact's
    /// normal velocity reaches `-e` times its approach at the start (zero for
    /// contact), friction within its cone. Bodies with `frozen[b]` do not move.
    fn resolve(
        &mut self,
        contacts: &[Contact],
        motions: &[Motion],
        frozen: &[bool],
        sweeps: usize,
    ) {
        let targets: Vec<f64> = contacts
            .iter()
            .map(|c| {
                let b = &self.bodies[c.body];
                let v = b.velocity + b.angular_velocity.cross(&(c.point - b.position))
                    - self.other_velocity(c.other, &c.point);
                let vn = v.dot(&c.normal);
                if vn < 0.0 { -c.restitution * vn } else { 0.0 }
            })
            .collect();
        let mut normal_impulse = vec![0.0f64; contacts.len()];
        let mut friction_impulse = vec![Vector3::zeros(); contacts.len()];
        let scale = self.bodies.iter().map(|b| b.mass()).fold(0.0f64, f64::max);
        for sweep in 0..sweeps {
            let mut largest = 0.0f64;
            // Alternate the direction of the sweeps, so no contact is favoured.
            for step in 0..contacts.len() {
                let k = if sweep % 2 == 0 {
                    step
                } else {
                    contacts.len() - 1 - step
                };
                let c = &contacts[k];
                let a = c.body;
                if frozen[a] {
                    continue;
                }
                let other_body = match c.other {
                    Other::Body(j) if !frozen[j] => Some(j),
                    _ => None,
                };
                let ra = c.point - motions[a].centre;
                let rb = other_body.map(|j| c.point - motions[j].centre);
                // Inverse effective mass along unit direction d.
                let inverse_mass = |d: &Vector3<f64>| {
                    let ma = &motions[a];
                    let mut w =
                        ma.inverse_mass + d.dot(&(ma.inverse_inertia * ra.cross(d)).cross(&ra));
                    if let (Some(j), Some(rb)) = (other_body, rb) {
                        let mb = &motions[j];
                        w +=
                            mb.inverse_mass + d.dot(&(mb.inverse_inertia * rb.cross(d)).cross(&rb));
                    }
                    w
                };
                let body = &self.bodies[a];
                let relative = body.velocity + body.angular_velocity.cross(&ra)
                    - self.other_velocity(c.other, &c.point);
                let n = c.normal;
                let vn = relative.dot(&n);
                let total = (normal_impulse[k] + (targets[k] - vn) / inverse_mass(&n)).max(0.0);
                let dn = total - normal_impulse[k];
                normal_impulse[k] = total;
                let mut impulse = dn * n;
                let vt = relative - vn * n;
                let speed = vt.norm();
                let mut wanted = friction_impulse[k];
                if speed > 1e-14 {
                    wanted -= vt / inverse_mass(&(vt / speed));
                }
                let limit = c.friction * normal_impulse[k];
                if wanted.norm() > limit {
                    wanted *= limit / wanted.norm();
                }
                impulse += wanted - friction_impulse[k];
                friction_impulse[k] = wanted;
                let ma = motions[a];
                let body = &mut self.bodies[a];
                body.velocity += impulse * ma.inverse_mass;
                body.angular_velocity += ma.inverse_inertia * ra.cross(&impulse);
                if let (Some(j), Some(rb)) = (other_body, rb) {
                    let mb = motions[j];
                    let other = &mut self.bodies[j];
                    other.velocity -= impulse * mb.inverse_mass;
                    other.angular_velocity -= mb.inverse_inertia * rb.cross(&impulse);
                }
                largest = largest.max(impulse.norm());
            }
            if largest < 1e-12 * scale {
                break;
            }
        }
    }

    /// Advances `dt` seconds under `gravity`.
    pub fn step(&mut self, dt: f64, gravity: Vector3<f64>) {
        let motions = self.motions();
        let none = vec![false; self.bodies.len()];
        let collisions = self.contacts(dt);
        if !collisions.is_empty() {
            self.resolve(&collisions, &motions, &none, 30);
        }
        for b in &mut self.bodies {
            b.velocity += gravity * dt;
        }
        let mut contacts = self.contacts(dt);
        for c in &mut contacts {
            c.restitution = 0.0;
        }
        if !contacts.is_empty() {
            self.resolve(&contacts, &motions, &none, 30);
            self.propagate_shocks(&contacts, &motions, gravity);
        }
        for c in &mut self.colliders {
            c.advance(dt);
        }
        for b in &mut self.bodies {
            b.position += b.velocity * dt;
            b.orientation =
                UnitQuaternion::from_scaled_axis(b.angular_velocity * dt) * b.orientation;
        }
    }

    /// Shock propagation: from the lowest body up, each body's contacts with
    /// those below it (and the ground and colliders) are resolved with the
    /// bodies below held still.
    fn propagate_shocks(
        &mut self,
        contacts: &[Contact],
        motions: &[Motion],
        gravity: Vector3<f64>,
    ) {
        let up = -gravity.try_normalize(0.0).unwrap_or_else(Vector3::y);
        let mut order: Vec<usize> = (0..self.bodies.len()).collect();
        order.sort_by(|&a, &b| {
            up.dot(&self.bodies[a].position)
                .total_cmp(&up.dot(&self.bodies[b].position))
        });
        let mut done = vec![false; self.bodies.len()];
        for &b in &order {
            let below: Vec<Contact> = contacts
                .iter()
                .filter_map(|c| {
                    if c.body == b {
                        match c.other {
                            Other::Body(j) if !done[j] => None,
                            _ => Some(*c),
                        }
                    } else if c.other == Other::Body(b) && done[c.body] {
                        // Seen from `b`: the same point, the normal reversed.
                        Some(Contact {
                            body: b,
                            other: Other::Body(c.body),
                            normal: -c.normal,
                            ..*c
                        })
                    } else {
                        None
                    }
                })
                .collect();
            if !below.is_empty() {
                // The bodies below are held still: they take no impulse.
                let mut frozen = done.clone();
                frozen[b] = false;
                self.resolve(&below, motions, &frozen, 30);
            }
            done[b] = true;
        }
    }
}
