//! Preview images of meltburn's volumes.
//!
//! A participating medium (smoke) is ray marched under the emission-absorption
//! model with single scattering of one directional light (Max 1995, "Optical
//! models for direct volume rendering", sections 4-5):
//!
//! ```text
//! L(eye) = sum_k T_k (1 - exp(-sigma_k ds)) S_k + T_end L_background,
//! T_k    = prod_{j<k} exp(-sigma_j ds),       sigma = extinction * density,
//! S_k    = albedo (L_light T_light(x_k) + L_ambient),
//! ```
//!
//! where `T_light` is the transmittance from the sample toward the light, through
//! smoke and obstacles, precomputed per cell ([`shadow`]). Obstacles are opaque
//! surfaces at the half level of their occupancy, shaded with Lambert's law and
//! the same shadows. A fire adds emission, `sum_k T_k E_k ds`, with `E` the
//! glow of a blackbody at the gas's temperature ([`blackbody`]), its colour
//! and its luminance relative to one at the fire's brightest temperature,
//! and a blue glow at the fuel's surface. The fire is a light too
//! ([`firelight`]): its glow, gathered into point lights, adds
//! `albedo E_fire / pi` to the smoke's source (`E_fire` its fluence, dimmed by
//! the smoke between) and `reflectance E_fire / pi` to surfaces. Solids' surfaces are
//! triangle meshes, ray traced exactly ([`Surfaces`]) and shaded the same way,
//! with hard shadows on each other and the floor. These are previews for a person to look at, not a
//! production renderer: a proper render goes through Blender or Houdini with the
//! written volumes.

pub mod blackbody;
mod camera;
pub mod firelight;
mod march;
pub mod shadow;
mod triangles;

pub use camera::Camera;
pub use march::{Flame, Image, Lighting, Volume, render};
pub use triangles::{Hit, Surfaces};

use meltburn_levelset::{Array, Grid};

/// Unites balls with the level set `phi` (negative inside), `phi = min(phi,
/// |x - c| - r)`, each drawn at least `min_radius` wide: droplets made visible
/// at the grid's resolution.
pub fn splat_spheres(
    phi: &mut Array<f32, 3>,
    grid: &Grid<3>,
    centres: &[[f64; 3]],
    radii: &[f32],
    min_radius: f64,
) {
    let shape = phi.shape();
    let dx = grid.dx();
    for (c, r) in centres.iter().zip(radii) {
        let r = f64::from(*r).max(min_radius);
        let reach = r + 2.0 * dx;
        let lo = grid.index_coordinate([c[0] - reach, c[1] - reach, c[2] - reach], [0.5; 3]);
        let hi = grid.index_coordinate([c[0] + reach, c[1] + reach, c[2] + reach], [0.5; 3]);
        let range = |a: usize| {
            let start = lo[a].floor().max(0.0) as usize;
            let end = (hi[a].ceil().max(0.0) as usize).min(shape[a].saturating_sub(1));
            start..=end
        };
        for i in range(0) {
            for j in range(1) {
                for k in range(2) {
                    let p = grid.cell_center([i, j, k]);
                    let d = ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2))
                        .sqrt()
                        - r;
                    let v = &mut phi[[i, j, k]];
                    *v = v.min(d as f32);
                }
            }
        }
    }
}
