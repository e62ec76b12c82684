//! Closed triangle meshes as implicit shapes, through parry.

use super::{Aabb, SignedDistance};
use parry3d_f64::math::Vector;
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::{TriMesh, TriMeshFlags};
use std::collections::HashMap;
use thiserror::Error;

/// Why a triangle mesh cannot bound a volume.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum MeshError {
    /// No triangles were given.
    #[error("the mesh has no triangles")]
    Empty,
    /// A vertex coordinate is NaN or infinite.
    #[error("vertex {0} has a coordinate that is not a finite number")]
    NonFiniteVertex(usize),
    /// A triangle refers to a vertex that does not exist.
    #[error(
        "triangle {triangle} refers to vertex {vertex}, but the mesh has {vertex_count} vertices"
    )]
    IndexOutOfRange {
        /// The triangle.
        triangle: usize,
        /// The index it holds.
        vertex: usize,
        /// How many vertices there are.
        vertex_count: usize,
    },
    /// A triangle has zero area.
    #[error(
        "{0} triangles have zero area (the first is triangle {1}); remove degenerate triangles"
    )]
    Degenerate(usize, usize),
    /// Some edges bound only one triangle: the mesh has holes.
    #[error(
        "the mesh is not closed: {count} edges belong to a single triangle \
         (for example the edge between vertices {example:?}); fill its holes to use it as a volume"
    )]
    Open {
        /// Boundary edges.
        count: usize,
        /// One of them.
        example: [usize; 2],
    },
    /// Some edges bound more than two triangles, or neighbours disagree on orientation.
    #[error(
        "the mesh is not a consistently oriented closed surface: {count} edges are shared by \
         more than two triangles or by two triangles that traverse them the same way \
         (for example the edge between vertices {example:?})"
    )]
    NotManifold {
        /// Offending edges.
        count: usize,
        /// One of them.
        example: [usize; 2],
    },
    /// Triangles pass through one another.
    #[error(
        "the mesh intersects itself: {count} pairs of triangles cross (for example triangles \
         {example:?}); a volume needs a surface that does not pass through itself"
    )]
    SelfIntersecting {
        /// Crossing pairs found.
        count: usize,
        /// One of them (indices into the triangles given).
        example: [usize; 2],
    },
    /// parry refused the mesh.
    #[error("the collision library refused the mesh: {0}")]
    Collision(String),
}

/// A closed, consistently oriented triangle mesh seen as a solid.
///
/// The signed distance is `+-|x - closest point|`, the sign from parry's
/// pseudo-normal inside test (Baerentzen and Aanaes 2005), which is exact for closed
/// oriented meshes.
#[derive(Debug)]
pub struct TriangleMeshShape {
    mesh: TriMesh,
    bounds: Aabb<3>,
    volume: f64,
}

impl TriangleMeshShape {
    /// Validates and wraps a mesh given by vertex positions and triangles.
    ///
    /// Vertices at exactly the same position are merged first (files often split
    /// them at texture seams). The mesh must then be closed and each edge must be
    /// shared by exactly two triangles that traverse it in opposite directions. An
    /// inward-oriented mesh (negative enclosed volume) is flipped.
    pub fn new(vertices: &[[f64; 3]], triangles: &[[usize; 3]]) -> Result<Self, MeshError> {
        if triangles.is_empty() {
            return Err(MeshError::Empty);
        }
        if let Some(bad) = vertices
            .iter()
            .position(|v| v.iter().any(|c| !c.is_finite()))
        {
            return Err(MeshError::NonFiniteVertex(bad));
        }
        for (t, tri) in triangles.iter().enumerate() {
            if let Some(&vertex) = tri.iter().find(|&&v| v >= vertices.len()) {
                return Err(MeshError::IndexOutOfRange {
                    triangle: t,
                    vertex,
                    vertex_count: vertices.len(),
                });
            }
        }
        let (positions, mut tris, original) = merge_coincident(vertices, triangles);
        let degenerate: Vec<usize> = tris
            .iter()
            .enumerate()
            .filter(|(_, t)| triangle_area2(&positions, t) == 0.0)
            .map(|(i, _)| i)
            .collect();
        if let Some(&first) = degenerate.first() {
            return Err(MeshError::Degenerate(degenerate.len(), first));
        }
        check_closed_and_oriented(&tris, &original)?;
        check_not_self_intersecting(&positions, &tris)?;
        let mut volume = enclosed_volume(&positions, &tris);
        if volume < 0.0 {
            for t in &mut tris {
                t.swap(1, 2);
            }
            volume = -volume;
        }
        let mut bounds = Aabb {
            min: [f64::INFINITY; 3],
            max: [f64::NEG_INFINITY; 3],
        };
        for p in &positions {
            bounds = bounds.union(&Aabb { min: *p, max: *p });
        }
        let points: Vec<Vector> = positions
            .iter()
            .map(|p| Vector::new(p[0], p[1], p[2]))
            .collect();
        let indices: Vec<[u32; 3]> = tris
            .iter()
            .map(|t| [t[0] as u32, t[1] as u32, t[2] as u32])
            .collect();
        let mesh = TriMesh::with_flags(points, indices, TriMeshFlags::ORIENTED)
            .map_err(|e| MeshError::Collision(e.to_string()))?;
        Ok(Self {
            mesh,
            bounds,
            volume,
        })
    }

    /// The enclosed volume (divergence theorem).
    pub fn volume(&self) -> f64 {
        self.volume
    }
}

/// Merges vertices at exactly the same position. Returns the distinct positions,
/// the triangles renumbered, and for each distinct vertex the first of the caller's
/// indices that maps to it (for error messages in the caller's numbering).
fn merge_coincident(
    vertices: &[[f64; 3]],
    triangles: &[[usize; 3]],
) -> (Vec<[f64; 3]>, Vec<[usize; 3]>, Vec<usize>) {
    let mut by_position: HashMap<[u64; 3], usize> = HashMap::with_capacity(vertices.len());
    let mut remap = Vec::with_capacity(vertices.len());
    let mut original = Vec::new();
    for (i, v) in vertices.iter().enumerate() {
        // Adding +0.0 turns -0.0 into +0.0: they are the same point.
        let key = v.map(|c| (c + 0.0).to_bits());
        let next = by_position.len();
        let id = *by_position.entry(key).or_insert(next);
        if id == original.len() {
            original.push(i);
        }
        remap.push(id);
    }
    let positions = original.iter().map(|&i| vertices[i]).collect();
    let tris = triangles.iter().map(|t| t.map(|v| remap[v])).collect();
    (positions, tris, original)
}

fn triangle_area2(p: &[[f64; 3]], t: &[usize; 3]) -> f64 {
    let e1: [f64; 3] = std::array::from_fn(|i| p[t[1]][i] - p[t[0]][i]);
    let e2: [f64; 3] = std::array::from_fn(|i| p[t[2]][i] - p[t[0]][i]);
    let c = cross(e1, e2);
    c.iter().map(|x| x * x).sum()
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Every directed edge must appear once and its reverse once.
fn check_closed_and_oriented(tris: &[[usize; 3]], original: &[usize]) -> Result<(), MeshError> {
    let mut directed: HashMap<(usize, usize), u32> = HashMap::with_capacity(3 * tris.len());
    for t in tris {
        for e in 0..3 {
            *directed.entry((t[e], t[(e + 1) % 3])).or_insert(0) += 1;
        }
    }
    let name = |a: usize, b: usize| [original[a], original[b]];
    let mut open = (0, [0, 0]);
    let mut bad = (0, [0, 0]);
    for (&(a, b), &count) in &directed {
        let reverse = directed.get(&(b, a)).copied().unwrap_or(0);
        if count > 1 || reverse > 1 {
            bad.0 += 1;
            bad.1 = name(a, b);
        } else if reverse == 0 {
            // Traversed once, and never the other way: a boundary edge.
            open.0 += 1;
            open.1 = name(a, b);
        }
    }
    if bad.0 > 0 {
        return Err(MeshError::NotManifold {
            count: bad.0,
            example: bad.1,
        });
    }
    if open.0 > 0 {
        return Err(MeshError::Open {
            count: open.0,
            example: open.1,
        });
    }
    Ok(())
}

/// Fails if two triangles cross: an edge of one passes strictly through the
/// interior of the other (touching along shared edges and vertices is allowed).
/// Candidate pairs come from a uniform grid over the triangles' boxes.
fn check_not_self_intersecting(p: &[[f64; 3]], tris: &[[usize; 3]]) -> Result<(), MeshError> {
    let boxes: Vec<([f64; 3], [f64; 3])> = tris
        .iter()
        .map(|t| {
            let mut lo = [f64::INFINITY; 3];
            let mut hi = [f64::NEG_INFINITY; 3];
            for &v in t {
                for a in 0..3 {
                    lo[a] = lo[a].min(p[v][a]);
                    hi[a] = hi[a].max(p[v][a]);
                }
            }
            (lo, hi)
        })
        .collect();
    let mean: f64 = boxes
        .iter()
        .map(|(lo, hi)| (0..3).map(|a| hi[a] - lo[a]).fold(0.0, f64::max))
        .sum::<f64>()
        / boxes.len() as f64;
    let cell = (2.0 * mean).max(f64::MIN_POSITIVE);
    let key = |x: f64| (x / cell).floor() as i64;
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
    for (t, (lo, hi)) in boxes.iter().enumerate() {
        let (a, b) = (lo.map(key), hi.map(key));
        for i in a[0]..=b[0] {
            for j in a[1]..=b[1] {
                for k in a[2]..=b[2] {
                    grid.entry([i, j, k]).or_default().push(t as u32);
                }
            }
        }
    }
    let overlap = |s: usize, t: usize| {
        let ((l1, h1), (l2, h2)) = (boxes[s], boxes[t]);
        (0..3).all(|a| l1[a] <= h2[a] && l2[a] <= h1[a])
    };
    let mut count = 0;
    let mut example = [0, 0];
    for (cell_key, members) in &grid {
        for (x, &s) in members.iter().enumerate() {
            for &t in &members[x + 1..] {
                let (s, t) = (s as usize, t as usize);
                if !overlap(s, t) {
                    continue;
                }
                // Test each pair once: in the cell holding the lower corner of
                // the overlap of their boxes.
                let corner: [i64; 3] =
                    std::array::from_fn(|a| key(boxes[s].0[a].max(boxes[t].0[a])));
                if corner != *cell_key {
                    continue;
                }
                if triangles_cross(p, &tris[s], &tris[t]) {
                    if count == 0 {
                        example = [s.min(t), s.max(t)];
                    }
                    count += 1;
                }
            }
        }
    }
    if count > 0 {
        return Err(MeshError::SelfIntersecting { count, example });
    }
    Ok(())
}

fn orient3(a: [f64; 3], b: [f64; 3], c: [f64; 3], d: [f64; 3]) -> f64 {
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let w = [d[0] - a[0], d[1] - a[1], d[2] - a[2]];
    let n = cross(u, v);
    n[0] * w[0] + n[1] * w[1] + n[2] * w[2]
}

/// Whether segment `q r` passes strictly through the interior of triangle `t`.
fn segment_crosses(q: [f64; 3], r: [f64; 3], t: [[f64; 3]; 3]) -> bool {
    let (sq, sr) = (orient3(t[0], t[1], t[2], q), orient3(t[0], t[1], t[2], r));
    if sq * sr >= 0.0 {
        return false;
    }
    let s0 = orient3(q, r, t[0], t[1]);
    let s1 = orient3(q, r, t[1], t[2]);
    let s2 = orient3(q, r, t[2], t[0]);
    (s0 > 0.0 && s1 > 0.0 && s2 > 0.0) || (s0 < 0.0 && s1 < 0.0 && s2 < 0.0)
}

fn triangles_cross(p: &[[f64; 3]], a: &[usize; 3], b: &[usize; 3]) -> bool {
    let ta = a.map(|v| p[v]);
    let tb = b.map(|v| p[v]);
    (0..3).any(|k| {
        let (i, j) = (a[k], a[(k + 1) % 3]);
        !b.contains(&i) && !b.contains(&j) && segment_crosses(p[i], p[j], tb)
    }) || (0..3).any(|k| {
        let (i, j) = (b[k], b[(k + 1) % 3]);
        !a.contains(&i) && !a.contains(&j) && segment_crosses(p[i], p[j], ta)
    })
}

fn enclosed_volume(p: &[[f64; 3]], tris: &[[usize; 3]]) -> f64 {
    tris.iter()
        .map(|t| {
            let c = cross(p[t[1]], p[t[2]]);
            (0..3).map(|i| p[t[0]][i] * c[i]).sum::<f64>() / 6.0
        })
        .sum()
}

impl SignedDistance<3> for TriangleMeshShape {
    fn signed_distance(&self, p: [f64; 3]) -> f64 {
        let point = Vector::new(p[0], p[1], p[2]);
        let projection = self.mesh.project_local_point(point, false);
        let distance = (projection.point - point).length();
        if projection.is_inside {
            -distance
        } else {
            distance
        }
    }

    fn bounds(&self) -> Aabb<3> {
        self.bounds
    }

    fn contains(&self, p: [f64; 3]) -> bool {
        self.bounds.contains(p) && self.signed_distance(p) <= 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The unit cube as 12 outward-oriented triangles.
    fn cube() -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
        let v = (0..8)
            .map(|i| [(i & 1) as f64, (i >> 1 & 1) as f64, (i >> 2 & 1) as f64])
            .collect();
        let t = vec![
            [0, 2, 1],
            [1, 2, 3],
            [4, 5, 6],
            [5, 7, 6],
            [0, 1, 4],
            [1, 5, 4],
            [2, 6, 3],
            [3, 6, 7],
            [0, 4, 2],
            [2, 4, 6],
            [1, 3, 5],
            [3, 7, 5],
        ];
        (v, t)
    }

    #[test]
    fn cube_distance_and_volume() {
        let (v, t) = cube();
        let s = TriangleMeshShape::new(&v, &t).unwrap();
        assert!((s.volume() - 1.0).abs() < 1e-12);
        assert!((s.signed_distance([0.5, 0.5, 0.5]) + 0.5).abs() < 1e-9);
        assert!((s.signed_distance([0.5, 0.2, 0.5]) + 0.2).abs() < 1e-9);
        assert!((s.signed_distance([2.0, 0.5, 0.5]) - 1.0).abs() < 1e-9);
        assert!(!s.contains([1.5, 0.5, 0.5]));
    }

    #[test]
    fn inward_cube_is_flipped() {
        let (v, mut t) = cube();
        for tri in &mut t {
            tri.swap(0, 1);
        }
        let s = TriangleMeshShape::new(&v, &t).unwrap();
        assert!(s.signed_distance([0.5, 0.5, 0.5]) < 0.0);
    }

    #[test]
    fn open_and_misoriented_meshes_are_refused() {
        let (v, t) = cube();
        let open = &t[..11];
        assert!(matches!(
            TriangleMeshShape::new(&v, open),
            Err(MeshError::Open { count: 3, .. })
        ));
        let mut flipped_one = t.clone();
        flipped_one[0].swap(0, 1);
        assert!(matches!(
            TriangleMeshShape::new(&v, &flipped_one),
            Err(MeshError::NotManifold { .. })
        ));
        assert!(matches!(
            TriangleMeshShape::new(&v, &[[0, 1, 9]]),
            Err(MeshError::IndexOutOfRange { vertex: 9, .. })
        ));
    }

    /// Two cubes that overlap, given as one closed mesh, pass through each other.
    #[test]
    fn self_intersecting_meshes_are_refused() {
        let (v, t) = cube();
        let mut vertices = v.clone();
        let mut triangles = t.clone();
        let offset = vertices.len();
        vertices.extend(v.iter().map(|p| [p[0] + 0.5, p[1] + 0.3, p[2] + 0.2]));
        triangles.extend(t.iter().map(|tri| tri.map(|i| i + offset)));
        match TriangleMeshShape::new(&vertices, &triangles) {
            Err(MeshError::SelfIntersecting { count, .. }) => assert!(count > 0),
            other => panic!("expected a self-intersection, got {other:?}"),
        }
        // Apart, the same two cubes are fine.
        let apart: Vec<[f64; 3]> = v
            .iter()
            .copied()
            .chain(v.iter().map(|p| [p[0] + 3.0, p[1], p[2]]))
            .collect();
        assert!(TriangleMeshShape::new(&apart, &triangles).is_ok());
    }

    #[test]
    fn seams_are_merged_by_position() {
        let (mut v, mut t) = cube();
        // Split vertex 7 into a copy used by one triangle, as a UV seam would.
        v.push(v[7]);
        t[11] = [3, 8, 5];
        assert!(TriangleMeshShape::new(&v, &t).is_ok());
    }
}
