//! Closed triangle meshes of simple solids, for tests and for scenes that
//! need a surface rather than a lattice.

/// The surface of the axis-aligned box from `lower` to `upper`: its 8
/// corners (corner `i` takes `upper` along the axes whose bit is set in `i`:
/// bit 0 for x, 1 for y, 2 for z) and 12 triangles wound counter-clockwise
/// seen from outside, so their normals point out.
pub fn box_surface(lower: [f64; 3], upper: [f64; 3]) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let corners = (0..8u32)
        .map(|i| std::array::from_fn(|a| if i >> a & 1 == 1 { upper[a] } else { lower[a] }))
        .collect();
    // The six faces as quadrilaterals, counter-clockwise from outside.
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let triangles = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    (corners, triangles)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The divergence theorem: `V = 1/3 sum over faces of (centroid . n) A`,
    /// which is `sum of det[a, b, c] / 6` over the triangles, counts the
    /// volume exactly, with the right sign only for outward normals.
    #[test]
    fn the_box_is_closed_and_faces_out() {
        let (v, t) = box_surface([1.0, -2.0, 0.5], [3.0, 1.0, 1.5]);
        let volume: f64 = t
            .iter()
            .map(|&[a, b, c]| {
                let (a, b, c) = (v[a as usize], v[b as usize], v[c as usize]);
                (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                    + a[2] * (b[0] * c[1] - b[1] * c[0]))
                    / 6.0
            })
            .sum();
        assert!((volume - 2.0 * 3.0 * 1.0).abs() < 1e-12, "{volume}");
        // Every edge is shared by exactly two triangles, once each way.
        let mut edges = std::collections::HashMap::new();
        for tri in &t {
            for k in 0..3 {
                *edges.entry((tri[k], tri[(k + 1) % 3])).or_insert(0) += 1;
            }
        }
        for (&(a, b), &n) in &edges {
            assert_eq!(n, 1);
            assert_eq!(edges.get(&(b, a)), Some(&1));
        }
    }
}
