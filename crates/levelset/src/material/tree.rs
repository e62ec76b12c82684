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

/// Lattice coordinates fit in 40 bits per axis (see [`meltburn_mesh::Lattice`]).
const BITS: u32 = 40;

/// `p` packed into one integer, `level` in the top byte.
#[inline]
fn pack<const D: usize>(level: u8, p: [i64; D]) -> u128 {
    let mut key = u128::from(level) << (3 * BITS);
    for (a, &c) in p.iter().enumerate() {
        key |= (c as u128) << (BITS * a as u32);
    }
    key
}

/// Nodes per parallel work item when building stencils.
const CHUNK: usize = 4096;

/// Entries per (node, direction) of a run of nodes, and the entries.
type StencilChunk = (Vec<u32>, Vec<(u32, f32)>);

/// An element's vertices and barycentric weights.
type Embedding = ([u32; 4], [f64; 4]);

/// Values of a tree's nodes by position (see [`MaterialTree::keep`]).
#[derive(Clone, Debug, Default)]
pub struct KeptValues(FxHashMap<u128, f64>);

/// A material-space tree matched to a red-green mesh.
#[derive(Clone, Debug, Default)]
pub struct MaterialTree<const D: usize> {
    lattice: Option<Lattice<D>>,
    internal: FxHashSet<u128>,
    leaves: Vec<(u8, [i64; D])>,
    nodes: Vec<[i64; D]>,
    node_of: FxHashMap<u128, u32>,
    finest: Vec<u8>,
    unit: f64,
    root_side: i64,
    stencil_start: Vec<u32>,
    stencil: Vec<(u32, f32)>,
    mesh_vertex: Vec<u32>,
    fill_start: Vec<u32>,
    fill_vertex: Vec<u32>,
    fill_weight: Vec<f64>,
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
        let mut internal: FxHashSet<u128> = FxHashSet::default();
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
                    if !internal.insert(pack(k, lower.map(|c| c.div_euclid(s) * s))) {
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
            if internal.contains(&pack(m, lower)) {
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
        let mut node_of: FxHashMap<u128, u32> = FxHashMap::default();
        let mut finest: Vec<u8> = Vec::new();
        for &(m, lower) in &leaves {
            let side = side_at(m);
            for corner in 0..1usize << D {
                let p: [i64; D] =
                    std::array::from_fn(|a| lower[a] + if corner >> a & 1 == 1 { side } else { 0 });
                let id = *node_of.entry(pack(0, p)).or_insert_with(|| {
                    nodes.push(p);
                    finest.push(m);
                    (nodes.len() - 1) as u32
                });
                finest[id as usize] = finest[id as usize].max(m);
            }
        }
        let mut tree = Self {
            unit: lattice.unit(),
            root_side,
            lattice: Some(lattice),
            internal,
            leaves,
            nodes,
            node_of,
            finest,
            ..Self::default()
        };
        tree.build_stencils();
        tree.match_mesh(mesh);
        tree
    }

    fn lattice_ref(&self) -> &Lattice<D> {
        self.lattice
            .as_ref()
            .expect("a tree is built from a mesh before use")
    }

    fn build_stencils(&mut self) {
        let extent = self.lattice_ref().extent();
        let n = self.nodes.len();
        let parts: Vec<StencilChunk> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|chunk| {
                let range = chunk * CHUNK..((chunk + 1) * CHUNK).min(n);
                let mut counts = Vec::with_capacity(range.len() * 2 * D);
                let mut entries = Vec::with_capacity(range.len() * 2 * D * 2);
                for i in range {
                    let p = self.nodes[i];
                    let h = self.side(self.finest[i]);
                    for dir in 0..2 * D {
                        let before = entries.len();
                        let (a, sign) = (dir / 2, if dir % 2 == 0 { -1 } else { 1 });
                        let mut q = p;
                        q[a] += sign * h;
                        if q[a] >= 0 && q[a] <= extent[a] {
                            if let Some(&node) = self.node_of.get(&pack(0, q)) {
                                entries.push((node, 1.0));
                            } else {
                                self.weights(q.map(|c| c as f64), &mut |node, w| {
                                    entries.push((node, w as f32));
                                });
                            }
                        }
                        counts.push((entries.len() - before) as u32);
                    }
                }
                (counts, entries)
            })
            .collect();
        self.stencil_start = Vec::with_capacity(n * 2 * D + 1);
        self.stencil = Vec::with_capacity(parts.iter().map(|p| p.1.len()).sum());
        let mut at = 0u32;
        for (counts, entries) in parts {
            for c in counts {
                self.stencil_start.push(at);
                at += c;
            }
            self.stencil.extend(entries);
        }
        self.stencil_start.push(at);
    }

    fn match_mesh(&mut self, mesh: &RedGreenMesh<D>) {
        let n = self.nodes.len();
        self.mesh_vertex = self
            .nodes
            .par_iter()
            .map(|&p| mesh.vertex_at(p).unwrap_or(NONE))
            .collect();
        // Most other nodes are midpoints of mesh edges (the centres of BCC faces
        // and the midpoints of cube edges).
        let found: Vec<(u32, u32, u32)> = mesh
            .elements()
            .par_iter()
            .fold(Vec::new, |mut found, s| {
                for &[i, j] in meltburn_mesh::simplex::edges::<D>() {
                    let (a, b) = (s[i], s[j]);
                    let (pa, pb) = (mesh.lattice_point(a), mesh.lattice_point(b));
                    // Edges of the finest level have no lattice midpoint.
                    if (0..D).any(|d| (pa[d] + pb[d]) % 2 != 0) {
                        continue;
                    }
                    let m = meltburn_mesh::simplex::midpoint(pa, pb);
                    if let Some(&node) = self.node_of.get(&pack(0, m))
                        && self.mesh_vertex[node as usize] == NONE
                    {
                        found.push((node, a, b));
                    }
                }
                found
            })
            .reduce(Vec::new, |mut a, b| {
                a.extend(b);
                a
            });
        let mut midpoint_of = vec![[NONE; 2]; n];
        for (node, a, b) in found {
            midpoint_of[node as usize] = [a, b];
        }
        let located: Vec<(u32, Option<Embedding>)> = (0..n as u32)
            .into_par_iter()
            .filter(|&i| self.mesh_vertex[i as usize] == NONE && midpoint_of[i as usize][0] == NONE)
            .map(|i| {
                let position = self.lattice_ref().position(self.nodes[i as usize]);
                let found = mesh
                    .locate(position)
                    .map(|(e, w)| (mesh.elements()[e as usize], w));
                (i, found)
            })
            .collect();
        let mut located = located.into_iter().peekable();
        self.fill_start = Vec::with_capacity(n + 1);
        self.fill_vertex = Vec::with_capacity(2 * n);
        self.fill_weight = Vec::with_capacity(2 * n);
        self.unfilled.clear();
        for i in 0..n {
            self.fill_start.push(self.fill_vertex.len() as u32);
            let mut push = |v: u32, w: f64| {
                self.fill_vertex.push(v);
                self.fill_weight.push(w);
            };
            if self.mesh_vertex[i] != NONE {
                push(self.mesh_vertex[i], 1.0);
            } else if midpoint_of[i][0] != NONE {
                push(midpoint_of[i][0], 0.5);
                push(midpoint_of[i][1], 0.5);
            } else if let Some((_, found)) = located.next_if(|l| l.0 as usize == i) {
                match found {
                    Some((s, w)) => {
                        for k in 0..=D {
                            if w[k].abs() > 1e-12 {
                                push(s[k], w[k]);
                            }
                        }
                    }
                    None => self.unfilled.push(i as u32),
                }
            }
        }
        self.fill_start.push(self.fill_vertex.len() as u32);
    }

    /// The lattice the tree refines.
    pub fn lattice(&self) -> &Lattice<D> {
        self.lattice_ref()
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
        self.root_side >> level
    }

    /// The integer lattice coordinates of node `i`.
    pub fn node_point(&self, i: usize) -> [i64; D] {
        self.nodes[i]
    }

    /// The material position of node `i`.
    pub fn node_position(&self, i: usize) -> [f64; D] {
        self.lattice_ref().position(self.nodes[i])
    }

    /// The node at integer coordinates `p`, if any.
    pub fn node_at(&self, p: [i64; D]) -> Option<u32> {
        self.node_of.get(&pack(0, p)).copied()
    }

    /// The mesh vertex at node `i` (`NONE` when the node is not a mesh vertex).
    pub fn mesh_vertex(&self, i: usize) -> u32 {
        self.mesh_vertex[i]
    }

    /// The finite-difference spacing `h_i` at node `i`, metres.
    #[inline]
    pub fn spacing(&self, i: usize) -> f64 {
        self.side(self.finest[i]) as f64 * self.unit
    }

    /// The smallest leaf side, metres.
    pub fn finest_spacing(&self) -> f64 {
        self.side(self.finest.iter().copied().max().unwrap_or(0)) as f64 * self.unit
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
                .map(|&(n, w)| f64::from(w) * values[n as usize])
                .sum(),
        )
    }

    /// The node `neighbour(_, i, dir)` reads when it reads a single node at the
    /// same spacing as node `i` (the uniform parts of the tree), for wider
    /// stencils.
    #[inline]
    pub fn neighbour_node(&self, i: usize, dir: usize) -> Option<u32> {
        let k = i * 2 * D + dir;
        let range = self.stencil_start[k] as usize..self.stencil_start[k + 1] as usize;
        match self.stencil[range] {
            [(n, w)] if w == 1.0 && self.finest[n as usize] == self.finest[i] => Some(n),
            _ => None,
        }
    }

    /// Whether every node `neighbour(_, i, dir)` reads satisfies `known`.
    pub fn neighbour_known(&self, known: &[bool], i: usize, dir: usize) -> bool {
        let k = i * 2 * D + dir;
        let range = self.stencil_start[k] as usize..self.stencil_start[k + 1] as usize;
        !range.is_empty() && self.stencil[range].iter().all(|&(n, _)| known[n as usize])
    }

    /// The leaf holding the point `u` (lattice units), as (level, lower corner).
    pub fn leaf_at(&self, u: [f64; D]) -> (u8, [i64; D]) {
        let extent = self.lattice_ref().extent();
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
                        .contains(&pack(level - 1, lower.map(|c| c.div_euclid(s) * s)))
                };
                if !exists {
                    continue;
                }
                if self.internal.contains(&pack(level, lower)) {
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

    /// Calls `each(node, weight)` for the corners of the leaf holding `u`
    /// (lattice units) with their multilinear weights; zero weights are left out.
    fn weights(&self, u: [f64; D], each: &mut dyn FnMut(u32, f64)) {
        let (level, lower) = self.leaf_at(u);
        let side = self.side(level);
        let t: [f64; D] =
            std::array::from_fn(|a| ((u[a] - lower[a] as f64) / side as f64).clamp(0.0, 1.0));
        let mut found = [(0u32, 0.0f64); 8];
        let mut count = 0;
        let mut total = 0.0;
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
                && let Some(&n) = self.node_of.get(&pack(0, p))
            {
                found[count] = (n, w);
                count += 1;
                total += w;
            }
        }
        for &(n, w) in &found[..count] {
            each(n, w / total);
        }
    }

    /// `values` (one per node) interpolated at material position `x`.
    pub fn sample(&self, values: &[f64], x: [f64; D]) -> f64 {
        let mut sum = 0.0;
        self.weights(self.lattice_ref().to_units(x), &mut |n, w| {
            sum += w * values[n as usize];
        });
        sum
    }

    /// Node values from mesh vertex values: copied at mesh vertices,
    /// interpolated inside elements elsewhere, extrapolated where no element is.
    pub fn from_mesh(&self, mesh_values: &[f64]) -> Vec<f64> {
        let mut out: Vec<f64> = (0..self.nodes.len())
            .into_par_iter()
            .map(|i| {
                let range = self.fill_start[i] as usize..self.fill_start[i + 1] as usize;
                self.fill_vertex[range.clone()]
                    .iter()
                    .zip(&self.fill_weight[range])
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

    /// Node values kept by position, to carry them onto the tree of a changed
    /// mesh: those of the nodes that are not mesh vertices (the mesh keeps
    /// those) where `keep(value, spacing)` holds.
    pub fn keep(&self, values: &[f64], keep: &(dyn Fn(f64, f64) -> bool + Sync)) -> KeptValues {
        KeptValues(
            (0..self.nodes.len())
                .into_par_iter()
                .filter(|&i| self.mesh_vertex[i] == NONE && keep(values[i], self.spacing(i)))
                .map(|i| (pack(0, self.nodes[i]), values[i]))
                .collect::<Vec<_>>()
                .into_iter()
                .collect(),
        )
    }

    /// Node values for a new tree: those `kept` from the previous tree where it
    /// had a node at the same place (values the level set equations produced
    /// there), the mesh's elsewhere (see [`Self::from_mesh`]).
    pub fn from_kept(&self, kept: &KeptValues, mesh_values: &[f64]) -> Vec<f64> {
        let mut out = self.from_mesh(mesh_values);
        out.par_iter_mut().enumerate().for_each(|(i, v)| {
            if let Some(&old) = kept.0.get(&pack(0, self.nodes[i])) {
                *v = old;
            }
        });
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
