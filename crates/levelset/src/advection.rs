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
}

impl<const D: usize> Layout<D> {
    /// Cell-centred samples, clamped at the walls.
    pub fn cells() -> Self {
        Self {
            offset: cell_offset(),
            boundary: [Boundary::Clamp; D],
        }
    }

    /// Face samples normal to `axis`, clamped at the walls.
    pub fn faces(axis: usize) -> Self {
        Self {
            offset: face_offset(axis),
            boundary: [Boundary::Clamp; D],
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
}

impl<const D: usize> AdvectionScratch<D> {
    /// Scratch for fields of `shape`.
    pub fn new(shape: [usize; D]) -> Self {
        Self {
            traces: Array::new(shape, [[0.0; D]; 2]),
            forward: Array::new(shape, 0.0),
            packed: Array::new(shape, [0.0; 3]),
        }
    }

    fn fit(&mut self, shape: [usize; D]) {
        self.traces.reshape(shape, [[0.0; D]; 2]);
        self.forward.reshape(shape, 0.0);
        self.packed.reshape(shape, [0.0; 3]);
    }
}

/// Advects `q` over `dt` with `scheme`, writing into `out` (of `q`'s shape).
pub fn advect<const D: usize>(
    scheme: AdvectionScheme,
    q: &Array<f32, D>,
    layout: Layout<D>,
    velocity: &MacVelocity<D>,
    dt: f64,
    out: &mut Array<f32, D>,
    scratch: &mut AdvectionScratch<D>,
) {
    advect_fields(scheme, &mut [(q, out)], layout, velocity, dt, scratch);
}

/// Advects each `(q, out)` pair of fields sampled alike over `dt` with
/// `scheme`: the characteristics are traced once for all of them.
///
/// MacCormack (Selle, Fedkiw, Kim, Liu, Rossignac 2008): `q_hat = A q`,
/// `q_check = A^R q_hat`, `out = q_hat + (q - q_check) / 2`, clamped to the
/// range of the samples `q_hat` blends. Both traces start with the velocity at
/// the sample itself, which is evaluated once.
pub fn advect_fields<const D: usize>(
    scheme: AdvectionScheme,
    fields: &mut [(&Array<f32, D>, &mut Array<f32, D>)],
    layout: Layout<D>,
    velocity: &MacVelocity<D>,
    dt: f64,
    scratch: &mut AdvectionScratch<D>,
) {
    let Some(shape) = fields.first().map(|(q, _)| q.shape()) else {
        return;
    };
    scratch.fit(shape);
    let grid = velocity.grid();
    let back_too = scheme == AdvectionScheme::MacCormack;
    // Cell centres and faces: the velocity there needs no interpolation.
    let on_sample_points = layout.offset.iter().all(|&o| o == 0.0 || o == 0.5);
    let to_index = |p: [f64; D]| -> [f32; D] {
        let x = grid.index_coordinate(p, layout.offset);
        std::array::from_fn(|a| x[a] as f32)
    };
    scratch.traces.par_update(|index, traces| {
        let point = position(grid, index, layout.offset);
        let u0 = if on_sample_points {
            velocity.at_sample_point(index, layout.offset)
        } else {
            velocity.sample(point)
        };
        let departure = |dt: f64| {
            let mid: [f64; D] = std::array::from_fn(|a| point[a] - 0.5 * dt * u0[a]);
            let u1 = velocity.sample(mid);
            std::array::from_fn(|a| point[a] - dt * u1[a])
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
    } = scratch;
    let traces = &*traces;
    for (q, out) in fields.iter_mut() {
        let q: &Array<f32, D> = q;
        match scheme {
            AdvectionScheme::SemiLagrangian => {
                out.par_update(|index, value| {
                    *value = sample::linear(q, widen(traces[index][0]), layout.boundary);
                });
            }
            AdvectionScheme::MacCormack => {
                packed.par_update(|index, entry| {
                    let (value, min, max) =
                        sample::linear_with_range(q, widen(traces[index][0]), layout.boundary);
                    *entry = [value, min, max];
                });
                {
                    let packed = &*packed;
                    forward.par_update(|index, value| *value = packed[index][0]);
                }
                let (packed, forward) = (&*packed, &*forward);
                out.par_update(|index, value| {
                    let check = sample::linear(forward, widen(traces[index][1]), layout.boundary);
                    let [ahead, min, max] = packed[index];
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
        }
    }

    fn uniform_flow(grid: &Grid<2>, u: [f32; 2]) -> MacVelocity<2> {
        let mut v = MacVelocity::zeros(grid);
        for a in 0..2 {
            v.component_mut(a).fill(u[a]);
        }
        v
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
                &q,
                periodic_layout(),
                &velocity,
                dt,
                &mut out,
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
            &q,
            Layout::cells(),
            &velocity,
            0.02,
            &mut out,
            &mut scratch,
        );
        let (lo, hi) = out
            .as_slice()
            .iter()
            .fold((f32::MAX, f32::MIN), |(l, h), v| (l.min(*v), h.max(*v)));
        assert!(lo >= 0.0 && hi <= 1.0, "range [{lo}, {hi}]");
    }
}
