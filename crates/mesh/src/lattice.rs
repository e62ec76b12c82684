//! The body-centred lattices of material space: BCS triangles (2D) and BCC
//! tetrahedra (3D).
//!
//! A lattice of `cells` squares (cubes) of side `h0` carries vertices at the
//! square corners and at the square centres. Every vertex at every refinement
//! level has integer coordinates in the *unit* `h0 / 2^(L + 1)`, where `L` is the
//! deepest level: a level-`l` square has side `2^(L + 1 - l)` units and its centre
//! sits half a side from its corners. Exact integers make mesh vertices and tree
//! nodes match by construction, and orientation tests exact.
//!
//! * BCS (Losasso et al. 2006, section III): each square holds four right
//!   isosceles triangles, one per side, joining the side to the centre.
//! * BCC (section IV; Molino, Bridson, Teran and Fedkiw 2003): the segment between
//!   the centres of two cubes sharing a face, together with the face's four
//!   corners, spans an octahedron; it holds four tetrahedra, each joining the two
//!   centres to one side of the face. Octahedra exist only around faces between
//!   two cubes, so the lattice covers its box less a pyramid of height `h0 / 2`
//!   on each outer face.

use crate::MeshError;
use crate::simplex::orient;

/// The deepest level of refinement the integer coordinates allow.
pub const MAX_LEVEL: u8 = 24;
const COORDINATE_BITS: u32 = 40;

/// A BCS (`D = 2`) or BCC (`D = 3`) lattice over a box in material space.
#[derive(Clone, Debug, PartialEq)]
pub struct Lattice<const D: usize> {
    origin: [f64; D],
    spacing: f64,
    cells: [usize; D],
    max_level: u8,
}

impl<const D: usize> Lattice<D> {
    /// The lattice of `cells` squares (cubes) of side `spacing` from `origin`,
    /// refinable `max_level` times.
    pub fn new(
        origin: [f64; D],
        spacing: f64,
        cells: [usize; D],
        max_level: u8,
    ) -> Result<Self, MeshError> {
        assert!(D == 2 || D == 3, "lattices exist in 2D and 3D");
        if !(spacing.is_finite() && spacing > 0.0) {
            return Err(MeshError::Spacing(spacing));
        }
        if origin.iter().any(|c| !c.is_finite()) {
            return Err(MeshError::Origin(origin.to_vec()));
        }
        let minimum = if D == 3 { 2 } else { 1 };
        for (axis, &n) in cells.iter().enumerate() {
            if n < minimum {
                return Err(MeshError::Cells {
                    axis,
                    cells: n,
                    minimum,
                });
            }
        }
        let most = cells.iter().copied().max().unwrap_or(1);
        let bits = usize::BITS - most.leading_zeros() + u32::from(max_level.min(64)) + 1;
        if max_level > MAX_LEVEL || bits > COORDINATE_BITS {
            return Err(MeshError::Depth {
                levels: max_level,
                cells: most,
                bits,
                limit: COORDINATE_BITS,
            });
        }
        let count: f64 = cells.iter().map(|&n| n as f64).product();
        crate::memory::ensure_fits(
            || {
                let sizes: Vec<String> = cells.iter().map(usize::to_string).collect();
                format!("a lattice of {} cells", sizes.join("x"))
            },
            count * Self::BYTES_PER_CELL,
        )
        .map_err(|e| MeshError::Memory(e.to_string()))?;
        Ok(Self {
            origin,
            spacing,
            cells,
            max_level,
        })
    }

    /// Memory a red-green mesh takes per unrefined lattice cell, bytes,
    /// measured (peak resident size over 20^3..60^3 cubes and 100^2..400^2
    /// squares: 3.7 KiB and 1.4 KiB); refinement only adds to it.
    const BYTES_PER_CELL: f64 = if D == 3 { 4096.0 } else { 1536.0 };

    /// The lower corner of the box.
    pub fn origin(&self) -> [f64; D] {
        self.origin
    }

    /// The side `h0` of a level-0 square (cube).
    pub fn spacing(&self) -> f64 {
        self.spacing
    }

    /// Squares (cubes) along each axis at level 0.
    pub fn cells(&self) -> [usize; D] {
        self.cells
    }

    /// The deepest refinement level.
    pub fn max_level(&self) -> u8 {
        self.max_level
    }

    /// The length of one integer coordinate step, `h0 / 2^(L + 1)`.
    pub fn unit(&self) -> f64 {
        self.spacing / (1u64 << (self.max_level + 1)) as f64
    }

    /// The side of a level-`level` square, in units.
    pub fn side(&self, level: u8) -> i64 {
        1i64 << (self.max_level + 1 - level)
    }

    /// The upper corner of the box, in units.
    pub fn extent(&self) -> [i64; D] {
        std::array::from_fn(|a| self.cells[a] as i64 * self.side(0))
    }

    /// The side of a level-`level` square, in metres.
    pub fn spacing_at(&self, level: u8) -> f64 {
        self.spacing / f64::from(1u32 << level)
    }

    /// The material position of integer coordinates `p`.
    pub fn position(&self, p: [i64; D]) -> [f64; D] {
        let unit = self.unit();
        std::array::from_fn(|a| self.origin[a] + p[a] as f64 * unit)
    }

    /// `p` in (fractional) units.
    pub fn to_units(&self, p: [f64; D]) -> [f64; D] {
        let unit = self.unit();
        std::array::from_fn(|a| (p[a] - self.origin[a]) / unit)
    }

    /// Whether integer coordinates `p` lie in the closed box.
    pub fn holds(&self, p: [i64; D]) -> bool {
        let extent = self.extent();
        (0..D).all(|a| p[a] >= 0 && p[a] <= extent[a])
    }

    /// The level-0 vertices (square corners, then centres) and simplices, each
    /// positively oriented; simplex vertex lists use the first `D + 1` entries.
    pub fn simplices(&self) -> (Vec<[i64; D]>, Vec<[u32; 4]>) {
        if D == 2 { self.bcs() } else { self.bcc() }
    }

    fn corner_id(&self, c: [usize; D]) -> u32 {
        let mut id = 0usize;
        for a in 0..D {
            id = id * (self.cells[a] + 1) + c[a];
        }
        id as u32
    }

    fn corners_and_centres(&self) -> (Vec<[i64; D]>, usize) {
        let side = self.side(0);
        let corner_count: usize = self.cells.iter().map(|n| n + 1).product();
        let cube_count: usize = self.cells.iter().product();
        let mut points = Vec::with_capacity(corner_count + cube_count);
        for id in 0..corner_count {
            let c = unravel::<D>(id, std::array::from_fn(|a| self.cells[a] + 1));
            points.push(std::array::from_fn(|a| c[a] as i64 * side));
        }
        for id in 0..cube_count {
            let c = unravel(id, self.cells);
            points.push(std::array::from_fn(|a| c[a] as i64 * side + side / 2));
        }
        (points, corner_count)
    }

    fn bcs(&self) -> (Vec<[i64; D]>, Vec<[u32; 4]>) {
        let (points, corner_count) = self.corners_and_centres();
        let mut simplices = Vec::with_capacity(4 * (points.len() - corner_count));
        // Square corners in counter-clockwise order.
        let ring: [[usize; 2]; 4] = [[0, 0], [1, 0], [1, 1], [0, 1]];
        for cube in 0..points.len() - corner_count {
            let c = unravel(cube, self.cells);
            let centre = (corner_count + cube) as u32;
            for k in 0..4 {
                let [p, q] = [ring[k], ring[(k + 1) % 4]];
                let a = self.corner_id(std::array::from_fn(|d| c[d] + p[d]));
                let b = self.corner_id(std::array::from_fn(|d| c[d] + q[d]));
                simplices.push(oriented(&points, [centre, a, b, 0]));
            }
        }
        (points, simplices)
    }

    fn bcc(&self) -> (Vec<[i64; D]>, Vec<[u32; 4]>) {
        let (points, corner_count) = self.corners_and_centres();
        let mut simplices = Vec::new();
        let ring: [[usize; 2]; 4] = [[0, 0], [1, 0], [1, 1], [0, 1]];
        for cube in 0..points.len() - corner_count {
            let c = unravel(cube, self.cells);
            for axis in 0..D {
                if c[axis] + 1 >= self.cells[axis] {
                    continue;
                }
                let mut next = c;
                next[axis] += 1;
                let first = (corner_count + cube) as u32;
                let second = (corner_count + ravel(next, self.cells)) as u32;
                let [b, d] = [(axis + 1) % 3, (axis + 2) % 3];
                let corner = |o: [usize; 2]| -> u32 {
                    let mut q = next;
                    q[b] += o[0];
                    q[d] += o[1];
                    self.corner_id(q)
                };
                for k in 0..4 {
                    let [p, q] = [corner(ring[k]), corner(ring[(k + 1) % 4])];
                    simplices.push(oriented(&points, [first, second, p, q]));
                }
            }
        }
        (points, simplices)
    }
}

fn oriented<const D: usize>(points: &[[i64; D]], mut s: [u32; 4]) -> [u32; 4] {
    if orient::<D>(points, &s) < 0 {
        s.swap(0, 1);
    }
    s
}

/// The C-order position of `index` in an array of `shape`.
pub(crate) fn ravel<const D: usize>(index: [usize; D], shape: [usize; D]) -> usize {
    let mut id = 0;
    for a in 0..D {
        id = id * shape[a] + index[a];
    }
    id
}

/// The index at C-order position `id` in an array of `shape`.
pub(crate) fn unravel<const D: usize>(mut id: usize, shape: [usize; D]) -> [usize; D] {
    let mut index = [0; D];
    for a in (0..D).rev() {
        index[a] = id % shape[a];
        id /= shape[a];
    }
    index
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simplex::{dihedral_angles, signed_measure};

    #[test]
    fn bcs_triangles_tile_the_box_and_are_right_isosceles() {
        let lattice = Lattice::<2>::new([0.0, 0.0], 0.5, [3, 2], 2).unwrap();
        let (points, simplices) = lattice.simplices();
        assert_eq!(simplices.len(), 4 * 6);
        let positions: Vec<[f64; 2]> = points.iter().map(|&p| lattice.position(p)).collect();
        let area: f64 = simplices
            .iter()
            .map(|s| signed_measure::<2>(&positions, s))
            .sum();
        assert!((area - 1.5).abs() < 1e-12);
        for s in &simplices {
            let mut angles = dihedral_angles::<2>(&positions, s);
            angles.sort_by(f64::total_cmp);
            let expected = [45.0, 45.0, 90.0];
            for (a, e) in angles.iter().zip(expected) {
                assert!((a.to_degrees() - e).abs() < 1e-9);
            }
        }
    }

    /// Molino et al. 2003: BCC tetrahedra have four dihedral angles of 60 degrees
    /// and two of 90, and the octahedra fill the box less the outer pyramids.
    #[test]
    fn bcc_tetrahedra_have_dihedral_angles_of_60_and_90_degrees() {
        let lattice = Lattice::<3>::new([0.0; 3], 1.0, [3, 2, 4], 1).unwrap();
        let (points, simplices) = lattice.simplices();
        let interior_faces = 2 * 2 * 4 + 3 * 4 + 3 * 2 * 3;
        assert_eq!(simplices.len(), 4 * interior_faces);
        let positions: Vec<[f64; 3]> = points.iter().map(|&p| lattice.position(p)).collect();
        let volume: f64 = simplices
            .iter()
            .map(|s| signed_measure::<3>(&positions, s))
            .sum();
        let outer_faces = 2.0 * (2.0 * 4.0 + 3.0 * 4.0 + 3.0 * 2.0);
        assert!((volume - (24.0 - outer_faces / 6.0)).abs() < 1e-12);
        for s in &simplices {
            let mut angles = dihedral_angles::<3>(&positions, s);
            angles.sort_by(f64::total_cmp);
            let expected = [60.0, 60.0, 60.0, 60.0, 90.0, 90.0];
            for (a, e) in angles.iter().zip(expected) {
                assert!((a.to_degrees() - e).abs() < 1e-9, "{angles:?}");
            }
        }
    }

    #[test]
    fn bad_lattices_are_refused() {
        assert!(matches!(
            Lattice::<3>::new([0.0; 3], -1.0, [2; 3], 1),
            Err(MeshError::Spacing(_))
        ));
        assert!(matches!(
            Lattice::<3>::new([0.0; 3], 1.0, [2, 1, 2], 1),
            Err(MeshError::Cells { axis: 1, .. })
        ));
        assert!(matches!(
            Lattice::<2>::new([0.0, f64::NAN], 1.0, [2; 2], 1),
            Err(MeshError::Origin(_))
        ));
        assert!(matches!(
            Lattice::<3>::new([0.0; 3], 1.0, [2; 3], 60),
            Err(MeshError::Depth { .. })
        ));
    }
}
