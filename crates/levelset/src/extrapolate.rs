//! Extrapolation of a field from where it is known into a band around it.

use crate::Array;
use rayon::prelude::*;

/// Extends `values` from the entries where `known` holds into `layers` rings of
/// neighbours: each new ring takes, entry by entry, the mean of its already known
/// face neighbours (the breadth-first extrapolation of Bridson, *Fluid Simulation
/// for Computer Graphics*, section 4.4). `known` is updated to cover the rings.
/// Returns the number of entries filled.
///
/// Used to carry a liquid's velocity into the air, so that advection and the
/// level set see a velocity continuous across the free surface, and to fill
/// level sets and temperatures beyond where they were computed.
pub fn extrapolate<const D: usize>(
    values: &mut Array<f32, D>,
    known: &mut [bool],
    layers: usize,
) -> usize {
    let n = values.len();
    assert_eq!(known.len(), n, "one flag per entry");
    if layers == 0 {
        return 0;
    }
    let shape = values.shape();
    let strides = values.strides();
    // The face neighbours of entry `c`.
    let neighbours = move |c: usize| {
        let index = crate::array::unravel(c, &shape, &strides);
        (0..2 * D).filter_map(move |dir| {
            let a = dir / 2;
            if dir % 2 == 0 {
                (index[a] > 0).then(|| c - strides[a])
            } else {
                (index[a] + 1 < shape[a]).then(|| c + strides[a])
            }
        })
    };
    // The first ring: unknown entries beside a known one, in entry order
    // (found in parallel). Later rings lie beside the ring before, so only
    // its neighbours are looked at; each ring reads only entries known
    // before it, so the order within a ring does not matter.
    let mut ring: Vec<usize> = (0..n)
        .into_par_iter()
        .with_min_len(4096)
        .filter(|&c| !known[c] && neighbours(c).any(|m| known[m]))
        .collect();
    let mut queued = vec![false; 0];
    let mut filled = 0;
    for layer in 0..layers {
        if ring.is_empty() {
            break;
        }
        let data = values.as_slice();
        let known_now = &*known;
        let means: Vec<f32> = ring
            .par_iter()
            .with_min_len(1024)
            .map(|&c| {
                let (sum, count) = neighbours(c)
                    .filter(|&m| known_now[m])
                    .fold((0.0f64, 0usize), |(s, k), m| {
                        (s + f64::from(data[m]), k + 1)
                    });
                (sum / count as f64) as f32
            })
            .collect();
        let slice = values.as_mut_slice();
        for (&c, &mean) in ring.iter().zip(&means) {
            slice[c] = mean;
            known[c] = true;
        }
        filled += ring.len();
        if layer + 1 == layers {
            break;
        }
        if queued.is_empty() {
            queued = vec![false; n];
        }
        let mut next = Vec::new();
        for &c in &ring {
            for m in neighbours(c) {
                if !known[m] && !queued[m] {
                    queued[m] = true;
                    next.push(m);
                }
            }
        }
        for &m in &next {
            queued[m] = false;
        }
        ring = next;
    }
    filled
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sweep as defined: every layer visits every unknown entry.
    fn extrapolate_by_sweeps<const D: usize>(
        values: &mut Array<f32, D>,
        known: &mut [bool],
        layers: usize,
    ) {
        let (shape, strides) = (values.shape(), values.strides());
        for _ in 0..layers {
            let mut ring = Vec::new();
            for c in 0..values.len() {
                if known[c] {
                    continue;
                }
                let index = values.unravel(c);
                let (mut sum, mut count) = (0.0f64, 0);
                for a in 0..D {
                    for m in [
                        (index[a] > 0).then(|| c - strides[a]),
                        (index[a] + 1 < shape[a]).then(|| c + strides[a]),
                    ]
                    .into_iter()
                    .flatten()
                    {
                        if known[m] {
                            sum += f64::from(values.as_slice()[m]);
                            count += 1;
                        }
                    }
                }
                if count > 0 {
                    ring.push((c, (sum / count as f64) as f32));
                }
            }
            for (c, v) in ring {
                values.as_mut_slice()[c] = v;
                known[c] = true;
            }
        }
    }

    #[test]
    fn rings_grown_from_the_last_ring_match_full_sweeps_exactly() {
        // Known entries scattered irregularly through a 3D block, values varied.
        let shape = [13, 9, 11];
        let pick = |c: usize| (c * 2654435761) % 97 < 6;
        let start = Array::from_fn_par(shape, |[i, j, k]| (i as f32).sin() + 0.1 * (j * k) as f32);
        let known_at_start: Vec<bool> = (0..start.len()).map(pick).collect();
        let mut fast = start.clone();
        let mut fast_known = known_at_start.clone();
        let filled = extrapolate(&mut fast, &mut fast_known, 3);
        let mut slow = start;
        let mut slow_known = known_at_start.clone();
        extrapolate_by_sweeps(&mut slow, &mut slow_known, 3);
        assert_eq!(fast.as_slice(), slow.as_slice());
        assert_eq!(fast_known, slow_known);
        let newly = fast_known
            .iter()
            .zip(&known_at_start)
            .filter(|(a, b)| **a && !**b)
            .count();
        assert_eq!(filled, newly);
        assert!(
            fast_known.iter().any(|k| !k),
            "three layers should not reach everywhere"
        );
    }

    #[test]
    fn constants_are_extended_exactly_and_only_as_far_as_asked() {
        let mut values = Array::new([10, 10], 0.0f32);
        let mut known = vec![false; 100];
        for j in 0..10 {
            values[[2, j]] = 3.5;
            known[2 * 10 + j] = true;
        }
        let filled = extrapolate(&mut values, &mut known, 3);
        // Rows 0, 1 below and 3, 4, 5 above: 5 rows of 10.
        assert_eq!(filled, 50);
        assert!((0..6).all(|i| (0..10).all(|j| values[[i, j]] == 3.5)));
        assert!((6..10).all(|i| (0..10).all(|j| values[[i, j]] == 0.0)));
    }

    #[test]
    fn a_linear_ramp_is_continued_by_the_nearest_known_values() {
        // Known on the left half: each extrapolated entry copies its only known
        // neighbour, so the field is held constant along the extrapolation direction.
        let mut values =
            Array::from_fn_par([8, 4], |[i, j]| if i < 4 { (i + j) as f32 } else { 0.0 });
        let mut known: Vec<bool> = (0..32).map(|c| c / 4 < 4).collect();
        extrapolate(&mut values, &mut known, 4);
        for i in 4..8 {
            for j in 0..4 {
                assert!((values[[i, j]] - (3 + j) as f32).abs() < 1e-6);
            }
        }
    }
}
