//! The staggered (MAC) velocity field of Harlow and Welch (1965).

use crate::array::ShapeError;
use crate::sample::{self, Boundary};
use crate::{Array, Grid};

/// A velocity field stored on cell faces: component `a` lives on the faces normal
/// to axis `a`, in an array with one more entry along `a` than the grid has cells.
#[derive(Clone, Debug, PartialEq)]
pub struct MacVelocity<const D: usize> {
    grid: Grid<D>,
    faces: [Array<f32, D>; D],
}

impl<const D: usize> MacVelocity<D> {
    /// The zero velocity field on `grid`.
    pub fn zeros(grid: &Grid<D>) -> Self {
        Self {
            grid: grid.clone(),
            faces: std::array::from_fn(|a| Array::new(grid.face_shape(a), 0.0)),
        }
    }

    /// The field with the given face arrays, which must have the face shapes of `grid`.
    pub fn from_components(grid: &Grid<D>, faces: [Array<f32, D>; D]) -> Result<Self, ShapeError> {
        for (a, face) in faces.iter().enumerate() {
            let shape = grid.face_shape(a);
            if face.shape() != shape {
                return Err(ShapeError {
                    shape: shape.to_vec(),
                    expected: shape.iter().product(),
                    actual: face.len(),
                });
            }
        }
        Ok(Self {
            grid: grid.clone(),
            faces,
        })
    }

    /// The face arrays, by value.
    pub fn into_components(self) -> [Array<f32, D>; D] {
        self.faces
    }

    /// The grid the field lives on.
    pub fn grid(&self) -> &Grid<D> {
        &self.grid
    }

    /// Component `axis`, on the faces normal to `axis`.
    pub fn component(&self, axis: usize) -> &Array<f32, D> {
        &self.faces[axis]
    }

    /// Component `axis`, mutable.
    pub fn component_mut(&mut self, axis: usize) -> &mut Array<f32, D> {
        &mut self.faces[axis]
    }

    /// All components.
    pub fn components(&self) -> &[Array<f32, D>; D] {
        &self.faces
    }

    /// All components, mutable.
    pub fn components_mut(&mut self) -> &mut [Array<f32, D>; D] {
        &mut self.faces
    }

    /// Velocity at world position `point`, each component interpolated
    /// multilinearly from its own faces (values held constant beyond the domain).
    #[inline]
    pub fn sample(&self, point: [f64; D]) -> [f64; D] {
        // Along each axis a component's samples sit on the faces (its own
        // axis) or at the cell centres (the others): two brackets per axis
        // serve all the components.
        let x = self.grid.index_coordinate(point, [0.0; D]);
        let cells = self.grid.cells();
        let on_faces: [_; D] =
            std::array::from_fn(|b| sample::bracket(x[b], cells[b] + 1, Boundary::Clamp));
        let on_centres: [_; D] =
            std::array::from_fn(|b| sample::bracket(x[b] - 0.5, cells[b], Boundary::Clamp));
        std::array::from_fn(|a| {
            let brackets =
                std::array::from_fn(|b| if b == a { on_faces[b] } else { on_centres[b] });
            f64::from(sample::linear_bracketed(&self.faces[a], brackets))
        })
    }

    /// Velocity at the sample point `lower + (index + offset) dx` of a cell
    /// centre (`offset` 1/2 on every axis) or a face (0 along its normal, 1/2
    /// elsewhere): the value [`MacVelocity::sample`] interpolates there, as the
    /// mean of the one, two or four faces of each component around it.
    #[inline]
    pub fn at_sample_point(&self, index: [usize; D], offset: [f64; D]) -> [f64; D] {
        std::array::from_fn(|a| {
            let faces = &self.faces[a];
            let shape = faces.shape();
            let strides = faces.strides();
            let data = faces.as_slice();
            // Per axis the two face indices to average (equal where the point
            // lies on a face of this component along that axis).
            let mut pairs = [(0usize, 0usize); D];
            for b in 0..D {
                let last = shape[b] - 1;
                let own = if b == a { 0.0 } else { 0.5 };
                let i = index[b];
                pairs[b] = if offset[b] > own {
                    (i.min(last), (i + 1).min(last))
                } else if offset[b] < own {
                    (i.saturating_sub(1).min(last), i.min(last))
                } else {
                    (i.min(last), i.min(last))
                };
            }
            let mut total = 0.0f64;
            for corner in 0..1usize << D {
                let offset: usize = (0..D)
                    .map(|b| {
                        let (lo, hi) = pairs[b];
                        strides[b] * if corner >> b & 1 == 1 { hi } else { lo }
                    })
                    .sum();
                total += f64::from(data[offset]);
            }
            total / (1usize << D) as f64
        })
    }

    /// Discrete divergence in cell `cell`: `sum_a (u_a(c + e_a) - u_a(c)) / dx`.
    #[inline]
    pub fn divergence(&self, cell: [usize; D]) -> f64 {
        let mut flux = 0.0;
        for a in 0..D {
            let mut upper = cell;
            upper[a] += 1;
            flux += f64::from(self.faces[a][upper]) - f64::from(self.faces[a][cell]);
        }
        flux / self.grid.dx()
    }

    /// An upper bound on the speed anywhere: the Euclidean norm of the per-axis
    /// largest face components.
    pub fn max_speed(&self) -> f64 {
        self.faces
            .iter()
            .map(|f| f64::from(f.max_abs()).powi(2))
            .sum::<f64>()
            .sqrt()
    }

    /// Whether every component is finite.
    pub fn all_finite(&self) -> bool {
        self.faces.iter().all(Array::all_finite)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::face_offset;

    #[test]
    fn samples_a_linear_field_exactly_and_measures_its_divergence() {
        let grid = Grid::new([0.0; 3], [1.0, 1.0, 0.5], [8, 8, 4]).unwrap();
        let mut u = MacVelocity::zeros(&grid);
        // u = (2x, -y, 0.5 z): divergence 2 - 1 + 0.5 = 1.5 everywhere.
        let scale = [2.0, -1.0, 0.5];
        for a in 0..3 {
            let g = grid.clone();
            u.component_mut(a)
                .par_update(|f, v| *v = (scale[a] * g.face_center(a, f)[a]) as f32);
        }
        let v = u.sample([0.3, 0.6, 0.2]);
        assert!(
            (v[0] - 0.6).abs() < 1e-6 && (v[1] + 0.6).abs() < 1e-6 && (v[2] - 0.1).abs() < 1e-6
        );
        assert!((u.divergence([3, 4, 1]) - 1.5).abs() < 1e-5);
        assert!((u.max_speed() - (4.0f64 + 1.0 + 0.0625).sqrt()).abs() < 1e-6);
    }

    #[test]
    fn the_velocity_at_sample_points_is_what_sampling_interpolates_there() {
        let grid = Grid::new([0.0; 3], [1.0, 0.75, 0.5], [4, 3, 2]).unwrap();
        let mut u = MacVelocity::zeros(&grid);
        for a in 0..3 {
            u.component_mut(a).par_update(|[i, j, k], v| {
                *v = ((i * 7 + j * 3 + k * 5 + a) % 11) as f32 - 4.0;
            });
        }
        let check = |index: [usize; 3], offset: [f64; 3]| {
            let point = std::array::from_fn(|b| (index[b] as f64 + offset[b]) * grid.dx());
            let (fast, slow) = (u.at_sample_point(index, offset), u.sample(point));
            for a in 0..3 {
                assert!((fast[a] - slow[a]).abs() < 1e-6, "{index:?} {offset:?}");
            }
        };
        for i in 0..=4 {
            for j in 0..=3 {
                for k in 0..=2 {
                    if i < 4 && j < 3 && k < 2 {
                        check([i, j, k], [0.5; 3]);
                    }
                    for axis in 0..3 {
                        let shape = grid.face_shape(axis);
                        if i < shape[0] && j < shape[1] && k < shape[2] {
                            check([i, j, k], face_offset(axis));
                        }
                    }
                }
            }
        }
    }
}
