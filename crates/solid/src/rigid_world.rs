//! Rigid bodies in contact with the ground, kinematic colliders and each
//! other, after Guendelman, Bridson and Fedkiw (2003).
//!
//! Each step
//! 1. resolves collisions with restitution, at the positions the current
//!    velocities would reach;
//! 2. adds gravity to the velocities;
//! 3. resolves contact (restitution zero) by sequential impulses with
//!    accumulated, non-negative normal impulses and Coulomb friction within
//!    `mu` times them; contacts may close their gap within the step and push
//!    out a fifth of any penetration beyond a small allowance (Baumgarte);
//! 4. propagates shocks: bodies are taken from the bottom of the stack up
//!    (along gravity), and each level's contacts with the levels below are
//!    resolved again with the lower bodies held still (infinite mass),
//!    going on from the impulses of step 3, so the weight of a stack reaches
//!    the ground in one pass and still holds each body by friction;
//! 5. moves the bodies.
//!
//! Contacts are points sampled over one body's surface (vertices, edges and
//! faces) that the step would take inside another body's closed mesh
//! (parry's signed distance), a collider or the ground, or that already
//! touch it. Their normal is that of the surface they are in, except between
//! two convex bodies, where every point takes the pair's separating axis
//! (GJK and EPA): flush sides make the nearest face ambiguous.

use crate::collider::Collider;
use crate::convex::ConvexShape;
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
    /// Distance of the point from `other` now along the normal, m
    /// (negative: inside).
    gap: f64,
    /// What gravity adds to the normal velocity per second, m/s^2: `g . n`
    /// against the ground or a collider, zero between two free bodies.
    gravity: f64,
}

/// The normal velocity a collision leaves at a point approaching at `vn` (< 0)
/// from `gap` (m) with restitution `e`, before the step's gravity `a` (`g . n`,
/// m/s^2) is added: the one whose step of `dt` ends on the path of a point
/// that left the surface with `e` times the speed it would have met it with.
///
/// The step moves by the velocity after gravity (`s' = s + dt w`,
/// `w = v + a dt`), under which `E = v^2 / 2 - a s + a dt v / 2` is exactly
/// conserved in free flight; the bounce gives the step's end `E' = e^2 E`,
/// `w^2 / 2 - a dt w / 2 - a s = e^2 E`. Reflecting the velocity alone
/// (`-e vn`) lets gravity act on the step of the bounce and bounces from
/// the gap: 1.8% short of `e^2 h` for `e = 1` and 2.1% over for `e = 0.5`
/// at 1/240 s (Guendelman, Bridson and Fedkiw 2003's `e^2` of the height:
/// within 0.01% with this). Where even the lowest end of the step lies
/// above that path (`e` small against the step's travel), the step ends at
/// the bottom of the parabola. An approach no faster than two steps of
/// gravity is a resting contact, not an impact: it keeps `-e vn` and the
/// contact stage holds it.
fn bounce(vn: f64, gap: f64, e: f64, a: f64, dt: f64) -> f64 {
    if -vn <= 2.0 * a.abs() * dt {
        return -e * vn;
    }
    let s = gap.max(0.0);
    let energy = 0.5 * vn * vn - a * s + 0.5 * a * dt * vn;
    let discriminant = 0.25 * a * a * dt * dt + 2.0 * (e * e * energy + a * s);
    let w = 0.5 * a * dt + discriminant.max(0.0).sqrt();
    w - a * dt
}

/// Fraction of a contact's penetration removed per step (Baumgarte's
/// stabilisation): without it, what drifts in stays in.
const PENETRATION_RECOVERY: f64 = 0.2;

/// Penetration left alone, and the distance at which points count as
/// touching, as a fraction of the body's size: resting contacts stay in the
/// contact set from step to step rather than chattering on and off.
const ALLOWED_PENETRATION: f64 = 1e-3;

/// Largest spacing of the contact samples on a body's surface, as a fraction
/// of its size.
const SAMPLE_SPACING: f64 = 0.25;

/// Distance from `p` to the box `(lower, upper)`, zero inside it.
fn beyond_box((lower, upper): &([f64; 3], [f64; 3]), p: &Vector3<f64>) -> f64 {
    let mut squared = 0.0;
    for a in 0..3 {
        let out = (lower[a] - p[a]).max(p[a] - upper[a]).max(0.0);
        squared += out * out;
    }
    squared.sqrt()
}

/// Points on the surface (`points`, `triangles`) tested for contact: the
/// vertices, and on each edge and triangle a lattice no coarser than
/// `spacing`, so that a large flat face resting on another meets it at points
/// spread over their common area, not only at its corners (where two boxes
/// turned on each other touch only along edges crossing).
fn surface_samples(
    points: &[Vector3<f64>],
    triangles: &[[u32; 3]],
    spacing: f64,
) -> Vec<Vector3<f64>> {
    let mut samples = points.to_vec();
    let divisions =
        |a: &Vector3<f64>, b: &Vector3<f64>| ((a - b).norm() / spacing).ceil().max(1.0) as usize;
    let mut edges = rustc_hash::FxHashSet::default();
    for t in triangles {
        let [a, b, c] = t.map(|v| points[v as usize]);
        for k in 0..3 {
            let (u, v) = (t[k], t[(k + 1) % 3]);
            if edges.insert((u.min(v), u.max(v))) {
                let (p, q) = (points[u as usize], points[v as usize]);
                let n = divisions(&p, &q);
                samples.extend((1..n).map(|i| p + (q - p) * (i as f64 / n as f64)));
            }
        }
        let n = divisions(&a, &b)
            .max(divisions(&b, &c))
            .max(divisions(&c, &a))
            .max(3);
        for i in 1..n {
            for j in 1..n - i {
                let (u, v) = (i as f64 / n as f64, j as f64 / n as f64);
                samples.push(a + (b - a) * u + (c - a) * v);
            }
        }
    }
    samples
}

/// Sweeps of sequential impulses over the contacts, at most.
const SWEEPS: usize = 30;

/// A separating axis (unit, out of the other body) and the distance along it.
type Separation = (Vector3<f64>, f64);

/// Accumulated impulses of a list of contacts: along each normal (never
/// negative) and tangential friction (within the cone).
#[derive(Default)]
struct Impulses {
    normal: Vec<f64>,
    friction: Vec<Vector3<f64>>,
}

/// A body collides as its convex hull when that encloses the same volume as
/// its surface, to this share of it: when it is convex.
const CONVEXITY: f64 = 1e-9;

/// A reshaped body (a melting one) collides as its convex hull when that
/// encloses at most this share more than its surface: erosion ripples a
/// convex body's surface by a fraction of a material cell, and contact
/// against the dents through the mesh's signed distance, instead of the
/// separating axis, let a heap of melting cubes in water throw itself apart.
const RESHAPED_CONVEXITY: f64 = 0.02;

/// Rigid bodies, the ground and kinematic colliders.
#[derive(Debug, Default)]
pub struct RigidWorld {
    bodies: Vec<RigidBody>,
    shapes: Vec<Option<Collider>>,
    /// Each body's shape if it is convex.
    convex: Vec<Option<ConvexShape>>,
    /// Each body's size (its largest distance from its centre of mass), m.
    sizes: Vec<f64>,
    /// Points of each body's surface tested for contact (body frame): see
    /// [`surface_samples`].
    samples: Vec<Vec<Vector3<f64>>>,
    /// The box holding each body's collider, `(lower, upper)` in its body
    /// frame.
    boxes: Vec<Option<([f64; 3], [f64; 3])>>,
    /// Bodies taken out of play (melted away): they neither move nor touch.
    retired: Vec<bool>,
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
        let (shape, convex, size, samples) = Self::geometry(&body, CONVEXITY);
        self.boxes.push(shape.as_ref().map(Collider::bounds));
        self.shapes.push(shape);
        self.convex.push(convex);
        self.sizes.push(size);
        self.samples.push(samples);
        self.retired.push(false);
        self.bodies.push(body);
        self.bodies.len() - 1
    }

    /// What contact needs of a body's surface: its collider, its convex
    /// shape if it is convex, its size and its sample points.
    #[allow(clippy::type_complexity)]
    fn geometry(
        body: &RigidBody,
        convexity: f64,
    ) -> (
        Option<Collider>,
        Option<ConvexShape>,
        f64,
        Vec<Vector3<f64>>,
    ) {
        let local: Vec<[f64; 3]> = body.points.iter().map(|p| [p.x, p.y, p.z]).collect();
        // A mesh parry refuses (it was validated as closed) only loses
        // body-body contact for this body; ground and colliders still work.
        let shape = Collider::mesh(&local, &body.triangles, Isometry3::identity()).ok();
        let size = body.points.iter().map(|p| p.norm()).fold(0.0, f64::max);
        let convex = ConvexShape::of_nearly_convex_mesh(&body.points, &body.triangles, convexity);
        // A convex body touches only with its hull: sampling that, not every
        // triangle of a fine surface (a melting body's embedded one has
        // thousands), gives the same contacts.
        let samples = match &convex {
            Some(hull) => {
                let (points, triangles) = hull.hull();
                surface_samples(&points, &triangles, SAMPLE_SPACING * size)
            }
            None => surface_samples(&body.points, &body.triangles, SAMPLE_SPACING * size),
        };
        (shape, convex, size, samples)
    }

    /// Gives body `b` a new surface ([`RigidBody::reshape`]: `vertices` in
    /// its material frame, where its centre of mass was at `centre`) and
    /// contact the new shape; returns the new centre in that frame.
    pub fn reshape(
        &mut self,
        b: usize,
        vertices: &[[f64; 3]],
        triangles: &[[u32; 3]],
        density: f64,
        centre: Vector3<f64>,
    ) -> Result<Vector3<f64>, crate::SolidError> {
        let centre = self.bodies[b].reshape(vertices, triangles, density, centre)?;
        let (shape, convex, size, samples) = Self::geometry(&self.bodies[b], RESHAPED_CONVEXITY);
        self.boxes[b] = shape.as_ref().map(Collider::bounds);
        self.shapes[b] = shape;
        self.convex[b] = convex;
        self.sizes[b] = size;
        self.samples[b] = samples;
        Ok(centre)
    }

    /// Takes body `b` out of play (it has melted away): from now on it
    /// stays where it is and nothing meets it. Its index stays its own.
    pub fn retire(&mut self, b: usize) {
        self.retired[b] = true;
        let body = &mut self.bodies[b];
        body.velocity = Vector3::zeros();
        body.angular_velocity = Vector3::zeros();
    }

    /// Whether body `b` is out of play.
    pub fn is_retired(&self, b: usize) -> bool {
        self.retired[b]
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
        if self.retired[b] {
            return None;
        }
        let body = &self.bodies[b];
        let mut c = self.shapes[b].clone()?;
        c.pose = Isometry3::from_parts(Translation3::from(body.position), body.orientation);
        c.velocity = body.velocity;
        c.angular_velocity = body.angular_velocity;
        c.friction = body.friction;
        c.takes_reactions = true;
        Some(c)
    }

    /// Where each body is now.
    fn poses(&self) -> Vec<Isometry3<f64>> {
        self.bodies
            .iter()
            .map(|b| Isometry3::from_parts(Translation3::from(b.position), b.orientation))
            .collect()
    }

    /// Contacts: the sample points a step of `dt` at the current velocities
    /// takes inside something, and those already within touching distance
    /// ([`ALLOWED_PENETRATION`] of the body's size) of it.
    fn contacts(&self, dt: f64, gravity: &Vector3<f64>) -> Vec<Contact> {
        let now = self.poses();
        let predicted: Vec<Isometry3<f64>> = self
            .bodies
            .iter()
            .map(|b| {
                Isometry3::from_parts(
                    Translation3::from(b.position + b.velocity * dt),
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
            if self.retired[i] {
                continue;
            }
            let touching = ALLOWED_PENETRATION * self.sizes[i];
            // Bodies whose bounding spheres (about their centres of mass,
            // which the step's rotation keeps) are apart now by more than
            // the touching distance and at the step's end by anything hold
            // none of this body's samples, then or ahead: no point of it
            // need be tested against them.
            let near: Vec<bool> = (0..self.bodies.len())
                .map(|j| {
                    let reach = self.sizes[i] + self.sizes[j];
                    let apart_now = (now[i].translation.vector - now[j].translation.vector).norm();
                    let apart_ahead =
                        (predicted[i].translation.vector - predicted[j].translation.vector).norm();
                    apart_now <= reach + touching || apart_ahead <= reach
                })
                .collect();
            // The separating axis against each convex body, when this one is
            // convex too, found once per pair.
            let mut pair_axes: Vec<Option<Option<Separation>>> = vec![None; self.bodies.len()];
            for q in &self.samples[i] {
                let p = predicted[i] * nalgebra::Point3::from(*q);
                let point = now[i] * nalgebra::Point3::from(*q);
                let (p, point) = (p.coords, point.coords);
                if let Some(g) = &self.ground {
                    let gap = g.normal.dot(&point) - g.offset;
                    if g.normal.dot(&p) < g.offset || gap < touching {
                        out.push(Contact {
                            body: i,
                            other: Other::Ground,
                            point,
                            normal: g.normal,
                            restitution: g.restitution.max(body.restitution),
                            friction: g.friction,
                            gap,
                            gravity: gravity.dot(&g.normal),
                        });
                    }
                }
                for (c, (collider, moved)) in self.colliders.iter().zip(&moved).enumerate() {
                    let (gap, normal) = collider.signed_distance(&point);
                    let (ahead, ahead_normal) = moved.signed_distance(&p);
                    if ahead < 0.0 || gap < touching {
                        let normal = if gap < touching { normal } else { ahead_normal };
                        out.push(Contact {
                            body: i,
                            other: Other::Collider(c),
                            point,
                            normal,
                            restitution: body.restitution,
                            friction: collider.friction,
                            gap,
                            gravity: gravity.dot(&normal),
                        });
                    }
                }
                for (j, other) in self.bodies.iter().enumerate() {
                    let Some(shape) = &self.shapes[j] else {
                        continue;
                    };
                    if j == i || self.retired[j] || !near[j] {
                        continue;
                    }
                    let here = now[j].inverse_transform_vector(&(point - other.position));
                    let there = predicted[j]
                        .inverse_transform_point(&nalgebra::Point3::from(p))
                        .coords;
                    // Beyond j's box by the touching distance now and outside
                    // it at the step's end, the sample is at least that far
                    // from j's surface and outside j then: no contact, and no
                    // need of the two nearest-point queries on a surface of
                    // up to tens of thousands of triangles that would say so.
                    if let Some(bounds) = &self.boxes[j]
                        && beyond_box(bounds, &here) >= touching
                        && beyond_box(bounds, &there) > 0.0
                    {
                        continue;
                    }
                    let (gap, normal) = shape.signed_distance(&here);
                    // Outside by the touching distance and by more than the
                    // sample moves through j's frame over the step, it is
                    // outside at the step's end too (a distance is
                    // 1-Lipschitz).
                    if gap >= touching && gap > (there - here).norm() {
                        continue;
                    }
                    let (ahead, ahead_normal) = shape.signed_distance(&there);
                    if !(ahead < 0.0 || gap < touching) {
                        continue;
                    }
                    let axis = *pair_axes[j].get_or_insert_with(|| {
                        match (&self.convex[i], &self.convex[j]) {
                            (Some(a), Some(b)) => a.separation(&now[i], b, &now[j]),
                            _ => None,
                        }
                    });
                    let (normal, gap) = match (axis, &self.convex[j]) {
                        (Some((axis, _)), Some(convex)) => {
                            (axis, -convex.depth_along(&now[j], &axis, &point))
                        }
                        _ if gap < touching => (now[j].rotation * normal, gap),
                        _ => (predicted[j].rotation * ahead_normal, gap),
                    };
                    out.push(Contact {
                        body: i,
                        other: Other::Body(j),
                        point,
                        normal,
                        restitution: body.restitution.max(other.restitution),
                        friction: (body.friction * other.friction).sqrt(),
                        gap,
                        gravity: 0.0,
                    });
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

    /// Sequential impulses over `contacts` until they settle, friction within
    /// its cone; bodies with `frozen[b]` do not move. Collisions
    /// (`contact = false`) leave at `e` times their speed of approach, or,
    /// with `e = 0`, just reach the surface within the step `dt`. Contacts may
    /// close their gap within the step, and separate fast enough to remove
    /// [`PENETRATION_RECOVERY`] of a penetration beyond the allowed one.
    /// `applied` are the impulses the contacts have already given this step,
    /// which the passes go on from (and may take back). Returns the impulses
    /// given in all.
    fn resolve(
        &mut self,
        contacts: &[Contact],
        motions: &[Motion],
        frozen: &[bool],
        dt: f64,
        contact: bool,
        applied: Option<Impulses>,
    ) -> Impulses {
        let targets: Vec<f64> = contacts
            .iter()
            .map(|c| {
                let b = &self.bodies[c.body];
                let v = b.velocity + b.angular_velocity.cross(&(c.point - b.position))
                    - self.other_velocity(c.other, &c.point);
                let vn = v.dot(&c.normal);
                let excess = -c.gap - ALLOWED_PENETRATION * self.sizes[c.body];
                if c.gap > 0.0 {
                    if !contact && c.restitution > 0.0 && vn < 0.0 {
                        bounce(vn, c.gap, c.restitution, c.gravity, dt)
                    } else {
                        -c.gap / dt
                    }
                } else if !contact && vn < 0.0 {
                    bounce(vn, 0.0, c.restitution, c.gravity, dt)
                } else if contact && excess > 0.0 {
                    PENETRATION_RECOVERY * excess / dt
                } else {
                    0.0
                }
            })
            .collect();
        let Impulses {
            normal: mut normal_impulse,
            friction: mut friction_impulse,
        } = applied.unwrap_or_else(|| Impulses {
            normal: vec![0.0; contacts.len()],
            friction: vec![Vector3::zeros(); contacts.len()],
        });
        let scale = self.bodies.iter().map(|b| b.mass()).fold(0.0f64, f64::max);
        for sweep in 0..SWEEPS {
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
        Impulses {
            normal: normal_impulse,
            friction: friction_impulse,
        }
    }

    /// Advances `dt` seconds under `gravity`.
    pub fn step(&mut self, dt: f64, gravity: Vector3<f64>) {
        let motions = self.motions();
        let none = vec![false; self.bodies.len()];
        let collisions = self.contacts(dt, &gravity);
        if !collisions.is_empty() {
            self.resolve(&collisions, &motions, &none, dt, false, None);
        }
        for (b, retired) in self.bodies.iter_mut().zip(&self.retired) {
            if !retired {
                b.velocity += gravity * dt;
            }
        }
        let mut contacts = self.contacts(dt, &gravity);
        for c in &mut contacts {
            c.restitution = 0.0;
        }
        if !contacts.is_empty() {
            let pressed = self.resolve(&contacts, &motions, &none, dt, true, None);
            self.propagate_shocks(&contacts, &pressed, &motions, gravity, dt);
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
        pressed: &Impulses,
        motions: &[Motion],
        gravity: Vector3<f64>,
        dt: f64,
    ) {
        let up = -gravity.try_normalize(0.0).unwrap_or_else(Vector3::y);
        let mut order: Vec<usize> = (0..self.bodies.len()).collect();
        order.sort_by(|&a, &b| {
            up.dot(&self.bodies[a].position)
                .total_cmp(&up.dot(&self.bodies[b].position))
        });
        let mut done = vec![false; self.bodies.len()];
        for &b in &order {
            let mut applied = Impulses::default();
            let below: Vec<Contact> = contacts
                .iter()
                .enumerate()
                .filter_map(|(k, c)| {
                    if c.body == b {
                        match c.other {
                            Other::Body(j) if !done[j] => None,
                            _ => {
                                applied.normal.push(pressed.normal[k]);
                                applied.friction.push(pressed.friction[k]);
                                Some(*c)
                            }
                        }
                    } else if c.other == Other::Body(b) && done[c.body] {
                        // Seen from `b`: the same point, the normal reversed.
                        let reversed = Contact {
                            body: b,
                            other: Other::Body(c.body),
                            normal: -c.normal,
                            ..*c
                        };
                        applied.normal.push(pressed.normal[k]);
                        applied.friction.push(-pressed.friction[k]);
                        Some(reversed)
                    } else {
                        None
                    }
                })
                .collect();
            if !below.is_empty() {
                // The bodies below are held still: they take no impulse. The
                // weight they carry, pressed into them in the contact pass,
                // still holds them by friction.
                let mut frozen = done.clone();
                frozen[b] = false;
                self.resolve(&below, motions, &frozen, dt, true, Some(applied));
            }
            done[b] = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_distance_beyond_a_box_is_zero_inside_the_gap_off_a_face_and_euclidean_off_a_corner() {
        let bounds = ([0.0, 0.0, 0.0], [1.0, 2.0, 3.0]);
        assert_eq!(beyond_box(&bounds, &Vector3::new(0.5, 1.0, 3.0)), 0.0);
        assert_eq!(beyond_box(&bounds, &Vector3::new(0.5, -0.25, 1.0)), 0.25);
        let corner = beyond_box(&bounds, &Vector3::new(4.0, 6.0, 3.0));
        assert!((corner - 5.0).abs() < 1e-12);
    }
}
