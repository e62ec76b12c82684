//! The solids of a scene: elastic volumes meshed in material space, cloth and
//! shells, and rigid bodies, among the domain's closed walls and the static
//! obstacles (DESIGN.md, "One time step", step 1).
//!
//! Rigid bodies advance first, in steps of at most their `max_step`, with
//! contact among themselves, the walls and the obstacles. Elastic volumes and
//! sheets then advance, each in steps of at most its own `max_step`, meeting
//! the walls, the obstacles and the rigid bodies where those now are, moving
//! at their velocities. What their contacts gave each rigid body (pressure
//! and friction, over all their steps) then goes back to it as an impulse,
//! Newton's third law, and its next step carries the change: a staggered
//! coupling, one step behind, like the fluid's forces on the solids.

use crate::boundary::{Coverage, RigidCoupling, SheetInertia};
use crate::burning::{BurnLaw, SheetBurning};
use crate::coupling::{self, Coupling, FluidForces};
use crate::melting::{self, Heat, MeltLaw, MeltReport, Melting, Released, RigidMelting};
use crate::options;
use crate::sheet_material::SheetMaterial;
use crate::spec::{
    ClothSpec, DeformableSpec, ElasticSpec, IgnitionSpec, RigidSpec, SheetSpaceSpec, ShellSpec,
};
use crate::{SceneError, SceneSpec, ShapeSpec, TriangleMesh, build_shape};
use meltburn_fluid::MovingSolids;
use meltburn_levelset::Grid;
use meltburn_levelset::material::MaterialBody;
use meltburn_levelset::shapes::{SignedDistance, TriangleMeshShape};
use meltburn_solid::{
    Cloth, Collider, Deformable, Elastic, RigidBody, RigidMaterial, RigidWorld, SheetChart,
    SolidError,
};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::borrow::Cow;
use std::time::Instant;

/// What kind of solid a [`Solid`] is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolidKind {
    /// An elastic volume of tetrahedra.
    Deformable,
    /// A rigid body.
    Rigid,
    /// Cloth or a thin shell of triangles.
    Shell,
}

impl SolidKind {
    /// The kind's name, as the Python API spells it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Deformable => "deformable",
            Self::Rigid => "rigid",
            Self::Shell => "shell",
        }
    }
}

/// One solid as the output sees it.
#[derive(Clone, Debug, PartialEq)]
pub struct Solid {
    /// Its kind.
    pub kind: SolidKind,
    /// Its name.
    pub name: String,
    /// The simulation mesh's vertex positions (a rigid body's surface
    /// vertices), m.
    pub vertices: Vec<[f64; 3]>,
    /// Their velocities, m/s.
    pub velocities: Vec<[f64; 3]>,
    /// Tetrahedra over `vertices` (empty for shells and rigid bodies).
    pub elements: Vec<[u32; 4]>,
    /// The surface: its vertices, m (stable ids while the topology stays).
    pub surface_vertices: Vec<[f64; 3]>,
    /// The surface's triangles, outward for closed solids.
    pub surface_triangles: Vec<[u32; 3]>,
    /// Its mass, kg.
    pub mass: f64,
    /// Its linear momentum, kg m/s.
    pub momentum: [f64; 3],
    /// Its kinetic energy, J: `sum m_i |v_i|^2 / 2` over the lumped masses
    /// of a mesh, `M |v|^2 / 2 + omega . I omega / 2` for a rigid body.
    pub kinetic_energy: f64,
    /// A burning sheet's nodes, one per vertex: temperature (K), reaction
    /// coordinate (s) and ignition time (s; -1 before it ignites). Empty for
    /// a solid that does not burn.
    pub burning: Vec<[f64; 3]>,
    /// A burning sheet's burn time, s: where a node's reaction coordinate
    /// is above it, the material is gone.
    pub burn_time: Option<f64>,
}

impl Solid {
    /// The volume enclosed by the surface, m^3 (zero for a sheet).
    pub fn volume(&self) -> f64 {
        if self.kind == SolidKind::Shell {
            return 0.0;
        }
        let p = |v: u32| Vector3::from(self.surface_vertices[v as usize]);
        self.surface_triangles
            .iter()
            .map(|t| p(t[0]).dot(&p(t[1]).cross(&p(t[2]))) / 6.0)
            .sum()
    }
}

/// A deformable body's or sheet's state.
#[derive(Clone, Debug, PartialEq)]
pub struct SheetState {
    /// Vertex positions, m.
    pub positions: Vec<[f64; 3]>,
    /// Vertex velocities, m/s.
    pub velocities: Vec<[f64; 3]>,
}

/// A rigid body's state.
#[derive(Clone, Debug, PartialEq)]
pub struct RigidState {
    /// Centre of mass, m.
    pub position: [f64; 3],
    /// Orientation as a unit quaternion `[w, x, y, z]`.
    pub orientation: [f64; 4],
    /// Velocity, m/s.
    pub velocity: [f64; 3],
    /// Angular velocity, rad/s.
    pub angular_velocity: [f64; 3],
}

/// A melting body's material and what it has melted.
#[derive(Clone, Debug, PartialEq)]
pub struct MeltingState {
    /// Its material space (mesh, level sets, particles), as bytes.
    pub material: Vec<u8>,
    /// Volume melted and volume released as liquid so far, m^3; 1 once it
    /// has melted away (else 0); the time since it last eroded, s.
    pub volumes: [f64; 4],
}

/// Everything about the solids that evolves.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct SolidsState {
    /// The melting elastic volumes' material, in scene order, then the
    /// melting rigid bodies' (taken first: an elastic volume's vertices are
    /// its material mesh's, a rigid body's surface is its material's).
    pub melting: Vec<MeltingState>,
    /// The elastic volumes, then the sheets, in scene order.
    pub bodies: Vec<SheetState>,
    /// The rigid bodies, in scene order.
    pub rigids: Vec<RigidState>,
    /// The fluid's forces on them, for their next step.
    pub forces: FluidForces,
    /// The burning sheets' nodes, in scene order: per vertex its
    /// temperature (K), reaction coordinate (s) and ignition time (s; -1
    /// before it ignites).
    pub burning: Vec<Vec<[f64; 3]>>,
    /// The sheets meshed in material space, in scene order.
    pub sheet_spaces: Vec<SheetSpaceState>,
}

/// A sheet's material space as it has burnt.
#[derive(Clone, Debug, PartialEq)]
pub struct SheetSpaceState {
    /// Its mesh with the level set, as bytes.
    pub mesh: Vec<u8>,
    /// The fuel gas it has made so far, kg.
    pub fuel_made: [f64; 1],
    /// Per vertex id, its material's areal density relative to unburnt
    /// (empty: all unburnt).
    pub density: Vec<f64>,
}

/// What the burning sheets have burnt, over the whole run so far.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BurnReport {
    /// The burning sheets' mass at the start, kg.
    pub mass: f64,
    /// Their mass burnt, kg.
    pub burnt_mass: f64,
    /// The area it covered, m^2 (the mass burnt over the mass per area).
    pub burnt_area: f64,
    /// The fuel gas made from it, kg: the mass burnt times each sheet's yield.
    pub fuel_made: f64,
}

/// What one step of the solids did.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct SolidsStep {
    /// Newton iterations of the elastic volumes and sheets, in all.
    pub iterations: usize,
    /// Steps the solids' solvers took, in all.
    pub substeps: usize,
    /// Self-collisions of sheets found and resolved.
    pub self_collisions: usize,
    /// Wall-clock seconds.
    pub seconds: f64,
}

/// A body with an implicit solver, and the longest step it takes.
#[derive(Debug)]
struct Elastic3 {
    name: String,
    body: Deformable,
    max_step: f64,
    /// The material-space body an elastic volume is meshed from (melting
    /// erodes it; the deformable follows its mesh).
    material: Option<Box<MaterialBody<3>>>,
    /// How it and the fluid act on each other.
    coupling: Coupling,
    /// Its density in the coupled solve: kg/m^3 for a volume, mass per
    /// area (kg/m^2) for a sheet.
    density: f64,
    /// How it melts, and what it has melted (`None`: it does not melt).
    melting: Option<Melting>,
    /// How a sheet burns, and each node's burning (`None`: it does not burn).
    burning: Option<SheetBurning>,
    /// A sheet's material space, which burning erodes (`None`: its
    /// triangles never change).
    sheet: Option<Box<SheetMaterial>>,
}

impl Elastic3 {
    /// Whether it has melted away: it no longer moves or meets anything.
    fn is_gone(&self) -> bool {
        self.melting.as_ref().is_some_and(|m| m.gone)
    }
}

/// Where the solids that move the fluid are at the start of a step: each
/// rigid body's pose and each elastic volume's vertices.
pub(crate) struct Placement {
    rigid: Vec<Isometry3<f64>>,
    volumes: Vec<Vec<[f64; 3]>>,
    sheets: Vec<Vec<[f64; 3]>>,
}

/// The solids of a scene.
#[derive(Debug)]
pub struct Solids {
    volumes: Vec<Elastic3>,
    sheets: Vec<Elastic3>,
    rigid: RigidWorld,
    rigid_names: Vec<String>,
    rigid_step: f64,
    statics: Vec<Collider>,
    gravity: [f64; 3],
    /// How each rigid body and the fluid act on each other.
    rigid_coupling: Vec<Coupling>,
    /// Each rigid body's density, kg/m^3.
    rigid_density: Vec<f64>,
    /// Each rigid body's material space and melting, if it melts.
    rigid_melting: Vec<Option<RigidMelting>>,
    /// The fluid's forces from the last coupled solve, for the next step.
    forces: FluidForces,
    /// Whether a two-way solid's velocity in the coupled solve leaves out
    /// what the last coupling forces gave it.
    coupling_correction: bool,
    /// The fixed temperatures melting bodies feel.
    heat: Heat,
}

fn vector3(at: &str, v: &[f64]) -> Result<[f64; 3], SceneError> {
    let out: [f64; 3] = v
        .try_into()
        .map_err(|_| SceneError::invalid(at, format!("needs 3 components, got {}", v.len())))?;
    if out.iter().any(|c| !c.is_finite()) {
        return Err(SceneError::invalid(
            at,
            format!("must be finite, got {out:?}"),
        ));
    }
    Ok(out)
}

fn solid_error(at: &str, error: SolidError) -> SceneError {
    SceneError::invalid(at, error.to_string())
}

fn mesh_at<'a>(
    at: &str,
    index: i64,
    meshes: &'a [TriangleMesh],
) -> Result<&'a TriangleMesh, SceneError> {
    usize::try_from(index)
        .ok()
        .and_then(|i| meshes.get(i))
        .ok_or_else(|| {
            SceneError::invalid(
                at,
                format!(
                    "refers to mesh {index}, but {} meshes were given",
                    meshes.len()
                ),
            )
        })
}

fn triangles_u32(at: &str, mesh: &TriangleMesh) -> Result<Vec<[u32; 3]>, SceneError> {
    mesh.triangles
        .iter()
        .map(|t| {
            let ok = t.iter().all(|&v| v < mesh.vertices.len());
            ok.then(|| t.map(|v| v as u32)).ok_or_else(|| {
                SceneError::invalid(
                    at,
                    format!(
                        "a triangle refers to vertex {}, but the mesh has {} vertices",
                        t.iter().max().copied().unwrap_or(0),
                        mesh.vertices.len()
                    ),
                )
            })
        })
        .collect()
}

/// A rigid body's material as its description gives it.
pub(crate) fn rigid_material(r: &RigidSpec) -> RigidMaterial {
    RigidMaterial {
        density: r.density,
        restitution: r.restitution,
        friction: r.friction,
    }
}

/// An elastic material as its description gives it (not yet checked).
pub(crate) fn elastic_material(m: &ElasticSpec) -> Elastic {
    Elastic {
        youngs_modulus: m.youngs_modulus,
        poisson_ratio: m.poisson_ratio,
        density: m.density,
        mass_damping: m.mass_damping,
        stiffness_damping: m.stiffness_damping,
    }
}

/// A sheet's material as its description gives it (not yet checked).
pub(crate) fn cloth_material(m: &ClothSpec) -> Cloth {
    Cloth {
        youngs_modulus: m.youngs_modulus,
        poisson_ratio: m.poisson_ratio,
        thickness: m.thickness,
        density: m.density,
        bending_stiffness: m.bending_stiffness,
        mass_damping: m.mass_damping,
        stiffness_damping: m.stiffness_damping,
        compression: m.compression,
    }
}

fn elastic(at: &str, m: &ElasticSpec) -> Result<Elastic, SceneError> {
    let material = elastic_material(m);
    material
        .validate()
        .map_err(|e| solid_error(&format!("{at}.material"), e))?;
    Ok(material)
}

fn cloth(at: &str, m: &ClothSpec) -> Result<Cloth, SceneError> {
    let material = cloth_material(m);
    material
        .validate()
        .map_err(|e| solid_error(&format!("{at}.material"), e))?;
    Ok(material)
}

/// The closed walls of the box `[lower, upper]` as half-spaces.
fn walls(spec: &SceneSpec, friction: f64) -> Result<Vec<Collider>, SceneError> {
    let mut out = Vec::new();
    for (axis, sides) in spec.walls.iter().enumerate().take(3) {
        for (side, wall) in sides.iter().enumerate() {
            if *wall != crate::WallSpec::Closed {
                continue;
            }
            let mut normal = [0.0; 3];
            let (sign, at) = if side == 0 {
                (1.0, spec.lower[axis])
            } else {
                (-1.0, spec.upper[axis])
            };
            normal[axis] = sign;
            let plane = Collider::plane(normal, sign * at)
                .and_then(|c| c.with_friction(friction))
                .map_err(|e| solid_error("walls", e))?;
            out.push(plane);
        }
    }
    Ok(out)
}

/// An obstacle as a collider.
fn obstacle(
    at: &str,
    shape: &ShapeSpec,
    meshes: &[TriangleMesh],
    friction: f64,
) -> Result<Collider, SceneError> {
    let collider = match shape {
        ShapeSpec::Sphere { center, radius } => {
            Collider::ball(vector3(&format!("{at}.center"), center)?, *radius)
        }
        ShapeSpec::Box { lower, upper } => {
            let (lower, upper) = (
                vector3(&format!("{at}.lower"), lower)?,
                vector3(&format!("{at}.upper"), upper)?,
            );
            Collider::cuboid(
                std::array::from_fn(|a| 0.5 * (lower[a] + upper[a])),
                std::array::from_fn(|a| 0.5 * (upper[a] - lower[a])),
            )
        }
        ShapeSpec::Mesh { mesh, .. } => {
            let m = mesh_at(at, *mesh, meshes)?;
            Collider::mesh(
                &m.vertices,
                &triangles_u32(at, m)?,
                nalgebra::Isometry3::identity(),
            )
        }
        other => {
            return Err(SceneError::invalid(
                at,
                format!(
                    "solids meet spheres, boxes and meshes; give the {} as its mesh",
                    other.kind()
                ),
            ));
        }
    };
    collider
        .and_then(|c| c.with_friction(friction))
        .map_err(|e| solid_error(at, e))
}

impl Solids {
    /// The solids of `spec`, with `meshes` the triangle meshes it refers to
    /// and `gravity` in m/s^2. `None` when the scene has none.
    pub fn new(
        spec: &SceneSpec,
        meshes: &[TriangleMesh],
        gravity: [f64; 3],
    ) -> Result<Option<Self>, SceneError> {
        if spec.deformables.is_empty() && spec.rigids.is_empty() && spec.shells.is_empty() {
            return Ok(None);
        }
        let friction = options::wall_friction(spec.wall_friction)?;
        let mut statics = walls(spec, friction)?;
        for (i, shape) in spec.solid_obstacles.iter().enumerate() {
            statics.push(obstacle(
                &format!("solid_obstacles[{i}]"),
                shape,
                meshes,
                friction,
            )?);
        }
        let mut solids = Self {
            volumes: Vec::new(),
            sheets: Vec::new(),
            rigid: RigidWorld::new(None),
            rigid_names: Vec::new(),
            rigid_step: f64::INFINITY,
            statics,
            gravity,
            rigid_coupling: Vec::new(),
            rigid_density: Vec::new(),
            rigid_melting: Vec::new(),
            forces: FluidForces::default(),
            coupling_correction: spec.coupling_correction,
            heat: Heat::new(
                &spec.heats,
                meshes,
                spec.gas.ambient_temperature,
                (
                    vector3("lower", &spec.lower)?,
                    vector3("upper", &spec.upper)?,
                ),
            )?,
        };
        solids.rigid.colliders = solids.statics.clone();
        for (i, d) in spec.deformables.iter().enumerate() {
            let at = format!("deformables[{i}]");
            solids.volumes.push(deformable(&at, d, spec, meshes)?);
        }
        for (i, r) in spec.rigids.iter().enumerate() {
            let at = format!("rigids[{i}]");
            let (body, melting) = rigid(&at, r, spec, meshes)?;
            solids.rigid_melting.push(melting);
            solids.rigid_step = solids.rigid_step.min(options::max_step(&at, r.max_step)?);
            solids.rigid.add(body);
            solids.rigid_names.push(r.name.clone());
            solids
                .rigid_coupling
                .push(Coupling::parse(&at, &r.coupling)?);
            solids.rigid_density.push(r.density);
        }
        for (i, s) in spec.shells.iter().enumerate() {
            let at = format!("shells[{i}]");
            solids
                .sheets
                .push(shell(&at, s, meshes, spec.gas.ambient_temperature)?);
        }
        solids.forces = solids.no_forces();
        solids.check_apart()?;
        Ok(Some(solids))
    }

    /// Refuses rigid bodies that start inside one another or inside an
    /// elastic volume or sheet: a vertex of one deeper than a hair inside
    /// another's surface. Contact would throw them apart in the first step,
    /// and a fluid coupled to them would be given two velocities in one place.
    fn check_apart(&self) -> Result<(), SceneError> {
        const HAIR: f64 = 1e-6;
        let names = |b: usize| format!("rigid body {:?}", self.rigid_names[b]);
        let mut others: Vec<(String, Vec<[f64; 3]>)> = self
            .volumes
            .iter()
            .chain(&self.sheets)
            .map(|v| (format!("solid {:?}", v.name), v.body.surface().0))
            .collect();
        for (b, body) in self.rigid.bodies().iter().enumerate() {
            others.push((
                names(b),
                body.world_points().into_iter().map(Into::into).collect(),
            ));
        }
        let rigid_start = others.len() - self.rigid.bodies().len();
        for b in 0..self.rigid.bodies().len() {
            let Some(collider) = self.rigid.collider(b) else {
                continue;
            };
            let (lower, upper) = collider.bounds();
            for (k, (name, points)) in others.iter().enumerate() {
                if k == rigid_start + b {
                    continue;
                }
                let inside = points.iter().find(|p| {
                    (0..3).all(|a| p[a] > lower[a] && p[a] < upper[a])
                        && collider.signed_distance(&Vector3::from(**p)).0 < -HAIR
                });
                if let Some(p) = inside {
                    return Err(SceneError::invalid(
                        names(b),
                        format!(
                            "overlaps {name} at the start (a point of it at {p:.3?} is inside): move them apart"
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Advances every solid by `dt`, s. Where rigid bodies and deformable
    /// ones are both present they advance in common steps, none longer than
    /// any solid's `max_step`: each then sees the other where it is, and the
    /// reactions, one step behind, stay small against the inertia they
    /// change. Otherwise each solid keeps its own steps.
    pub fn step(&mut self, dt: f64) -> Result<SolidsStep, SceneError> {
        self.substeps_allowed(dt)?;
        let started = Instant::now();
        let mut report = SolidsStep::default();
        let deformables = self.volumes.iter().chain(&self.sheets);
        let shortest = deformables
            .map(|b| b.max_step)
            .fold(f64::INFINITY, f64::min);
        let n = if self.rigid.bodies().is_empty() || shortest.is_infinite() {
            1
        } else {
            substeps(dt, shortest.min(self.rigid_step))
        };
        for _ in 0..n {
            self.advance(dt / n as f64, &mut report)?;
        }
        report.seconds = started.elapsed().as_secs_f64();
        Ok(report)
    }

    /// Refuses a step `dt` that some solid would cover in more than
    /// [`MAX_SUBSTEPS`] substeps of its `max_step`, naming the solid.
    fn substeps_allowed(&self, dt: f64) -> Result<(), SceneError> {
        let rigid = (!self.rigid.bodies().is_empty())
            .then(|| ("the rigid bodies'".to_string(), self.rigid_step));
        let bodies = self
            .volumes
            .iter()
            .chain(&self.sheets)
            .map(|b| (format!("solid {:?}'s", b.name), b.max_step));
        for (name, max_step) in rigid.into_iter().chain(bodies) {
            let n = dt / max_step;
            if n > MAX_SUBSTEPS as f64 {
                return Err(SceneError::SolidSolver(format!(
                    "a step of {dt} s takes {n:.3e} substeps of {name} max_step = \
                     {max_step} s, more than {MAX_SUBSTEPS}: take shorter steps (max_time_step) \
                     or raise max_step"
                )));
            }
        }
        Ok(())
    }

    /// One step of `dt`: the rigid bodies, then the deformable ones against
    /// them, then the reactions back on the rigid bodies.
    fn advance(&mut self, dt: f64, report: &mut SolidsStep) -> Result<(), SceneError> {
        if !self.rigid.bodies().is_empty() {
            let n = substeps(dt, self.rigid_step);
            let g = Vector3::from(self.gravity);
            for _ in 0..n {
                let h = dt / n as f64;
                for (b, f) in self.forces.rigid.iter().enumerate() {
                    if self.rigid.is_retired(b) {
                        continue;
                    }
                    let body = &mut self.rigid.bodies_mut()[b];
                    let (force, torque) = (
                        Vector3::new(f[0], f[1], f[2]),
                        Vector3::new(f[3], f[4], f[5]),
                    );
                    body.apply_impulse(force * h, torque * h);
                }
                self.rigid.step(h, g);
            }
            report.substeps += n;
            if let Some(b) = self
                .rigid
                .bodies()
                .iter()
                .position(|b| !(b.position.iter().all(|c| c.is_finite())))
            {
                return Err(SceneError::SolidSolver(format!(
                    "rigid body {:?} left the finite numbers: lower its max_step",
                    self.rigid_names[b]
                )));
            }
        }
        let mut colliders = self.statics.clone();
        // The rigid body behind each collider, if any.
        let mut owners: Vec<Option<usize>> = vec![None; colliders.len()];
        for b in 0..self.rigid.bodies().len() {
            if let Some(c) = self.rigid.collider(b) {
                colliders.push(c);
                owners.push(Some(b));
            }
        }
        // Each volume's squeeze, unless its surface changed since.
        for (volume, squeeze) in self.volumes.iter_mut().zip(&self.forces.squeeze) {
            let faces = volume.body.surface_face_count();
            let squeeze = if squeeze.len() == faces && !volume.is_gone() {
                squeeze.clone()
            } else {
                Vec::new()
            };
            volume
                .body
                .set_surface_pressure(squeeze)
                .map_err(|e| SceneError::SolidSolver(format!("solid {:?}: {e}", volume.name)))?;
        }
        for (body, forces) in self
            .volumes
            .iter_mut()
            .chain(self.sheets.iter_mut())
            .zip(&self.forces.bodies)
        {
            if body.is_gone() {
                continue;
            }
            body.body.set_colliders(colliders.clone());
            let n = substeps(dt, body.max_step);
            for _ in 0..n {
                push(&mut body.body, forces, dt / n as f64);
                let solve = body
                    .body
                    .step(dt / n as f64, self.gravity)
                    .map_err(|e| SceneError::SolidSolver(format!("solid {:?}: {e}", body.name)))?;
                report.iterations += solve.iterations;
                report.self_collisions += solve.self_collisions;
            }
            report.substeps += n;
            for (owner, reaction) in owners.iter().zip(body.body.reactions()) {
                if let Some(b) = *owner {
                    let rigid = &mut self.rigid.bodies_mut()[b];
                    let moment = reaction.moment_about(&rigid.position);
                    rigid.apply_impulse(reaction.impulse, moment);
                }
            }
        }
        Ok(())
    }

    /// Whether any sheet burns.
    pub(crate) fn any_burning(&self) -> bool {
        self.sheets.iter().any(|s| s.burning.is_some())
    }

    /// Burns every burning sheet over `dt` from time `t` (`crate::burning`):
    /// each node in air at the temperature of the hottest heat region
    /// holding it, else the fluid's there (`air`, `None` where it carries
    /// none), else the ambient temperature.
    ///
    /// A sheet in material space then erodes where its nodes have burnt
    /// through, and remeshes toward its front (`crate::sheet_material`); its
    /// fluid forces are sized to the new vertices (the coupled solve later
    /// in the step gives them all afresh).
    pub(crate) fn burn(
        &mut self,
        t: f64,
        dt: f64,
        air: &dyn Fn([f64; 3]) -> Option<f64>,
    ) -> Result<(), SceneError> {
        let heat = &self.heat;
        let forces = self.forces.bodies.iter_mut().skip(self.volumes.len());
        for (sheet, forces) in self.sheets.iter_mut().zip(forces) {
            let Some(burning) = &mut sheet.burning else {
                continue;
            };
            let positions = &sheet.body.positions;
            burning.advance(t, dt, |i| {
                let x = positions[i];
                heat.held(x).or_else(|| air(x)).unwrap_or(heat.ambient())
            });
            if let Some(material) = &mut sheet.sheet {
                material
                    .erode(&mut sheet.body, burning, t + dt, dt)
                    .map_err(|e| match e {
                        SceneError::SolidSolver(m) => {
                            SceneError::SolidSolver(format!("solid {:?}: {m}", sheet.name))
                        }
                        other => other,
                    })?;
                forces.resize(sheet.body.positions.len(), [0.0; 3]);
            }
        }
        Ok(())
    }

    /// The fuel the burning sheets make over the next `dt` seconds
    /// (Losasso et al. 2006, section VII) on `grid`, as a band and a rate per
    /// cell in the cells' flat order (`None`: nothing burns now): each
    /// alight vertex's mass burnt over the step
    /// ([`SheetBurning::burning_over`]) times its sheet's yield, as gas of
    /// `fuel_density`, spread over the cells within `width` of it with
    /// weights `width - distance`; the band is negative within `depth` of an
    /// alight vertex (the cells that become fuel). The gas made is the
    /// yield of the mass burnt: exactly, on a sheet meshed on its own
    /// vertices; on a sheet in material space, whose erosion takes the mass
    /// on a mesh refined as the front moves, each step's gas is scaled (at
    /// most [`MAX_FUEL_CATCH_UP`] times) to make up what the steps before
    /// made too much or too little of, so the gas made so far is the yield
    /// of the mass taken to within one step's foretelling.
    pub(crate) fn fuel_band(
        &mut self,
        grid: &Grid<3>,
        dt: f64,
        fuel_density: f64,
        width: f64,
        depth: f64,
    ) -> Option<(Vec<f32>, Vec<f32>)> {
        let cells = grid.cells();
        let count = grid.cell_count();
        let dx = grid.dx();
        let volume = dx * dx * dx;
        let mut distance = vec![f64::INFINITY; count];
        let mut rate = vec![0.0f64; count];
        let mut any = false;
        let reach = width.max(depth);
        let lower = grid.lower();
        for sheet in &mut self.sheets {
            let Some(burning) = &sheet.burning else {
                continue;
            };
            let burnt = match &mut sheet.sheet {
                Some(material) => {
                    let mut burnt = material.burning_over(burning, sheet.density, dt);
                    // What the erosion took from the mechanics so far is not
                    // quite what the steps before foretold (the front moved
                    // on a refined mesh): this step's gas makes up the
                    // difference, so that the gas made stays the yield of
                    // the mass burnt to within one step's foretelling.
                    let fuel_yield = burning.law.fuel_yield;
                    let owed =
                        material.mass_taken(sheet.body.masses()) - material.fuel_made / fuel_yield;
                    let foretold: f64 = burnt.iter().sum();
                    if foretold > 0.0 {
                        let scale = ((foretold + owed) / foretold).clamp(0.0, MAX_FUEL_CATCH_UP);
                        burnt.iter_mut().for_each(|mass| *mass *= scale);
                    }
                    material.fuel_made += fuel_yield * burnt.iter().sum::<f64>();
                    burnt
                }
                None => burning.burning_over(sheet.body.masses(), dt),
            };
            for (x, &mass) in sheet.body.positions.iter().zip(&burnt) {
                if mass <= 0.0 {
                    continue;
                }
                any = true;
                let range: [(usize, usize); 3] = std::array::from_fn(|a| {
                    let from = ((x[a] - reach - lower[a]) / dx - 0.5).floor().max(0.0) as usize;
                    let to = (((x[a] + reach - lower[a]) / dx - 0.5).ceil().max(0.0) as usize)
                        .min(cells[a] - 1);
                    (from, to)
                });
                let mut near: Vec<(usize, f64)> = Vec::new();
                for i in range[0].0..=range[0].1 {
                    for j in range[1].0..=range[1].1 {
                        for k in range[2].0..=range[2].1 {
                            let c = grid.cell_center([i, j, k]);
                            let d = ((c[0] - x[0]).powi(2)
                                + (c[1] - x[1]).powi(2)
                                + (c[2] - x[2]).powi(2))
                            .sqrt();
                            let flat = (i * cells[1] + j) * cells[2] + k;
                            distance[flat] = distance[flat].min(d);
                            if d < width {
                                near.push((flat, width - d));
                            }
                        }
                    }
                }
                let total: f64 = near.iter().map(|(_, w)| w).sum();
                if total > 0.0 {
                    let gas = burning.law.fuel_yield * mass / fuel_density / dt;
                    for (flat, w) in near {
                        rate[flat] += gas * w / total / volume;
                    }
                }
            }
        }
        // Cells beyond every alight vertex's reach lie as far as the domain
        // is wide: outside the band, leaving the fuel's level set there as
        // it is.
        let far = (0..3)
            .map(|a| (grid.upper()[a] - lower[a]).powi(2))
            .sum::<f64>()
            .sqrt();
        any.then(|| {
            (
                distance
                    .iter()
                    .map(|d| (d.min(far) - depth) as f32)
                    .collect(),
                rate.iter().map(|&r| r as f32).collect(),
            )
        })
    }

    /// What the burning sheets have burnt so far (`None`: none burns).
    pub fn burn_report(&self) -> Option<BurnReport> {
        self.any_burning().then(|| {
            let mut report = BurnReport::default();
            for s in &self.sheets {
                match (&s.burning, &s.sheet) {
                    (Some(_), Some(material)) => {
                        // What the erosion took from the sheet's mechanics.
                        report.mass += material.initial[0];
                        report.burnt_mass += material.mass_taken(s.body.masses());
                        report.burnt_area += material.initial[1] - material.area();
                        report.fuel_made += material.fuel_made;
                    }
                    (Some(b), None) => {
                        let burnt = b.burnt_mass(s.body.masses());
                        report.mass += s.body.masses().iter().sum::<f64>();
                        report.burnt_mass += burnt;
                        report.burnt_area += burnt / s.density;
                        report.fuel_made += burnt * b.law.fuel_yield;
                    }
                    (None, _) => {}
                }
            }
            report
        })
    }

    /// Whether any solid melts.
    pub(crate) fn any_melting(&self) -> bool {
        self.volumes.iter().any(|v| v.melting.is_some())
            || self.rigid_melting.iter().any(Option::is_some)
    }

    /// Seeds every melting body with the particles that become its liquid,
    /// at `per_cell` particles per cell of the fluid's grid of cell `dx`.
    pub(crate) fn seed_melt(&mut self, dx: f64, per_cell: f64) -> Result<(), SceneError> {
        for (i, v) in self.volumes.iter_mut().enumerate() {
            if let (Some(melting), Some(material)) = (&mut v.melting, &mut v.material) {
                let at = format!("deformables[{i}]");
                melting.seed(&at, material, dx, per_cell, 0x6d65_6c74 + i as u64)?;
            }
        }
        for (i, m) in self.rigid_melting.iter_mut().enumerate() {
            if let Some(m) = m {
                let at = format!("rigids[{i}]");
                let seed = 0x7269_6769 + i as u64;
                m.melting.seed(&at, &mut m.material, dx, per_cell, seed)?;
            }
        }
        Ok(())
    }

    /// Melts every melting body for `dt` seconds (`crate::melting`), and
    /// returns the liquid each released. `liquid` is the liquid's
    /// temperature at a point in it (`None` elsewhere, or if it carries
    /// none), `liquid_hottest` its highest.
    pub(crate) fn melt(
        &mut self,
        dt: f64,
        liquid: &dyn Fn([f64; 3]) -> Option<f64>,
        liquid_hottest: Option<f64>,
    ) -> Result<Vec<Released>, SceneError> {
        let felt = melting::Felt {
            heat: &self.heat,
            liquid,
            liquid_hottest,
        };
        let mut out = Vec::new();
        for (v, forces) in self.volumes.iter_mut().zip(&mut self.forces.bodies) {
            let (Some(melting), Some(material)) = (&mut v.melting, &mut v.material) else {
                continue;
            };
            if melting.gone {
                continue;
            }
            let released =
                melting::melt(material, &mut v.body, melting, &felt, dt).map_err(|e| match e {
                    SceneError::SolidSolver(m) => {
                        SceneError::SolidSolver(format!("solid {:?}: {m}", v.name))
                    }
                    other => other,
                })?;
            // The fluid's forces for the next step, on the new vertices too
            // (none on those just made; the next coupled solve gives them).
            forces.resize(v.body.positions.len(), [0.0; 3]);
            out.push(released);
        }
        for (b, m) in self.rigid_melting.iter_mut().enumerate() {
            let Some(m) = m.as_mut().filter(|m| !m.melting.gone) else {
                continue;
            };
            let density = self.rigid_density[b];
            out.push(melting::melt_rigid(
                &mut self.rigid,
                b,
                m,
                density,
                &felt,
                dt,
            )?);
        }
        Ok(out)
    }

    /// The scene's fixed temperatures.
    pub(crate) fn heat(&self) -> &Heat {
        &self.heat
    }

    /// Holds the cells of `grid` at `values` (K) where they are above the
    /// ambient temperature (`Scene.add_heat` with a function).
    pub(crate) fn set_heat_field(
        &mut self,
        grid: Grid<3>,
        values: meltburn_levelset::Array<f32, 3>,
    ) -> Result<(), SceneError> {
        self.heat.set_field(grid, values)
    }

    /// What melting has done so far (`None`: nothing melts).
    pub fn melt_report(&self) -> Option<MeltReport> {
        let mut report: Option<MeltReport> = None;
        for v in &self.volumes {
            if let Some(m) = &v.melting {
                let r = report.get_or_insert_with(MeltReport::default);
                if !m.gone {
                    r.solid_volume += v.body.enclosed_volume();
                }
                r.melted += m.melted;
                r.released += m.released;
            }
        }
        for (b, m) in self.rigid_melting.iter().enumerate() {
            if let Some(m) = m {
                let r = report.get_or_insert_with(MeltReport::default);
                if !m.melting.gone {
                    r.solid_volume += self.rigid.bodies()[b].mass() / self.rigid_density[b];
                }
                r.melted += m.melting.melted;
                r.released += m.melting.released;
            }
        }
        report
    }

    /// Where the solids that move the fluid are at the start of a step.
    pub(crate) fn placement(&self) -> Placement {
        Placement {
            rigid: self
                .rigid
                .bodies()
                .iter()
                .map(|b| Isometry3::from_parts(Translation3::from(b.position), b.orientation))
                .collect(),
            volumes: self
                .volumes
                .iter()
                .map(|v| v.body.positions.clone())
                .collect(),
            sheets: self
                .sheets
                .iter()
                .map(|v| v.body.positions.clone())
                .collect(),
        }
    }

    /// The solids as the moving boundary of a fluid on `grid` over the step
    /// `dt` they have just taken from `start` (`crate::boundary`): the
    /// rigid bodies and the elastic volumes that move the fluid; `None` if
    /// they cover no cell. `kick` is added to the velocity of the two-way
    /// solids in the coupled solve (gravity's `g dt` where they have not
    /// stepped yet, [`Solids::at_start`]).
    pub(crate) fn moving_boundary<const D: usize>(
        &self,
        start: &Placement,
        grid: &Grid<D>,
        dt: f64,
        kick: [f64; 3],
        fluid_density: f64,
    ) -> Option<MovingSolids<D>> {
        let kick = Vector3::from(kick);
        let lower: [f64; 3] = grid.lower().as_slice().try_into().ok()?;
        let upper: [f64; 3] = grid.upper().as_slice().try_into().ok()?;
        let cells: [usize; 3] = grid.cells().as_slice().try_into().ok()?;
        let grid3 = Grid::new(lower, upper, cells).ok()?;
        let mut coverage = Coverage::new(&grid3);
        for (b, body) in self.rigid.bodies().iter().enumerate() {
            let coupling = self.rigid_coupling[b];
            if !coupling.moves_fluid() {
                continue;
            }
            let Some(collider) = self.rigid.collider(b) else {
                continue;
            };
            let now = Isometry3::from_parts(Translation3::from(body.position), body.orientation);
            let coupled = coupling.feels_fluid().then(|| {
                // Its velocity now, less what the last forces gave it over the step.
                let f = if self.coupling_correction {
                    self.forces.rigid[b]
                } else {
                    [0.0; 6]
                };
                let inverse_inertia = body.inverse_inertia_world(&body.orientation);
                RigidCoupling {
                    density: self.rigid_density[b],
                    linear: body.velocity - Vector3::new(f[0], f[1], f[2]) * (dt / body.mass())
                        + kick,
                    angular: body.angular_velocity
                        - inverse_inertia * Vector3::new(f[3], f[4], f[5]) * dt,
                    centre: body.position,
                }
            });
            coverage.add_rigid(
                collider.bounds(),
                |p| collider.signed_distance(p).0,
                &start.rigid[b],
                &now,
                dt,
                coupled,
            );
        }
        for ((volume, before), forces) in self
            .volumes
            .iter()
            .zip(&start.volumes)
            .zip(&self.forces.bodies)
        {
            if !volume.coupling.moves_fluid() || volume.is_gone() {
                continue;
            }
            let motion: Vec<[f64; 3]> = before
                .iter()
                .zip(&volume.body.positions)
                .map(|(b, a)| std::array::from_fn(|k| (a[k] - b[k]) / dt))
                .collect();
            // Coupled two ways, the body moves the coupled solve with its
            // rigid motion less what the last forces gave it, and the fluid
            // with its rigid motion unless part of it is held
            // (`crate::coupling`): a clamped body's rigid part would move
            // its clamp.
            let (motion, coupled) = if volume.coupling.feels_fluid() {
                let masses = volume.body.masses();
                let body = coupling::MassProperties::new(&volume.body.positions, masses);
                let unpressed: Vec<[f64; 3]> = volume
                    .body
                    .velocities
                    .iter()
                    .zip(forces)
                    .zip(masses)
                    .map(|((v, f), &m)| {
                        if self.coupling_correction && m > 0.0 {
                            std::array::from_fn(|a| v[a] - dt * f[a] / m)
                        } else {
                            *v
                        }
                    })
                    .collect();
                let coupled: Vec<[f64; 3]> = body
                    .rigid_part(&unpressed)
                    .into_iter()
                    .map(|v| std::array::from_fn(|a| v[a] + kick[a]))
                    .collect();
                let held = (0..volume.body.positions.len()).any(|v| volume.body.is_pinned(v));
                let motion = if held {
                    motion
                } else {
                    body.rigid_part(&motion)
                };
                (motion, Some(coupled))
            } else {
                (motion, None)
            };
            coverage.add_tetrahedra(
                volume.body.elements(),
                volume.material.as_ref().map(|m| m.mesh().phi()),
                &volume.body.positions,
                &motion,
                coupled.as_deref().map(|c| (volume.density, c)),
            );
        }
        for (sheet, before) in self.sheets.iter().zip(&start.sheets) {
            if !sheet.coupling.moves_fluid() {
                continue;
            }
            // Its velocity now: not less what the last forces gave it, as a
            // volume's is. A sheet's pins and stretching hold against the
            // fluid's force, so its velocity without that force is not the
            // velocity now less it (`crate::coupling`).
            let coupled: Option<Vec<[f64; 3]>> = sheet.coupling.feels_fluid().then(|| {
                sheet
                    .body
                    .velocities
                    .iter()
                    .map(|v| std::array::from_fn(|a| v[a] + kick[a]))
                    .collect()
            });
            coverage.add_sheet(
                sheet.body.triangles(),
                before,
                &sheet.body.positions,
                dt,
                coupled.as_deref().map(|velocity| SheetInertia {
                    areal_density: sheet.density,
                    shares: sheet.body.density_scale(),
                    velocity,
                }),
            );
        }
        coverage.into_moving_solids(grid, self.gravity, fluid_density)
    }

    /// The solids where they are, for the coupled solve that primes their
    /// first step (`World::step`): not moving the fluid's boundary, and in
    /// the coupled solve at their velocity plus what gravity gives them
    /// over `dt`.
    pub(crate) fn at_start<const D: usize>(
        &self,
        grid: &Grid<D>,
        dt: f64,
        fluid_density: f64,
    ) -> Option<MovingSolids<D>> {
        let kick = self.gravity.map(|g| g * dt);
        // From where they are to where they are: any step length will do.
        let mut moving = self.moving_boundary(&self.placement(), grid, 1.0, kick, fluid_density)?;
        moving.velocity = meltburn_levelset::MacVelocity::zeros(grid);
        Some(moving)
    }

    /// Whether any solid is coupled two ways.
    pub(crate) fn any_two_way(&self) -> bool {
        self.rigid_coupling.iter().any(|c| c.feels_fluid())
            || self
                .volumes
                .iter()
                .chain(&self.sheets)
                .any(|v| v.coupling.feels_fluid())
    }

    /// No force on any solid.
    fn no_forces(&self) -> FluidForces {
        FluidForces {
            rigid: vec![[0.0; 6]; self.rigid.bodies().len()],
            bodies: self
                .volumes
                .iter()
                .chain(&self.sheets)
                .map(|b| vec![[0.0; 3]; b.body.positions.len()])
                .collect(),
            squeeze: vec![Vec::new(); self.volumes.len()],
        }
    }

    /// Takes the fluid's forces on the two-way solids from the coupled
    /// solve's `pressure`, Pa, sampled at points in space (`None`: no solve
    /// ran, and no force acts) on triangles split to `spacing` (the grid's
    /// cell), for their next step (`crate::coupling`); the two-way sheets'
    /// from the pressure of the fluid's projection as seen from each side
    /// (`sheet_pressure`; `None`: no force on them).
    pub(crate) fn take_fluid_forces(
        &mut self,
        pressure: Option<&dyn Fn([f64; 3]) -> f64>,
        sheet_pressure: Option<&dyn Fn([f64; 3]) -> Option<f64>>,
        spacing: f64,
    ) {
        let mut forces = self.no_forces();
        if let Some(pressure) = pressure {
            for (b, body) in self.rigid.bodies().iter().enumerate() {
                if self.rigid_coupling[b].feels_fluid() && !self.rigid.is_retired(b) {
                    let points: Vec<[f64; 3]> =
                        body.world_points().into_iter().map(Into::into).collect();
                    forces.rigid[b] = coupling::rigid_force(
                        &points,
                        body.triangles(),
                        body.position,
                        spacing,
                        pressure,
                    );
                }
            }
            for ((volume, target), squeeze) in self
                .volumes
                .iter()
                .zip(&mut forces.bodies)
                .zip(&mut forces.squeeze)
            {
                if volume.coupling.feels_fluid() && !volume.is_gone() {
                    let body =
                        coupling::MassProperties::new(&volume.body.positions, volume.body.masses());
                    let (points, triangles) = volume.body.surface();
                    let (load, means) =
                        coupling::surface_load(&points, triangles, body.centre, spacing, pressure);
                    *target = body.spread(load);
                    *squeeze = means;
                }
            }
        }
        if let Some(pressure) = sheet_pressure {
            let targets = forces.bodies.iter_mut().skip(self.volumes.len());
            for (sheet, target) in self.sheets.iter().zip(targets) {
                if sheet.coupling.feels_fluid() {
                    *target = coupling::sheet_forces(
                        &sheet.body.positions,
                        sheet.body.triangles(),
                        sheet.body.fill(),
                        spacing,
                        pressure,
                    );
                }
            }
        }
        self.forces = forces;
    }

    /// Every solid, for output: elastic volumes, rigid bodies, then sheets.
    pub fn solids(&self) -> Vec<Solid> {
        // Melted away: nothing is left to show.
        let gone = |kind, name: &str| Solid {
            kind,
            name: name.to_string(),
            vertices: Vec::new(),
            velocities: Vec::new(),
            elements: Vec::new(),
            surface_vertices: Vec::new(),
            surface_triangles: Vec::new(),
            mass: 0.0,
            momentum: [0.0; 3],
            kinetic_energy: 0.0,
            burning: Vec::new(),
            burn_time: None,
        };
        let elastic = |b: &Elastic3, kind| {
            if b.is_gone() {
                return gone(kind, &b.name);
            }
            let (surface_vertices, faces) = b.body.surface();
            let masses = b.body.masses();
            let mut momentum = [0.0; 3];
            let mut kinetic_energy = 0.0;
            for (m, v) in masses.iter().zip(&b.body.velocities) {
                for a in 0..3 {
                    momentum[a] += m * v[a];
                }
                kinetic_energy += 0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            }
            Solid {
                kind,
                name: b.name.clone(),
                vertices: b.body.positions.clone(),
                velocities: b.body.velocities.clone(),
                elements: b.body.elements().to_vec(),
                surface_vertices,
                surface_triangles: faces.to_vec(),
                mass: masses.iter().sum(),
                momentum,
                kinetic_energy,
                burning: b
                    .burning
                    .as_ref()
                    .map(SheetBurning::rows)
                    .unwrap_or_default(),
                burn_time: b.burning.as_ref().map(|burning| burning.law.burn_time),
            }
        };
        let mut out: Vec<Solid> = self
            .volumes
            .iter()
            .map(|b| elastic(b, SolidKind::Deformable))
            .collect();
        for (b, (body, name)) in self
            .rigid
            .bodies()
            .iter()
            .zip(&self.rigid_names)
            .enumerate()
        {
            if self.rigid.is_retired(b) {
                out.push(gone(SolidKind::Rigid, name));
                continue;
            }
            let world = body.world_points();
            let points: Vec<[f64; 3]> = world.iter().map(|p| (*p).into()).collect();
            let velocities = world
                .iter()
                .map(|p| (body.velocity + body.angular_velocity.cross(&(p - body.position))).into())
                .collect();
            out.push(Solid {
                kind: SolidKind::Rigid,
                name: name.clone(),
                vertices: points.clone(),
                velocities,
                elements: Vec::new(),
                surface_vertices: points,
                surface_triangles: body.triangles().to_vec(),
                mass: body.mass(),
                momentum: (body.mass() * body.velocity).into(),
                kinetic_energy: {
                    let spin = body.orientation.inverse() * body.angular_velocity;
                    0.5 * body.mass() * body.velocity.norm_squared()
                        + 0.5 * spin.dot(&(body.inertia() * spin))
                },
                burning: Vec::new(),
                burn_time: None,
            });
        }
        out.extend(self.sheets.iter().map(|b| {
            let solid = elastic(b, SolidKind::Shell);
            if b.sheet.is_some() {
                used_vertices_only(solid)
            } else {
                solid
            }
        }));
        out
    }

    /// The material-space body of elastic volume `i`.
    pub fn material(&self, i: usize) -> Option<&MaterialBody<3>> {
        self.volumes.get(i)?.material.as_deref()
    }

    /// A copy of the evolving state.
    pub fn state(&self) -> SolidsState {
        SolidsState {
            melting: self
                .volumes
                .iter()
                .filter_map(|v| match (&v.melting, &v.material) {
                    (Some(m), Some(material)) => Some(MeltingState {
                        material: material.snapshot(),
                        volumes: melting_numbers(m),
                    }),
                    _ => None,
                })
                .chain(self.rigid_melting.iter().flatten().map(|m| MeltingState {
                    material: m.material.snapshot(),
                    volumes: melting_numbers(&m.melting),
                }))
                .collect(),
            bodies: self
                .volumes
                .iter()
                .chain(&self.sheets)
                .map(|b| SheetState {
                    positions: b.body.positions.clone(),
                    velocities: b.body.velocities.clone(),
                })
                .collect(),
            rigids: self
                .rigid
                .bodies()
                .iter()
                .map(|b| {
                    let q = b.orientation.quaternion();
                    RigidState {
                        position: b.position.into(),
                        orientation: [q.w, q.i, q.j, q.k],
                        velocity: b.velocity.into(),
                        angular_velocity: b.angular_velocity.into(),
                    }
                })
                .collect(),
            forces: self.forces.clone(),
            burning: self
                .sheets
                .iter()
                .filter_map(|b| b.burning.as_ref().map(SheetBurning::rows))
                .collect(),
            sheet_spaces: self
                .sheets
                .iter()
                .filter_map(|b| b.sheet.as_ref())
                .map(|m| SheetSpaceState {
                    mesh: m.mesh.snapshot(),
                    fuel_made: [m.fuel_made],
                    density: m.density.clone(),
                })
                .collect(),
        }
    }

    /// Continues from `state`, as [`Solids::state`] gave it for the same scene.
    pub fn set_state(&mut self, state: SolidsState) -> Result<(), SceneError> {
        self.restore_melting(&state.melting)?;
        self.restore_sheet_spaces(&state.sheet_spaces)?;
        let bodies = self.volumes.len() + self.sheets.len();
        if state.bodies.len() != bodies || state.rigids.len() != self.rigid.bodies().len() {
            return Err(SceneError::invalid(
                "state.solids",
                format!(
                    "holds {} deformable bodies and {} rigid ones; the scene has {bodies} and {}",
                    state.bodies.len(),
                    state.rigids.len(),
                    self.rigid.bodies().len()
                ),
            ));
        }
        let finite = |v: &[[f64; 3]]| v.iter().flatten().all(|c| c.is_finite());
        for (k, (b, s)) in self
            .volumes
            .iter()
            .chain(&self.sheets)
            .zip(&state.bodies)
            .enumerate()
        {
            let n = b.body.positions.len();
            if s.positions.len() != n || s.velocities.len() != n {
                return Err(SceneError::invalid(
                    format!("state.solids[{k}]"),
                    format!(
                        "has {} vertices, the body {:?} has {n}",
                        s.positions.len(),
                        b.name
                    ),
                ));
            }
            if !(finite(&s.positions) && finite(&s.velocities)) {
                return Err(SceneError::invalid(
                    format!("state.solids[{k}]"),
                    "holds values that are not finite",
                ));
            }
        }
        for (k, r) in state.rigids.iter().enumerate() {
            let values = r
                .position
                .iter()
                .chain(&r.orientation)
                .chain(&r.velocity)
                .chain(&r.angular_velocity);
            let norm = r.orientation.iter().map(|c| c * c).sum::<f64>().sqrt();
            if values.clone().any(|c| !c.is_finite()) || (norm - 1.0).abs() > 1e-6 {
                return Err(SceneError::invalid(
                    format!("state.rigids[{k}]"),
                    "needs finite values and a unit quaternion",
                ));
            }
        }
        let expected = self.no_forces();
        let shaped = state.forces.rigid.len() == expected.rigid.len()
            && state.forces.bodies.len() == expected.bodies.len()
            && state.forces.squeeze.len() == expected.squeeze.len()
            && state
                .forces
                .bodies
                .iter()
                .zip(&expected.bodies)
                .all(|(f, e)| f.len() == e.len());
        if !(shaped && state.forces.all_finite()) {
            return Err(SceneError::invalid(
                "state.solids.forces",
                "needs a finite force per rigid body and per vertex of every other solid",
            ));
        }
        let burning = self.sheets.iter().filter(|b| b.burning.is_some()).count();
        if state.burning.len() != burning {
            return Err(SceneError::invalid(
                "state.solids.burning",
                format!(
                    "holds {} burning sheets; the scene has {burning}",
                    state.burning.len()
                ),
            ));
        }
        for (k, (b, rows)) in self
            .sheets
            .iter_mut()
            .filter_map(|b| b.burning.as_mut())
            .zip(&state.burning)
            .enumerate()
        {
            b.set_rows(&format!("state.solids.burning[{k}]"), rows)?;
        }
        // What a material-space sheet holds: the vertices in its pinned
        // region that have not burnt through.
        for sheet in &mut self.sheets {
            if let Some(material) = &sheet.sheet {
                for v in 0..sheet.body.positions.len() {
                    sheet.body.unpin(v);
                }
                let ids: Vec<u32> = material.mesh.vertex_ids().collect();
                material.pin_held(&mut sheet.body, &ids, sheet.burning.as_ref())?;
            }
        }
        self.forces = state.forces;
        let mut states = state.bodies.into_iter();
        for b in self.volumes.iter_mut().chain(self.sheets.iter_mut()) {
            if let Some(s) = states.next() {
                b.body.positions = s.positions;
                b.body.velocities = s.velocities;
            }
        }
        for (body, r) in self.rigid.bodies_mut().iter_mut().zip(state.rigids) {
            let [w, x, y, z] = r.orientation;
            body.position = r.position.into();
            // As it was, bit for bit: normalising again moves it by a
            // rounding unit, which a tumbling body then grows (the checks
            // above hold it to a unit quaternion).
            body.orientation = UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(w, x, y, z));
            body.velocity = r.velocity.into();
            body.angular_velocity = r.angular_velocity.into();
        }
        Ok(())
    }
}

impl Solids {
    /// Restores each material-space sheet's mesh from `spaces` (in the order
    /// of [`Solids::state`]) and rebuilds the sheet on it: its triangles,
    /// masses, pins and the burning state's size (positions, velocities and
    /// the nodes' burning are the state's to set).
    fn restore_sheet_spaces(&mut self, spaces: &[SheetSpaceState]) -> Result<(), SceneError> {
        let count = self.sheets.iter().filter(|s| s.sheet.is_some()).count();
        if spaces.len() != count {
            return Err(SceneError::invalid(
                "state.solids.sheet_spaces",
                format!(
                    "holds {} sheets in material space; the scene has {count}",
                    spaces.len()
                ),
            ));
        }
        let mut states = spaces.iter();
        for sheet in &mut self.sheets {
            let Some(material) = &mut sheet.sheet else {
                continue;
            };
            let Some(state) = states.next() else { break };
            let at = format!("state.solids.sheet_spaces ({:?})", sheet.name);
            let fuel_made = state.fuel_made[0];
            if !(fuel_made.is_finite() && fuel_made >= 0.0) {
                return Err(SceneError::invalid(
                    &at,
                    format!("needs the fuel made so far, at least 0 kg, got {fuel_made}"),
                ));
            }
            let lattice = material.mesh.lattice().clone();
            material.mesh = meltburn_mesh::RedGreenMesh::from_snapshot(lattice, &state.mesh)
                .map_err(|e| SceneError::invalid(&at, e.to_string()))?;
            let capacity = material.mesh.vertex_capacity();
            let thinned = |d: &f64| d.is_finite() && *d > 0.0 && *d <= 1.0;
            if state.density.len() > capacity || !state.density.iter().all(thinned) {
                return Err(SceneError::invalid(
                    &at,
                    format!(
                        "needs at most {capacity} material densities, each in (0, 1] \
                         (relative to unburnt), got {}",
                        state.density.len()
                    ),
                ));
            }
            material.fuel_made = fuel_made;
            material.density.clone_from(&state.density);
            sheet
                .body
                .rebuild_sheet_on(&material.mesh, &material.chart, &material.density)
                .map_err(|e| solid_error(&at, e))?;
            if let Some(burning) = &mut sheet.burning {
                let capacity = material.mesh.vertex_capacity();
                burning
                    .nodes
                    .resize(capacity, crate::burning::NodeBurn::new(self.heat.ambient()));
                burning.can_burn = (0..capacity as u32).map(|v| material.can_burn(v)).collect();
                material.place_ignitions(burning);
            }
        }
        Ok(())
    }

    /// Restores each melting body's material from `melting` (in the order of
    /// [`Solids::state`]) and rebuilds the body on its mesh: an elastic
    /// volume's elements and surface, a rigid body's surface, mass and
    /// inertia (its pose and motion are the state's to set).
    fn restore_melting(&mut self, melting: &[MeltingState]) -> Result<(), SceneError> {
        let count = self.volumes.iter().filter(|v| v.melting.is_some()).count()
            + self.rigid_melting.iter().flatten().count();
        if melting.len() != count {
            return Err(SceneError::invalid(
                "state.solids.melting",
                format!(
                    "holds {} melting bodies; the scene has {count}",
                    melting.len()
                ),
            ));
        }
        let mut states = melting.iter();
        for v in &mut self.volumes {
            let (Some(m), Some(material)) = (&mut v.melting, &mut v.material) else {
                continue;
            };
            let Some(s) = states.next() else { break };
            let at = format!("state.solids.melting ({:?})", v.name);
            restore_material(&at, material, m, s)?;
            v.body
                .rebuild_on(material.mesh())
                .map_err(|e| solid_error(&at, e))?;
        }
        for (b, m) in self.rigid_melting.iter_mut().enumerate() {
            let Some(m) = m else { continue };
            let Some(s) = states.next() else { break };
            let at = format!("state.solids.melting ({:?})", self.rigid_names[b]);
            restore_material(&at, &mut m.material, &mut m.melting, s)?;
            if m.melting.gone {
                self.rigid.retire(b);
                continue;
            }
            let (points, faces) = melting::material_surface(&m.material);
            m.centre = self
                .rigid
                .reshape(b, &points, &faces, self.rigid_density[b], m.centre)
                .map_err(|e| solid_error(&at, e))?;
        }
        Ok(())
    }
}

/// A melting body's bookkeeping as numbers: volume melted and released,
/// m^3; 1 once it has melted away (else 0); the time since it last eroded, s.
fn melting_numbers(m: &Melting) -> [f64; 4] {
    [m.melted, m.released, f64::from(u8::from(m.gone)), m.pending]
}

/// Restores a melting body's `material` and bookkeeping `m` from `state`.
fn restore_material(
    at: &str,
    material: &mut MaterialBody<3>,
    m: &mut Melting,
    state: &MeltingState,
) -> Result<(), SceneError> {
    let [melted, released, gone, pending] = state.volumes;
    let finite = [melted, released, pending].iter().all(|v| v.is_finite());
    if !finite || pending < 0.0 || !(gone == 0.0 || gone == 1.0) {
        return Err(SceneError::invalid(
            at,
            "needs finite volumes, a 0 or 1 for whether it is gone and a time not negative",
        ));
    }
    material
        .restore(&state.material)
        .map_err(|e| SceneError::invalid(at, e.to_string()))?;
    (m.melted, m.released, m.gone, m.pending) = (melted, released, gone == 1.0, pending);
    Ok(())
}

/// Gives `body` what the fluid's `forces` (N per vertex) do over a step `h`:
/// the velocity `h f / m` of each free vertex. Under backward Euler a force
/// held over the step is exactly this change of the velocity it starts with.
fn push(body: &mut Deformable, forces: &[[f64; 3]], h: f64) {
    let mut free = vec![true; body.positions.len()];
    for v in body.pinned() {
        free[v] = false;
    }
    let masses = body.masses().to_vec();
    for (v, (f, m)) in forces.iter().zip(masses).enumerate() {
        if m > 0.0 && free[v] && f.iter().any(|&c| c != 0.0) {
            for a in 0..3 {
                body.velocities[v][a] += h * f[a] / m;
            }
        }
    }
}

/// `solid` over the vertices its triangles use, in id order: a sheet in
/// material space keeps ids that remeshing freed or no material triangle
/// uses, which are no part of it.
fn used_vertices_only(mut solid: Solid) -> Solid {
    let mut index = vec![u32::MAX; solid.vertices.len()];
    for t in &solid.surface_triangles {
        for &v in t {
            index[v as usize] = 0;
        }
    }
    let mut kept = Vec::new();
    for (v, slot) in index.iter_mut().enumerate() {
        if *slot == 0 {
            *slot = kept.len() as u32;
            kept.push(v);
        }
    }
    let pick = |values: &[[f64; 3]]| -> Vec<[f64; 3]> {
        if values.is_empty() {
            Vec::new()
        } else {
            kept.iter().map(|&v| values[v]).collect()
        }
    };
    solid.vertices = pick(&solid.vertices);
    solid.velocities = pick(&solid.velocities);
    solid.surface_vertices = pick(&solid.surface_vertices);
    solid.burning = pick(&solid.burning);
    for t in &mut solid.surface_triangles {
        *t = t.map(|v| index[v as usize]);
    }
    solid
}

/// The vertices of a burning sheet of `mesh` that `ignition` lights, and
/// when: those inside its shape, or the one nearest its point; at least one
/// of them must be able to burn.
fn ignition_vertices(
    at: &str,
    ignition: &IgnitionSpec,
    mesh: &TriangleMesh,
    meshes: &[TriangleMesh],
    burning: &SheetBurning,
) -> Result<(Vec<usize>, f64), SceneError> {
    if !(ignition.time.is_finite() && ignition.time >= 0.0) {
        return Err(SceneError::invalid(
            format!("{at}.time"),
            format!("must be a time of at least 0 s, got {}", ignition.time),
        ));
    }
    let vertices: Vec<usize> = match (&ignition.shape, &ignition.point) {
        (Some(shape), None) => {
            let shape = build_shape::<3>(shape, meshes, &format!("{at}.shape"))?;
            (0..mesh.vertices.len())
                .filter(|&v| shape.contains(mesh.vertices[v]))
                .collect()
        }
        (None, Some(point)) => {
            let p = vector3(&format!("{at}.point"), point)?;
            let distance = |v: &[f64; 3]| (0..3).map(|a| (v[a] - p[a]).powi(2)).sum::<f64>();
            (0..mesh.vertices.len())
                .min_by(|&a, &b| {
                    distance(&mesh.vertices[a]).total_cmp(&distance(&mesh.vertices[b]))
                })
                .into_iter()
                .collect()
        }
        _ => {
            return Err(SceneError::invalid(
                at,
                "needs either a shape or a point where the sheet is lit",
            ));
        }
    };
    if !vertices.iter().any(|&v| burning.can_burn[v]) {
        return Err(SceneError::invalid(
            at,
            "lights no vertex of the sheet that can burn (none lies in it, or all lie \
             outside the prescore): move it onto the sheet's burnable part",
        ));
    }
    Ok((vertices, ignition.time))
}

/// The most a burning sheet's step may scale the gas its front foretells,
/// to make up for what earlier steps made too little of (the rest is made
/// up later, so that no step's source spikes).
const MAX_FUEL_CATCH_UP: f64 = 2.0;

/// The most substeps a solid may take in one step of the world.
pub const MAX_SUBSTEPS: usize = 100_000;

/// The number of equal steps that cover `dt` with none longer than `max`
/// (a hair over `max` from rounding does not add a step).
fn substeps(dt: f64, max: f64) -> usize {
    (dt / max * (1.0 - 1e-9)).ceil().max(1.0) as usize
}

/// Sets each vertex's velocity to `v + w x (x - c)`, `c` the mean position.
fn set_motion(body: &mut Deformable, velocity: [f64; 3], angular: [f64; 3]) {
    let (v, w) = (Vector3::from(velocity), Vector3::from(angular));
    let masses = body.masses().to_vec();
    let total: f64 = masses.iter().sum();
    let centre = body
        .positions
        .iter()
        .zip(&masses)
        .map(|(p, m)| Vector3::from(*p) * *m)
        .sum::<Vector3<f64>>()
        / total.max(f64::MIN_POSITIVE);
    for (x, u) in body.positions.iter().zip(body.velocities.iter_mut()) {
        *u = (v + w.cross(&(Vector3::from(*x) - centre))).into();
    }
}

fn inside_domain(at: &str, spec: &SceneSpec, points: &[[f64; 3]]) -> Result<(), SceneError> {
    let outside = points
        .iter()
        .find(|p| (0..3).any(|a| p[a] < spec.lower[a] || p[a] > spec.upper[a]));
    match outside {
        Some(p) => Err(SceneError::invalid(
            at,
            format!(
                "reaches {p:.3?}, outside the domain {:?} to {:?}: move it inside or enlarge the domain",
                spec.lower, spec.upper
            ),
        )),
        None => Ok(()),
    }
}

fn deformable(
    at: &str,
    d: &DeformableSpec,
    spec: &SceneSpec,
    meshes: &[TriangleMesh],
) -> Result<Elastic3, SceneError> {
    let material = elastic(at, &d.material)?;
    let shape = build_shape::<3>(&d.shape, meshes, &format!("{at}.shape"))?;
    let resolution = options::lattice(at, d.spacing, d.levels)?;
    let material_body = MaterialBody::from_shape(shape.as_ref(), resolution)
        .map_err(|e| SceneError::invalid(format!("{at}.shape"), e.to_string()))?;
    let mut body = Deformable::from_material(material_body.mesh(), material).map_err(|e| {
        SceneError::invalid(
            format!("{at}.shape"),
            format!(
                "{e}; is the shape thinner than the spacing {} m?",
                d.spacing
            ),
        )
    })?;
    if body.elements().is_empty() {
        return Err(SceneError::invalid(
            format!("{at}.shape"),
            format!(
                "holds no element at spacing {} m: lower the spacing",
                d.spacing
            ),
        ));
    }
    inside_domain(at, spec, &body.surface().0)?;
    let melting = d
        .melt
        .as_ref()
        .map(|m| {
            MeltLaw::parse(&format!("{at}.melt"), m)
                .map(|law| Melting::new(law, body.enclosed_volume()))
        })
        .transpose()?;
    if melting.is_some() && d.pinned_region.is_some() {
        return Err(SceneError::invalid(
            format!("{at}.pinned_region"),
            "a melting body cannot be pinned yet: its pinned vertices would melt away;              hold it with an obstacle instead",
        ));
    }
    set_motion(
        &mut body,
        vector3(&format!("{at}.velocity"), &d.velocity)?,
        vector3(&format!("{at}.angular_velocity"), &d.angular_velocity)?,
    );
    if let Some(region) = &d.pinned_region {
        let region: Box<dyn SignedDistance<3>> =
            build_shape::<3>(region, meshes, &format!("{at}.pinned_region"))?;
        // The lattice's vertices in the region that carry material.
        let pinned: Vec<usize> = body
            .positions
            .iter()
            .zip(body.masses())
            .enumerate()
            .filter(|(_, (p, m))| **m > 0.0 && region.contains(**p))
            .map(|(v, _)| v)
            .collect();
        if pinned.is_empty() {
            return Err(SceneError::invalid(
                format!("{at}.pinned_region"),
                "holds no vertex of the body's mesh: enlarge it or move it into the body",
            ));
        }
        body.pin(&pinned)
            .map_err(|e| solid_error(&format!("{at}.pinned"), e))?;
        for &v in &pinned {
            body.velocities[v] = [0.0; 3];
        }
    }
    Ok(Elastic3 {
        burning: None,
        sheet: None,
        name: d.name.clone(),
        body,
        max_step: options::max_step(at, d.max_step)?,
        material: Some(Box::new(material_body)),
        coupling: Coupling::parse(at, &d.coupling)?,
        density: d.material.density,
        melting,
    })
}

fn rigid(
    at: &str,
    r: &RigidSpec,
    spec: &SceneSpec,
    meshes: &[TriangleMesh],
) -> Result<(RigidBody, Option<RigidMelting>), SceneError> {
    let mesh = mesh_at(at, r.mesh, meshes)?;
    // Closed and consistently oriented, or refused with what is wrong.
    TriangleMeshShape::new(&mesh.vertices, &mesh.triangles)
        .map_err(|e| SceneError::invalid(at, format!("the mesh cannot bound a rigid body: {e}")))?;
    inside_domain(at, spec, &mesh.vertices)?;
    let material = rigid_material(r);
    material.validate().map_err(|e| solid_error(at, e))?;
    let (mut body, melting) = match &r.melt {
        None => (
            RigidBody::from_mesh(&mesh.vertices, &triangles_u32(at, mesh)?, r.density)
                .map_err(|e| solid_error(at, e))?,
            None,
        ),
        Some(melt) => {
            let (body, melting) = melting_rigid(at, r, melt, meshes)?;
            (body, Some(melting))
        }
    };
    body.restitution = material.restitution;
    body.friction = material.friction;
    body.velocity = vector3(&format!("{at}.velocity"), &r.velocity)?.into();
    body.angular_velocity = vector3(&format!("{at}.angular_velocity"), &r.angular_velocity)?.into();
    Ok((body, melting))
}

/// A melting rigid body: its mesh's material space on a lattice of the
/// spec's spacing and levels, and the body bounded by the material's
/// embedded surface (so that its mass is always its material's volume
/// times its density, before and after every erosion).
fn melting_rigid(
    at: &str,
    r: &RigidSpec,
    melt: &crate::spec::MeltSpec,
    meshes: &[TriangleMesh],
) -> Result<(RigidBody, RigidMelting), SceneError> {
    let law = MeltLaw::parse(&format!("{at}.melt"), melt)?;
    let spacing = r.spacing.ok_or_else(|| {
        SceneError::invalid(
            format!("{at}.spacing"),
            "a melting rigid body needs the spacing of its material lattice",
        )
    })?;
    let resolution = options::lattice(at, spacing, r.levels.unwrap_or(0))?;
    let shape = build_shape::<3>(
        &ShapeSpec::Mesh {
            mesh: r.mesh,
            name: Some(r.name.clone()),
        },
        meshes,
        &format!("{at}.mesh"),
    )?;
    let material = MaterialBody::from_shape(shape.as_ref(), resolution)
        .map_err(|e| SceneError::invalid(format!("{at}.mesh"), e.to_string()))?;
    let (points, faces) = melting::material_surface(&material);
    let body = RigidBody::from_mesh(&points, &faces, r.density).map_err(|e| {
        SceneError::invalid(
            format!("{at}.mesh"),
            format!("{e}; is the body thinner than the spacing {spacing} m?"),
        )
    })?;
    let melting = RigidMelting {
        material: Box::new(material),
        melting: Melting::new(law, body.mass() / r.density),
        centre: body.position,
    };
    Ok((body, melting))
}

fn shell(
    at: &str,
    s: &ShellSpec,
    meshes: &[TriangleMesh],
    ambient: f64,
) -> Result<Elastic3, SceneError> {
    let material = cloth(at, &s.material)?;
    let (mut body, mut sheet, rest) = match &s.material_space {
        None => {
            let mesh = mesh_at(at, s.mesh, meshes)?;
            let triangles = triangles_u32(at, mesh)?;
            let body = Deformable::sheet(mesh.vertices.clone(), triangles, material)
                .map_err(|e| solid_error(at, e))?;
            (body, None, Cow::Borrowed(mesh))
        }
        Some(space) => {
            let prescore = match s.burn.as_ref().and_then(|b| b.prescore.as_ref()) {
                Some(shape) => Some(build_shape::<3>(
                    shape,
                    meshes,
                    &format!("{at}.burn.prescore"),
                )?),
                None => None,
            };
            let mut sheet = sheet_space(at, space, prescore, ambient)?;
            let body = Deformable::sheet_from_material(&sheet.mesh, &sheet.chart, material)
                .map_err(|e| solid_error(at, e))?;
            sheet.initial[0] = body.masses().iter().sum();
            let rest = TriangleMesh {
                vertices: sheet.rest_positions(),
                triangles: body
                    .triangles()
                    .iter()
                    .map(|t| t.map(|v| v as usize))
                    .collect(),
            };
            if !s.pinned.is_empty() {
                return Err(SceneError::invalid(
                    format!("{at}.pinned"),
                    "a sheet meshed in material space is held by a shape (pinned=shape), \
                     not by vertex indices: its vertices change as it burns",
                ));
            }
            (body, Some(Box::new(sheet)), Cow::Owned(rest))
        }
    };
    let mesh = &rest;
    body.set_self_collision(s.self_collision);
    let iterations = options::newton_iterations(at, s.newton_iterations)?;
    body.set_newton_iterations(iterations)
        .map_err(|e| solid_error(&format!("{at}.newton_iterations"), e))?;
    let mut pinned: Vec<usize> = Vec::with_capacity(s.pinned.len());
    for &v in &s.pinned {
        pinned.push(usize::try_from(v).map_err(|_| {
            SceneError::invalid(
                format!("{at}.pinned"),
                format!("vertex {v} does not exist: indices start at 0"),
            )
        })?);
    }
    if let Some(region) = &s.pinned_region {
        let region: Box<dyn SignedDistance<3>> =
            build_shape::<3>(region, meshes, &format!("{at}.pinned_region"))?;
        let before = pinned.len();
        pinned.extend(
            mesh.vertices
                .iter()
                .enumerate()
                .filter(|(_, p)| region.contains(**p))
                .map(|(v, _)| v),
        );
        if pinned.len() == before {
            return Err(SceneError::invalid(
                format!("{at}.pinned_region"),
                "holds no vertex of the sheet: enlarge it or move it onto the sheet",
            ));
        }
    }
    if let (Some(sheet), Some(region)) = (&mut sheet, &s.pinned_region) {
        // Held as it burns: the vertices refinement makes there too.
        sheet.pinned = Some(build_shape::<3>(
            region,
            meshes,
            &format!("{at}.pinned_region"),
        )?);
    }
    body.pin(&pinned)
        .map_err(|e| solid_error(&format!("{at}.pinned"), e))?;
    set_motion(
        &mut body,
        vector3(&format!("{at}.velocity"), &s.velocity)?,
        [0.0; 3],
    );
    for &v in &pinned {
        body.velocities[v] = [0.0; 3];
    }
    let burning = match &s.burn {
        None => None,
        Some(burn) => {
            let at = format!("{at}.burn");
            let law = BurnLaw::parse(&at, burn, ambient)?;
            let can_burn = match (&burn.prescore, &sheet) {
                (_, Some(sheet)) => (0..mesh.vertices.len() as u32)
                    .map(|v| sheet.can_burn(v))
                    .collect(),
                (None, None) => vec![true; mesh.vertices.len()],
                (Some(shape), None) => {
                    let shape = build_shape::<3>(shape, meshes, &format!("{at}.prescore"))?;
                    mesh.vertices.iter().map(|p| shape.contains(*p)).collect()
                }
            };
            let mut burning = SheetBurning::new(law, can_burn, ambient);
            for (j, ignition) in burn.ignitions.iter().enumerate() {
                let at = format!("{at}.ignitions[{j}]");
                let (mut vertices, time) =
                    ignition_vertices(&at, ignition, mesh, meshes, &burning)?;
                if let Some(sheet) = &mut sheet {
                    // Remeshing makes and frees vertices: a region keeps
                    // lighting the ones inside it, a point the lattice
                    // vertex nearest it (which no remesh frees).
                    let place = match &ignition.shape {
                        Some(shape) => {
                            Some(build_shape::<3>(shape, meshes, &format!("{at}.shape"))?)
                        }
                        None => None,
                    };
                    if place.is_none() {
                        vertices = sheet.nearest_lattice_vertex(&mesh.vertices[vertices[0]]);
                    }
                    sheet.ignitions.push(place);
                }
                burning.ignitions.push((vertices, time));
            }
            Some(burning)
        }
    };
    Ok(Elastic3 {
        burning,
        sheet,
        name: s.name.clone(),
        body,
        max_step: options::max_step(at, s.max_step)?,
        material: None,
        coupling: Coupling::parse(at, &s.coupling)?,
        density: s.material.density * s.material.thickness,
        melting: None,
    })
}

/// The material space `space` of the sheet at `at`, checked.
fn sheet_space(
    at: &str,
    space: &SheetSpaceSpec,
    prescore: Option<Box<dyn SignedDistance<3>>>,
    ambient: f64,
) -> Result<SheetMaterial, SceneError> {
    let at = format!("{at}.material_space");
    let origin = vector3(&format!("{at}.origin"), &space.origin)?;
    let [u, v] = match space.axes.as_slice() {
        [u, v] => [
            vector3(&format!("{at}.axes[0]"), u)?,
            vector3(&format!("{at}.axes[1]"), v)?,
        ],
        _ => {
            return Err(SceneError::invalid(
                format!("{at}.axes"),
                format!("needs two axes, got {}", space.axes.len()),
            ));
        }
    };
    let mut chart = SheetChart::new(origin, [u, v]).map_err(|e| solid_error(&at, e))?;
    let size: [f64; 2] = space.size.as_slice().try_into().map_err(|_| {
        SceneError::invalid(
            format!("{at}.size"),
            format!(
                "needs a width and a depth, got {} numbers",
                space.size.len()
            ),
        )
    })?;
    if let Some(radius) = space.radius {
        if radius * 2.0 * std::f64::consts::PI < size[0] {
            return Err(SceneError::invalid(
                format!("{at}.radius"),
                format!(
                    "{radius} m would wrap a sheet {} m wide onto itself: give at least {:.4} m",
                    size[0],
                    size[0] / (2.0 * std::f64::consts::PI)
                ),
            ));
        }
        chart = chart
            .bent(radius, 0.5 * size[0])
            .map_err(|e| solid_error(&format!("{at}.radius"), e))?;
    }
    let levels = u8::try_from(space.levels)
        .ok()
        .filter(|l| *l <= 8)
        .ok_or_else(|| {
            SceneError::invalid(
                format!("{at}.levels"),
                format!("must be from 0 to 8, got {}", space.levels),
            )
        })?;
    SheetMaterial::new(&at, chart, size, space.spacing, levels, prescore, ambient)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

    use super::*;

    /// A 0.4 m square sheet of 5 x 5 vertices across the middle of a unit
    /// box of 8^3 cells, burning with a yield of one half.
    fn burning_sheet() -> (Solids, Grid<3>) {
        let spec = SceneSpec::from_json(
            r#"{"lower": [0, 0, 0], "upper": [1, 1, 1], "resolution": [8, 8, 8],
            "gravity": [0, -9.81, 0],
            "walls": [["closed", "closed"], ["closed", "open"], ["closed", "closed"]],
            "gas": {"ambient_temperature": 293.15, "thermal_expansion": null, "smoke_weight": 0.0,
                    "vorticity": 0.1, "density": 1.2, "advection": "maccormack", "solver": "mgpcg",
                    "tolerance": 1e-6, "max_iterations": 5000},
            "cfl": 1.0, "max_time_step": 0.05,
            "shells": [{"mesh": 0, "material": {"youngs_modulus": 5e6, "poisson_ratio": 0.3,
                        "thickness": 5e-4, "density": 300.0, "bending_stiffness": null,
                        "mass_damping": 0.1, "stiffness_damping": 0.0, "compression": 0.01},
                        "pinned": [], "pinned_region": null, "velocity": [0, 0, 0],
                        "self_collision": true, "max_step": 0.01, "newton_iterations": null,
                        "name": "paper", "coupling": "two-way",
                        "burn": {"ignition_temperature": 500.0, "heating": 2.0, "burn_time": 1.0,
                                 "fuel_yield": 0.5}}]}"#,
        )
        .unwrap();
        let n = 5;
        let vertices: Vec<[f64; 3]> = (0..n * n)
            .map(|v| [0.3 + 0.1 * (v % n) as f64, 0.5, 0.3 + 0.1 * (v / n) as f64])
            .collect();
        let mut triangles = Vec::new();
        for i in 0..n - 1 {
            for j in 0..n - 1 {
                let v = j * n + i;
                triangles.push([v, v + n, v + 1]);
                triangles.push([v + 1, v + n, v + n + 1]);
            }
        }
        let solids = Solids::new(
            &spec,
            &[TriangleMesh {
                vertices,
                triangles,
            }],
            [0.0; 3],
        )
        .unwrap()
        .unwrap();
        (solids, Grid::new([0.0; 3], [1.0; 3], [8; 3]).unwrap())
    }

    /// Section VII: the gas a burning sheet makes is linked to the material
    /// that disappears. Over a step the band's divergence, integrated over
    /// its cells, makes the fuel yield of the mass burnt in that step, as gas
    /// of the fuel's density; and every cell that makes gas turns to fuel.
    #[test]
    fn the_fuel_band_makes_the_yield_of_the_mass_burnt() {
        let (mut solids, grid) = burning_sheet();
        assert!(solids.fuel_band(&grid, 0.01, 0.5, 0.1875, 0.1875).is_none());
        let burning = solids.sheets[0].burning.as_mut().unwrap();
        for (k, node) in burning.nodes.iter_mut().enumerate() {
            if k % 3 != 0 {
                node.ignited_at = Some(0.0);
                node.reaction = 0.1 * k as f64 / 25.0;
            }
        }
        let (dt, fuel_density) = (0.01, 0.5);
        let (band, rate) = solids
            .fuel_band(&grid, dt, fuel_density, 0.1875, 0.1875)
            .unwrap();
        let cell = grid.dx().powi(3);
        let gas: f64 = rate.iter().map(|&r| f64::from(r) * cell * dt).sum();
        let sheet = &solids.sheets[0];
        let burning = sheet.burning.as_ref().unwrap();
        let burnt: f64 = burning.burning_over(sheet.body.masses(), dt).iter().sum();
        assert!(burnt > 0.0);
        let made = 0.5 * burnt / fuel_density;
        assert!((gas - made).abs() < 1e-6 * made, "{gas} against {made}");
        assert!(
            rate.iter().zip(&band).all(|(&r, &b)| r == 0.0 || b < 0.0),
            "gas made outside the fuel"
        );
        // Burnt through from beginning to end, a node's mass is all burnt.
        let total: f64 = sheet.body.masses().iter().sum();
        let mut done = burning.clone();
        for node in &mut done.nodes {
            node.ignited_at = Some(0.0);
            node.reaction = 2.0;
        }
        assert!((done.burnt_mass(sheet.body.masses()) - total).abs() < 1e-12 * total);
    }
}
