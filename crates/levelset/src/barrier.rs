//! Thin sheets that nothing carried by the flow crosses (Guendelman, Selle,
//! Losasso and Fedkiw 2005, section 4: the crossing test).
//!
//! A cloth or shell is thinner than a grid cell, so the grid alone cannot
//! tell its two sides apart: a semi-Lagrangian back-trace from one side can
//! end on the other, and a multilinear sample near the sheet blends values
//! from both. Guendelman et al. cast a ray along each: a characteristic that
//! meets the sheet stops just short of it, on the side it started from, and
//! a sample takes only the stencil values it sees (those whose segment to
//! the sample point does not meet the sheet), reweighted to sum to one; if
//! it sees none, it keeps the value where the characteristic started.
//!
//! [`Barrier`] is what a solver asks; [`Sheets`] answers it for triangles in
//! three dimensions, bucketed by the cells of the fluid's grid.

use crate::Grid;
use crate::sample::{Boundary, bracket};

/// Something the flow does not cross.
pub trait Barrier<const D: usize>: Sync + Send {
    /// Where the segment from `from` to `to` first meets the barrier, as the
    /// fraction of the way along it (0 to 1); `None` where it does not.
    fn crossing(&self, from: [f64; D], to: [f64; D]) -> Option<f64>;

    /// Whether `point` may lie within a cell of the barrier: where this is
    /// false, no segment from `point` shorter than a cell meets it (the test
    /// that keeps the far field at the cost of the plain solver).
    fn near(&self, point: [f64; D]) -> bool;

    /// Whether each segment from `from` to `to[i]` meets the barrier, into
    /// `blocked[i]` (the sample stencil's segments, all from one point: an
    /// implementation may gather what they may meet once).
    fn blocked(&self, from: [f64; D], to: &[[f64; D]], blocked: &mut [bool]) {
        for (end, hidden) in to.iter().zip(blocked) {
            *hidden = self.crossing(from, *end).is_some();
        }
    }
}

/// Fraction of a cell a clipped characteristic stops short of the barrier.
pub const CLIP_MARGIN: f64 = 1e-3;

/// The end of the segment from `from` toward `to` that stays on `from`'s
/// side of `barrier`: `to` itself, or the point [`CLIP_MARGIN`] cells
/// (of size `dx`) short of where the segment first meets the barrier.
pub fn clip<const D: usize>(
    barrier: &dyn Barrier<D>,
    from: [f64; D],
    to: [f64; D],
    dx: f64,
) -> [f64; D] {
    let length = (0..D)
        .map(|a| (to[a] - from[a]).powi(2))
        .sum::<f64>()
        .sqrt();
    if length <= dx && !barrier.near(from) {
        return to;
    }
    match barrier.crossing(from, to) {
        None => to,
        Some(t) => {
            let t = (t - CLIP_MARGIN * dx / length.max(f64::MIN_POSITIVE)).max(0.0);
            std::array::from_fn(|a| from[a] + t * (to[a] - from[a]))
        }
    }
}

/// The samples of a multilinear stencil that a point sees past a barrier,
/// with weights that sum to one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VisibleStencil<const D: usize> {
    /// Indices of the stencil's samples (the first `count` hold).
    pub samples: [[usize; D]; 8],
    /// Their weights.
    pub weights: [f64; 8],
    /// How many samples there are.
    pub count: usize,
}

impl<const D: usize> VisibleStencil<D> {
    /// `sum w value(sample)` over the visible samples.
    pub fn blend(&self, value: impl Fn([usize; D]) -> f64) -> f64 {
        (0..self.count)
            .map(|s| self.weights[s] * value(self.samples[s]))
            .sum()
    }
}

/// The multilinear stencil at index coordinate `x` of an array of `shape`,
/// read by `boundary`, less the samples whose segment from `point` (the same
/// position in space) to their own position (`position(index)`) meets
/// `barrier`; `None` if `point` sees none of them.
pub fn visible_stencil<const D: usize>(
    shape: [usize; D],
    x: [f64; D],
    boundary: [Boundary; D],
    point: [f64; D],
    position: impl Fn([usize; D]) -> [f64; D],
    barrier: &dyn Barrier<D>,
) -> Option<VisibleStencil<D>> {
    let brackets: [(usize, usize, f64); D] =
        std::array::from_fn(|a| bracket(x[a], shape[a], boundary[a]));
    let mut stencil = VisibleStencil {
        samples: [[0; D]; 8],
        weights: [0.0; 8],
        count: 0,
    };
    // The samples of nonzero weight, then which of them the point sees.
    let mut ends = [[0.0; D]; 8];
    for corner in 0..1usize << D {
        let mut index = [0; D];
        let mut weight = 1.0;
        for (a, &(lower, upper, t)) in brackets.iter().enumerate() {
            if corner >> a & 1 == 1 {
                index[a] = upper;
                weight *= t;
            } else {
                index[a] = lower;
                weight *= 1.0 - t;
            }
        }
        if weight == 0.0 {
            continue;
        }
        stencil.samples[stencil.count] = index;
        stencil.weights[stencil.count] = weight;
        ends[stencil.count] = position(index);
        stencil.count += 1;
    }
    let mut hidden = [false; 8];
    barrier.blocked(point, &ends[..stencil.count], &mut hidden[..stencil.count]);
    let mut seen = 0;
    let mut total = 0.0;
    for s in 0..stencil.count {
        if !hidden[s] {
            stencil.samples[seen] = stencil.samples[s];
            stencil.weights[seen] = stencil.weights[s];
            total += stencil.weights[s];
            seen += 1;
        }
    }
    // What the hidden samples leave behind is cleared.
    stencil.samples[seen..].fill([0; D]);
    stencil.weights[seen..].fill(0.0);
    stencil.count = seen;
    if stencil.count == 0 {
        // On a sample exactly, with that sample hidden: nothing is seen.
        return None;
    }
    for w in &mut stencil.weights[..stencil.count] {
        *w /= total;
    }
    Some(stencil)
}

/// Triangles in three dimensions, found through the cells of a grid they
/// overlap: the sheets of cloth and shells as barriers of the fluid.
#[derive(Clone, Debug, Default)]
pub struct Sheets {
    lower: [f64; 3],
    dx: f64,
    inverse_dx: f64,
    cells: [usize; 3],
    triangles: Vec<[[f64; 3]; 3]>,
    /// Per triangle, what rejects a segment before the exact test: its
    /// bounding box, a hair wider, and its plane.
    bounds: Vec<Bounds>,
    /// Per cell (C order) the range of `members` holding the triangles whose
    /// bounding box overlaps it.
    start: Vec<u32>,
    members: Vec<u32>,
    /// Per cell, whether it or a neighbour (of 26) holds a triangle.
    near: Vec<bool>,
}

impl Sheets {
    /// The triangles `triangles` (corner positions), bucketed by the cells
    /// of `grid`; triangles wholly outside it are left out.
    pub fn new(grid: &Grid<3>, triangles: Vec<[[f64; 3]; 3]>) -> Self {
        let cells = grid.cells();
        let (lower, dx) = (grid.lower(), grid.dx());
        let n = cells.iter().product::<usize>();
        let mut sheets = Self {
            lower,
            dx,
            inverse_dx: 1.0 / dx,
            cells,
            bounds: triangles.iter().map(|t| Bounds::of(t, dx)).collect(),
            triangles,
            start: vec![0; n + 1],
            members: Vec::new(),
            near: vec![false; n],
        };
        let ranges: Vec<Option<[std::ops::Range<usize>; 3]>> = sheets
            .triangles
            .iter()
            .map(|t| {
                let mut low = [f64::INFINITY; 3];
                let mut high = [f64::NEG_INFINITY; 3];
                for p in t {
                    for a in 0..3 {
                        low[a] = low[a].min(p[a]);
                        high[a] = high[a].max(p[a]);
                    }
                }
                sheets.cell_range(low, high)
            })
            .collect();
        let flat = |c: [usize; 3]| (c[0] * cells[1] + c[1]) * cells[2] + c[2];
        let each_cell = |r: &[std::ops::Range<usize>; 3], f: &mut dyn FnMut(usize)| {
            for i in r[0].clone() {
                for j in r[1].clone() {
                    for k in r[2].clone() {
                        f(flat([i, j, k]));
                    }
                }
            }
        };
        let mut count = vec![0u32; n];
        for r in ranges.iter().flatten() {
            each_cell(r, &mut |c| count[c] += 1);
        }
        for c in 0..n {
            sheets.start[c + 1] = sheets.start[c] + count[c];
        }
        let mut fill: Vec<u32> = sheets.start[..n].to_vec();
        sheets.members = vec![0; sheets.start[n] as usize];
        for (t, r) in ranges.iter().enumerate() {
            if let Some(r) = r {
                each_cell(r, &mut |c| {
                    sheets.members[fill[c] as usize] = t as u32;
                    fill[c] += 1;
                });
            }
        }
        for i in 0..cells[0] {
            for j in 0..cells[1] {
                for k in 0..cells[2] {
                    if count[flat([i, j, k])] == 0 {
                        continue;
                    }
                    let around = |c: usize, n: usize| c.saturating_sub(1)..(c + 2).min(n);
                    for a in around(i, cells[0]) {
                        for b in around(j, cells[1]) {
                            for c in around(k, cells[2]) {
                                sheets.near[flat([a, b, c])] = true;
                            }
                        }
                    }
                }
            }
        }
        sheets
    }

    /// The triangles.
    pub fn triangles(&self) -> &[[[f64; 3]; 3]] {
        &self.triangles
    }

    /// Whether there is no triangle.
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// The cells overlapping the box `(low, high)`, `None` if it misses the
    /// grid.
    fn cell_range(&self, low: [f64; 3], high: [f64; 3]) -> Option<[std::ops::Range<usize>; 3]> {
        let mut ranges: [std::ops::Range<usize>; 3] = [0..0, 0..0, 0..0];
        // A hair wider, for a triangle lying on a cell face.
        let hair = 1e-9 * self.dx;
        for a in 0..3 {
            let first = ((low[a] - hair - self.lower[a]) / self.dx).floor();
            let last = ((high[a] + hair - self.lower[a]) / self.dx).floor();
            let n = self.cells[a] as f64;
            if !(first.is_finite() && last.is_finite()) || last < 0.0 || first >= n {
                return None;
            }
            ranges[a] = first.max(0.0) as usize..(last.min(n - 1.0) as usize + 1);
        }
        Some(ranges)
    }

    /// Every face of the grid the sheets are built on whose segment between
    /// the centres of its two cells a triangle crosses (faces on the
    /// domain's sides, with a cell on one side only, are never crossed):
    /// `visit(axis, face, triangle, barycentric coordinates of the
    /// crossing)`, once per face and triangle.
    pub fn face_crossings(&self, mut visit: impl FnMut(usize, [usize; 3], usize, [f64; 3])) {
        let centre = |c: [usize; 3]| -> [f64; 3] {
            std::array::from_fn(|a| self.lower[a] + (c[a] as f64 + 0.5) * self.dx)
        };
        for (index, t) in self.triangles.iter().enumerate() {
            let mut low = [f64::INFINITY; 3];
            let mut high = [f64::NEG_INFINITY; 3];
            for p in t {
                for a in 0..3 {
                    low[a] = low[a].min(p[a] - self.dx);
                    high[a] = high[a].max(p[a] + self.dx);
                }
            }
            let Some(ranges) = self.cell_range(low, high) else {
                continue;
            };
            for i in ranges[0].clone() {
                for j in ranges[1].clone() {
                    for k in ranges[2].clone() {
                        let upper = [i, j, k];
                        for a in 0..3 {
                            if upper[a] == 0 {
                                continue;
                            }
                            let mut lower = upper;
                            lower[a] -= 1;
                            if let Some((_, w)) = segment_hit(centre(lower), centre(upper), t) {
                                visit(a, upper, index, w);
                            }
                        }
                    }
                }
            }
        }
    }

    fn flat(&self, c: [usize; 3]) -> usize {
        (c[0] * self.cells[1] + c[1]) * self.cells[2] + c[2]
    }

    /// The first crossing of the segment `from` to `to` with a triangle, as
    /// the fraction of the way along it.
    fn first_crossing(&self, from: [f64; 3], to: [f64; 3]) -> Option<f64> {
        let low: [f64; 3] = std::array::from_fn(|a| from[a].min(to[a]));
        let high: [f64; 3] = std::array::from_fn(|a| from[a].max(to[a]));
        let ranges = self.cell_range(low, high)?;
        let mut first: Option<f64> = None;
        self.for_each_member(&ranges, |t| {
            if !self.bounds[t].misses(from, to, low, high)
                && let Some(s) = segment_triangle(from, to, &self.triangles[t])
                && first.is_none_or(|f| s < f)
            {
                first = Some(s);
            }
        });
        first
    }

    /// `visit(t)` for each triangle `t` bucketed in a cell of `ranges`
    /// (once per cell it overlaps).
    fn for_each_member(&self, ranges: &[std::ops::Range<usize>; 3], mut visit: impl FnMut(usize)) {
        for i in ranges[0].clone() {
            for j in ranges[1].clone() {
                for k in ranges[2].clone() {
                    let c = self.flat([i, j, k]);
                    for &t in &self.members[self.start[c] as usize..self.start[c + 1] as usize] {
                        visit(t as usize);
                    }
                }
            }
        }
    }
}

impl<const D: usize> Barrier<D> for Sheets {
    fn crossing(&self, from: [f64; D], to: [f64; D]) -> Option<f64> {
        let from: [f64; 3] = from.as_slice().try_into().ok()?;
        let to: [f64; 3] = to.as_slice().try_into().ok()?;
        self.first_crossing(from, to)
    }

    fn blocked(&self, from: [f64; D], to: &[[f64; D]], blocked: &mut [bool]) {
        debug_assert_eq!(to.len(), blocked.len());
        blocked.fill(false);
        let Ok(from) = <[f64; 3]>::try_from(from.as_slice()) else {
            return;
        };
        for (end, hidden) in to.iter().zip(blocked.iter_mut()).skip(8) {
            *hidden = self
                .first_crossing(from, std::array::from_fn(|a| end[a]))
                .is_some();
        }
        // Each segment, its box, and whether that box meets the grid: one
        // that does not is never blocked, as in `first_crossing`.
        let mut segments = [([0.0; 3], [0.0; 3], [0.0; 3], false); 8];
        let count = to.len().min(8);
        let mut low = [f64::INFINITY; 3];
        let mut high = [f64::NEG_INFINITY; 3];
        for (segment, end) in segments.iter_mut().zip(to) {
            let end: [f64; 3] = std::array::from_fn(|a| end[a]);
            let l: [f64; 3] = std::array::from_fn(|a| from[a].min(end[a]));
            let h: [f64; 3] = std::array::from_fn(|a| from[a].max(end[a]));
            let inside = self.cell_range(l, h).is_some();
            *segment = (end, l, h, inside);
            if inside {
                for a in 0..3 {
                    low[a] = low[a].min(l[a]);
                    high[a] = high[a].max(h[a]);
                }
            }
        }
        let Some(ranges) = self.cell_range(low, high) else {
            return;
        };
        self.for_each_member(&ranges, |t| {
            let bounds = &self.bounds[t];
            if (0..3).any(|a| high[a] < bounds.low[a] || low[a] > bounds.high[a]) {
                return;
            }
            for (s, &(end, l, h, inside)) in segments[..count].iter().enumerate() {
                if inside
                    && !blocked[s]
                    && !bounds.misses(from, end, l, h)
                    && segment_triangle(from, end, &self.triangles[t]).is_some()
                {
                    blocked[s] = true;
                }
            }
        });
    }

    fn near(&self, point: [f64; D]) -> bool {
        if D != 3 || self.triangles.is_empty() {
            return false;
        }
        // Called for every sample the flow carries: no division, no floor.
        let mut flat = 0;
        for a in 0..3 {
            let x = (point[a] - self.lower[a]) * self.inverse_dx;
            // Truncation is the floor for x > 0; below the grid (and NaN)
            // reads the first cell, as beyond it reads the last.
            let c = if x > 0.0 {
                (x as usize).min(self.cells[a] - 1)
            } else {
                0
            };
            flat = flat * self.cells[a] + c;
        }
        self.near[flat]
    }
}

/// What rejects most segments cheaply before [`segment_triangle`]: a
/// triangle's bounding box and plane. A segment is rejected only where the
/// exact test would reject it too: the box is wider than the triangle by a
/// millionth of its size (the exact test's barycentric tolerance is a
/// millionth of that), and the segment's ends lie on one side of the plane
/// by more than rounding, so it cannot meet it. A triangle too thin for its
/// plane to be trusted is tested by its box alone.
#[derive(Clone, Copy, Debug)]
struct Bounds {
    low: [f64; 3],
    high: [f64; 3],
    /// A corner, the unnormalised normal (zero where the plane is not
    /// trusted), and how far from the plane along that normal rounding may
    /// put a point on it.
    corner: [f64; 3],
    normal: [f64; 3],
    slack: f64,
}

impl Bounds {
    /// The bounds of triangle `t` among cells of size `dx`.
    fn of(t: &[[f64; 3]; 3], dx: f64) -> Self {
        let mut low = [f64::INFINITY; 3];
        let mut high = [f64::NEG_INFINITY; 3];
        let mut extent = dx;
        for a in 0..3 {
            for p in t {
                low[a] = low[a].min(p[a]);
                high[a] = high[a].max(p[a]);
            }
            extent = extent.max(high[a] - low[a]);
        }
        let hair = 1e-6 * extent;
        let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let (e1, e2) = (sub(t[1], t[0]), sub(t[2], t[0]));
        let normal = [
            e1[1] * e2[2] - e1[2] * e2[1],
            e1[2] * e2[0] - e1[0] * e2[2],
            e1[0] * e2[1] - e1[1] * e2[0],
        ];
        let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let length = dot(normal, normal).sqrt();
        // |e1 x e2| against |e|^2: the sine of the triangle's sharpest angle,
        // roughly; below a millionth the exact test works with its own rounding.
        let trusted = length > 1e-6 * dot(e1, e1).max(dot(e2, e2));
        Self {
            low: low.map(|v| v - hair),
            high: high.map(|v| v + hair),
            corner: t[0],
            normal: if trusted { normal } else { [0.0; 3] },
            slack: 1e-9 * length * extent,
        }
    }

    /// Whether the segment `from` to `to`, whose bounding box is `(low,
    /// high)`, certainly misses the triangle.
    #[inline]
    fn misses(&self, from: [f64; 3], to: [f64; 3], low: [f64; 3], high: [f64; 3]) -> bool {
        if (0..3).any(|a| high[a] < self.low[a] || low[a] > self.high[a]) {
            return true;
        }
        let side = |p: [f64; 3]| {
            (0..3)
                .map(|a| self.normal[a] * (p[a] - self.corner[a]))
                .sum::<f64>()
        };
        let (a, b) = (side(from), side(to));
        (a > self.slack && b > self.slack) || (a < -self.slack && b < -self.slack)
    }
}

/// Where the segment `from` to `to` meets the triangle `t`, as the fraction
/// of the way along it, edges and ends included (Möller and Trumbore 1997);
/// `None` for a segment in the triangle's plane.
pub fn segment_triangle(from: [f64; 3], to: [f64; 3], t: &[[f64; 3]; 3]) -> Option<f64> {
    segment_hit(from, to, t).map(|(along, _)| along)
}

/// [`segment_triangle`] with the barycentric coordinates of the point met.
fn segment_hit(from: [f64; 3], to: [f64; 3], t: &[[f64; 3]; 3]) -> Option<(f64, [f64; 3])> {
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let direction = sub(to, from);
    let (e1, e2) = (sub(t[1], t[0]), sub(t[2], t[0]));
    let p = cross(direction, e2);
    let det = dot(e1, p);
    let scale = dot(e1, e1).max(dot(e2, e2)) * dot(direction, direction).sqrt();
    if det.abs() <= 1e-14 * scale {
        return None;
    }
    let inverse = 1.0 / det;
    let s = sub(from, t[0]);
    // Points on a shared edge belong to both triangles.
    let hair = 1e-12;
    let u = dot(s, p) * inverse;
    if !(-hair..=1.0 + hair).contains(&u) {
        return None;
    }
    let q = cross(s, e1);
    let v = dot(direction, q) * inverse;
    if v < -hair || u + v > 1.0 + hair {
        return None;
    }
    let along = dot(e2, q) * inverse;
    (0.0..=1.0)
        .contains(&along)
        .then_some((along, [1.0 - u - v, u, v]))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bounding box and plane reject only segments that the exact test
    /// (Möller and Trumbore 1997) rejects too, and most of those a cell
    /// away: random triangles (most within a cell, some ten cells across,
    /// some slivers) against random short segments, with ends on the plane
    /// and segments through edges and corners among them.
    #[test]
    fn the_quick_rejection_never_rejects_a_segment_that_meets_the_triangle() {
        let mut stream = crate::random::Stream::new(7, 1);
        let mut uniform = move || stream.next_f64();
        let dx = 0.1;
        let (mut met, mut rejected) = (0, 0);
        for case in 0..200_000 {
            let size = if case % 7 == 0 { 10.0 * dx } else { dx };
            let mut t: [[f64; 3]; 3] =
                std::array::from_fn(|_| std::array::from_fn(|_| 0.5 + size * uniform()));
            if case % 5 == 0 {
                // A sliver: the third corner off the first edge by 1e-8 to 1e-4 of it.
                let off = 10f64.powf(-8.0 + 4.0 * uniform());
                t[2] =
                    std::array::from_fn(|a| 0.5 * (t[0][a] + t[1][a]) + off * (t[2][a] - t[0][a]));
            }
            let bounds = Bounds::of(&t, dx);
            let from: [f64; 3] = std::array::from_fn(|_| 0.5 - dx + 3.0 * dx * uniform());
            let to: [f64; 3] = match case % 4 {
                // Ending on the triangle: at a corner, an edge's midpoint, inside.
                0 => t[case / 4 % 3],
                1 => std::array::from_fn(|a| 0.5 * (t[0][a] + t[1][a])),
                2 => std::array::from_fn(|a| (t[0][a] + t[1][a] + t[2][a]) / 3.0),
                _ => std::array::from_fn(|a| from[a] + dx * (uniform() - 0.5)),
            };
            let low: [f64; 3] = std::array::from_fn(|a| from[a].min(to[a]));
            let high: [f64; 3] = std::array::from_fn(|a| from[a].max(to[a]));
            let exact = segment_triangle(from, to, &t);
            if bounds.misses(from, to, low, high) {
                assert_eq!(exact, None, "case {case}: {t:?} from {from:?} to {to:?}");
                rejected += 1;
            }
            met += usize::from(exact.is_some());
        }
        assert!(met > 80_000, "{met} segments met their triangle");
        assert!(rejected > 40_000, "{rejected} rejected quickly");
    }

    /// The segments of a stencil asked at once are blocked exactly where
    /// each asked alone meets the sheet, for up to eight ends and beyond.
    #[test]
    fn segments_asked_together_are_blocked_as_each_alone() {
        let grid = Grid::new([0.0; 3], [1.0; 3], [10; 3]).unwrap();
        let mut triangles = wall(&grid).triangles().to_vec();
        // A tilted, smaller one beside it, so that some cells hold two.
        triangles.push([[0.3, 0.2, 0.2], [0.7, 0.35, 0.3], [0.45, 0.3, 0.7]]);
        let sheets = Sheets::new(&grid, triangles);
        let mut stream = crate::random::Stream::new(7, 2);
        let mut uniform = move || stream.next_f64();
        let mut hidden = 0;
        for case in 0..2000 {
            // Some from outside the grid, whose segments may leave it whole.
            let spread = if case % 9 == 0 { 1.6 } else { 0.6 };
            let from: [f64; 3] = std::array::from_fn(|_| 0.5 + spread * (uniform() - 0.5));
            let count = 1 + case % 11;
            let ends: Vec<[f64; 3]> = (0..count)
                .map(|_| std::array::from_fn(|a| from[a] + 0.3 * (uniform() - 0.5)))
                .collect();
            let mut blocked = vec![true; count];
            Barrier::<3>::blocked(&sheets, from, &ends, &mut blocked);
            for (end, b) in ends.iter().zip(&blocked) {
                assert_eq!(
                    *b,
                    sheets.crossing(from, *end).is_some(),
                    "{from:?} to {end:?}"
                );
                hidden += usize::from(*b);
            }
        }
        assert!(hidden > 1000, "{hidden} segments blocked");
    }

    /// A square wall in the plane x = 0.5 of the unit cube, as two triangles.
    fn wall(grid: &Grid<3>) -> Sheets {
        let corners = [
            [0.5, 0.2, 0.2],
            [0.5, 0.8, 0.2],
            [0.5, 0.8, 0.8],
            [0.5, 0.2, 0.8],
        ];
        Sheets::new(
            grid,
            vec![
                [corners[0], corners[1], corners[2]],
                [corners[0], corners[2], corners[3]],
            ],
        )
    }

    #[test]
    fn segments_meet_the_wall_where_they_cross_its_plane_inside_it() {
        let grid = Grid::new([0.0; 3], [1.0; 3], [10; 3]).unwrap();
        let sheets = wall(&grid);
        let barrier: &dyn Barrier<3> = &sheets;
        let t = barrier.crossing([0.4, 0.5, 0.5], [0.6, 0.5, 0.5]).unwrap();
        assert!((t - 0.5).abs() < 1e-12);
        // Through the diagonal the two triangles share.
        let t = barrier.crossing([0.3, 0.4, 0.4], [0.7, 0.4, 0.4]).unwrap();
        assert!((t - 0.5).abs() < 1e-12);
        // Beside it, and short of it.
        assert!(barrier.crossing([0.4, 0.9, 0.5], [0.6, 0.9, 0.5]).is_none());
        assert!(
            barrier
                .crossing([0.4, 0.5, 0.5], [0.45, 0.5, 0.5])
                .is_none()
        );
        // A long segment over many cells.
        let t = barrier
            .crossing([0.05, 0.5, 0.5], [0.95, 0.3, 0.6])
            .unwrap();
        assert!((t - 0.5).abs() < 1e-12);
        assert!(barrier.near([0.45, 0.5, 0.5]));
        assert!(!barrier.near([0.05, 0.5, 0.5]));
    }

    #[test]
    fn a_clipped_characteristic_stays_on_its_side() {
        let grid = Grid::new([0.0; 3], [1.0; 3], [10; 3]).unwrap();
        let sheets = wall(&grid);
        let end = clip(&sheets, [0.45, 0.5, 0.5], [0.62, 0.5, 0.5], 0.1);
        assert!(
            end[0] < 0.5 && end[0] > 0.5 - 2.0 * CLIP_MARGIN * 0.1,
            "{end:?}"
        );
        let free = clip(&sheets, [0.05, 0.5, 0.5], [0.12, 0.5, 0.5], 0.1);
        assert_eq!(free, [0.12, 0.5, 0.5]);
    }

    /// Samples of `x` on one side of the wall and `x + 10` on the other: a
    /// point just left of it interpolates the left side's samples only, and
    /// so reproduces the left's linear field exactly.
    #[test]
    fn a_stencil_sees_only_its_own_side() {
        let grid = Grid::new([0.0; 3], [1.0; 3], [10; 3]).unwrap();
        let sheets = wall(&grid);
        let offset = [0.5; 3];
        let position = |i: [usize; 3]| grid.cell_center(i);
        let value = |i: [usize; 3]| {
            let x = grid.cell_center(i)[0];
            if x < 0.5 { x } else { x + 10.0 }
        };
        let point = [0.49, 0.52, 0.47];
        let x = grid.index_coordinate(point, offset);
        let stencil =
            visible_stencil([10; 3], x, [Boundary::Clamp; 3], point, position, &sheets).unwrap();
        assert_eq!(stencil.count, 4);
        let v = stencil.blend(value);
        assert!((v - 0.45).abs() < 1e-12, "{v}");
        // Away from the wall, the whole stencil.
        let point = [0.2, 0.52, 0.47];
        let x = grid.index_coordinate(point, offset);
        let stencil =
            visible_stencil([10; 3], x, [Boundary::Clamp; 3], point, position, &sheets).unwrap();
        assert_eq!(stencil.count, 8);
        assert!((stencil.blend(value) - 0.2).abs() < 1e-12);
    }

    /// A wall across the whole box at x = 0.52 (between grid lines and
    /// cell centres) and a flow to +x: what is left of it piles up there,
    /// nothing reaches the right (Guendelman et al. 2005's crossing test),
    /// by either scheme, for a scalar and for a velocity component carried
    /// at the nodes (whose faces beside the wall blend the nodes on both
    /// sides: the one face there moves, none beyond).
    #[test]
    fn nothing_carried_crosses_a_wall() {
        use crate::advection::{AdvectionScheme, AdvectionScratch, Carried, Layout, advect_fields};
        use crate::velocity_advection::{NodeScratch, advect_velocity_at_nodes};
        use crate::{Array, MacVelocity};
        let grid = Grid::new([0.0; 3], [1.0; 3], [16; 3]).unwrap();
        let c = [
            [0.52, -0.1, -0.1],
            [0.52, 1.1, -0.1],
            [0.52, 1.1, 1.1],
            [0.52, -0.1, 1.1],
        ];
        let sheets = Sheets::new(&grid, vec![[c[0], c[1], c[2]], [c[0], c[2], c[3]]]);
        let mut flow = MacVelocity::zeros(&grid);
        flow.component_mut(0).as_mut_slice().fill(1.0);
        let start = || {
            let mut v = flow.clone();
            v.component_mut(1)
                .par_update(|[i, _, _], u| *u = if i < 8 { 1.0 } else { 0.0 });
            v
        };
        for scheme in [AdvectionScheme::SemiLagrangian, AdvectionScheme::MacCormack] {
            let mut smoke =
                Array::from_fn_par([16; 3], |[i, _, _]| if i < 8 { 1.0f32 } else { 0.0 });
            let mut next = smoke.clone();
            let mut scratch = AdvectionScratch::new([16; 3]);
            for _ in 0..20 {
                advect_fields(
                    scheme,
                    &mut [Carried::new(&smoke, &mut next, 0.0)],
                    Layout::cells(),
                    &flow,
                    0.02,
                    &mut scratch,
                    Some(&sheets),
                );
                std::mem::swap(&mut smoke, &mut next);
            }
            for i in 0..16 {
                let expected = if i < 8 { 1.0 } else { 0.0 };
                assert_eq!(smoke[[i, 5, 7]], expected, "{scheme:?}, cell {i}");
            }

            let mut nodes = NodeScratch::new([16; 3]);
            for barrier in [Some(&sheets as &dyn Barrier<3>), None] {
                let mut velocity = start();
                let mut next = velocity.clone();
                for _ in 0..20 {
                    advect_velocity_at_nodes(
                        scheme,
                        &velocity,
                        0.02,
                        [[false; 2]; 3],
                        &mut next,
                        &mut nodes,
                        barrier,
                    );
                    std::mem::swap(&mut velocity, &mut next);
                }
                let v = |i: usize| velocity.component(1)[[i, 5, 7]];
                if barrier.is_some() {
                    for i in 9..16 {
                        assert_eq!(v(i), 0.0, "{scheme:?}, face {i}");
                    }
                } else {
                    // Without the wall the flow carries it on, 6.4 cells.
                    assert!(v(12) > 0.5, "{scheme:?}: {}", v(12));
                }
            }
        }
    }
}
