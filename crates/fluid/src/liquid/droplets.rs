//! Removed particles: droplets that left the liquid, flying ballistically.
//!
//! After Enright, Marschner and Fedkiw (2002), "Animation and rendering of complex
//! water surfaces", section 5: inside marker particles that escape the liquid by
//! more than 1.5 radii leave the particle level set and move under gravity alone,
//! `v += g dt, x += v dt`, until they land in the liquid again, where they rejoin
//! it as marker particles. They collide with obstacles and the domain's walls,
//! losing the velocity component into the surface. Melting will inject droplets
//! the same way, through [`Droplets::inject`].

use meltburn_levelset::barrier::{Barrier, clip};
use meltburn_levelset::sample::{self, Boundary};
use meltburn_levelset::{Array, Grid};
use rayon::prelude::*;

/// Droplets, stored by attribute.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Droplets<const D: usize> {
    /// Positions, m.
    pub position: Vec<[f64; D]>,
    /// Velocities, m/s.
    pub velocity: Vec<[f64; D]>,
    /// Radii, m.
    pub radius: Vec<f32>,
}

impl<const D: usize> Droplets<D> {
    /// How many there are.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Adds droplets.
    pub fn inject(&mut self, positions: &[[f64; D]], velocities: &[[f64; D]], radii: &[f32]) {
        self.position.extend_from_slice(positions);
        self.velocity.extend_from_slice(velocities);
        self.radius.extend_from_slice(radii);
    }

    /// Their total volume, `sum 4/3 pi r^3` (`pi r^2` in 2D), m^3 or m^2.
    pub fn volume(&self) -> f64 {
        self.radius
            .iter()
            .map(|r| super::melt::sphere_volume::<D>(f64::from(*r)))
            .sum()
    }

    /// Moves every droplet by `dt` under `gravity`; droplets inside an obstacle
    /// (`solid_distance < 0`) are put back on its surface and lose their velocity
    /// into it, and likewise at the domain's walls. A droplet whose flight
    /// meets a `barrier` (a sheet) stops short of it and loses its velocity.
    pub fn fly(
        &mut self,
        grid: &Grid<D>,
        gravity: [f64; D],
        dt: f64,
        solid_distance: &Array<f32, D>,
        barrier: Option<&dyn Barrier<D>>,
    ) {
        let (lower, upper) = (grid.lower(), grid.upper());
        let h = 0.5 * grid.dx();
        let distance = |x: [f64; D]| -> f64 {
            f64::from(sample::linear(
                solid_distance,
                grid.index_coordinate(x, [0.5; D]),
                [Boundary::Clamp; D],
            ))
        };
        self.position
            .par_iter_mut()
            .zip(self.velocity.par_iter_mut())
            .for_each(|(x, v)| {
                let start = *x;
                for a in 0..D {
                    v[a] += gravity[a] * dt;
                    x[a] += v[a] * dt;
                }
                if let Some(b) = barrier {
                    let end = clip(b, start, *x, grid.dx());
                    if end != *x {
                        *x = end;
                        *v = [0.0; D];
                    }
                }
                let d = distance(*x);
                if d < 0.0 {
                    let n: [f64; D] = std::array::from_fn(|a| {
                        let (mut hi, mut lo) = (*x, *x);
                        hi[a] += h;
                        lo[a] -= h;
                        distance(hi) - distance(lo)
                    });
                    let length = n.iter().map(|c| c * c).sum::<f64>().sqrt();
                    if length > 0.0 {
                        let n = n.map(|c| c / length);
                        let into: f64 = (0..D).map(|a| v[a] * n[a]).sum();
                        for a in 0..D {
                            x[a] -= d * n[a];
                            if into < 0.0 {
                                v[a] -= into * n[a];
                            }
                        }
                    }
                }
                for a in 0..D {
                    if x[a] < lower[a] {
                        x[a] = lower[a];
                        v[a] = v[a].max(0.0);
                    } else if x[a] > upper[a] {
                        x[a] = upper[a];
                        v[a] = v[a].min(0.0);
                    }
                }
            });
    }

    /// Removes the droplets for which `landed(position, radius)` holds and
    /// returns their positions and radii.
    pub fn take_landed(
        &mut self,
        landed: impl Fn([f64; D], f32) -> bool + Sync,
    ) -> Vec<([f64; D], f32)> {
        let flags: Vec<bool> = self
            .position
            .par_iter()
            .zip(self.radius.par_iter())
            .map(|(x, r)| landed(*x, *r))
            .collect();
        let mut taken = Vec::new();
        let mut keep = flags.iter();
        let mut next = Droplets::default();
        for p in 0..self.len() {
            if *keep.next().unwrap_or(&false) {
                taken.push((self.position[p], self.radius[p]));
            } else {
                next.position.push(self.position[p]);
                next.velocity.push(self.velocity[p]);
                next.radius.push(self.radius[p]);
            }
        }
        *self = next;
        taken
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_droplet_falls_like_a_stone_and_stops_on_the_floor() {
        let grid = Grid::new([0.0; 2], [1.0; 2], [10, 10]).unwrap();
        let far = Array::new(grid.cells(), 10.0f32);
        let mut d = Droplets::default();
        d.inject(&[[0.5, 0.9]], &[[1.0, 0.0]], &[0.01]);
        let (g, dt) = ([0.0, -9.81], 0.001);
        for _ in 0..100 {
            d.fly(&grid, g, dt, &far, None);
        }
        // Symplectic Euler: y = y0 - g dt^2 n (n + 1) / 2.
        let t = 0.1;
        let expected = 0.9 - 9.81 * dt * dt * 100.0 * 101.0 / 2.0;
        assert!((d.position[0][1] - expected).abs() < 1e-9);
        assert!((d.position[0][0] - (0.5 + t)).abs() < 1e-9);
        for _ in 0..1000 {
            d.fly(&grid, g, dt, &far, None);
        }
        assert_eq!(d.position[0][1], 0.0);
        assert_eq!(d.velocity[0][1], 0.0);
    }

    #[test]
    fn droplets_do_not_enter_obstacles() {
        // A floor obstacle below y = 0.3.
        let grid = Grid::new([0.0; 2], [1.0; 2], [20, 20]).unwrap();
        let solid = Array::from_fn_par(grid.cells(), |i| (grid.cell_center(i)[1] - 0.3) as f32);
        let mut d = Droplets::default();
        d.inject(&[[0.5, 0.5]], &[[0.0, -2.0]], &[0.01]);
        for _ in 0..500 {
            d.fly(&grid, [0.0, -9.81], 0.002, &solid, None);
            assert!(d.position[0][1] > 0.3 - 1e-6, "at {}", d.position[0][1]);
        }
    }
}
