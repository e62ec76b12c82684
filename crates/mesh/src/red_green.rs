//! The red-green refined simulation mesh (Losasso et al. 2006, sections III and
//! IV; Molino et al. 2003).
//!
//! The mesh keeps the whole red hierarchy: every level-0 lattice simplex is a
//! root, and a red simplex either is a leaf or has `2^D` red children. The
//! simulation elements are the red leaves, each replaced by its green children
//! where neighbours left T-junctions on its edges. The closure enforces:
//!
//! * neighbours differ by at most one level: a red leaf whose edge carries a
//!   vertex at a quarter of its length is red refined;
//! * one level of green only, in the allowed patterns (one edge; in 3D two
//!   opposite edges, or the three edges of one face; two edges of a face first
//!   split the third); any other pattern red refines the leaf. A green element
//!   that needs refining is therefore never refined itself: its red parent is.
//!
//! A level set `phi` lives on the vertices; its zero isocontour is the embedded
//! boundary. Vertex ids are stable across [`RedGreenMesh::adapt`], which reports
//! the vertices it created (each the midpoint of an edge, so data carried by the
//! vertices is interpolated from the two ends) and those it released.

use crate::Lattice;
use crate::patterns::{FACE_EDGES, Green, classify, green_children, red_children};
use crate::simplex::{NONE, edges, midpoint};
use rustc_hash::FxHashMap;

#[derive(Clone, Copy, Debug)]
pub(crate) struct Red {
    pub(crate) vertices: [u32; 4],
    pub(crate) level: u8,
    pub(crate) children: u32,
}

impl Red {
    pub(crate) fn is_alive(&self) -> bool {
        self.vertices[0] != NONE
    }

    fn is_leaf(&self) -> bool {
        self.is_alive() && self.children == NONE
    }
}

/// How a vertex created by refinement gets its level set value.
#[derive(Clone, Copy)]
pub enum NewValues<'a, const D: usize> {
    /// Evaluate this function at the vertex's material position (an implicit shape).
    Exact(&'a (dyn Fn([f64; D]) -> f64 + Sync)),
    /// The mean of the two ends of the edge the vertex bisects: linear
    /// interpolation inside the parent element.
    Interpolated,
}

/// A red simplex offered to a refinement predicate.
#[derive(Clone, Debug)]
pub struct Candidate<const D: usize> {
    /// Its refinement level (0 for the lattice).
    pub level: u8,
    /// The lattice square (cube) side at its level, metres.
    pub spacing: f64,
    /// Material positions of its `D + 1` vertices (the rest unused).
    pub positions: [[f64; D]; 4],
    /// Level set values at its `D + 1` vertices (the rest unused).
    pub phi: [f64; 4],
}

impl<const D: usize> Candidate<D> {
    /// The level set values at the vertices.
    pub fn vertex_phi(&self) -> &[f64] {
        &self.phi[..=D]
    }
}

/// The predicate that refines every red simplex within `band` lattice spacings
/// (of its own level) of the zero isocontour, judged from the vertex values:
/// `min phi <= band h_l` and `max phi >= -band h_l`.
pub fn near_boundary<const D: usize>(band: f64) -> impl Fn(&Candidate<D>) -> bool + Sync {
    move |c: &Candidate<D>| {
        let phi = c.vertex_phi();
        let low = phi.iter().copied().fold(f64::INFINITY, f64::min);
        let high = phi.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        low <= band * c.spacing && high >= -band * c.spacing
    }
}

/// The predicate that refines the red simplices holding material within `band`
/// spacings (of their own level) of the boundary: `min phi < 0` and
/// `max phi >= -band h_l`. Nothing wholly outside is refined for its own sake,
/// only as the closure grades the mesh, so the simulated elements keep the
/// resolution at half the cost of [`near_boundary`].
pub fn inside_boundary<const D: usize>(band: f64) -> impl Fn(&Candidate<D>) -> bool + Sync {
    move |c: &Candidate<D>| {
        let phi = c.vertex_phi();
        let low = phi.iter().copied().fold(f64::INFINITY, f64::min);
        let high = phi.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        low < 0.0 && high >= -band * c.spacing
    }
}

/// What [`RedGreenMesh::adapt`] changed among the vertices.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Remesh {
    /// Created vertices in creation order, each with the two vertices whose edge
    /// it bisects (both alive, and created earlier when new themselves).
    pub born: Vec<(u32, [u32; 2])>,
    /// Vertices no element uses any more; their ids may be reused later.
    pub freed: Vec<u32>,
}

/// A red-green refined BCS (2D) or BCC (3D) mesh with a level set on its vertices.
#[derive(Clone, Debug)]
pub struct RedGreenMesh<const D: usize> {
    pub(crate) lattice: Lattice<D>,
    pub(crate) points: Vec<[i64; D]>,
    pub(crate) index: FxHashMap<[i64; D], u32>,
    pub(crate) phi: Vec<f64>,
    pub(crate) alive: Vec<bool>,
    pub(crate) red_uses: Vec<u32>,
    pub(crate) green: Vec<bool>,
    pub(crate) free_vertices: Vec<u32>,
    pub(crate) red: Vec<Red>,
    pub(crate) free_blocks: Vec<u32>,
    pub(crate) octahedra: Vec<u32>,
    pub(crate) elements: Vec<[u32; 4]>,
    pub(crate) element_red: Vec<u32>,
    pub(crate) red_elements: Vec<(u32, u8)>,
}

impl<const D: usize> RedGreenMesh<D> {
    /// The unrefined lattice with `phi` evaluated at its vertices.
    pub fn new(lattice: Lattice<D>, phi: &(dyn Fn([f64; D]) -> f64 + Sync)) -> Self {
        let (points, simplices) = lattice.simplices();
        let values = points.iter().map(|&p| phi(lattice.position(p))).collect();
        let n = points.len();
        let index = points
            .iter()
            .enumerate()
            .map(|(i, &p)| (p, i as u32))
            .collect();
        let mut red_uses = vec![0u32; n];
        let red: Vec<Red> = simplices
            .iter()
            .map(|&vertices| {
                for &v in &vertices[..=D] {
                    red_uses[v as usize] += 1;
                }
                Red {
                    vertices,
                    level: 0,
                    children: NONE,
                }
            })
            .collect();
        let mut mesh = Self {
            lattice,
            points,
            index,
            phi: values,
            alive: vec![true; n],
            red_uses,
            green: vec![false; n],
            free_vertices: Vec::new(),
            red,
            free_blocks: Vec::new(),
            octahedra: Vec::new(),
            elements: Vec::new(),
            element_red: Vec::new(),
            red_elements: Vec::new(),
        };
        mesh.index_roots();
        mesh.build_elements();
        mesh
    }

    /// The lattice the mesh refines.
    pub fn lattice(&self) -> &Lattice<D> {
        &self.lattice
    }

    /// The simulation elements (red leaves and green children), positively
    /// oriented, first `D + 1` entries used; this includes elements wholly
    /// outside the material (see [`crate::boundary::is_material`]).
    pub fn elements(&self) -> &[[u32; 4]] {
        &self.elements
    }

    /// The refinement level of element `e` (that of its red simplex).
    pub fn element_level(&self, e: usize) -> u8 {
        self.red[self.element_red[e] as usize].level
    }

    /// Whether element `e` is a green child rather than a red leaf.
    pub fn element_is_green(&self, e: usize) -> bool {
        self.red_elements[self.element_red[e] as usize].1 > 1
    }

    /// One more than the largest vertex id in use: per-vertex arrays have this length.
    pub fn vertex_capacity(&self) -> usize {
        self.points.len()
    }

    /// Whether vertex id `v` is in use.
    pub fn is_vertex(&self, v: u32) -> bool {
        self.alive.get(v as usize).copied().unwrap_or(false)
    }

    /// Ids of the vertices in use, ascending.
    pub fn vertex_ids(&self) -> impl Iterator<Item = u32> + '_ {
        (0..self.points.len() as u32).filter(|&v| self.alive[v as usize])
    }

    /// The integer lattice coordinates of vertex `v`.
    pub fn lattice_point(&self, v: u32) -> [i64; D] {
        self.points[v as usize]
    }

    /// Integer lattice coordinates of every vertex id (freed ids keep stale values).
    pub fn lattice_points(&self) -> &[[i64; D]] {
        &self.points
    }

    /// The material position of vertex `v`.
    pub fn position(&self, v: u32) -> [f64; D] {
        self.lattice.position(self.points[v as usize])
    }

    /// The vertex at integer coordinates `p`, if there is one.
    pub fn vertex_at(&self, p: [i64; D]) -> Option<u32> {
        self.index
            .get(&p)
            .copied()
            .filter(|&v| self.alive[v as usize])
    }

    /// The level set on the vertices, by vertex id (freed ids hold stale values).
    pub fn phi(&self) -> &[f64] {
        &self.phi
    }

    /// The level set, to be changed in place (erosion, burning).
    pub fn phi_mut(&mut self) -> &mut [f64] {
        &mut self.phi
    }

    /// How many red simplices exist (internal and leaves).
    pub fn red_count(&self) -> usize {
        self.red.iter().filter(|r| r.is_alive()).count()
    }

    fn candidate(&self, t: u32) -> Candidate<D> {
        let r = &self.red[t as usize];
        let corner = |k: usize| if k <= D { r.vertices[k] } else { r.vertices[0] };
        Candidate {
            level: r.level,
            spacing: self.lattice.spacing_at(r.level),
            positions: std::array::from_fn(|k| self.position(corner(k))),
            phi: std::array::from_fn(|k| self.phi[corner(k) as usize]),
        }
    }

    /// Coarsens where `refine` no longer holds, refines where it does, then
    /// restores a conforming red-green mesh and rebuilds the elements.
    ///
    /// A red simplex is merged back into its parent only when all its siblings are
    /// leaves, `refine` rejects the parent, and no neighbour is finer than the
    /// siblings (merging would otherwise force the same refinement again).
    pub fn adapt(
        &mut self,
        refine: &(dyn Fn(&Candidate<D>) -> bool + Sync),
        values: NewValues<'_, D>,
    ) -> Remesh {
        let mut born = Vec::new();
        // Green midpoints follow from the red leaves; the closure finds them again.
        self.green.iter_mut().for_each(|g| *g = false);
        self.coarsen(refine);
        let mut work: Vec<u32> = (0..self.red.len() as u32)
            .filter(|&t| self.red[t as usize].is_leaf())
            .collect();
        while let Some(t) = work.pop() {
            let r = self.red[t as usize];
            if r.level < self.lattice.max_level() && refine(&self.candidate(t)) {
                let first = self.split(t, values, &mut born);
                work.extend(first..first + (1 << D));
            }
        }
        self.close(values, &mut born);
        self.build_elements();
        let freed = self.release_unused();
        Remesh { born, freed }
    }

    fn coarsen(&mut self, refine: &(dyn Fn(&Candidate<D>) -> bool + Sync)) {
        let max_level = self.lattice.max_level();
        let mut by_level: Vec<Vec<u32>> = vec![Vec::new(); usize::from(max_level) + 1];
        for (t, r) in self.red.iter().enumerate() {
            if r.is_alive() && r.children != NONE {
                by_level[usize::from(r.level)].push(t as u32);
            }
        }
        for level in (0..by_level.len()).rev() {
            for &t in &by_level[level] {
                let first = self.red[t as usize].children;
                let children = first..first + (1 << D);
                let leaves = children.clone().all(|c| self.red[c as usize].is_leaf());
                if leaves && self.no_finer_neighbour(children) && !refine(&self.candidate(t)) {
                    self.merge(t);
                }
            }
        }
    }

    fn no_finer_neighbour(&self, children: std::ops::Range<u32>) -> bool {
        children.into_iter().all(|c| {
            let r = &self.red[c as usize];
            r.level >= self.lattice.max_level()
                || edges::<D>().iter().all(|&[i, j]| {
                    let m = midpoint(
                        self.points[r.vertices[i] as usize],
                        self.points[r.vertices[j] as usize],
                    );
                    self.used(m).is_none()
                })
        })
    }

    /// The vertex at `p` if a red leaf or a green element uses it.
    fn used(&self, p: [i64; D]) -> Option<u32> {
        self.index.get(&p).copied().filter(|&v| {
            let v = v as usize;
            self.red_uses[v] > 0 || self.green[v]
        })
    }

    fn vertex(
        &mut self,
        p: [i64; D],
        ends: [u32; 2],
        values: NewValues<'_, D>,
        born: &mut Vec<(u32, [u32; 2])>,
    ) -> u32 {
        if let Some(&v) = self.index.get(&p) {
            return v;
        }
        let value = match values {
            NewValues::Exact(f) => f(self.lattice.position(p)),
            NewValues::Interpolated => {
                0.5 * (self.phi[ends[0] as usize] + self.phi[ends[1] as usize])
            }
        };
        let v = match self.free_vertices.pop() {
            Some(v) => {
                let i = v as usize;
                self.points[i] = p;
                self.phi[i] = value;
                self.alive[i] = true;
                self.red_uses[i] = 0;
                self.green[i] = false;
                v
            }
            None => {
                self.points.push(p);
                self.phi.push(value);
                self.alive.push(true);
                self.red_uses.push(0);
                self.green.push(false);
                (self.points.len() - 1) as u32
            }
        };
        self.index.insert(p, v);
        born.push((v, ends));
        v
    }

    fn edge_midpoint(
        &mut self,
        a: u32,
        b: u32,
        values: NewValues<'_, D>,
        born: &mut Vec<(u32, [u32; 2])>,
    ) -> u32 {
        let p = midpoint(self.points[a as usize], self.points[b as usize]);
        self.vertex(p, [a, b], values, born)
    }

    /// Red refines leaf `t`; returns the id of its first child.
    fn split(&mut self, t: u32, values: NewValues<'_, D>, born: &mut Vec<(u32, [u32; 2])>) -> u32 {
        let r = self.red[t as usize];
        let mut m = [0u32; 6];
        for (e, &[i, j]) in edges::<D>().iter().enumerate() {
            m[e] = self.edge_midpoint(r.vertices[i], r.vertices[j], values, born);
        }
        let children = red_children::<D>(&r.vertices, &m, &self.points);
        let count = 1usize << D;
        let first = match self.free_blocks.pop() {
            Some(first) => first,
            None => {
                let first = self.red.len() as u32;
                self.red.extend(std::iter::repeat_n(
                    Red {
                        vertices: [NONE; 4],
                        level: 0,
                        children: NONE,
                    },
                    count,
                ));
                first
            }
        };
        for (k, child) in children.iter().take(count).enumerate() {
            for &v in &child[..=D] {
                self.red_uses[v as usize] += 1;
            }
            self.red[first as usize + k] = Red {
                vertices: *child,
                level: r.level + 1,
                children: NONE,
            };
        }
        for &v in &r.vertices[..=D] {
            self.red_uses[v as usize] -= 1;
        }
        self.red[t as usize].children = first;
        first
    }

    fn merge(&mut self, t: u32) {
        let first = self.red[t as usize].children;
        for c in first..first + (1 << D) {
            let child = &mut self.red[c as usize];
            let vertices = child.vertices;
            child.vertices = [NONE; 4];
            for &v in &vertices[..=D] {
                self.red_uses[v as usize] -= 1;
            }
        }
        for &v in &self.red[t as usize].vertices[..=D] {
            self.red_uses[v as usize] += 1;
        }
        self.red[t as usize].children = NONE;
        self.free_blocks.push(first);
    }

    /// The split-edge mask of red leaf `t` and whether a neighbour is two levels finer.
    fn split_edges(&self, t: u32) -> (u8, bool) {
        let r = &self.red[t as usize];
        let max_level = self.lattice.max_level();
        if r.level >= max_level {
            return (0, false);
        }
        let mut mask = 0u8;
        let mut too_fine = false;
        let mut mids = [[0i64; D]; 6];
        let deep = r.level + 2 <= max_level;
        for (e, &[i, j]) in edges::<D>().iter().enumerate() {
            let a = self.points[r.vertices[i] as usize];
            let b = self.points[r.vertices[j] as usize];
            let m = midpoint(a, b);
            mids[e] = m;
            if self.used(m).is_some() {
                mask |= 1 << e;
                if deep
                    && (self.used(midpoint(a, m)).is_some() || self.used(midpoint(m, b)).is_some())
                {
                    too_fine = true;
                }
            }
        }
        // A face split into four by a red neighbour has a level-(l + 2) neighbour
        // if a vertex sits on one of its inner edges, inside the face.
        if D == 3 && deep && !too_fine {
            for face in &FACE_EDGES {
                if face.iter().all(|&e| mask & (1 << e) != 0) {
                    let [p, q, w] = face.map(|e| mids[e]);
                    if [midpoint(p, q), midpoint(q, w), midpoint(w, p)]
                        .iter()
                        .any(|&x| self.used(x).is_some())
                    {
                        too_fine = true;
                    }
                }
            }
        }
        (mask, too_fine)
    }

    fn close(&mut self, values: NewValues<'_, D>, born: &mut Vec<(u32, [u32; 2])>) {
        let mut leaves: Vec<u32> = Vec::new();
        loop {
            leaves.clear();
            leaves.extend((0..self.red.len() as u32).filter(|&t| self.red[t as usize].is_leaf()));
            let mut changed = false;
            for &t in &leaves {
                if !self.red[t as usize].is_leaf() {
                    continue;
                }
                let (mask, too_fine) = self.split_edges(t);
                let pattern = classify::<D>(mask);
                if too_fine || pattern == Green::Red {
                    self.split(t, values, born);
                    changed = true;
                } else if let Green::CompleteFace(e) = pattern {
                    let r = self.red[t as usize];
                    let [i, j] = edges::<D>()[e];
                    let m = self.edge_midpoint(r.vertices[i], r.vertices[j], values, born);
                    self.green[m as usize] = true;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
    }

    fn build_elements(&mut self) {
        self.elements.clear();
        self.element_red.clear();
        self.red_elements.clear();
        self.red_elements.resize(self.red.len(), (NONE, 0));
        let mut children = Vec::with_capacity(4);
        for t in 0..self.red.len() as u32 {
            if !self.red[t as usize].is_leaf() {
                continue;
            }
            let (mask, _) = self.split_edges(t);
            let pattern = classify::<D>(mask);
            let r = self.red[t as usize];
            let mids: [u32; 6] = std::array::from_fn(|e| {
                if mask & (1 << e) == 0 {
                    return NONE;
                }
                let [i, j] = edges::<D>()[e];
                let m = midpoint(
                    self.points[r.vertices[i] as usize],
                    self.points[r.vertices[j] as usize],
                );
                self.used(m).unwrap_or(NONE)
            });
            children.clear();
            green_children::<D>(
                &r.vertices,
                pattern,
                &self.points,
                &|e| mids[e],
                &mut children,
            );
            self.red_elements[t as usize] = (self.elements.len() as u32, children.len() as u8);
            for &c in &children {
                self.elements.push(c);
                self.element_red.push(t);
            }
        }
    }

    fn release_unused(&mut self) -> Vec<u32> {
        let mut freed = Vec::new();
        for v in 0..self.points.len() {
            if self.alive[v] && self.red_uses[v] == 0 && !self.green[v] {
                self.alive[v] = false;
                self.index.remove(&self.points[v]);
                self.free_vertices.push(v as u32);
                freed.push(v as u32);
            }
        }
        freed
    }

    /// Records, for BCC lattices, the first root of the octahedron around each
    /// face `(cube, axis)` toward the next cube along `axis` (roots are made cube
    /// by cube, axis by axis, four per octahedron; BCS squares hold four roots each).
    pub(crate) fn index_roots(&mut self) {
        if D == 2 {
            return;
        }
        let cells = self.lattice.cells();
        let cube_count: usize = cells.iter().product();
        self.octahedra = vec![NONE; cube_count * D];
        let mut next = 0u32;
        for cube in 0..cube_count {
            let c = crate::lattice::unravel(cube, cells);
            for axis in 0..D {
                if c[axis] + 1 < cells[axis] {
                    self.octahedra[cube * D + axis] = next;
                    next += 4;
                }
            }
        }
    }

    /// The roots that may hold the point `u` (lattice units): those of the
    /// pyramid joining the centre of its cube to the face it looks at most.
    fn root_candidates(&self, u: [f64; D]) -> Option<std::ops::Range<u32>> {
        let side = self.lattice.side(0) as f64;
        let cells = self.lattice.cells();
        let mut cube = [0usize; D];
        for a in 0..D {
            let k = (u[a] / side).floor();
            if k < -1e-9 || u[a] > cells[a] as f64 * side + 1e-9 {
                return None;
            }
            cube[a] = (k.max(0.0) as usize).min(cells[a] - 1);
        }
        let c = crate::lattice::ravel(cube, cells);
        if D == 2 {
            let first = 4 * c as u32;
            return Some(first..first + 4);
        }
        let offset: [f64; D] = std::array::from_fn(|a| u[a] - (cube[a] as f64 + 0.5) * side);
        let axis = (0..D)
            .max_by(|&a, &b| offset[a].abs().total_cmp(&offset[b].abs()))
            .unwrap_or(0);
        let first = if offset[axis] >= 0.0 {
            self.octahedra[c * D + axis]
        } else if cube[axis] > 0 {
            let mut below = cube;
            below[axis] -= 1;
            self.octahedra[crate::lattice::ravel(below, cells) * D + axis]
        } else {
            NONE
        };
        // Not `then_some`: its argument is evaluated first, and NONE + 4
        // overflows.
        if first == NONE {
            None
        } else {
            Some(first..first + 4)
        }
    }

    /// The element holding material position `x`, with its barycentric weights
    /// (first `D + 1` used), found by descending the red hierarchy from the
    /// lattice; `None` outside the mesh.
    pub fn locate(&self, x: [f64; D]) -> Option<(u32, [f64; 4])> {
        let u = self.lattice.to_units(x);
        let roots = self.root_candidates(u)?;
        let tolerance = -1e-9;
        let mut best: Option<(u32, [f64; 4], f64)> = None;
        for t in roots {
            let w = self.barycentric(&self.red[t as usize].vertices, u);
            let worst = w[..=D].iter().copied().fold(f64::INFINITY, f64::min);
            if best.as_ref().is_none_or(|b| worst > b.2) {
                best = Some((t, w, worst));
            }
        }
        let (mut t, _, worst) = best?;
        if worst < tolerance {
            return None;
        }
        while self.red[t as usize].children != NONE {
            let first = self.red[t as usize].children;
            // In 3D the first four children are the corner tetrahedra: child
            // `i` is where the parent's barycentric weight `i` is at least 1/2.
            if D == 3 {
                let w = self.barycentric(&self.red[t as usize].vertices, u);
                if let Some(corner) = (0..4).find(|&k| w[k] >= 0.5) {
                    t = first + corner as u32;
                    continue;
                }
            }
            let candidates = if D == 3 {
                first + 4..first + 8
            } else {
                first..first + 4
            };
            let mut best = (first, f64::NEG_INFINITY);
            for c in candidates {
                let w = self.min_weight(&self.red[c as usize].vertices, u);
                if w > best.1 {
                    best = (c, w);
                }
                if w >= tolerance {
                    break;
                }
            }
            t = best.0;
        }
        let (start, count) = self.red_elements[t as usize];
        (start..start + u32::from(count))
            .max_by(|&a, &b| {
                let wa = self.min_weight(&self.elements[a as usize], u);
                let wb = self.min_weight(&self.elements[b as usize], u);
                wa.total_cmp(&wb)
            })
            .map(|e| (e, self.barycentric(&self.elements[e as usize], u)))
    }

    fn min_weight(&self, s: &[u32; 4], u: [f64; D]) -> f64 {
        self.barycentric(s, u)[..=D]
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
    }

    /// Barycentric weights of the point `u` (in units) in simplex `s`.
    fn barycentric(&self, s: &[u32; 4], u: [f64; D]) -> [f64; 4] {
        let corners: [[f64; D]; 4] = std::array::from_fn(|k| {
            let p = self.points[s[k.min(D)] as usize];
            std::array::from_fn(|a| p[a] as f64)
        });
        crate::simplex::barycentric::<D>(&corners, u)
    }
}
