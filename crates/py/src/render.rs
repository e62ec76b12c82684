//! Preview rendering, for Python.

use crate::conv::from_numpy;
use meltburn_levelset::Grid;
use meltburn_render::{Camera, Flame, Lighting, Volume, render};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A fire's `(temperature, fuel level set or None)` from Python.
type FlameArrays<'py> = (Bound<'py, PyAny>, Option<Bound<'py, PyAny>>);

fn triple(name: &str, v: Vec<f64>) -> PyResult<[f64; 3]> {
    <[f64; 3]>::try_from(v.as_slice()).map_err(|_| {
        PyValueError::new_err(format!("{name} must have three entries, got {}", v.len()))
    })
}

/// Renders smoke `density` (and obstacles given by their signed distance
/// `obstacle_distance`, a liquid by its level set, droplets, and a fire's glow
/// given as `(temperature, fuel level set or None)`, as bright as a
/// blackbody at its temperature against one at `flame_temperature`, K) on
/// the grid with lower corner `lower` and cell size `dx`, seen from `eye`
/// looking at `target`, as an sRGB image of shape (height, width, 3), uint8,
/// its radiance scaled by `2^exposure` before the tone map; smoke scatters
/// `smoke_albedo` of the light it stops. The key light shines at `key_light`
/// times its full strength; a fire's own glow lights the smoke, the floor
/// and the solids around it.
#[pyfunction]
#[pyo3(signature = (density, lower, dx, eye, target, width, height, obstacle_distance = None, liquid_distance = None, droplets = None, flame = None, surfaces = Vec::new(), vertical_fov = 35.0, extinction = 15.0, to_light = vec![-0.5, 1.0, 0.6], flame_temperature = 2000.0, exposure = 0.0, smoke_albedo = 0.85, key_light = 1.0))]
#[allow(clippy::too_many_arguments)]
pub fn render_volume<'py>(
    py: Python<'py>,
    density: &Bound<'py, PyAny>,
    lower: Vec<f64>,
    dx: f64,
    eye: Vec<f64>,
    target: Vec<f64>,
    width: usize,
    height: usize,
    obstacle_distance: Option<&Bound<'py, PyAny>>,
    liquid_distance: Option<&Bound<'py, PyAny>>,
    droplets: Option<(Bound<'py, PyAny>, Bound<'py, PyAny>)>,
    flame: Option<FlameArrays<'py>>,
    surfaces: Vec<(
        numpy::PyReadonlyArray2<'py, f64>,
        numpy::PyReadonlyArray2<'py, i64>,
        Vec<f64>,
    )>,
    vertical_fov: f64,
    extinction: f64,
    to_light: Vec<f64>,
    flame_temperature: f64,
    exposure: f64,
    smoke_albedo: f64,
    key_light: f64,
) -> PyResult<Bound<'py, numpy::PyArrayDyn<u8>>> {
    let view: PyReadonlyArrayDyn<'_, f32> = density
        .extract()
        .map_err(|_| PyValueError::new_err("density must be a 3D float32 numpy array"))?;
    let shape: [usize; 3] = view.shape().try_into().map_err(|_| {
        PyValueError::new_err(format!("density must be 3D, got shape {:?}", view.shape()))
    })?;
    let grid = Grid::with_spacing(triple("lower", lower)?, dx, shape)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let density = from_numpy::<f32, 3>(density, "density", shape)?;
    let solid = obstacle_distance
        .map(|d| from_numpy::<f32, 3>(d, "obstacle_distance", shape))
        .transpose()?;
    let mut liquid = liquid_distance
        .map(|d| from_numpy::<f32, 3>(d, "liquid_distance", shape))
        .transpose()?;
    if let Some((positions, radii)) = droplets {
        let centres: numpy::PyReadonlyArray2<'_, f64> = positions.extract().map_err(|_| {
            PyValueError::new_err("droplet positions must be an (n, 3) float64 array")
        })?;
        let radii: numpy::PyReadonlyArray1<'_, f32> = radii
            .extract()
            .map_err(|_| PyValueError::new_err("droplet radii must be a float32 array"))?;
        let centres: Vec<[f64; 3]> = centres
            .as_array()
            .outer_iter()
            .map(|r| [r[0], r[1], r[2]])
            .collect();
        let radii: Vec<f32> = radii.as_array().iter().copied().collect();
        let field = liquid.get_or_insert_with(|| meltburn_levelset::Array::new(shape, f32::MAX));
        meltburn_render::splat_spheres(field, &grid, &centres, &radii, 0.6 * dx);
    }
    let flame = flame
        .map(|(temperature, fuel)| {
            Ok::<_, PyErr>((
                from_numpy::<f32, 3>(&temperature, "flame temperature", shape)?,
                fuel.map(|f| from_numpy::<f32, 3>(&f, "fuel level set", shape))
                    .transpose()?,
            ))
        })
        .transpose()?;
    let mut meshes = meltburn_render::Surfaces::default();
    for (k, (vertices, triangles, color)) in surfaces.iter().enumerate() {
        let mesh = crate::world::mesh_from_numpy(k, vertices, triangles)?;
        let color = triple("surface colour", color.clone())?;
        let triangles: Vec<[u32; 3]> = mesh.triangles.iter().map(|t| t.map(|v| v as u32)).collect();
        meshes.add(&mesh.vertices, &triangles, color);
    }
    if width == 0 || height == 0 {
        return Err(PyValueError::new_err(format!(
            "the image must have pixels, got {width} x {height}"
        )));
    }
    if !(extinction.is_finite() && extinction >= 0.0) {
        return Err(PyValueError::new_err(format!(
            "extinction must be zero or positive, got {extinction}"
        )));
    }
    if !(flame_temperature.is_finite() && flame_temperature > 0.0) {
        return Err(PyValueError::new_err(format!(
            "flame_temperature must be a positive temperature in kelvin, got {flame_temperature}"
        )));
    }
    if !(0.0..=1.0).contains(&smoke_albedo) {
        return Err(PyValueError::new_err(format!(
            "smoke_albedo must be from 0 to 1 (the share of light smoke scatters), got {smoke_albedo}"
        )));
    }
    if !(-10.0..=10.0).contains(&exposure) {
        return Err(PyValueError::new_err(format!(
            "exposure must be a number of stops from -10 to 10, got {exposure}"
        )));
    }
    if !(0.0..=1.0).contains(&key_light) {
        return Err(PyValueError::new_err(format!(
            "key_light must be from 0 to 1 (the share of the key light's full strength), got {key_light}"
        )));
    }
    let camera = Camera {
        eye: triple("eye", eye)?.into(),
        target: triple("target", target)?.into(),
        up: nalgebra::Vector3::y(),
        vertical_fov,
        width,
        height,
    };
    let lighting = Lighting {
        to_light: triple("to_light", to_light)?.into(),
        extinction,
        albedo: [smoke_albedo; 3],
        light: Lighting::default().light.map(|l| key_light * l),
        ..Lighting::default()
    };
    let bytes = py.detach(|| {
        meshes.build();
        render(
            Volume {
                grid: &grid,
                density: &density,
                solid: solid.as_ref(),
                liquid: liquid.as_ref(),
                flame: flame.as_ref().map(|(temperature, fuel)| Flame {
                    temperature,
                    brightest: flame_temperature,
                    fuel: fuel.as_ref(),
                }),
                surfaces: (!meshes.is_empty()).then_some(&meshes),
            },
            &camera,
            &lighting,
        )
        .to_srgb8(exposure)
    });
    PyArray1::from_vec(py, bytes).reshape(vec![height, width, 3])
}
