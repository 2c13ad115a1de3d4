//! Colour features of image patches.
//!
//! - Paper 000 (Sec. IV): the 8 × 8 × 8 RGB histogram of a patch (32 × 32 pixels in the
//!   paper), 512 features (counts or fractions); bin `(r>>5)·64 + (g>>5)·8 + (b>>5)`.
//! - Paper 002 (eq. 6 and Sec. III-A): CAM16-UCS `J'a'b'` (Li et al. 2017) of sRGB pixels,
//!   patch means, and the chromatic difference `ΔE = sqrt(Δa'² + Δb'²)` (J' ignored
//!   against illumination changes).
//! - Paper 002 (Sec. III-A, Fig. 2): the traditional alternative, CIE L*a*b* (D65 white)
//!   with the Euclidean CIE76 `ΔE*ab`, as `colour.convert(RGB, 'sRGB', 'CIE Lab')` of
//!   colour-science 0.4.7 computes it (times 100: colour-science scales L* to 0–1).
//!
//! The CAM16 viewing conditions match `colour.convert(RGB, 'sRGB', 'CAM16UCS')` of
//! colour-science 0.4.7: sRGB (IEC 61966-2-1 decoding, matrix
//! `[[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]]`),
//! white `XYZ_w` = D65 (x, y = 0.3127, 0.3290) scaled to Y = 100, adapting luminance
//! `L_A = 64/π · 0.2 cd/m²`, background `Y_b = 20`, average surround (F = 1, c = 0.69,
//! N_c = 1), illuminant not discounted. Output is on the reference scale (J' in 0–100);
//! colour-science's `convert` returns the same values divided by 100.

use super::check_out;
use crate::error::{ModelError, Result};

/// Histogram bins.
pub const HIST_BINS: usize = 512;

/// Refuses a patch that is not a non-empty run of interleaved RGB bytes.
fn check_rgb(pixels: &[u8]) -> Result<()> {
    if pixels.is_empty() || !pixels.len().is_multiple_of(3) {
        return Err(ModelError::input(format!(
            "patch needs a non-zero multiple of 3 bytes (RGB), got {}",
            pixels.len()
        )));
    }
    Ok(())
}

/// 8×8×8 RGB histogram of interleaved `RGB` bytes (`pixels.len()` a non-zero multiple of
/// 3) into `out` (512): pixel counts, or fractions summing to 1 when `normalize`. Paper
/// 000's RBF width σ = 7 (`svm-paper000`) is on the scale of counts in a 32 × 32 patch
/// (1024 pixels); on fractions every pair of patches would be within σ of each other.
pub fn rgb_histogram_into(pixels: &[u8], normalize: bool, out: &mut [f32]) -> Result<()> {
    check_out(out, HIST_BINS)?;
    check_rgb(pixels)?;
    out.iter_mut().for_each(|v| *v = 0.0);
    let n = pixels.len() / 3;
    let w = if normalize { 1.0 / n as f32 } else { 1.0 };
    for p in pixels.chunks_exact(3) {
        out[((p[0] >> 5) as usize) * 64 + ((p[1] >> 5) as usize) * 8 + (p[2] >> 5) as usize] += w;
    }
    Ok(())
}

const M16: [[f64; 3]; 3] = [
    [0.401288, 0.650173, -0.051461],
    [-0.250268, 1.204414, 0.045854],
    [-0.002079, 0.048952, 0.953127],
];
const SRGB_TO_XYZ: [[f64; 3]; 3] = [
    [0.4124, 0.3576, 0.1805],
    [0.2126, 0.7152, 0.0722],
    [0.0193, 0.1192, 0.9505],
];

fn mul(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
}

/// Precomputed CAM16 viewing-condition terms.
#[derive(Clone, Debug)]
pub struct Cam16Ucs {
    d_rgb: [f64; 3],
    f_l: f64,
    n: f64,
    n_bb: f64,
    z: f64,
    a_w: f64,
    c: f64,
    n_c: f64,
}

fn compress(v: f64, f_l: f64) -> f64 {
    let x = (f_l * v.abs() / 100.0).powf(0.42);
    400.0 * v.signum() * x / (27.13 + x) + 0.1
}

impl Default for Cam16Ucs {
    fn default() -> Self {
        Self::srgb_default()
    }
}

impl Cam16Ucs {
    /// The colour-science `sRGB → CAM16UCS` viewing conditions (module docs).
    pub fn srgb_default() -> Self {
        let (x, y) = (0.3127, 0.3290);
        let xyz_w = [x / y * 100.0, 100.0, (1.0 - x - y) / y * 100.0];
        let l_a = 64.0 / std::f64::consts::PI * 0.2;
        let (y_b, f, c, n_c): (f64, f64, f64, f64) = (20.0, 1.0, 0.69, 1.0);
        let y_w = xyz_w[1];
        let n = y_b / y_w;
        let k = 1.0 / (5.0 * l_a + 1.0);
        let k4 = k.powi(4);
        let f_l = 0.2 * k4 * (5.0 * l_a) + 0.1 * (1.0 - k4).powi(2) * (5.0 * l_a).cbrt();
        let n_bb = 0.725 * (1.0 / n).powf(0.2);
        let z = 1.48 + n.sqrt();
        let d = (f * (1.0 - (1.0 / 3.6) * ((-l_a - 42.0) / 92.0).exp())).clamp(0.0, 1.0);
        let rgb_w = mul(&M16, xyz_w);
        let d_rgb = [0, 1, 2].map(|i| d * y_w / rgb_w[i] + 1.0 - d);
        let aw = [0, 1, 2].map(|i| compress(d_rgb[i] * rgb_w[i], f_l));
        let a_w = (2.0 * aw[0] + aw[1] + aw[2] / 20.0 - 0.305) * n_bb;
        Self {
            d_rgb,
            f_l,
            n,
            n_bb,
            z,
            a_w,
            c,
            n_c,
        }
    }

    /// CAM16-UCS `[J', a', b']` of CIE XYZ (Y of the white = 100).
    pub fn from_xyz(&self, xyz: [f64; 3]) -> [f64; 3] {
        let rgb = mul(&M16, xyz);
        let ra = [0, 1, 2].map(|i| compress(self.d_rgb[i] * rgb[i], self.f_l));
        let a = ra[0] - 12.0 * ra[1] / 11.0 + ra[2] / 11.0;
        let b = (ra[0] + ra[1] - 2.0 * ra[2]) / 9.0;
        let h = b.atan2(a).to_degrees().rem_euclid(360.0);
        let e_t = 0.25 * ((h.to_radians() + 2.0).cos() + 3.8);
        let big_a = (2.0 * ra[0] + ra[1] + ra[2] / 20.0 - 0.305) * self.n_bb;
        let ratio = big_a / self.a_w;
        let j = 100.0 * ratio.signum() * ratio.abs().powf(self.c * self.z);
        let t = (50000.0 / 13.0) * self.n_c * self.n_bb * e_t * a.hypot(b)
            / (ra[0] + ra[1] + 21.0 / 20.0 * ra[2]);
        let cc = t.signum()
            * t.abs().powf(0.9)
            * (j / 100.0).abs().sqrt()
            * (1.64 - 0.29f64.powf(self.n)).powf(0.73);
        let m = cc * self.f_l.powf(0.25);
        // Li et al. 2017 UCS: c1 = 0.007, c2 = 0.0228.
        let jp = 1.7 * j / (1.0 + 0.007 * j);
        let mp = (1.0 + 0.0228 * m).ln() / 0.0228;
        [jp, mp * h.to_radians().cos(), mp * h.to_radians().sin()]
    }

    /// CAM16-UCS of an sRGB colour with components in `[0, 1]`.
    pub fn from_srgb(&self, rgb: [f64; 3]) -> [f64; 3] {
        self.from_xyz(srgb_to_xyz(rgb))
    }

    /// Mean `J'a'b'` of a patch of interleaved 8-bit RGB pixels (`len` a non-zero multiple
    /// of 3). A 256-entry table would not help: the transform is not separable.
    pub fn patch_mean(&self, pixels: &[u8]) -> Result<[f64; 3]> {
        check_rgb(pixels)?;
        let mut s = [0.0; 3];
        for p in pixels.chunks_exact(3) {
            let v = self.from_srgb([p[0], p[1], p[2]].map(|c| c as f64 / 255.0));
            for k in 0..3 {
                s[k] += v[k];
            }
        }
        let n = (pixels.len() / 3) as f64;
        Ok(s.map(|v| v / n))
    }
}

/// CIE XYZ (Y of the white = 100) of an sRGB colour with components in `[0, 1]`
/// (IEC 61966-2-1 decoding, then the sRGB matrix of the module docs).
pub fn srgb_to_xyz(rgb: [f64; 3]) -> [f64; 3] {
    let lin = rgb.map(|v| {
        if v <= 0.04045 {
            v / 12.92
        } else {
            ((v + 0.055) / 1.055).powf(2.4)
        }
    });
    mul(&SRGB_TO_XYZ, lin).map(|v| v * 100.0)
}

/// CIE 1976 L*a*b* of an sRGB colour with components in `[0, 1]`, white D65
/// (x, y = 0.3127, 0.3290), L* in 0–100: `f(t) = t^(1/3)` above (24/116)³, else
/// `(841/108) t + 16/116`.
pub fn lab_from_srgb(rgb: [f64; 3]) -> [f64; 3] {
    let (x, y) = (0.3127, 0.3290);
    let white = [x / y * 100.0, 100.0, (1.0 - x - y) / y * 100.0];
    let xyz = srgb_to_xyz(rgb);
    let f = |t: f64| {
        if t > (24.0f64 / 116.0).powi(3) {
            t.cbrt()
        } else {
            841.0 / 108.0 * t + 16.0 / 116.0
        }
    };
    let [fx, fy, fz] = [0, 1, 2].map(|i| f(xyz[i] / white[i]));
    [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
}

/// CIE76 colour difference `ΔE*ab`: the Euclidean distance of two L*a*b* values.
pub fn cie76_delta_e(p: [f64; 3], q: [f64; 3]) -> f64 {
    ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
}

/// Chromatic difference `sqrt(Δa'² + Δb'²)` of two `J'a'b'` values (paper 002).
pub fn chromatic_delta_e(p: [f64; 3], q: [f64; 3]) -> f64 {
    (p[1] - q[1]).hypot(p[2] - q[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histogram_sums_to_one_and_bins_right() {
        let mut h = [0.0; HIST_BINS];
        rgb_histogram_into(&[255, 0, 0, 255, 0, 0, 0, 0, 255, 40, 40, 40], true, &mut h).unwrap();
        assert!((h.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        assert_eq!(h[7 * 64], 0.5);
        assert_eq!(h[7], 0.25);
        assert_eq!(h[64 + 8 + 1], 0.25);
        assert!(rgb_histogram_into(&[1, 2], true, &mut h).is_err());
        rgb_histogram_into(&[255, 0, 0, 255, 0, 0], false, &mut h).unwrap();
        assert_eq!(h[7 * 64], 2.0);
    }

    #[test]
    fn white_is_achromatic_and_bright() {
        let c = Cam16Ucs::srgb_default();
        let w = c.from_srgb([1.0, 1.0, 1.0]);
        // The adopted white has J = 100 → J' = 170/1.7 = 100; chroma near 0 (D < 1).
        assert!((w[0] - 100.0).abs() < 0.5, "{w:?}");
        assert!(chromatic_delta_e(w, [0.0; 3]) < 3.0, "{w:?}");
        let red = c.from_srgb([1.0, 0.0, 0.0]);
        assert!(red[1] > 20.0, "{red:?}");
        assert!(c.patch_mean(&[]).is_err());
    }

    #[test]
    fn lab_of_white_black_and_red() {
        let w = lab_from_srgb([1.0, 1.0, 1.0]);
        assert!(
            (w[0] - 100.0).abs() < 1e-2 && w[1].abs() < 0.1 && w[2].abs() < 0.1,
            "{w:?}"
        );
        assert_eq!(lab_from_srgb([0.0; 3]), [0.0; 3]);
        let red = lab_from_srgb([1.0, 0.0, 0.0]);
        assert!(
            (red[0] - 53.2).abs() < 0.2 && (red[1] - 80.1).abs() < 0.3,
            "{red:?}"
        );
        assert_eq!(cie76_delta_e([0.0, 3.0, 0.0], [0.0, 0.0, 4.0]), 5.0);
    }
}
