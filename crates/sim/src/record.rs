//! The named parts of the world's state, enumerated once: the same walk writes
//! a state out (to a checkpoint, to `fields()`) and reads one back, each part
//! under the key it is stored by.

use crate::fluid::FluidState;
use crate::solids::{SheetState, SolidsState};
use crate::world::WorldState;
use meltburn_fluid::VolumeControl;
use meltburn_levelset::{Array, MacVelocity};

/// Names of the velocity components' keys, by axis.
pub const VELOCITY_KEYS: [&str; 3] = ["velocity_x", "velocity_y", "velocity_z"];

/// What walks a state: a writer copies each part out under its key, a reader
/// replaces each part with what is stored under it (the state it walks gives
/// the shapes expected). Every method is one kind of part.
pub trait StateVisitor<const D: usize> {
    /// What goes wrong (a part missing or of the wrong shape, when reading).
    type Error;

    /// A label that must match, such as which fluid the state is of.
    fn label(&mut self, key: &str, value: &'static str) -> Result<(), Self::Error>;

    /// A counter.
    fn count(&mut self, key: &str, value: &mut u64) -> Result<(), Self::Error>;

    /// A real number.
    fn number(&mut self, key: &str, value: &mut f64) -> Result<(), Self::Error>;

    /// A field per cell.
    fn cells(&mut self, key: &str, field: &mut Array<f32, D>) -> Result<(), Self::Error>;

    /// A double-precision field per cell, in the cells' flat order.
    fn cell_values(&mut self, key: &str, values: &mut Vec<f64>) -> Result<(), Self::Error>;

    /// The velocity on the faces normal to one axis.
    fn faces(&mut self, key: &str, faces: &mut Array<f32, D>) -> Result<(), Self::Error>;

    /// Points of the grid's dimension.
    fn points(&mut self, key: &str, points: &mut Vec<[f64; D]>) -> Result<(), Self::Error>;

    /// Points in space (the solids').
    fn points3(&mut self, key: &str, points: &mut Vec<[f64; 3]>) -> Result<(), Self::Error>;

    /// Single-precision numbers, one per item of a list.
    fn floats(&mut self, key: &str, values: &mut Vec<f32>) -> Result<(), Self::Error>;

    /// Signs, one per item of a list.
    fn signs(&mut self, key: &str, values: &mut Vec<i8>) -> Result<(), Self::Error>;

    /// Real numbers, one per item of a list.
    fn reals(&mut self, key: &str, values: &mut Vec<f64>) -> Result<(), Self::Error>;

    /// A fixed number of real numbers.
    fn numbers(&mut self, key: &str, values: &mut [f64]) -> Result<(), Self::Error>;

    /// Bytes: a structure that writes itself out (a melting body's mesh).
    fn bytes(&mut self, key: &str, values: &mut Vec<u8>) -> Result<(), Self::Error>;
}

fn velocity<const D: usize, V: StateVisitor<D>>(
    v: &mut V,
    velocity: &mut MacVelocity<D>,
) -> Result<(), V::Error> {
    for (key, faces) in VELOCITY_KEYS.iter().zip(velocity.components_mut()) {
        v.faces(key, faces)?;
    }
    Ok(())
}

impl<const D: usize> FluidState<D> {
    /// Which fluid this is a state of, as stored under `"fluid"`.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Gas(_) => "gas",
            Self::Fire(_) => "fire",
            Self::Liquid(_) => "liquid",
        }
    }

    /// Walks every part of the state.
    pub fn visit<V: StateVisitor<D>>(&mut self, v: &mut V) -> Result<(), V::Error> {
        v.label("fluid", self.kind())?;
        match self {
            Self::Gas(gas) => {
                velocity(v, &mut gas.velocity)?;
                v.cells("density", &mut gas.density)?;
                v.cells("temperature", &mut gas.temperature)?;
                v.cell_values("pressure", &mut gas.pressure)?;
            }
            Self::Fire(fire) => {
                velocity(v, &mut fire.velocity)?;
                v.cells("fuel_phi", &mut fire.phi)?;
                v.cells("density", &mut fire.smoke)?;
                v.cells("temperature", &mut fire.temperature)?;
                v.cell_values("pressure", &mut fire.pressure)?;
                v.count("fire_steps", &mut fire.steps)?;
            }
            Self::Liquid(liquid) => {
                velocity(v, &mut liquid.velocity)?;
                v.cells("liquid_phi", &mut liquid.phi)?;
                v.cell_values("pressure", &mut liquid.pressure)?;
                let particles = &mut liquid.particles;
                v.points("particle_position", &mut particles.position)?;
                v.floats("particle_radius", &mut particles.radius)?;
                v.signs("particle_sign", &mut particles.sign)?;
                let droplets = &mut liquid.droplets;
                v.points("droplet_position", &mut droplets.position)?;
                v.points("droplet_velocity", &mut droplets.velocity)?;
                v.floats("droplet_radius", &mut droplets.radius)?;
                let melt = &mut liquid.melt;
                v.points("melt_droplet_position", &mut melt.position)?;
                v.points("melt_droplet_velocity", &mut melt.velocity)?;
                v.floats("melt_droplet_radius", &mut melt.radius)?;
                v.count("liquid_steps", &mut liquid.steps)?;
                v.count("reseeds", &mut liquid.reseeds)?;
                let mut control = liquid.volume_control.to_numbers();
                v.numbers("volume_control", &mut control)?;
                liquid.volume_control = VolumeControl::from_numbers(control);
                if let Some(temperature) = &mut liquid.temperature {
                    v.cells("liquid_temperature", temperature)?;
                }
            }
        }
        Ok(())
    }
}

impl SolidsState {
    /// Walks every part of the state: each deformable or sheet's positions
    /// and velocities, and each rigid body's position, orientation (a unit
    /// quaternion `[w, x, y, z]`), velocity and angular velocity in one row
    /// of 13 numbers.
    pub fn visit<const D: usize, V: StateVisitor<D>>(&mut self, v: &mut V) -> Result<(), V::Error> {
        for (k, m) in self.melting.iter_mut().enumerate() {
            v.bytes(&format!("melting_material_{k}"), &mut m.material)?;
            v.numbers(&format!("melting_volumes_{k}"), &mut m.volumes)?;
        }
        let mut bodies = self.bodies.len() as u64;
        v.count("solid_bodies", &mut bodies)?;
        let mut rigids = self.rigids.len() as u64;
        v.count("rigid_bodies", &mut rigids)?;
        for (
            k,
            SheetState {
                positions,
                velocities,
            },
        ) in self.bodies.iter_mut().enumerate()
        {
            v.points3(&format!("solid_positions_{k}"), positions)?;
            v.points3(&format!("solid_velocities_{k}"), velocities)?;
        }
        for (k, rigid) in self.rigids.iter_mut().enumerate() {
            let mut row = [0.0; 13];
            let parts = [
                &mut rigid.position[..],
                &mut rigid.orientation[..],
                &mut rigid.velocity[..],
                &mut rigid.angular_velocity[..],
            ];
            let mut at = 0;
            for part in &parts {
                row[at..at + part.len()].copy_from_slice(part);
                at += part.len();
            }
            v.numbers(&format!("rigid_{k}"), &mut row)?;
            let mut at = 0;
            for part in parts {
                let n = part.len();
                part.copy_from_slice(&row[at..at + n]);
                at += n;
            }
        }
        // The fluid's forces for the next step: per vertex, and per rigid
        // body a force and a torque.
        for (k, forces) in self.forces.bodies.iter_mut().enumerate() {
            v.points3(&format!("fluid_forces_{k}"), forces)?;
        }
        for (k, force) in self.forces.rigid.iter_mut().enumerate() {
            v.numbers(&format!("rigid_fluid_force_{k}"), force)?;
        }
        // Per elastic volume, the pressure on each face of its surface.
        for (k, squeeze) in self.forces.squeeze.iter_mut().enumerate() {
            v.reals(&format!("fluid_squeeze_{k}"), squeeze)?;
        }
        // The burning sheets' nodes: temperature, reaction coordinate and
        // ignition time per vertex.
        for (k, nodes) in self.burning.iter_mut().enumerate() {
            v.points3(&format!("burning_{k}"), nodes)?;
        }
        // The material-space sheets' meshes, as burning has remeshed them.
        for (k, space) in self.sheet_spaces.iter_mut().enumerate() {
            v.bytes(&format!("sheet_mesh_{k}"), &mut space.mesh)?;
            v.numbers(&format!("sheet_fuel_made_{k}"), &mut space.fuel_made)?;
            v.reals(&format!("sheet_density_{k}"), &mut space.density)?;
        }
        Ok(())
    }
}

impl<const D: usize> WorldState<D> {
    /// Walks every part of the state: time, steps, the fluid's, the solids'.
    pub fn visit<V: StateVisitor<D>>(&mut self, v: &mut V) -> Result<(), V::Error> {
        v.number("time", &mut self.time)?;
        v.count("steps", &mut self.steps)?;
        if let Some(solids) = &mut self.solids {
            solids.visit(v)?;
        }
        if let Some(pressure) = &mut self.coupling_pressure {
            v.cell_values("coupling_pressure", pressure)?;
        }
        self.fluid.visit(v)
    }
}
