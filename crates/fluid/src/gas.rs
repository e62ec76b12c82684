//! The gas that smoke and fire share: the flow, smoke density and temperature
//! carried by it, sources that hold them, buoyancy and vorticity confinement
//! (Fedkiw, Stam and Jensen 2001).

use crate::flow::{Flow, FlowSettings, Interface};
use crate::forces::VorticityConfinement;
use crate::{FluidError, GasParameters, SmokeSource};
use meltburn_levelset::advection::{AdvectionScratch, Carried, Layout, advect_fields};
use meltburn_levelset::velocity_advection::NodeScratch;
use meltburn_levelset::{Array, Grid};

/// Air with smoke and heat on a MAC grid: velocity on faces (the [`Flow`]),
/// smoke density and temperature at cell centres. [`Smoke`](crate::Smoke) is
/// this gas alone; [`Fire`](crate::Fire) adds a flame front to it.
#[derive(Debug)]
pub(crate) struct Gas<const D: usize> {
    pub(crate) flow: Flow<D>,
    pub(crate) parameters: GasParameters<D>,
    /// Smoke density per cell (dimensionless).
    pub(crate) smoke: Array<f32, D>,
    /// Temperature per cell, K.
    pub(crate) temperature: Array<f32, D>,
    sources: Vec<PreparedSource<D>>,
    confinement: VorticityConfinement<D>,
    scratch: Scratch<D>,
}

/// A source with its cells and faces found once.
#[derive(Debug)]
pub(crate) struct PreparedSource<const D: usize> {
    pub cells: Vec<usize>,
    pub faces: [Vec<usize>; D],
    pub density: f32,
    pub temperature: f32,
    pub velocity: Option<[f32; D]>,
}

/// Work arrays of the advection, allocated once.
#[derive(Debug)]
struct Scratch<const D: usize> {
    nodes: NodeScratch<D>,
    cell: AdvectionScratch<D>,
    smoke: Array<f32, D>,
    temperature: Array<f32, D>,
}

impl<const D: usize> Gas<D> {
    /// Gas at rest without smoke at `temperature` on `grid`, around the cells
    /// `solid` covers, of projection `density` with `interface` inside it,
    /// held by `sources`.
    pub(crate) fn new(
        grid: &Grid<D>,
        parameters: GasParameters<D>,
        density: f64,
        solid: Array<bool, D>,
        interface: Option<Interface<'_, D>>,
        sources: &[SmokeSource<D>],
        temperature: Array<f32, D>,
    ) -> Result<Self, FluidError> {
        for s in sources {
            s.validate()?;
        }
        let sources = sources
            .iter()
            .map(|s| prepare_source(grid, &solid, s))
            .collect();
        let settings = FlowSettings {
            walls: parameters.walls,
            density,
            solver: parameters.solver,
            tolerance: parameters.tolerance,
        };
        Ok(Self {
            flow: Flow::new(grid, settings, solid, interface)?,
            smoke: Array::new(grid.cells(), 0.0),
            temperature,
            sources,
            confinement: VorticityConfinement::new(grid.cells()),
            scratch: Scratch {
                nodes: NodeScratch::new(grid.cells()),
                cell: AdvectionScratch::new(grid.cells()),
                smoke: Array::new(grid.cells(), 0.0),
                temperature: Array::new(grid.cells(), 0.0),
            },
            parameters,
        })
    }

    /// The ambient temperature, K.
    pub(crate) fn ambient(&self) -> f32 {
        self.parameters.buoyancy.ambient_temperature as f32
    }

    /// The sources hold at least their smoke and exactly their temperature.
    pub(crate) fn hold_sources(&mut self) {
        for s in &self.sources {
            for &c in &s.cells {
                let d = &mut self.smoke.as_mut_slice()[c];
                *d = d.max(s.density);
                self.temperature.as_mut_slice()[c] = s.temperature;
            }
        }
    }

    /// The sources that blow set their velocity on the faces inside them.
    pub(crate) fn blow_sources(&mut self) {
        for s in &self.sources {
            if let Some(v) = s.velocity {
                for a in 0..D {
                    let u = self.flow.velocity_mut().component_mut(a).as_mut_slice();
                    for &f in &s.faces[a] {
                        u[f] = v[a];
                    }
                }
            }
        }
    }

    /// The largest smoke density a source holds.
    pub(crate) fn source_smoke(&self) -> f64 {
        self.sources
            .iter()
            .map(|s| f64::from(s.density))
            .fold(0.0, f64::max)
    }

    /// How far from the ambient temperature the sources hold the gas, K.
    pub(crate) fn source_heat(&self) -> f64 {
        let ambient = self.parameters.buoyancy.ambient_temperature;
        self.sources
            .iter()
            .map(|s| (f64::from(s.temperature) - ambient).abs())
            .fold(0.0, f64::max)
    }

    /// The fastest a source blows, m/s.
    pub(crate) fn source_speed(&self) -> f64 {
        self.sources
            .iter()
            .filter_map(|s| s.velocity)
            .map(|v| v.iter().map(|c| f64::from(*c).powi(2)).sum::<f64>().sqrt())
            .fold(0.0, f64::max)
    }

    /// Writes the velocity carried by itself over `dt` into [`Flow::advected_mut`], at
    /// the grid nodes.
    pub(crate) fn advect_velocity(&mut self, dt: f64) {
        self.flow
            .advect_at_nodes(self.parameters.advection, dt, &mut self.scratch.nodes);
    }

    /// Carries smoke and temperature by the flow of time n over `dt` (still
    /// air at the ambient temperature comes in through open sides).
    pub(crate) fn advect_scalars(&mut self, dt: f64) {
        let ambient = self.ambient();
        let open = self.flow.open_walls();
        advect_fields(
            self.parameters.advection,
            &mut [
                Carried::new(&self.smoke, &mut self.scratch.smoke, 0.0),
                Carried::new(&self.temperature, &mut self.scratch.temperature, ambient),
            ],
            Layout::cells().open_at(open),
            self.flow.velocity(),
            dt,
            &mut self.scratch.cell,
            self.flow.barrier(),
        );
        std::mem::swap(&mut self.smoke, &mut self.scratch.smoke);
        std::mem::swap(&mut self.temperature, &mut self.scratch.temperature);
    }

    /// Vorticity confinement from the curl of the advected velocity, then
    /// buoyancy of heat and smoke, over `dt`.
    ///
    /// In that order: buoyancy is projected away where it is balanced by a
    /// pressure (uniform smoke at rest, hydrostatic), but before the
    /// projection it is a velocity that stops at obstacles' faces, and its
    /// curl there would drive confinement in a gas at rest.
    pub(crate) fn apply_forces(&mut self, dt: f64) {
        let (velocity, solid) = self.flow.velocity_and_solid_mut();
        self.confinement
            .apply(velocity, self.parameters.vorticity, dt, solid.as_slice());
        self.parameters
            .buoyancy
            .apply(velocity, &self.smoke, &self.temperature, dt);
    }
}

/// The cells and faces of `source` on `grid`, outside the `solid` cells.
pub(crate) fn prepare_source<const D: usize>(
    grid: &Grid<D>,
    solid: &Array<bool, D>,
    source: &SmokeSource<D>,
) -> PreparedSource<D> {
    let inside = |p: [f64; D]| source.shape.bounds().contains(p) && source.shape.contains(p);
    let cells = (0..grid.cell_count())
        .filter(|&c| !solid.as_slice()[c] && inside(grid.cell_center(solid.unravel(c))))
        .collect();
    let faces = std::array::from_fn(|a| {
        let shape = grid.face_shape(a);
        let strides = meltburn_levelset::array::strides_of(shape);
        (0..shape.iter().product())
            .filter(|&f| {
                let index = meltburn_levelset::array::unravel(f, &shape, &strides);
                inside(grid.face_center(a, index))
            })
            .collect()
    });
    PreparedSource {
        cells,
        faces,
        density: source.density as f32,
        temperature: source.temperature as f32,
        velocity: source.velocity.map(|v| v.map(|c| c as f32)),
    }
}
