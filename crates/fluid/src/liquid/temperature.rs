//! The liquid's temperature: the heat that melts what it touches (Losasso et
//! al. 2006, section V and Figures 8, 9 and 13: ice cubes melted by a stream
//! of hot water, or floating in warm water).
//!
//! A field per cell, carried by the liquid's velocity like the gas's
//! temperature, `T_t + u . grad T = 0`, with neither diffusion nor exchange
//! with the solids (the paper's hot water keeps its heat). It is defined in
//! every cell, air too: where liquid moves into the air, the back-trace
//! reaches into the liquid and brings its temperature. Sources hold their
//! cells at their own temperature; still air at the ambient temperature
//! comes in through open walls.

use meltburn_levelset::advection::{AdvectionScheme, AdvectionScratch, Carried, Layout};
use meltburn_levelset::barrier::Barrier;
use meltburn_levelset::sample::{Boundary, linear};
use meltburn_levelset::shapes::SignedDistance;
use meltburn_levelset::{Array, Grid, MacVelocity, advection};

/// The liquid's temperature field, K.
#[derive(Debug)]
pub struct LiquidTemperature<const D: usize> {
    field: Array<f32, D>,
    next: Array<f32, D>,
    scratch: AdvectionScratch<D>,
    ambient: f32,
}

impl<const D: usize> LiquidTemperature<D> {
    /// Every cell at `ambient` (K), then those inside each of `regions` at
    /// its temperature (a later region over an earlier one).
    pub fn new(grid: &Grid<D>, ambient: f64, regions: &[(&dyn SignedDistance<D>, f64)]) -> Self {
        let field = Array::from_fn_par(grid.cells(), |i| {
            let p = grid.cell_center(i);
            regions
                .iter()
                .rev()
                .find(|(shape, _)| shape.signed_distance(p) < 0.0)
                .map_or(ambient, |(_, t)| *t) as f32
        });
        Self {
            next: field.clone(),
            field,
            scratch: AdvectionScratch::new(grid.cells()),
            ambient: ambient as f32,
        }
    }

    /// The temperature per cell, K.
    pub fn field(&self) -> &Array<f32, D> {
        &self.field
    }

    /// The ambient temperature, K: the air's, and the liquid's where no
    /// region or source gave it one.
    pub fn ambient(&self) -> f64 {
        f64::from(self.ambient)
    }

    /// Replaces the field (a restored state; same shape).
    pub(crate) fn set_field(&mut self, field: Array<f32, D>) {
        self.field = field;
    }

    /// Carries the field by `velocity` over `dt` with `scheme`, the ambient
    /// temperature coming in through the `open` walls.
    pub(crate) fn advect(
        &mut self,
        scheme: AdvectionScheme,
        velocity: &MacVelocity<D>,
        dt: f64,
        open: [[bool; 2]; D],
        barrier: Option<&dyn Barrier<D>>,
    ) {
        advection::advect_fields(
            scheme,
            &mut [Carried::new(&self.field, &mut self.next, self.ambient)],
            Layout::cells().open_at(open),
            velocity,
            dt,
            &mut self.scratch,
            barrier,
        );
        std::mem::swap(&mut self.field, &mut self.next);
    }

    /// Holds the cells inside `phi < 0` at `temperature` (K).
    pub(crate) fn hold(&mut self, phi: &Array<f32, D>, temperature: f32) {
        for (t, p) in self.field.as_mut_slice().iter_mut().zip(phi.as_slice()) {
            if *p < 0.0 {
                *t = temperature;
            }
        }
    }

    /// The temperature at `x` (m), K: multilinear between cell centres.
    pub fn at(&self, grid: &Grid<D>, x: [f64; D]) -> f64 {
        let index = grid.index_coordinate(x, [0.5; D]);
        f64::from(linear(&self.field, index, [Boundary::Clamp; D]))
    }

    /// The highest temperature anywhere, K.
    pub fn hottest(&self) -> f64 {
        f64::from(
            self.field
                .as_slice()
                .iter()
                .copied()
                .fold(self.ambient, f32::max),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use meltburn_levelset::shapes::Sphere;

    /// A warm disk carried across still water by a uniform flow keeps its
    /// temperature (pure transport, no source and no diffusion: its centre
    /// moves with the flow, its peak stays bounded by the values it started
    /// with).
    #[test]
    fn a_warm_patch_rides_the_flow() {
        let grid = Grid::new([0.0, 0.0], [1.0, 1.0], [64, 64]).unwrap_or_else(|e| panic!("{e}"));
        let disk = Sphere::new([0.3, 0.5], 0.12).unwrap_or_else(|e| panic!("{e}"));
        let mut t = LiquidTemperature::new(&grid, 280.0, &[(&disk, 320.0)]);
        let mut velocity = MacVelocity::zeros(&grid);
        velocity.component_mut(0).as_mut_slice().fill(0.5);
        let dt = 0.01;
        for _ in 0..80 {
            t.advect(
                AdvectionScheme::SemiLagrangian,
                &velocity,
                dt,
                [[false; 2]; 2],
                None,
            );
        }
        // Moved 0.4 m: its centre of heat is at x = 0.7.
        let (mut heat, mut moment) = (0.0, 0.0);
        for (i, v) in t.field().as_slice().iter().enumerate() {
            let excess = f64::from(*v) - 280.0;
            let x = grid.cell_center([i / 64, i % 64])[0];
            heat += excess;
            moment += excess * x;
        }
        assert!((moment / heat - 0.7).abs() < 0.01, "{}", moment / heat);
        let (low, high) = t
            .field()
            .as_slice()
            .iter()
            .fold((f32::MAX, f32::MIN), |(l, h), v| (l.min(*v), h.max(*v)));
        assert!(low >= 280.0 - 1e-3 && high <= 320.0 + 1e-3, "{low} {high}");
        assert!((t.at(&grid, [0.7, 0.5]) - 320.0).abs() < 5.0);
        assert!((t.at(&grid, [0.2, 0.5]) - 280.0).abs() < 1e-3);
    }
}
