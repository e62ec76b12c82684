//! The quadtree / octree over material space whose nodes include every vertex of
//! a red-green mesh exactly (Losasso et al. 2006, section III, figure 4).
//!
//! Tree cells use the mesh lattice's integer coordinates: a level-`m` cell has
//! side `h0 / 2^m`. A mesh vertex whose coordinates are multiples of the level-`m`
//! side, and of no coarser one, is made a corner of the level-`m` cells around
//! it by refining their ancestors; no leaf then holds the vertex other than as a
//! corner. BCC vertices of mesh level `l` are corners of level-`l` or `l + 1`
//! cells, so the tree is as fine as the mesh wherever the mesh is fine.
//!
//! Tree nodes that are not mesh vertices take barycentric interpolation inside
//! the mesh element that holds them; the few that no element holds (on the outer
//! faces of a BCC lattice) are extrapolated from their tree neighbours.
//!
//! Finite differences at node `p` use the points `p +- h_p e_a`, with `h_p` the
//! side of the smallest leaf cornered at `p`; a point that is not a node is
//! interpolated multilinearly in the leaf that holds it (a non-graded stencil in
//! the manner of Min and Gibou 2007).

use meltburn_mesh::{Lattice, RedGreenMesh, simplex::NONE};
use rayon::prelude::*;
use rustc_hash::{FxHashMap, FxHashSet};

/// Mesh vertices and weights that give a node's value (unused slots `NONE`).
type Fill = ([u32; 4], [f64; 4]);

/// A material-space tree matched to a red-green mesh.
#[derive(Clone, Debug)]
pub struct MaterialTree<const D: usize> {
    lattice: Lattice<D>,
    internal: FxHashSet<(u8, [i64; D])>,
    leaves: Vec<(u8, [i64; D])>,
    nodes: Vec<[i64; D]>,
    node_of: FxHashMap<[i64; D], u32>,
    spacing: Vec<i64>,
    stencil_start: Vec<u32>,
    stencil: Vec<(u32, f64)>,
    mesh_vertex: Vec<u32>,
    fill: Vec<Fill>,
    unfilled: Vec<u32>,
}

impl<const D: usize> MaterialTree<D> {
    /// The tree matched to the vertices of `mesh`.
    pub fn new(mesh: &RedGreenMesh<D>) -> Self {
        let lattice = mesh.lattice().clone();
        let root_side = lattice.side(0);
        let extent = lattice.extent();
        let deepest = lattice.max_level() + 1;
        let side_at = |m: u8| root_side >> m;
        let mut internal: FxHashSet<(u8, [i64; D])> = FxHashSet::default();
        for v in mesh.vertex_ids() {
            let p = mesh.lattice_point(v);
            let mut m = 0u8;
            while m < deepest && (0..D).any(|a| p[a] % side_at(m) != 0) {
                m += 1;
            }
            if m == 0 {
                continue;
            }
            let side = side_at(m);
            for corner in 0..1usize << D {
                let lower: [i64; D] =
                    std::array::from_fn(|a| p[a] - if corner >> a & 1 == 1 { side } else { 0 });
                if (0..D).any(|a| lower[a] < 0 || lower[a] + side > extent[a]) {
                    continue;
                }
                for k in (0..m).rev() {
                    let s = side_at(k);
                    let key = (k, std::array::from_fn(|a| lower[a].div_euclid(s) * s));
                    if !internal.insert(key) {
                        break;
                    }
                }
            }
        }
        let mut leaves = Vec::new();
        let cells = lattice.cells();
        let roots: usize = cells.iter().product();
        let mut stack: Vec<(u8, [i64; D])> = (0..roots)
            .map(|r| {
                let mut rest = r;
                let mut lower = [0i64; D];
                for a in (0..D).rev() {
                    lower[a] = (rest % cells[a]) as i64 * root_side;
                    rest /= cells[a];
                }
                (0u8, lower)
            })
            .collect();
        while let Some((m, lower)) = stack.pop() {
            if internal.contains(&(m, lower)) {
                let half = side_at(m + 1);
                for child in 0..1usize << D {
                    stack.push((
                        m + 1,
                        std::array::from_fn(|a| {
                            lower[a] + if child >> a & 1 == 1 { half } else { 0 }
                        }),
                    ));
                }
            } else {
                leaves.push((m, lower));
            }
        }
        let mut nodes = Vec::new();
        let mut node_of: FxHashMap<[i64; D], u32> = FxHashMap::default();
        let mut spacing: Vec<i64> = Vec::new();
        for &(m, lower) in &leaves {
            let side = side_at(m);
            for corner in 0..1usize << D {
                let p: [i64; D] =
                    std::array::from_fn(|a| lower[a] + if corner >> a & 1 == 1 { side } else { 0 });
                let id = *node_of.entry(p).or_insert_with(|| {
                    nodes.push(p);
                    spacing.push(side);
                    (nodes.len() - 1) as u32
                });
                spacing[id as usize] = spacing[id as usize].min(side);
            }
        }
        let mut tree = Self {
            lattice,
            internal,
            leaves,
            nodes,
            node_of,
            spacing,
            stencil_start: Vec::new(),
            stencil: Vec::new(),
            mesh_vertex: Vec::new(),
            fill: Vec::new(),
            unfilled: Vec::new(),
        };
        tree.build_stencils();
        tree.match_mesh(mesh);
        tree
    }

    fn build_stencils(&mut self) {
        let extent = self.lattice.extent();
        let per_node: Vec<Vec<Vec<(u32, f64)>>> = (0..self.nodes.len())
            .into_par_iter()
            .map(|i| {
                let p = self.nodes[i];
                let h = self.spacing[i];
                (0..2 * D)
                    .map(|dir| {
                        let (a, sign) = (dir / 2, if dir % 2 == 0 { -1 } else { 1 });
                        let mut q = p;
                        q[a] += sign * h;
                        if q[a] < 0 || q[a] > extent[a] {
                            return Vec::new();
                        }
                        if let Some(&n) = self.node_of.get(&q) {
                            return vec![(n, 1.0)];
                        }
                        self.weights(q.map(|c| c as f64))
                    })
                    .collect()
            })
            .collect();
        self.stencil_start = Vec::with_capacity(self.nodes.len() * 2 * D + 1);
        self.stencil.clear();
        for node in per_node {
            for dir in node {
                self.stencil_start.push(self.stencil.len() as u32);
                self.stencil.extend(dir);
            }
        }
        self.stencil_start.push(self.stencil.len() as u32);
    }

    fn match_mesh(&mut self, mesh: &RedGreenMesh<D>) {
        let n = self.nodes.len();
        let empty = ([NONE; 4], [0.0; 4]);
        self.mesh_vertex = self
            .nodes
            .par_iter()
            .map(|&p| mesh.vertex_at(p).unwrap_or(NONE))
            .collect();
        self.fill = vec![empty; n];
        for (i, &v) in self.mesh_vertex.iter().enumerate() {
            if v != NONE {
                self.fill[i] = ([v, NONE, NONE, NONE], [1.0, 0.0, 0.0, 0.0]);
            }
        }
        // Most other nodes are midpoints of mesh edges (the centres of BCC faces
        // and the midpoints of cube edges).
        let midpoints: Vec<(u32, u32, u32)> = mesh
            .elements()
            .par_iter()
            .flat_map_iter(|s| {
                meltburn_mesh::simplex::edges::<D>()
                    .iter()
                    .filter_map(|&[i, j]| {
                        let (a, b) = (s[i], s[j]);
                        let (pa, pb) = (mesh.lattice_point(a), mesh.lattice_point(b));
                        // Edges of the finest level have no lattice midpoint.
                        if (0..D).any(|d| (pa[d] + pb[d]) % 2 != 0) {
                            return None;
                        }
                        let m = meltburn_mesh::simplex::midpoint(pa, pb);
                        let node = self.node_of.get(&m).copied()?;
                        (self.mesh_vertex[node as usize] == NONE).then_some((node, a, b))
                    })
                    .collect::<Vec<_>>()
            })
            .collect();
        for (node, a, b) in midpoints {
            self.fill[node as usize] = ([a, b, NONE, NONE], [0.5, 0.5, 0.0, 0.0]);
        }
        let located: Vec<(usize, Option<Fill>)> = (0..n)
            .into_par_iter()
            .filter(|&i| self.fill[i].0[0] == NONE)
            .map(|i| {
                let found = mesh
                    .locate(self.lattice.position(self.nodes[i]))
                    .map(|(e, w)| {
                        let s = mesh.elements()[e as usize];
                        let mut vertices = [NONE; 4];
                        let mut weights = [0.0; 4];
                        vertices[..=D].copy_from_slice(&s[..=D]);
                        weights[..=D].copy_from_slice(&w[..=D]);
                        (vertices, weights)
                    });
                (i, found)
            })
            .collect();
        self.unfilled.clear();
        for (i, found) in located {
            match found {
                Some(f) => self.fill[i] = f,
                None => self.unfilled.push(i as u32),
            }
        }
    }

    /// The lattice the tree refines.
    pub fn lattice(&self) -> &Lattice<D> {
        &self.lattice
    }

    /// How many nodes the tree has.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// How many leaf cells the tree has.
    pub fn leaf_count(&self) -> usize {
        self.leaves.len()
    }

    /// The leaf cells as (level, lower corner in lattice units).
    pub fn leaves(&self) -> &[(u8, [i64; D])] {
        &self.leaves
    }

    /// The side of a level-`level` cell, in lattice units.
    pub fn side(&self, level: u8) -> i64 {
        self.lattice.side(0) >> level
    }

    /// The integer lattice coordinates of node `i`.
    pub fn node_point(&self, i: usize) -> [i64; D] {
        self.nodes[i]
    }

    /// The material position of node `i`.
    pub fn node_position(&self, i: usize) -> [f64; D] {
        self.lattice.position(self.nodes[i])
    }

    /// The node at integer coordinates `p`, if any.
    pub fn node_at(&self, p: [i64; D]) -> Option<u32> {
        self.node_of.get(&p).copied()
    }

    /// The mesh vertex at node `i` (`NONE` when the node is not a mesh vertex).
    pub fn mesh_vertex(&self, i: usize) -> u32 {
        self.mesh_vertex[i]
    }

    /// The finite-difference spacing `h_i` at node `i`, metres.
    pub fn spacing(&self, i: usize) -> f64 {
        self.spacing[i] as f64 * self.lattice.unit()
    }

    /// The smallest leaf side, metres.
    pub fn finest_spacing(&self) -> f64 {
        self.spacing.iter().copied().min().unwrap_or(1) as f64 * self.lattice.unit()
    }

    /// The value of `values` at `p_i + sign h_i e_axis` (`dir = 2 axis` for the
    /// minus side, `2 axis + 1` for the plus side), if that point is in the box.
    #[inline]
    pub fn neighbour(&self, values: &[f64], i: usize, dir: usize) -> Option<f64> {
        let k = i * 2 * D + dir;
        let range = self.stencil_start[k] as usize..self.stencil_start[k + 1] as usize;
        if range.is_empty() {
            return None;
        }
        Some(
            self.stencil[range]
                .iter()
                .map(|&(n, w)| w * values[n as usize])
                .sum(),
        )
    }

    /// Whether every node `neighbour(_, i, dir)` reads satisfies `known`.
    pub fn neighbour_known(&self, known: &[bool], i: usize, dir: usize) -> bool {
        let k = i * 2 * D + dir;
        let range = self.stencil_start[k] as usize..self.stencil_start[k + 1] as usize;
        !range.is_empty() && self.stencil[range].iter().all(|&(n, _)| known[n as usize])
    }

    /// The leaf holding the point `u` (lattice units), as (level, lower corner).
    pub fn leaf_at(&self, u: [f64; D]) -> (u8, [i64; D]) {
        let extent = self.lattice.extent();
        let mut level = 0u8;
        loop {
            let side = self.side(level);
            let mut leaf = None;
            let mut inner = None;
            for choice in 0..1usize << D {
                let lower: [i64; D] = std::array::from_fn(|a| {
                    let base = (u[a] / side as f64).floor() as i64 * side;
                    let on_face = (base as f64 - u[a]).abs() < 1e-9 && choice >> a & 1 == 1;
                    (base - if on_face { side } else { 0 }).clamp(0, extent[a] - side)
                });
                let exists = level == 0 || {
                    let s = self.side(level - 1);
                    self.internal
                        .contains(&(level - 1, lower.map(|c| c.div_euclid(s) * s)))
                };
                if !exists {
                    continue;
                }
                if self.internal.contains(&(level, lower)) {
                    inner = Some(lower);
                    break;
                }
                leaf = leaf.or(Some(lower));
            }
            match (inner, leaf) {
                (Some(_), _) => level += 1,
                (None, Some(lower)) => return (level, lower),
                (None, None) => return (level, [0; D]),
            }
        }
    }

    /// Multilinear weights of the corners of the leaf holding `u` (lattice
    /// units); corners with zero weight are left out.
    fn weights(&self, u: [f64; D]) -> Vec<(u32, f64)> {
        let (level, lower) = self.leaf_at(u);
        let side = self.side(level);
        let t: [f64; D] =
            std::array::from_fn(|a| ((u[a] - lower[a] as f64) / side as f64).clamp(0.0, 1.0));
        let mut out = Vec::with_capacity(1 << D);
        for corner in 0..1usize << D {
            let mut w = 1.0;
            let mut p = lower;
            for a in 0..D {
                if corner >> a & 1 == 1 {
                    w *= t[a];
                    p[a] += side;
                } else {
                    w *= 1.0 - t[a];
                }
            }
            if w > 1e-14
                && let Some(&n) = self.node_of.get(&p)
            {
                out.push((n, w));
            }
        }
        let total: f64 = out.iter().map(|x| x.1).sum();
        out.iter_mut().for_each(|x| x.1 /= total);
        out
    }

    /// `values` (one per node) interpolated at material position `x`.
    pub fn sample(&self, values: &[f64], x: [f64; D]) -> f64 {
        self.weights(self.lattice.to_units(x))
            .iter()
            .map(|&(n, w)| w * values[n as usize])
            .sum()
    }

    /// Node values from mesh vertex values: copied at mesh vertices,
    /// interpolated inside elements elsewhere, extrapolated where no element is.
    pub fn from_mesh(&self, mesh_values: &[f64]) -> Vec<f64> {
        let mut out: Vec<f64> = self
            .fill
            .par_iter()
            .map(|(vertices, weights)| {
                vertices
                    .iter()
                    .zip(weights)
                    .take_while(|(v, _)| **v != NONE)
                    .map(|(&v, &w)| w * mesh_values[v as usize])
                    .sum()
            })
            .collect();
        let mut known = vec![true; self.nodes.len()];
        for &i in &self.unfilled {
            known[i as usize] = false;
        }
        let mut pending = self.unfilled.clone();
        while !pending.is_empty() {
            let before = pending.len();
            let mut filled = Vec::new();
            pending.retain(|&i| {
                let i = i as usize;
                let mut sum = 0.0;
                let mut count = 0;
                for dir in 0..2 * D {
                    if self.neighbour_known(&known, i, dir)
                        && let Some(v) = self.neighbour(&out, i, dir)
                    {
                        sum += v;
                        count += 1;
                    }
                }
                if count > 0 {
                    filled.push((i, sum / f64::from(count)));
                    false
                } else {
                    true
                }
            });
            for (i, v) in filled {
                out[i] = v;
                known[i] = true;
            }
            if pending.len() == before {
                break;
            }
        }
        out
    }

    /// Copies node values back onto the mesh vertices: exact, as every vertex is
    /// a node.
    pub fn to_mesh(&self, values: &[f64], mesh_values: &mut [f64]) {
        for (i, &v) in self.mesh_vertex.iter().enumerate() {
            if v != NONE {
                mesh_values[v as usize] = values[i];
            }
        }
    }
}
