//! Body forces on the MAC grid: buoyancy and vorticity confinement.

use meltburn_levelset::{Array, MacVelocity};

/// Buoyancy of hot, smoky gas in the Boussinesq approximation:
///
/// ```text
/// f = g ( alpha s - beta (T - T_ambient) )
/// ```
///
/// per unit mass, with `g` the gravity vector, `s` the smoke density (soot mass
/// fraction, dimensionless), `alpha` how much heavier smoke makes the gas, and
/// `beta` the thermal expansion coefficient (1/K; `1 / T_ambient` for an ideal
/// gas). Fedkiw, Stam and Jensen (2001), equation 8, with its constants given
/// physical units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Buoyancy<const D: usize> {
    /// Gravity, m/s^2.
    pub gravity: [f64; D],
    /// Weight of smoke per unit density (`alpha`).
    pub smoke_weight: f64,
    /// Thermal expansion coefficient (`beta`), 1/K.
    pub thermal_expansion: f64,
    /// Temperature of the surrounding air, K.
    pub ambient_temperature: f64,
}

impl<const D: usize> Buoyancy<D> {
    /// The acceleration of gas with smoke density `s` at temperature `t`, along `axis`.
    #[inline]
    pub fn acceleration(&self, axis: usize, s: f64, t: f64) -> f64 {
        self.gravity[axis]
            * (self.smoke_weight * s - self.thermal_expansion * (t - self.ambient_temperature))
    }

    /// Adds `dt f` to every face, with `s` and `T` averaged from the cells on
    /// either side of the face (the one cell at a domain wall).
    pub fn apply(
        &self,
        velocity: &mut MacVelocity<D>,
        density: &Array<f32, D>,
        temperature: &Array<f32, D>,
        dt: f64,
    ) {
        for a in 0..D {
            if self.gravity[a] == 0.0 {
                continue;
            }
            let n = density.shape()[a];
            velocity.component_mut(a).par_update(|face, u| {
                let mut lower = face;
                lower[a] = face[a].saturating_sub(1);
                let mut upper = face;
                upper[a] = face[a].min(n - 1);
                let s = 0.5 * (f64::from(density[lower]) + f64::from(density[upper]));
                let t = 0.5 * (f64::from(temperature[lower]) + f64::from(temperature[upper]));
                *u += (dt * self.acceleration(a, s, t)) as f32;
            });
        }
    }
}

/// Vorticity confinement (Fedkiw, Stam and Jensen 2001, equations 9-11): puts
/// back the small-scale swirl that numerical dissipation removes,
///
/// ```text
/// omega = curl u,   N = grad|omega| / |grad|omega||,   f = epsilon dx (N x omega),
/// ```
///
/// computed at cell centres with central differences and averaged to the faces.
/// In 2D, `omega` is the scalar `dv/dx - du/dy` (the z component of a 3D curl)
/// and the same formula applies.
#[derive(Debug)]
pub struct VorticityConfinement<const D: usize> {
    /// Cell-centred velocity, padded to three components.
    centred: Array<[f32; 3], D>,
    /// Cell-centred vorticity, three components (only z in 2D).
    vorticity: Array<[f32; 3], D>,
    magnitude: Array<f32, D>,
    force: Array<[f32; 3], D>,
}

/// Central difference along `axis` of the cell array given by `at`, one sided at
/// the walls.
#[inline]
fn derivative<const D: usize>(
    shape: [usize; D],
    index: [usize; D],
    axis: usize,
    dx: f64,
    at: impl Fn([usize; D]) -> f64,
) -> f64 {
    if axis >= D || shape[axis] < 2 {
        return 0.0;
    }
    let mut lo = index;
    let mut hi = index;
    lo[axis] = index[axis].saturating_sub(1);
    hi[axis] = (index[axis] + 1).min(shape[axis] - 1);
    let span = (hi[axis] - lo[axis]) as f64 * dx;
    (at(hi) - at(lo)) / span
}

impl<const D: usize> VorticityConfinement<D> {
    /// Workspace for a grid of `cells`.
    pub fn new(cells: [usize; D]) -> Self {
        Self {
            centred: Array::new(cells, [0.0; 3]),
            vorticity: Array::new(cells, [0.0; 3]),
            magnitude: Array::new(cells, 0.0),
            force: Array::new(cells, [0.0; 3]),
        }
    }

    /// Adds `dt f` with strength `epsilon` to `velocity`. Cells where `solid`
    /// holds get no force.
    pub fn apply(&mut self, velocity: &mut MacVelocity<D>, epsilon: f64, dt: f64, solid: &[bool]) {
        if epsilon == 0.0 {
            return;
        }
        let dx = velocity.grid().dx();
        let shape = velocity.grid().cells();
        {
            let u = &*velocity;
            self.centred.par_update(|index, value| {
                let mut v = [0.0f32; 3];
                for (a, component) in v.iter_mut().enumerate().take(D) {
                    let mut upper = index;
                    upper[a] += 1;
                    *component = 0.5 * (u.component(a)[index] + u.component(a)[upper]);
                }
                *value = v;
            });
        }
        let centred = &self.centred;
        let component = |b: usize| move |i: [usize; D]| f64::from(centred[i][b]);
        self.vorticity.par_update(|index, w| {
            let d = |axis: usize, b: usize| derivative(shape, index, axis, dx, component(b));
            *w = [
                (d(1, 2) - d(2, 1)) as f32,
                (d(2, 0) - d(0, 2)) as f32,
                (d(0, 1) - d(1, 0)) as f32,
            ];
        });
        let vorticity = &self.vorticity;
        self.magnitude.par_update(|index, m| {
            let w = vorticity[index];
            *m = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
        });
        let magnitude = &self.magnitude;
        let strides = magnitude.strides();
        self.force.par_update(|index, f| {
            let c: usize = (0..D).map(|a| index[a] * strides[a]).sum();
            if solid[c] {
                *f = [0.0; 3];
                return;
            }
            let mut n = [0.0f64; 3];
            for (a, na) in n.iter_mut().enumerate().take(D) {
                *na = derivative(shape, index, a, dx, |i| f64::from(magnitude[i]));
            }
            let length = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            // Where |omega| is flat there is no direction to confine toward.
            if length < 1e-12 / dx {
                *f = [0.0; 3];
                return;
            }
            let n = n.map(|v| v / length);
            let w = vorticity[index].map(f64::from);
            let scale = epsilon * dx;
            *f = [
                (scale * (n[1] * w[2] - n[2] * w[1])) as f32,
                (scale * (n[2] * w[0] - n[0] * w[2])) as f32,
                (scale * (n[0] * w[1] - n[1] * w[0])) as f32,
            ];
        });
        let force = &self.force;
        for a in 0..D {
            let n = shape[a];
            velocity.component_mut(a).par_update(|face, u| {
                let mut lower = face;
                lower[a] = face[a].saturating_sub(1);
                let mut upper = face;
                upper[a] = face[a].min(n - 1);
                let f = 0.5 * (f64::from(force[lower][a]) + f64::from(force[upper][a]));
                *u += (dt * f) as f32;
            });
        }
    }

    /// The cell-centred vorticity of the last [`VorticityConfinement::apply`].
    pub fn vorticity(&self) -> &Array<[f32; 3], D> {
        &self.vorticity
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use meltburn_levelset::Grid;

    #[test]
    fn buoyancy_of_hot_gas_points_up_and_smoke_pulls_down() {
        let b = Buoyancy {
            gravity: [0.0, -9.81],
            smoke_weight: 0.5,
            thermal_expansion: 1.0 / 300.0,
            ambient_temperature: 300.0,
        };
        assert!((b.acceleration(1, 0.0, 600.0) - 9.81).abs() < 1e-12);
        assert!((b.acceleration(1, 1.0, 300.0) + 0.5 * 9.81).abs() < 1e-12);
        assert_eq!(b.acceleration(0, 1.0, 600.0), 0.0);
    }

    #[test]
    fn solid_rotation_has_vorticity_twice_its_angular_speed_and_no_confinement_force() {
        // u = Omega (-y, x): curl = 2 Omega everywhere, |omega| uniform, so N is
        // undefined and the force vanishes (confinement acts only on gradients).
        let grid = Grid::new([-1.0, -1.0], [1.0, 1.0], [16, 16]).unwrap();
        let mut u = MacVelocity::zeros(&grid);
        let omega = 1.5;
        for a in 0..2 {
            let g = grid.clone();
            u.component_mut(a).par_update(|f, v| {
                let [x, y] = g.face_center(a, f);
                *v = if a == 0 { -omega * y } else { omega * x } as f32;
            });
        }
        let before = u.clone();
        let mut vc = VorticityConfinement::new(grid.cells());
        vc.apply(&mut u, 2.0, 0.1, &vec![false; 256]);
        let w = vc.vorticity()[[7, 9]];
        assert!((f64::from(w[2]) - 2.0 * omega).abs() < 1e-5);
        assert_eq!((w[0], w[1]), (0.0, 0.0));
        for a in 0..2 {
            for (x, y) in u
                .component(a)
                .as_slice()
                .iter()
                .zip(before.component(a).as_slice())
            {
                assert!((x - y).abs() < 1e-5);
            }
        }
    }

    #[test]
    fn confinement_spins_a_vortex_up() {
        // A Gaussian vortex: the force points along the flow, adding kinetic energy.
        let grid = Grid::new([-1.0, -1.0, -0.25], [1.0, 1.0, 0.25], [32, 32, 8]).unwrap();
        let mut u = MacVelocity::zeros(&grid);
        for a in 0..2 {
            let g = grid.clone();
            u.component_mut(a).par_update(|f, v| {
                let [x, y, _] = g.face_center(a, f);
                let s = (-(x * x + y * y) / 0.08).exp();
                *v = if a == 0 { -y * s } else { x * s } as f32;
            });
        }
        let energy = |u: &MacVelocity<3>| -> f64 {
            (0..3)
                .map(|a| {
                    u.component(a)
                        .as_slice()
                        .iter()
                        .map(|v| f64::from(*v).powi(2))
                        .sum::<f64>()
                })
                .sum()
        };
        let before = energy(&u);
        let mut vc = VorticityConfinement::new(grid.cells());
        vc.apply(&mut u, 1.0, 0.05, &vec![false; 32 * 32 * 8]);
        assert!(energy(&u) > 1.001 * before);
    }
}
