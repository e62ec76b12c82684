//! Level set equations on the material tree: motion in the normal direction
//! (erosion by melting or burning), reinitialisation and extrapolation, with
//! the Godunov upwind Hamiltonian (Osher and Fedkiw, *Level Set Methods and
//! Dynamic Implicit Surfaces*, sections 6.4 and 7.4) on the tree's stencils.
//! Erosion uses second-order ENO differences (Osher and Shu 1991) where the
//! tree is locally uniform and first-order ones elsewhere, with Heun's
//! (TVD Runge-Kutta 2) time step.

use super::MaterialTree;
use rayon::prelude::*;

/// One-sided differences `(D-, D+)` of `phi` at node `i` along `axis`; a side
/// beyond the box takes the other side's difference.
#[inline]
fn differences<const D: usize>(
    tree: &MaterialTree<D>,
    phi: &[f64],
    i: usize,
    axis: usize,
) -> (f64, f64) {
    let h = tree.spacing(i);
    let minus = tree.neighbour(phi, i, 2 * axis).map(|v| (phi[i] - v) / h);
    let plus = tree
        .neighbour(phi, i, 2 * axis + 1)
        .map(|v| (v - phi[i]) / h);
    match (minus, plus) {
        (Some(m), Some(p)) => (m, p),
        (Some(m), None) => (m, m),
        (None, Some(p)) => (p, p),
        (None, None) => (0.0, 0.0),
    }
}

/// The Godunov approximation of `|grad phi|` for a front moving with speed
/// `F` in `phi_t + F |grad phi| = 0`, upwinded for the sign of `F`.
#[inline]
fn godunov_gradient<const D: usize>(
    tree: &MaterialTree<D>,
    phi: &[f64],
    i: usize,
    positive_speed: bool,
) -> f64 {
    let mut sum = 0.0;
    for axis in 0..D {
        let (m, p) = differences(tree, phi, i, axis);
        let (a, b) = if positive_speed {
            (m.max(0.0), p.min(0.0))
        } else {
            (m.min(0.0), p.max(0.0))
        };
        sum += (a * a).max(b * b);
    }
    sum.sqrt()
}

/// The smaller in magnitude of `a` and `b` when they agree in sign, else zero.
#[inline]
fn minmod(a: f64, b: f64) -> f64 {
    if a * b <= 0.0 {
        0.0
    } else if a.abs() < b.abs() {
        a
    } else {
        b
    }
}

/// Undivided second differences `phi_- - 2 phi + phi_+` per node and axis
/// (zero at the box).
fn second_differences<const D: usize>(tree: &MaterialTree<D>, phi: &[f64]) -> Vec<[f64; D]> {
    (0..tree.node_count())
        .into_par_iter()
        .map(|i| {
            std::array::from_fn(|axis| {
                match (
                    tree.neighbour(phi, i, 2 * axis),
                    tree.neighbour(phi, i, 2 * axis + 1),
                ) {
                    (Some(m), Some(p)) => m - 2.0 * phi[i] + p,
                    _ => 0.0,
                }
            })
        })
        .collect()
}

/// The Godunov `|grad phi|` for a front moving into the negative side, from
/// second-order ENO one-sided differences: `D+- = (first difference) -+
/// minmod(second differences at i and at the neighbour) / (2 h)`, first order
/// where the neighbour is not a node at the same spacing.
#[inline]
fn eno_gradient_inward<const D: usize>(
    tree: &MaterialTree<D>,
    phi: &[f64],
    second: &[[f64; D]],
    i: usize,
) -> f64 {
    let h = tree.spacing(i);
    let mut sum = 0.0;
    for axis in 0..D {
        let (m1, p1) = differences(tree, phi, i, axis);
        let here = second[i][axis];
        let curve = |dir: usize| {
            tree.neighbour_node(i, dir)
                .map_or(0.0, |j| minmod(here, second[j as usize][axis]))
        };
        let minus = m1 + curve(2 * axis) / (2.0 * h);
        let plus = p1 - curve(2 * axis + 1) / (2.0 * h);
        let (a, b) = (minus.min(0.0), plus.max(0.0));
        sum += (a * a).max(b * b);
    }
    sum.sqrt()
}

/// Erodes the material (negative `phi`) for `dt` seconds: the boundary moves
/// into the material along its normal at `speed[i] >= 0` (m/s, per node), by
/// `phi_t = speed |grad phi|`. The level set only increases (material never
/// comes back): each substep ends with `phi <- max(phi_old, phi_new)`.
/// Substeps keep `speed dt <= h_i / 2` at every node. Returns the number of
/// substeps.
///
/// No node's boundary moves farther in one call than the deepest material
/// lies plus two of the largest cells: material that far in is gone either
/// way, so faster speeds are cut to that reach over `dt`, and the substeps
/// are bounded by the material's depth, not by `speed dt`.
pub fn erode<const D: usize>(
    tree: &MaterialTree<D>,
    phi: &mut [f64],
    speed: &[f64],
    dt: f64,
) -> usize {
    let deepest = phi.iter().fold(0.0_f64, |m, &p| m.max(-p));
    let widest = (0..tree.node_count())
        .map(|i| tree.spacing(i))
        .fold(0.0, f64::max);
    let reach = (deepest + 2.0 * widest) / dt;
    let speed: Vec<f64> = speed.iter().map(|&v| v.max(0.0).min(reach)).collect();
    let courant = (0..tree.node_count())
        .map(|i| speed[i] * dt / (0.5 * tree.spacing(i)))
        .fold(0.0, f64::max);
    let steps = (courant.ceil() as usize).max(1);
    let step = dt / steps as f64;
    let euler = |from: &[f64], out: &mut [f64]| {
        let second = second_differences(tree, from);
        out.par_iter_mut().enumerate().for_each(|(i, out)| {
            let v = speed[i];
            *out = if v > 0.0 {
                from[i] + step * v * eno_gradient_inward(tree, from, &second, i)
            } else {
                from[i]
            };
        });
    };
    let mut first = phi.to_vec();
    let mut second = phi.to_vec();
    for _ in 0..steps {
        euler(phi, &mut first);
        euler(&first, &mut second);
        phi.par_iter_mut()
            .zip(&second)
            .for_each(|(p, &s)| *p = p.max(0.5 * (*p + s)));
    }
    steps
}

/// Reinitialises `phi` to a signed distance within about `band` cells of the
/// zero level set (Sussman, Smereka and Osher 1994), keeping the zero level set
/// where it is: nodes next to a sign change take `phi0 / |grad phi0|` (the
/// subcell estimate of Russo and Smereka 2000) and stay fixed; the others within
/// `band + 1` of their spacings follow `phi_t + S(phi0) (|grad phi| - 1) = 0`
/// with the local step `h_i / 2`; farther ones keep their values.
pub fn reinitialize<const D: usize>(tree: &MaterialTree<D>, phi: &mut [f64], band: usize) {
    let n = tree.node_count();
    let original = phi.to_vec();
    let fixed: Vec<Option<f64>> = (0..n)
        .into_par_iter()
        .map(|i| {
            let p0 = original[i];
            let h = tree.spacing(i);
            let mut crosses = false;
            let mut slope: f64 = 1e-12;
            for axis in 0..D {
                let minus = tree.neighbour(&original, i, 2 * axis);
                let plus = tree.neighbour(&original, i, 2 * axis + 1);
                for v in [minus, plus].into_iter().flatten() {
                    crosses |= (v < 0.0) != (p0 < 0.0);
                }
                let diff = match (minus, plus) {
                    (Some(m), Some(p)) => {
                        let central = (p - m).abs() / (2.0 * h);
                        central.max((p - p0).abs() / h).max((p0 - m).abs() / h)
                    }
                    (Some(m), None) => (p0 - m).abs() / h,
                    (None, Some(p)) => (p - p0).abs() / h,
                    (None, None) => 0.0,
                };
                slope = slope.max(diff);
            }
            crosses.then_some(p0 / slope)
        })
        .collect();
    for (p, f) in phi.iter_mut().zip(&fixed) {
        if let Some(v) = f {
            *p = *v;
        }
    }
    // Only the band moves: farther nodes keep their values.
    let active: Vec<bool> = (0..n)
        .into_par_iter()
        .map(|i| fixed[i].is_none() && original[i].abs() < (band as f64 + 1.0) * tree.spacing(i))
        .collect();
    let mut next = phi.to_vec();
    for _ in 0..2 * band.max(1) {
        next.par_iter_mut().enumerate().for_each(|(i, out)| {
            if !active[i] {
                *out = phi[i];
                return;
            }
            let p0 = original[i];
            let h = tree.spacing(i);
            let sign = p0 / (p0 * p0 + h * h).sqrt();
            let g = godunov_gradient(tree, phi, i, sign > 0.0);
            *out = phi[i] - 0.5 * h * sign * (g - 1.0);
        });
        phi.copy_from_slice(&next);
    }
}

/// Extends `values` from the nodes where `known` holds into the others, constant
/// along the normals of `phi` away from the known region: each unknown node, in
/// order of increasing `|phi|` distance from the known side, takes the upwind
/// weighted mean `sum_a |n_a| q_a / sum_a |n_a|` of its neighbours closer to the
/// known region (the steady state of `q_t + n . grad q = 0`; Adalsteinsson and
/// Sethian 1999). `known` is updated.
pub fn extrapolate<const D: usize>(
    tree: &MaterialTree<D>,
    phi: &[f64],
    values: &mut [f64],
    known: &mut [bool],
) {
    let mut order: Vec<u32> = (0..tree.node_count() as u32)
        .filter(|&i| !known[i as usize])
        .collect();
    order.sort_by(|&a, &b| phi[a as usize].abs().total_cmp(&phi[b as usize].abs()));
    for _pass in 0..2 {
        for &i in &order {
            let i = i as usize;
            if known[i] {
                continue;
            }
            let mut sum = 0.0;
            let mut weight = 0.0;
            let mut fallback = (0.0, 0.0);
            for axis in 0..D {
                let mut best: Option<(f64, f64)> = None;
                for dir in [2 * axis, 2 * axis + 1] {
                    if !tree.neighbour_known(known, i, dir) {
                        continue;
                    }
                    let (Some(q), Some(p)) =
                        (tree.neighbour(values, i, dir), tree.neighbour(phi, i, dir))
                    else {
                        continue;
                    };
                    fallback = (fallback.0 + q, fallback.1 + 1.0);
                    // Upwind: the neighbour nearer the known region.
                    if p.abs() < phi[i].abs() && best.is_none_or(|b| p.abs() < b.1) {
                        best = Some((q, p.abs()));
                    }
                }
                if let Some((q, p)) = best {
                    let w = (phi[i].abs() - p).max(0.0) / tree.spacing(i);
                    sum += w * q;
                    weight += w;
                }
            }
            if weight > 0.0 {
                values[i] = sum / weight;
                known[i] = true;
            } else if fallback.1 > 0.0 {
                values[i] = fallback.0 / fallback.1;
                known[i] = true;
            }
        }
    }
}
