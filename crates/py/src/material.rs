//! Material-space meshes for Python: red-green meshes built from shapes, their
//! embedded boundary, the matched tree and erosion.

use crate::errors::{SceneError, to_py};
use crate::world::{mesh_from_numpy, points_to_numpy};
use meltburn_levelset::material::{
    MaterialBody, MaterialError, MaterialParticles, Resolution, Seeding,
};
use meltburn_levelset::shapes::SignedDistance;
use meltburn_mesh::boundary::{extract, is_material, material_measure};
use meltburn_mesh::components::connected_components;
use meltburn_mesh::quality::{angle_range, check_conforming};
use meltburn_mesh::simplex::NONE;
use meltburn_sim::{ShapeSpec, build_shape};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Arc;

fn material_error(e: MaterialError) -> PyErr {
    match e {
        MaterialError::Lattice(_)
        | MaterialError::Parameter { .. }
        | MaterialError::TooLarge { .. }
        | MaterialError::Memory(_) => PyValueError::new_err(e.to_string()),
        MaterialError::Unbounded { .. } => SceneError::new_err(e.to_string()),
    }
}

enum Body {
    Two(Box<MaterialBody<2>>),
    Three(Box<MaterialBody<3>>),
}

/// A red-green mesh of a shape in material space, with its level set, embedded
/// boundary, matched tree and particles.
#[pyclass(module = "meltburn._core")]
pub struct MaterialMesh {
    body: Body,
}

macro_rules! with_body {
    ($self:expr, $b:ident => $e:expr) => {
        match &$self.body {
            Body::Two($b) => $e,
            Body::Three($b) => $e,
        }
    };
}

/// Compact numbering of the vertices in use: arena id to row.
fn rows<const D: usize>(body: &MaterialBody<D>) -> (Vec<u32>, Vec<u32>) {
    let mesh = body.mesh();
    let mut row = vec![NONE; mesh.vertex_capacity()];
    let ids: Vec<u32> = mesh.vertex_ids().collect();
    for (r, &v) in ids.iter().enumerate() {
        row[v as usize] = r as u32;
    }
    (ids, row)
}

fn element_rows<const D: usize>(body: &MaterialBody<D>, all: bool) -> Vec<usize> {
    let mesh = body.mesh();
    (0..mesh.elements().len())
        .filter(|&e| all || is_material::<D>(mesh.phi(), &mesh.elements()[e]))
        .collect()
}

fn shape_of<const D: usize>(
    spec: &str,
    meshes: &[meltburn_sim::TriangleMesh],
    at: &str,
) -> PyResult<Box<dyn SignedDistance<D>>> {
    let spec: ShapeSpec = serde_json::from_str(spec)
        .map_err(|e| PyValueError::new_err(format!("{at}: not a shape description: {e}")))?;
    build_shape::<D>(&spec, meshes, at).map_err(to_py)
}

fn build<const D: usize>(
    shape: &str,
    prescore: Option<&str>,
    meshes: &[meltburn_sim::TriangleMesh],
    resolution: Resolution,
) -> PyResult<MaterialBody<D>> {
    let solid = shape_of::<D>(shape, meshes, "shape")?;
    match prescore {
        None => MaterialBody::from_shape(solid.as_ref(), resolution),
        Some(p) => {
            let prescore: Arc<dyn SignedDistance<D>> =
                Arc::from(shape_of::<D>(p, meshes, "prescore")?);
            MaterialBody::from_shape_with_prescore(solid.as_ref(), resolution, prescore)
        }
    }
    .map_err(material_error)
}

fn flat_u32(py: Python<'_>, data: Vec<i64>, width: usize) -> PyResult<Bound<'_, PyAny>> {
    let n = data.len() / width.max(1);
    Ok(PyArray1::from_vec(py, data).reshape([n, width])?.into_any())
}

fn elements_array<'py, const D: usize>(
    py: Python<'py>,
    body: &MaterialBody<D>,
    all: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let (_, row) = rows(body);
    let mesh = body.mesh();
    let data: Vec<i64> = element_rows(body, all)
        .into_iter()
        .flat_map(|e| {
            let s = mesh.elements()[e];
            let row = &row;
            (0..=D).map(move |k| i64::from(row[s[k] as usize]))
        })
        .collect();
    flat_u32(py, data, D + 1)
}

fn erode_body<const D: usize>(
    py: Python<'_>,
    body: &mut MaterialBody<D>,
    speed: &Bound<'_, PyAny>,
    dt: f64,
) -> PyResult<Py<PyDict>> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(PyValueError::new_err(format!(
            "dt = {dt} must be a positive number of seconds"
        )));
    }
    let nodes = body.tree().node_count();
    let speeds: Vec<f64> = if let Ok(v) = speed.extract::<f64>() {
        vec![v; nodes]
    } else {
        let array: PyReadonlyArray1<'_, f64> = speed.extract().map_err(|_| {
            PyValueError::new_err(
                "speed is a number (m/s) or a float64 array with one value per tree node",
            )
        })?;
        let values = array.as_slice()?.to_vec();
        if values.len() != nodes {
            return Err(PyValueError::new_err(format!(
                "speed has {} values; the tree has {nodes} nodes",
                values.len()
            )));
        }
        values
    };
    if let Some(bad) = speeds.iter().find(|v| !v.is_finite() || **v < 0.0) {
        return Err(PyValueError::new_err(format!(
            "speed {bad} is invalid: erosion speeds are finite and non-negative (m/s)"
        )));
    }
    let erosion = py.detach(|| body.erode_at_nodes(&speeds, dt));
    let out = PyDict::new(py);
    out.set_item(
        "released_positions",
        points_to_numpy(py, &erosion.released.positions)?,
    )?;
    out.set_item(
        "released_radii",
        PyArray1::from_vec(py, erosion.released.radii),
    )?;
    out.set_item("born", erosion.remesh.born.len())?;
    out.set_item("freed", erosion.remesh.freed.len())?;
    Ok(out.unbind())
}

fn particles_dict<'py, const D: usize>(
    py: Python<'py>,
    p: &MaterialParticles<D>,
) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("positions", points_to_numpy(py, &p.positions)?)?;
    out.set_item("radii", PyArray1::from_vec(py, p.radii.clone()))?;
    Ok(out)
}

#[pymethods]
impl MaterialMesh {
    /// Meshes the shape described by `shape` (JSON) in `dimension` dimensions:
    /// a lattice of side `spacing` over its padded bounds, red refined `levels`
    /// times within `band` element spacings of the boundary (and of the
    /// `prescore` shape's boundary, when given).
    #[new]
    #[pyo3(signature = (shape, dimension, spacing, levels, band, prescore = None, meshes = Vec::new()))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        shape: &str,
        dimension: usize,
        spacing: f64,
        levels: u8,
        band: f64,
        prescore: Option<&str>,
        meshes: Vec<(PyReadonlyArray2<'_, f64>, PyReadonlyArray2<'_, i64>)>,
    ) -> PyResult<Self> {
        let meshes = meshes
            .iter()
            .enumerate()
            .map(|(i, (v, t))| mesh_from_numpy(i, v, t))
            .collect::<PyResult<Vec<_>>>()?;
        let resolution = Resolution {
            spacing,
            levels,
            band,
        };
        let body = py.detach(|| match dimension {
            2 => build::<2>(shape, prescore, &meshes, resolution).map(|b| Body::Two(Box::new(b))),
            3 => build::<3>(shape, prescore, &meshes, resolution).map(|b| Body::Three(Box::new(b))),
            n => Err(PyValueError::new_err(format!(
                "material meshes are 2D or 3D, not {n}D"
            ))),
        })?;
        Ok(Self { body })
    }

    /// 2 or 3.
    #[getter]
    fn dimension(&self) -> usize {
        match self.body {
            Body::Two(_) => 2,
            Body::Three(_) => 3,
        }
    }

    /// The lattice: origin, level-0 spacing, cells per axis and deepest level.
    fn lattice<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let out = PyDict::new(py);
        with_body!(self, b => {
            let l = b.mesh().lattice();
            out.set_item("origin", l.origin().to_vec())?;
            out.set_item("spacing", l.spacing())?;
            out.set_item("cells", l.cells().to_vec())?;
            out.set_item("levels", l.max_level())?;
        });
        Ok(out)
    }

    /// Material positions of the vertices in use, `(n, D)`.
    fn vertices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        with_body!(self, b => {
            let (ids, _) = rows(b);
            let points: Vec<_> = ids.iter().map(|&v| b.mesh().position(v)).collect();
            points_to_numpy(py, &points)
        })
    }

    /// The level set at the vertices, `(n,)`.
    fn phi<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        with_body!(self, b => {
            let (ids, _) = rows(b);
            PyArray1::from_vec(py, ids.iter().map(|&v| b.mesh().phi()[v as usize]).collect())
        })
    }

    /// The prescore level set at the vertices, if the mesh has one.
    fn prescore<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        with_body!(self, b => {
            let (ids, _) = rows(b);
            b.prescore().map(|p| PyArray1::from_vec(py, ids.iter().map(|&v| p[v as usize]).collect()))
        })
    }

    /// Element vertex rows, `(m, D + 1)`: the elements holding material, or all
    /// of them (the whole refined lattice) with `include_outside=True`.
    #[pyo3(signature = (include_outside = false))]
    fn elements<'py>(&self, py: Python<'py>, include_outside: bool) -> PyResult<Bound<'py, PyAny>> {
        with_body!(self, b => elements_array(py, b, include_outside))
    }

    /// The refinement level of each element (same order as `elements`).
    #[pyo3(signature = (include_outside = false))]
    fn levels<'py>(&self, py: Python<'py>, include_outside: bool) -> Bound<'py, PyArray1<u8>> {
        with_body!(self, b => PyArray1::from_vec(
            py,
            element_rows(b, include_outside).into_iter().map(|e| b.mesh().element_level(e)).collect(),
        ))
    }

    /// Whether each element is a green child (same order as `elements`).
    #[pyo3(signature = (include_outside = false))]
    fn green<'py>(&self, py: Python<'py>, include_outside: bool) -> Bound<'py, PyArray1<bool>> {
        with_body!(self, b => PyArray1::from_vec(
            py,
            element_rows(b, include_outside).into_iter().map(|e| b.mesh().element_is_green(e)).collect(),
        ))
    }

    /// The embedded boundary: points `(k, D)` and facets `(f, D)` (triangles
    /// outward in 3D, segments with the material on their left in 2D), plus
    /// for each point the two vertex rows of its edge and its place `t` on it.
    fn surface<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let out = PyDict::new(py);
        with_body!(self, b => {
            let mesh = b.mesh();
            let (_, row) = rows(b);
            let surface = extract(mesh);
            let positions: Vec<_> = (0..mesh.vertex_capacity() as u32).map(|v| mesh.position(v)).collect();
            out.set_item("points", points_to_numpy(py, &surface.positions(&positions))?)?;
            let d = surface.faces.first().map_or(0, |f| f.len()).max(2);
            let faces: Vec<i64> = surface.faces.iter().flat_map(|f| f.iter().map(|&v| i64::from(v))).collect();
            out.set_item("faces", flat_u32(py, faces, d)?)?;
            let ends: Vec<i64> = surface.vertices.iter().flat_map(|v| v.ends.map(|e| i64::from(row[e as usize]))).collect();
            out.set_item("ends", flat_u32(py, ends, 2)?)?;
            out.set_item("t", PyArray1::from_vec(py, surface.vertices.iter().map(|v| v.t).collect()))?;
        });
        Ok(out)
    }

    /// The area (2D) or volume (3D) of the material.
    fn measure(&self) -> f64 {
        with_body!(self, b => material_measure(b.mesh()))
    }

    /// The piece of each material element and the number of pieces.
    fn components<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyArray1<i64>>, usize)> {
        with_body!(self, b => {
            let (labels, count) = connected_components(b.mesh());
            let kept: Vec<i64> = element_rows(b, false).into_iter().map(|e| i64::from(labels[e])).collect();
            Ok((PyArray1::from_vec(py, kept), count))
        })
    }

    /// Mesh quality: smallest and largest (dihedral) angle in degrees, and
    /// whether the mesh conforms (no T-junctions, no gaps).
    fn quality<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let out = PyDict::new(py);
        with_body!(self, b => {
            let (lo, hi) = angle_range(b.mesh());
            out.set_item("min_angle", lo)?;
            out.set_item("max_angle", hi)?;
            out.set_item("conforming", check_conforming(b.mesh()).is_ok())?;
        });
        Ok(out)
    }

    /// The tree: node positions `(t, D)`, the vertex row at each node (-1 for
    /// nodes that are not vertices), leaf lower corners `(l, D)` and sides `(l,)`.
    fn tree<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let out = PyDict::new(py);
        with_body!(self, b => {
            let tree = b.tree();
            let (_, row) = rows(b);
            let nodes: Vec<_> = (0..tree.node_count()).map(|i| tree.node_position(i)).collect();
            out.set_item("nodes", points_to_numpy(py, &nodes)?)?;
            let vertex: Vec<i64> = (0..tree.node_count())
                .map(|i| match tree.mesh_vertex(i) {
                    NONE => -1,
                    v => i64::from(row[v as usize]),
                })
                .collect();
            out.set_item("vertex", PyArray1::from_vec(py, vertex))?;
            let lattice = tree.lattice();
            let lower: Vec<_> = tree.leaves().iter().map(|&(_, p)| lattice.position(p)).collect();
            out.set_item("leaf_lower", points_to_numpy(py, &lower)?)?;
            let unit = lattice.unit();
            out.set_item(
                "leaf_side",
                PyArray1::from_vec(py, tree.leaves().iter().map(|&(l, _)| tree.side(l) as f64 * unit).collect()),
            )?;
            out.set_item("phi", PyArray1::from_vec(py, b.tree_phi().to_vec()))?;
        });
        Ok(out)
    }

    /// Erodes the material for `dt` s at normal `speed` (m/s: a number, or one
    /// value per tree node), then remeshes; returns the particles released and
    /// how many vertices were created and freed.
    fn erode(&mut self, py: Python<'_>, speed: &Bound<'_, PyAny>, dt: f64) -> PyResult<Py<PyDict>> {
        match &mut self.body {
            Body::Two(b) => erode_body(py, b, speed, dt),
            Body::Three(b) => erode_body(py, b, speed, dt),
        }
    }

    /// Seeds particles inside the material within `depth` m of its boundary,
    /// `per_cell` per fluid cell of size `fluid_dx`, radii in [0.1, 0.5] dx.
    fn seed_particles(
        &mut self,
        py: Python<'_>,
        per_cell: f64,
        fluid_dx: f64,
        depth: f64,
        seed: u64,
    ) -> PyResult<()> {
        let seeding = Seeding {
            per_cell,
            fluid_dx,
            depth,
            seed,
        };
        match &mut self.body {
            Body::Two(b) => py.detach(|| b.seed_particles(seeding)),
            Body::Three(b) => py.detach(|| b.seed_particles(seeding)),
        }
        .map_err(material_error)
    }

    /// The particles still in the material: positions and radii.
    fn particles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        with_body!(self, b => particles_dict(py, b.particles()))
    }
}

/// The unrefined BCS (2D) or BCC (3D) lattice of `cells` squares (cubes) of side
/// `spacing` from `origin`: vertex positions `(n, D)` and simplices `(m, D + 1)`.
#[pyfunction]
pub fn lattice<'py>(
    py: Python<'py>,
    origin: Vec<f64>,
    spacing: f64,
    cells: Vec<usize>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    fn make<'py, const D: usize>(
        py: Python<'py>,
        origin: &[f64],
        spacing: f64,
        cells: &[usize],
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let lattice = meltburn_mesh::Lattice::<D>::new(
            std::array::from_fn(|a| origin[a]),
            spacing,
            std::array::from_fn(|a| cells[a]),
            0,
        )
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let (points, simplices) = lattice.simplices();
        let positions: Vec<[f64; D]> = points.iter().map(|&p| lattice.position(p)).collect();
        let flat: Vec<i64> = simplices
            .iter()
            .flat_map(|s| s[..=D].iter().map(|&v| i64::from(v)).collect::<Vec<_>>())
            .collect();
        Ok((points_to_numpy(py, &positions)?, flat_u32(py, flat, D + 1)?))
    }
    if origin.len() != cells.len() {
        return Err(PyValueError::new_err(
            "origin and cells need one entry per axis",
        ));
    }
    match origin.len() {
        2 => make::<2>(py, &origin, spacing, &cells),
        3 => make::<3>(py, &origin, spacing, &cells),
        n => Err(PyValueError::new_err(format!(
            "lattices are 2D or 3D, not {n}D"
        ))),
    }
}
