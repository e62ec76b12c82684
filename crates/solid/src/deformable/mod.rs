//! Deformable bodies: tetrahedral volumes and triangle sheets (cloth, shells),
//! advanced by backward Euler ([`crate::backward_euler`]) with their contacts and
//! friction against colliders in the same solve.
//!
//! A body's state is its vertices' positions and velocities; pinned vertices
//! are kinematic: they stay put, or follow targets a script sets each step.
//! Collision uses the body's surface points: the boundary vertices of a
//! tetrahedral mesh, every vertex of a sheet, or the points of an embedded
//! boundary inside a material-space mesh (not the simulation mesh's own
//! vertices).

mod first_moment;
mod flight;
mod step;

use crate::SolidError;
use crate::backward_euler::MAX_NEWTON_ITERATIONS;
use crate::bending::Hinges;
use crate::collider::Collider;
use crate::contact::{Reaction, SurfacePoint};
use crate::elements::ElementSet;
use crate::hessian::Pattern;
use crate::material::{Cloth, Elastic};
use crate::membrane::Membrane;
use crate::self_collision::SelfCollision;
use crate::tetrahedra::Tetrahedra;
use nalgebra::Vector3;
use std::collections::HashMap;

/// A sheet's collision thickness is at least this fraction of its elements.
const SHEET_MARGIN: f64 = 0.05;

/// What a body is made of.
#[derive(Clone, Debug)]
enum Body {
    Volume {
        material: Elastic,
        tetrahedra: Tetrahedra,
    },
    Sheet {
        material: Cloth,
        membrane: Box<Membrane>,
        hinges: Hinges,
        /// `None`: the sheet passes through itself.
        self_collision: Option<SelfCollision>,
    },
}

/// A deformable body: an elastic volume of tetrahedra or a sheet of triangles.
#[derive(Debug)]
pub struct Deformable {
    body: Body,
    mass: Vec<f64>,
    /// The masses as the elements lump them, before they are centred on the
    /// material (`first_moment`): the scale of the contacts' penalty, which
    /// the centring should not soften where it lightens a vertex.
    contact_mass: Vec<f64>,
    /// World positions, m.
    pub positions: Vec<[f64; 3]>,
    /// Velocities, m/s.
    pub velocities: Vec<[f64; 3]>,
    pinned: Vec<bool>,
    targets: HashMap<u32, [f64; 3]>,
    surface: Vec<SurfacePoint>,
    surface_faces: Vec<[u32; 3]>,
    /// A surrounding fluid's pressure on each surface face, Pa, held over
    /// each step (empty: none; `crate::pressure_load`).
    surface_pressure: Vec<f64>,
    colliders: Vec<Collider>,
    /// The fraction of each element that holds material (empty: all of
    /// every element), for the masses.
    fill: Vec<f64>,
    /// Each element's material density relative to the body's (empty: 1
    /// everywhere): a burning sheet thins as it chars.
    density_scale: Vec<f64>,
    /// What the body's contacts gave each collider since they were set.
    reactions: Vec<Reaction>,
    thickness: f64,
    pattern: Option<Pattern>,
    /// Newton steps a time step takes at most (`None`: to convergence).
    newton_iterations: Option<usize>,
}

/// The boundary of a tetrahedral mesh: its vertices as collision points and
/// its faces (outward), over those points.
fn boundary_surface(elements: &[[u32; 4]]) -> (Vec<SurfacePoint>, Vec<[u32; 3]>) {
    // Outward faces of a positively oriented tetrahedron, opposite each corner.
    const FACES: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];
    let mut faces: HashMap<[u32; 3], ([u32; 3], u32)> = HashMap::new();
    for s in elements {
        for f in FACES {
            let face = f.map(|k| s[k]);
            let mut key = face;
            key.sort_unstable();
            faces.entry(key).or_insert((face, 0)).1 += 1;
        }
    }
    let mut outer: Vec<[u32; 3]> = faces
        .into_values()
        .filter(|&(_, n)| n == 1)
        .map(|(f, _)| f)
        .collect();
    outer.sort_unstable();
    let mut vertices: Vec<u32> = outer.iter().flatten().copied().collect();
    vertices.sort_unstable();
    vertices.dedup();
    let index: HashMap<u32, u32> = vertices
        .iter()
        .enumerate()
        .map(|(i, &v)| (v, i as u32))
        .collect();
    let faces = outer.iter().map(|f| f.map(|v| index[&v])).collect();
    (
        vertices.into_iter().map(SurfacePoint::vertex).collect(),
        faces,
    )
}

fn check_indices<const N: usize>(elements: &[[u32; N]], count: usize) -> Result<(), SolidError> {
    for (e, s) in elements.iter().enumerate() {
        if let Some(&v) = s.iter().find(|&&v| v as usize >= count) {
            return Err(SolidError::Index {
                element: e,
                vertex: v as usize,
                count,
            });
        }
    }
    Ok(())
}

fn check_rest(rest: &[[f64; 3]]) -> Result<(), SolidError> {
    match rest.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
        Some(v) => Err(SolidError::Parameter {
            parameter: "rest position",
            value: v as f64,
            requirement: "every rest coordinate must be finite (value: the vertex)",
        }),
        None => Ok(()),
    }
}

impl Deformable {
    fn with_body(
        rest: Vec<[f64; 3]>,
        body: Body,
        (surface, surface_faces): (Vec<SurfacePoint>, Vec<[u32; 3]>),
    ) -> Self {
        let n = rest.len();
        let mut deformable = Self {
            body,
            mass: vec![0.0; n],
            contact_mass: vec![0.0; n],
            velocities: vec![[0.0; 3]; n],
            positions: rest,
            pinned: vec![false; n],
            targets: HashMap::new(),
            surface,
            surface_faces,
            surface_pressure: Vec::new(),
            colliders: Vec::new(),
            fill: Vec::new(),
            density_scale: Vec::new(),
            reactions: Vec::new(),
            thickness: 0.0,
            pattern: None,
            newton_iterations: None,
        };
        let rest = deformable.positions.clone();
        deformable.compute_mass(&rest);
        deformable
    }

    /// The elastic volume with rest positions `rest` and tetrahedra `elements`
    /// (positively oriented), at rest.
    pub fn new(
        rest: Vec<[f64; 3]>,
        elements: Vec<[u32; 4]>,
        material: Elastic,
    ) -> Result<Self, SolidError> {
        material.validate()?;
        check_indices(&elements, rest.len())?;
        check_rest(&rest)?;
        let surface = boundary_surface(&elements);
        let tetrahedra = Tetrahedra::new(&rest, elements, &material)?;
        Ok(Self::with_body(
            rest,
            Body::Volume {
                material,
                tetrahedra,
            },
            surface,
        ))
    }

    /// The sheet with rest positions `rest` and triangles `triangles`
    /// (consistently oriented), at rest; a curved rest shape is a shell.
    pub fn sheet(
        rest: Vec<[f64; 3]>,
        triangles: Vec<[u32; 3]>,
        material: Cloth,
    ) -> Result<Self, SolidError> {
        material.validate()?;
        check_indices(&triangles, rest.len())?;
        check_rest(&rest)?;
        let (mu, lambda) = material.lame();
        let membrane = Membrane::new(
            &rest,
            triangles,
            (mu, lambda),
            material.thickness,
            material.compression,
        )?;
        let hinges = Hinges::new(
            &rest,
            &membrane.triangles,
            &membrane.rest_area,
            &[],
            material.rigidity(),
        );
        let self_collision = Some(SelfCollision::new(&membrane.triangles));
        let points = (0..rest.len() as u32).map(SurfacePoint::vertex).collect();
        let surface = (points, membrane.triangles.clone());
        let mut body = Self::with_body(
            rest,
            Body::Sheet {
                material,
                membrane: Box::new(membrane),
                hinges,
                self_collision,
            },
            surface,
        );
        // A flat triangle of side L on a collider of radius R sags L^2 / (8 R)
        // inside the sphere through its corners: with a twentieth of an
        // element of margin the faces, not only the vertices, stay out of
        // colliders down to a radius of 2.5 elements.
        body.thickness = material.thickness.max(SHEET_MARGIN * body.typical_length());
        Ok(body)
    }

    /// The lumped masses of the vertices at their rest positions `rest`.
    fn compute_mass(&mut self, rest: &[[f64; 3]]) {
        self.mass.iter_mut().for_each(|m| *m = 0.0);
        match &self.body {
            Body::Volume {
                material,
                tetrahedra,
            } => {
                tetrahedra.add_mass(material.density, &self.fill, &mut self.mass);
                self.contact_mass.clone_from(&self.mass);
                if self.fill.iter().any(|&f| f < 1.0) {
                    let centroid = self.material_centroid(rest);
                    if let Some(c) = centroid {
                        first_moment::match_centroid(&mut self.mass, rest, c);
                    }
                }
            }
            Body::Sheet {
                material, membrane, ..
            } => {
                membrane.add_mass(
                    material.areal_density(),
                    &self.fill,
                    &self.density_scale,
                    &mut self.mass,
                );
                self.contact_mass.clone_from(&self.mass);
            }
        }
    }

    /// The centroid of the volume the embedded surface encloses at the
    /// vertex positions `x` (divergence theorem over its triangles), if it
    /// encloses any.
    fn material_centroid(&self, x: &[[f64; 3]]) -> Option<Vector3<f64>> {
        let points: Vec<Vector3<f64>> = self.surface.iter().map(|p| p.position(x)).collect();
        let origin = points.first().copied()?;
        let (mut volume, mut moment) = (0.0, Vector3::zeros());
        for f in &self.surface_faces {
            let [a, b, c] = f.map(|i| points[i as usize] - origin);
            let v = a.dot(&b.cross(&c)) / 6.0;
            volume += v;
            moment += v * (a + b + c) / 4.0;
        }
        (volume > 0.0).then(|| origin + moment / volume)
    }

    /// Replaces the tetrahedra (after the mesh changed), with rest positions
    /// `rest` for every vertex id and new collision points; vertices no
    /// element uses carry no mass and stay out of the solve.
    pub(crate) fn set_elements(
        &mut self,
        rest: &[[f64; 3]],
        (elements, fill): (Vec<[u32; 4]>, Vec<f64>),
        (surface, faces): (Vec<SurfacePoint>, Vec<[u32; 3]>),
    ) -> Result<(), SolidError> {
        if let Body::Volume {
            material,
            tetrahedra,
        } = &mut self.body
        {
            *tetrahedra = Tetrahedra::new(rest, elements, material)?;
            tetrahedra.embed(&fill);
        }
        self.surface = surface;
        self.surface_faces = faces;
        self.surface_pressure.clear();
        self.fill = fill;
        self.compute_mass(rest);
        self.pattern = None;
        Ok(())
    }

    /// Replaces a sheet's triangles (after its material mesh changed), with
    /// rest positions `rest` for every vertex id, `fill`, the fraction of
    /// each triangle holding material, and `density_scale`, its material's
    /// areal density relative to the cloth's (empty: 1), for the masses and
    /// the stiffness (a thinned triangle is as much less stiff as it is
    /// lighter, [`Membrane::thin`]): the membrane, the
    /// hinges and the self-collision (if on) are built afresh, every vertex
    /// collides, and vertices no triangle uses carry no mass and stay out of
    /// the solve.
    pub(crate) fn set_triangles(
        &mut self,
        rest: &[[f64; 3]],
        triangles: Vec<[u32; 3]>,
        fill: Vec<f64>,
        density_scale: Vec<f64>,
    ) -> Result<(), SolidError> {
        let Body::Sheet {
            material,
            membrane,
            hinges,
            self_collision,
        } = &mut self.body
        else {
            return Err(SolidError::Parameter {
                parameter: "triangles",
                value: triangles.len() as f64,
                requirement: "only a sheet is made of triangles",
            });
        };
        check_indices(&triangles, rest.len())?;
        **membrane = Membrane::new(
            rest,
            triangles,
            material.lame(),
            material.thickness,
            material.compression,
        )?;
        membrane.thin(&density_scale);
        *hinges = Hinges::new(
            rest,
            &membrane.triangles,
            &membrane.rest_area,
            &density_scale,
            material.rigidity(),
        );
        if self_collision.is_some() {
            *self_collision = Some(SelfCollision::new(&membrane.triangles));
        }
        self.surface = (0..rest.len() as u32).map(SurfacePoint::vertex).collect();
        self.surface_faces = membrane.triangles.clone();
        self.fill = fill;
        self.density_scale = density_scale;
        self.compute_mass(rest);
        self.pattern = None;
        Ok(())
    }

    /// The colliders the body meets (the world sets them each step: the
    /// ground, kinematic objects, rigid bodies where they are now).
    /// Their reactions start again from zero.
    pub fn set_colliders(&mut self, colliders: Vec<Collider>) {
        self.reactions = vec![Reaction::default(); colliders.len()];
        self.colliders = colliders;
    }

    /// What the body's contacts (pressure and friction) gave each collider
    /// over the steps since [`Deformable::set_colliders`], in its order:
    /// a movable collider (a rigid body) takes it back.
    pub fn reactions(&self) -> &[Reaction] {
        &self.reactions
    }

    /// The colliders the body meets.
    pub fn colliders(&self) -> &[Collider] {
        &self.colliders
    }

    /// The collision thickness: contact holds surface points this far out of
    /// colliders, m (zero for volumes; the sheet's thickness for sheets).
    pub fn thickness(&self) -> f64 {
        self.thickness
    }

    /// Sets the collision thickness, m.
    pub fn set_thickness(&mut self, thickness: f64) -> Result<(), SolidError> {
        if !(thickness.is_finite() && thickness >= 0.0) {
            return Err(SolidError::Parameter {
                parameter: "thickness",
                value: thickness,
                requirement: "the collision thickness must be zero or positive, in metres",
            });
        }
        self.thickness = thickness;
        Ok(())
    }

    /// The points that collide.
    pub fn surface_points(&self) -> &[SurfacePoint] {
        &self.surface
    }

    /// The surface as a triangle mesh: the surface points where they are now
    /// and the triangles over them (outward for a volume). The ids are stable
    /// while the mesh's topology does not change.
    pub fn surface(&self) -> (Vec<[f64; 3]>, &[[u32; 3]]) {
        (
            self.surface
                .iter()
                .map(|p| p.position(&self.positions).into())
                .collect(),
            &self.surface_faces,
        )
    }

    /// Sets the pressure of a surrounding fluid at the centroid of each face
    /// of a volume's surface ([`Deformable::surface`]), Pa, as the load of
    /// its next steps: it squeezes and dents the body and turns with it,
    /// with no net force or torque (the fluid's resultant acts on the
    /// vertices' velocities). Each face's cone from the centre of mass
    /// holds the pressure at its own centroid, three quarters of the way out
    /// (`crate::pressure_load`). An empty `pressure` takes the load off; a
    /// sheet takes none.
    pub fn set_surface_pressure(&mut self, pressure: Vec<f64>) -> Result<(), SolidError> {
        if !pressure.is_empty() && pressure.len() != self.surface_faces.len() {
            return Err(SolidError::Parameter {
                parameter: "surface pressure",
                value: pressure.len() as f64,
                requirement: "one pressure per surface face (value: the count given)",
            });
        }
        if let Some(&p) = pressure.iter().find(|p| !p.is_finite()) {
            return Err(SolidError::Parameter {
                parameter: "surface pressure",
                value: p,
                requirement: "every pressure must be finite",
            });
        }
        self.surface_pressure = crate::pressure_load::cone_pressures(
            &self.surface,
            &self.surface_faces,
            &self.mass,
            &self.positions,
            pressure,
        );
        Ok(())
    }

    /// The volume a volume's closed surface encloses where it is, m^3: the
    /// sum of the signed volumes of the tetrahedra from the origin to its
    /// faces (the divergence theorem).
    pub fn enclosed_volume(&self) -> f64 {
        let (points, faces) = self.surface();
        faces
            .iter()
            .map(|f| {
                let [a, b, c] = f.map(|v| Vector3::from(points[v as usize]));
                a.dot(&b.cross(&c)) / 6.0
            })
            .sum()
    }

    /// How many faces the surface has ([`Deformable::surface`]).
    pub fn surface_face_count(&self) -> usize {
        self.surface_faces.len()
    }

    /// Releases vertex `v` from its pin.
    pub fn unpin(&mut self, v: usize) {
        if self.is_pinned(v) {
            self.pinned[v] = false;
            self.targets.remove(&(v as u32));
            self.pattern = None;
        }
    }

    /// Sizes the per-vertex arrays to `count` vertices.
    pub(crate) fn resize(&mut self, count: usize) {
        self.positions.resize(count, [0.0; 3]);
        self.velocities.resize(count, [0.0; 3]);
        self.pinned.resize(count, false);
        self.mass.resize(count, 0.0);
        self.contact_mass.resize(count, 0.0);
    }

    /// Turns a sheet's self-collision on (the default) or off; a volume has
    /// none.
    pub fn set_self_collision(&mut self, on: bool) {
        if let Body::Sheet {
            membrane,
            self_collision,
            ..
        } = &mut self.body
        {
            *self_collision = on.then(|| SelfCollision::new(&membrane.triangles));
        }
    }

    /// Checks a cap on a sheet's Newton iterations (`set_newton_iterations`)
    /// on its own: from 1 to 100 iterations, or `None`.
    pub fn check_newton_iterations(iterations: Option<usize>) -> Result<(), SolidError> {
        match iterations {
            Some(n) if !(1..=MAX_NEWTON_ITERATIONS).contains(&n) => Err(SolidError::Parameter {
                parameter: "newton_iterations",
                value: n as f64,
                requirement: "a time step takes from 1 to 100 Newton iterations",
            }),
            _ => Ok(()),
        }
    }

    /// Caps the Newton iterations of each of a sheet's time steps at
    /// `iterations` (`None`, the default: each step is solved to its
    /// tolerance). A capped step is the truncated backward Euler of
    /// production cloth solvers (Baraff and Witkin 1998 take a single
    /// Newton step): much faster where the sheet folds over an obstacle,
    /// whose folds then fall differently. Its Newton iteration starts from
    /// where each vertex would fly freely, and a surface point that would
    /// end a step inside a collider goes back out where it came in. A
    /// volume's steps are always solved to their tolerance.
    pub fn set_newton_iterations(&mut self, iterations: Option<usize>) -> Result<(), SolidError> {
        Self::check_newton_iterations(iterations)?;
        if iterations.is_some() && matches!(self.body, Body::Volume { .. }) {
            return Err(SolidError::Parameter {
                parameter: "newton_iterations",
                value: iterations.unwrap_or_default() as f64,
                requirement: "only a sheet's time steps can be cut short; a volume's are \
                              solved to their tolerance",
            });
        }
        self.newton_iterations = iterations;
        Ok(())
    }

    /// The tetrahedra (empty for a sheet).
    pub fn elements(&self) -> &[[u32; 4]] {
        match &self.body {
            Body::Volume { tetrahedra, .. } => &tetrahedra.elements,
            Body::Sheet { .. } => &[],
        }
    }

    /// The triangles of a sheet (empty for a volume).
    pub fn triangles(&self) -> &[[u32; 3]] {
        match &self.body {
            Body::Volume { .. } => &[],
            Body::Sheet { membrane, .. } => &membrane.triangles,
        }
    }

    /// The fraction of each element (tetrahedron or triangle) that holds
    /// material, in their order (empty: all of every element).
    pub fn fill(&self) -> &[f64] {
        &self.fill
    }

    /// How dense each triangle of a sheet is relative to the cloth, in
    /// their order (empty: every one as the cloth; a burning sheet thins).
    pub fn density_scale(&self) -> &[f64] {
        &self.density_scale
    }

    /// Lumped vertex masses, kg.
    pub fn masses(&self) -> &[f64] {
        &self.mass
    }

    /// The pinned vertices.
    pub fn pinned(&self) -> Vec<usize> {
        (0..self.pinned.len()).filter(|&v| self.pinned[v]).collect()
    }

    /// Whether vertex `v` is held (pinned); false for a vertex that does not exist.
    pub fn is_pinned(&self, v: usize) -> bool {
        self.pinned.get(v).copied().unwrap_or(false)
    }

    /// Holds `vertices` where they are (their velocity is kept at zero).
    pub fn pin(&mut self, vertices: &[usize]) -> Result<(), SolidError> {
        let count = self.positions.len();
        if let Some(&vertex) = vertices.iter().find(|&&v| v >= count) {
            return Err(SolidError::Pin { vertex, count });
        }
        for &v in vertices {
            self.pinned[v] = true;
            self.velocities[v] = [0.0; 3];
        }
        self.pattern = None;
        Ok(())
    }

    /// Moves pinned vertex `v` to `target` over the next step (a scripted
    /// constraint: the vertex arrives there, at constant velocity).
    pub fn move_pinned(&mut self, v: usize, target: [f64; 3]) -> Result<(), SolidError> {
        if v >= self.positions.len() || !self.pinned[v] {
            return Err(SolidError::Pin {
                vertex: v,
                count: self.positions.len(),
            });
        }
        if target.iter().any(|c| !c.is_finite()) {
            return Err(SolidError::Parameter {
                parameter: "pin target",
                value: v as f64,
                requirement: "a pinned vertex's target must be finite (value: the vertex)",
            });
        }
        self.targets.insert(v as u32, target);
        Ok(())
    }

    /// Each vertex's inverse mass, zero for those that take no impulse
    /// (pinned, or massless), 1/kg.
    fn inverse_masses(&self) -> Vec<f64> {
        (0..self.mass.len())
            .map(|i| {
                if self.pinned[i] || self.mass[i] <= 0.0 {
                    0.0
                } else {
                    1.0 / self.mass[i]
                }
            })
            .collect()
    }

    /// The gap over which contacts switch on: half a sheet's thickness
    /// (volumes, with no thickness, have the sharp penalty), m.
    fn contact_smoothing(&self) -> f64 {
        match self.body {
            Body::Volume { .. } => 0.0,
            Body::Sheet { .. } => 0.5 * self.thickness,
        }
    }

    /// A typical element size, m.
    fn typical_length(&self) -> f64 {
        match &self.body {
            Body::Volume { tetrahedra, .. } => (6.0 * tetrahedra.typical_volume()).cbrt(),
            Body::Sheet { membrane, .. } => {
                let n = membrane.rest_area.len().max(1) as f64;
                (2.0 * membrane.rest_area.iter().sum::<f64>() / n).sqrt()
            }
        }
    }

    fn stiffness(&self) -> f64 {
        match &self.body {
            Body::Volume { material, .. } => material.youngs_modulus,
            Body::Sheet { material, .. } => material.youngs_modulus * material.thickness,
        }
    }

    fn damping(&self) -> (f64, f64) {
        match &self.body {
            Body::Volume { material, .. } => (material.mass_damping, material.stiffness_damping),
            Body::Sheet { material, .. } => (material.mass_damping, material.stiffness_damping),
        }
    }

    fn elastic_sets(&self) -> Vec<&dyn ElementSet> {
        match &self.body {
            Body::Volume { tetrahedra, .. } => vec![tetrahedra],
            Body::Sheet {
                membrane, hinges, ..
            } => vec![membrane.as_ref(), hinges],
        }
    }

    /// The elastic energy at positions `x`, J.
    pub fn elastic_energy(&self, x: &[[f64; 3]]) -> f64 {
        self.elastic_sets()
            .iter()
            .map(|set| (0..set.count()).map(|e| set.energy(e, x)).sum::<f64>())
            .sum()
    }

    /// Elastic forces at positions `x`, N per vertex.
    pub fn elastic_forces(&self, x: &[[f64; 3]]) -> Vec<[f64; 3]> {
        let mut out = vec![[0.0; 3]; x.len()];
        for set in self.elastic_sets() {
            for e in 0..set.count() {
                let s = set.stencil(e);
                let g = set.gradient(e, x);
                for k in 0..4 {
                    if s[k] != crate::elements::NONE {
                        for a in 0..3 {
                            out[s[k] as usize][a] -= g[k][a];
                        }
                    }
                }
            }
        }
        out
    }

    /// Which vertices the solve moves: neither pinned nor massless.
    fn free_vertices(&self) -> Vec<bool> {
        (0..self.positions.len())
            .map(|i| !self.pinned[i] && self.mass[i] > 0.0)
            .collect()
    }

    fn ensure_pattern(&mut self) -> Result<(), SolidError> {
        if self.pattern.is_none() {
            self.pattern = Some(Pattern::new(&self.free_vertices(), &self.elastic_sets())?);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::elements::ElementSet;

    fn one_tet() -> Tetrahedra {
        let rest = vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let material = Elastic {
            youngs_modulus: 100.0,
            poisson_ratio: 0.3,
            density: 1.0,
            mass_damping: 0.0,
            stiffness_damping: 0.0,
        };
        Tetrahedra::new(&rest, vec![[0, 1, 2, 3]], &material).expect("tet")
    }

    fn check_hessian(set: &dyn ElementSet, x: &[[f64; 3]], exact: bool, tolerance: f64) {
        let k = set.hessian(0, x, exact);
        let s = set.stencil(0);
        let h = 1e-6;
        for column in 0..12 {
            if s[column / 3] == crate::elements::NONE {
                continue;
            }
            let v = s[column / 3] as usize;
            let mut plus = x.to_vec();
            plus[v][column % 3] += h;
            let mut minus = x.to_vec();
            minus[v][column % 3] -= h;
            let (gp, gm) = (set.gradient(0, &plus), set.gradient(0, &minus));
            for row in 0..12 {
                if s[row / 3] == crate::elements::NONE {
                    continue;
                }
                let numeric = (gp[row / 3][row % 3] - gm[row / 3][row % 3]) / (2.0 * h);
                assert!(
                    (numeric - k[row][column]).abs() < tolerance * (1.0 + numeric.abs()),
                    "K[{row}][{column}] = {} but finite differences give {numeric}",
                    k[row][column]
                );
            }
            // The gradient is the derivative of the energy.
            let numeric = (set.energy(0, &plus) - set.energy(0, &minus)) / (2.0 * h);
            let g = set.gradient(0, x)[column / 3][column % 3];
            assert!(
                (numeric - g).abs() < 1e-5 * (1.0 + numeric.abs()),
                "gradient {g} but finite differences of the energy give {numeric}"
            );
        }
    }

    /// The element stiffness is the derivative of the element gradient.
    #[test]
    fn tetrahedron_hessian_matches_finite_differences() {
        let x = [
            [0.05, -0.02, 0.01],
            [1.1, 0.1, -0.05],
            [0.0, 0.9, 0.1],
            [0.1, 0.05, 1.2],
        ];
        check_hessian(&one_tet(), &x, true, 1e-4);
    }

    /// The membrane's exact Hessian (a stretched triangle, where the
    /// projection changes nothing) matches finite differences of its gradient.
    #[test]
    fn membrane_hessian_matches_finite_differences() {
        let rest = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.2, 0.9, 0.0]];
        let membrane =
            Membrane::new(&rest, vec![[0, 1, 2]], (10.0, 5.0), 0.01, 1.0).expect("triangle");
        let x = [[0.0, 0.0, 0.1], [1.3, 0.1, 0.0], [0.1, 1.2, 0.3]];
        check_hessian(&membrane, &x, true, 1e-4);
        check_hessian(&membrane, &x, false, 1e-4);
    }

    /// A triangle stretched one way and squeezed the other is wrinkled: its
    /// relaxed energy's Hessian matches finite differences and is positive
    /// semidefinite, and the energy is the uniaxial `Y e1^2 / 2` per area.
    #[test]
    fn a_wrinkled_membrane_has_the_uniaxial_energy_and_a_semidefinite_hessian() {
        let rest = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.2, 0.9, 0.0]];
        let (mu, lambda, thickness) = (10.0, 5.0, 0.01);
        let membrane =
            Membrane::new(&rest, vec![[0, 1, 2]], (mu, lambda), thickness, 0.0).expect("triangle");
        // Stretch 20% along x, squeeze 30% along y, then turn about z.
        let (c, s) = (0.6f64.cos(), 0.6f64.sin());
        let x: Vec<[f64; 3]> = rest
            .iter()
            .map(|p| {
                let (u, v) = (1.2 * p[0], 0.7 * p[1]);
                [c * u - s * v, s * u + c * v, 0.05 * p[0]]
            })
            .collect();
        check_hessian(&membrane, &x, true, 1e-4);
        let k = membrane.hessian(0, &x, true);
        let matrix = nalgebra::DMatrix::from_fn(9, 9, |r, c| k[r][c]);
        let smallest = matrix.symmetric_eigen().eigenvalues.min();
        assert!(smallest > -1e-9, "smallest eigenvalue {smallest}");
        // A uniaxial stretch along x with the sheet contracted across it.
        let stretched: Vec<[f64; 3]> = rest.iter().map(|p| [1.2 * p[0], 0.7 * p[1], 0.0]).collect();
        let e1 = 0.5 * (1.2f64 * 1.2 - 1.0);
        let modulus = 4.0 * mu * (mu + lambda) / (2.0 * mu + lambda) * thickness;
        let expected = 0.45 * 0.5 * modulus * e1 * e1;
        let energy = membrane.energy(0, &stretched);
        assert!((energy - expected).abs() < 1e-12, "{energy} {expected}");
        // Squeezed both ways it is slack.
        let slack: Vec<[f64; 3]> = rest.iter().map(|p| [0.9 * p[0], 0.8 * p[1], 0.0]).collect();
        assert_eq!(membrane.energy(0, &slack), 0.0);
    }
}
