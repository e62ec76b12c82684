//! Shapes from their descriptions.

use crate::{SceneError, ShapeSpec};
use meltburn_levelset::shapes::{
    Aabb, Capsule, Cuboid, Cylinder, Difference, Intersection, Polygon, SignedDistance, Sphere,
    Torus, TriangleMeshShape, Union,
};
use std::sync::Arc;

/// A triangle mesh passed with a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct TriangleMesh {
    /// Vertex positions, m.
    pub vertices: Vec<[f64; 3]>,
    /// Vertex indices of each triangle, counter-clockwise seen from outside.
    pub triangles: Vec<[usize; 3]>,
}

/// Builds the shape `spec` in `D` dimensions; `at` names it in messages.
pub fn build_shape<const D: usize>(
    spec: &ShapeSpec,
    meshes: &[TriangleMesh],
    at: &str,
) -> Result<Box<dyn SignedDistance<D>>, SceneError> {
    let at_kind = format!("{at} ({})", spec.kind());
    let point = |name: &str, v: &[f64]| -> Result<[f64; D], SceneError> {
        <[f64; D]>::try_from(v).map_err(|_| {
            SceneError::invalid(
                &at_kind,
                format!(
                    "{name} has {} coordinates, the scene has {D} dimensions",
                    v.len()
                ),
            )
        })
    };
    let parameter =
        |e: meltburn_levelset::shapes::ParameterError| SceneError::invalid(&at_kind, e.to_string());
    let three_d = |what: &str| -> SceneError {
        SceneError::invalid(
            &at_kind,
            format!("{what} exist only in 3D scenes; this scene is {D}D"),
        )
    };
    let axis = |a: i64| -> usize { usize::try_from(a).unwrap_or(usize::MAX) };
    Ok(match spec {
        ShapeSpec::Sphere { center, radius } => {
            Box::new(Sphere::new(point("center", center)?, *radius).map_err(parameter)?)
        }
        ShapeSpec::Box { lower, upper } => Box::new(
            Cuboid::new(point("lower", lower)?, point("upper", upper)?).map_err(parameter)?,
        ),
        ShapeSpec::Capsule { a, b, radius } => {
            Box::new(Capsule::new(point("a", a)?, point("b", b)?, *radius).map_err(parameter)?)
        }
        ShapeSpec::Cylinder {
            center,
            radius,
            height,
            axis: a,
        } => {
            if D != 3 {
                return Err(three_d("cylinders"));
            }
            let c = point("center", center)?;
            embed(Box::new(
                Cylinder::new(std::array::from_fn(|i| c[i]), *radius, *height, axis(*a))
                    .map_err(parameter)?,
            ))
        }
        ShapeSpec::Torus {
            center,
            major_radius,
            minor_radius,
            axis: a,
        } => {
            if D != 3 {
                return Err(three_d("tori"));
            }
            let c = point("center", center)?;
            embed(Box::new(
                Torus::new(
                    std::array::from_fn(|i| c[i]),
                    *major_radius,
                    *minor_radius,
                    axis(*a),
                )
                .map_err(parameter)?,
            ))
        }
        ShapeSpec::Polygon { vertices } => {
            if D != 2 {
                return Err(SceneError::invalid(
                    &at_kind,
                    format!("polygons are 2D outlines; this scene is {D}D"),
                ));
            }
            let points = vertices
                .iter()
                .map(|v| {
                    <[f64; 2]>::try_from(v.as_slice()).map_err(|_| {
                        SceneError::invalid(
                            &at_kind,
                            format!("a vertex has {} coordinates, a polygon's have 2", v.len()),
                        )
                    })
                })
                .collect::<Result<Vec<_>, _>>()?;
            let polygon = Polygon::new(points).map_err(parameter)?;
            embed2(Box::new(polygon))
        }
        ShapeSpec::Mesh { mesh, name } => {
            if D != 3 {
                return Err(three_d("triangle meshes"));
            }
            let m = usize::try_from(*mesh)
                .ok()
                .and_then(|i| meshes.get(i))
                .ok_or_else(|| {
                    SceneError::invalid(
                        &at_kind,
                        format!(
                            "refers to mesh {mesh}, but {} meshes were given",
                            meshes.len()
                        ),
                    )
                })?;
            let shape = TriangleMeshShape::new(&m.vertices, &m.triangles).map_err(|e| {
                let source = name
                    .as_deref()
                    .map(|n| format!(" ({n})"))
                    .unwrap_or_default();
                SceneError::invalid(&at_kind, format!("the mesh{source} cannot be a solid: {e}"))
            })?;
            embed(Box::new(shape))
        }
        ShapeSpec::Union { shapes } | ShapeSpec::Intersection { shapes } => {
            let parts = shapes
                .iter()
                .enumerate()
                .map(|(i, s)| build_shape::<D>(s, meshes, &format!("{at}.shapes[{i}]")))
                .collect::<Result<Vec<_>, _>>()?;
            let empty = || SceneError::invalid(&at_kind, "needs at least one shape");
            if matches!(spec, ShapeSpec::Union { .. }) {
                Box::new(Union::new(parts).ok_or_else(empty)?)
            } else {
                Box::new(Intersection::new(parts).ok_or_else(empty)?)
            }
        }
        ShapeSpec::Difference { shape, minus } => Box::new(Difference::new(
            build_shape::<D>(shape, meshes, &format!("{at}.shape"))?,
            build_shape::<D>(minus, meshes, &format!("{at}.minus"))?,
        )),
    })
}

/// Shared ownership of a built shape.
pub(crate) fn shared<const D: usize>(
    shape: Box<dyn SignedDistance<D>>,
) -> Arc<dyn SignedDistance<D>> {
    Arc::from(shape)
}

/// An `E`-dimensional shape seen as a `D`-dimensional one; only built when
/// `D == E`.
#[derive(Debug)]
struct Embedded<const E: usize, const D: usize>(Box<dyn SignedDistance<E>>);

fn embed<const D: usize>(shape: Box<dyn SignedDistance<3>>) -> Box<dyn SignedDistance<D>> {
    assert_eq!(D, 3, "3D shapes are only embedded in 3D scenes");
    Box::new(Embedded::<3, D>(shape))
}

fn embed2<const D: usize>(shape: Box<dyn SignedDistance<2>>) -> Box<dyn SignedDistance<D>> {
    assert_eq!(D, 2, "2D outlines are only embedded in 2D scenes");
    Box::new(Embedded::<2, D>(shape))
}

impl<const E: usize, const D: usize> SignedDistance<D> for Embedded<E, D> {
    fn signed_distance(&self, p: [f64; D]) -> f64 {
        self.0.signed_distance(std::array::from_fn(|i| p[i]))
    }

    fn bounds(&self) -> Aabb<D> {
        let b = self.0.bounds();
        Aabb {
            min: std::array::from_fn(|i| b.min[i]),
            max: std::array::from_fn(|i| b.max[i]),
        }
    }

    fn contains(&self, p: [f64; D]) -> bool {
        self.0.contains(std::array::from_fn(|i| p[i]))
    }
}
