//! The boundary embedded in the mesh: the zero isocontour of the vertex level set
//! (negative inside the material), by marching triangles (2D) and marching
//! tetrahedra (3D).
//!
//! The level set is linear in each element, so the boundary is a polygon in each
//! element, with vertices on the element edges whose ends differ in sign. Those
//! vertices are shared by all elements around the edge; as the mesh conforms, the
//! boundary is closed. A value of exactly zero counts as outside.

use crate::RedGreenMesh;
use crate::simplex::simplex_measure;
use rustc_hash::FxHashMap;

/// Whether level set value `phi` is inside the material.
#[inline]
pub fn inside(phi: f64) -> bool {
    phi < 0.0
}

/// Whether simplex `s` holds material (some vertex inside); elements wholly
/// outside are not simulated.
pub fn is_material<const D: usize>(phi: &[f64], s: &[u32; 4]) -> bool {
    s[..=D].iter().any(|&v| inside(phi[v as usize]))
}

/// Ids of the elements of `mesh` that hold material.
pub fn material_elements<const D: usize>(mesh: &RedGreenMesh<D>) -> Vec<u32> {
    let phi = mesh.phi();
    (0..mesh.elements().len() as u32)
        .filter(|&e| is_material::<D>(phi, &mesh.elements()[e as usize]))
        .collect()
}

/// A vertex of the embedded boundary, on the mesh edge `ends`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceVertex {
    /// The mesh vertices at the ends of its edge (inside end first).
    pub ends: [u32; 2],
    /// Its place on the edge: `x = (1 - t) x_ends[0] + t x_ends[1]`.
    pub t: f64,
    /// An element holding the edge, to embed the vertex in.
    pub element: u32,
}

impl SurfaceVertex {
    /// Its position from the positions of the mesh vertices (material or world:
    /// the vertex follows the deforming mesh).
    pub fn position<const D: usize>(&self, positions: &[[f64; D]]) -> [f64; D] {
        let a = positions[self.ends[0] as usize];
        let b = positions[self.ends[1] as usize];
        std::array::from_fn(|d| (1.0 - self.t) * a[d] + self.t * b[d])
    }

    /// Its barycentric weights in `element` (first `D + 1` used).
    pub fn weights<const D: usize>(&self, element: &[u32; 4]) -> [f64; 4] {
        let mut w = [0.0; 4];
        for k in 0..=D {
            if element[k] == self.ends[0] {
                w[k] += 1.0 - self.t;
            }
            if element[k] == self.ends[1] {
                w[k] += self.t;
            }
        }
        w
    }
}

/// The boundary: triangles (3D) or segments (2D) over shared surface vertices,
/// oriented with the normal pointing out of the material (counter-clockwise seen
/// from outside in 3D; the material to the left of each segment in 2D).
#[derive(Clone, Debug, Default)]
pub struct EmbeddedBoundary<const D: usize> {
    /// The surface vertices.
    pub vertices: Vec<SurfaceVertex>,
    /// The facets, as indices into `vertices`.
    pub faces: Vec<[u32; D]>,
}

impl<const D: usize> EmbeddedBoundary<D> {
    /// Vertex positions from the mesh vertex positions.
    pub fn positions(&self, mesh_positions: &[[f64; D]]) -> Vec<[f64; D]> {
        self.vertices
            .iter()
            .map(|v| v.position(mesh_positions))
            .collect()
    }
}

/// Extracts the boundary of the material of `mesh`.
pub fn extract<const D: usize>(mesh: &RedGreenMesh<D>) -> EmbeddedBoundary<D> {
    let phi = mesh.phi();
    let mut out = EmbeddedBoundary::<D>::default();
    let mut on_edge: FxHashMap<[u32; 2], u32> = FxHashMap::default();
    for (e, s) in mesh.elements().iter().enumerate() {
        let inside_mask = (0..=D).filter(|&k| inside(phi[s[k] as usize])).count();
        if inside_mask == 0 || inside_mask == D + 1 {
            continue;
        }
        let mut crossing = |i: usize, j: usize, out: &mut EmbeddedBoundary<D>| -> u32 {
            let (a, b) = if inside(phi[s[i] as usize]) {
                (s[i], s[j])
            } else {
                (s[j], s[i])
            };
            *on_edge.entry([a, b]).or_insert_with(|| {
                let (pa, pb) = (phi[a as usize], phi[b as usize]);
                out.vertices.push(SurfaceVertex {
                    ends: [a, b],
                    t: pa / (pa - pb),
                    element: e as u32,
                });
                (out.vertices.len() - 1) as u32
            })
        };
        // Orientation follows from the element's (positive) orientation and which
        // vertices are inside, not from geometry, so it holds even for facets of
        // zero size where a vertex value is exactly zero.
        let ins: Vec<usize> = (0..=D).filter(|&k| inside(phi[s[k] as usize])).collect();
        let mut outs: Vec<usize> = (0..=D).filter(|&k| !inside(phi[s[k] as usize])).collect();
        if D == 2 {
            let f = if ins.len() == 1 {
                // (a, b, c) counter-clockwise with a inside: p_ab then p_ac.
                let (b, c) = ((ins[0] + 1) % 3, (ins[0] + 2) % 3);
                [crossing(ins[0], b, &mut out), crossing(ins[0], c, &mut out)]
            } else {
                // (a, b, c) counter-clockwise with c outside: p_bc then p_ac.
                let (a, b) = ((outs[0] + 1) % 3, (outs[0] + 2) % 3);
                [
                    crossing(b, outs[0], &mut out),
                    crossing(a, outs[0], &mut out),
                ]
            };
            out.faces.push(std::array::from_fn(|k| f[k]));
        } else {
            // For an even permutation (i, j, k, l) of the element's vertices,
            // the triangle p_ij, p_ik, p_il faces away from i.
            const EVEN: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];
            let push = |t: [u32; 3], out: &mut EmbeddedBoundary<D>| {
                out.faces.push(std::array::from_fn(|k| t[k]));
            };
            match ins.len() {
                1 => {
                    let i = ins[0];
                    let t = EVEN[i].map(|j| crossing(i, j, &mut out));
                    push(t, &mut out);
                }
                3 => {
                    let o = outs[0];
                    let [j, k, l] = EVEN[o];
                    let t = [j, l, k].map(|j| crossing(j, o, &mut out));
                    push(t, &mut out);
                }
                _ => {
                    let (a, b) = (ins[0], ins[1]);
                    if !is_even([a, b, outs[0], outs[1]]) {
                        outs.swap(0, 1);
                    }
                    let (c, d) = (outs[0], outs[1]);
                    let ac = crossing(a, c, &mut out);
                    let ad = crossing(a, d, &mut out);
                    let bd = crossing(b, d, &mut out);
                    let bc = crossing(b, c, &mut out);
                    push([ac, ad, bd], &mut out);
                    push([ac, bd, bc], &mut out);
                }
            }
        }
    }
    out
}

/// Whether `p` is an even permutation of `0..4`.
fn is_even(p: [usize; 4]) -> bool {
    let mut inversions = 0;
    for i in 0..4 {
        for j in i + 1..4 {
            if p[i] > p[j] {
                inversions += 1;
            }
        }
    }
    inversions % 2 == 0
}

/// Fraction along the edge from a negative `a` to a non-negative `b` at which the
/// linear interpolant vanishes.
#[inline]
fn crossing(a: f64, b: f64) -> f64 {
    a / (a - b)
}

/// The fraction of a triangle (2D) or tetrahedron (3D) where the linear
/// function with vertex values `phi[0..=D]` is negative. It depends on the
/// values only: an affine map of the simplex leaves it unchanged.
pub fn negative_fraction<const D: usize>(phi: &[f64; 4]) -> f64 {
    let f = &phi[..=D];
    let negative: Vec<usize> = (0..=D).filter(|&i| inside(f[i])).collect();
    let positive: Vec<usize> = (0..=D).filter(|&i| !inside(f[i])).collect();
    match negative.len() {
        0 => 0.0,
        n if n == D + 1 => 1.0,
        1 => {
            let i = negative[0];
            positive.iter().map(|&j| crossing(f[i], f[j])).product()
        }
        n if n == D => {
            let i = positive[0];
            1.0 - negative
                .iter()
                .map(|&j| crossing(-f[i], -f[j]))
                .product::<f64>()
        }
        _ => {
            // Two inside, two outside (3D): the prism between the inside edge and
            // the four crossings, in the unit tetrahedron's frame (volume 1/6).
            let corner = |i: usize| -> [f64; 3] {
                let mut p = [0.0; 3];
                if i > 0 {
                    p[i - 1] = 1.0;
                }
                p
            };
            let point = |i: usize, j: usize| -> [f64; 3] {
                let t = crossing(f[i], f[j]);
                let (a, b) = (corner(i), corner(j));
                std::array::from_fn(|k| a[k] + t * (b[k] - a[k]))
            };
            let (a, b) = (negative[0], negative[1]);
            let (c, d) = (positive[0], positive[1]);
            let prism = [
                corner(a),
                point(a, c),
                point(a, d),
                corner(b),
                point(b, c),
                point(b, d),
            ];
            let tet = |w: [[f64; 3]; 4]| simplex_measure::<3>(&w).abs();
            6.0 * (tet([prism[0], prism[1], prism[2], prism[3]])
                + tet([prism[1], prism[2], prism[3], prism[4]])
                + tet([prism[2], prism[3], prism[4], prism[5]]))
        }
    }
}

/// The measure (area in 2D, volume in 3D) of the part of simplex `c` where the
/// linear interpolant of `phi` is negative.
pub fn inside_measure<const D: usize>(c: &[[f64; D]; 4], phi: &[f64; 4]) -> f64 {
    simplex_measure::<D>(c).abs() * negative_fraction::<D>(phi)
}

/// The measure of the material of `mesh`: its area (2D) or volume (3D), exact
/// for the piecewise linear level set.
pub fn material_measure<const D: usize>(mesh: &RedGreenMesh<D>) -> f64 {
    let phi = mesh.phi();
    mesh.elements()
        .iter()
        .filter(|s| is_material::<D>(phi, s))
        .map(|s| {
            let c: [[f64; D]; 4] = std::array::from_fn(|k| mesh.position(s[k.min(D)]));
            let p: [f64; 4] = std::array::from_fn(|k| phi[s[k.min(D)] as usize]);
            inside_measure::<D>(&c, &p)
        })
        .sum()
}
