//! A solid's material space: its red-green mesh with the embedded boundary, the
//! matched tree, and the erosion step that moves the boundary and remeshes.

use super::{MaterialParticles, MaterialTree, Seeding, erode, reinitialize};
use crate::shapes::SignedDistance;
use meltburn_mesh::snapshot::{Reader, Writer};
use meltburn_mesh::{
    Candidate, Lattice, MeshError, NewValues, RedGreenMesh, Remesh, inside_boundary,
};
use std::sync::Arc;
use thiserror::Error;

/// Why a material body cannot be built.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum MaterialError {
    /// A parameter is out of range.
    #[error("{parameter} = {value} is invalid: {requirement}")]
    Parameter {
        /// Its name.
        parameter: &'static str,
        /// The value given.
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
    /// The shape has no finite bounding box.
    #[error(
        "the shape has no finite bounding box (min {min:?}, max {max:?}); material needs a bounded shape"
    )]
    Unbounded {
        /// Its lower corner.
        min: Vec<f64>,
        /// Its upper corner.
        max: Vec<f64>,
    },
    /// The mesh would be too large to hold.
    #[error(
        "meshing would make about {estimate:.2e} elements (the lattice alone has {roots:.2e}), \
         more than the {limit:.0e} this build handles: use a larger spacing or fewer levels"
    )]
    TooLarge {
        /// Elements estimated.
        estimate: f64,
        /// Elements of the unrefined lattice.
        roots: f64,
        /// The most allowed.
        limit: f64,
    },
    /// The lattice cannot be built.
    #[error(transparent)]
    Lattice(#[from] MeshError),
    /// What was asked would not fit in memory; the message gives the estimate.
    #[error("{0}")]
    Memory(String),
}

/// How finely a body's material space is meshed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Resolution {
    /// The side of a level-0 lattice square (cube), metres.
    pub spacing: f64,
    /// Red refinement levels toward the boundary: the finest side is
    /// `spacing / 2^levels`.
    pub levels: u8,
    /// Elements holding material within this many of their own spacings of
    /// the boundary are refined.
    pub band: f64,
}

impl Resolution {
    fn validate(&self) -> Result<(), MaterialError> {
        if !(self.spacing.is_finite() && self.spacing > 0.0) {
            return Err(MaterialError::Parameter {
                parameter: "spacing",
                value: self.spacing,
                requirement: "a positive finite length",
            });
        }
        if !(self.band.is_finite() && self.band >= 0.0) {
            return Err(MaterialError::Parameter {
                parameter: "band",
                value: self.band,
                requirement: "a non-negative number of element spacings",
            });
        }
        Ok(())
    }
}

/// A body in material space.
#[derive(Clone, Debug)]
pub struct MaterialBody<const D: usize> {
    mesh: RedGreenMesh<D>,
    tree: MaterialTree<D>,
    resolution: Resolution,
    particles: MaterialParticles<D>,
    prescore: Option<Prescore<D>>,
    tree_phi: Vec<f64>,
}

/// A second level set carried on the vertices, exact at every vertex: for
/// shells, the prescore that marks which parts of the sheet can burn (Losasso et
/// al. 2006, section VII).
#[derive(Clone, Debug)]
struct Prescore<const D: usize> {
    shape: Arc<dyn SignedDistance<D>>,
    values: Vec<f64>,
}

impl<const D: usize> Prescore<D> {
    fn update(&mut self, mesh: &RedGreenMesh<D>, remesh: &Remesh) {
        self.values.resize(mesh.vertex_capacity(), 0.0);
        for &(v, _) in &remesh.born {
            self.values[v as usize] = self.shape.signed_distance(mesh.position(v));
        }
    }
}

/// What one erosion step changed.
#[derive(Clone, Debug, Default)]
pub struct Erosion<const D: usize> {
    /// Vertices created and released by remeshing.
    pub remesh: Remesh,
    /// Particles the boundary passed by their radius, embedded in the remeshed
    /// mesh (apply `remesh` to the vertex data, then interpolate their world
    /// state).
    pub released: MaterialParticles<D>,
}

impl<const D: usize> MaterialBody<D> {
    /// Meshes `shape`: a lattice over its bounding box padded by one lattice
    /// square (so that in 3D the boundary stays clear of the outer pyramids the
    /// BCC lattice leaves uncovered), refined toward the boundary, with the signed
    /// distance on every vertex.
    pub fn from_shape(
        shape: &dyn SignedDistance<D>,
        resolution: Resolution,
    ) -> Result<Self, MaterialError> {
        Self::build(shape, resolution, None)
    }

    /// As [`Self::from_shape`], carrying also the level set `prescore` on the
    /// vertices, with the mesh refined toward its zero isocontour as toward the
    /// boundary.
    pub fn from_shape_with_prescore(
        shape: &dyn SignedDistance<D>,
        resolution: Resolution,
        prescore: Arc<dyn SignedDistance<D>>,
    ) -> Result<Self, MaterialError> {
        Self::build(shape, resolution, Some(prescore))
    }

    fn build(
        shape: &dyn SignedDistance<D>,
        resolution: Resolution,
        prescore: Option<Arc<dyn SignedDistance<D>>>,
    ) -> Result<Self, MaterialError> {
        resolution.validate()?;
        let bounds = shape.bounds();
        if (0..D).any(|a| !(bounds.min[a].is_finite() && bounds.max[a].is_finite())) {
            return Err(MaterialError::Unbounded {
                min: bounds.min.to_vec(),
                max: bounds.max.to_vec(),
            });
        }
        let h = resolution.spacing;
        let origin: [f64; D] = std::array::from_fn(|a| bounds.min[a] - h);
        let cells: [usize; D] = std::array::from_fn(|a| {
            ((bounds.max[a] - bounds.min[a]) / h).ceil().max(0.0) as usize + 2
        });
        let lattice = Lattice::new(origin, h, cells, resolution.levels)?;
        estimate_size(&bounds, &cells, resolution)?;
        let phi = |x: [f64; D]| shape.signed_distance(x);
        let mut mesh = RedGreenMesh::new(lattice, &phi);
        let mut prescore = prescore.map(|shape| Prescore {
            values: (0..mesh.vertex_capacity() as u32)
                .map(|v| shape.signed_distance(mesh.position(v)))
                .collect(),
            shape,
        });
        let refine = refinement(resolution.band, prescore.as_ref().map(|p| p.shape.clone()));
        let remesh = mesh.adapt(&refine, NewValues::Exact(&phi));
        if let Some(p) = &mut prescore {
            p.update(&mesh, &remesh);
        }
        let tree = MaterialTree::new(&mesh);
        // The shape is known exactly at every tree node, not only at vertices.
        let tree_phi = (0..tree.node_count())
            .map(|i| shape.signed_distance(tree.node_position(i)))
            .collect();
        Ok(Self {
            mesh,
            tree,
            resolution,
            particles: MaterialParticles::default(),
            prescore,
            tree_phi,
        })
    }

    /// The prescore level set on the vertices, by vertex id, if the body has one.
    pub fn prescore(&self) -> Option<&[f64]> {
        self.prescore.as_ref().map(|p| p.values.as_slice())
    }

    /// The red-green mesh with the level set on its vertices.
    pub fn mesh(&self) -> &RedGreenMesh<D> {
        &self.mesh
    }

    /// The tree matched to the mesh.
    pub fn tree(&self) -> &MaterialTree<D> {
        &self.tree
    }

    /// The meshing resolution.
    pub fn resolution(&self) -> Resolution {
        self.resolution
    }

    /// The particles still in the material.
    pub fn particles(&self) -> &MaterialParticles<D> {
        &self.particles
    }

    /// Seeds particles in the material near its boundary (replacing any).
    ///
    /// Refuses a `per_cell` outside (0, 512], a `fluid_dx` or `depth` that is
    /// not a positive length, and a seeding whose particles (at most
    /// `per_cell` for each fluid cell of the material) would not fit in memory.
    pub fn seed_particles(&mut self, seeding: Seeding) -> Result<(), MaterialError> {
        let positive = |parameter, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(MaterialError::Parameter {
                    parameter,
                    value,
                    requirement: "a positive finite number",
                })
            }
        };
        positive("per_cell", seeding.per_cell)?;
        positive("fluid_dx", seeding.fluid_dx)?;
        positive("depth", seeding.depth)?;
        if seeding.per_cell > MAX_PARTICLES_PER_CELL {
            return Err(MaterialError::Parameter {
                parameter: "per_cell",
                value: seeding.per_cell,
                requirement: "at most 512 particles per fluid cell",
            });
        }
        let cells =
            meltburn_mesh::boundary::material_measure(&self.mesh) / seeding.fluid_dx.powi(D as i32);
        let bytes = cells * seeding.per_cell * (8 * D + 16) as f64;
        meltburn_mesh::memory::ensure_fits(
            || {
                format!(
                    "seeding {} particles in each of {cells:.3e} fluid cells of material",
                    seeding.per_cell
                )
            },
            bytes,
        )
        .map_err(|e| MaterialError::Memory(format!("{e}: seed fewer per cell")))?;
        self.particles = MaterialParticles::seed(&self.mesh, &self.tree, &self.tree_phi, seeding);
        Ok(())
    }

    /// Removes and returns every particle still in the material, embedded in
    /// the current mesh (a body melted away releases what is left).
    pub fn release_all(&mut self) -> MaterialParticles<D> {
        std::mem::take(&mut self.particles)
    }

    /// The level set on the tree nodes; at mesh vertices, the same values as
    /// the mesh's.
    pub fn tree_phi(&self) -> &[f64] {
        &self.tree_phi
    }

    /// Erodes the material for `dt` seconds at the normal speed `speed(x)` (m/s,
    /// at material position `x`; negative values count as zero), on the tree:
    /// motion in the normal direction, reinitialisation in a band of three cells,
    /// copy back onto the vertices, red-green refinement toward the new boundary
    /// with new vertices sampled from the tree, a new matched tree that keeps the
    /// values of the nodes it shares with the old one, and the release of the
    /// particles the new level set passes by their radius.
    pub fn erode(&mut self, speed: &(dyn Fn([f64; D]) -> f64 + Sync), dt: f64) -> Erosion<D> {
        let speeds: Vec<f64> = (0..self.tree.node_count())
            .map(|i| speed(self.tree.node_position(i)))
            .collect();
        self.erode_at_nodes(&speeds, dt)
    }

    /// [`Self::erode`] with the speed given at every tree node (m/s), as melting
    /// computes it from the temperature.
    pub fn erode_at_nodes(&mut self, speeds: &[f64], dt: f64) -> Erosion<D> {
        assert_eq!(
            speeds.len(),
            self.tree.node_count(),
            "one speed per tree node"
        );
        let mut phi = std::mem::take(&mut self.tree_phi);
        erode(&self.tree, &mut phi, speeds, dt);
        reinitialize(&self.tree, &mut phi, 3);
        self.tree.to_mesh(&phi, self.mesh.phi_mut());
        let tree = &self.tree;
        let sample = |x: [f64; D]| tree.sample(&phi, x);
        let refine = refinement(
            self.resolution.band,
            self.prescore.as_ref().map(|p| p.shape.clone()),
        );
        let remesh = self.mesh.adapt(&refine, NewValues::Exact(&sample));
        if let Some(p) = &mut self.prescore {
            p.update(&self.mesh, &remesh);
        }
        // Tree values carry over where the new tree has the same nodes: mesh
        // elements interpolate a convex level set from above, which would
        // otherwise bias every step near the boundary. The old tree goes before the new one is
        // built: one tree in memory.
        // Near the boundary, where the level set equations need it.
        let kept = self.tree.keep(&phi, &|value, h| value.abs() < 4.0 * h);
        drop(phi);
        self.tree = MaterialTree::default();
        self.tree = MaterialTree::new(&self.mesh);
        self.tree_phi = self.tree.from_kept(&kept, self.mesh.phi());
        drop(kept);
        if !self.particles.is_empty() {
            self.particles.embed(&self.mesh);
        }
        let released = self.particles.release(self.mesh.phi());
        Erosion { remesh, released }
    }
}

impl<const D: usize> MaterialBody<D> {
    /// The evolving part of the body as bytes (its mesh with the level set,
    /// the tree's level set, the particles), for [`MaterialBody::restore`].
    pub fn snapshot(&self) -> Vec<u8> {
        let mesh = self.mesh.snapshot();
        let mut w = Writer::default();
        w.bytes(&mesh);
        w.list(&self.tree_phi, |w, v| w.word(v.to_bits()));
        let p = &self.particles;
        w.list(&p.positions, |w, x| {
            x.iter().for_each(|c| w.word(c.to_bits()))
        });
        w.list(&p.radii, |w, r| w.word(r.to_bits()));
        w.list(&p.vertices, |w, e| {
            e.iter().for_each(|&v| w.word(u64::from(v)))
        });
        w.list(&p.weights, |w, e| {
            e.iter().for_each(|c| w.word(c.to_bits()))
        });
        w.0
    }

    /// Continues from a [`MaterialBody::snapshot`] of this body (built from
    /// the same shape and resolution); refuses bytes that do not fit it.
    pub fn restore(&mut self, bytes: &[u8]) -> Result<(), MaterialError> {
        let mut r = Reader::new(bytes);
        let float = |r: &mut Reader| Ok(f64::from_bits(r.word()?));
        let mesh = RedGreenMesh::from_snapshot(self.mesh.lattice().clone(), r.bytes()?)?;
        let tree = MaterialTree::new(&mesh);
        let tree_phi = r.list(float)?;
        let n = mesh.vertex_capacity();
        let positions = r.list(|r| {
            let mut x = [0.0; D];
            for c in &mut x {
                *c = float(r)?;
            }
            Ok(x)
        })?;
        let radii = r.list(float)?;
        let vertices = r.list(|r| {
            let mut e = [0u32; 4];
            for v in &mut e {
                *v = r.id(n, "a particle's vertex")?;
            }
            Ok(e)
        })?;
        let weights = r.list(|r| {
            let mut e = [0.0; 4];
            for c in &mut e {
                *c = float(r)?;
            }
            Ok(e)
        })?;
        let count = positions.len();
        let fits = r.at_end()
            && tree_phi.len() == tree.node_count()
            && [radii.len(), vertices.len(), weights.len()] == [count; 3]
            && vertices
                .iter()
                .all(|e| e[..=D].iter().all(|&v| (v as usize) < n));
        if !fits {
            return Err(MeshError::Snapshot(
                "its level set or particles do not fit its mesh".into(),
            )
            .into());
        }
        if let Some(p) = &mut self.prescore {
            p.values = (0..n as u32)
                .map(|v| p.shape.signed_distance(mesh.position(v)))
                .collect();
        }
        self.mesh = mesh;
        self.tree = tree;
        self.tree_phi = tree_phi;
        self.particles = MaterialParticles {
            positions,
            radii,
            vertices,
            weights,
        };
        Ok(())
    }
}

/// The most particles a fluid cell's worth of material may be seeded with.
const MAX_PARTICLES_PER_CELL: f64 = 512.0;

/// The most elements a body may have: about 2 GB of mesh and tree.
const MAX_ELEMENTS: f64 = 2e7;

/// Refuses a mesh that would not fit: the lattice's own elements plus those of
/// a refined band around the bounding box's boundary (an upper estimate for a
/// convex shape: each finer level doubles its elements per unit of boundary
/// in 2D and quadruples them in 3D).
fn estimate_size<const D: usize>(
    bounds: &crate::shapes::Aabb<D>,
    cells: &[usize; D],
    resolution: Resolution,
) -> Result<(), MaterialError> {
    let per_cell = if D == 3 { 12.0 } else { 4.0 };
    let roots = per_cell * cells.iter().map(|&c| c as f64).product::<f64>();
    let size: [f64; D] = std::array::from_fn(|a| bounds.max[a] - bounds.min[a]);
    let boundary = if D == 3 {
        2.0 * (size[0] * size[1] + size[1] * size[2] + size[2] * size[0])
    } else {
        2.0 * (size[0] + size[1])
    };
    let finest = resolution.spacing / f64::from(1u32 << resolution.levels.min(30));
    let band = 2.0 * resolution.band + 1.0;
    let refined = per_cell * boundary / finest.powi(D as i32 - 1) * band * 2.0;
    let estimate = roots + if resolution.levels > 0 { refined } else { 0.0 };
    if estimate > MAX_ELEMENTS || roots > MAX_ELEMENTS {
        return Err(MaterialError::TooLarge {
            estimate,
            roots,
            limit: MAX_ELEMENTS,
        });
    }
    Ok(())
}

/// Refinement of the material within `band` element spacings of the boundary,
/// and near the prescore's zero isocontour when there is one.
fn refinement<const D: usize>(
    band: f64,
    prescore: Option<Arc<dyn SignedDistance<D>>>,
) -> impl Fn(&Candidate<D>) -> bool + Sync {
    let near = inside_boundary::<D>(band);
    move |c: &Candidate<D>| {
        near(c)
            || prescore.as_ref().is_some_and(|shape| {
                let values: Vec<f64> = c.positions[..=D]
                    .iter()
                    .map(|&x| shape.signed_distance(x))
                    .collect();
                let low = values.iter().copied().fold(f64::INFINITY, f64::min);
                let high = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                low <= band * c.spacing && high >= -band * c.spacing
            })
    }
}
