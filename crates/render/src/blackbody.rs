//! The colour of a blackbody: what hot gas glows like.
//!
//! Planck's law gives the spectral radiance of a blackbody at temperature `T`,
//!
//! ```text
//! B(lambda, T) = 2 h c^2 / lambda^5 / (exp(h c / (lambda k T)) - 1),
//! ```
//!
//! which is integrated against the CIE 1931 2-degree colour matching functions
//! (in the multi-lobe Gaussian fit of Wyman, Sloan and Shirley 2013, "Simple
//! analytic approximations to the CIE XYZ color matching functions") to CIE
//! XYZ, then taken to linear sRGB (D65). Nguyen, Fedkiw and Jensen (2002,
//! section 5) colour their fire the same way.

/// Planck's constant, J s.
const PLANCK: f64 = 6.626_070_15e-34;
/// Speed of light, m/s.
const LIGHT_SPEED: f64 = 299_792_458.0;
/// Boltzmann's constant, J/K.
const BOLTZMANN: f64 = 1.380_649e-23;

/// A piecewise Gaussian: width `left` below the mean, `right` above it.
fn lobe(lambda: f64, mean: f64, left: f64, right: f64) -> f64 {
    let s = if lambda < mean { left } else { right };
    (-0.5 * ((lambda - mean) / s).powi(2)).exp()
}

/// The CIE 1931 colour matching functions at `lambda` nanometres (Wyman, Sloan
/// and Shirley 2013, the multi-lobe fit).
pub fn color_matching(lambda: f64) -> [f64; 3] {
    [
        1.056 * lobe(lambda, 599.8, 37.9, 31.0) + 0.362 * lobe(lambda, 442.0, 16.0, 26.7)
            - 0.065 * lobe(lambda, 501.1, 20.4, 26.2),
        0.821 * lobe(lambda, 568.8, 46.9, 40.5) + 0.286 * lobe(lambda, 530.9, 16.3, 31.1),
        1.217 * lobe(lambda, 437.0, 11.8, 36.0) + 0.681 * lobe(lambda, 459.0, 26.0, 13.8),
    ]
}

/// Spectral radiance of a blackbody at `temperature` (K) and `lambda` (nm),
/// W / (sr m^3).
pub fn planck(lambda: f64, temperature: f64) -> f64 {
    let l = lambda * 1e-9;
    let exponent = PLANCK * LIGHT_SPEED / (l * BOLTZMANN * temperature);
    2.0 * PLANCK * LIGHT_SPEED * LIGHT_SPEED / l.powi(5) / exponent.exp_m1()
}

/// CIE XYZ of a blackbody at `temperature` (K), unnormalised: Planck's law
/// integrated against the colour matching functions from 380 to 780 nm.
pub fn xyz(temperature: f64) -> [f64; 3] {
    let step = 2.0;
    let mut sum = [0.0; 3];
    let mut lambda = 380.0;
    while lambda <= 780.0 {
        let b = planck(lambda, temperature);
        let m = color_matching(lambda);
        for c in 0..3 {
            sum[c] += b * m[c] * step;
        }
        lambda += step;
    }
    sum
}

/// Linear sRGB (D65 primaries) of the CIE XYZ colour `xyz`.
pub fn xyz_to_linear_srgb(xyz: [f64; 3]) -> [f64; 3] {
    let [x, y, z] = xyz;
    [
        3.2406 * x - 1.5372 * y - 0.4986 * z,
        -0.9689 * x + 1.8758 * y + 0.0415 * z,
        0.0557 * x - 0.2040 * y + 1.0570 * z,
    ]
}

/// The colour of a blackbody at `temperature` (K) in linear sRGB with unit
/// luminance (`Y = 1`), outside the gamut clipped to it.
pub fn chromaticity(temperature: f64) -> [f64; 3] {
    let c = xyz(temperature);
    let rgb = xyz_to_linear_srgb([c[0] / c[1], 1.0, c[2] / c[1]]);
    rgb.map(|v| v.max(0.0))
}

/// Blackbody colours tabulated over a range of temperatures, for lookups per
/// sample while rendering.
#[derive(Clone, Debug, PartialEq)]
pub struct BlackbodyRamp {
    lowest: f64,
    step: f64,
    colors: Vec<[f64; 3]>,
}

impl BlackbodyRamp {
    /// The ramp from `lowest` to `highest` kelvin in `entries` steps.
    pub fn new(lowest: f64, highest: f64, entries: usize) -> Self {
        let entries = entries.max(2);
        let step = (highest - lowest) / (entries - 1) as f64;
        let colors = (0..entries)
            .map(|i| chromaticity(lowest + step * i as f64))
            .collect();
        Self {
            lowest,
            step,
            colors,
        }
    }

    /// The glow of a blackbody from `lowest` to `highest` kelvin in
    /// `entries` steps, in linear sRGB, with luminance relative to a
    /// blackbody at `brightest` kelvin: `Y(T) / Y(brightest)` times the
    /// unit-luminance colour. Visible luminance climbs far faster than
    /// `T^4`: gas at 1200 K glows 3e-4 as bright as at 2000 K, at 1600 K
    /// 0.046 (Nguyen, Fedkiw and Jensen 2002, section 5, light their fire
    /// by Planck's law in the same way).
    pub fn glowing(lowest: f64, highest: f64, entries: usize, brightest: f64) -> Self {
        let mut ramp = Self::new(lowest, highest, entries);
        let reference = xyz(brightest)[1];
        for (i, color) in ramp.colors.iter_mut().enumerate() {
            let luminance = xyz(lowest + ramp.step * i as f64)[1] / reference;
            *color = color.map(|c| c * luminance);
        }
        ramp
    }

    /// The lowest temperature tabulated, K.
    pub fn lowest(&self) -> f64 {
        self.lowest
    }

    /// The colour at `temperature` (K), clamped to the ramp: of unit
    /// luminance, or relative to the brightest ([`BlackbodyRamp::glowing`]).
    pub fn at(&self, temperature: f64) -> [f64; 3] {
        let last = self.colors.len() - 1;
        let x = ((temperature - self.lowest) / self.step).clamp(0.0, last as f64);
        let i = (x.floor() as usize).min(last - 1);
        let f = x - i as f64;
        std::array::from_fn(|c| (1.0 - f) * self.colors[i][c] + f * self.colors[i + 1][c])
    }
}

impl Default for BlackbodyRamp {
    /// Flame temperatures: 600 to 4000 K.
    fn default() -> Self {
        Self::new(600.0, 4000.0, 256)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Planckian locus in CIE xy, Kim, Kim, Lee, Nam and Han (2002),
    /// "Design of advanced color temperature control system for HDTV
    /// applications", the cubic fits valid from 1667 K to 25000 K.
    fn kim_locus(t: f64) -> (f64, f64) {
        let x = if t <= 4000.0 {
            -0.266_123_9e9 / t.powi(3) - 0.234_358_9e6 / t.powi(2) + 0.877_695_6e3 / t + 0.179_910
        } else {
            -3.025_846_9e9 / t.powi(3) + 2.107_037_9e6 / t.powi(2) + 0.222_634_7e3 / t + 0.240_390
        };
        let y = if t <= 2222.0 {
            -1.106_381_4 * x.powi(3) - 1.348_110_20 * x.powi(2) + 2.185_558_32 * x - 0.202_196_83
        } else if t <= 4000.0 {
            -0.954_947_6 * x.powi(3) - 1.374_185_93 * x.powi(2) + 2.091_370_15 * x - 0.167_488_67
        } else {
            3.081_758_0 * x.powi(3) - 5.873_386_70 * x.powi(2) + 3.751_129_97 * x - 0.370_014_83
        };
        (x, y)
    }

    /// Within 0.004 in x and y: the multi-lobe fit's red tail shifts the
    /// coolest flames by about 0.003, well under a visible difference.
    #[test]
    fn the_blackbody_lies_on_the_planckian_locus() {
        for t in [1700.0, 2000.0, 3000.0, 4500.0, 6500.0, 10000.0] {
            let c = xyz(t);
            let sum = c[0] + c[1] + c[2];
            let (x, y) = (c[0] / sum, c[1] / sum);
            let (kx, ky) = kim_locus(t);
            println!("{t} K: ({x:.4}, {y:.4}), Kim et al. ({kx:.4}, {ky:.4})");
            assert!(
                (x - kx).abs() < 4e-3 && (y - ky).abs() < 4e-3,
                "{t} K: ({x:.4}, {y:.4}) against Kim et al. ({kx:.4}, {ky:.4})"
            );
        }
    }

    #[test]
    fn flames_are_red_to_yellow_and_6500_k_is_white() {
        let red = chromaticity(1200.0);
        assert!(red[0] > 2.0 * red[1] && red[1] > red[2], "{red:?}");
        let white = chromaticity(6504.0);
        for c in white {
            assert!((c - 1.0).abs() < 0.08, "{white:?}");
        }
        let ramp = BlackbodyRamp::default();
        let looked_up = ramp.at(1800.0);
        let exact = chromaticity(1800.0);
        for c in 0..3 {
            assert!((looked_up[c] - exact[c]).abs() < 1e-2 * exact[c].max(0.05));
        }
        assert_eq!(ramp.at(1.0), ramp.at(600.0));
    }

    /// A glowing ramp is the colour ramp scaled by the ratio of Planck's
    /// visible luminance to the brightest temperature's: 1 there, and
    /// between Wien's approximation of that ratio at one wavelength,
    /// `exp(c2 / (lambda T_b) - c2 / (lambda T))`, at 555 nm (the eye's
    /// peak) and at 650 nm (the red the eye still sees, where a flame's
    /// light is).
    #[test]
    fn cooler_gas_glows_as_much_less_as_a_blackbody_does() {
        let colors = BlackbodyRamp::new(600.0, 4000.0, 341);
        let glowing = BlackbodyRamp::glowing(600.0, 4000.0, 341, 2000.0);
        let luminance = |c: [f64; 3]| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
        assert!((luminance(glowing.at(2000.0)) - luminance(colors.at(2000.0))).abs() < 1e-9);
        let ratio = |t: f64| luminance(glowing.at(t)) / luminance(colors.at(t));
        // The second radiation constant c2 = h c / k.
        let c2 = PLANCK * LIGHT_SPEED / BOLTZMANN;
        let wien = |t: f64, lambda: f64| (c2 / (lambda * 2000.0) - c2 / (lambda * t)).exp();
        for t in [1200.0, 1600.0] {
            let r = ratio(t);
            assert!(wien(t, 555e-9) < r && r < wien(t, 650e-9), "{t} K: {r}");
        }
        assert!(ratio(1200.0) < 1e-3);
    }
}
