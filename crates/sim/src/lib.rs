//! The meltburn world: a scene description turned into solvers, and the time
//! step across them.
//!
//! A scene arrives as a [`SceneSpec`] (the JSON the Python API writes, also
//! stored beside every run as `scene.json`) plus the triangle meshes it refers
//! to. [`World`] validates it, builds the solvers and advances them. Today the
//! world holds a fluid, gas (smoke), fire or liquid, around static obstacles,
//! and [`Solids`]: elastic volumes, cloth and rigid bodies, each step before
//! the fluid; phase change and two-way coupling join the same step
//! (DESIGN.md, "One time step").

mod boundary;
mod build;
mod burning;
mod coupling;
mod error;
mod fluid;
mod melting;
mod options;
mod parameters;
mod record;
mod shapes;
mod sheet_material;
mod solids;
mod spec;
mod world;

pub use burning::{BurnLaw, NodeBurn};
pub use coupling::{Coupling, FluidForces};
pub use error::SceneError;
pub use fluid::{Fluid, FluidState};
pub use melting::{MeltLaw, MeltReport};
pub use parameters::{PARTS, check_parameters};
pub use record::{StateVisitor, VELOCITY_KEYS};
pub use shapes::{TriangleMesh, build_shape};
pub use solids::{
    BurnReport, RigidState, SheetState, Solid, SolidKind, Solids, SolidsState, SolidsStep,
};
pub use spec::{
    BurnSpec, ClothSpec, DeformableSpec, ElasticSpec, FireSpec, FuelSourceSpec, GasSpec, HeatSpec,
    LiquidSourceSpec, LiquidSpec, MeltSpec, RigidSpec, SceneSpec, ShapeSpec, ShellSpec,
    SmokeSourceSpec, WallSpec,
};
pub use world::{World, WorldState, WorldStep};
