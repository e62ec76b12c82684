//! The Poisson system of a [`Domain`], and what the projection needs per face.

use super::domain::{CellKind, Density, Domain, GHOST_FLUID_MIN_THETA, Wall};
use crate::{CellRole, PoissonSystem, PressureError};
use meltburn_levelset::array::{strides_of, unravel};
use meltburn_levelset::{Array, Grid};
use rayon::prelude::*;

/// How the projection treats a face.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FaceRole {
    /// Between two fluid cells: updated by the pressure gradient.
    Interior,
    /// Between fluid and a known pressure (open wall, air): updated by the gradient.
    Dirichlet,
    /// Between fluid and a solid or closed wall: the velocity is prescribed.
    Neumann,
    /// Touches no fluid: the projection leaves it alone.
    Inactive,
}

/// What a face crossing the flame front carries.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct FrontFace {
    /// `s J`: the pressure jump seen from the lower cell (`s = +1` when the lower
    /// cell is fuel and the upper burnt, `-1` the other way, 0 off the front).
    pub jump: f64,
    /// The normal velocity jump times the normal's component along the face axis.
    pub velocity_jump: f32,
    /// Whether the face centre lies in the fuel (the stored velocity is the fuel's).
    pub face_in_fuel: bool,
}

/// The assembled problem: the matrix, and per face its role and the coefficient
/// `beta` (the `1 / rho` of the face, divided by `theta` at a free surface) with
/// which the projection updates it, `u -= dt/dx beta (p_upper - p_lower + s J)`.
#[derive(Debug)]
pub struct Assembly<const D: usize> {
    pub(crate) system: PoissonSystem<D>,
    pub(crate) roles: [Vec<FaceRole>; D],
    pub(crate) coefficients: [Vec<f64>; D],
    /// Per face, where the front crosses (None without a front).
    pub(crate) front: Option<[Vec<FrontFace>; D]>,
    /// Per cell: in the fuel (true) or burnt (false), with a front.
    pub(crate) fuel_cells: Option<Vec<bool>>,
    pub(crate) cells: Array<CellKind, D>,
}

/// What lies on one side of a face.
#[derive(Clone, Copy)]
enum Neighbor {
    Cell(usize, CellKind),
    Wall(Wall),
}

impl<const D: usize> Assembly<D> {
    /// Assembles the Poisson system of `domain` on `grid`.
    pub fn new(grid: &Grid<D>, domain: &Domain<'_, D>) -> Result<Self, PressureError> {
        Self::assemble(grid, domain, None)
    }

    /// Assembles the system of `domain` on the grid of `previous`, reusing what
    /// does not change between them (see [`PoissonSystem::new_after`]).
    pub fn new_after(
        previous: &Self,
        grid: &Grid<D>,
        domain: &Domain<'_, D>,
    ) -> Result<Self, PressureError> {
        Self::assemble(grid, domain, Some(previous))
    }

    fn assemble(
        grid: &Grid<D>,
        domain: &Domain<'_, D>,
        previous: Option<&Self>,
    ) -> Result<Self, PressureError> {
        if domain.cells.shape() != grid.cells() {
            return Err(PressureError::Shape {
                what: "the cell kinds",
                expected: grid.cell_count(),
                actual: domain.cells.len(),
            });
        }
        domain.validate()?;
        let at_surface = domain
            .free_surface
            .map(|phi| cells_at_the_surface(domain.cells, phi));
        let adjusted;
        let domain = match &at_surface {
            Some(cells) => {
                adjusted = Domain { cells, ..*domain };
                &adjusted
            }
            None => domain,
        };
        let cells = domain.cells;
        let cell_strides = cells.strides();
        let fuel_cells: Option<Vec<bool>> = domain
            .front
            .map(|f| f.phi.as_slice().par_iter().map(|p| *p < 0.0).collect());
        let mut roles: [Vec<FaceRole>; D] = std::array::from_fn(|_| Vec::new());
        let mut coefficients: [Vec<f64>; D] = std::array::from_fn(|_| Vec::new());
        let mut front_faces: [Vec<FrontFace>; D] = std::array::from_fn(|_| Vec::new());
        for a in 0..D {
            let shape = grid.face_shape(a);
            let strides = strides_of(shape);
            let n = grid.cells()[a];
            let (face_roles, (face_coefficients, face_front)): (
                Vec<FaceRole>,
                (Vec<f64>, Vec<FrontFace>),
            ) = (0..shape.iter().product())
                .into_par_iter()
                .with_min_len(4096)
                .map(|f| {
                    let face = unravel(f, &shape, &strides);
                    let linear = |index: [usize; D]| -> usize {
                        (0..D).map(|b| index[b] * cell_strides[b]).sum()
                    };
                    let lower = if face[a] > 0 {
                        let mut c = face;
                        c[a] -= 1;
                        Neighbor::Cell(linear(c), cells[c])
                    } else {
                        Neighbor::Wall(domain.walls[a][0])
                    };
                    let upper = if face[a] < n {
                        Neighbor::Cell(linear(face), cells[face])
                    } else {
                        Neighbor::Wall(domain.walls[a][1])
                    };
                    let (role, beta, front) = face_entry(domain, a, f, lower, upper, grid.dx());
                    (role, (beta, front))
                })
                .unzip();
            roles[a] = face_roles;
            coefficients[a] = face_coefficients;
            if domain.front.is_some() {
                front_faces[a] = face_front;
            }
        }
        let cell_roles: Vec<CellRole> = cells
            .as_slice()
            .par_iter()
            .map(|k| match k {
                CellKind::Fluid => CellRole::Unknown,
                CellKind::Air => CellRole::Known,
                CellKind::Solid => CellRole::Excluded,
            })
            .collect();
        let couplings: [Vec<f64>; D] = std::array::from_fn(|a| {
            roles[a]
                .par_iter()
                .zip(coefficients[a].par_iter())
                .map(|(role, beta)| {
                    if *role == FaceRole::Interior {
                        *beta
                    } else {
                        0.0
                    }
                })
                .collect()
        });
        let dirichlet: Vec<f64> = (0..grid.cell_count())
            .into_par_iter()
            .with_min_len(4096)
            .map(|c| {
                let index = cells.unravel(c);
                let mut total = 0.0;
                for a in 0..D {
                    let face_strides = strides_of(grid.face_shape(a));
                    let mut upper = index;
                    upper[a] += 1;
                    for face in [index, upper] {
                        let f: usize = (0..D).map(|b| face[b] * face_strides[b]).sum();
                        if roles[a][f] == FaceRole::Dirichlet {
                            total += coefficients[a][f];
                        }
                    }
                }
                total
            })
            .collect();
        let system = match previous {
            Some(p) if p.cells.shape() == grid.cells() => {
                PoissonSystem::new_after(&p.system, grid.cells(), cell_roles, couplings, dirichlet)?
            }
            _ => PoissonSystem::new(grid.cells(), cell_roles, couplings, dirichlet)?,
        };
        Ok(Self {
            system,
            roles,
            coefficients,
            front: domain.front.map(|_| front_faces),
            fuel_cells,
            cells: cells.clone(),
        })
    }

    /// The assembled matrix.
    pub fn system(&self) -> &PoissonSystem<D> {
        &self.system
    }

    /// The role of the face with linear index `face` normal to `axis`.
    pub fn role(&self, axis: usize, face: usize) -> FaceRole {
        self.roles[axis][face]
    }

    /// The coefficient `beta` of the face with linear index `face` normal to `axis`.
    pub fn coefficient(&self, axis: usize, face: usize) -> f64 {
        self.coefficients[axis][face]
    }

    /// The cell kinds it was assembled for.
    pub fn cells(&self) -> &Array<CellKind, D> {
        &self.cells
    }
}

/// The fraction `theta` of the way from a liquid cell's centre, where the
/// level set is `inner < 0`, to the surface before its neighbour's centre,
/// where it is `outer >= 0` (Gibou et al. 2002).
fn surface_fraction(inner: f64, outer: f64) -> f64 {
    inner / (inner - outer)
}

/// `cells` with every fluid cell whose centre lies closer to a free surface
/// than [`GHOST_FLUID_MIN_THETA`] of a cell, along a face into the air, taken
/// for air: its pressure is the surface's to within that fraction of a cell's
/// pressure difference, and its neighbours' faces into it get the Dirichlet
/// condition at its centre.
///
/// Kept as fluid with its `theta` raised to that bound, as Gibou et al. do,
/// the gradient across each of its faces into the air, `-p / (theta h)`,
/// follows from its pressure and the raised `theta` alone: every such face of
/// the cell gets the same gradient, whatever the surface's normal, an error
/// of the gradient's own order at every resolution (0.42 of a gradient of
/// about 0.6 at 32^3 and 64^3 with the bound at 1e-3, for a sphere passing
/// 1e-6 of a cell from some centres). Taken for air, it errs by the bound's
/// fraction of the pressure difference across a cell.
fn cells_at_the_surface<const D: usize>(
    cells: &Array<CellKind, D>,
    phi: &Array<f32, D>,
) -> Array<CellKind, D> {
    let shape = cells.shape();
    Array::from_fn_par(shape, |i| {
        let kind = cells[i];
        let inner = f64::from(phi[i]);
        if kind != CellKind::Fluid || inner >= 0.0 {
            return kind;
        }
        for a in 0..D {
            for up in [false, true] {
                let mut nb = i;
                if up {
                    if nb[a] + 1 >= shape[a] {
                        continue;
                    }
                    nb[a] += 1;
                } else {
                    if nb[a] == 0 {
                        continue;
                    }
                    nb[a] -= 1;
                }
                let outer = f64::from(phi[nb]);
                if cells[nb] == CellKind::Air
                    && outer >= 0.0
                    && surface_fraction(inner, outer) < GHOST_FLUID_MIN_THETA
                {
                    return CellKind::Air;
                }
            }
        }
        kind
    })
}

/// `1 / rho` of face `f` (linear index) normal to `axis`.
fn face_beta<const D: usize>(domain: &Domain<'_, D>, axis: usize, f: usize) -> f64 {
    match domain.density {
        Density::Uniform(rho) => 1.0 / rho,
        Density::Faces(faces) => 1.0 / f64::from(faces[axis].as_slice()[f]),
        Density::WithSolids { fluid, solids } => match solid_density(solids, axis, f) {
            Some(rho) => 1.0 / rho,
            None => 1.0 / fluid,
        },
    }
}

/// The density of a solid face (a positive entry), if face `f` normal to
/// `axis` is one.
fn solid_density<const D: usize>(
    solids: &[Array<f32, D>; D],
    axis: usize,
    f: usize,
) -> Option<f64> {
    let rho = solids[axis].as_slice()[f];
    (rho > 0.0).then_some(f64::from(rho))
}

/// The role, coefficient and front data of one face.
fn face_entry<const D: usize>(
    domain: &Domain<'_, D>,
    axis: usize,
    f: usize,
    lower: Neighbor,
    upper: Neighbor,
    dx: f64,
) -> (FaceRole, f64, FrontFace) {
    use CellKind::{Air, Fluid, Solid};
    let fluid = |n: Neighbor| matches!(n, Neighbor::Cell(_, Fluid));
    let (inside, other) = match (fluid(lower), fluid(upper)) {
        (true, _) => (lower, upper),
        (false, true) => (upper, lower),
        (false, false) => return (FaceRole::Inactive, 0.0, FrontFace::default()),
    };
    let Neighbor::Cell(inside_cell, _) = inside else {
        return (FaceRole::Inactive, 0.0, FrontFace::default());
    };
    // A face with a solid's density in the coupled solve carries the solid,
    // whether or not a sheet closes it.
    let solid_face = match domain.density {
        Density::WithSolids { solids, .. } => solid_density(solids, axis, f).is_some(),
        _ => false,
    };
    if !solid_face && domain.closed_faces.is_some_and(|c| c[axis].as_slice()[f]) {
        return (FaceRole::Neumann, 0.0, FrontFace::default());
    }
    let beta = face_beta(domain, axis, f);
    match other {
        Neighbor::Cell(_, Solid) | Neighbor::Wall(Wall::Closed) => {
            (FaceRole::Neumann, 0.0, FrontFace::default())
        }
        // Zero pressure on the wall itself, half a cell from the centre.
        Neighbor::Wall(Wall::Open) => (FaceRole::Dirichlet, beta / 0.5, FrontFace::default()),
        Neighbor::Cell(outside_cell, Air) => {
            let theta = domain.free_surface.map_or(1.0, |phi| {
                let (inner, outer) = (
                    f64::from(phi.as_slice()[inside_cell]),
                    f64::from(phi.as_slice()[outside_cell]),
                );
                if inner < 0.0 && outer >= 0.0 {
                    // At least GHOST_FLUID_MIN_THETA: closer cells are air.
                    surface_fraction(inner, outer)
                } else {
                    1.0
                }
            });
            (FaceRole::Dirichlet, beta / theta, FrontFace::default())
        }
        Neighbor::Cell(outside_cell, Fluid) => {
            let Some(front) = &domain.front else {
                return (FaceRole::Interior, beta, FrontFace::default());
            };
            // A solid's face carries the solid's density, whatever the front does.
            if let Density::WithSolids { solids, .. } = domain.density
                && solid_density(solids, axis, f).is_some()
            {
                return (FaceRole::Interior, beta, FrontFace::default());
            }
            // Here `inside` is the lower cell: both are fluid.
            let (l, u) = (inside_cell, outside_cell);
            let phi = front.phi.as_slice();
            let (pl, pu) = (f64::from(phi[l]), f64::from(phi[u]));
            let (lower_fuel, upper_fuel) = (pl < 0.0, pu < 0.0);
            let face_in_fuel = 0.5 * (pl + pu) < 0.0;
            if lower_fuel == upper_fuel {
                let rho = if lower_fuel {
                    front.fuel_density
                } else {
                    front.burnt_density
                };
                let beta = match domain.density {
                    Density::Uniform(_) | Density::WithSolids { .. } => 1.0 / rho,
                    Density::Faces(_) => beta,
                };
                return (
                    FaceRole::Interior,
                    beta,
                    FrontFace {
                        face_in_fuel,
                        ..FrontFace::default()
                    },
                );
            }
            // theta: the fraction of the way from the lower centre to the front.
            let theta = (pl / (pl - pu)).clamp(0.0, 1.0);
            let (rho_lower, rho_upper) = if lower_fuel {
                (front.fuel_density, front.burnt_density)
            } else {
                (front.burnt_density, front.fuel_density)
            };
            let rho = theta * rho_lower + (1.0 - theta) * rho_upper;
            let sign = if lower_fuel { 1.0 } else { -1.0 };
            // The front's normal (toward the burnt side) along this axis, from the
            // level set's difference across the face: (pu - pl) / dx is its
            // gradient's component here, and a signed distance has unit gradient.
            let normal = ((pu - pl) / dx).clamp(-1.0, 1.0);
            (
                FaceRole::Interior,
                1.0 / rho,
                FrontFace {
                    jump: sign * front.pressure_jump,
                    velocity_jump: (front.velocity_jump * normal) as f32,
                    face_in_fuel,
                },
            )
        }
    }
}
