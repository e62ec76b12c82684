//! Ray marching of smoke and obstacles.

use crate::blackbody::BlackbodyRamp;
use crate::camera::Camera;
use crate::firelight::{FireLights, any_neighbour};
use crate::shadow::light_transmittance;
use crate::triangles::Surfaces;
use meltburn_levelset::sample::{self, Boundary};
use meltburn_levelset::{Array, Grid};
use nalgebra::Vector3;
use rayon::prelude::*;

/// What is rendered: smoke density per cell and, optionally, the signed distance
/// to the obstacles per cell (negative inside, m).
#[derive(Clone, Copy, Debug)]
pub struct Volume<'a> {
    /// The grid of both arrays.
    pub grid: &'a Grid<3>,
    /// Smoke density.
    pub density: &'a Array<f32, 3>,
    /// Signed distance to the obstacles.
    pub solid: Option<&'a Array<f32, 3>>,
    /// The liquid's level set (negative inside).
    pub liquid: Option<&'a Array<f32, 3>>,
    /// A fire's glow.
    pub flame: Option<Flame<'a>>,
    /// Solids' surfaces, ray traced as triangles (built).
    pub surfaces: Option<&'a Surfaces>,
}

/// What a fire emits: hot gas glowing as a blackbody at its temperature, in
/// its colour and as much less bright than the hottest gas as Planck's law
/// says ([`BlackbodyRamp::glowing`]), and the thin blue core where fuel
/// burns.
#[derive(Clone, Copy, Debug)]
pub struct Flame<'a> {
    /// Temperature per cell, K: the colour and the brightness.
    pub temperature: &'a Array<f32, 3>,
    /// The temperature that glows with [`Lighting::flame_radiance`] (the
    /// fire's hottest, where its products leave the flame front), K.
    pub brightest: f64,
    /// The fuel's level set per cell (negative in fuel), m: the blue core glows
    /// within a cell of its zero.
    pub fuel: Option<&'a Array<f32, 3>>,
}

/// Light and materials.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lighting {
    /// Unit direction toward the (directional) light.
    pub to_light: Vector3<f64>,
    /// Radiance of the light, linear RGB.
    pub light: [f64; 3],
    /// Ambient (sky) radiance, linear RGB.
    pub ambient: [f64; 3],
    /// Extinction per unit smoke density, 1/m.
    pub extinction: f64,
    /// Single-scattering albedo of smoke, linear RGB.
    pub albedo: [f64; 3],
    /// Diffuse reflectance of obstacles, linear RGB.
    pub solid_color: [f64; 3],
    /// Diffuse reflectance of liquid, linear RGB; it also gets a specular
    /// highlight and a Fresnel reflection of the sky.
    pub liquid_color: [f64; 3],
    /// Background at the top and bottom of the image, linear RGB.
    pub background: [[f64; 3]; 2],
    /// Diffuse reflectance of the floor (the domain's bottom face), the two
    /// colours of its checks, linear RGB.
    pub floor: [[f64; 3]; 2],
    /// Radiance a metre of gas at the flame's brightest temperature adds
    /// along a ray, in units of luminance; cooler gas adds as much less as a
    /// blackbody's luminance is, in the blackbody's colour.
    pub flame_radiance: f64,
    /// Radiance a metre of the blue core adds along a ray, linear RGB.
    pub core_radiance: [f64; 3],
    /// How much of the fire's own light ([`FireLights`]) falls on the smoke,
    /// the floor and the solids: 1 as its glow radiates it, 0 for none.
    pub fire_light: f64,
}

impl Default for Lighting {
    fn default() -> Self {
        Self {
            to_light: Vector3::new(-0.5, 1.0, 0.6).normalize(),
            light: [2.6, 2.45, 2.2],
            ambient: [0.22, 0.25, 0.32],
            extinction: 60.0,
            albedo: [0.85, 0.85, 0.85],
            solid_color: [0.55, 0.32, 0.2],
            liquid_color: [0.05, 0.18, 0.35],
            background: [[0.03, 0.035, 0.05], [0.12, 0.12, 0.14]],
            floor: [[0.16, 0.16, 0.17], [0.11, 0.11, 0.12]],
            flame_radiance: 60.0,
            core_radiance: [1.5, 3.0, 12.0],
            fire_light: 1.0,
        }
    }
}

/// A rendered image: linear RGB, rows from the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Pixels across.
    pub width: usize,
    /// Pixels down.
    pub height: usize,
    /// Linear RGB per pixel.
    pub pixels: Vec<[f32; 3]>,
}

impl Image {
    /// 8-bit sRGB, three bytes a pixel, after a Reinhard tone map of the
    /// radiance times `2^exposure` (`exposure` in stops: 1 doubles it).
    pub fn to_srgb8(&self, exposure: f64) -> Vec<u8> {
        let gain = exposure.exp2() as f32;
        let encode = |linear: f32| -> u8 {
            let linear = gain * linear;
            let v = linear / (1.0 + linear);
            let s = if v <= 0.003_130_8 {
                12.92 * v
            } else {
                1.055 * v.powf(1.0 / 2.4) - 0.055
            };
            (s.clamp(0.0, 1.0) * 255.0).round() as u8
        };
        self.pixels.iter().flat_map(|p| p.map(encode)).collect()
    }
}

/// Where the ray `origin + t dir` is inside the box, if anywhere ahead.
fn clip(
    origin: &Vector3<f64>,
    dir: &Vector3<f64>,
    lower: [f64; 3],
    upper: [f64; 3],
) -> Option<(f64, f64)> {
    let (mut near, mut far) = (0.0f64, f64::INFINITY);
    for a in 0..3 {
        if dir[a].abs() < 1e-300 {
            if origin[a] < lower[a] || origin[a] > upper[a] {
                return None;
            }
            continue;
        }
        let t0 = (lower[a] - origin[a]) / dir[a];
        let t1 = (upper[a] - origin[a]) / dir[a];
        near = near.max(t0.min(t1));
        far = far.min(t0.max(t1));
    }
    (near < far).then_some((near, far))
}

/// The flame's colours: from 600 K (which glows 1e-12 as bright as 2000 K)
/// to 4000 K, in 256 steps, widened to take in a fire's brightest
/// temperature (down to half of it, up to it).
const FLAME_RAMP: (f64, f64, usize) = (600.0, 4000.0, 256);

struct Sampler<'a> {
    volume: Volume<'a>,
    shadow: Array<f32, 3>,
    ramp: BlackbodyRamp,
    /// The fire as point lights, and their fluence per cell where there is
    /// smoke (linear RGB, one array a colour), already times `fire_light / pi`.
    fire: Option<(FireLights, [Array<f32, 3>; 3])>,
    fire_scale: f64,
}

impl Sampler<'_> {
    fn at(&self, array: &Array<f32, 3>, p: &Vector3<f64>) -> f64 {
        let x = self.volume.grid.index_coordinate((*p).into(), [0.5; 3]);
        f64::from(sample::linear(array, x, [Boundary::Clamp; 3]))
    }

    /// Radiance per metre the fire emits at `p`, linear RGB.
    fn glow(&self, p: &Vector3<f64>, lighting: &Lighting) -> [f64; 3] {
        let Some(flame) = self.volume.flame else {
            return [0.0; 3];
        };
        let mut glow = [0.0; 3];
        // Below the ramp the gas is too cool to glow at all (600 K glows
        // 1e-12 as bright as 2000 K).
        let temperature = self.at(flame.temperature, p);
        if temperature >= self.ramp.lowest() {
            let color = self.ramp.at(temperature);
            for c in 0..3 {
                glow[c] += lighting.flame_radiance * color[c];
            }
        }
        if let Some(fuel) = flame.fuel {
            let dx = self.volume.grid.dx();
            let near = 1.0 - self.at(fuel, p).abs() / dx;
            if near > 0.0 {
                for c in 0..3 {
                    glow[c] += lighting.core_radiance[c] * near;
                }
            }
        }
        glow
    }

    /// The fire's light scattered by smoke at `p`, as radiance before the
    /// albedo (irradiance over pi, as the key light's `light` is), linear RGB.
    fn fire_in_medium(&self, p: &Vector3<f64>) -> [f64; 3] {
        self.fire.as_ref().map_or([0.0; 3], |(_, fluence)| {
            std::array::from_fn(|c| self.at(&fluence[c], p))
        })
    }

    /// The fire's light on a surface at `p` of unit normal `n`, over pi (what
    /// a Lambertian surface of reflectance 1 sends back), linear RGB.
    fn fire_on_surface(&self, p: &Vector3<f64>, n: &Vector3<f64>) -> [f64; 3] {
        self.fire.as_ref().map_or([0.0; 3], |(lights, _)| {
            lights.irradiance(p, Some(n)).map(|e| self.fire_scale * e)
        })
    }

    /// 0 where a surface lies between `p` and the light, else 1.
    fn unblocked(&self, p: &Vector3<f64>, to_light: &Vector3<f64>) -> f64 {
        match self.volume.surfaces {
            Some(s) => {
                let from = p + 1e-3 * self.volume.grid.dx() * to_light;
                if s.hit(&from, to_light, f64::INFINITY).is_some() {
                    0.0
                } else {
                    1.0
                }
            }
            None => 1.0,
        }
    }

    fn solid_distance(&self, p: &Vector3<f64>) -> f64 {
        self.volume.solid.map_or(f64::INFINITY, |s| self.at(s, p))
    }

    fn liquid_distance(&self, p: &Vector3<f64>) -> f64 {
        self.volume.liquid.map_or(f64::INFINITY, |s| self.at(s, p))
    }

    /// The surface nearest along the ray at `p`: obstacle or liquid, with its
    /// distance (the smaller of the two signed distances).
    fn surface(&self, p: &Vector3<f64>) -> (f64, bool) {
        let (s, l) = (self.solid_distance(p), self.liquid_distance(p));
        if l < s { (l, true) } else { (s, false) }
    }

    /// The unit gradient of the surface's distance at `p`, by central
    /// differences half a cell wide (zero where the distance is flat).
    fn normal(&self, p: &Vector3<f64>, liquid: bool) -> Vector3<f64> {
        let h = 0.5 * self.volume.grid.dx();
        let f = |q: Vector3<f64>| {
            if liquid {
                self.liquid_distance(&q)
            } else {
                self.solid_distance(&q)
            }
        };
        let g = Vector3::from_fn(|a, _| {
            let step = h * Vector3::ith(a, 1.0);
            f(p + step) - f(p - step)
        });
        g.try_normalize(0.0).unwrap_or(g)
    }
}

/// The radiance of the floor where the ray meets the domain's bottom face, if it
/// does: checks a tenth of the domain's width across, lit through the shadows.
fn floor(
    sampler: &Sampler<'_>,
    eye: &Vector3<f64>,
    dir: &Vector3<f64>,
    lighting: &Lighting,
    to_light: &Vector3<f64>,
) -> Option<[f64; 3]> {
    let grid = sampler.volume.grid;
    let (lower, upper) = (grid.lower(), grid.upper());
    if dir[1] >= 0.0 {
        return None;
    }
    let t = (lower[1] - eye[1]) / dir[1];
    let hit = Vector3::new(eye.x + t * dir.x, lower[1], eye.z + t * dir.z);
    if t <= 0.0 || hit[0] < lower[0] || hit[0] > upper[0] || hit[2] < lower[2] || hit[2] > upper[2]
    {
        return None;
    }
    let size = 0.1 * (upper[0] - lower[0]).max(upper[2] - lower[2]);
    let check = ((((hit[0] - lower[0]) / size).floor() + ((hit[2] - lower[2]) / size).floor())
        as i64)
        .rem_euclid(2);
    let albedo = lighting.floor[check as usize];
    let lit = to_light.y.max(0.0)
        * sampler.at(
            &sampler.shadow,
            &Vector3::new(hit.x, lower[1] + 0.5 * grid.dx(), hit.z),
        )
        * sampler.unblocked(&hit, to_light);
    let fire = sampler.fire_on_surface(&hit, &Vector3::y());
    Some(std::array::from_fn(|c| {
        albedo[c] * (lighting.ambient[c] + lighting.light[c] * lit + fire[c])
    }))
}

/// Renders `volume` seen through `camera` under `lighting`.
pub fn render(volume: Volume<'_>, camera: &Camera, lighting: &Lighting) -> Image {
    let grid = volume.grid;
    let to_light = lighting
        .to_light
        .try_normalize(0.0)
        .unwrap_or(lighting.to_light);
    let fire_scale = lighting.fire_light / std::f64::consts::PI;
    let mut sampler = Sampler {
        volume,
        fire: None,
        fire_scale,
        shadow: light_transmittance(
            grid,
            volume.density,
            volume.solid,
            lighting.extinction,
            to_light,
        ),
        ramp: volume.flame.map_or_else(BlackbodyRamp::default, |f| {
            let (lowest, highest, entries) = FLAME_RAMP;
            BlackbodyRamp::glowing(
                lowest.min(0.5 * f.brightest),
                highest.max(f.brightest),
                entries,
                f.brightest,
            )
        }),
    };
    if volume.flame.is_some() && fire_scale > 0.0 {
        let emission = Array::from_fn_par(grid.cells(), |index| {
            let p = Vector3::from(grid.cell_center(index));
            sampler.glow(&p, lighting).map(|e| e as f32)
        });
        let lights = FireLights::gather(grid, &emission);
        // Only cells beside smoke are ever sampled for the smoke's light.
        let density = volume.density;
        let cells = grid.cells();
        let near_smoke = Array::from_fn_par(cells, |index| {
            any_neighbour(index, cells, |at| density[at] > 0.0)
        });
        let smoky = |index: [usize; 3]| near_smoke[index];
        let mut fluence = lights.fluence(grid, density, lighting.extinction, smoky);
        for array in &mut fluence {
            array.par_update(|_, v| *v *= fire_scale as f32);
        }
        sampler.fire = Some((lights, fluence));
    }
    let sampler = sampler; // read-only from here, shared by the pixels' threads
    let lower = grid.lower();
    let upper = grid.upper();
    let ds = 0.5 * grid.dx();
    let pixels = (0..camera.width * camera.height)
        .into_par_iter()
        .map(|p| {
            let (x, y) = (p % camera.width, p / camera.width);
            let dir = camera.ray(x, y);
            let mut color = [0.0f64; 3];
            let mut transmittance = 1.0f64;
            let surface = volume
                .surfaces
                .and_then(|s| s.hit(&camera.eye, &dir, f64::INFINITY));
            if let Some((near, far)) = clip(&camera.eye, &dir, lower, upper) {
                let far = surface.map_or(far, |h| far.min(h.t));
                let mut t = near + 0.5 * ds;
                let mut previous = f64::INFINITY;
                while t < far && transmittance > 1e-3 {
                    let at = |t: f64| camera.eye + t * dir;
                    let point = at(t);
                    let (distance, is_liquid) = sampler.surface(&point);
                    if distance <= 0.0 {
                        // Linear estimate of where the distance crossed zero.
                        let back = if previous.is_finite() {
                            distance / (distance - previous)
                        } else {
                            0.0
                        };
                        let hit = at(t - back.clamp(0.0, 1.0) * ds);
                        let n = sampler.normal(&hit, is_liquid);
                        // Shadow bias: read the light one cell off the surface.
                        let outside = hit + grid.dx() * n;
                        let lit = n.dot(&to_light).max(0.0) * sampler.at(&sampler.shadow, &outside);
                        let material = if is_liquid {
                            lighting.liquid_color
                        } else {
                            lighting.solid_color
                        };
                        // Water: a Blinn-Phong highlight and a Schlick-Fresnel share of the sky.
                        let (specular, fresnel) = if is_liquid {
                            let view = -dir;
                            let half = (view + to_light).try_normalize(0.0).unwrap_or(view);
                            let cosine = n.dot(&view).clamp(0.0, 1.0);
                            (
                                n.dot(&half).max(0.0).powi(60) * lit,
                                0.02 + 0.98 * (1.0 - cosine).powi(5),
                            )
                        } else {
                            (0.0, 0.0)
                        };
                        let fire = sampler.fire_on_surface(&hit, &n);
                        for c in 0..3 {
                            let diffuse = material[c]
                                * (lighting.ambient[c] + lighting.light[c] * lit + fire[c]);
                            let sky = lighting.background[0][c] + 0.6 * lighting.ambient[c];
                            let radiance = (1.0 - fresnel) * diffuse
                                + fresnel * sky
                                + specular * lighting.light[c];
                            color[c] += transmittance * radiance;
                        }
                        transmittance = 0.0;
                        break;
                    }
                    previous = distance;
                    if volume.flame.is_some() {
                        let glow = sampler.glow(&point, lighting);
                        for c in 0..3 {
                            color[c] += transmittance * glow[c] * ds;
                        }
                    }
                    let density = sampler.at(volume.density, &point);
                    if density > 0.0 {
                        let alpha = 1.0 - (-lighting.extinction * density * ds).exp();
                        let lit = sampler.at(&sampler.shadow, &point);
                        let fire = sampler.fire_in_medium(&point);
                        for c in 0..3 {
                            let source = lighting.albedo[c]
                                * (lighting.light[c] * lit + lighting.ambient[c] + fire[c]);
                            color[c] += transmittance * alpha * source;
                        }
                        transmittance *= 1.0 - alpha;
                    }
                    t += ds;
                }
            }
            if let Some(hit) = surface
                && transmittance > 0.0
            {
                let p = camera.eye + hit.t * dir;
                let n = hit.normal;
                let lit = n.dot(&to_light).max(0.0)
                    * sampler.at(&sampler.shadow, &(p + grid.dx() * n))
                    * sampler.unblocked(&p, &to_light);
                let fire = sampler.fire_on_surface(&p, &n);
                for c in 0..3 {
                    color[c] += transmittance
                        * hit.color[c]
                        * (lighting.ambient[c] + lighting.light[c] * lit + fire[c]);
                }
                transmittance = 0.0;
            }
            let behind =
                floor(&sampler, &camera.eye, &dir, lighting, &to_light).unwrap_or_else(|| {
                    let h = y as f64 / (camera.height.max(2) - 1) as f64;
                    std::array::from_fn(|c| {
                        (1.0 - h) * lighting.background[0][c] + h * lighting.background[1][c]
                    })
                });
            for c in 0..3 {
                color[c] += transmittance * behind[c];
            }
            color.map(|v| v as f32)
        })
        .collect();
    Image {
        width: camera.width,
        height: camera.height,
        pixels,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera(width: usize, height: usize) -> Camera {
        Camera {
            eye: Vector3::new(0.5, 0.5, 3.0),
            target: Vector3::new(0.5, 0.5, 0.5),
            up: Vector3::y(),
            vertical_fov: 30.0,
            width,
            height,
        }
    }

    #[test]
    fn empty_volume_shows_the_background_and_thick_smoke_hides_it() {
        let grid = Grid::new([0.0; 3], [1.0; 3], [16; 3]).unwrap();
        let mut lighting = Lighting {
            ambient: [0.0; 3],
            ..Lighting::default()
        };
        let empty = Array::new(grid.cells(), 0.0f32);
        let image = render(
            Volume {
                grid: &grid,
                density: &empty,
                solid: None,
                liquid: None,
                flame: None,
                surfaces: None,
            },
            &camera(8, 8),
            &lighting,
        );
        let centre = image.pixels[4 * 8 + 4];
        let h = 4.0 / 7.0;
        let expected = (1.0 - h) * lighting.background[0][0] + h * lighting.background[1][0];
        assert!((f64::from(centre[0]) - expected).abs() < 1e-6);
        // A slab of known optical depth: the background shows through by exp(-tau).
        let thick = Array::new(grid.cells(), 1.0f32);
        lighting.albedo = [0.0; 3];
        lighting.extinction = 2.0;
        let image = render(
            Volume {
                grid: &grid,
                density: &thick,
                solid: None,
                liquid: None,
                flame: None,
                surfaces: None,
            },
            &camera(8, 8),
            &lighting,
        );
        let attenuated = f64::from(image.pixels[4 * 8 + 4][0]);
        // The central ray crosses the unit cube almost straight: tau ~ 2.
        let ratio = attenuated / expected;
        assert!((ratio - (-2.0f64).exp()).abs() < 0.03, "ratio {ratio}");
    }

    #[test]
    fn a_lit_obstacle_is_brighter_facing_the_light() {
        let grid = Grid::new([0.0; 3], [1.0; 3], [24; 3]).unwrap();
        let g = grid.clone();
        let solid = Array::from_fn_par(grid.cells(), move |i| {
            let p = g.cell_center(i);
            let r2 = (p[0] - 0.5).powi(2) + (p[1] - 0.5).powi(2) + (p[2] - 0.5).powi(2);
            (r2.sqrt() - 0.3) as f32
        });
        let density = Array::new(grid.cells(), 0.0f32);
        let lighting = Lighting {
            to_light: Vector3::y(),
            ..Lighting::default()
        };
        let image = render(
            Volume {
                grid: &grid,
                density: &density,
                solid: Some(&solid),
                liquid: None,
                flame: None,
                surfaces: None,
            },
            &camera(40, 40),
            &lighting,
        );
        let top = image.pixels[14 * 40 + 20][0];
        let bottom = image.pixels[26 * 40 + 20][0];
        assert!(top > 2.0 * bottom, "top {top}, bottom {bottom}");
    }

    #[test]
    fn a_flame_adds_its_blackbody_glow_along_the_ray() {
        // Emission without absorption: the radiance added is the integral of the
        // glow along the ray, here gas at the brightest temperature over the
        // cube's 1 m; gas at 1200 K adds 3e-4 of that.
        let grid = Grid::new([0.0; 3], [1.0; 3], [16; 3]).unwrap();
        let lighting = Lighting {
            ambient: [0.0; 3],
            background: [[0.0; 3]; 2],
            floor: [[0.0; 3]; 2],
            flame_radiance: 2.0,
            ..Lighting::default()
        };
        let density = Array::new(grid.cells(), 0.0f32);
        let glow = |kelvin: f32| {
            let temperature = Array::new(grid.cells(), kelvin);
            let image = render(
                Volume {
                    grid: &grid,
                    density: &density,
                    solid: None,
                    liquid: None,
                    flame: Some(Flame {
                        temperature: &temperature,
                        brightest: 1500.0,
                        fuel: None,
                    }),
                    surfaces: None,
                },
                &camera(8, 8),
                &lighting,
            );
            image.pixels[4 * 8 + 4].map(f64::from)
        };
        let centre = glow(1500.0);
        let expected = crate::blackbody::chromaticity(1500.0).map(|c| 2.0 * c);
        for c in 0..3 {
            assert!(
                (centre[c] - expected[c]).abs() < 0.03 * expected[0],
                "{centre:?} against {expected:?}"
            );
        }
        assert!(centre[0] > centre[1] && centre[1] > centre[2]);
        let cool = glow(900.0);
        let planck = crate::blackbody::xyz(900.0)[1] / crate::blackbody::xyz(1500.0)[1];
        assert!(planck < 1e-3);
        let luminance = |c: [f64; 3]| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
        assert!((luminance(cool) / luminance(centre) / planck - 1.0).abs() < 0.05);
    }
}
