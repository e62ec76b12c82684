//! Mesh quality and conformity.
//!
//! Red children of a BCC tetrahedron are BCC tetrahedra of half the spacing
//! (dihedral angles 60 and 90 degrees), and BCS triangles stay right isosceles
//! (45, 45, 90). Green children are the only other elements; enumerating every
//! allowed green pattern of one BCC tetrahedron (all lattice tetrahedra are
//! congruent) bounds every element of every red-green BCC mesh:
//! [`GREEN_DIHEDRAL_RANGE_3D`]. In 2D, the bisection of a BCS triangle's
//! hypotenuse gives two half-spacing BCS triangles, and the bisection of a leg
//! gives triangles with angles between [`GREEN_ANGLE_RANGE_2D`].

use crate::RedGreenMesh;
use crate::simplex::{dihedral_angles, facets, signed_measure};
use rustc_hash::FxHashMap;

/// Smallest and largest dihedral angles, in degrees, of any element of a
/// red-green BCC mesh: 30 and 90 + atan(1/2) = 116.57, reached by green children
/// (see the test
/// `green_children_of_a_bcc_tetrahedron_stay_within_the_documented_range`, which
/// enumerates every allowed pattern). Red elements have 60 and 90 only.
pub const GREEN_DIHEDRAL_RANGE_3D: (f64, f64) = (30.0, 116.56505117707799);

/// Smallest and largest angles, in degrees, of any element of a red-green BCS
/// mesh, from the same enumeration in 2D. Red elements have 45 and 90 only.
pub const GREEN_ANGLE_RANGE_2D: (f64, f64) = (18.43494882292201, 116.56505117707799);

/// The smallest and largest angle (dihedral in 3D), in degrees, over the elements.
pub fn angle_range<const D: usize>(mesh: &RedGreenMesh<D>) -> (f64, f64) {
    let positions: Vec<[f64; D]> = (0..mesh.vertex_capacity() as u32)
        .map(|v| mesh.position(v))
        .collect();
    mesh.elements()
        .iter()
        .flat_map(|s| dihedral_angles::<D>(&positions, s))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), a| {
            (lo.min(a.to_degrees()), hi.max(a.to_degrees()))
        })
}

/// How the elements fit together.
#[derive(Clone, Debug, PartialEq)]
pub struct Census {
    /// Sum of element measures (area or volume).
    pub measure: f64,
    /// Total measure of facets that belong to one element only.
    pub boundary_measure: f64,
    /// Facets shared by more than two elements.
    pub overfull_facets: usize,
    /// Elements with non-positive orientation.
    pub inverted: usize,
}

/// Counts facets of `simplices` over `positions`.
///
/// A conforming mesh of a region has no overfull facet, no inverted element, and
/// single-owner facets exactly on the region's boundary: a T-junction leaves a
/// large facet facing two small ones, all three owned once, so the boundary
/// measure exceeds the region's.
pub fn census<const D: usize>(positions: &[[f64; D]], simplices: &[[u32; 4]]) -> Census {
    let mut owners: FxHashMap<[u32; 3], u32> = FxHashMap::default();
    let mut measure = 0.0;
    let mut inverted = 0;
    for s in simplices {
        let m = signed_measure::<D>(positions, s);
        if m <= 0.0 {
            inverted += 1;
        }
        measure += m;
        for f in facets::<D>() {
            let mut key = [s[f[0]], s[f[1]], if D == 3 { s[f[2]] } else { u32::MAX }];
            key.sort_unstable();
            *owners.entry(key).or_insert(0) += 1;
        }
    }
    let mut boundary_measure = 0.0;
    let mut overfull_facets = 0;
    for (key, count) in owners {
        if count > 2 {
            overfull_facets += 1;
        }
        if count == 1 {
            boundary_measure += facet_measure::<D>(positions, &key);
        }
    }
    Census {
        measure,
        boundary_measure,
        overfull_facets,
        inverted,
    }
}

fn facet_measure<const D: usize>(positions: &[[f64; D]], key: &[u32; 3]) -> f64 {
    let p = |k: usize| -> [f64; 3] {
        let x = &positions[key[k] as usize][..];
        std::array::from_fn(|d| if d < D { x[d] } else { 0.0 })
    };
    let (a, b) = (p(0), p(1));
    let e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    if D == 2 {
        return (e1[0] * e1[0] + e1[1] * e1[1]).sqrt();
    }
    let c = p(2);
    let e2 = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let n = [
        e1[1] * e2[2] - e1[2] * e2[1],
        e1[2] * e2[0] - e1[0] * e2[2],
        e1[0] * e2[1] - e1[1] * e2[0],
    ];
    0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt()
}

/// Checks that `mesh` tiles exactly the region of its unrefined lattice: the
/// same measure and boundary, no overfull facet, no inverted element.
pub fn check_conforming<const D: usize>(mesh: &RedGreenMesh<D>) -> Result<(), String> {
    let (points, roots) = mesh.lattice().simplices();
    let root_positions: Vec<[f64; D]> =
        points.iter().map(|&p| mesh.lattice().position(p)).collect();
    let expected = census::<D>(&root_positions, &roots);
    let positions: Vec<[f64; D]> = (0..mesh.vertex_capacity() as u32)
        .map(|v| mesh.position(v))
        .collect();
    let got = census::<D>(&positions, mesh.elements());
    let tolerance = 1e-9 * expected.boundary_measure.max(expected.measure);
    if got.overfull_facets > 0
        || got.inverted > 0
        || (got.measure - expected.measure).abs() > tolerance
        || (got.boundary_measure - expected.boundary_measure).abs() > tolerance
    {
        return Err(format!(
            "the mesh does not conform: {got:?}, expected the lattice's {expected:?}"
        ));
    }
    Ok(())
}
