//! Red and green refinement patterns of one simplex (Losasso et al. 2006,
//! figures 2 and 6; Molino et al. 2003).
//!
//! Children are built from the parent's vertex list by substituting edge
//! midpoints, then oriented positively by the exact integer orientation test.

use crate::simplex::{edges, length2, orient};

/// The green pattern an element takes for the set of its split edges.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Green {
    /// No edge is split: the element is its own child.
    Whole,
    /// One edge is split: two children.
    Edge(usize),
    /// Two opposite edges are split (3D): four children around the segment
    /// between the two midpoints.
    Opposite(usize, usize),
    /// The three edges of one face are split (3D): four children.
    Face(usize),
    /// Two edges of one face are split (3D): the third must be split too, then
    /// the face pattern applies.
    CompleteFace(usize),
    /// Any other set: the element must be red refined instead.
    Red,
}

/// Edge indices of the faces (012), (013), (023) and (123) of a tetrahedron, in
/// [`edges`] numbering.
pub(crate) const FACE_EDGES: [[usize; 3]; 4] = [[0, 1, 3], [0, 2, 4], [1, 2, 5], [3, 4, 5]];
const FACE_VERTICES: [[usize; 3]; 4] = [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]];
const OPPOSITE: [usize; 6] = [5, 4, 3, 2, 1, 0];

/// The pattern for split-edge bit mask `split` (bit `e` for edge `e` of
/// [`edges`]).
pub fn classify<const D: usize>(split: u8) -> Green {
    let count = split.count_ones();
    if count == 0 {
        return Green::Whole;
    }
    if count == 1 {
        return Green::Edge(split.trailing_zeros() as usize);
    }
    if D == 2 || count > 3 {
        return Green::Red;
    }
    if count == 2 {
        let first = split.trailing_zeros() as usize;
        let second = (split & !(1 << first)).trailing_zeros() as usize;
        if OPPOSITE[first] == second {
            return Green::Opposite(first, second);
        }
        for face in &FACE_EDGES {
            if face.contains(&first) && face.contains(&second) {
                let third = face.iter().copied().find(|&e| e != first && e != second);
                return third.map_or(Green::Red, Green::CompleteFace);
            }
        }
        return Green::Red;
    }
    FACE_EDGES
        .iter()
        .position(|face| face.iter().all(|&e| split & (1 << e) != 0))
        .map_or(Green::Red, Green::Face)
}

fn fix<const D: usize>(points: &[[i64; D]], mut s: [u32; 4]) -> [u32; 4] {
    if orient::<D>(points, &s) < 0 {
        s.swap(0, 1);
    }
    s
}

/// The `2^D` red children of `s`: four triangles of the half-spacing BCS lattice
/// (the hypotenuse is bisected, then each half again), or eight tetrahedra with
/// the octahedral core split along its shortest diagonal, which keeps them on the
/// half-spacing BCC lattice. `m[e]` is the id of the midpoint of edge `e` of
/// [`edges`]; `points` holds every id. Only the first `2^D` children are used.
pub fn red_children<const D: usize>(
    s: &[u32; 4],
    m: &[u32; 6],
    points: &[[i64; D]],
) -> [[u32; 4]; 8] {
    let mut out = [[0u32; 4]; 8];
    // Edge index of the vertex pair (i, j).
    let edge = |i: usize, j: usize| -> usize {
        edges::<D>()
            .iter()
            .position(|&[a, b]| (a, b) == (i.min(j), i.max(j)))
            .unwrap_or(0)
    };
    if D == 2 {
        let p = |k: usize| points[s[k] as usize];
        let h = (0..3)
            .max_by_key(|&k| length2(p(k), p((k + 1) % 3)))
            .unwrap_or(0);
        let [ia, ib, ic] = [h, (h + 1) % 3, (h + 2) % 3];
        let [a, b, c] = [s[ia], s[ib], s[ic]];
        let (mab, mac, mbc) = (m[edge(ia, ib)], m[edge(ia, ic)], m[edge(ib, ic)]);
        let children = [
            [a, mab, mac, 0],
            [mab, c, mac, 0],
            [mab, mbc, c, 0],
            [mab, b, mbc, 0],
        ];
        for (o, c) in out.iter_mut().zip(children) {
            *o = fix(points, c);
        }
        return out;
    }
    for corner in 0..4 {
        let mut child = *s;
        for other in 0..4 {
            if other != corner {
                child[other] = m[edge(corner, other)];
            }
        }
        out[corner] = fix(points, child);
    }
    // The three diagonals of the core join opposite edges' midpoints; the other
    // four midpoints ring each of them.
    const RINGS: [([usize; 2], [usize; 4]); 3] = [
        ([0, 5], [1, 2, 4, 3]),
        ([1, 4], [0, 2, 5, 3]),
        ([2, 3], [0, 1, 5, 4]),
    ];
    let (diagonal, ring) = RINGS
        .iter()
        .min_by_key(|(d, _)| length2(points[m[d[0]] as usize], points[m[d[1]] as usize]))
        .copied()
        .unwrap_or(RINGS[0]);
    for k in 0..4 {
        let child = [
            m[diagonal[0]],
            m[diagonal[1]],
            m[ring[k]],
            m[ring[(k + 1) % 4]],
        ];
        out[4 + k] = fix(points, child);
    }
    out
}

/// Appends the green children of `s` for `pattern` to `out`; `midpoint(e)` is the
/// id of the midpoint of edge `e`. [`Green::Whole`] appends `s` itself.
pub fn green_children<const D: usize>(
    s: &[u32; 4],
    pattern: Green,
    points: &[[i64; D]],
    midpoint: &dyn Fn(usize) -> u32,
    out: &mut Vec<[u32; 4]>,
) {
    let bisect = |t: [u32; 4], e: usize, out: &mut Vec<[u32; 4]>| {
        let [i, j] = edges::<D>()[e];
        let (a, b) = (s[i], s[j]);
        let m = midpoint(e);
        let ia = t.iter().position(|&v| v == a).unwrap_or(0);
        let ib = t.iter().position(|&v| v == b).unwrap_or(0);
        let mut first = t;
        first[ib] = m;
        let mut second = t;
        second[ia] = m;
        out.push(fix(points, first));
        out.push(fix(points, second));
    };
    match pattern {
        Green::Whole => out.push(*s),
        Green::Edge(e) => bisect(*s, e, out),
        Green::Opposite(e, f) => {
            let mut halves = Vec::with_capacity(2);
            bisect(*s, e, &mut halves);
            for h in halves {
                bisect(h, f, out);
            }
        }
        Green::Face(f) => {
            let [i, j, k] = FACE_VERTICES[f];
            let mid = |a: usize, b: usize| -> u32 {
                let e = edges::<3>()
                    .iter()
                    .position(|&[p, q]| (p, q) == (a.min(b), a.max(b)))
                    .unwrap_or(0);
                midpoint(e)
            };
            let (mij, mik, mjk) = (mid(i, j), mid(i, k), mid(j, k));
            let with = |subs: &[(usize, u32)]| {
                let mut t = *s;
                for &(v, id) in subs {
                    t[v] = id;
                }
                fix(points, t)
            };
            out.push(with(&[(j, mij), (k, mik)]));
            out.push(with(&[(i, mij), (k, mjk)]));
            out.push(with(&[(i, mik), (j, mjk)]));
            out.push(with(&[(i, mij), (j, mjk), (k, mik)]));
        }
        Green::CompleteFace(_) | Green::Red => {
            unreachable!("resolved by the closure before elements are built")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patterns_follow_the_split_edges() {
        assert_eq!(classify::<3>(0), Green::Whole);
        assert_eq!(classify::<3>(0b100), Green::Edge(2));
        assert_eq!(classify::<3>(0b100001), Green::Opposite(0, 5));
        assert_eq!(classify::<3>(0b000011), Green::CompleteFace(3));
        assert_eq!(classify::<3>(0b001011), Green::Face(0));
        assert_eq!(classify::<3>(0b100011), Green::Red);
        assert_eq!(classify::<3>(0b111100), Green::Red);
        assert_eq!(classify::<2>(0b10), Green::Edge(1));
        assert_eq!(classify::<2>(0b11), Green::Red);
    }
}
