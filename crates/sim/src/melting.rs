//! Melting (Losasso et al. 2006, sections V and VI): a body's material level
//! set, on its octree in material space, moves inward at the melting speed
//! `f(T)` along its normal (`MaterialBody::erode_at_nodes`); the red-green mesh
//! follows the receding surface, the elastic body follows the mesh
//! (`Deformable::follow_remesh`), a rigid body takes the new embedded surface
//! with its mass, centre of mass and inertia (`RigidWorld::reshape`), and
//! the particles seeded in the material that the surface passes by their
//! radius leave in world space, with the position and velocity of the
//! material around them, as liquid.
//!
//! Volume is accounted for, which the original did not do: every particle
//! seeded in a body carries the same share of its volume, so that what the
//! body releases over a whole melt is its volume; the liquid takes each share
//! exactly (`meltburn_fluid::LiquidSurface::add_melt`).

use crate::spec::{HeatSpec, MeltSpec};
use crate::{SceneError, TriangleMesh, build_shape, options};
use meltburn_levelset::material::{MaterialBody, Seeding};
use meltburn_levelset::sample::{Boundary, linear};
use meltburn_levelset::shapes::SignedDistance;
use meltburn_levelset::{Array, Grid};
use meltburn_mesh::boundary::{extract, material_measure};
use meltburn_mesh::simplex::NONE;
use meltburn_solid::{Deformable, RigidWorld};
use nalgebra::Vector3;

/// How fast a body melts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MeltLaw {
    /// A constant speed, m/s (the paper's Figure 7).
    Rate(f64),
    /// `coefficient * max(0, T - melt_temperature)`, m/s, with `T` the
    /// temperature where the surface is (Figures 8, 10 and 13).
    Temperature {
        /// K.
        melt_temperature: f64,
        /// m/(s K).
        coefficient: f64,
    },
}

impl MeltLaw {
    /// The law `spec` describes (at `at` in the scene, such as
    /// `deformables[0].melt`; empty for the law alone), checked: a rate, or
    /// a melting temperature with a coefficient, each finite and not negative.
    pub fn parse(at: &str, spec: &MeltSpec) -> Result<Self, SceneError> {
        let path = |name: &str| options::path(at, name);
        let check = |name: &str, value: f64, what: &str| {
            if value.is_finite() && value >= 0.0 {
                Ok(value)
            } else {
                Err(SceneError::invalid(
                    path(name),
                    format!("must be {what}, got {value}"),
                ))
            }
        };
        match (spec.rate, spec.melt_temperature, spec.coefficient) {
            (Some(rate), None, None) => Ok(Self::Rate(check(
                "rate",
                rate,
                "a finite speed of at least 0 m/s",
            )?)),
            (None, Some(t), Some(c)) => Ok(Self::Temperature {
                melt_temperature: check("melt_temperature", t, "a finite temperature in K")?,
                coefficient: check("coefficient", c, "a finite speed per kelvin, at least 0")?,
            }),
            _ => Err(SceneError::invalid(
                if at.is_empty() { "melt" } else { at },
                "needs either a rate, or a melt_temperature with a coefficient",
            )),
        }
    }

    /// The fastest it melts anywhere under `felt`, m/s.
    fn fastest(&self, felt: &Felt) -> f64 {
        self.speed(felt.hottest())
    }

    /// The melting speed at temperature `t`, m/s.
    pub fn speed(&self, t: f64) -> f64 {
        match *self {
            Self::Rate(rate) => rate,
            Self::Temperature {
                melt_temperature,
                coefficient,
            } => coefficient * (t - melt_temperature).max(0.0),
        }
    }
}

/// The scene's fixed temperatures: regions held at a temperature, the gas's
/// ambient temperature elsewhere.
#[derive(Debug)]
pub(crate) struct Heat {
    regions: Vec<(Box<dyn SignedDistance<3>>, f64)>,
    /// A temperature per cell of a grid (`Scene.add_heat` with a function),
    /// holding where it is above the ambient temperature.
    field: Option<HeatField>,
    ambient: f64,
}

/// A fixed temperature per cell of a grid, and its highest value.
#[derive(Debug)]
struct HeatField {
    grid: Grid<3>,
    values: Array<f32, 3>,
    hottest: f64,
}

impl Heat {
    /// The heat regions of `heats` around `ambient` (K), in the domain from
    /// `lower` to `upper`: each must reach into it.
    pub(crate) fn new(
        heats: &[HeatSpec],
        meshes: &[TriangleMesh],
        ambient: f64,
        (lower, upper): ([f64; 3], [f64; 3]),
    ) -> Result<Self, SceneError> {
        let mut regions = Vec::with_capacity(heats.len());
        for (i, h) in heats.iter().enumerate() {
            let at = format!("heats[{i}]");
            options::temperature(&format!("{at}.temperature"), h.temperature)?;
            let shape = build_shape::<3>(&h.shape, meshes, &format!("{at}.shape"))?;
            let bounds = shape.bounds();
            if (0..3).any(|a| bounds.min[a] >= upper[a] || bounds.max[a] <= lower[a]) {
                return Err(SceneError::invalid(
                    format!("{at}.shape"),
                    format!(
                        "lies outside the domain {lower:?} to {upper:?}: move the heat region into it"
                    ),
                ));
            }
            regions.push((shape, h.temperature));
        }
        Ok(Self {
            regions,
            field: None,
            ambient,
        })
    }

    /// Holds the cells of `grid` at `values` (K, one per cell, finite and
    /// positive) where they are above the ambient temperature, sampled
    /// multilinearly between cell centres.
    pub(crate) fn set_field(
        &mut self,
        grid: Grid<3>,
        values: Array<f32, 3>,
    ) -> Result<(), SceneError> {
        if values.shape() != grid.cells() {
            return Err(SceneError::invalid(
                "heat_field",
                format!(
                    "has shape {:?}; the grid has {:?} cells: give one temperature per cell",
                    values.shape(),
                    grid.cells()
                ),
            ));
        }
        if let Some(bad) = values
            .as_slice()
            .iter()
            .find(|t| !(t.is_finite() && **t > 0.0))
        {
            return Err(SceneError::invalid(
                "heat_field",
                format!("must hold positive temperatures in K, got {bad}"),
            ));
        }
        let hottest = f64::from(values.as_slice().iter().copied().fold(0.0, f32::max));
        self.field = Some(HeatField {
            grid,
            values,
            hottest,
        });
        Ok(())
    }

    /// The highest temperature anywhere, K.
    fn hottest(&self) -> f64 {
        let field = self.field.as_ref().map_or(0.0, |f| f.hottest);
        self.regions
            .iter()
            .map(|(_, t)| *t)
            .fold(self.ambient.max(field), f64::max)
    }

    /// Whether the scene holds nothing at a temperature.
    pub(crate) fn is_empty(&self) -> bool {
        self.regions.is_empty() && self.field.is_none()
    }

    /// The ambient temperature, K.
    pub(crate) fn ambient(&self) -> f64 {
        self.ambient
    }

    /// The temperature the regions hold `x` at, K: the hottest region
    /// holding it (`None`: none does).
    pub(crate) fn held(&self, x: [f64; 3]) -> Option<f64> {
        let field = self.field.as_ref().and_then(|f| {
            let index = f.grid.index_coordinate(x, [0.5; 3]);
            let t = f64::from(linear(&f.values, index, [Boundary::Clamp; 3]));
            (t > self.ambient).then_some(t)
        });
        self.regions
            .iter()
            .filter(|(shape, _)| shape.contains(x))
            .map(|(_, t)| *t)
            .chain(field)
            .fold(None, |hottest: Option<f64>, t| {
                Some(hottest.map_or(t, |h| h.max(t)))
            })
    }
}

/// The temperature a melting body feels, where each of its nodes is: that
/// of the hottest heat region holding the node (they are held at it); else,
/// in the liquid, the liquid's own (`meltburn_fluid::LiquidTemperature`:
/// under water, the water's); else the ambient temperature of the air.
pub(crate) struct Felt<'a> {
    /// The scene's fixed temperatures.
    pub(crate) heat: &'a Heat,
    /// The liquid's temperature at a point in the liquid (`None`: the point
    /// is not in the liquid, or the liquid carries no temperature).
    pub(crate) liquid: &'a dyn Fn([f64; 3]) -> Option<f64>,
    /// The liquid's highest temperature, K, if it carries one.
    pub(crate) liquid_hottest: Option<f64>,
}

impl Felt<'_> {
    /// The temperature at `x`, K.
    pub(crate) fn temperature(&self, x: [f64; 3]) -> f64 {
        self.heat
            .held(x)
            .or_else(|| (self.liquid)(x))
            .unwrap_or(self.heat.ambient)
    }

    /// The highest temperature anywhere, K.
    fn hottest(&self) -> f64 {
        let held = self.heat.hottest();
        self.liquid_hottest.map_or(held, |t| t.max(held))
    }
}

/// What melting has done, over the whole run so far.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MeltReport {
    /// The melting bodies' volume now, m^3.
    pub solid_volume: f64,
    /// Their volume lost to melting, m^3.
    pub melted: f64,
    /// The volume their released particles carried into the liquid, m^3.
    pub released: f64,
    /// The liquid's volume now less its volume at the start, m^3.
    pub liquid_gained: f64,
}

/// A body removed once it holds less than this share of its first volume.
const GONE: f64 = 1e-3;

/// The surface moves by at least this many of the finest material cells in
/// one erosion: the steps between wait. Reinitialising the material's level
/// set after each far smaller move biases the surface outward (a torus
/// eroded in steps of 0.016 finest cells kept 4% too much volume by the time
/// its tube was 6 cells thin; in steps of 0.16 it stayed within 0.1%:
/// `meltburn-levelset`'s material tests).
const EROSION_STEP: f64 = 0.15;

/// One melting body's law and bookkeeping.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Melting {
    pub(crate) law: MeltLaw,
    /// The volume each particle carries, m^3 (0 until they are seeded).
    pub(crate) particle_volume: f64,
    /// Its volume at the start, m^3.
    pub(crate) initial_volume: f64,
    /// Volume lost so far, m^3.
    pub(crate) melted: f64,
    /// Volume released as liquid so far, m^3.
    pub(crate) released: f64,
    /// Whether it has melted away.
    pub(crate) gone: bool,
    /// The time since it last eroded, s (it erodes once the surface may
    /// have moved [`EROSION_STEP`] cells).
    pub(crate) pending: f64,
}

impl Melting {
    /// A body of `initial_volume` (m^3) that melts by `law`.
    pub(crate) fn new(law: MeltLaw, initial_volume: f64) -> Self {
        Self {
            law,
            particle_volume: 0.0,
            initial_volume,
            melted: 0.0,
            released: 0.0,
            gone: false,
            pending: 0.0,
        }
    }

    /// Seeds the particles that become its liquid, throughout its material,
    /// at `per_cell` particles per cell of a fluid grid of cells `dx`, and
    /// shares its volume among them.
    pub(crate) fn seed(
        &mut self,
        at: &str,
        material: &mut MaterialBody<3>,
        dx: f64,
        per_cell: f64,
        seed: u64,
    ) -> Result<(), SceneError> {
        let bounds = material.mesh().lattice();
        let depth = bounds.spacing() * bounds.cells().iter().map(|&c| c as f64).sum::<f64>();
        material
            .seed_particles(Seeding {
                per_cell,
                fluid_dx: dx,
                depth,
                seed,
            })
            .map_err(|e| SceneError::invalid(format!("{at}.melt"), e.to_string()))?;
        let count = material.particles().len();
        if count == 0 {
            return Err(SceneError::invalid(
                format!("{at}.melt"),
                format!(
                    "the body holds no liquid particle at a fluid cell of {dx} m: it is too small to melt into liquid on this grid"
                ),
            ));
        }
        self.particle_volume = self.initial_volume / count as f64;
        Ok(())
    }
}

/// Liquid released by a body in one step, in world space.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Released {
    pub(crate) positions: Vec<[f64; 3]>,
    pub(crate) velocities: Vec<[f64; 3]>,
    pub(crate) radii: Vec<f64>,
    /// The volume each carries, m^3.
    pub(crate) volume: f64,
}

/// The surface of `material`'s material, in material space: the embedded
/// boundary's vertices and triangles (outward).
pub(crate) fn material_surface(material: &MaterialBody<3>) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let mesh = material.mesh();
    let boundary = extract(mesh);
    let points = boundary
        .vertices
        .iter()
        .map(|v| {
            let (a, b) = (mesh.position(v.ends[0]), mesh.position(v.ends[1]));
            std::array::from_fn(|d| (1.0 - v.t) * a[d] + v.t * b[d])
        })
        .collect();
    (points, boundary.faces)
}

/// What one erosion of a body did, in material space.
struct Eroded {
    remesh: meltburn_mesh::Remesh,
    released: meltburn_levelset::material::MaterialParticles<3>,
}

/// Erodes `material` if it is due ([`EROSION_STEP`]) after `dt` more
/// seconds: each tree node at the speed of the temperature where `world`
/// puts it in the world (`None`: nowhere, it does not melt). A body left with less than
/// [`GONE`] of its volume releases all its particles and is marked gone.
fn erode(
    material: &mut MaterialBody<3>,
    melting: &mut Melting,
    felt: &Felt,
    dt: f64,
    world: &dyn Fn(&MaterialBody<3>, usize) -> Option<[f64; 3]>,
) -> Option<Eroded> {
    melting.pending += dt;
    let reach = melting.law.fastest(felt) * melting.pending;
    if reach < EROSION_STEP * material.tree().finest_spacing() {
        return None;
    }
    let dt = std::mem::take(&mut melting.pending);
    let speeds: Vec<f64> = match melting.law {
        MeltLaw::Rate(rate) => vec![rate; material.tree().node_count()],
        law @ MeltLaw::Temperature { .. } => (0..material.tree().node_count())
            .map(|i| world(material, i).map_or(0.0, |x| law.speed(felt.temperature(x))))
            .collect(),
    };
    // Nowhere on the surface warm enough (a node within a finest cell of
    // it): nothing melts, and the level set is left as it is
    // (reinitialising it would move the surface a little: a ball in cold
    // air whose padding reached into warm water lost 1% of its volume so).
    let near = material.tree().finest_spacing();
    if speeds
        .iter()
        .zip(material.tree_phi())
        .all(|(&v, phi)| v <= 0.0 || phi.abs() > near)
    {
        return None;
    }
    let erosion = material.erode_at_nodes(&speeds, dt);
    let mut released = erosion.released;
    if material_measure(material.mesh()) < GONE * melting.initial_volume.max(0.0) {
        let rest = material.release_all();
        released.positions.extend(rest.positions);
        released.radii.extend(rest.radii);
        released.vertices.extend(rest.vertices);
        released.weights.extend(rest.weights);
        melting.gone = true;
    }
    Some(Eroded {
        remesh: erosion.remesh,
        released,
    })
}

/// The released particles' liquid, from each one's world position and
/// velocity; counted as released.
fn release(
    melting: &mut Melting,
    positions: Vec<[f64; 3]>,
    velocities: Vec<[f64; 3]>,
    radii: Vec<f64>,
) -> Released {
    melting.released += melting.particle_volume * positions.len() as f64;
    Released {
        positions,
        velocities,
        radii,
        volume: melting.particle_volume,
    }
}

/// Melts `body`, meshed by `material`, for `dt` seconds at the temperatures
/// it feels (`felt`): once
/// the surface may have moved [`EROSION_STEP`] of the finest cells since the
/// last erosion, the erosion over that time at each tree node's speed (from
/// the temperature where the node now is, in world space), the body
/// following the new mesh, and the particles the surface passed, leaving
/// with the embedded position and velocity. A body left with less than
/// [`GONE`] of its volume releases all its particles and is gone.
pub(crate) fn melt(
    material: &mut MaterialBody<3>,
    body: &mut Deformable,
    melting: &mut Melting,
    felt: &Felt,
    dt: f64,
) -> Result<Released, SceneError> {
    let world = |material: &MaterialBody<3>, i: usize| {
        let (tree, mesh) = (material.tree(), material.mesh());
        let v = tree.mesh_vertex(i);
        if v != NONE {
            return Some(body.positions[v as usize]);
        }
        mesh.locate(tree.node_position(i)).map(|(e, w)| {
            let s = mesh.elements()[e as usize];
            std::array::from_fn(|a| {
                (0..4)
                    .map(|k| w[k] * body.positions[s[k] as usize][a])
                    .sum()
            })
        })
    };
    let before = body.enclosed_volume();
    let Some(eroded) = erode(material, melting, felt, dt, &world) else {
        return Ok(Released::default());
    };
    body.follow_remesh(material.mesh(), &eroded.remesh)
        .map_err(|e| SceneError::SolidSolver(format!("melting: {e}")))?;
    let after = if melting.gone {
        0.0
    } else {
        body.enclosed_volume()
    };
    melting.melted += before - after;
    let released = eroded.released;
    let interpolate = |field: &[[f64; 3]], k: usize| -> [f64; 3] {
        let (s, w) = (released.vertices[k], released.weights[k]);
        std::array::from_fn(|a| (0..4).map(|j| w[j] * field[s[j] as usize][a]).sum())
    };
    let positions = (0..released.len())
        .map(|k| interpolate(&body.positions, k))
        .collect();
    let velocities = (0..released.len())
        .map(|k| interpolate(&body.velocities, k))
        .collect();
    Ok(release(melting, positions, velocities, released.radii))
}

/// A melting rigid body's material space and bookkeeping.
#[derive(Clone, Debug)]
pub(crate) struct RigidMelting {
    /// Its material: the mesh, level set and particles its surface,
    /// mass and inertia come from.
    pub(crate) material: Box<MaterialBody<3>>,
    pub(crate) melting: Melting,
    /// Its centre of mass in material space, m: a material point `X` is at
    /// `x + R (X - centre)` in the world, for the body's pose `(x, R)`.
    pub(crate) centre: Vector3<f64>,
}

/// Melts rigid body `b` of `rigids`, of density `density` (kg/m^3), for
/// `dt` seconds at the temperatures it feels, as [`melt`] an elastic one: when the erosion
/// is due, the body takes the new embedded surface with its mass, centre
/// and inertia (every remaining point keeping its motion), and the
/// released particles leave at the rigid motion where they are. Once its
/// material is gone the body is taken out of play.
pub(crate) fn melt_rigid(
    rigids: &mut RigidWorld,
    b: usize,
    melting: &mut RigidMelting,
    density: f64,
    felt: &Felt,
    dt: f64,
) -> Result<Released, SceneError> {
    let body = &rigids.bodies()[b];
    let (position, orientation) = (body.position, body.orientation);
    let (velocity, spin) = (body.velocity, body.angular_velocity);
    let before = body.mass() / density;
    let centre = melting.centre;
    let world =
        |x: [f64; 3]| -> Vector3<f64> { position + orientation * (Vector3::from(x) - centre) };
    let Some(eroded) = erode(
        &mut melting.material,
        &mut melting.melting,
        felt,
        dt,
        &|material, i| Some(world(material.tree().node_position(i)).into()),
    ) else {
        return Ok(Released::default());
    };
    let released = eroded.released;
    let positions: Vec<Vector3<f64>> = released.positions.iter().map(|&x| world(x)).collect();
    let velocities = positions
        .iter()
        .map(|p| (velocity + spin.cross(&(p - position))).into())
        .collect();
    let positions = positions.into_iter().map(Into::into).collect();
    let mut after = 0.0;
    if !melting.melting.gone {
        let (points, faces) = material_surface(&melting.material);
        match rigids.reshape(b, &points, &faces, density, centre) {
            Ok(moved) => {
                melting.centre = moved;
                after = rigids.bodies()[b].mass() / density;
            }
            // The material left encloses nothing: it has melted away.
            Err(_) => melting.melting.gone = true,
        }
    }
    if melting.melting.gone {
        rigids.retire(b);
    }
    melting.melting.melted += before - after;
    Ok(release(
        &mut melting.melting,
        positions,
        velocities,
        released.radii,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_temperature_law_melts_above_its_temperature_only() {
        let law = MeltLaw::Temperature {
            melt_temperature: 273.0,
            coefficient: 1e-3,
        };
        assert_eq!(law.speed(263.0), 0.0);
        assert_eq!(law.speed(273.0), 0.0);
        assert!((law.speed(293.0) - 0.02).abs() < 1e-15);
        assert_eq!(MeltLaw::Rate(0.01).speed(0.0), 0.01);
    }

    #[test]
    fn a_law_needs_a_rate_or_a_temperature_and_coefficient() {
        let spec = |rate, melt_temperature, coefficient| MeltSpec {
            rate,
            melt_temperature,
            coefficient,
        };
        assert!(MeltLaw::parse("", &spec(Some(0.1), None, None)).is_ok());
        assert!(MeltLaw::parse("", &spec(None, Some(273.0), Some(1e-3))).is_ok());
        for bad in [
            spec(Some(-0.1), None, None),
            spec(Some(f64::NAN), None, None),
            spec(None, Some(f64::INFINITY), Some(1e-3)),
            spec(None, Some(273.0), None),
            spec(Some(0.1), Some(273.0), Some(1e-3)),
            spec(None, None, None),
        ] {
            let error = MeltLaw::parse("deformables[0].melt", &bad)
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default();
            assert!(error.contains("deformables[0].melt"), "{error}");
        }
    }
}
