//! The scene description, as written by the Python API.

use serde::{Deserialize, Serialize};

/// A whole scene: the domain, the gas and what is in it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneSpec {
    /// Lower corner of the domain, m.
    pub lower: Vec<f64>,
    /// Upper corner of the domain, m.
    pub upper: Vec<f64>,
    /// Cells along each axis.
    pub resolution: Vec<i64>,
    /// Gravity, m/s^2.
    pub gravity: Vec<f64>,
    /// The sides of the domain, per axis: `[lower, upper]`.
    pub walls: Vec<[WallSpec; 2]>,
    /// The gas.
    pub gas: GasSpec,
    /// CFL number of the time step: how many cells the fastest flow may cross.
    pub cfl: f64,
    /// Longest step allowed, s.
    pub max_time_step: f64,
    /// Most steps one call of [`crate::World::step_toward`] (a frame) may
    /// need before it fails instead of running on.
    #[serde(default = "default_max_steps_per_frame")]
    pub max_steps_per_frame: i64,
    /// Static obstacles.
    #[serde(default)]
    pub obstacles: Vec<ShapeSpec>,
    /// Sources of smoke and heat.
    #[serde(default)]
    pub smoke_sources: Vec<SmokeSourceSpec>,
    /// The liquid's physics and numerics (defaults: water).
    #[serde(default)]
    pub liquid: Option<LiquidSpec>,
    /// Liquid at the start.
    #[serde(default)]
    pub liquids: Vec<ShapeSpec>,
    /// The temperature of each liquid at the start, K, in the order of
    /// `liquids` (`None`: the liquid carries a temperature only if a source
    /// gives one, and is then at the ambient temperature).
    #[serde(default)]
    pub liquid_temperatures: Option<Vec<f64>>,
    /// Regions kept full of liquid moving at a velocity.
    #[serde(default)]
    pub liquid_sources: Vec<LiquidSourceSpec>,
    /// The fire's physics (defaults: Nguyen et al.'s typical flame).
    #[serde(default)]
    pub fire: Option<FireSpec>,
    /// Gaseous fuel at the start.
    #[serde(default)]
    pub fuels: Vec<ShapeSpec>,
    /// Burnt regions inside the fuel at the start: where it is lit.
    #[serde(default)]
    pub ignitions: Vec<ShapeSpec>,
    /// Kinematic objects injecting fuel through their surface.
    #[serde(default)]
    pub fuel_sources: Vec<FuelSourceSpec>,
    /// Elastic volumes.
    #[serde(default)]
    pub deformables: Vec<DeformableSpec>,
    /// Rigid bodies.
    #[serde(default)]
    pub rigids: Vec<RigidSpec>,
    /// Cloth and thin shells.
    #[serde(default)]
    pub shells: Vec<ShellSpec>,
    /// The obstacles as the solids meet them: spheres, boxes and closed meshes
    /// (`obstacles` in the same order, other shapes given as their meshes).
    #[serde(default)]
    pub solid_obstacles: Vec<ShapeSpec>,
    /// Coefficient of friction of the closed walls and the obstacles against
    /// solids (`None`: 0.5).
    #[serde(default)]
    pub wall_friction: Option<f64>,
    /// Whether a two-way solid's velocity in the coupled solve leaves out
    /// what the last coupling forces gave it (Losasso et al. 2006, section
    /// VIII: then a neutrally buoyant body at rest stays at rest). Off only
    /// to see what it corrects.
    #[serde(default = "yes")]
    pub coupling_correction: bool,
    /// Fixed temperatures: regions held at a temperature (a hot plate), which
    /// melting bodies feel; elsewhere the gas's ambient temperature.
    #[serde(default)]
    pub heats: Vec<HeatSpec>,
    /// A fixed temperature field over the grid's cells (a Python function of
    /// position, evaluated on the grid), by the digest of its values: the
    /// values themselves come with `World::set_heat_field`, before the first
    /// step.
    #[serde(default)]
    pub heat_field: Option<String>,
}

/// A region held at a fixed temperature.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeatSpec {
    /// Where.
    pub shape: ShapeSpec,
    /// Its temperature, K.
    pub temperature: f64,
}

/// How a solid melts (Losasso et al. 2006, section V): its material level set
/// moves inward at a constant `rate` (m/s), or at `coefficient (T -
/// melt_temperature)` where the temperature `T` is above `melt_temperature`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeltSpec {
    /// Constant melting speed, m/s.
    #[serde(default)]
    pub rate: Option<f64>,
    /// The temperature above which it melts, K.
    #[serde(default)]
    pub melt_temperature: Option<f64>,
    /// Melting speed per kelvin above `melt_temperature`, m/(s K).
    #[serde(default)]
    pub coefficient: Option<f64>,
}

/// How a shell burns (Losasso et al. 2006, section VII; [`crate::burning`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BurnSpec {
    /// The temperature at which a node ignites, K.
    pub ignition_temperature: f64,
    /// The rate at which a node's temperature relaxes toward the air's, 1/s.
    pub heating: f64,
    /// Seconds from ignition until the material at a node is gone.
    pub burn_time: f64,
    /// Fuel gas made per mass of sheet burnt, in (0, 1].
    pub fuel_yield: f64,
    /// The share of its mass a burnt node keeps as char until it burns
    /// through, in (0, 1] (1: none is lost before).
    #[serde(default = "whole")]
    pub char_fraction: f64,
    /// Only nodes inside this shape can burn (`None`: all of them).
    #[serde(default)]
    pub prescore: Option<ShapeSpec>,
    /// Where and when the sheet is lit, whatever its temperature.
    #[serde(default)]
    pub ignitions: Vec<IgnitionSpec>,
}

/// Lights a burning sheet's vertices inside `shape`, or the one nearest
/// `point`, at `time`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IgnitionSpec {
    /// The region whose vertices it lights.
    #[serde(default)]
    pub shape: Option<ShapeSpec>,
    /// A point: it lights the vertex nearest it, m.
    #[serde(default)]
    pub point: Option<Vec<f64>>,
    /// When, s.
    pub time: f64,
}

fn two_way() -> String {
    "two-way".to_string()
}

fn yes() -> bool {
    true
}

/// An isotropic elastic material with Rayleigh damping.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ElasticSpec {
    /// Young's modulus, Pa.
    pub youngs_modulus: f64,
    /// Poisson's ratio, in (-1, 0.5).
    pub poisson_ratio: f64,
    /// Density, kg/m^3.
    pub density: f64,
    /// Mass-proportional damping, 1/s.
    pub mass_damping: f64,
    /// Stiffness-proportional damping, s.
    pub stiffness_damping: f64,
}

/// An elastic volume, meshed in material space.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeformableSpec {
    /// Its shape at rest.
    pub shape: ShapeSpec,
    /// The material.
    pub material: ElasticSpec,
    /// Side of the material-space lattice's cubes, m.
    pub spacing: f64,
    /// Red refinement levels toward the boundary.
    pub levels: i64,
    /// Initial velocity, m/s.
    pub velocity: Vec<f64>,
    /// Initial angular velocity about its centre, rad/s.
    pub angular_velocity: Vec<f64>,
    /// Longest step of its solver, s.
    pub max_step: f64,
    /// Its name in the output.
    pub name: String,
    /// How it and the fluid act on each other: `"two-way"` (the default),
    /// `"one-way"` (it moves the fluid and feels nothing) or `"none"`.
    #[serde(default = "two_way")]
    pub coupling: String,
    /// The region whose mesh vertices are held where they are.
    #[serde(default)]
    pub pinned_region: Option<ShapeSpec>,
    /// How it melts (`None`: it does not).
    #[serde(default)]
    pub melt: Option<MeltSpec>,
}

/// A rigid body.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigidSpec {
    /// Its closed surface, by index into the meshes passed with the scene.
    pub mesh: i64,
    /// Density, kg/m^3.
    pub density: f64,
    /// Coefficient of restitution, in [0, 1].
    pub restitution: f64,
    /// Coefficient of friction.
    pub friction: f64,
    /// Initial velocity, m/s.
    pub velocity: Vec<f64>,
    /// Initial angular velocity, rad/s.
    pub angular_velocity: Vec<f64>,
    /// Longest step of the rigid-body solver, s.
    pub max_step: f64,
    /// Its name in the output.
    pub name: String,
    /// How it and the fluid act on each other: `"two-way"` (the default),
    /// `"one-way"` (it moves the fluid and feels nothing) or `"none"`.
    #[serde(default = "two_way")]
    pub coupling: String,
    /// How it melts (`None`: it does not). A melting rigid body carries a
    /// material mesh, as an elastic one does, for its surface and its
    /// liquid; its dynamics stay rigid.
    #[serde(default)]
    pub melt: Option<MeltSpec>,
    /// A melting body's material lattice: the side of its cubes, m.
    #[serde(default)]
    pub spacing: Option<f64>,
    /// A melting body's material lattice: red refinement levels toward its
    /// surface.
    #[serde(default)]
    pub levels: Option<i64>,
}

/// A thin sheet's material.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClothSpec {
    /// Young's modulus, Pa.
    pub youngs_modulus: f64,
    /// Poisson's ratio.
    pub poisson_ratio: f64,
    /// Thickness, m.
    pub thickness: f64,
    /// Density, kg/m^3.
    pub density: f64,
    /// Bending stiffness, N m (`None`: that of a plate of this thickness).
    pub bending_stiffness: Option<f64>,
    /// Mass-proportional damping, 1/s.
    pub mass_damping: f64,
    /// Stiffness-proportional damping, s.
    pub stiffness_damping: f64,
    /// The fraction of the membrane's energy of compression kept, in
    /// `[0, 1]` (scenes written before it had the full membrane).
    #[serde(default = "full_membrane")]
    pub compression: f64,
}

fn full_membrane() -> f64 {
    1.0
}

/// Cloth or a thin shell.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShellSpec {
    /// Its triangle mesh at rest, by index into the meshes passed with the scene.
    pub mesh: i64,
    /// The material.
    pub material: ClothSpec,
    /// Vertices held where they are.
    pub pinned: Vec<i64>,
    /// Vertices inside this shape are held too.
    pub pinned_region: Option<ShapeSpec>,
    /// Initial velocity, m/s.
    pub velocity: Vec<f64>,
    /// Whether the sheet collides with itself.
    pub self_collision: bool,
    /// Longest step of its solver, s.
    pub max_step: f64,
    /// Newton iterations a step takes at most (`None`: to convergence).
    /// The Python scene always writes it (`add_shell`'s default is two); a
    /// spec that leaves it out takes converged steps.
    #[serde(default)]
    pub newton_iterations: Option<i64>,
    /// Its name in the output.
    pub name: String,
    /// How it and the fluid act on each other: `"two-way"` (the default),
    /// `"one-way"` (it moves the fluid and feels nothing) or `"none"`.
    #[serde(default = "two_way")]
    pub coupling: String,
    /// How it burns (`None`: it does not).
    #[serde(default)]
    pub burn: Option<BurnSpec>,
    /// Its material space (`None`: the sheet is `mesh`'s triangles, which
    /// never change).
    #[serde(default)]
    pub material_space: Option<SheetSpaceSpec>,
}

/// A flat sheet meshed in material space: the rectangle `[0, w] x [0, d]`
/// of its material plane, placed at rest by `x = origin + u axes[0] + v
/// axes[1]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SheetSpaceSpec {
    /// Where material point (0, 0) rests, m.
    pub origin: Vec<f64>,
    /// The material axes in space, orthonormal.
    pub axes: Vec<Vec<f64>>,
    /// Width and depth, m.
    pub size: Vec<f64>,
    /// The BCS lattice's square, m.
    pub spacing: f64,
    /// Red refinement levels toward the burning front.
    pub levels: i64,
    /// Bent to a cylinder of this radius about an axis along `axes[1]`,
    /// toward `axes[0] x axes[1]`, touching the plane along the sheet's
    /// middle line `u = w / 2` (`None`: flat), m.
    #[serde(default)]
    pub radius: Option<f64>,
}

/// The fire's physics (Nguyen, Fedkiw and Jensen 2002).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FireSpec {
    /// Flame speed, m/s.
    pub flame_speed: f64,
    /// Markstein length, m (0: a flame speed independent of the front's shape).
    pub markstein_length: f64,
    /// Density of the gaseous fuel, kg/m^3.
    pub fuel_density: f64,
    /// Density of the hot products, kg/m^3.
    pub burnt_density: f64,
    /// Temperature of the fuel, K.
    pub fuel_temperature: f64,
    /// Temperature of the products behind the front, K.
    pub max_temperature: f64,
    /// Radiative cooling constant, K/s.
    pub cooling: f64,
    /// Smoke density the products carry.
    pub smoke_yield: f64,
    /// Steps between reinitialisations of the fuel level set.
    pub reinitialize_every: i64,
}

/// An object injecting fuel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FuelSourceSpec {
    /// The object.
    pub shape: ShapeSpec,
    /// Speed of the fuel leaving its surface, m/s.
    pub rate: f64,
    /// The direction the fuel leaves in (a nozzle's); absent: along the
    /// surface's outward normal.
    #[serde(default)]
    pub direction: Option<Vec<f64>>,
}

/// The liquid's physics and numerics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LiquidSpec {
    /// Density, kg/m^3.
    pub density: f64,
    /// `"maccormack"` or `"semi-lagrangian"`, for the velocity.
    pub advection: String,
    /// `"semi-lagrangian"` or `"weno5"`, for the level set.
    pub level_set: String,
    /// Marker particles per band cell (`None`: `4^D`).
    pub particles_per_cell: Option<i64>,
    /// Steps between reinitialisations of the level set.
    pub reinitialize_every: i64,
    /// Seed of the particles' placement.
    pub seed: i64,
    /// Whether the volume's error feeds back into the projection (default
    /// on).
    #[serde(default = "on")]
    pub volume_control: bool,
}

fn on() -> bool {
    true
}

fn whole() -> f64 {
    1.0
}

/// A region kept full of liquid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LiquidSourceSpec {
    /// Where.
    pub shape: ShapeSpec,
    /// Velocity of the liquid, m/s.
    pub velocity: Vec<f64>,
    /// Temperature of the liquid it makes, K (`None`: the ambient one).
    #[serde(default)]
    pub temperature: Option<f64>,
}

/// A side of the domain.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WallSpec {
    /// No flow through it.
    Closed,
    /// Open to the outside at ambient pressure.
    Open,
}

/// The gas's physics and numerics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GasSpec {
    /// Temperature of the surrounding air, K.
    pub ambient_temperature: f64,
    /// Thermal expansion coefficient, 1/K (`None`: ideal gas, `1/ambient`).
    pub thermal_expansion: Option<f64>,
    /// Weight of smoke per unit density (dimensionless).
    pub smoke_weight: f64,
    /// Vorticity confinement strength.
    pub vorticity: f64,
    /// Gas density, kg/m^3.
    pub density: f64,
    /// `"maccormack"` or `"semi-lagrangian"`.
    pub advection: String,
    /// `"pcg"` or `"cholesky"`.
    pub solver: String,
    /// Relative residual at which the pressure solve stops.
    pub tolerance: f64,
    /// Iterations after which the pressure solve fails.
    pub max_iterations: i64,
}

/// A shape, as a tagged tree.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum ShapeSpec {
    /// A ball (disk in 2D).
    Sphere {
        /// Centre, m.
        center: Vec<f64>,
        /// Radius, m.
        radius: f64,
    },
    /// An axis-aligned box (rectangle in 2D).
    Box {
        /// Lower corner, m.
        lower: Vec<f64>,
        /// Upper corner, m.
        upper: Vec<f64>,
    },
    /// A capped cylinder along a coordinate axis (3D).
    Cylinder {
        /// Centre, m.
        center: Vec<f64>,
        /// Radius, m.
        radius: f64,
        /// Total height, m.
        height: f64,
        /// Axis: 0, 1 or 2.
        axis: i64,
    },
    /// A torus whose ring lies in the plane normal to a coordinate axis (3D).
    Torus {
        /// Centre, m.
        center: Vec<f64>,
        /// Ring radius, m.
        major_radius: f64,
        /// Tube radius, m.
        minor_radius: f64,
        /// Axis: 0, 1 or 2.
        axis: i64,
    },
    /// A segment swept by a ball.
    Capsule {
        /// One end, m.
        a: Vec<f64>,
        /// The other end, m.
        b: Vec<f64>,
        /// Radius, m.
        radius: f64,
    },
    /// A simple polygon (2D), its vertices in order.
    Polygon {
        /// Vertices, m.
        vertices: Vec<Vec<f64>>,
    },
    /// A closed triangle mesh (3D), by index into the meshes passed with the scene.
    Mesh {
        /// Which mesh.
        mesh: i64,
        /// Where it came from, for messages.
        #[serde(default)]
        name: Option<String>,
    },
    /// Points in any of the shapes.
    Union {
        /// The parts.
        shapes: Vec<ShapeSpec>,
    },
    /// Points in all of the shapes.
    Intersection {
        /// The parts.
        shapes: Vec<ShapeSpec>,
    },
    /// Points in `shape` but not in `minus`.
    Difference {
        /// What is kept.
        shape: Box<ShapeSpec>,
        /// What is carved away.
        minus: Box<ShapeSpec>,
    },
}

impl ShapeSpec {
    /// The shape's kind, for messages.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Sphere { .. } => "sphere",
            Self::Box { .. } => "box",
            Self::Cylinder { .. } => "cylinder",
            Self::Torus { .. } => "torus",
            Self::Capsule { .. } => "capsule",
            Self::Polygon { .. } => "polygon",
            Self::Mesh { .. } => "mesh",
            Self::Union { .. } => "union",
            Self::Intersection { .. } => "intersection",
            Self::Difference { .. } => "difference",
        }
    }
}

/// A region that emits smoke and heat.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SmokeSourceSpec {
    /// Where.
    pub shape: ShapeSpec,
    /// Smoke density held inside.
    pub density: f64,
    /// Temperature set inside, K.
    pub temperature: f64,
    /// Velocity set inside, m/s.
    #[serde(default)]
    pub velocity: Option<Vec<f64>>,
}

impl SceneSpec {
    /// Whether a solid of the scene melts (its fluid is then a liquid).
    pub fn melts(&self) -> bool {
        self.deformables.iter().any(|d| d.melt.is_some())
            || self.rigids.iter().any(|r| r.melt.is_some())
    }

    /// Parses the JSON form.
    pub fn from_json(text: &str) -> Result<Self, crate::SceneError> {
        serde_json::from_str(text).map_err(|e| crate::SceneError::Format(e.to_string()))
    }

    /// The JSON form.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }
}

fn default_max_steps_per_frame() -> i64 {
    crate::options::MAX_STEPS_PER_FRAME
}
