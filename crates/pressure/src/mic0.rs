//! The modified incomplete Cholesky preconditioner MIC(0).

use crate::PoissonSystem;
use crate::preconditioner::Preconditioner;

/// Share of the dropped fill moved onto the diagonal (1 is full modification).
const MODIFICATION: f64 = 0.97;
/// A pivot smaller than this share of the diagonal falls back to the diagonal.
const SAFETY: f64 = 0.25;

/// `M = (F + E) E^-1 (F + E)^T`, where `F` is the strictly lower part of `A` and
/// `E` the diagonal chosen so that `M` matches `A`'s row sums up to the
/// modification factor: incomplete Cholesky with no fill, modified (Gustafsson
/// 1978), in the form of Bridson, *Fluid Simulation for Computer Graphics*,
/// section 5.3, for any dimension.
#[derive(Debug)]
pub struct Mic0 {
    system_id: u64,
    /// `E_c^{-1/2}` per cell (zero off the unknowns).
    inverse_sqrt_pivot: Vec<f64>,
    /// The forward substitution's result.
    scratch: Vec<f64>,
}

impl<const D: usize> Preconditioner<D> for Mic0 {
    const NAME: &'static str = "mic-pcg";

    fn build(system: &PoissonSystem<D>) -> Self {
        let n = system.cell_count();
        let strides = system.strides();
        let diagonal = system.diagonal();
        let mut precon = vec![0.0; n];
        for c in 0..n {
            if !system.is_unknown(c) {
                continue;
            }
            let mut e = diagonal[c];
            for (a, &s) in strides.iter().enumerate() {
                let w = system.coupling(a)[c];
                if w == 0.0 {
                    continue;
                }
                let lower = c - s;
                let t = w * precon[lower];
                e -= t * t;
                let mut others = 0.0;
                for (b, &sb) in strides.iter().enumerate() {
                    if b != a && lower + sb < n {
                        others += system.coupling(b)[lower + sb];
                    }
                }
                e -= MODIFICATION * w * others * precon[lower] * precon[lower];
            }
            if e < SAFETY * diagonal[c] {
                e = diagonal[c];
            }
            // A fluid cell walled in on every side has an empty row: its equation
            // is 0 = 0 once the right-hand side is compatible.
            precon[c] = if e > 0.0 { 1.0 / e.sqrt() } else { 0.0 };
        }
        Self {
            system_id: system.id(),
            inverse_sqrt_pivot: precon,
            scratch: vec![0.0; n],
        }
    }

    fn system_id(&self) -> u64 {
        self.system_id
    }

    /// `z = M^-1 r`, by a forward and a backward substitution.
    fn apply(&mut self, system: &PoissonSystem<D>, r: &[f64], z: &mut [f64]) {
        let q = &mut self.scratch;
        let n = system.cell_count();
        let strides = system.strides();
        let p = &self.inverse_sqrt_pivot;
        for c in 0..n {
            if !system.is_unknown(c) {
                q[c] = 0.0;
                continue;
            }
            let mut t = r[c];
            for (a, &s) in strides.iter().enumerate() {
                let w = system.coupling(a)[c];
                if w != 0.0 {
                    t += w * p[c - s] * q[c - s];
                }
            }
            q[c] = t * p[c];
        }
        for c in (0..n).rev() {
            if !system.is_unknown(c) {
                z[c] = 0.0;
                continue;
            }
            let mut t = q[c];
            for (a, &s) in strides.iter().enumerate() {
                if c + s < n {
                    let w = system.coupling(a)[c + s];
                    if w != 0.0 {
                        t += w * p[c] * z[c + s];
                    }
                }
            }
            z[c] = t * p[c];
        }
    }
}
