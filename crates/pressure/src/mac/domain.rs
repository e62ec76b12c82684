//! What bounds the fluid: cell kinds, walls, densities, free surface, flame front.

use crate::PressureError;
use meltburn_levelset::Array;

/// What occupies a cell, for the pressure solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CellKind {
    /// Fluid: a pressure unknown.
    Fluid,
    /// Inside a solid: faces to fluid are Neumann (prescribed velocity).
    Solid,
    /// Known pressure (zero): the air beyond a free surface.
    Air,
}

/// A side of the domain box.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wall {
    /// A solid wall: no flow through it (Neumann).
    Closed,
    /// Open to the outside, at zero pressure on the wall itself (Dirichlet).
    Open,
}

/// The fluid's density.
#[derive(Clone, Copy, Debug)]
pub enum Density<'a, const D: usize> {
    /// One density everywhere, kg/m^3.
    Uniform(f64),
    /// A density per face, kg/m^3, in the face layout of each axis: variable
    /// density flows, or a solid's own density on the faces inside it for the
    /// coupled solid-fluid solve.
    Faces(&'a [Array<f32, D>; D]),
    /// The fluid's own density, kg/m^3, except on the faces where `solids` is
    /// positive: those lie in or on solids coupled two ways to the fluid and
    /// take the solid's density there (the coupled solve of Guendelman et al.
    /// 2005 and Losasso et al. 2006, section VIII). A flame front keeps its
    /// own densities on the other faces.
    WithSolids {
        /// The fluid's density, kg/m^3.
        fluid: f64,
        /// A density per face, kg/m^3, positive on solid faces, zero elsewhere.
        solids: &'a [Array<f32, D>; D],
    },
}

/// A flame front (Nguyen, Fedkiw and Jensen 2002): the level set `phi`, negative
/// in the fuel and positive in the burnt products, across which the pressure and
/// the normal velocity jump:
///
/// ```text
/// p_fuel - p_burnt = pressure_jump,     V_burnt - V_fuel = velocity_jump (normal).
/// ```
///
/// For a flame speed `S`: `velocity_jump = (rho_f / rho_h - 1) S` and
/// `pressure_jump = rho_f S^2 (rho_f / rho_h - 1)`. Faces crossing the front take
/// the ghost fluid coefficient of Liu, Fedkiw and Kang (2000): the density
/// interpolated linearly to the face from the two sides.
#[derive(Clone, Copy, Debug)]
pub struct Front<'a, const D: usize> {
    /// The front level set at cell centres.
    pub phi: &'a Array<f32, D>,
    /// `p_fuel - p_burnt`, Pa.
    pub pressure_jump: f64,
    /// Normal velocity of the burnt gas minus that of the fuel, m/s.
    pub velocity_jump: f64,
    /// Density of the fuel, kg/m^3.
    pub fuel_density: f64,
    /// Density of the burnt products, kg/m^3.
    pub burnt_density: f64,
}

/// Smallest fraction of a cell between a fluid cell's centre and a free
/// surface, along a face into the air: a cell closer to it is taken for air,
/// with the surface's pressure at its centre. This bounds the ghost fluid
/// coefficient `1 / theta` (which Gibou, Fedkiw, Cheng and Kang 2002 bound by
/// moving the interface out to such a fraction) and keeps the gradient on
/// every face first-order accurate however close the surface passes.
pub const GHOST_FLUID_MIN_THETA: f64 = 1e-5;

/// Everything that determines the Poisson matrix.
#[derive(Clone, Copy, Debug)]
pub struct Domain<'a, const D: usize> {
    /// The kind of every cell.
    pub cells: &'a Array<CellKind, D>,
    /// The sides: `walls[a][0]` at the lower end of axis `a`, `walls[a][1]` at the upper.
    pub walls: [[Wall; 2]; D],
    /// Density of the fluid.
    pub density: Density<'a, D>,
    /// A free surface: the liquid level set at cell centres (negative in the
    /// liquid). Faces between liquid and air cells then get the second-order
    /// ghost fluid Dirichlet condition (Gibou et al. 2002) at the interface.
    pub free_surface: Option<&'a Array<f32, D>>,
    /// A flame front inside the fluid.
    pub front: Option<Front<'a, D>>,
    /// Faces a thin sheet closes (Guendelman et al. 2005), in the face
    /// layout of each axis: Neumann between any cells, their velocity
    /// prescribed like a solid's; except, in the coupled solve
    /// ([`Density::WithSolids`]), where the face carries a solid's density
    /// (the sheet's own, coupled two ways).
    pub closed_faces: Option<&'a [Array<bool, D>; D]>,
}

impl<'a, const D: usize> Domain<'a, D> {
    /// A fluid of uniform `density` in `cells` with `walls`.
    pub fn new(cells: &'a Array<CellKind, D>, walls: [[Wall; 2]; D], density: f64) -> Self {
        Self {
            cells,
            walls,
            density: Density::Uniform(density),
            free_surface: None,
            front: None,
            closed_faces: None,
        }
    }

    /// Checks shapes, finiteness and signs.
    pub fn validate(&self) -> Result<(), PressureError> {
        let shape = self.cells.shape();
        let check_cells = |what: &'static str, a: &Array<f32, D>| -> Result<(), PressureError> {
            if a.shape() != shape {
                return Err(PressureError::Shape {
                    what,
                    expected: self.cells.len(),
                    actual: a.len(),
                });
            }
            match a.as_slice().iter().position(|v| !v.is_finite()) {
                Some(index) => Err(PressureError::NonFinite { what, index }),
                None => Ok(()),
            }
        };
        let positive = |what: &'static str, value: f64| -> Result<(), PressureError> {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(PressureError::Invalid {
                    what,
                    value,
                    requirement: "must be a positive finite number",
                })
            }
        };
        let faces = |faces: &[Array<f32, D>; D], allow_zero: bool| -> Result<(), PressureError> {
            for (a, f) in faces.iter().enumerate() {
                let mut face_shape = shape;
                face_shape[a] += 1;
                if f.shape() != face_shape {
                    return Err(PressureError::Shape {
                        what: "a face density array",
                        expected: face_shape.iter().product(),
                        actual: f.len(),
                    });
                }
                let allowed = |v: f32| v.is_finite() && (v > 0.0 || (allow_zero && v == 0.0));
                if let Some(&value) = f.as_slice().iter().find(|v| !allowed(**v)) {
                    return Err(PressureError::Invalid {
                        what: "a face density",
                        value: f64::from(value),
                        requirement: if allow_zero {
                            "must be a positive finite number on a solid face, zero elsewhere"
                        } else {
                            "must be a positive finite number"
                        },
                    });
                }
            }
            Ok(())
        };
        match self.density {
            Density::Uniform(rho) => positive("the density", rho)?,
            Density::Faces(f) => faces(f, false)?,
            Density::WithSolids { fluid, solids } => {
                positive("the density", fluid)?;
                faces(solids, true)?;
            }
        }
        if let Some(phi) = self.free_surface {
            check_cells("the free surface level set", phi)?;
        }
        if let Some(closed) = self.closed_faces {
            for (a, f) in closed.iter().enumerate() {
                let mut face_shape = shape;
                face_shape[a] += 1;
                if f.shape() != face_shape {
                    return Err(PressureError::Shape {
                        what: "a closed face array",
                        expected: face_shape.iter().product(),
                        actual: f.len(),
                    });
                }
            }
        }
        if let Some(front) = &self.front {
            check_cells("the flame front level set", front.phi)?;
            positive("the fuel density", front.fuel_density)?;
            positive("the burnt density", front.burnt_density)?;
            for (what, value) in [
                ("the pressure jump", front.pressure_jump),
                ("the velocity jump", front.velocity_jump),
            ] {
                if !value.is_finite() {
                    return Err(PressureError::Invalid {
                        what,
                        value,
                        requirement: "must be finite",
                    });
                }
            }
        }
        Ok(())
    }
}
