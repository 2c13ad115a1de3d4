//! RMS energy features of paper 000 (Sec. II): the RMS of each channel over a window of
//! W samples (W = 128 in the project's reproduction), and the
//! three log-ratio features used for clustering, which cancel the speed dependence of
//! vibration energy: `log RMS(roll rate)/RMS(ay)`, `log RMS(pitch rate)/RMS(ax)`,
//! `log RMS(ax)/speed`.
//!
//! [`rms`] is `sqrt(Σx²/n)` of the samples as given; [`rms_ac`] removes the window mean
//! first (vibration energy: gravity, tilt and sensor offsets excluded). The log ratios use
//! [`rms_ac`] for the four IMU channels: with raw RMS the accelerometer offsets dominate
//! and, on the Vulpi runs (W = 128, non-overlapping), FMM/HMM errors are 45 %/46 %; with
//! the mean removed they are 30 %/14 %, paper 000's HMM-beats-FMM result (docs/results.md).
//! Ratios are floored at `1e-12` in numerator and denominator so a silent channel gives a
//! large finite value, never ±inf/NaN.

use super::{check_channel, check_out};
use crate::error::{ModelError, Result};

const FLOOR: f64 = 1e-12;

/// RMS of one channel.
pub fn rms(x: &[f32]) -> Result<f32> {
    check_channel(0, x, 1)?;
    Ok(rms64(x) as f32)
}

fn rms64(x: &[f32]) -> f64 {
    (x.iter().map(|&v| (v as f64) * (v as f64)).sum::<f64>() / x.len() as f64).sqrt()
}

/// RMS about the window mean, `sqrt(Σ(x − x̄)²/n)`.
pub fn rms_ac(x: &[f32]) -> Result<f32> {
    check_channel(0, x, 1)?;
    Ok(rms_ac64(x) as f32)
}

fn rms_ac64(x: &[f32]) -> f64 {
    let n = x.len() as f64;
    let m = x.iter().map(|&v| v as f64).sum::<f64>() / n;
    (x.iter()
        .map(|&v| (v as f64 - m) * (v as f64 - m))
        .sum::<f64>()
        / n)
        .sqrt()
}

/// RMS of every channel into `out` (one value per channel).
pub fn rms_into(channels: &[&[f32]], out: &mut [f32]) -> Result<()> {
    check_out(out, channels.len())?;
    for (c, (x, o)) in channels.iter().zip(out.iter_mut()).enumerate() {
        check_channel(c, x, 1)?;
        *o = rms64(x) as f32;
    }
    Ok(())
}

/// Features per window of [`log_ratios`] (paper 000's three log RMS ratios).
pub const RMS_LOG_RATIOS: usize = 3;

/// The channels paper 000's log ratios need, for one window.
#[derive(Clone, Copy, Debug)]
pub struct LogRatioInput<'a> {
    /// Roll rate ωx.
    pub roll_rate: &'a [f32],
    /// Pitch rate ωy.
    pub pitch_rate: &'a [f32],
    /// Along-track acceleration ax.
    pub ax: &'a [f32],
    /// Cross-track acceleration ay.
    pub ay: &'a [f32],
    /// Vehicle speed along the line of travel (any rate); its mean |v| is used.
    pub speed: &'a [f32],
}

/// `[ln(RMS ωx / RMS ay), ln(RMS ωy / RMS ax), ln(RMS ax / mean|v|)]`, RMS about the
/// window mean ([`rms_ac`]).
pub fn log_ratios(input: &LogRatioInput) -> Result<[f32; RMS_LOG_RATIOS]> {
    for (c, x) in [
        input.roll_rate,
        input.pitch_rate,
        input.ax,
        input.ay,
        input.speed,
    ]
    .iter()
    .enumerate()
    {
        check_channel(c, x, 1)?;
    }
    let speed = input.speed.iter().map(|v| v.abs() as f64).sum::<f64>() / input.speed.len() as f64;
    if speed <= 0.0 {
        return Err(ModelError::input(
            "log RMS(ax)/speed needs a moving vehicle (mean speed 0)",
        ));
    }
    let lr = |a: f64, b: f64| (a.max(FLOOR) / b.max(FLOOR)).ln() as f32;
    let (wx, wy, ax, ay) = (
        rms_ac64(input.roll_rate),
        rms_ac64(input.pitch_rate),
        rms_ac64(input.ax),
        rms_ac64(input.ay),
    );
    Ok([lr(wx, ay), lr(wy, ax), lr(ax, speed)])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rms_and_ratios() {
        assert!((rms(&[3.0, -4.0]).unwrap() - (12.5f32).sqrt()).abs() < 1e-6);
        // The offset (gravity, tilt) does not count in the vibration energy.
        assert!((rms_ac(&[10.0, 12.0]).unwrap() - 1.0).abs() < 1e-6);
        let r = log_ratios(&LogRatioInput {
            roll_rate: &[2.0, -2.0],
            pitch_rate: &[1.0, -1.0],
            ax: &[4.0, -4.0],
            ay: &[6.0, 4.0],
            speed: &[0.5, 0.5],
        })
        .unwrap();
        assert!((r[0] - 2f32.ln()).abs() < 1e-6);
        assert!((r[1] - 0.25f32.ln()).abs() < 1e-6);
        assert!((r[2] - 8f32.ln()).abs() < 1e-6);
        let silent = log_ratios(&LogRatioInput {
            roll_rate: &[0.0],
            pitch_rate: &[1.0],
            ax: &[1.0],
            ay: &[1.0],
            speed: &[1.0],
        })
        .unwrap();
        assert!(silent[0].is_finite());
    }

    #[test]
    fn bad_input_errors() {
        assert!(rms(&[]).is_err());
        assert!(log_ratios(&LogRatioInput {
            roll_rate: &[1.0],
            pitch_rate: &[1.0],
            ax: &[1.0],
            ay: &[1.0],
            speed: &[0.0]
        })
        .is_err());
    }
}
