//! A uniform grid of cubic cells over an axis-aligned box.

use thiserror::Error;

/// Relative tolerance within which the cell sizes along the axes must agree.
const CUBIC_TOLERANCE: f64 = 1e-6;

/// Why a grid could not be built.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum GridError {
    /// A resolution entry is zero.
    #[error("resolution must be positive along every axis, got {0:?}")]
    EmptyResolution(Vec<usize>),
    /// A corner coordinate is not finite.
    #[error("domain corners must be finite numbers, got lower {lower:?} and upper {upper:?}")]
    NonFiniteBounds {
        /// The lower corner given.
        lower: Vec<f64>,
        /// The upper corner given.
        upper: Vec<f64>,
    },
    /// `upper <= lower` along some axis.
    #[error("upper must exceed lower along every axis, got lower {lower:?} and upper {upper:?}")]
    InvertedBounds {
        /// The lower corner given.
        lower: Vec<f64>,
        /// The upper corner given.
        upper: Vec<f64>,
    },
    /// The cells would not be cubes.
    #[error(
        "cells must be cubes: (upper - lower) / resolution gives spacings {spacings:?}; \
         choose a resolution proportional to the domain's extents"
    )]
    NonCubicCells {
        /// The spacing along each axis.
        spacings: Vec<f64>,
    },
}

/// A uniform grid of `cells[0] x ... x cells[D-1]` cubic cells of side `dx`,
/// whose lower corner is `lower`.
///
/// Cell `c` covers `[lower + c dx, lower + (c + 1) dx]`; its centre is at
/// `lower + (c + 1/2) dx`. The face of axis `a` with index `f` sits at
/// `lower_a + f_a dx` along `a` and at cell-centre positions along the other axes,
/// so there are `cells[a] + 1` faces along `a`.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid<const D: usize> {
    cells: [usize; D],
    lower: [f64; D],
    dx: f64,
    /// `1 / dx`: positions become index coordinates by a product, not a quotient.
    inverse_dx: f64,
}

impl<const D: usize> Grid<D> {
    /// The grid of `cells` cubic cells filling the box `[lower, upper]`.
    ///
    /// Fails when a resolution entry is zero, a bound is not finite, the box is
    /// empty or inverted, or the spacings along the axes differ by more than one
    /// part in a million.
    pub fn new(lower: [f64; D], upper: [f64; D], cells: [usize; D]) -> Result<Self, GridError> {
        if cells.contains(&0) {
            return Err(GridError::EmptyResolution(cells.to_vec()));
        }
        if lower.iter().chain(upper.iter()).any(|v| !v.is_finite()) {
            return Err(GridError::NonFiniteBounds {
                lower: lower.to_vec(),
                upper: upper.to_vec(),
            });
        }
        if (0..D).any(|a| upper[a] <= lower[a]) {
            return Err(GridError::InvertedBounds {
                lower: lower.to_vec(),
                upper: upper.to_vec(),
            });
        }
        let spacings: Vec<f64> = (0..D)
            .map(|a| (upper[a] - lower[a]) / cells[a] as f64)
            .collect();
        let dx = spacings[0];
        if spacings
            .iter()
            .any(|h| ((h - dx) / dx).abs() > CUBIC_TOLERANCE)
        {
            return Err(GridError::NonCubicCells { spacings });
        }
        Ok(Self {
            cells,
            lower,
            dx,
            inverse_dx: 1.0 / dx,
        })
    }

    /// The grid of `cells` cubes of side `dx` whose lower corner is `lower`.
    pub fn with_spacing(lower: [f64; D], dx: f64, cells: [usize; D]) -> Result<Self, GridError> {
        let upper = std::array::from_fn(|a| lower[a] + dx * cells[a] as f64);
        if !(dx.is_finite() && dx > 0.0) {
            return Err(GridError::InvertedBounds {
                lower: lower.to_vec(),
                upper: upper.to_vec(),
            });
        }
        Self::new(lower, upper, cells)
    }

    /// Cells along each axis.
    pub fn cells(&self) -> [usize; D] {
        self.cells
    }

    /// Total number of cells.
    pub fn cell_count(&self) -> usize {
        self.cells.iter().product()
    }

    /// Side of a cell.
    pub fn dx(&self) -> f64 {
        self.dx
    }

    /// Lower corner of the domain.
    pub fn lower(&self) -> [f64; D] {
        self.lower
    }

    /// Upper corner of the domain.
    pub fn upper(&self) -> [f64; D] {
        std::array::from_fn(|a| self.lower[a] + self.dx * self.cells[a] as f64)
    }

    /// Shape of the array of faces normal to `axis`: one more entry along `axis`.
    pub fn face_shape(&self, axis: usize) -> [usize; D] {
        let mut shape = self.cells;
        shape[axis] += 1;
        shape
    }

    /// World position of the centre of cell `index`.
    pub fn cell_center(&self, index: [usize; D]) -> [f64; D] {
        std::array::from_fn(|a| self.lower[a] + (index[a] as f64 + 0.5) * self.dx)
    }

    /// World position of the centre of face `index` normal to `axis`.
    pub fn face_center(&self, axis: usize, index: [usize; D]) -> [f64; D] {
        std::array::from_fn(|a| {
            let offset = if a == axis { 0.0 } else { 0.5 };
            self.lower[a] + (index[a] as f64 + offset) * self.dx
        })
    }

    /// Continuous index-space coordinate of `point` for samples stored at
    /// `lower + (index + offset) dx`: cell centres have offset 1/2 on every axis,
    /// faces normal to `a` offset 0 along `a`.
    pub fn index_coordinate(&self, point: [f64; D], offset: [f64; D]) -> [f64; D] {
        std::array::from_fn(|a| (point[a] - self.lower[a]) * self.inverse_dx - offset[a])
    }

    /// Whether `point` lies in the closed domain box.
    pub fn contains(&self, point: [f64; D]) -> bool {
        let upper = self.upper();
        (0..D).all(|a| point[a] >= self.lower[a] && point[a] <= upper[a])
    }
}

/// Sample offsets of cell centres in [`Grid::index_coordinate`].
pub fn cell_offset<const D: usize>() -> [f64; D] {
    [0.5; D]
}

/// Sample offsets of the faces normal to `axis` in [`Grid::index_coordinate`].
pub fn face_offset<const D: usize>(axis: usize) -> [f64; D] {
    std::array::from_fn(|a| if a == axis { 0.0 } else { 0.5 })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cubic_cells_are_required() {
        assert!(Grid::new([0.0, 0.0], [2.0, 1.0], [64, 32]).is_ok());
        let err = Grid::new([0.0, 0.0], [2.0, 1.0], [64, 64]).unwrap_err();
        assert!(matches!(err, GridError::NonCubicCells { .. }));
    }

    #[test]
    fn bad_bounds_and_resolutions_are_refused() {
        assert!(matches!(
            Grid::new([0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [4, 0, 4]),
            Err(GridError::EmptyResolution(_))
        ));
        assert!(matches!(
            Grid::new([0.0, 1.0], [1.0, 1.0], [4, 4]),
            Err(GridError::InvertedBounds { .. })
        ));
        assert!(matches!(
            Grid::new([0.0, f64::NAN], [1.0, 1.0], [4, 4]),
            Err(GridError::NonFiniteBounds { .. })
        ));
    }

    #[test]
    fn positions_of_cells_and_faces() {
        let grid = Grid::new([1.0, -1.0, 0.0], [3.0, 0.0, 1.0], [4, 2, 2]).unwrap();
        assert_eq!(grid.dx(), 0.5);
        assert_eq!(grid.cell_center([0, 0, 0]), [1.25, -0.75, 0.25]);
        assert_eq!(grid.face_center(0, [4, 1, 1]), [3.0, -0.25, 0.75]);
        assert_eq!(grid.face_shape(1), [4, 3, 2]);
        let p = grid.cell_center([2, 1, 0]);
        let x = grid.index_coordinate(p, cell_offset());
        assert_eq!(x, [2.0, 1.0, 0.0]);
    }
}
