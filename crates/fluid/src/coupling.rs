//! The coupling pressure of solids and fluid (Guendelman, Selle, Losasso and
//! Fedkiw 2005; Losasso et al. 2006, section VIII): the pressure the fluid
//! presses on the solids with, from one variable-density Poisson solve over
//! the fluid and the solids together,
//!
//! ```text
//! div(grad p / rho) = div u_cp / dt,
//! ```
//!
//! with `rho` the solid's density on the faces a solid coupled two ways
//! covers and the fluid's elsewhere, and `u_cp` the fluid's intermediate
//! velocity `u*` in the fluid and the solid's velocity inside it. That
//! velocity is the solid's effective velocity over the step *less what the
//! last coupling forces gave it*: then, like `u*`, it holds every force but
//! the pressure, and a neutrally buoyant body at rest in still fluid sees
//! exactly the hydrostatic pressure that holds it there (the paper's
//! improved `u_old`). This pressure only gives the solids their forces; the
//! fluid's own velocity comes from its projection with the solids as
//! Neumann boundaries.
//!
//! A solid that rises out of a liquid's free surface is not a fluid there:
//! treated as one, the part of it in the air, held at zero pressure on its
//! sides, would flow out sideways within the solve and stop weighing on the
//! part below (a box of half the water's density, floating at rest at its
//! Archimedes draft, then feels 0.85 of its weight). Above the surface the
//! coupled solve therefore knows the solid's pressure instead of solving
//! for it: the weight per area of the solid above each such cell centre
//! ([`CoupledSolids::weight`]), the stress a rigid body at rest carries
//! down to its wetted part. The wetted part is solved as the paper says.
//! The surface force takes zero pressure, the air's, on the part out of the
//! liquid.
//!
//! To sample the pressure at a solid's surface near a wall or a static
//! obstacle, the cells beyond are filled from the pressure derivative the
//! momentum equation gives on the face between, `dp/dn = rho (u* - u_new) /
//! dt` with `u_new` the wall's velocity (section VIII), and a linear profile
//! across the face. Air beyond a free surface is at zero pressure.

use crate::FluidError;
use meltburn_levelset::array::strides_of;
use meltburn_levelset::{Array, Grid, MacVelocity};
use meltburn_pressure::{CellKind, Projection, Wall};
use rayon::prelude::*;

/// Solids coupled two ways to the fluid over a step: the cells they cover,
/// their velocity for the coupled solve on those cells' faces, and their
/// density there.
#[derive(Clone, Debug)]
pub struct CoupledSolids<const D: usize> {
    /// Cells whose centre lies inside a solid coupled two ways (each also
    /// among [`crate::MovingSolids::cells`]).
    pub cells: Array<bool, D>,
    /// On the faces of those cells, m/s: the solid's effective velocity over
    /// the step less the velocity the last coupling forces gave it over the
    /// step (read only there).
    pub velocity: MacVelocity<D>,
    /// The solid's density on every face of those cells, kg/m^3, and zero on
    /// every other face.
    pub density: [Array<f32, D>; D],
    /// In each of those cells, the weight per area of the solid above its
    /// centre along gravity, Pa: the pressure there when it stands out of a
    /// free surface.
    pub weight: Array<f32, D>,
}

impl<const D: usize> CoupledSolids<D> {
    /// Checks the shapes against `grid` and the values.
    pub(crate) fn check(&self, grid: &Grid<D>) -> Result<(), FluidError> {
        let shape_error =
            |field, shape: &[usize], expected: usize, actual: usize| FluidError::Shape {
                field,
                source: meltburn_levelset::array::ShapeError {
                    shape: shape.to_vec(),
                    expected,
                    actual,
                },
            };
        for (field, len) in [
            ("coupled solid cells", self.cells.len()),
            ("coupled solid weight", self.weight.len()),
        ] {
            if len != grid.cell_count() {
                return Err(shape_error(field, &grid.cells(), grid.cell_count(), len));
            }
        }
        if self.weight.as_slice().iter().any(|w| !w.is_finite()) {
            return Err(FluidError::NonFinite("coupled solid weight"));
        }
        for a in 0..D {
            let shape = grid.face_shape(a);
            let expected: usize = shape.iter().product();
            for (field, actual) in [
                ("coupled solid velocity", self.velocity.component(a).len()),
                ("coupled solid density", self.density[a].len()),
            ] {
                if actual != expected {
                    return Err(shape_error(field, &shape, expected, actual));
                }
            }
        }
        if !self.velocity.all_finite() {
            return Err(FluidError::NonFinite("coupled solid velocity"));
        }
        if self
            .density
            .iter()
            .any(|d| d.as_slice().iter().any(|&r| !(r.is_finite() && r >= 0.0)))
        {
            return Err(FluidError::NonFinite("coupled solid density"));
        }
        Ok(())
    }
}

/// The coupled solve's own projection and what it works in.
#[derive(Debug)]
pub(crate) struct CouplingSolve<const D: usize> {
    pub(crate) projection: Projection<D>,
    /// `u_cp`, then what the solve made of it.
    pub(crate) velocity: MacVelocity<D>,
    /// The pressure with a layer of ghost cells, for sampling.
    pub(crate) surface: SurfacePressure<D>,
}

/// The coupling pressure at cell centres with one layer of ghost cells around
/// the domain, and the cells outside the coupled fluid filled as the module
/// documentation says: sampled by multilinear interpolation anywhere in the
/// domain.
#[derive(Clone, Debug)]
pub struct SurfacePressure<const D: usize> {
    lower: [f64; D],
    dx: f64,
    /// The padded shape: two more cells than the grid along every axis.
    shape: [usize; D],
    strides: [usize; D],
    values: Vec<f64>,
}

impl<const D: usize> SurfacePressure<D> {
    /// Zero pressure everywhere on `grid`.
    pub(crate) fn zeros(grid: &Grid<D>) -> Self {
        let shape = grid.cells().map(|n| n + 2);
        Self {
            lower: grid.lower(),
            dx: grid.dx(),
            shape,
            strides: strides_of(shape),
            values: vec![0.0; shape.iter().product()],
        }
    }

    /// The pressure at `x`, Pa: multilinear between the cell centres (the
    /// ghost layer's included), constant beyond the ghost layer.
    pub fn at(&self, x: [f64; D]) -> f64 {
        let mut base = [0usize; D];
        let mut weight = [0.0; D];
        for a in 0..D {
            // Padded cell i has its centre at lower + (i - 0.5) dx.
            let g = ((x[a] - self.lower[a]) / self.dx + 0.5).clamp(0.0, (self.shape[a] - 1) as f64);
            let i = (g.floor() as usize).min(self.shape[a] - 2);
            base[a] = i;
            weight[a] = g - i as f64;
        }
        let mut total = 0.0;
        for corner in 0..(1usize << D) {
            let mut w = 1.0;
            let mut flat = 0;
            for a in 0..D {
                let up = (corner >> a) & 1;
                w *= if up == 1 { weight[a] } else { 1.0 - weight[a] };
                flat += (base[a] + up) * self.strides[a];
            }
            if w != 0.0 {
                total += w * self.values[flat];
            }
        }
        total
    }

    /// Fills from the coupled solve's `pressure` on the cells of kinds
    /// `cells`, with the ghost values of the module documentation: `before`
    /// holds `u*` on every face and `after` the velocity the walls and
    /// static or one-way solids impose on their faces; `density` the
    /// fluid's, `solids` the two-way solids' face densities (zero elsewhere).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn fill(
        &mut self,
        pressure: &[f64],
        cells: &Array<CellKind, D>,
        walls: &[[Wall; 2]; D],
        before: &MacVelocity<D>,
        after: &MacVelocity<D>,
        density: f64,
        solids: &[Array<f32, D>; D],
        dt: f64,
    ) {
        let n = cells.shape();
        let cell_strides = cells.strides();
        let (shape, strides, dx) = (self.shape, self.strides, self.dx);
        // Whether each padded cell holds a pressure or a ghost value yet.
        let mut known = vec![false; self.values.len()];
        let inner = |padded: [usize; D]| -> Option<[usize; D]> {
            let mut c = [0; D];
            for a in 0..D {
                if padded[a] == 0 || padded[a] > n[a] {
                    return None;
                }
                c[a] = padded[a] - 1;
            }
            Some(c)
        };
        let flat_cell = |c: [usize; D]| -> usize { (0..D).map(|b| c[b] * cell_strides[b]).sum() };
        // The pressures of the coupled fluid, zero in the air.
        self.values
            .par_iter_mut()
            .zip(known.par_iter_mut())
            .enumerate()
            .with_min_len(4096)
            .for_each(|(p, (value, known))| {
                let padded = meltburn_levelset::array::unravel(p, &shape, &strides);
                *value = 0.0;
                if let Some(c) = inner(padded) {
                    match cells[c] {
                        CellKind::Fluid => {
                            *value = pressure[flat_cell(c)];
                            *known = true;
                        }
                        CellKind::Air => *known = true,
                        CellKind::Solid => {}
                    }
                }
            });
        // Ghost values across every face between a coupled fluid cell and a
        // wall, a static obstacle or a one-way solid.
        let values = &self.values;
        let known_now = &known;
        let ghosts: Vec<(usize, f64)> = (0..values.len())
            .into_par_iter()
            .with_min_len(4096)
            .filter(|&p| !known_now[p])
            .filter_map(|p| {
                let padded = meltburn_levelset::array::unravel(p, &shape, &strides);
                let (mut sum, mut count) = (0.0, 0usize);
                for a in 0..D {
                    for side in [0usize, 1] {
                        // The neighbour along `a`, below (side 0) or above.
                        let mut nb = padded;
                        if side == 0 {
                            if nb[a] == 0 {
                                continue;
                            }
                            nb[a] -= 1;
                        } else {
                            if nb[a] + 1 >= shape[a] {
                                continue;
                            }
                            nb[a] += 1;
                        }
                        let Some(c) = inner(nb) else { continue };
                        if cells[c] != CellKind::Fluid {
                            continue;
                        }
                        let p_nb = pressure[flat_cell(c)];
                        // The face between, in the grid's face layout of `a`:
                        // its index along `a` is the upper cell's: the
                        // ghost's when the neighbour is below it.
                        let mut face = c;
                        if side == 0 {
                            face[a] += 1;
                        }
                        let wall = if padded[a] == 0 {
                            Some(walls[a][0])
                        } else if padded[a] > n[a] {
                            Some(walls[a][1])
                        } else {
                            None
                        };
                        if wall == Some(Wall::Open) {
                            // Zero pressure on the open wall itself.
                            sum -= p_nb;
                            count += 1;
                            continue;
                        }
                        let u_star = f64::from(before.component(a)[face]);
                        let u_new = f64::from(after.component(a)[face]);
                        let rho = match solids[a][face] {
                            r if r > 0.0 => f64::from(r),
                            _ => density,
                        };
                        // dp/dx_a on the face, and the ghost a cell away.
                        let gradient = rho * (u_star - u_new) / dt;
                        sum += if side == 0 {
                            p_nb + dx * gradient
                        } else {
                            p_nb - dx * gradient
                        };
                        count += 1;
                    }
                }
                (count > 0).then(|| (p, sum / count as f64))
            })
            .collect();
        for (p, v) in ghosts {
            self.values[p] = v;
            known[p] = true;
        }
        // Two more layers, each cell the mean of its known neighbours: a
        // surface point near an edge or corner of an obstacle reads them.
        for _ in 0..2 {
            let values = &self.values;
            let known_now = &known;
            let layer: Vec<(usize, f64)> = (0..values.len())
                .into_par_iter()
                .with_min_len(4096)
                .filter(|&p| !known_now[p])
                .filter_map(|p| {
                    let (mut sum, mut count) = (0.0, 0usize);
                    for a in 0..D {
                        let i = (p / strides[a]) % shape[a];
                        if i > 0 && known_now[p - strides[a]] {
                            sum += values[p - strides[a]];
                            count += 1;
                        }
                        if i + 1 < shape[a] && known_now[p + strides[a]] {
                            sum += values[p + strides[a]];
                            count += 1;
                        }
                    }
                    (count > 0).then(|| (p, sum / count as f64))
                })
                .collect();
            for (p, v) in layer {
                self.values[p] = v;
                known[p] = true;
            }
        }
    }
}
