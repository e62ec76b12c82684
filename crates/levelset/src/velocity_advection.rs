//! The MAC velocity carried by itself at the grid nodes (Losasso, Irving,
//! Guendelman and Fedkiw 2006, section VIII).
//!
//! The face velocities are averaged to the nodes, `u_node`; each node traces its
//! characteristic back (and, for MacCormack, forward) once for all components
//! and takes the advected `u*` there; each face then adds the mean *change*
//! `u* - u_node` of the nodes at its corners:
//!
//! ```text
//! u_face^{n+1} = u_face^n + mean over the face's corners of (u* - u_node).
//! ```
//!
//! Averaging the change rather than `u*` itself keeps what averaging to the
//! nodes smooths away out of the result, so the step dissipates about as little
//! as advecting each face on its own. It traces one characteristic per node
//! instead of one per face of every axis, and reads all components of the
//! advected velocity in one gather.

use crate::advection::{AdvectionScheme, Layout};
use crate::barrier::{Barrier, clip, visible_stencil};
use crate::sample;
use crate::{Array, MacVelocity};

/// Work arrays of [`advect_velocity_at_nodes`], allocated once.
#[derive(Debug)]
pub struct NodeScratch<const D: usize> {
    /// The velocity averaged to the nodes, then the change of the step there.
    nodes: Array<[f32; D], D>,
    /// Index coordinates of each node's departure point and of where it arrives
    /// traced forward.
    traces: Array<[[f32; D]; 2], D>,
    /// The advected velocity before the MacCormack correction, and per
    /// component the range of the samples it blends.
    packed: Array<[[f32; D]; 3], D>,
    /// The same advected velocity alone, for the correction to sample.
    ahead: Array<[f32; D], D>,
}

impl<const D: usize> NodeScratch<D> {
    /// Scratch for the nodes of a grid of `cells`.
    pub fn new(cells: [usize; D]) -> Self {
        let nodes = std::array::from_fn(|a| cells[a] + 1);
        Self {
            nodes: Array::new(nodes, [0.0; D]),
            traces: Array::new(nodes, [[0.0; D]; 2]),
            packed: Array::new(nodes, [[0.0; D]; 3]),
            ahead: Array::new(nodes, [0.0; D]),
        }
    }
}

/// Each of the `2^(D-1)` index offsets of the corners of a face normal to
/// `axis` (or of the faces of component `axis` around a node), as 0/1 per axis
/// other than `axis`.
#[inline]
fn corner_offsets<const D: usize>(axis: usize, corner: usize) -> [usize; D] {
    let mut offset = [0; D];
    let mut bit = 0;
    for (b, o) in offset.iter_mut().enumerate() {
        if b != axis {
            *o = corner >> bit & 1;
            bit += 1;
        }
    }
    offset
}

/// Writes into `out` the velocity `velocity` carried by itself over `dt` with
/// `scheme`, advected at the nodes (see the module). Beyond the sides where
/// `open[a][side]` holds lies still air, which the flow brings in where it
/// enters; elsewhere the velocity is held constant past the walls.
///
/// Near a `barrier` (thin sheets) the characteristics stop short of it, the
/// nodes' samples see only their own side, and the step is semi-Lagrangian
/// ([`crate::barrier`]).
pub fn advect_velocity_at_nodes<const D: usize>(
    scheme: AdvectionScheme,
    velocity: &MacVelocity<D>,
    dt: f64,
    open: [[bool; 2]; D],
    out: &mut MacVelocity<D>,
    scratch: &mut NodeScratch<D>,
    barrier: Option<&dyn Barrier<D>>,
) {
    let grid = velocity.grid();
    let cells = grid.cells();
    let shape = scratch.nodes.shape();
    let faces = velocity.components();
    let (lower, dx) = (grid.lower(), grid.dx());
    let node_position =
        |n: [usize; D]| -> [f64; D] { std::array::from_fn(|a| lower[a] + n[a] as f64 * dx) };
    // Whether the segment from `a` to `b` crosses the barrier.
    let hidden = |a: [f64; D], b: [f64; D]| barrier.is_some_and(|w| w.crossing(a, b).is_some());
    // The mean of the faces of each component around each node (near a
    // barrier, of those on the node's side).
    scratch.nodes.par_update(|node, u| {
        let here = node_position(node);
        let near = barrier.is_some_and(|b| b.near(here));
        for (a, value) in u.iter_mut().enumerate() {
            let component = &faces[a];
            let mut total = 0.0f32;
            let mut count = 0;
            for corner in 0..1usize << (D - 1) {
                let offset = corner_offsets::<D>(a, corner);
                let mut face = node;
                for b in 0..D {
                    if b != a {
                        // Faces of component a sit at cell centres along b.
                        face[b] = (node[b] + offset[b]).saturating_sub(1).min(cells[b] - 1);
                    }
                }
                if near && hidden(here, grid.face_center(a, face)) {
                    continue;
                }
                total += component[face];
                count += 1;
            }
            *value = if count > 0 { total / count as f32 } else { 0.0 };
        }
    });
    let nodes = &scratch.nodes;
    let back_too = scheme == AdvectionScheme::MacCormack;
    let inverse_dx = 1.0 / dx;
    scratch.traces.par_update(|node, traces| {
        let point: [f64; D] = std::array::from_fn(|a| lower[a] + node[a] as f64 * dx);
        let u0 = nodes[node];
        let departure = |dt: f64| -> [f32; D] {
            let mid: [f64; D] = std::array::from_fn(|a| point[a] - 0.5 * dt * f64::from(u0[a]));
            let u1 = velocity.sample(mid);
            let end: [f64; D] = std::array::from_fn(|a| point[a] - dt * u1[a]);
            let end = match barrier {
                Some(b) => clip(b, point, end, dx),
                None => end,
            };
            std::array::from_fn(|a| ((end[a] - lower[a]) * inverse_dx) as f32)
        };
        traces[0] = departure(dt);
        if back_too {
            traces[1] = departure(-dt);
        }
    });
    let layout = Layout::nodes().open_at(open);
    let boundary = layout.boundary;
    let widen = |x: [f32; D]| -> [f64; D] { std::array::from_fn(|a| f64::from(x[a])) };
    let traces = &scratch.traces;
    let world = |x: [f64; D]| -> [f64; D] { std::array::from_fn(|a| lower[a] + x[a] * dx) };
    let node_position =
        |n: [usize; D]| -> [f64; D] { std::array::from_fn(|a| lower[a] + n[a] as f64 * dx) };
    // Near a barrier: what the departure point sees, else the node's own.
    let blocked = |node: [usize; D], x: [f64; D]| -> Option<([f32; D], [f32; D], [f32; D])> {
        let b = barrier?;
        let point = world(x);
        if !b.near(point) {
            return None;
        }
        let own = nodes[node];
        let Some(s) = visible_stencil(shape, x, boundary, point, node_position, b) else {
            return Some((own, own, own));
        };
        let mut min = [f32::INFINITY; D];
        let mut max = [f32::NEG_INFINITY; D];
        for &i in &s.samples[..s.count] {
            for c in 0..D {
                min[c] = min[c].min(nodes[i][c]);
                max[c] = max[c].max(nodes[i][c]);
            }
        }
        let value = std::array::from_fn(|c| s.blend(|i| f64::from(nodes[i][c])) as f32);
        Some((value, min, max))
    };
    let near = |node: [usize; D]| {
        barrier
            .is_some_and(|b| b.near(node_position(node)) || b.near(world(widen(traces[node][0]))))
    };
    scratch.packed.par_update(|node, packed| {
        let x = widen(traces[node][0]);
        let (mut value, mut min, mut max) = blocked(node, x)
            .unwrap_or_else(|| sample::linear_vector_with_range(nodes, x, boundary));
        let w = layout.outside_weight(x, shape) as f32;
        if w > 0.0 {
            // The still air outside: zero velocity.
            for c in 0..D {
                value[c] *= 1.0 - w;
                min[c] = min[c].min(0.0);
                max[c] = max[c].max(0.0);
            }
        }
        *packed = [value, min, max];
    });
    let packed = &scratch.packed;
    if back_too {
        scratch
            .ahead
            .par_update(|node, ahead| *ahead = packed[node][0]);
    }
    // The change of the step at each node replaces its velocity.
    let ahead = &scratch.ahead;
    scratch.nodes.par_update(|node, u| {
        let [value, min, max] = packed[node];
        let next: [f32; D] = if back_too && !near(node) {
            let (check, _, _) =
                sample::linear_vector_with_range(ahead, widen(traces[node][1]), boundary);
            std::array::from_fn(|c| (value[c] + 0.5 * (u[c] - check[c])).clamp(min[c], max[c]))
        } else {
            value
        };
        for c in 0..D {
            u[c] = next[c] - u[c];
        }
    });
    let change = &scratch.nodes;
    for a in 0..D {
        let before = &faces[a];
        out.component_mut(a).par_update(|face, value| {
            let here = grid.face_center(a, face);
            let near = barrier.is_some_and(|b| b.near(here));
            let mut total = 0.0f32;
            let mut count = 0;
            for corner in 0..1usize << (D - 1) {
                let offset = corner_offsets::<D>(a, corner);
                let node: [usize; D] = std::array::from_fn(|b| face[b] + offset[b]);
                // Near a barrier, only the change on the face's own side.
                if near && hidden(here, node_position(node)) {
                    continue;
                }
                total += change[node][a];
                count += 1;
            }
            *value = before[face] + if count > 0 { total / count as f32 } else { 0.0 };
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Grid;
    use crate::advection::{AdvectionScratch, Carried, Layout, advect};

    /// `u = (g(x), 0)`: inviscid Burgers' equation along x, uniform in y.
    fn burgers_start(grid: &Grid<2>) -> MacVelocity<2> {
        let mut v = MacVelocity::zeros(grid);
        let g = grid.clone();
        v.component_mut(0).par_update(|face, u| {
            let [x, _] = g.face_center(0, face);
            *u = burgers_profile(x) as f32;
        });
        v
    }

    fn burgers_profile(x: f64) -> f64 {
        0.5 * (std::f64::consts::PI * x).sin().powi(2)
    }

    /// The exact solution by characteristics: `u(x, t) = g(x0)` where
    /// `x = x0 + g(x0) t`, solved by Newton's method (no shock before
    /// `t = 1 / max(-g') = 2 / pi`).
    fn burgers_exact(x: f64, t: f64) -> f64 {
        let pi = std::f64::consts::PI;
        let mut x0 = x;
        for _ in 0..50 {
            let residual = x0 + burgers_profile(x0) * t - x;
            let slope = 1.0 + 0.5 * pi * (2.0 * pi * x0).sin() * t;
            x0 -= residual / slope;
        }
        burgers_profile(x0)
    }

    /// Mean error of u_x against the exact solution at `t = 0.3`, advected at
    /// the nodes or (for comparison) face by face, at a CFL number of 0.2.
    fn burgers_error(cells: usize, at_nodes: bool) -> f64 {
        let grid = Grid::new([0.0; 2], [1.0, 0.25], [cells, cells / 4]).unwrap();
        let mut v = burgers_start(&grid);
        let mut next = v.clone();
        let steps = cells * 3 / 8;
        let dt = 0.3 / steps as f64;
        let mut nodes = NodeScratch::new(grid.cells());
        let mut faces = AdvectionScratch::new(grid.face_shape(0));
        for _ in 0..steps {
            if at_nodes {
                let open = [[false; 2]; 2];
                let scheme = AdvectionScheme::MacCormack;
                advect_velocity_at_nodes(scheme, &v, dt, open, &mut next, &mut nodes, None);
            } else {
                for a in 0..2 {
                    let carried = Carried::new(v.component(a), next.component_mut(a), 0.0);
                    let layout = Layout::faces(a);
                    advect(
                        AdvectionScheme::MacCormack,
                        carried,
                        layout,
                        &v,
                        dt,
                        &mut faces,
                    );
                }
            }
            std::mem::swap(&mut v, &mut next);
        }
        let u = v.component(0);
        let mut total = 0.0;
        for j in 0..grid.cells()[1] {
            for i in 0..=cells {
                let [x, _] = grid.face_center(0, [i, j]);
                total += (f64::from(u[[i, j]]) - burgers_exact(x, 0.3)).abs();
            }
        }
        total / u.len() as f64
    }

    #[test]
    fn burgers_flow_converges_to_its_characteristic_solution() {
        let coarse = burgers_error(64, true);
        let fine = burgers_error(128, true);
        let per_face = burgers_error(128, false);
        eprintln!("mean errors at the nodes {coarse:.2e} -> {fine:.2e}, per face {per_face:.2e}");
        // First order: each step traces the characteristics through the
        // velocity frozen at its start, an O(dt^2) error per step.
        let order = (coarse / fine).log2();
        assert!(order > 0.9, "order {order}");
        assert!(
            fine < 1.5 * per_face,
            "{fine} at the nodes, {per_face} per face"
        );
    }

    /// A shear flow `u = (f(y), 0)` is steady under self-advection. The nodes
    /// smooth `f` across y, but their change is zero, so the faces keep it.
    #[test]
    fn a_shear_flow_is_kept_exactly() {
        let grid = Grid::new([0.0; 2], [1.0; 2], [16, 16]).unwrap();
        let mut v = MacVelocity::zeros(&grid);
        let g = grid.clone();
        v.component_mut(0).par_update(|face, u| {
            let [_, y] = g.face_center(0, face);
            *u = (6.0 * y).sin() as f32;
        });
        let mut next = v.clone();
        let mut scratch = NodeScratch::new(grid.cells());
        let open = [[false; 2]; 2];
        advect_velocity_at_nodes(
            AdvectionScheme::MacCormack,
            &v,
            0.05,
            open,
            &mut next,
            &mut scratch,
            None,
        );
        for a in 0..2 {
            assert_eq!(next.component(a).as_slice(), v.component(a).as_slice());
        }
    }

    /// Uniform flow entering through an open side brings in the still air
    /// outside: the face on that side keeps the part `1 - u dt / dx` of its
    /// velocity that comes from inside. With the side closed it keeps it all.
    #[test]
    fn inflow_through_an_open_side_comes_from_still_air() {
        let grid = Grid::new([0.0; 2], [1.0; 2], [16, 16]).unwrap();
        let mut v = MacVelocity::zeros(&grid);
        v.component_mut(0).fill(1.0);
        let dt = 0.25 * grid.dx();
        let mut scratch = NodeScratch::new(grid.cells());
        for open in [false, true] {
            let mut next = v.clone();
            let sides = [[open, false], [false; 2]];
            let scheme = AdvectionScheme::SemiLagrangian;
            advect_velocity_at_nodes(scheme, &v, dt, sides, &mut next, &mut scratch, None);
            let expected = if open { 0.75 } else { 1.0 };
            let u = next.component(0);
            for j in 0..16 {
                assert!(
                    (u[[0, j]] - expected).abs() < 1e-6,
                    "open {open}: {}",
                    u[[0, j]]
                );
                assert!((u[[8, j]] - 1.0).abs() < 1e-6);
            }
        }
    }
}
