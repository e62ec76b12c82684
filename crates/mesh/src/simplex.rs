//! Triangles and tetrahedra: orientation, measure, angles, edges and faces.
//!
//! A simplex is stored as `[u32; 4]` vertex ids, of which the first `D + 1` are
//! used; positive orientation means a positive determinant of the edge vectors
//! from vertex 0 (counter-clockwise triangles, right-handed tetrahedra).

/// No simplex / no vertex.
pub const NONE: u32 = u32::MAX;

/// Vertex pairs of the edges of a `D`-simplex.
pub fn edges<const D: usize>() -> &'static [[usize; 2]] {
    if D == 2 {
        &[[0, 1], [1, 2], [0, 2]]
    } else {
        &[[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]]
    }
}

/// Vertex lists of the facets (edges in 2D, triangles in 3D) of a `D`-simplex,
/// each opposite the vertex of the same index.
pub fn facets<const D: usize>() -> &'static [[usize; 3]] {
    if D == 2 {
        &[[1, 2, 0], [2, 0, 0], [0, 1, 0]]
    } else {
        &[[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]]
    }
}

/// `D!` times the signed measure of simplex `s` over integer `points`, exactly.
pub fn orient<const D: usize>(points: &[[i64; D]], s: &[u32; 4]) -> i128 {
    let p = |k: usize| -> &[i64] { &points[s[k] as usize][..] };
    let e = |k: usize, a: usize| -> i128 { i128::from(p(k)[a]) - i128::from(p(0)[a]) };
    if D == 2 {
        e(1, 0) * e(2, 1) - e(1, 1) * e(2, 0)
    } else {
        e(1, 0) * (e(2, 1) * e(3, 2) - e(2, 2) * e(3, 1))
            - e(1, 1) * (e(2, 0) * e(3, 2) - e(2, 2) * e(3, 0))
            + e(1, 2) * (e(2, 0) * e(3, 1) - e(2, 1) * e(3, 0))
    }
}

/// The signed area (2D) or volume (3D) of simplex `s`.
pub fn signed_measure<const D: usize>(positions: &[[f64; D]], s: &[u32; 4]) -> f64 {
    let corners: [[f64; D]; 4] = std::array::from_fn(|k| {
        if k <= D {
            positions[s[k] as usize]
        } else {
            [0.0; D]
        }
    });
    simplex_measure::<D>(&corners)
}

/// The signed measure of the simplex with corners `c[0..=D]`.
pub fn simplex_measure<const D: usize>(c: &[[f64; D]; 4]) -> f64 {
    let e = |k: usize, a: usize| -> f64 { c[k][..][a] - c[0][..][a] };
    if D == 2 {
        0.5 * (e(1, 0) * e(2, 1) - e(1, 1) * e(2, 0))
    } else {
        (e(1, 0) * (e(2, 1) * e(3, 2) - e(2, 2) * e(3, 1))
            - e(1, 1) * (e(2, 0) * e(3, 2) - e(2, 2) * e(3, 0))
            + e(1, 2) * (e(2, 0) * e(3, 1) - e(2, 1) * e(3, 0)))
            / 6.0
    }
}

/// The interior angles of a triangle (2D, three) or the dihedral angles of a
/// tetrahedron (3D, six, one per edge in [`edges`] order), in radians.
///
/// The dihedral angle at edge `(i, j)` of a tetrahedron is the angle between the
/// components of `x_k - x_i` and `x_l - x_i` normal to the edge, `k, l` being the
/// other two vertices.
pub fn dihedral_angles<const D: usize>(positions: &[[f64; D]], s: &[u32; 4]) -> Vec<f64> {
    let x = |k: usize| -> &[f64] { &positions[s[k] as usize][..] };
    let sub = |a: &[f64], b: &[f64]| -> [f64; 3] {
        std::array::from_fn(|d| if d < D { a[d] - b[d] } else { 0.0 })
    };
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let angle = |a: [f64; 3], b: [f64; 3]| {
        (dot(a, b) / (dot(a, a) * dot(b, b)).sqrt())
            .clamp(-1.0, 1.0)
            .acos()
    };
    if D == 2 {
        (0..3)
            .map(|i| angle(sub(x((i + 1) % 3), x(i)), sub(x((i + 2) % 3), x(i))))
            .collect()
    } else {
        edges::<3>()
            .iter()
            .map(|&[i, j]| {
                let others: Vec<usize> = (0..4).filter(|&k| k != i && k != j).collect();
                let e = sub(x(j), x(i));
                let normal_part = |v: [f64; 3]| {
                    let t = dot(v, e) / dot(e, e);
                    [v[0] - t * e[0], v[1] - t * e[1], v[2] - t * e[2]]
                };
                angle(
                    normal_part(sub(x(others[0]), x(i))),
                    normal_part(sub(x(others[1]), x(i))),
                )
            })
            .collect()
    }
}

/// The midpoint of integer points `a` and `b` (both on the lattice of a coarser
/// level, so the midpoint is integer too).
pub fn midpoint<const D: usize>(a: [i64; D], b: [i64; D]) -> [i64; D] {
    std::array::from_fn(|d| (a[d] + b[d]) / 2)
}

/// The squared length of the integer segment `a b`.
pub fn length2<const D: usize>(a: [i64; D], b: [i64; D]) -> i64 {
    (0..D).map(|d| (a[d] - b[d]) * (a[d] - b[d])).sum()
}

/// Barycentric weights of point `x` in the simplex with corners `c[0..=D]`
/// (entries past `D` are zero), by Cramer's rule on the edge vectors.
pub fn barycentric<const D: usize>(c: &[[f64; D]; 4], x: [f64; D]) -> [f64; 4] {
    let e = |k: usize| -> [f64; 3] {
        std::array::from_fn(|a| {
            if a < D {
                c[k][..][a] - c[0][..][a]
            } else {
                0.0
            }
        })
    };
    let r: [f64; 3] = std::array::from_fn(|a| if a < D { x[..][a] - c[0][..][a] } else { 0.0 });
    if D == 2 {
        let (e1, e2) = (e(1), e(2));
        let det = e1[0] * e2[1] - e1[1] * e2[0];
        let w1 = (r[0] * e2[1] - r[1] * e2[0]) / det;
        let w2 = (e1[0] * r[1] - e1[1] * r[0]) / det;
        return [1.0 - w1 - w2, w1, w2, 0.0];
    }
    let (e1, e2, e3) = (e(1), e(2), e(3));
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let (c23, c31, c12) = (cross(e2, e3), cross(e3, e1), cross(e1, e2));
    let det = dot(e1, c23);
    let (w1, w2, w3) = (dot(r, c23) / det, dot(r, c31) / det, dot(r, c12) / det);
    [1.0 - w1 - w2 - w3, w1, w2, w3]
}
