//! A burning sheet in material space (Losasso et al. 2006, sections III and
//! VII): its rest shape, a rectangle `[0, w] x [0, d]` of the material
//! plane, is meshed by the BCS lattice and placed in space by a chart, flat
//! or bent (`meltburn_solid::SheetChart`). Its material level set is
//!
//! ```text
//! phi = max(phi_outline, c min(Y - Y_full, Y_full)),   c = depth / Y_full,
//! ```
//!
//! with `Y` each node's reaction coordinate (zero until it ignites) and
//! `Y_full` the burn time: the paper's `phi = Y - Y_full`, scaled to a length
//! so that an unburnt node sits `depth` inside the material. The sheet
//! erodes where `phi > 0`: a triangle weighs the part of it where `phi` is
//! negative and goes when none is left, so the sheet tears where the front
//! has passed, and what the front leaves unattached falls. The mesh is red
//! refined where the front nears (a triangle holding material whose burn
//! level set comes within `band` of its own spacings of zero) and coarsened
//! behind it, and where the outline cuts through triangles (a rectangle
//! whose sides are whole multiples of the spacing lies on lattice lines and
//! cuts none).
//!
//! The material may thin as it burns: a node's areal density is `rho_A s`,
//! with `s` falling from 1 by `(1 - char_fraction) burnt_fraction(Y)`
//! ([`crate::burning::BurnLaw::thinning`]) over the burn, along the
//! trapezoid of the authors' fuel source, to the char, which the erosion
//! takes (`char_fraction = 1`, the default and the paper's model: the
//! material keeps its mass until it burns through). A vertex refinement
//! makes takes the mean `s` of its edge, so a remesh keeps the mass (`s` is
//! state, advanced with `Y`). A triangle weighs `rho_A A f s_bar`, `f` the
//! fraction of it where `phi < 0` and `s_bar` its corners' mean `s`, and is
//! as much less stiff. What it loses over a step, `rho_A A (f s_bar (now) -
//! f s_bar (next))` at the reaction coordinates of the step's start and
//! end, becomes the fire's fuel, a third at each of its corners: gas comes
//! from the burning part of the sheet (`Y` between 0 and `burn_time`) while
//! it thins, and from the front where it burns through. This is the mass
//! the sheet's mechanics lose over the step, forecast at its start: the
//! fuel made is the yield of the mass that disappears, but for the vertices
//! that ignite inside a step.

use crate::SceneError;
use crate::burning::{NodeBurn, SheetBurning};
use meltburn_levelset::shapes::SignedDistance;
use meltburn_mesh::boundary::{is_material, negative_fraction};
use meltburn_mesh::simplex::simplex_measure;
use meltburn_mesh::{Candidate, Lattice, NewValues, RedGreenMesh, Remesh};
use meltburn_solid::{Deformable, SheetChart};

/// Red refinement toward the front: triangles within this many of their
/// own spacings of where the sheet erodes.
pub(crate) const SHEET_BAND: f64 = 1.0;

/// A sheet's material space.
#[derive(Debug)]
pub(crate) struct SheetMaterial {
    pub(crate) mesh: RedGreenMesh<2>,
    pub(crate) chart: SheetChart,
    size: [f64; 2],
    /// How far inside the material an unburnt node's burn level set puts
    /// it, m (more than `SHEET_BAND` lattice squares: unburnt material is
    /// never refined for its own sake).
    depth: f64,
    /// Its mass and area of material at the start.
    pub(crate) initial: [f64; 2],
    /// Per vertex id, its material's areal density relative to unburnt
    /// (empty or short: 1).
    pub(crate) density: Vec<f64>,
    /// Fuel gas made so far, kg.
    pub(crate) fuel_made: f64,
    /// What can burn, for the vertices refinement makes (`None`: all).
    prescore: Option<Box<dyn SignedDistance<3>>>,
    /// The ambient temperature, K.
    ambient: f64,
    /// Vertices resting inside it are held (`None`: none is).
    pub(crate) pinned: Option<Box<dyn SignedDistance<3>>>,
    /// Each of the sheet's ignitions (in `SheetBurning::ignitions`' order):
    /// the region whose vertices it lights, or `None` for a point, which
    /// lights one lattice vertex.
    pub(crate) ignitions: Vec<Option<Box<dyn SignedDistance<3>>>>,
}

impl SheetMaterial {
    /// The rectangle `size` (m) of the material plane from its origin,
    /// meshed by a BCS lattice of squares of side `spacing`, refined up to
    /// `levels` times toward the front, placed by `chart`.
    pub(crate) fn new(
        at: &str,
        chart: SheetChart,
        size: [f64; 2],
        spacing: f64,
        levels: u8,
        prescore: Option<Box<dyn SignedDistance<3>>>,
        ambient: f64,
    ) -> Result<Self, SceneError> {
        if !size.iter().all(|s| s.is_finite() && *s > 0.0) {
            return Err(SceneError::invalid(
                format!("{at}.size"),
                format!("must be two positive lengths, got {size:?}"),
            ));
        }
        if !(spacing.is_finite() && spacing > 0.0) {
            return Err(SceneError::invalid(
                format!("{at}.spacing"),
                format!("must be a positive length, got {spacing}"),
            ));
        }
        let squares = size.map(|s| (s / spacing - 1e-9).ceil().max(1.0));
        if squares[0] * squares[1] > 4e6 {
            let cells = squares.map(|c| c as u64);
            return Err(SceneError::invalid(
                format!("{at}.spacing"),
                format!(
                    "{spacing} m makes a lattice of {cells:?} squares, too many: raise the spacing"
                ),
            ));
        }
        let cells = squares.map(|c| c as usize);
        let lattice = Lattice::new([0.0, 0.0], spacing, cells, levels)
            .map_err(|e| SceneError::invalid(format!("{at}.levels"), e.to_string()))?;
        let outline = |p: [f64; 2]| outline_distance(size, p);
        let mut mesh = RedGreenMesh::new(lattice, &outline);
        mesh.adapt(&|c| cuts_outline(size, c), NewValues::Exact(&outline));
        let mut sheet = Self {
            mesh,
            chart,
            size,
            depth: (SHEET_BAND + 1.0) * spacing,
            initial: [0.0; 2],
            density: Vec::new(),
            fuel_made: 0.0,
            prescore,
            ambient,
            pinned: None,
            ignitions: Vec::new(),
        };
        sheet.initial = [0.0, sheet.area()];
        Ok(sheet)
    }

    /// The level-0 lattice vertex resting nearest `x` (no remesh frees it),
    /// as a one-vertex ignition list.
    pub(crate) fn nearest_lattice_vertex(&self, x: &[f64; 3]) -> Vec<usize> {
        let side = self.mesh.lattice().side(0);
        let distance = |v: u32| {
            let p = self.chart.place(self.mesh.position(v));
            (0..3).map(|a| (p[a] - x[a]).powi(2)).sum::<f64>()
        };
        self.mesh
            .vertex_ids()
            .filter(|&v| self.mesh.lattice_point(v).iter().all(|c| c % side == 0))
            .min_by(|&a, &b| distance(a).total_cmp(&distance(b)))
            .map(|v| v as usize)
            .into_iter()
            .collect()
    }

    /// Each region ignition's vertices: those now resting inside it.
    pub(crate) fn place_ignitions(&self, burning: &mut SheetBurning) {
        for (place, (vertices, _)) in self.ignitions.iter().zip(&mut burning.ignitions) {
            if let Some(shape) = place {
                *vertices = self
                    .mesh
                    .vertex_ids()
                    .filter(|&v| shape.contains(self.chart.place(self.mesh.position(v))))
                    .map(|v| v as usize)
                    .collect();
            }
        }
    }

    /// Each region ignition after `remesh`: the vertices it freed leave it,
    /// those it made inside the region join it (the same set as
    /// [`Self::place_ignitions`] finds afresh).
    fn follow_ignitions(&self, burning: &mut SheetBurning, remesh: &Remesh) {
        if self.ignitions.iter().all(Option::is_none) {
            return;
        }
        let freed: std::collections::HashSet<u32> = remesh.freed.iter().copied().collect();
        for (place, (vertices, _)) in self.ignitions.iter().zip(&mut burning.ignitions) {
            if let Some(shape) = place {
                vertices.retain(|&v| !freed.contains(&(v as u32)));
                vertices.extend(
                    remesh
                        .born
                        .iter()
                        .map(|&(v, _)| v)
                        .filter(|v| !freed.contains(v))
                        .filter(|&v| shape.contains(self.chart.place(self.mesh.position(v))))
                        .map(|v| v as usize),
                );
            }
        }
    }

    /// Whether vertex `v` can burn (inside the prescore, if any).
    pub(crate) fn can_burn(&self, v: u32) -> bool {
        self.prescore
            .as_ref()
            .is_none_or(|shape| shape.contains(self.chart.place(self.mesh.position(v))))
    }

    /// The rest positions of every vertex id.
    pub(crate) fn rest_positions(&self) -> Vec<[f64; 3]> {
        (0..self.mesh.vertex_capacity() as u32)
            .map(|v| self.chart.place(self.mesh.position(v)))
            .collect()
    }

    /// The mass the erosion has taken from the sheet, kg: its mass at the
    /// start less what its mechanics' vertices (`masses`) hold now.
    pub(crate) fn mass_taken(&self, masses: &[f64]) -> f64 {
        self.initial[0] - masses.iter().sum::<f64>()
    }

    /// The area of material, m^2: each triangle's times the fraction of it
    /// where the level set is negative.
    pub(crate) fn area(&self) -> f64 {
        let phi = self.mesh.phi();
        self.mesh
            .elements()
            .iter()
            .filter(|s| is_material::<2>(phi, s))
            .map(|s| self.triangle_area(s) * negative_fraction::<2>(&s.map(|v| value(phi, v))))
            .sum()
    }

    #[cfg(test)]
    /// The mass of material at areal density `areal` (kg/m^2, unburnt), kg:
    /// each triangle's area times the fraction of it where the level set is
    /// negative times its corners' mean density.
    pub(crate) fn mass(&self, areal: f64) -> f64 {
        let phi = self.mesh.phi();
        self.mesh
            .elements()
            .iter()
            .filter(|s| is_material::<2>(phi, s))
            .map(|s| {
                areal
                    * self.triangle_area(s)
                    * negative_fraction::<2>(&s.map(|v| value(phi, v)))
                    * self.mean_density(s, |v| self.density_at(v))
            })
            .sum()
    }

    fn density_at(&self, v: u32) -> f64 {
        self.density.get(v as usize).copied().unwrap_or(1.0)
    }

    /// The mean over triangle `s`'s corners of `density`.
    fn mean_density(&self, s: &[u32; 4], density: impl Fn(u32) -> f64) -> f64 {
        s[..3].iter().map(|&v| density(v)).sum::<f64>() / 3.0
    }

    fn triangle_area(&self, s: &[u32; 4]) -> f64 {
        let c: [[f64; 2]; 4] = std::array::from_fn(|k| self.mesh.position(s[k.min(2)]));
        simplex_measure::<2>(&c)
    }

    /// The level set at vertex `v` with reaction coordinate `reaction` (s).
    fn phi(&self, v: u32, reaction: f64, burn_time: f64) -> f64 {
        let outline = outline_distance(self.size, self.mesh.position(v));
        // Held at `depth` once burnt through: the cut between a burnt node
        // and one that cannot burn stays where it fell.
        outline.max(self.depth * (reaction / burn_time - 1.0).min(1.0))
    }

    /// The mass each vertex's material loses over the next `dt` seconds as
    /// the alight nodes' reaction advances (a third of each triangle's loss
    /// to each corner), at areal density `areal` (kg/m^2, unburnt).
    pub(crate) fn burning_over(&self, burning: &SheetBurning, areal: f64, dt: f64) -> Vec<f64> {
        let burn_time = burning.law.burn_time;
        let phi = self.mesh.phi();
        let alight = |v: u32| {
            burning
                .nodes
                .get(v as usize)
                .filter(|node| node.ignited_at.is_some())
        };
        // (A triangle's fourth slot is unused, whatever it holds.)
        let later = |v: u32| match alight(v) {
            Some(node) => self.phi(v, node.reaction + dt, burn_time),
            None => value(phi, v),
        };
        let density_later = |v: u32| match alight(v) {
            Some(node) => {
                self.density_at(v) - burning.law.thinning(node.reaction, node.reaction + dt)
            }
            None => self.density_at(v),
        };
        let mut out = vec![0.0; self.mesh.vertex_capacity()];
        for s in self.mesh.elements() {
            let alight = s[..3]
                .iter()
                .any(|&v| burning.nodes[v as usize].ignited_at.is_some());
            if !(alight && is_material::<2>(phi, s)) {
                continue;
            }
            let now = negative_fraction::<2>(&s.map(|v| value(phi, v)))
                * self.mean_density(s, |v| self.density_at(v));
            let next = negative_fraction::<2>(&s.map(later)) * self.mean_density(s, density_later);
            let lost = areal * self.triangle_area(s) * (now - next).max(0.0);
            if lost > 0.0 {
                for &v in &s[..3] {
                    out[v as usize] += lost / 3.0;
                }
            }
        }
        out
    }

    /// Moves the level set to the nodes' reaction coordinates, after they
    /// advanced over a step of `dt` seconds (thinning the material as they
    /// did), refines and
    /// coarsens the mesh toward the new front, gives the vertices it makes
    /// the mean burning state of their edge (a vertex between an alight node
    /// and one that has not ignited is alight, lit as long ago as its
    /// reaction coordinate says, at `now`), and has `body` follow. Nothing
    /// changes before any node ignites.
    pub(crate) fn erode(
        &mut self,
        body: &mut Deformable,
        burning: &mut SheetBurning,
        now: f64,
        dt: f64,
    ) -> Result<(), SceneError> {
        if burning.nodes.iter().all(|n| n.ignited_at.is_none()) {
            return Ok(());
        }
        self.thin(burning, dt);
        self.set_phi(burning);
        let (depth, size) = (self.depth, self.size);
        let refine = move |c: &Candidate<2>| {
            let phi = c.vertex_phi();
            let holds = phi.iter().any(|&value| value < 0.0);
            // A vertex near the front: its burn level set, not the outline,
            // sets its value, and is within the band of zero.
            let near_front = c.positions[..3].iter().zip(phi).any(|(&p, &value)| {
                value > outline_distance(size, p)
                    && value > -depth
                    && value >= -SHEET_BAND * c.spacing
            });
            holds && (near_front || cuts_outline(size, c))
        };
        let remesh = self.mesh.adapt(&refine, NewValues::Interpolated);
        let capacity = self.mesh.vertex_capacity();
        burning.nodes.resize(capacity, NodeBurn::new(self.ambient));
        self.density.resize(capacity, 1.0);
        burning.can_burn.resize(capacity, false);
        for &(v, [a, b]) in &remesh.born {
            let (na, nb) = (burning.nodes[a as usize], burning.nodes[b as usize]);
            let can_burn = self.can_burn(v);
            let alight = can_burn && (na.ignited_at.is_some() || nb.ignited_at.is_some());
            // Outside the prescore a vertex never burns, whatever its edge's
            // ends do.
            let reaction = if alight {
                0.5 * (na.reaction + nb.reaction)
            } else {
                0.0
            };
            burning.nodes[v as usize] = NodeBurn {
                temperature: 0.5 * (na.temperature + nb.temperature),
                reaction,
                ignited_at: alight.then_some(now - reaction),
            };
            burning.can_burn[v as usize] = can_burn;
            let mean = 0.5 * (self.density_at(a) + self.density_at(b));
            self.density[v as usize] = mean;
        }
        self.follow_ignitions(burning, &remesh);
        self.set_phi(burning);
        body.follow_sheet_remesh(&self.mesh, &self.chart, &remesh, &self.density)
            .map_err(|e| SceneError::SolidSolver(e.to_string()))?;
        // A pin holds material: where that has burnt away, it lets go.
        for v in self.mesh.vertex_ids() {
            if burning.law.burnt(&burning.nodes[v as usize]) {
                body.unpin(v as usize);
            }
        }
        let born: Vec<u32> = remesh.born.iter().map(|&(v, _)| v).collect();
        self.pin_held(body, &born, Some(burning))
    }

    /// Pins those of `vertices` that rest inside the pinned region and
    /// still hold material.
    pub(crate) fn pin_held(
        &self,
        body: &mut Deformable,
        vertices: &[u32],
        burning: Option<&SheetBurning>,
    ) -> Result<(), SceneError> {
        let Some(region) = &self.pinned else {
            return Ok(());
        };
        let held: Vec<usize> = vertices
            .iter()
            .filter(|&&v| {
                let burnt = burning.is_some_and(|b| b.law.burnt(&b.nodes[v as usize]));
                !burnt && region.contains(self.chart.place(self.mesh.position(v)))
            })
            .map(|&v| v as usize)
            .collect();
        body.pin(&held)
            .map_err(|e| SceneError::SolidSolver(e.to_string()))
    }

    /// Thins each alight node's material by what its reaction did over the
    /// last `dt` seconds (from `max(Y - dt, 0)`: a node lit inside the step
    /// started from nothing).
    fn thin(&mut self, burning: &SheetBurning, dt: f64) {
        self.density.resize(burning.nodes.len(), 1.0);
        for (density, node) in self.density.iter_mut().zip(&burning.nodes) {
            if node.ignited_at.is_some() {
                let y = node.reaction;
                *density -= burning.law.thinning((y - dt).max(0.0), y);
            }
        }
    }

    /// The level set at the nodes' reaction coordinates.
    fn set_phi(&mut self, burning: &SheetBurning) {
        let burn_time = burning.law.burn_time;
        let ids: Vec<u32> = self.mesh.vertex_ids().collect();
        let values: Vec<(u32, f64)> = ids
            .into_iter()
            .map(|v| {
                (
                    v,
                    self.phi(v, burning.nodes[v as usize].reaction, burn_time),
                )
            })
            .collect();
        let phi = self.mesh.phi_mut();
        for (v, value) in values {
            phi[v as usize] = value;
        }
    }
}

/// Whether the outline of the rectangle `size` passes through the inside of
/// triangle `c` (not only along its edges, as where it lies on lattice lines).
fn cuts_outline(size: [f64; 2], c: &Candidate<2>) -> bool {
    let outline: [f64; 3] = std::array::from_fn(|k| outline_distance(size, c.positions[k]));
    outline.iter().any(|&d| d < 0.0) && outline.iter().any(|&d| d > 0.0)
}

fn value(phi: &[f64], v: u32) -> f64 {
    phi.get(v as usize).copied().unwrap_or(0.0)
}

/// The signed distance to the rectangle `[0, w] x [0, d]`, negative inside.
fn outline_distance(size: [f64; 2], p: [f64; 2]) -> f64 {
    let q: [f64; 2] = std::array::from_fn(|a| (p[a] - 0.5 * size[a]).abs() - 0.5 * size[a]);
    let outside = q.iter().map(|c| c.max(0.0).powi(2)).sum::<f64>().sqrt();
    outside + q[0].max(q[1]).min(0.0)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

    use super::*;
    use crate::burning::BurnLaw;
    use meltburn_mesh::quality::{GREEN_ANGLE_RANGE_2D, angle_range, check_conforming};
    use meltburn_solid::Cloth;

    /// A law that lights at 500 K and heats fast, burning through in
    /// `burn_time` seconds to `char_fraction` of its mass.
    fn quick_law(burn_time: f64, char_fraction: f64) -> BurnLaw {
        BurnLaw {
            ignition_temperature: 500.0,
            heating: 50.0,
            burn_time,
            fuel_yield: 1.0,
            char_fraction,
        }
    }

    /// The material plane placed as the world's x-y plane.
    fn flat_chart() -> SheetChart {
        SheetChart::new([0.0; 3], [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]).unwrap()
    }

    fn paper() -> Cloth {
        Cloth {
            youngs_modulus: 1e5,
            poisson_ratio: 0.3,
            thickness: 1e-3,
            density: 300.0,
            bending_stiffness: None,
            mass_damping: 0.0,
            stiffness_damping: 0.0,
            compression: 0.01,
        }
    }

    /// A flat sheet lit at its centre by a prescribed front, a disc of hot
    /// air growing at speed `s`, instead of the air's own heating (the test
    /// of Losasso et al. 2006's burning front in isolation): a node at
    /// radius `r` ignites once the front passes (`r / s`, plus the heating's
    /// delay `ln((T_hot - T_0) / (T_hot - T_ign)) / k`) and burns through
    /// `burn_time` later, so the burnt region is a disc whose radius grows
    /// at `s`. The mesh refines along the front and stays conforming, with
    /// every angle within the red-green BCS bounds.
    #[test]
    fn a_prescribed_front_burns_a_disc_growing_at_its_speed() {
        let (ambient, hot, speed) = (300.0, 2000.0, 0.2);
        let law = quick_law(0.2, 0.2);
        let chart = flat_chart();
        let levels = 2;
        let mut sheet =
            SheetMaterial::new("sheet", chart, [1.0, 1.0], 0.05, levels, None, ambient).unwrap();
        let mut body = Deformable::sheet_from_material(&sheet.mesh, &sheet.chart, paper()).unwrap();
        let area = sheet.area();
        assert!((area - 1.0).abs() < 1e-12, "{area}");
        let capacity = sheet.mesh.vertex_capacity();
        let mut burning = SheetBurning::new(law, vec![true; capacity], ambient);
        let dt = 0.005;
        let delay = ((hot - ambient) / (hot - law.ignition_temperature)).ln() / law.heating;
        let mut radii = Vec::new();
        for step in 0..400 {
            let t = f64::from(step) * dt;
            let rest = sheet.rest_positions();
            let front = speed * t;
            burning.advance(t, dt, |v| {
                let x = rest[v];
                let r = ((x[0] - 0.5).powi(2) + (x[1] - 0.5).powi(2)).sqrt();
                if r < front { hot } else { ambient }
            });
            sheet.erode(&mut body, &mut burning, t + dt, dt).unwrap();
            let now = t + dt;
            if (step + 1) % 100 == 0 {
                let burnt = area - sheet.area();
                let radius = (burnt / std::f64::consts::PI).sqrt();
                let expected = speed * (now - delay - law.burn_time);
                radii.push((now, radius, expected));
                check_conforming(&sheet.mesh).unwrap();
                let (lo, hi) = angle_range(&sheet.mesh);
                let (min, max) = GREEN_ANGLE_RANGE_2D;
                assert!(lo >= min - 1e-9 && hi <= max + 1e-9, "angles {lo}..{hi}");
                let finest =
                    (0..sheet.mesh.elements().len()).any(|e| sheet.mesh.element_level(e) == levels);
                assert!(finest, "the front is refined to the finest level");
                // The body follows: its masses are the material's, thinned
                // where it burns.
                let mass: f64 = body.masses().iter().sum();
                let expected_mass = sheet.mass(paper().areal_density());
                assert!(expected_mass < paper().areal_density() * sheet.area());
                assert!((mass - expected_mass).abs() < 1e-9 * expected_mass);
            }
        }
        // Radii of 0.06 to 0.36 m (measured: rates 0.2009, 0.2008, 0.2008 m/s,
        // each radius within 5 mm, a step of the front, of the exact one).
        for pair in radii.windows(2) {
            let ((t0, r0, _), (t1, r1, _)) = (pair[0], pair[1]);
            let rate = (r1 - r0) / (t1 - t0);
            assert!(
                (rate - speed).abs() < 0.05 * speed,
                "rate {rate} at {radii:?}"
            );
        }
        for &(_, radius, expected) in &radii {
            assert!((radius - expected).abs() < 0.1 * 0.05, "{radii:?}");
        }
    }

    /// A sheet lit all over at once, of a material that keeps a fifth of
    /// its mass as char, loses its mass as its reaction runs (the authors'
    /// trapezoid in `Y`, integrated: `burnt_fraction`), before any of its
    /// area goes, down to the char; at `Y = burn_time` the char and the
    /// area go together. The forecasts the fuel is made from add up
    /// to the mass lost, and the body weighs what is left.
    #[test]
    fn a_burning_sheet_thins_as_it_burns_and_its_char_goes_with_it() {
        use crate::burning::burnt_fraction;
        let ambient = 300.0;
        let law = quick_law(0.2, 0.2);
        let chart = flat_chart();
        let mut sheet =
            SheetMaterial::new("sheet", chart, [0.4, 0.4], 0.05, 1, None, ambient).unwrap();
        let mut body = Deformable::sheet_from_material(&sheet.mesh, &sheet.chart, paper()).unwrap();
        let areal = paper().areal_density();
        let (mass, area) = (areal * sheet.area(), sheet.area());
        let capacity = sheet.mesh.vertex_capacity();
        let mut burning = SheetBurning::new(law, vec![true; capacity], ambient);
        for node in &mut burning.nodes {
            node.ignited_at = Some(0.0);
        }
        let dt = 0.01;
        let mut forecast = 0.0;
        for step in 0..25 {
            let t = f64::from(step) * dt;
            forecast += sheet.burning_over(&burning, areal, dt).iter().sum::<f64>();
            burning.advance(t, dt, |_| ambient);
            sheet.erode(&mut body, &mut burning, t + dt, dt).unwrap();
            let left: f64 = body.masses().iter().sum();
            let y = t + dt;
            if y < law.burn_time - 1e-9 {
                // Thinning alone: every node at the same Y.
                let expected =
                    mass * (1.0 - (1.0 - law.char_fraction) * burnt_fraction(y, law.burn_time));
                assert!(
                    (left - expected).abs() < 1e-9 * mass,
                    "{y}: {left} {expected}"
                );
                assert!(
                    (sheet.area() - area).abs() < 1e-12,
                    "no area goes before Y_full"
                );
                // Every step's loss was forecast.
                assert!((mass - left - forecast).abs() < 1e-9 * mass);
            }
        }
        assert!(sheet.area() < 1e-12 && body.masses().iter().sum::<f64>() < 1e-12);
        assert!((forecast - mass).abs() < 1e-9 * mass, "{forecast} {mass}");
    }

    /// What erosion and remeshing do to a moving sheet's momentum: the
    /// material that burns away (thinning as it chars, down to a fifth of
    /// its mass, then the char where the front passes) takes its own momentum (its lost mass times
    /// its velocity, a third at each corner of a triangle, as the masses are
    /// lumped), and the remesh, new vertices at the means of their edges,
    /// changes nothing else. Checked over a burn that erodes a strip of a
    /// sheet translating and spinning, step by step.
    #[test]
    fn erosion_takes_the_momentum_of_what_burns_and_the_remesh_keeps_the_rest() {
        let ambient = 300.0;
        let law = quick_law(0.1, 0.2);
        let chart = flat_chart();
        let mut sheet =
            SheetMaterial::new("sheet", chart, [0.6, 0.4], 0.05, 2, None, ambient).unwrap();
        let mut body = Deformable::sheet_from_material(&sheet.mesh, &sheet.chart, paper()).unwrap();
        let capacity = sheet.mesh.vertex_capacity();
        let mut burning = SheetBurning::new(law, vec![true; capacity], ambient);
        // A rigid motion: 0.3 m/s along x, 0.1 along z, spinning at 2 rad/s
        // about the sheet's normal through (0.3, 0.2).
        let motion = |x: [f64; 3]| [0.3 - 2.0 * (x[1] - 0.2), 2.0 * (x[0] - 0.3), 0.1];
        let momentum = |b: &Deformable| -> [f64; 3] {
            let mut p = [0.0; 3];
            for (m, v) in b.masses().iter().zip(&b.velocities) {
                for a in 0..3 {
                    p[a] += m * v[a];
                }
            }
            p
        };
        let dt = 0.01;
        let (mut worst, mut worst_mass): (f64, f64) = (0.0, 0.0);
        let mut lost_total = 0.0;
        for step in 0..30 {
            let t = f64::from(step) * dt;
            for (x, v) in body.positions.iter().zip(body.velocities.iter_mut()) {
                *v = motion(*x);
            }
            let rest = sheet.rest_positions();
            let before = momentum(&body);
            // What the reaction over the step will take (the forecast the
            // fire's fuel is made from), on the mesh as it is, at each
            // vertex's velocity; nothing is lit before the first step.
            let lost = sheet.burning_over(&burning, paper().areal_density(), dt);
            // Hot air over the strip 0.2 < x < 0.3: it burns through and goes.
            burning.advance(t, dt, |v| {
                if (0.2..0.3).contains(&rest[v][0]) {
                    2000.0
                } else {
                    ambient
                }
            });
            let mass_before: f64 = body.masses().iter().sum();
            let mut gone = [0.0; 3];
            for (m, v) in lost.iter().zip(&body.velocities) {
                for a in 0..3 {
                    gone[a] += m * v[a];
                }
            }
            sheet.erode(&mut body, &mut burning, t + dt, dt).unwrap();
            let after = momentum(&body);
            let mass_after: f64 = body.masses().iter().sum();
            lost_total += mass_before - mass_after;
            if step == 0 {
                // The strip lights inside the first step: a forecast does not
                // see what a node burns in the step it ignites.
                continue;
            }
            let lost_sum: f64 = lost.iter().sum();
            worst_mass = worst_mass.max((mass_before - mass_after - lost_sum).abs() / mass_before);
            let scale = mass_before * 0.3;
            for a in 0..3 {
                worst = worst.max((after[a] - (before[a] - gone[a])).abs() / scale);
            }
        }
        assert!(
            lost_total > 0.2 * paper().areal_density() * 0.1 * 0.4,
            "{lost_total}"
        );
        // Measured: 3.3e-4 of the sheet's mass and momentum at worst in a
        // step (remeshing moves the cut inside a triangle a little: the
        // clamped level set is not linear in Y), 22% of it burnt.
        assert!(
            worst_mass < 1e-3,
            "mass off by {worst_mass:e} of the sheet's"
        );
        assert!(worst < 1e-3, "momentum off by {worst:e} of the sheet's");
    }

    /// A rectangle whose sides are not whole multiples of the lattice's
    /// square: the mesh is refined where its outline cuts the triangles, and
    /// the sheet weighs its area (straight sides are linear in the
    /// triangles, so only the corners' rounding is off).
    #[test]
    fn a_sheet_off_the_lattice_is_refined_along_its_outline_and_weighs_its_area() {
        let chart = SheetChart::new([0.0; 3], [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]).unwrap();
        let sheet = SheetMaterial::new("sheet", chart, [0.43, 0.27], 0.05, 2, None, 300.0).unwrap();
        let exact = 0.43 * 0.27;
        assert!(
            (sheet.area() - exact).abs() < 1e-3 * exact,
            "{}",
            sheet.area()
        );
        let finest = (0..sheet.mesh.elements().len()).filter(|&e| sheet.mesh.element_level(e) == 2);
        assert!(finest.count() > 0);
        check_conforming(&sheet.mesh).unwrap();
        let body = Deformable::sheet_from_material(&sheet.mesh, &sheet.chart, paper()).unwrap();
        let mass: f64 = body.masses().iter().sum();
        assert!((mass - paper().areal_density() * sheet.area()).abs() < 1e-12);
    }

    /// Fire stops at the prescore (the paper's Figure 12): however the mesh
    /// refines along the front, nothing outside it burns, and the vertices
    /// refinement makes there never ignite.
    #[test]
    fn the_front_stops_at_the_prescore_however_the_mesh_refines() {
        use meltburn_levelset::shapes::Cuboid;
        let ambient = 300.0;
        let law = quick_law(0.05, 1.0);
        let chart = flat_chart();
        // Only the left part, x < 0.33 (off the lattice lines), can burn.
        let prescore = Cuboid::new([-1.0, -1.0, -1.0], [0.33, 2.0, 1.0]).unwrap();
        let mut sheet = SheetMaterial::new(
            "sheet",
            chart,
            [1.0, 0.5],
            0.1,
            3,
            Some(Box::new(prescore)),
            ambient,
        )
        .unwrap();
        let mut body = Deformable::sheet_from_material(&sheet.mesh, &sheet.chart, paper()).unwrap();
        let capacity = sheet.mesh.vertex_capacity();
        let can_burn = (0..capacity as u32).map(|v| sheet.can_burn(v)).collect();
        let mut burning = SheetBurning::new(law, can_burn, ambient);
        for step in 0..60 {
            let t = f64::from(step) * 0.01;
            // Hot air everywhere.
            burning.advance(t, 0.01, |_| 2000.0);
            sheet
                .erode(&mut body, &mut burning, t + 0.01, 0.01)
                .unwrap();
        }
        for v in sheet.mesh.vertex_ids() {
            let x = sheet.chart.place(sheet.mesh.position(v));
            let node = &burning.nodes[v as usize];
            if x[0] > 0.33 {
                assert!(
                    node.ignited_at.is_none() && node.reaction == 0.0,
                    "{x:?} {node:?}"
                );
            }
        }
        // What burnt is the prescored strip, to the finest spacing.
        let lost = 0.5 - sheet.area();
        assert!((lost - 0.33 * 0.5).abs() < 0.5 * 0.1 / 8.0, "{lost}");
    }
}
