//! Semi-Lagrangian advection and its limited MacCormack correction.
//!
//! A field `q` sampled at `x_i = lower + (i + offset) dx` is carried by the
//! velocity `u` over a step `dt`: `q^{n+1}(x_i) = q^n(X(x_i))`, where `X` traces the
//! characteristic through `x_i` back by `dt` (second-order Runge-Kutta, the
//! velocity frozen at time n). That is Stam's (1999) unconditionally stable
//! scheme, first order in space and time.
//!
//! MacCormack (Selle et al. 2008, equations 5-7): with `A` the semi-Lagrangian
//! operator and `A^R` the same traced forward,
//!
//! ```text
//! q_hat   = A q^n,        q_check = A^R q_hat,
//! q^{n+1} = q_hat + (q^n - q_check) / 2,
//! ```
//!
//! second order where the flow is smooth; the result is clamped to the range of
//! the samples the forward step blended, which keeps it free of new extrema.

use crate::barrier::{Barrier, VisibleStencil, clip, visible_stencil};
use crate::grid::{cell_offset, face_offset};
use crate::sample::{self, Boundary};
use crate::{Array, Grid, MacVelocity};

/// How fields are carried by the flow.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum AdvectionScheme {
    /// First-order semi-Lagrangian (Stam 1999).
    SemiLagrangian,
    /// Limited MacCormack (Selle et al. 2008): second order in smooth regions.
    #[default]
    MacCormack,
}

impl AdvectionScheme {
    /// Parses `"semi-lagrangian"` or `"maccormack"`.
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "semi-lagrangian" => Some(Self::SemiLagrangian),
            "maccormack" => Some(Self::MacCormack),
            _ => None,
        }
    }

    /// The names [`AdvectionScheme::parse`] accepts.
    pub const NAMES: &'static [&'static str] = &["semi-lagrangian", "maccormack"];
}

/// The point whose characteristic reaches `point` after `dt`: midpoint rule,
/// `x_mid = x - dt/2 u(x)`, `X = x - dt u(x_mid)`. A negative `dt` traces forward.
#[inline]
pub fn trace<const D: usize>(velocity: &MacVelocity<D>, point: [f64; D], dt: f64) -> [f64; D] {
    let u0 = velocity.sample(point);
    let mid: [f64; D] = std::array::from_fn(|a| point[a] - 0.5 * dt * u0[a]);
    let u1 = velocity.sample(mid);
    std::array::from_fn(|a| point[a] - dt * u1[a])
}

#[inline]
fn position<const D: usize>(grid: &Grid<D>, index: [usize; D], offset: [f64; D]) -> [f64; D] {
    let lower = grid.lower();
    std::array::from_fn(|a| lower[a] + (index[a] as f64 + offset[a]) * grid.dx())
}

/// Where a field's samples sit, and how it reads beyond its ends.
#[derive(Clone, Copy, Debug)]
pub struct Layout<const D: usize> {
    /// Sample offset in cells: 1/2 for cell centres, 0 along the normal of faces.
    pub offset: [f64; D],
    /// Reading beyond the samples.
    pub boundary: [Boundary; D],
    /// `open[a][side]`: beyond that end of axis `a` lies the outside, whose
    /// value ([`Carried::outside`]) a characteristic arriving from there brings
    /// in. Elsewhere the field reads by `boundary`.
    pub open: [[bool; 2]; D],
}

impl<const D: usize> Layout<D> {
    /// Cell-centred samples, clamped at the walls.
    pub fn cells() -> Self {
        Self {
            offset: cell_offset(),
            boundary: [Boundary::Clamp; D],
            open: [[false; 2]; D],
        }
    }

    /// Face samples normal to `axis`, clamped at the walls.
    pub fn faces(axis: usize) -> Self {
        Self {
            offset: face_offset(axis),
            boundary: [Boundary::Clamp; D],
            open: [[false; 2]; D],
        }
    }

    /// Samples at the grid nodes (the cell corners), clamped at the walls.
    pub fn nodes() -> Self {
        Self {
            offset: [0.0; D],
            boundary: [Boundary::Clamp; D],
            open: [[false; 2]; D],
        }
    }

    /// The same samples with the outside beyond the ends where `open` holds.
    pub fn open_at(self, open: [[bool; 2]; D]) -> Self {
        Self { open, ..self }
    }

    /// The weight of the outside in a multilinear sample at index coordinate
    /// `x` of an array of `shape`: the outside is a layer of samples one
    /// spacing beyond each open end, so along an axis it weighs the distance
    /// past the last sample (at most 1), and across axes the weights of what is
    /// inside multiply.
    #[inline]
    pub(crate) fn outside_weight(&self, x: [f64; D], shape: [usize; D]) -> f64 {
        let mut inside = 1.0;
        for a in 0..D {
            let last = (shape[a] - 1) as f64;
            let beyond = if self.open[a][0] && x[a] < 0.0 {
                -x[a]
            } else if self.open[a][1] && x[a] > last {
                x[a] - last
            } else {
                continue;
            };
            inside *= 1.0 - beyond.min(1.0);
        }
        1.0 - inside
    }
}

/// A field to carry, where its new values go, and its value outside the
/// domain (the air beyond an open wall: at rest, at the ambient temperature,
/// without smoke), which comes in where the flow enters.
#[derive(Debug)]
pub struct Carried<'a, const D: usize> {
    /// The field at time n.
    pub field: &'a Array<f32, D>,
    /// The field at time n+1, of `field`'s shape.
    pub out: &'a mut Array<f32, D>,
    /// The value beyond the layout's open ends.
    pub outside: f32,
}

impl<'a, const D: usize> Carried<'a, D> {
    /// `field`, carried into `out`, with `outside` beyond the open ends.
    pub fn new(field: &'a Array<f32, D>, out: &'a mut Array<f32, D>, outside: f32) -> Self {
        Self {
            field,
            out,
            outside,
        }
    }
}

/// `out = A q`: one semi-Lagrangian step of `dt` (negative: traced forward).
pub fn semi_lagrangian<const D: usize>(
    q: &Array<f32, D>,
    layout: Layout<D>,
    velocity: &MacVelocity<D>,
    dt: f64,
    out: &mut Array<f32, D>,
) {
    let grid = velocity.grid();
    out.par_update(|index, value| {
        let departure = trace(velocity, position(grid, index, layout.offset), dt);
        let x = grid.index_coordinate(departure, layout.offset);
        *value = sample::linear(q, x, layout.boundary);
    });
}

/// Work arrays of [`advect`], allocated once: they take the shape of the fields
/// advected, keeping their storage (so one serves the faces of every axis).
#[derive(Debug)]
pub struct AdvectionScratch<const D: usize> {
    /// Index coordinates of each sample's departure point, and (MacCormack) of
    /// where it arrives traced forward.
    traces: Array<[[f32; D]; 2], D>,
    forward: Array<f32, D>,
    /// The forward value and the range of the samples it blends.
    packed: Array<[f32; 3], D>,
    /// Per cell of the velocity's grid: whether every face of the cell is at
    /// rest ([`resting_cells`]).
    resting: Array<bool, D>,
}

impl<const D: usize> AdvectionScratch<D> {
    /// Scratch for fields of `shape`.
    pub fn new(shape: [usize; D]) -> Self {
        Self {
            traces: Array::new(shape, [[0.0; D]; 2]),
            forward: Array::new(shape, 0.0),
            packed: Array::new(shape, [0.0; 3]),
            resting: Array::new([0; D], false),
        }
    }

    fn fit(&mut self, shape: [usize; D], cells: [usize; D]) {
        self.traces.reshape(shape, [[0.0; D]; 2]);
        self.forward.reshape(shape, 0.0);
        self.packed.reshape(shape, [0.0; 3]);
        self.resting.reshape(cells, false);
    }
}

/// Marks the cells all of whose faces have velocity exactly zero (the air
/// of a liquid beyond its extrapolated layers, a fluid at rest). A sample
/// whose neighbouring cells all rest ([`at_rest`]) traces back to itself and
/// keeps its value, so the step need not trace or blend there.
fn resting_cells<const D: usize>(velocity: &MacVelocity<D>, resting: &mut Array<bool, D>) {
    resting.par_update(|cell, rest| {
        *rest = (0..D).all(|a| {
            let faces = velocity.component(a);
            let mut upper = cell;
            upper[a] += 1;
            faces[cell] == 0.0 && faces[upper] == 0.0
        });
    });
}

/// Whether every cell whose faces the velocity at the sample point `index`
/// of `offset` blends ([`MacVelocity::at_sample_point`], and
/// [`MacVelocity::sample`] there) rests: per axis the cells `index - 1` and
/// `index` where the point lies on a cell boundary (offset 0), else the cell
/// `index`.
#[inline]
fn at_rest<const D: usize>(resting: &Array<bool, D>, index: [usize; D], offset: [f64; D]) -> bool {
    let cells = resting.shape();
    let mut low = [0usize; D];
    let mut high = [0usize; D];
    for a in 0..D {
        let i = index[a].min(cells[a] - 1);
        high[a] = i;
        low[a] = if offset[a] == 0.0 {
            index[a].saturating_sub(1).min(cells[a] - 1)
        } else {
            i
        };
    }
    (0..1usize << D).all(|corner| {
        let cell: [usize; D] = std::array::from_fn(|a| {
            if corner >> a & 1 == 1 {
                high[a]
            } else {
                low[a]
            }
        });
        resting[cell]
    })
}

/// Advects one field over `dt` with `scheme`.
pub fn advect<const D: usize>(
    scheme: AdvectionScheme,
    carried: Carried<'_, D>,
    layout: Layout<D>,
    velocity: &MacVelocity<D>,
    dt: f64,
    scratch: &mut AdvectionScratch<D>,
) {
    advect_fields(scheme, &mut [carried], layout, velocity, dt, scratch, None);
}

/// Advects fields sampled alike over `dt` with `scheme`: the characteristics
/// are traced once for all of them.
///
/// MacCormack (Selle, Fedkiw, Kim, Liu, Rossignac 2008): `q_hat = A q`,
/// `q_check = A^R q_hat`, `out = q_hat + (q - q_check) / 2`, clamped to the
/// range of the samples `q_hat` blends. Both traces start with the velocity at
/// the sample itself, which is evaluated once.
///
/// A departure point beyond an open end of the layout reads the outside value
/// there (`q_hat` blends it in, and the clamp's range includes it): what flows
/// in is the quiescent outside, not a copy of the last sample. Clamping there
/// instead feeds an inflow its own momentum every step, which with strong
/// buoyancy grows without bound. The forward trace of the correction reads
/// beyond the ends by `boundary`: it only estimates the error of `q_hat`.
///
/// Where a `barrier` (thin sheets) stands in the flow, the characteristics
/// stop short of it and the samples near it see only their own side
/// ([`crate::barrier`]); there the step is semi-Lagrangian, as the
/// correction's forward trace would read across the sheet.
pub fn advect_fields<const D: usize>(
    scheme: AdvectionScheme,
    fields: &mut [Carried<'_, D>],
    layout: Layout<D>,
    velocity: &MacVelocity<D>,
    dt: f64,
    scratch: &mut AdvectionScratch<D>,
    barrier: Option<&dyn Barrier<D>>,
) {
    let Some(shape) = fields.first().map(|c| c.field.shape()) else {
        return;
    };
    let grid = velocity.grid();
    scratch.fit(shape, grid.cells());
    let back_too = scheme == AdvectionScheme::MacCormack;
    // Cell centres, faces and nodes: the velocity there needs no
    // interpolation, and where the cells around rest the sample stays.
    let on_sample_points = layout.offset.iter().all(|&o| o == 0.0 || o == 0.5);
    if on_sample_points {
        resting_cells(velocity, &mut scratch.resting);
    }
    let resting = &scratch.resting;
    let stays = |index: [usize; D]| on_sample_points && at_rest(resting, index, layout.offset);
    let to_index = |p: [f64; D]| -> [f32; D] {
        let x = grid.index_coordinate(p, layout.offset);
        std::array::from_fn(|a| x[a] as f32)
    };
    scratch.traces.par_update(|index, traces| {
        let point = position(grid, index, layout.offset);
        if stays(index) {
            let here = to_index(point);
            *traces = [here, here];
            return;
        }
        let u0 = if on_sample_points {
            velocity.at_sample_point(index, layout.offset)
        } else {
            velocity.sample(point)
        };
        let departure = |dt: f64| {
            let mid: [f64; D] = std::array::from_fn(|a| point[a] - 0.5 * dt * u0[a]);
            let u1 = velocity.sample(mid);
            let end = std::array::from_fn(|a| point[a] - dt * u1[a]);
            match barrier {
                Some(b) => clip(b, point, end, grid.dx()),
                None => end,
            }
        };
        traces[0] = to_index(departure(dt));
        if back_too {
            traces[1] = to_index(departure(-dt));
        }
    });
    let widen = |x: [f32; D]| -> [f64; D] { std::array::from_fn(|a| f64::from(x[a])) };
    let AdvectionScratch {
        traces,
        forward,
        packed,
        ..
    } = scratch;
    let traces = &*traces;
    let any_open = layout.open.iter().flatten().any(|&o| o);
    let lower = grid.lower();
    let dx = grid.dx();
    let world = |x: [f64; D]| -> [f64; D] {
        std::array::from_fn(|a| lower[a] + (x[a] + layout.offset[a]) * dx)
    };
    // Near a barrier: the stencil at the departure point `x` seen from there
    // (`None`: away from every barrier, the plain stencil).
    let seen = |x: [f64; D]| -> Option<Option<VisibleStencil<D>>> {
        let b = barrier?;
        let point = world(x);
        b.near(point).then(|| {
            visible_stencil(
                shape,
                x,
                layout.boundary,
                point,
                |i| position(grid, i, layout.offset),
                b,
            )
        })
    };
    // The value a sample near a barrier takes: the blend of what its
    // departure point sees, else its own (where the characteristic began),
    // with the stencil's range.
    let blocked = |q: &Array<f32, D>, index: [usize; D], x: [f64; D]| -> Option<(f32, f32, f32)> {
        let stencil = seen(x)?;
        Some(match stencil {
            None => (q[index], q[index], q[index]),
            Some(s) => {
                let mut min = f32::INFINITY;
                let mut max = f32::NEG_INFINITY;
                for &i in &s.samples[..s.count] {
                    min = min.min(q[i]);
                    max = max.max(q[i]);
                }
                (s.blend(|i| f64::from(q[i])) as f32, min, max)
            }
        })
    };
    for Carried {
        field: q,
        out,
        outside,
    } in fields.iter_mut()
    {
        let (q, outside): (&Array<f32, D>, f32) = (q, *outside);
        let with_outside = |x: [f64; D], value: f32| -> f32 {
            if !any_open {
                return value;
            }
            let w = layout.outside_weight(x, shape);
            if w == 0.0 {
                value
            } else {
                (f64::from(value) + w * f64::from(outside - value)) as f32
            }
        };
        match scheme {
            AdvectionScheme::SemiLagrangian => {
                out.par_update(|index, value| {
                    let x = widen(traces[index][0]);
                    if stays(index) {
                        *value = q[index];
                        return;
                    }
                    let inside = match blocked(q, index, x) {
                        Some((v, _, _)) => v,
                        None => sample::linear(q, x, layout.boundary),
                    };
                    *value = with_outside(x, inside);
                });
            }
            AdvectionScheme::MacCormack => {
                packed.par_update(|index, entry| {
                    if stays(index) {
                        *entry = [q[index]; 3];
                        return;
                    }
                    let x = widen(traces[index][0]);
                    let (inside, mut min, mut max) = blocked(q, index, x)
                        .unwrap_or_else(|| sample::linear_with_range(q, x, layout.boundary));
                    let value = with_outside(x, inside);
                    if value != inside {
                        min = min.min(outside);
                        max = max.max(outside);
                    }
                    *entry = [value, min, max];
                });
                {
                    let packed = &*packed;
                    forward.par_update(|index, value| *value = packed[index][0]);
                }
                let (packed, forward) = (&*packed, &*forward);
                let near = |index: [usize; D]| {
                    barrier.is_some_and(|b| {
                        let here = position(grid, index, layout.offset);
                        b.near(here) || b.near(world(widen(traces[index][0])))
                    })
                };
                out.par_update(|index, value| {
                    let [ahead, min, max] = packed[index];
                    if stays(index) || near(index) {
                        *value = ahead;
                        return;
                    }
                    let check = sample::linear(forward, widen(traces[index][1]), layout.boundary);
                    *value = (ahead + 0.5 * (q[index] - check)).clamp(min, max);
                });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn periodic_layout() -> Layout<2> {
        Layout {
            offset: cell_offset(),
            boundary: [Boundary::Periodic; 2],
            open: [[false; 2]; 2],
        }
    }

    fn uniform_flow(grid: &Grid<2>, u: [f32; 2]) -> MacVelocity<2> {
        let mut v = MacVelocity::zeros(grid);
        for a in 0..2 {
            v.component_mut(a).fill(u[a]);
        }
        v
    }

    /// A rotation inside a disc of radius 0.25 about the centre of the unit
    /// square, at rest outside it (faces set exactly to zero).
    fn spinning_disc(grid: &Grid<2>) -> MacVelocity<2> {
        let mut v = MacVelocity::zeros(grid);
        for a in 0..2 {
            let g = grid.clone();
            let faces = Array::from_fn_par(grid.face_shape(a), move |index| {
                let p = g.face_center(a, index);
                let (x, y) = (p[0] - 0.5, p[1] - 0.5);
                if x * x + y * y > 0.25f64.powi(2) {
                    0.0
                } else if a == 0 {
                    -y as f32
                } else {
                    x as f32
                }
            });
            *v.component_mut(a) = faces;
        }
        v
    }

    #[test]
    fn samples_where_the_flow_rests_keep_their_values_and_the_rest_trace_as_before() {
        // The traced step skips the samples around which every face is at
        // rest; it must give what tracing every sample gives.
        let grid = Grid::new([0.0; 2], [1.0; 2], [48, 48]).unwrap();
        let velocity = spinning_disc(&grid);
        let dt = 0.05;
        for layout in [Layout::cells(), Layout::faces(0), Layout::faces(1)] {
            let shape: [usize; 2] =
                std::array::from_fn(|a| grid.cells()[a] + usize::from(layout.offset[a] == 0.0));
            let g = grid.clone();
            let q = Array::from_fn_par(shape, move |index| {
                let [x, y]: [f64; 2] =
                    std::array::from_fn(|a| (index[a] as f64 + layout.offset[a]) * g.dx());
                (3.0 * x + (7.0 * y).sin()) as f32
            });
            let mut traced = q.clone();
            semi_lagrangian(&q, layout, &velocity, dt, &mut traced);
            let mut skipped = q.clone();
            let mut scratch = AdvectionScratch::new(q.shape());
            advect(
                AdvectionScheme::SemiLagrangian,
                Carried::new(&q, &mut skipped, 0.0),
                layout,
                &velocity,
                dt,
                &mut scratch,
            );
            let mut resting = 0;
            for (index, value) in skipped.as_slice().iter().enumerate() {
                let sample = q.unravel(index);
                assert!(
                    (value - traced[sample]).abs() < 1e-5,
                    "sample {sample:?}: {value} against {}",
                    traced[sample]
                );
                if at_rest(&scratch.resting, sample, layout.offset) {
                    resting += 1;
                    assert_eq!(*value, q[sample], "a resting sample moved");
                }
            }
            assert!(resting > 1000, "only {resting} samples rest");
            let moved = skipped
                .as_slice()
                .iter()
                .zip(q.as_slice())
                .filter(|(a, b)| (*a - *b).abs() > 1e-3)
                .count();
            assert!(moved > 100, "the disc's samples should move: {moved}");
        }
    }

    /// A smooth bump on the periodic unit square.
    fn bump(grid: &Grid<2>) -> Array<f32, 2> {
        let g = grid.clone();
        Array::from_fn_par(grid.cells(), move |index| {
            let [x, y] = g.cell_center(index);
            let r2 = (x - 0.5).powi(2) + (y - 0.5).powi(2);
            (-r2 / (2.0 * 0.1f64.powi(2))).exp() as f32
        })
    }

    /// Carries the bump once around the periodic square, diagonally, and returns
    /// the L1 error against the start.
    fn round_trip_error(scheme: AdvectionScheme, cells: usize) -> f64 {
        let grid = Grid::new([0.0; 2], [1.0; 2], [cells; 2]).unwrap();
        let velocity = uniform_flow(&grid, [1.0, 0.5]);
        let start = bump(&grid);
        // Two units of time: the bump goes twice around along x and once along y.
        // Steps of CFL number 0.8 along x, so interpolation error shows.
        let steps = (2.0 * cells as f64 / 0.8).round() as usize;
        let dt = 2.0 / steps as f64;
        let mut q = start.clone();
        let mut out = q.clone();
        let mut scratch = AdvectionScratch::new(q.shape());
        for _ in 0..steps {
            advect(
                scheme,
                Carried::new(&q, &mut out, 0.0),
                periodic_layout(),
                &velocity,
                dt,
                &mut scratch,
            );
            std::mem::swap(&mut q, &mut out);
        }
        let h2 = grid.dx() * grid.dx();
        q.as_slice()
            .iter()
            .zip(start.as_slice())
            .map(|(a, b)| f64::from((a - b).abs()) * h2)
            .sum()
    }

    #[test]
    fn uniform_periodic_flow_returns_the_field_with_bounded_error() {
        // Exact answer: after one period the bump is back where it started
        // (a translation by whole periods, 2 along x and 1 along y).
        let sl = round_trip_error(AdvectionScheme::SemiLagrangian, 64);
        let mc = round_trip_error(AdvectionScheme::MacCormack, 64);
        // The bump's own L1 norm is 2 pi sigma^2 = 0.063.
        assert!(sl < 0.05, "semi-Lagrangian error {sl}");
        assert!(mc < 0.01, "MacCormack error {mc}");
        assert!(
            mc < 0.25 * sl,
            "MacCormack {mc} should beat semi-Lagrangian {sl} clearly"
        );
    }

    #[test]
    fn maccormack_converges_faster_under_refinement() {
        let coarse = round_trip_error(AdvectionScheme::MacCormack, 32);
        let fine = round_trip_error(AdvectionScheme::MacCormack, 64);
        let sl_coarse = round_trip_error(AdvectionScheme::SemiLagrangian, 32);
        let sl_fine = round_trip_error(AdvectionScheme::SemiLagrangian, 64);
        let order_mc = (coarse / fine).log2();
        let order_sl = (sl_coarse / sl_fine).log2();
        eprintln!(
            "L1 errors: MacCormack {coarse:.2e} -> {fine:.2e}, semi-Lagrangian {sl_coarse:.2e} -> {sl_fine:.2e}"
        );
        assert!(
            order_mc > order_sl + 0.5,
            "orders: MacCormack {order_mc}, semi-Lagrangian {order_sl}"
        );
        assert!(order_mc > 1.5, "MacCormack order {order_mc}");
    }

    /// Uniform flow along x entering through the open lower end of x carries
    /// the outside in: the exact solution is the outside value upstream of
    /// `x = u t` and the initial value downstream, so the mean over the unit
    /// length is `1 - u t`. With the end closed the field keeps its value.
    #[test]
    fn inflow_through_an_open_end_brings_the_outside_value() {
        let grid = Grid::new([0.0; 2], [1.0, 0.25], [64, 16]).unwrap();
        let velocity = uniform_flow(&grid, [1.0, 0.0]);
        let (steps, dt) = (40, 0.25 / 40.0);
        let travelled = steps as f64 * dt;
        for scheme in [AdvectionScheme::SemiLagrangian, AdvectionScheme::MacCormack] {
            for open in [false, true] {
                let layout = Layout::cells().open_at([[open, false], [false; 2]]);
                let mut q = Array::new(grid.cells(), 1.0f32);
                let mut out = q.clone();
                let mut scratch = AdvectionScratch::new(q.shape());
                for _ in 0..steps {
                    let carried = Carried::new(&q, &mut out, 0.0);
                    advect(scheme, carried, layout, &velocity, dt, &mut scratch);
                    std::mem::swap(&mut q, &mut out);
                }
                let values = q.as_slice();
                assert!(values.iter().all(|v| (0.0..=1.0).contains(v)), "{scheme:?}");
                let mean = values.iter().map(|&v| f64::from(v)).sum::<f64>() / values.len() as f64;
                let expected = if open { 1.0 - travelled } else { 1.0 };
                // Semi-Lagrangian steps in uniform flow are upwind steps, whose
                // sum changes only by the flux through the ends; MacCormack
                // keeps the front sharper and places it within a cell.
                let tolerance = match scheme {
                    AdvectionScheme::SemiLagrangian => 1e-5,
                    AdvectionScheme::MacCormack => grid.dx(),
                };
                assert!(
                    (mean - expected).abs() < tolerance,
                    "{scheme:?}, open {open}: mean {mean}, expected {expected}"
                );
            }
        }
    }

    #[test]
    fn the_outside_weighs_the_distance_past_each_open_end() {
        let layout = Layout::<2>::cells().open_at([[true, true], [false, true]]);
        let shape = [8, 8];
        assert_eq!(layout.outside_weight([3.0, 4.0], shape), 0.0);
        assert_eq!(layout.outside_weight([-0.25, 4.0], shape), 0.25);
        assert_eq!(layout.outside_weight([9.0, 4.0], shape), 1.0);
        // Past the closed lower end of y the field clamps: no outside.
        assert_eq!(layout.outside_weight([3.0, -0.5], shape), 0.0);
        // Past two open ends the inside weighs (1 - 1/2)(1 - 1/2).
        assert_eq!(layout.outside_weight([7.5, 7.5], shape), 0.75);
    }

    #[test]
    fn limited_maccormack_creates_no_new_extrema() {
        let grid = Grid::new([0.0; 2], [1.0; 2], [32; 2]).unwrap();
        let velocity = uniform_flow(&grid, [0.7, -0.3]);
        let g = grid.clone();
        let q = Array::from_fn_par(grid.cells(), move |index| {
            let [x, y] = g.cell_center(index);
            if (0.3..0.6).contains(&x) && (0.2..0.5).contains(&y) {
                1.0
            } else {
                0.0
            }
        });
        let (mut out, mut scratch) = (q.clone(), AdvectionScratch::new(q.shape()));
        advect(
            AdvectionScheme::MacCormack,
            Carried::new(&q, &mut out, 0.0),
            Layout::cells(),
            &velocity,
            0.02,
            &mut scratch,
        );
        let (lo, hi) = out
            .as_slice()
            .iter()
            .fold((f32::MAX, f32::MIN), |(l, h), v| (l.min(*v), h.max(*v)));
        assert!(lo >= 0.0 && hi <= 1.0, "range [{lo}, {hi}]");
    }
}
