//! Feature extractors: pure functions (or small structs holding reusable FFT plans and
//! scratch) over borrowed channel slices, one `&[f32]` per channel at its native rate.
//! None depends on the dataset crate; each cites the paper and equation it implements.
//!
//! | module | paper | output |
//! |---|---|---|
//! | [`moments`] | 001, Sec. III-D | mean, std, skewness, kurtosis per channel |
//! | [`fft_band`] | 003, Sec. III | FFT magnitudes over a band (3–30 Hz) |
//! | [`rms`] | 000, Sec. II | RMS per channel, 3 log RMS ratios |
//! | [`spectrogram`] | 001, eq. 1–7 | `[Nwind, Nfreq, Nc]` multichannel spectrogram |
//! | [`imu_diff`] | 004 | 10 × 9 IMU difference features |
//! | [`spectral`] | 004 | calibrated reflectance `(raw − dark)/(light − dark)` |
//! | [`colour`] | 000, 002 | 8×8×8 RGB histogram; CAM16-UCS J'a'b', ΔE |
//! | [`roughness`] | 002, eq. 12 | traversal cost `exp(8 · mean ‖(ax, ay)‖)` |

pub mod colour;
pub mod fft_band;
pub mod imu_diff;
pub mod moments;
pub mod rms;
pub mod roughness;
pub mod spectral;
pub mod spectrogram;

use crate::error::{ModelError, Result};

/// Errors unless `out.len() == expected`.
pub(crate) fn check_out(out: &[f32], expected: usize) -> Result<()> {
    if out.len() == expected {
        Ok(())
    } else {
        Err(ModelError::LengthMismatch {
            what: "feature output buffer",
            expected,
            got: out.len(),
        })
    }
}

/// Errors on an empty or non-finite channel.
pub(crate) fn check_channel(c: usize, x: &[f32], min_len: usize) -> Result<()> {
    if x.len() < min_len {
        return Err(ModelError::input(format!(
            "channel {c} has {} samples, needs at least {min_len}",
            x.len()
        )));
    }
    if let Some(p) = x.iter().position(|v| !v.is_finite()) {
        return Err(ModelError::NonFinite {
            what: "channel samples",
            row: c,
            col: p,
        });
    }
    Ok(())
}
