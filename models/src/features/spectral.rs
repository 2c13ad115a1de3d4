//! Spectral calibration of paper 004 (VAST): reflectance `(raw − dark)/(light − dark)`
//! per wavelength, clamped to `[0, 1]`, with readings near the dark reference flagged so
//! the caller can discard them (the paper discards them).
//!
//! A reading is "near dark" when its mean signal above dark is below `dark_fraction`
//! (e.g. 0.05) of the mean reference span `light − dark`. Wavelengths whose span is not
//! positive give reflectance 0 (no division by zero).

use super::check_out;
use crate::error::{ModelError, Result};

/// Outcome of [`calibrate_into`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Calibration {
    /// The reading is close to the dark reference (discard it).
    pub near_dark: bool,
    /// Wavelengths whose reference span `light − dark` was not positive.
    pub degenerate_bins: usize,
}

/// Calibrates `raw` against `dark` and `light` (same length) into `out`.
pub fn calibrate_into(
    raw: &[f32],
    dark: &[f32],
    light: &[f32],
    dark_fraction: f32,
    out: &mut [f32],
) -> Result<Calibration> {
    let n = raw.len();
    if n == 0 {
        return Err(ModelError::input("empty spectrum"));
    }
    for (what, v) in [("dark reference", dark), ("light reference", light)] {
        if v.len() != n {
            return Err(ModelError::LengthMismatch {
                what,
                expected: n,
                got: v.len(),
            });
        }
    }
    check_out(out, n)?;
    if let Some(p) = raw
        .iter()
        .chain(dark)
        .chain(light)
        .position(|v| !v.is_finite())
    {
        return Err(ModelError::NonFinite {
            what: "spectrum",
            row: p / n,
            col: p % n,
        });
    }
    let (mut sig, mut span, mut degenerate) = (0.0f64, 0.0f64, 0);
    for i in 0..n {
        let s = light[i] as f64 - dark[i] as f64;
        let r = raw[i] as f64 - dark[i] as f64;
        sig += r;
        span += s.max(0.0);
        out[i] = if s > 0.0 {
            (r / s).clamp(0.0, 1.0) as f32
        } else {
            degenerate += 1;
            0.0
        };
    }
    Ok(Calibration {
        near_dark: sig <= dark_fraction as f64 * span,
        degenerate_bins: degenerate,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn calibrates_clamps_and_flags() {
        let mut out = [0.0; 3];
        let c = calibrate_into(
            &[5.0, 20.0, -1.0],
            &[0.0, 0.0, 0.0],
            &[10.0, 10.0, 10.0],
            0.05,
            &mut out,
        )
        .unwrap();
        assert_eq!(out, [0.5, 1.0, 0.0]);
        assert!(!c.near_dark);
        let c = calibrate_into(
            &[0.1, 0.1, 0.1],
            &[0.0; 3],
            &[10.0, 10.0, 0.0],
            0.05,
            &mut out,
        )
        .unwrap();
        assert!(c.near_dark);
        assert_eq!(c.degenerate_bins, 1);
        assert!(calibrate_into(&[1.0], &[0.0, 0.0], &[1.0], 0.05, &mut out[..1]).is_err());
    }
}
