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
//! the same shadows. These are previews for a person to look at, not a
//! production renderer: a proper render goes through Blender or Houdini with the
//! written volumes.

mod camera;
mod march;
pub mod shadow;

pub use camera::Camera;
pub use march::{Image, Lighting, Volume, render};
