//! Self-collision of sheets: continuous collision detection along each step's
//! straight-line motion, resolved by impulses and, where they do not settle,
//! by rigid impact zones (Provot 1997; Bridson, Fedkiw and Anderson 2002).
//!
//! A vertex and a triangle, or two edges, can only pass through one another
//! at a time `t` in the step when their four points are coplanar: a root of
//! the cubic `(x1(t) - x0(t)) x (x2(t) - x0(t)) . (x3(t) - x0(t))`. Each root
//! in `[0, 1]` is checked for proximity (the vertex within `delta` of the
//! triangle, or the edges' closest points within `delta`). A collision gets an
//! inelastic impulse along the normal at its time, shared between the four
//! points by mass and barycentric weight, so their relative normal motion
//! stops; points already within `delta` at the end of the step and closing
//! are stopped the same way. Collisions that keep reappearing are gathered
//! into impact zones that move rigidly, conserving linear and angular
//! momentum; as a last resort a zone keeps its start positions, which never
//! intersect. So a sheet that starts free of self-intersection stays free.
//!
//! An implicit step first answers the collisions along it through its own
//! Hessian (a few rounds of [`SelfCollision::impulse_pass`], each impulse a
//! force on the step's linearised system), so the sheet around a stopped
//! vertex moves with it; the passes above then settle what is left.

use crate::elements::NONE;
use nalgebra::{Matrix3, Vector3};
use parry3d_f64::math::Vector;
use parry3d_f64::query::PointQueryWithLocation;
use parry3d_f64::query::closest_points::closest_points_segment_segment_with_locations_nD;
use parry3d_f64::shape::{SegmentPointLocation, Triangle};
use rayon::prelude::*;
use rustc_hash::FxHashMap;

fn v3(p: [f64; 3]) -> Vector3<f64> {
    Vector3::new(p[0], p[1], p[2])
}

/// The combinatorics of a sheet that self-collision needs.
#[derive(Clone, Debug)]
pub(crate) struct SelfCollision {
    triangles: Vec<[u32; 3]>,
    edges: Vec<[u32; 2]>,
    /// The vertices the triangles use: a sheet in material space keeps
    /// ids no triangle uses, which are no part of it.
    vertices: Vec<u32>,
}

/// A collision between four points: vertices and weights with
/// `sum w_k x_k` the separation along `normal`.
#[derive(Clone, Copy, Debug)]
struct Impact {
    vertices: [u32; 4],
    weights: [f64; 4],
    normal: Vector3<f64>,
}

/// What resolving one step did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SelfCollisionReport {
    /// Collisions found over all passes.
    pub collisions: usize,
    /// Impact zones formed.
    pub zones: usize,
}

/// The real roots in `[0, 1]` of a cubic, in increasing order: at most
/// three, one on each interval where the cubic is monotone.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Roots {
    values: [f64; 3],
    len: usize,
}

impl Roots {
    fn push(&mut self, t: f64) {
        if self.len > 0 && (t - self.values[self.len - 1]).abs() < 1e-12 {
            return;
        }
        self.values[self.len] = t;
        self.len += 1;
    }

    pub(crate) fn as_slice(&self) -> &[f64] {
        &self.values[..self.len]
    }
}

/// The real roots in `[0, 1]` of the cubic through `f(0), f(1/3), f(2/3), f(1)`.
pub(crate) fn roots_in_unit_interval(f: [f64; 4]) -> Roots {
    // Power-basis coefficients of the interpolating cubic.
    let d = f[0];
    let a = 4.5 * (-f[0] + 3.0 * f[1] - 3.0 * f[2] + f[3]);
    let b = 4.5 * (2.0 * f[0] - 5.0 * f[1] + 4.0 * f[2] - f[3]);
    let c = -5.5 * f[0] + 9.0 * f[1] - 4.5 * f[2] + f[3];
    let eval = |t: f64| ((a * t + b) * t + c) * t + d;
    // Split [0, 1] at the critical points, where the cubic is monotone.
    let mut breaks = [0.0, 1.0, 1.0, 1.0];
    let mut count = 1;
    let (qa, qb, qc) = (3.0 * a, 2.0 * b, c);
    if qa.abs() > 1e-300 {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc >= 0.0 {
            let s = disc.sqrt();
            let mut r = [(-qb - s) / (2.0 * qa), (-qb + s) / (2.0 * qa)];
            r.sort_by(f64::total_cmp);
            for t in r {
                if t > 0.0 && t < 1.0 {
                    breaks[count] = t;
                    count += 1;
                }
            }
        }
    } else if qb.abs() > 1e-300 {
        let t = -qc / qb;
        if t > 0.0 && t < 1.0 {
            breaks[count] = t;
            count += 1;
        }
    }
    breaks[count] = 1.0;
    let scale = f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let tiny = 1e-12 * scale;
    let mut roots = Roots::default();
    for w in breaks[..=count].windows(2) {
        let (mut lo, mut hi) = (w[0], w[1]);
        let (mut flo, fhi) = (eval(lo), eval(hi));
        if flo.abs() <= tiny {
            roots.push(lo);
            continue;
        }
        if fhi.abs() <= tiny {
            roots.push(hi);
            continue;
        }
        if flo.signum() == fhi.signum() {
            continue;
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            let fm = eval(mid);
            if fm.signum() == flo.signum() {
                lo = mid;
                flo = fm;
            } else {
                hi = mid;
            }
        }
        roots.push(0.5 * (lo + hi));
    }
    roots
}

fn parry(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// Barycentric coordinates of the point of triangle `abc` nearest `p`
/// (parry's projection, after Ericson, Real-Time Collision Detection,
/// section 5.1.5).
fn closest_on_triangle(
    p: &Vector3<f64>,
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    c: &Vector3<f64>,
) -> [f64; 3] {
    let triangle = Triangle::new(parry(a), parry(b), parry(c));
    let (_, location) = triangle.project_local_point_and_get_location(parry(p), false);
    // A triangle projected on as a surface (not solid) always gives its
    // point's coordinates; the centroid stands in should it not.
    location.barycentric_coordinates().unwrap_or([1.0 / 3.0; 3])
}

/// Parameters `(s, u)` of the closest points of segments `p0 p1` and `q0 q1`
/// (parry's, after Ericson, section 5.1.9).
fn closest_on_segments(
    p0: &Vector3<f64>,
    p1: &Vector3<f64>,
    q0: &Vector3<f64>,
    q1: &Vector3<f64>,
) -> (f64, f64) {
    let parameter = |location: SegmentPointLocation| match location {
        SegmentPointLocation::OnVertex(0) => 0.0,
        SegmentPointLocation::OnVertex(_) => 1.0,
        SegmentPointLocation::OnEdge([_, s]) => s,
    };
    let (on_p, on_q) = closest_points_segment_segment_with_locations_nD(
        (&parry(p0), &parry(p1)),
        (&parry(q0), &parry(q1)),
    );
    (parameter(on_p), parameter(on_q))
}

/// Four points of a collision candidate.
type Points = [Vector3<f64>; 4];

/// Weights with `sum w_k x_k` the separation of two features, and its direction.
type Separation = ([f64; 4], Vector3<f64>);

/// The separation normal and weights of a vertex-triangle pair at positions
/// `x` (vertex first), if within `delta`.
fn vertex_triangle(x: &Points, delta: f64) -> Option<Separation> {
    let w = closest_on_triangle(&x[0], &x[1], &x[2], &x[3]);
    let q = w[0] * x[1] + w[1] * x[2] + w[2] * x[3];
    let offset = x[0] - q;
    let distance = offset.norm();
    if distance > delta {
        return None;
    }
    let face = (x[2] - x[1]).cross(&(x[3] - x[1]));
    let normal = if distance > 1e-9 * delta {
        offset / distance
    } else {
        face.try_normalize(0.0)?
    };
    Some(([1.0, -w[0], -w[1], -w[2]], normal))
}

/// The same for two edges `x0 x1` and `x2 x3`.
fn edge_edge(x: &Points, delta: f64) -> Option<Separation> {
    let (s, u) = closest_on_segments(&x[0], &x[1], &x[2], &x[3]);
    let offset = (1.0 - s) * x[0] + s * x[1] - (1.0 - u) * x[2] - u * x[3];
    let distance = offset.norm();
    if distance > delta {
        return None;
    }
    let normal = if distance > 1e-9 * delta {
        offset / distance
    } else {
        (x[1] - x[0]).cross(&(x[3] - x[2])).try_normalize(0.0)?
    };
    Some(([1.0 - s, s, -(1.0 - u), -u], normal))
}

/// The first collision of four moving points within `delta` along the step,
/// by the coplanarity cubic, or proximity at its end.
fn first_contact(
    start: &[Vector3<f64>; 4],
    end: &[Vector3<f64>; 4],
    delta: f64,
    proximity: fn(&Points, f64) -> Option<Separation>,
) -> Option<Separation> {
    let at = |t: f64| -> [Vector3<f64>; 4] {
        std::array::from_fn(|k| start[k] + t * (end[k] - start[k]))
    };
    let volume = |x: &[Vector3<f64>; 4]| (x[1] - x[0]).cross(&(x[2] - x[0])).dot(&(x[3] - x[0]));
    let f = [0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0].map(|t| volume(&at(t)));
    for &t in roots_in_unit_interval(f).as_slice() {
        if let Some(hit) = proximity(&at(t), delta) {
            return Some(hit);
        }
    }
    let last = at(1.0);
    let (weights, normal) = proximity(&last, delta)?;
    // Close at the end: a collision only if the points are closing.
    let closing: f64 = (0..4)
        .map(|k| weights[k] * normal.dot(&(end[k] - start[k])))
        .sum();
    (closing < 0.0).then_some((weights, normal))
}

/// An axis-aligned box, `(lower, upper)`.
type Aabb = ([f64; 3], [f64; 3]);

fn boxes_meet(a: &Aabb, b: &Aabb) -> bool {
    (0..3).all(|d| a.0[d] <= b.1[d] && b.0[d] <= a.1[d])
}

/// Boxes in a spatial hash of cubic cells (Teschner et al. 2003, "Optimized
/// Spatial Hashing for Collision Detection of Deformable Objects"): each box
/// is listed in the bucket of every cell it overlaps, the buckets stored one
/// after another by a counting sort, so a query reads the buckets of its own
/// few cells.
struct BoxGrid<'a> {
    boxes: &'a [Aabb],
    /// The lowest cell each box overlaps.
    lowest: Vec<[i64; 3]>,
    cell: f64,
    mask: usize,
    /// Bucket `b` lists `members[first[b]..first[b + 1]]`, in increasing
    /// order of box, so a box listed twice in one bucket (two of its cells
    /// share the bucket) is listed in a row.
    first: Vec<usize>,
    members: Vec<u32>,
}

impl<'a> BoxGrid<'a> {
    fn new(boxes: &'a [Aabb], cell: f64) -> Self {
        let ranges: Vec<_> = boxes.iter().map(|b| cell_range(b, cell)).collect();
        let listed: usize = ranges
            .iter()
            .map(|(lo, hi)| {
                (0..3)
                    .map(|d| (hi[d] - lo[d] + 1) as usize)
                    .product::<usize>()
            })
            .sum();
        // About one bucket for each listing keeps buckets short.
        let mask = listed.next_power_of_two() - 1;
        let mut first = vec![0usize; mask + 2];
        for range in &ranges {
            for_each_cell(range, |c| first[bucket(c, mask) + 1] += 1);
        }
        for b in 1..first.len() {
            first[b] += first[b - 1];
        }
        let mut next = first.clone();
        let mut members = vec![0u32; listed];
        for (i, range) in ranges.iter().enumerate() {
            for_each_cell(range, |c| {
                let b = bucket(c, mask);
                members[next[b]] = i as u32;
                next[b] += 1;
            });
        }
        Self {
            boxes,
            lowest: ranges.iter().map(|r| r.0).collect(),
            cell,
            mask,
            first,
            members,
        }
    }

    /// Calls `visit` once with each box that meets `query`. A pair of boxes
    /// shares every cell of their overlap; it is visited in only one, the
    /// cell of the overlap's lower corner, so no box comes twice. That cell
    /// is, axis by axis, the higher of the two boxes' lowest cells.
    fn for_each_meeting(&self, query: &Aabb, mut visit: impl FnMut(u32)) {
        let range = cell_range(query, self.cell);
        let query_lowest = range.0;
        for_each_cell(&range, |c| {
            let b = bucket(c, self.mask);
            let mut previous = None;
            for &m in &self.members[self.first[b]..self.first[b + 1]] {
                if previous == Some(m) {
                    continue;
                }
                previous = Some(m);
                let lowest = &self.lowest[m as usize];
                let owned = (0..3).all(|d| query_lowest[d].max(lowest[d]) == c[d]);
                if owned && boxes_meet(query, &self.boxes[m as usize]) {
                    visit(m);
                }
            }
        });
    }
}

fn cell_index(p: f64, cell: f64) -> i64 {
    (p / cell).floor() as i64
}

/// The lowest and highest cells, of size `cell`, that `b` overlaps.
fn cell_range(b: &Aabb, cell: f64) -> ([i64; 3], [i64; 3]) {
    (
        b.0.map(|p| cell_index(p, cell)),
        b.1.map(|p| cell_index(p, cell)),
    )
}

fn for_each_cell((lo, hi): &([i64; 3], [i64; 3]), mut visit: impl FnMut([i64; 3])) {
    for i in lo[0]..=hi[0] {
        for j in lo[1]..=hi[1] {
            for k in lo[2]..=hi[2] {
                visit([i, j, k]);
            }
        }
    }
}

/// The bucket of cell `c` in a table of `mask + 1` buckets.
fn bucket(c: [i64; 3], mask: usize) -> usize {
    let h = (c[0] as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (c[1] as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ (c[2] as u64).wrapping_mul(0x1656_67B1_9E37_79F9);
    (h >> 32) as usize & mask
}

impl SelfCollision {
    /// The self-collision structure of a sheet of `triangles`.
    pub(crate) fn new(triangles: &[[u32; 3]]) -> Self {
        let mut edges: Vec<[u32; 2]> = triangles
            .iter()
            .flat_map(|t| (0..3).map(move |k| [t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3])]))
            .collect();
        edges.sort_unstable();
        edges.dedup();
        let mut vertices: Vec<u32> = triangles.iter().flatten().copied().collect();
        vertices.sort_unstable();
        vertices.dedup();
        Self {
            triangles: triangles.to_vec(),
            edges,
            vertices,
        }
    }

    /// All collisions of the motion `start -> end`.
    fn detect(&self, start: &[[f64; 3]], end: &[[f64; 3]], delta: f64) -> Vec<Impact> {
        let bounds = |ids: &[u32]| {
            let mut lo = [f64::INFINITY; 3];
            let mut hi = [f64::NEG_INFINITY; 3];
            for &v in ids {
                for p in [start[v as usize], end[v as usize]] {
                    for a in 0..3 {
                        lo[a] = lo[a].min(p[a] - delta);
                        hi[a] = hi[a].max(p[a] + delta);
                    }
                }
            }
            (lo, hi)
        };
        // Cells of about the mean edge length.
        let mean_edge = self
            .edges
            .iter()
            .map(|e| (v3(start[e[0] as usize]) - v3(start[e[1] as usize])).norm())
            .sum::<f64>()
            / self.edges.len().max(1) as f64;
        let cell = (mean_edge + 2.0 * delta).max(1e-9);
        let triangle_boxes: Vec<Aabb> = self.triangles.par_iter().map(|t| bounds(t)).collect();
        let edge_boxes: Vec<Aabb> = self.edges.par_iter().map(|e| bounds(e)).collect();
        let triangle_grid = BoxGrid::new(&triangle_boxes, cell);
        let edge_grid = BoxGrid::new(&edge_boxes, cell);
        let point = |v: u32| (v3(start[v as usize]), v3(end[v as usize]));
        let impact = |vertices: [u32; 4], proximity: fn(&Points, f64) -> Option<Separation>| {
            let s = vertices.map(|k| point(k).0);
            let e = vertices.map(|k| point(k).1);
            first_contact(&s, &e, delta, proximity).map(|(weights, normal)| Impact {
                vertices,
                weights,
                normal,
            })
        };
        // Each query's hits are put in order of the other primitive, so the
        // impulses are applied in an order that does not depend on the grid.
        let vertex_hits = self.vertices.par_iter().flat_map_iter(|&v| {
            let vb = bounds(&[v]);
            let mut found = Vec::new();
            triangle_grid.for_each_meeting(&vb, |t| {
                let tri = self.triangles[t as usize];
                if tri.contains(&v) {
                    return;
                }
                if let Some(hit) = impact([v, tri[0], tri[1], tri[2]], vertex_triangle) {
                    found.push((t, hit));
                }
            });
            found.sort_unstable_by_key(|f| f.0);
            found.into_iter().map(|f| f.1)
        });
        let edge_hits = (0..self.edges.len()).into_par_iter().flat_map_iter(|a| {
            let ea = self.edges[a];
            let mut found = Vec::new();
            edge_grid.for_each_meeting(&edge_boxes[a], |b| {
                let eb = self.edges[b as usize];
                if b as usize <= a || eb.contains(&ea[0]) || eb.contains(&ea[1]) {
                    return;
                }
                if let Some(hit) = impact([ea[0], ea[1], eb[0], eb[1]], edge_edge) {
                    found.push((b, hit));
                }
            });
            found.sort_unstable_by_key(|f| f.0);
            found.into_iter().map(|f| f.1)
        });
        let mut hits: Vec<Impact> = vertex_hits.collect();
        hits.extend(edge_hits.collect::<Vec<_>>());
        hits
    }

    /// One pass of impulses over the collisions of the step `start -> end`
    /// (`end` is `start + dt velocities`), changing `velocities` but not
    /// `end`; how many collisions it met.
    pub(crate) fn impulse_pass(
        &self,
        start: &[[f64; 3]],
        end: &[[f64; 3]],
        velocities: &mut [[f64; 3]],
        inverse_mass: &[f64],
        delta: f64,
    ) -> usize {
        let hits = self.detect(start, end, delta);
        for hit in &hits {
            apply_impulse(hit, start, velocities, inverse_mass);
        }
        hits.len()
    }

    /// Makes the step `start -> start + dt velocities` free of collisions
    /// within `delta`, changing `velocities` (and `end` to match); `inverse_mass`
    /// is zero for pinned vertices.
    pub(crate) fn resolve(
        &self,
        start: &[[f64; 3]],
        end: &mut [[f64; 3]],
        velocities: &mut [[f64; 3]],
        inverse_mass: &[f64],
        dt: f64,
        delta: f64,
    ) -> SelfCollisionReport {
        let mut report = SelfCollisionReport::default();
        let update_end = |end: &mut [[f64; 3]], velocities: &[[f64; 3]]| {
            for (i, e) in end.iter_mut().enumerate() {
                *e = std::array::from_fn(|a| start[i][a] + dt * velocities[i][a]);
            }
        };
        for _pass in 0..16 {
            let hits = self.impulse_pass(start, end, velocities, inverse_mass, delta);
            if hits == 0 {
                return report;
            }
            report.collisions += hits;
            update_end(end, velocities);
        }
        // Impact zones: union-find over the vertices of persistent collisions.
        let mut parent: Vec<u32> = (0..start.len() as u32).collect();
        fn root(parent: &mut [u32], mut v: u32) -> u32 {
            while parent[v as usize] != v {
                parent[v as usize] = parent[parent[v as usize] as usize];
                v = parent[v as usize];
            }
            v
        }
        let mut in_zone = vec![false; start.len()];
        for pass in 0..64 {
            let hits = self.detect(start, end, delta);
            if hits.is_empty() {
                break;
            }
            report.collisions += hits.len();
            for hit in &hits {
                let first = root(&mut parent, hit.vertices[0]);
                for &v in &hit.vertices {
                    in_zone[v as usize] = true;
                    let r = root(&mut parent, v);
                    parent[r as usize] = first;
                }
            }
            let mut zones: FxHashMap<u32, Vec<u32>> = FxHashMap::default();
            for v in 0..start.len() as u32 {
                if in_zone[v as usize] {
                    zones.entry(root(&mut parent, v)).or_default().push(v);
                }
            }
            report.zones = zones.len();
            for members in zones.values() {
                if pass == 63 {
                    for &v in members {
                        velocities[v as usize] = [0.0; 3];
                    }
                } else {
                    rigidify(members, start, velocities, inverse_mass);
                }
            }
            update_end(end, velocities);
        }
        report
    }
}

/// The inelastic impulse that stops the relative normal motion of a collision.
fn apply_impulse(
    hit: &Impact,
    start: &[[f64; 3]],
    velocities: &mut [[f64; 3]],
    inverse_mass: &[f64],
) {
    let n = hit.normal;
    let mut separation = 0.0;
    let mut approach = 0.0;
    let mut denominator = 0.0;
    for k in 0..4 {
        let v = hit.vertices[k];
        if v == NONE {
            continue;
        }
        let w = hit.weights[k];
        separation += w * n.dot(&v3(start[v as usize]));
        approach += w * n.dot(&v3(velocities[v as usize]));
        denominator += w * w * inverse_mass[v as usize];
    }
    if denominator <= 0.0 {
        return;
    }
    // The normal points from the triangle (second edge) to the vertex (first
    // edge) as they were at the start of the step.
    let (n, approach) = if separation < 0.0 {
        (-n, -approach)
    } else {
        (n, approach)
    };
    if approach >= 0.0 {
        return;
    }
    let impulse = -approach / denominator;
    for k in 0..4 {
        let v = hit.vertices[k] as usize;
        let change = hit.weights[k] * impulse * inverse_mass[v];
        for a in 0..3 {
            velocities[v][a] += change * n[a];
        }
    }
}

/// Replaces the velocities of `members` by the rigid motion with their
/// linear and angular momentum (a pinned member holds the zone still).
fn rigidify(
    members: &[u32],
    start: &[[f64; 3]],
    velocities: &mut [[f64; 3]],
    inverse_mass: &[f64],
) {
    if members.iter().any(|&v| inverse_mass[v as usize] == 0.0) {
        for &v in members {
            velocities[v as usize] = [0.0; 3];
        }
        return;
    }
    let mut mass = 0.0;
    let mut centre = Vector3::zeros();
    let mut momentum = Vector3::zeros();
    for &v in members {
        let m = 1.0 / inverse_mass[v as usize];
        mass += m;
        centre += m * v3(start[v as usize]);
        momentum += m * v3(velocities[v as usize]);
    }
    centre /= mass;
    let linear = momentum / mass;
    let mut angular = Vector3::zeros();
    let mut inertia = Matrix3::zeros();
    for &v in members {
        let m = 1.0 / inverse_mass[v as usize];
        let r = v3(start[v as usize]) - centre;
        angular += m * r.cross(&(v3(velocities[v as usize]) - linear));
        inertia += m * (Matrix3::identity() * r.norm_squared() - r * r.transpose());
    }
    let omega = inertia
        .try_inverse()
        .map_or_else(Vector3::zeros, |inverse| inverse * angular);
    for &v in members {
        let r = v3(start[v as usize]) - centre;
        velocities[v as usize] = (linear + omega.cross(&r)).into();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The spatial hash finds every pair of meeting boxes exactly once, as a
    /// test of every pair does, with boxes of many sizes, some spanning
    /// many cells and some in cells far apart that share a bucket.
    #[test]
    fn the_box_grid_finds_each_meeting_box_once() {
        // A small linear congruential generator keeps the test deterministic.
        let mut state = 12345u64;
        let mut uniform = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let boxes: Vec<Aabb> = (0..400)
            .map(|_| {
                let lo: [f64; 3] = std::array::from_fn(|_| 4.0 * uniform() - 2.0);
                let size = 0.02 + 0.5 * uniform() * uniform();
                (lo, lo.map(|p| p + size))
            })
            .collect();
        let grid = BoxGrid::new(&boxes, 0.1);
        for query in &boxes {
            let mut found = Vec::new();
            grid.for_each_meeting(query, |m| found.push(m));
            found.sort_unstable();
            let expected: Vec<u32> = (0..boxes.len() as u32)
                .filter(|&m| boxes_meet(query, &boxes[m as usize]))
                .collect();
            assert_eq!(found, expected);
        }
    }

    /// The closest features of a vertex over a triangle's face, edge and
    /// corner, and of two crossing and two parallel edges, by hand.
    #[test]
    fn closest_points_have_the_weights_of_the_nearest_features() {
        let (a, b, c) = (Vector3::zeros(), Vector3::x(), Vector3::z());
        let above = Vector3::new(0.25, 1.0, 0.25);
        let w = closest_on_triangle(&above, &a, &b, &c);
        assert!((w[0] - 0.5).abs() < 1e-12 && (w[1] - 0.25).abs() < 1e-12);
        let past_edge = Vector3::new(0.5, 0.3, -1.0);
        let w = closest_on_triangle(&past_edge, &a, &b, &c);
        assert!((w[0] - 0.5).abs() < 1e-12 && (w[1] - 0.5).abs() < 1e-12 && w[2] == 0.0);
        let beyond = Vector3::new(-1.0, 0.0, -1.0);
        assert_eq!(closest_on_triangle(&beyond, &a, &b, &c), [1.0, 0.0, 0.0]);
        // Crossing edges: the x axis from -1 to 1 and, a unit above, the z axis.
        let (p0, p1) = (Vector3::new(-1.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0));
        let (q0, q1) = (Vector3::new(0.0, 1.0, -1.0), Vector3::new(0.0, 1.0, 3.0));
        let (s, u) = closest_on_segments(&p0, &p1, &q0, &q1);
        assert!(
            (s - 0.5).abs() < 1e-12 && (u - 0.25).abs() < 1e-12,
            "{s} {u}"
        );
        // Parallel edges, the second past the first's end: its end and the start.
        let (r0, r1) = (Vector3::new(2.0, 1.0, 0.0), Vector3::new(3.0, 1.0, 0.0));
        let (s, u) = closest_on_segments(&p0, &p1, &r0, &r1);
        assert!((s - 1.0).abs() < 1e-12 && u.abs() < 1e-12, "{s} {u}");
    }

    #[test]
    fn cubic_roots_are_found_in_the_unit_interval() {
        // (t - 0.2)(t - 0.5)(t - 0.9)
        let f = [0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0].map(|t: f64| (t - 0.2) * (t - 0.5) * (t - 0.9));
        let roots = roots_in_unit_interval(f);
        let roots = roots.as_slice();
        assert_eq!(roots.len(), 3, "{roots:?}");
        for (r, want) in roots.iter().zip([0.2, 0.5, 0.9]) {
            assert!((r - want).abs() < 1e-12, "{r} vs {want}");
        }
    }

    /// A vertex thrown through a fixed triangle is stopped at it.
    #[test]
    fn a_vertex_does_not_pass_through_a_triangle() {
        let mut sheet = SelfCollision::new(&[[1, 2, 3]]);
        // Vertex 0 stands for a vertex of the sheet's other triangles.
        sheet.vertices.insert(0, 0);
        let start = [
            [0.2, 0.5, 0.2],
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let mut velocities = [[0.0, -10.0, 0.0], [0.0; 3], [0.0; 3], [0.0; 3]];
        let dt = 0.1;
        let mut end: Vec<[f64; 3]> = (0..4)
            .map(|i| std::array::from_fn(|a| start[i][a] + dt * velocities[i][a]))
            .collect();
        let report = sheet.resolve(
            &start,
            &mut end,
            &mut velocities,
            &[1.0, 0.0, 0.0, 0.0],
            dt,
            1e-3,
        );
        assert!(report.collisions > 0);
        assert!(end[0][1] > 0.0, "the vertex went through: {:?}", end[0]);
    }
}
