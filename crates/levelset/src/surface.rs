//! The zero set of a level set as a closed, consistently oriented triangle mesh
//! (3D) or closed polylines (2D).
//!
//! Marching tetrahedra (Doi and Koide 1991) on Kuhn's triangulation of the cubes
//! between cell centres, the 2D analogue being marching triangles: `phi` is linear
//! in each simplex, so the surface is exact for that interpolant, and since
//! neighbouring cubes split their shared faces the same way the pieces meet edge
//! to edge. Crossing points are shared through the grid edge they lie on, so the
//! result is one welded surface, not a soup. The grid is padded by one sample per
//! side whose value mirrors the boundary cell's (`|phi|`), which closes the
//! surface on the domain's walls. Triangles are wound counter-clockwise seen from
//! outside (`phi > 0`): their normals point out of the region `phi < 0`.

use crate::measure::{KUHN_TETRAHEDRA, SQUARE_TRIANGLES};
use crate::{Array, Grid};
use std::collections::HashMap;

/// A triangle mesh.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriangleMesh {
    /// Vertex positions, m.
    pub vertices: Vec<[f64; 3]>,
    /// Vertex indices, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

/// Closed polylines in 2D.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Polylines {
    /// Vertex positions, m.
    pub vertices: Vec<[f64; 2]>,
    /// Segments, with the region `phi < 0` on their left.
    pub segments: Vec<[u32; 2]>,
}

/// Values of the padded sample grid: the cell values inside, `|phi|` of the
/// nearest cell outside (never exactly zero, so no crossing sits on a sample).
struct Padded<'a, const D: usize> {
    phi: &'a Array<f32, D>,
    grid: &'a Grid<D>,
    floor: f64,
}

impl<const D: usize> Padded<'_, D> {
    /// Value and position of padded sample `p` (each index in `0..=n + 1`).
    fn sample(&self, p: [usize; D]) -> (f64, [f64; D]) {
        let shape = self.phi.shape();
        let mut outside = false;
        let index: [usize; D] = std::array::from_fn(|a| {
            if p[a] == 0 || p[a] > shape[a] {
                outside = true;
            }
            p[a].clamp(1, shape[a]) - 1
        });
        let mut value = f64::from(self.phi[index]);
        if outside {
            value = value.abs();
        }
        if value.abs() < self.floor {
            value = self.floor;
        }
        let lower = self.grid.lower();
        let position = std::array::from_fn(|a| lower[a] + (p[a] as f64 - 0.5) * self.grid.dx());
        (value, position)
    }

    fn linear(&self, p: [usize; D]) -> u64 {
        let shape = self.phi.shape();
        let mut id = 0u64;
        for a in 0..D {
            id = id * (shape[a] as u64 + 2) + p[a] as u64;
        }
        id
    }
}

/// A padded sample's index and its (value, position).
type Sample<const D: usize> = ([usize; D], (f64, [f64; D]));

fn crossing<const D: usize>(a: (f64, [f64; D]), b: (f64, [f64; D])) -> [f64; D] {
    let t = a.0 / (a.0 - b.0);
    std::array::from_fn(|k| a.1[k] + t * (b.1[k] - a.1[k]))
}

/// The zero set of the 3D level set `phi`.
pub fn mesh_zero_set(phi: &Array<f32, 3>, grid: &Grid<3>) -> TriangleMesh {
    let padded = Padded {
        phi,
        grid,
        floor: 1e-6 * grid.dx(),
    };
    let shape = phi.shape();
    let mut mesh = TriangleMesh::default();
    let mut edges: HashMap<(u64, u64), u32> = HashMap::new();
    let mut vertex = |a: ([usize; 3], (f64, [f64; 3])),
                      b: ([usize; 3], (f64, [f64; 3])),
                      mesh: &mut TriangleMesh|
     -> u32 {
        let (ka, kb) = (padded.linear(a.0), padded.linear(b.0));
        let key = if ka < kb { (ka, kb) } else { (kb, ka) };
        *edges.entry(key).or_insert_with(|| {
            mesh.vertices.push(crossing(a.1, b.1));
            (mesh.vertices.len() - 1) as u32
        })
    };
    for i in 0..=shape[0] {
        for j in 0..=shape[1] {
            for k in 0..=shape[2] {
                let corner = |c: usize| [i + (c & 1), j + (c >> 1 & 1), k + (c >> 2 & 1)];
                let samples: Vec<Sample<3>> = (0..8)
                    .map(|c| (corner(c), padded.sample(corner(c))))
                    .collect();
                let negative = samples.iter().filter(|s| s.1.0 < 0.0).count();
                if negative == 0 || negative == 8 {
                    continue;
                }
                for tet in KUHN_TETRAHEDRA {
                    let v: [Sample<3>; 4] = tet.map(|c| samples[c]);
                    let inside: Vec<usize> = (0..4).filter(|&n| v[n].1.0 < 0.0).collect();
                    let outside: Vec<usize> = (0..4).filter(|&n| v[n].1.0 >= 0.0).collect();
                    let polygon: Vec<u32> = match inside.len() {
                        1 => outside
                            .iter()
                            .map(|&o| vertex(v[inside[0]], v[o], &mut mesh))
                            .collect(),
                        3 => inside
                            .iter()
                            .map(|&n| vertex(v[n], v[outside[0]], &mut mesh))
                            .collect(),
                        2 => {
                            let (a, b) = (inside[0], inside[1]);
                            let (c, d) = (outside[0], outside[1]);
                            vec![
                                vertex(v[a], v[c], &mut mesh),
                                vertex(v[a], v[d], &mut mesh),
                                vertex(v[b], v[d], &mut mesh),
                                vertex(v[b], v[c], &mut mesh),
                            ]
                        }
                        _ => continue,
                    };
                    // Orient each triangle so its normal points from the inside
                    // corners toward the outside ones.
                    let mean = |set: &[usize]| -> [f64; 3] {
                        let mut m = [0.0; 3];
                        for &n in set {
                            for a in 0..3 {
                                m[a] += v[n].1.1[a] / set.len() as f64;
                            }
                        }
                        m
                    };
                    let (mi, mo) = (mean(&inside), mean(&outside));
                    let out: [f64; 3] = std::array::from_fn(|a| mo[a] - mi[a]);
                    for t in 1..polygon.len() - 1 {
                        let mut tri = [polygon[0], polygon[t], polygon[t + 1]];
                        let p = tri.map(|q| mesh.vertices[q as usize]);
                        let e1: [f64; 3] = std::array::from_fn(|a| p[1][a] - p[0][a]);
                        let e2: [f64; 3] = std::array::from_fn(|a| p[2][a] - p[0][a]);
                        let normal = [
                            e1[1] * e2[2] - e1[2] * e2[1],
                            e1[2] * e2[0] - e1[0] * e2[2],
                            e1[0] * e2[1] - e1[1] * e2[0],
                        ];
                        if normal.iter().zip(&out).map(|(x, y)| x * y).sum::<f64>() < 0.0 {
                            tri.swap(1, 2);
                        }
                        mesh.triangles.push(tri);
                    }
                }
            }
        }
    }
    mesh
}

/// The zero set of the 2D level set `phi`.
pub fn contour_zero_set(phi: &Array<f32, 2>, grid: &Grid<2>) -> Polylines {
    let padded = Padded {
        phi,
        grid,
        floor: 1e-6 * grid.dx(),
    };
    let shape = phi.shape();
    let mut lines = Polylines::default();
    let mut edges: HashMap<(u64, u64), u32> = HashMap::new();
    let mut vertex = |a: ([usize; 2], (f64, [f64; 2])),
                      b: ([usize; 2], (f64, [f64; 2])),
                      lines: &mut Polylines|
     -> u32 {
        let (ka, kb) = (padded.linear(a.0), padded.linear(b.0));
        let key = if ka < kb { (ka, kb) } else { (kb, ka) };
        *edges.entry(key).or_insert_with(|| {
            lines.vertices.push(crossing(a.1, b.1));
            (lines.vertices.len() - 1) as u32
        })
    };
    for i in 0..=shape[0] {
        for j in 0..=shape[1] {
            let corner = |c: usize| [i + (c & 1), j + (c >> 1 & 1)];
            let samples: Vec<Sample<2>> = (0..4)
                .map(|c| (corner(c), padded.sample(corner(c))))
                .collect();
            let negative = samples.iter().filter(|s| s.1.0 < 0.0).count();
            if negative == 0 || negative == 4 {
                continue;
            }
            for tri in SQUARE_TRIANGLES {
                let v = tri.map(|c| samples[c]);
                let inside: Vec<usize> = (0..3).filter(|&n| v[n].1.0 < 0.0).collect();
                let outside: Vec<usize> = (0..3).filter(|&n| v[n].1.0 >= 0.0).collect();
                let mut segment = match inside.len() {
                    1 => [
                        vertex(v[inside[0]], v[outside[0]], &mut lines),
                        vertex(v[inside[0]], v[outside[1]], &mut lines),
                    ],
                    2 => [
                        vertex(v[inside[0]], v[outside[0]], &mut lines),
                        vertex(v[inside[1]], v[outside[0]], &mut lines),
                    ],
                    _ => continue,
                };
                // The inside must lie on the segment's left.
                let (p, q) = (
                    lines.vertices[segment[0] as usize],
                    lines.vertices[segment[1] as usize],
                );
                let m: [f64; 2] = std::array::from_fn(|a| {
                    inside.iter().map(|&n| v[n].1.1[a]).sum::<f64>() / inside.len() as f64
                });
                let side = (q[0] - p[0]) * (m[1] - p[1]) - (q[1] - p[1]) * (m[0] - p[0]);
                if side < 0.0 {
                    segment.swap(0, 1);
                }
                lines.segments.push(segment);
            }
        }
    }
    lines
}

impl TriangleMesh {
    /// The volume enclosed (divergence theorem; positive for an outward mesh).
    pub fn volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.vertices[i as usize]);
                (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                    + a[2] * (b[0] * c[1] - b[1] * c[0]))
                    / 6.0
            })
            .sum()
    }
}

impl Polylines {
    /// The area enclosed (shoelace; positive when the inside is on the left).
    pub fn area(&self) -> f64 {
        self.segments
            .iter()
            .map(|s| {
                let (p, q) = (self.vertices[s[0] as usize], self.vertices[s[1] as usize]);
                0.5 * (p[0] * q[1] - q[0] * p[1])
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::TriangleMeshShape;

    fn closed_and_oriented(mesh: &TriangleMesh) -> bool {
        let triangles: Vec<[usize; 3]> = mesh
            .triangles
            .iter()
            .map(|t| t.map(|i| i as usize))
            .collect();
        TriangleMeshShape::new(&mesh.vertices, &triangles).is_ok()
    }

    #[test]
    fn a_sphere_meshes_closed_outward_and_with_the_right_volume() {
        let grid = Grid::new([0.0; 3], [1.0; 3], [40; 3]).unwrap();
        let phi = Array::from_fn_par(grid.cells(), |i| {
            let p = grid.cell_center(i);
            (p.iter().map(|v| (v - 0.5).powi(2)).sum::<f64>().sqrt() - 0.3) as f32
        });
        let mesh = mesh_zero_set(&phi, &grid);
        assert!(closed_and_oriented(&mesh));
        let exact = 4.0 / 3.0 * std::f64::consts::PI * 0.027;
        assert!(
            (mesh.volume() - exact).abs() < 0.01 * exact,
            "volume {}",
            mesh.volume()
        );
        // The same volume the sub-cell measure gives: both are the linear interpolant's.
        assert!((mesh.volume() - crate::measure::negative_measure(&phi, &grid)).abs() < 1e-9);
    }

    #[test]
    fn a_torus_has_genus_one_and_liquid_on_a_wall_closes_there() {
        let grid = Grid::new([0.0; 3], [1.0, 0.5, 1.0], [32, 16, 32]).unwrap();
        let phi = Array::from_fn_par(grid.cells(), |i| {
            let [x, y, z] = grid.cell_center(i);
            let ring = ((x - 0.5).powi(2) + (z - 0.5).powi(2)).sqrt() - 0.3;
            ((ring * ring + (y - 0.25).powi(2)).sqrt() - 0.1) as f32
        });
        let mesh = mesh_zero_set(&phi, &grid);
        assert!(closed_and_oriented(&mesh));
        let edges = mesh.triangles.len() * 3 / 2;
        let euler = mesh.vertices.len() as i64 - edges as i64 + mesh.triangles.len() as i64;
        assert_eq!(euler, 0, "V - E + F of a torus");
        // A pool on the floor: closed, its bottom on the wall y = 0.
        let pool = Array::from_fn_par(grid.cells(), |i| (grid.cell_center(i)[1] - 0.2) as f32);
        let mesh = mesh_zero_set(&pool, &grid);
        assert!(closed_and_oriented(&mesh));
        let lowest = mesh
            .vertices
            .iter()
            .map(|v| v[1])
            .fold(f64::INFINITY, f64::min);
        assert!(
            lowest.abs() < 1e-9,
            "the bottom sits on the wall, at {lowest}"
        );
        assert!(
            (mesh.volume() - 1.0 * 0.2 * 1.0).abs() < 1e-6 + 0.05,
            "pool volume {}",
            mesh.volume()
        );
    }

    #[test]
    fn a_circle_contours_into_a_closed_loop_with_the_right_area() {
        let grid = Grid::new([0.0; 2], [1.0; 2], [64; 2]).unwrap();
        let phi = Array::from_fn_par(grid.cells(), |i| {
            let [x, y] = grid.cell_center(i);
            (((x - 0.5).powi(2) + (y - 0.5).powi(2)).sqrt() - 0.3) as f32
        });
        let lines = contour_zero_set(&phi, &grid);
        // Every vertex starts one segment and ends one: closed loops.
        let mut starts = vec![0; lines.vertices.len()];
        let mut ends = vec![0; lines.vertices.len()];
        for s in &lines.segments {
            starts[s[0] as usize] += 1;
            ends[s[1] as usize] += 1;
        }
        assert!(starts.iter().zip(&ends).all(|(a, b)| *a == 1 && *b == 1));
        let exact = std::f64::consts::PI * 0.09;
        assert!((lines.area() - exact).abs() < 0.005 * exact);
    }
}
