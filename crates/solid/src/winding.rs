//! The generalized winding number of a closed triangle mesh (Jacobson,
//! Kavan and Sorkine-Hornung 2013): the signed solid angle the surface
//! subtends at a point, over 4 pi. It is 1 inside an outward-oriented closed
//! surface and 0 outside, whatever the triangles' shapes, so it decides
//! inside from outside where a nearest-feature test, which trusts the normal
//! of the one triangle, edge or vertex nearest the point, can be fooled by
//! slivers.

use nalgebra::Vector3;

/// The winding number at `p` of the surface made of `triangles` (their corners): the sum
/// over the triangles of their signed solid angles at `p` (Van Oosterom and
/// Strackee 1983, `tan(Omega / 2) = a . (b x c) / (|a||b||c| + (a.b)|c| +
/// (b.c)|a| + (c.a)|b|)` with `a, b, c` the corners relative to `p`), over
/// 4 pi.
pub fn winding_number<I>(triangles: I, p: &Vector3<f64>) -> f64
where
    I: IntoIterator<Item = [Vector3<f64>; 3]>,
{
    let mut total = 0.0;
    for corners in triangles {
        let [a, b, c] = corners.map(|x| x - p);
        let (la, lb, lc) = (a.norm(), b.norm(), c.norm());
        let numerator = a.dot(&b.cross(&c));
        let denominator = la * lb * lc + a.dot(&b) * lc + b.dot(&c) * la + c.dot(&a) * lb;
        total += 2.0 * numerator.atan2(denominator);
    }
    total / (4.0 * std::f64::consts::PI)
}

#[cfg(test)]
mod tests {
    use super::*;
    use meltburn_mesh::primitives;

    fn corners(points: &[[f64; 3]], triangles: &[[u32; 3]]) -> Vec<[Vector3<f64>; 3]> {
        triangles
            .iter()
            .map(|t| t.map(|v| Vector3::from(points[v as usize])))
            .collect()
    }

    #[test]
    fn a_closed_box_winds_once_around_its_inside_and_not_around_its_outside() {
        let (points, triangles) = primitives::box_surface([0.0; 3], [1.0, 2.0, 0.5]);
        let surface = corners(&points, &triangles);
        for (p, expected) in [
            ([0.5, 1.0, 0.25], 1.0),
            ([0.01, 1.99, 0.49], 1.0),
            ([1.5, 1.0, 0.25], 0.0),
            ([-0.01, -0.01, -0.01], 0.0),
            ([0.5, 3.0, 0.25], 0.0),
        ] {
            let w = winding_number(surface.iter().copied(), &Vector3::from(p));
            assert!((w - expected).abs() < 1e-9, "{p:?}: {w}");
        }
    }
}
