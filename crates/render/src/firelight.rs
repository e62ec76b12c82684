//! The fire as a light: what its glow casts on the smoke, the floor and the
//! solids around it.
//!
//! A glowing cell of volume `V` with emission `j` (radiance added per metre
//! along a ray) radiates an intensity `I = j V` into every direction (a
//! blackbody's emission is isotropic). Far from a block of such cells, their
//! sum acts as one point light at their emission's centroid, and the
//! irradiance it gives a surface of normal `n` at distance `r` is
//!
//! ```text
//! E = I max(0, n . l) / r^2,        l the unit direction toward the light,
//! ```
//!
//! (inverse-square law), or `I / r^2` for the fluence of a scattering medium
//! (isotropic phase function). The fire's cells are gathered into blocks of
//! `BLOCK_CELLS` cells along each axis; closer to a light than the spread of
//! its block's emission, `r` is taken as that spread, so the light is as
//! bright inside its block as at its edge, not infinite. The fire's light is
//! not shadowed: a preview's approximation (a renderer that takes the written
//! temperature volume as an emitter does it exactly).

use meltburn_levelset::sample::{self, Boundary};
use meltburn_levelset::{Array, Grid};
use nalgebra::Vector3;
use rayon::prelude::*;

/// Cells along each axis gathered into one point light, at the least.
pub const BLOCK_CELLS: usize = 8;

/// The most point lights a fire is gathered into: blocks grow (doubling)
/// until so few are lit, so that lighting a cell costs a bounded sum.
pub const MAX_LIGHTS: usize = 64;

/// Blocks whose intensity is under this share of the brightest block's are
/// dropped: they light nothing a person would see.
const DIMMEST_SHARE: f64 = 1e-3;

/// One block of the fire as a point light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointLight {
    /// The emission's centroid (weighted by luminance), m.
    pub position: Vector3<f64>,
    /// Radiant intensity, linear RGB per steradian.
    pub intensity: [f64; 3],
    /// The emission's spread about the centroid (root mean square distance,
    /// at least half a cell), m: the least distance the light is seen from.
    pub radius: f64,
}

/// The fire's point lights.
#[derive(Clone, Debug, PartialEq)]
pub struct FireLights {
    lights: Vec<PointLight>,
    /// Cells a side of the blocks the lights were gathered from.
    block: usize,
}

/// The cells of block `block`, `size` cells a side, of a grid of `cells`
/// (the last blocks along an axis cut at the grid's edge).
fn block_cells(
    block: [usize; 3],
    size: usize,
    cells: [usize; 3],
) -> impl Iterator<Item = [usize; 3]> {
    let range = move |a: usize| block[a] * size..((block[a] + 1) * size).min(cells[a]);
    range(2).flat_map(move |k| range(1).flat_map(move |j| range(0).map(move |i| [i, j, k])))
}

/// Whether `test` holds at any of the up to 27 cells of a grid of `cells`
/// around and at `index`.
pub(crate) fn any_neighbour(
    index: [usize; 3],
    cells: [usize; 3],
    test: impl Fn([usize; 3]) -> bool,
) -> bool {
    (0..27).any(|n| {
        let mut at = index;
        for (a, step) in [n % 3, (n / 3) % 3, n / 9].into_iter().enumerate() {
            match (index[a] + step).checked_sub(1) {
                Some(m) if m < cells[a] => at[a] = m,
                _ => return false,
            }
        }
        test(at)
    })
}

/// The luminance weight of linear sRGB (ITU-R BT.709).
fn luminance(c: &[f64; 3]) -> f64 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

impl FireLights {
    /// Gathers the emission of every cell of `grid` (`emission`, radiance per
    /// metre, linear RGB) into one point light per block of cells, the blocks
    /// `BLOCK_CELLS` cells a side or, where more than `MAX_LIGHTS` of those
    /// glow, doubled until at most that many do.
    pub fn gather(grid: &Grid<3>, emission: &Array<[f32; 3], 3>) -> Self {
        let mut size = BLOCK_CELLS;
        loop {
            let lights = Self::gather_blocks(grid, emission, size);
            if lights.lights.len() <= MAX_LIGHTS
                || size >= grid.cells().into_iter().max().unwrap_or(1)
            {
                return lights;
            }
            size *= 2;
        }
    }

    fn gather_blocks(grid: &Grid<3>, emission: &Array<[f32; 3], 3>, size: usize) -> Self {
        let cells = grid.cells();
        let blocks = cells.map(|n| n.div_ceil(size));
        let volume = grid.dx().powi(3);
        let half_cell = 0.5 * grid.dx();
        let all: Vec<PointLight> = (0..blocks.iter().product::<usize>())
            .into_par_iter()
            .filter_map(|b| {
                let block = [
                    b % blocks[0],
                    (b / blocks[0]) % blocks[1],
                    b / (blocks[0] * blocks[1]),
                ];
                let mut intensity = [0.0f64; 3];
                let (mut weight, mut first, mut second) = (0.0, Vector3::zeros(), 0.0);
                for cell in block_cells(block, size, cells) {
                    let e = emission[cell].map(f64::from);
                    let w = luminance(&e);
                    if w <= 0.0 {
                        continue;
                    }
                    let p = Vector3::from(grid.cell_center(cell));
                    for c in 0..3 {
                        intensity[c] += e[c] * volume;
                    }
                    weight += w;
                    first += w * p;
                    second += w * p.norm_squared();
                }
                (weight > 0.0).then(|| {
                    let position = first / weight;
                    let spread = (second / weight - position.norm_squared()).max(0.0).sqrt();
                    PointLight {
                        position,
                        intensity,
                        radius: spread.max(half_cell),
                    }
                })
            })
            .collect();
        let brightest = all
            .iter()
            .map(|l| luminance(&l.intensity))
            .fold(0.0, f64::max);
        Self {
            block: size,
            lights: all
                .into_iter()
                .filter(|l| luminance(&l.intensity) >= DIMMEST_SHARE * brightest)
                .collect(),
        }
    }

    /// The point lights.
    pub fn lights(&self) -> &[PointLight] {
        &self.lights
    }

    /// Irradiance at `p`, linear RGB: on a surface of unit normal `normal`
    /// (Lambert's cosine), or the fluence a scattering medium receives from all
    /// directions when `normal` is `None`.
    pub fn irradiance(&self, p: &Vector3<f64>, normal: Option<&Vector3<f64>>) -> [f64; 3] {
        let mut sum = [0.0; 3];
        for light in &self.lights {
            let to_light = light.position - p;
            let r2 = to_light.norm_squared().max(light.radius * light.radius);
            let cosine = match normal {
                Some(n) => (n.dot(&to_light) / to_light.norm().max(1e-300)).max(0.0),
                None => 1.0,
            };
            if cosine == 0.0 {
                continue;
            }
            for c in 0..3 {
                sum[c] += light.intensity[c] * cosine / r2;
            }
        }
        sum
    }

    /// The fluence at every cell centre of `grid`, one array per colour,
    /// where `wanted` says a cell is needed (elsewhere zero): the lights'
    /// [`Self::irradiance`] with no normal, each attenuated by the smoke
    /// between it and the cell, `exp(-extinction int density ds)`
    /// (Beer-Lambert). The smoke along the way is read at the lights' own
    /// block size (its mean per block), the fluence computed at every other
    /// cell centre and interpolated between them: smoke's light varies
    /// smoothly, and so a fire's light costs a fraction of the march.
    pub fn fluence(
        &self,
        grid: &Grid<3>,
        density: &Array<f32, 3>,
        extinction: f64,
        wanted: impl Fn([usize; 3]) -> bool + Sync,
    ) -> [Array<f32, 3>; 3] {
        let cells = grid.cells();
        let dx = grid.dx();
        if self.lights.is_empty() {
            return std::array::from_fn(|_| Array::new(cells, 0.0));
        }
        let size = self.block;
        let blocks = cells.map(|n| n.div_ceil(size));
        let coarse = Array::from_fn_par(blocks, |b| {
            let (sum, count) = block_cells(b, size, cells).fold((0.0f64, 0usize), |(s, n), c| {
                (s + f64::from(density[c]), n + 1)
            });
            (sum / count.max(1) as f64) as f32
        });
        let lower = grid.lower();
        let block_width = size as f64 * dx;
        let coarse_at = |p: &Vector3<f64>| -> f64 {
            let b: [usize; 3] = std::array::from_fn(|a| {
                (((p[a] - lower[a]) / block_width).floor().max(0.0) as usize).min(blocks[a] - 1)
            });
            f64::from(coarse[b])
        };
        let step = 0.5 * block_width;
        let attenuated = |p: &Vector3<f64>| -> [f64; 3] {
            let mut sum = [0.0; 3];
            for light in &self.lights {
                let to_light = light.position - p;
                let distance = to_light.norm();
                let mut depth = 0.0;
                if distance > 0.0 {
                    let dir = to_light / distance;
                    let mut t = 0.5 * step.min(distance);
                    while t < distance && depth < 30.0 {
                        let h = step.min(distance - t + 0.5 * step);
                        depth += extinction * coarse_at(&(p + t * dir)) * h;
                        t += step;
                    }
                }
                let r2 = (distance * distance).max(light.radius * light.radius);
                let fraction = (-depth).exp() / r2;
                for c in 0..3 {
                    sum[c] += light.intensity[c] * fraction;
                }
            }
            sum
        };
        // Every other cell centre: node n at cell 2 n, so cell c lies at node
        // coordinate c / 2 for multilinear interpolation.
        let nodes = cells.map(|n| n.div_ceil(2));
        let at_nodes = Array::from_fn_par(nodes, |node| {
            let centre = node.map(|n| 2 * n);
            // Only nodes interpolated into a wanted cell are needed.
            if !any_neighbour(centre, cells, &wanted) {
                return [0.0f32; 3];
            }
            attenuated(&Vector3::from(grid.cell_center(centre))).map(|v| v as f32)
        });
        std::array::from_fn(|c| {
            let colour = Array::from_fn_par(nodes, |node| at_nodes[node][c]);
            Array::from_fn_par(cells, |cell| {
                if !wanted(cell) {
                    return 0.0;
                }
                let x = cell.map(|v| v as f64 / 2.0);
                sample::linear(&colour, x, [Boundary::Clamp; 3])
            })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> Grid<3> {
        Grid::new([0.0; 3], [1.6, 1.6, 1.6], [32, 32, 32]).unwrap()
    }

    #[test]
    fn one_glowing_cell_is_a_point_light_of_its_emission_times_its_volume() {
        let grid = grid();
        let mut emission = Array::new(grid.cells(), [0.0f32; 3]);
        emission[[10, 12, 14]] = [3.0, 2.0, 1.0];
        let lights = FireLights::gather(&grid, &emission);
        assert_eq!(lights.lights().len(), 1);
        let light = lights.lights()[0];
        let volume = grid.dx().powi(3);
        for c in 0..3 {
            let expected = f64::from(emission[[10, 12, 14]][c]) * volume;
            assert!((light.intensity[c] - expected).abs() < 1e-12 * expected.max(1.0));
        }
        let centre = Vector3::from(grid.cell_center([10, 12, 14]));
        assert!((light.position - centre).norm() < 1e-12);
        assert!((light.radius - 0.5 * grid.dx()).abs() < 1e-12);
    }

    #[test]
    fn irradiance_falls_with_the_square_of_distance_and_the_cosine() {
        // Inverse-square law and Lambert's cosine law for a point source.
        let grid = grid();
        let mut emission = Array::new(grid.cells(), [0.0f32; 3]);
        emission[[16, 16, 16]] = [1.0; 3];
        let lights = FireLights::gather(&grid, &emission);
        let source = lights.lights()[0].position;
        let up = Vector3::y();
        let e1 = lights.irradiance(&(source - 0.4 * up), Some(&up))[1];
        let e2 = lights.irradiance(&(source - 0.8 * up), Some(&up))[1];
        assert!((e1 / e2 - 4.0).abs() < 1e-9, "{e1} / {e2}");
        // Seen at 60 degrees from the normal: half the irradiance.
        let slanted =
            source - 0.4 * Vector3::new(60f64.to_radians().sin(), 60f64.to_radians().cos(), 0.0);
        let e3 = lights.irradiance(&slanted, Some(&up))[1];
        assert!((e3 / e1 - 0.5).abs() < 1e-9, "{e3} / {e1}");
        // From behind, nothing; a medium there sees it whole.
        assert_eq!(lights.irradiance(&(source + 0.4 * up), Some(&up))[1], 0.0);
        let medium = lights.irradiance(&(source + 0.4 * up), None)[1];
        assert!((medium - e1).abs() < 1e-12);
    }

    #[test]
    fn a_blocks_light_far_away_matches_its_cells_lit_one_by_one() {
        // Far from a block, its point light gives what its cells summed give.
        let grid = grid();
        let mut emission = Array::new(grid.cells(), [0.0f32; 3]);
        for (i, j, k, e) in [(1, 2, 3, 1.0), (5, 6, 2, 2.0), (3, 7, 7, 0.5)] {
            emission[[i, j, k]] = [e; 3];
        }
        let lights = FireLights::gather(&grid, &emission);
        assert_eq!(lights.lights().len(), 1);
        let far = Vector3::new(1.5, 1.5, 1.5);
        let exact: f64 = [(1, 2, 3, 1.0), (5, 6, 2, 2.0), (3, 7, 7, 0.5)]
            .iter()
            .map(|&(i, j, k, e)| {
                let p = Vector3::from(grid.cell_center([i, j, k]));
                e * grid.dx().powi(3) / (far - p).norm_squared()
            })
            .sum();
        let got = lights.irradiance(&far, None)[0];
        assert!((got / exact - 1.0).abs() < 0.05, "{got} vs {exact}");
    }

    #[test]
    fn smoke_between_a_light_and_a_cell_dims_it_by_beer_lambert() {
        // A slab of smoke of optical depth extinction * density * width between
        // the light and the cell: T = exp(-tau) (Beer-Lambert).
        let grid = grid();
        let mut emission = Array::new(grid.cells(), [0.0f32; 3]);
        emission[[3, 3, 3]] = [1.0; 3];
        let lights = FireLights::gather(&grid, &emission);
        let cells = grid.cells();
        // Smoke of density 0.5 in the blocks from x = 0.4 to 0.8 m (cells 8 to 15).
        let density = Array::from_fn_par(
            cells,
            |[i, _, _]| if (8..16).contains(&i) { 0.5 } else { 0.0 },
        );
        let (extinction, everywhere) = (4.0, |_: [usize; 3]| true);
        let clear = lights.fluence(&grid, &Array::new(cells, 0.0), extinction, everywhere);
        let smoky = lights.fluence(&grid, &density, extinction, everywhere);
        // A cell beyond the slab along x, level with the light.
        let cell = [24, 3, 3];
        let ratio = f64::from(smoky[0][cell]) / f64::from(clear[0][cell]);
        let expected = (-extinction * 0.5 * 0.4f64).exp();
        assert!(
            (ratio / expected - 1.0).abs() < 0.05,
            "{ratio} vs {expected}"
        );
        // Before the slab, no smoke lies in between.
        let near = [6, 3, 3];
        assert!((smoky[0][near] / clear[0][near] - 1.0).abs() < 1e-6);
        // Unattenuated, it is the inverse-square law (interpolated between
        // every other cell).
        let p = Vector3::from(grid.cell_center(cell));
        let exact = lights.irradiance(&p, None)[0];
        assert!((f64::from(clear[0][cell]) / exact - 1.0).abs() < 0.02);
    }
}
