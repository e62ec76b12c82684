//! Deformable bodies on a material-space red-green mesh (Losasso et al. 2006,
//! sections III and IV): the elements holding material are simulated, with the
//! lattice positions as the rest shape, and the body follows the mesh as it is
//! refined, coarsened or eroded.
//!
//! Vertex data are indexed by the mesh's own (stable) vertex ids. Every vertex
//! remeshing creates is the midpoint of an edge in material space, so its world
//! position and velocity are the means of the edge's ends: exact for any affine
//! motion of the edge. Vertices no material element uses carry no mass; the
//! others share the mass of the material alone, the part of each element
//! where the level set is negative, so a body weighs what its embedded
//! surface encloses, however coarse the elements around it.
//! Collision uses the embedded boundary: its vertices lie on mesh edges.

use crate::{Deformable, Elastic, SolidError, SurfacePoint};
use meltburn_mesh::boundary::{extract, material_elements, negative_fraction};
use meltburn_mesh::{RedGreenMesh, Remesh};

fn rest_positions(mesh: &RedGreenMesh<3>) -> Vec<[f64; 3]> {
    (0..mesh.vertex_capacity() as u32)
        .map(|v| mesh.position(v))
        .collect()
}

fn simulated_elements(mesh: &RedGreenMesh<3>) -> Vec<[u32; 4]> {
    material_elements(mesh)
        .into_iter()
        .map(|e| mesh.elements()[e as usize])
        .collect()
}

/// The simulated elements and the fraction of each inside the material
/// (where the level set, linear in the element, is negative).
fn simulated_elements_and_fill(mesh: &RedGreenMesh<3>) -> (Vec<[u32; 4]>, Vec<f64>) {
    let phi = mesh.phi();
    let elements = simulated_elements(mesh);
    let fill = elements
        .iter()
        .map(|s| negative_fraction::<3>(&s.map(|v| phi[v as usize])))
        .collect();
    (elements, fill)
}

/// The embedded boundary's vertices as collision points, and its triangles.
fn embedded_surface(mesh: &RedGreenMesh<3>) -> (Vec<SurfacePoint>, Vec<[u32; 3]>) {
    let boundary = extract(mesh);
    (
        boundary
            .vertices
            .iter()
            .map(|v| SurfacePoint::on_edge(v.ends[0], v.ends[1], v.t))
            .collect(),
        boundary.faces,
    )
}

impl Deformable {
    /// The body of the material of `mesh`, at rest in its material shape.
    pub fn from_material(mesh: &RedGreenMesh<3>, material: Elastic) -> Result<Self, SolidError> {
        let rest = rest_positions(mesh);
        let mut body = Self::new(rest.clone(), simulated_elements(mesh), material)?;
        body.set_elements(
            &rest,
            simulated_elements_and_fill(mesh),
            embedded_surface(mesh),
        )?;
        Ok(body)
    }

    /// Takes `mesh` as it now is, every vertex id of it (a melting body
    /// restored from a checkpoint): the per-vertex arrays get one entry per
    /// id, and the elements holding material, their masses and the
    /// collision surface are taken afresh. Positions and velocities are the
    /// caller's to set.
    pub fn rebuild_on(&mut self, mesh: &RedGreenMesh<3>) -> Result<(), SolidError> {
        self.resize(mesh.vertex_capacity());
        self.set_elements(
            &rest_positions(mesh),
            simulated_elements_and_fill(mesh),
            embedded_surface(mesh),
        )
    }

    /// Sizes the per-vertex arrays to `count` ids and follows `remesh`: each
    /// new vertex, in creation order (so new ends come first), takes the mean
    /// position and velocity of the edge it bisects, free; each freed vertex
    /// stops, unpinned.
    pub(crate) fn follow_vertices(&mut self, count: usize, remesh: &Remesh) {
        self.resize(count);
        for &(v, [a, b]) in &remesh.born {
            let (v, a, b) = (v as usize, a as usize, b as usize);
            self.positions[v] =
                std::array::from_fn(|d| 0.5 * (self.positions[a][d] + self.positions[b][d]));
            self.velocities[v] =
                std::array::from_fn(|d| 0.5 * (self.velocities[a][d] + self.velocities[b][d]));
            self.unpin(v);
        }
        for &v in &remesh.freed {
            self.velocities[v as usize] = [0.0; 3];
            self.unpin(v as usize);
        }
    }

    /// Follows `mesh` after it changed by `remesh`: new vertices take the mean
    /// position and velocity of the edge they bisect (in creation order, so new
    /// ends come first), and the elements holding material are taken afresh.
    /// Everything already simulated at vertices that remain is kept.
    pub fn follow_remesh(
        &mut self,
        mesh: &RedGreenMesh<3>,
        remesh: &Remesh,
    ) -> Result<(), SolidError> {
        self.follow_vertices(mesh.vertex_capacity(), remesh);
        self.set_elements(
            &rest_positions(mesh),
            simulated_elements_and_fill(mesh),
            embedded_surface(mesh),
        )
    }
}
