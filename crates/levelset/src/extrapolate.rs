//! Extrapolation of a field from where it is known into a band around it.

use crate::Array;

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
    let shape = values.shape();
    let strides = values.strides();
    let n = values.len();
    assert_eq!(known.len(), n, "one flag per entry");
    let mut frontier: Vec<usize> = Vec::new();
    let mut filled = 0;
    for _ in 0..layers {
        frontier.clear();
        for c in 0..n {
            if known[c] {
                continue;
            }
            let index = values.unravel(c);
            let mut sum = 0.0f64;
            let mut count = 0;
            for a in 0..D {
                if index[a] > 0 && known[c - strides[a]] {
                    sum += f64::from(values.as_slice()[c - strides[a]]);
                    count += 1;
                }
                if index[a] + 1 < shape[a] && known[c + strides[a]] {
                    sum += f64::from(values.as_slice()[c + strides[a]]);
                    count += 1;
                }
            }
            if count > 0 {
                values.as_mut_slice()[c] = (sum / count as f64) as f32;
                frontier.push(c);
            }
        }
        if frontier.is_empty() {
            break;
        }
        for &c in &frontier {
            known[c] = true;
        }
        filled += frontier.len();
    }
    filled
}

#[cfg(test)]
mod tests {
    use super::*;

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
