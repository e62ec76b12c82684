//! Lumped masses whose centre is the material's.
//!
//! Lumping gives each vertex a quarter of its elements' mass. Where the
//! material fills an element only in part (a body embedded in a coarser
//! mesh) that mass sits at the element's centroid, not at the centroid of
//! the part it fills, and each element's least share of mass (`LEAST_FILL` in
//! `tetrahedra.rs`) moves some further out: the body's centre of mass is
//! off the centroid of its embedded volume, where the fluid's buoyancy
//! acts. A body as dense as the water then turns about the gap and drifts
//! (measured: 0.4 rad/s and 1.7e-2 m/s in 2 s for a cube offset from the
//! lattice, against 1e-7 m/s for one on it).
//!
//! The masses are reweighted linearly, `m_i' = m_i (1 + g . r_i)` with
//! `r_i = x_i - c` about their centre `c`: the total is kept, and
//! `g = J^-1 M (c_material - c)`, with `J = sum m_i r_i r_i^T`, moves the
//! centre exactly onto the material's. It is the smallest such change in the
//! mass-weighted least-squares sense.

use nalgebra::{Matrix3, Vector3};

/// A reweighting that would take a vertex below this fraction of its mass
/// is not made (the gap is then not a lumping error but a body much
/// smaller than its elements).
const LEAST_FACTOR: f64 = 0.25;

/// Reweights `mass` (at positions `x`) so that its centre is `centroid`,
/// keeping the total.
pub(crate) fn match_centroid(mass: &mut [f64], x: &[[f64; 3]], centroid: Vector3<f64>) {
    let total: f64 = mass.iter().sum();
    if total <= 0.0 || mass.len() != x.len() {
        return;
    }
    let centre = mass
        .iter()
        .zip(x)
        .fold(Vector3::zeros(), |c, (&m, p)| c + m * Vector3::from(*p))
        / total;
    let spread = mass.iter().zip(x).fold(Matrix3::zeros(), |j, (&m, p)| {
        let r = Vector3::from(*p) - centre;
        j + m * r * r.transpose()
    });
    let Some(inverse) = spread.try_inverse() else {
        return;
    };
    let g = inverse * (total * (centroid - centre));
    let factor = |p: &[f64; 3]| 1.0 + g.dot(&(Vector3::from(*p) - centre));
    if mass
        .iter()
        .zip(x)
        .any(|(&m, p)| m > 0.0 && factor(p) < LEAST_FACTOR)
    {
        return;
    }
    for (m, p) in mass.iter_mut().zip(x) {
        *m *= factor(p);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_centre_moves_onto_the_centroid_and_the_total_stays() {
        let x: Vec<[f64; 3]> = (0..27)
            .map(|i| [(i % 3) as f64, (i / 3 % 3) as f64, (i / 9) as f64])
            .collect();
        let mut mass: Vec<f64> = (0..27).map(|i| 1.0 + 0.1 * (i % 5) as f64).collect();
        let total: f64 = mass.iter().sum();
        let target = Vector3::new(1.05, 0.97, 1.02);
        match_centroid(&mut mass, &x, target);
        let after: f64 = mass.iter().sum();
        let centre = mass
            .iter()
            .zip(&x)
            .fold(Vector3::zeros(), |c, (&m, p)| c + m * Vector3::from(*p))
            / after;
        assert!((after - total).abs() < 1e-12 * total);
        assert!((centre - target).norm() < 1e-12, "{centre}");
        assert!(mass.iter().all(|&m| m > 0.0));
    }
}
