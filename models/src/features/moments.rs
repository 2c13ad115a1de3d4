//! Four statistical moments per channel, the SVM features of paper 001 (Sec. III-D:
//! "mean, standard deviation, skewness and kurtosis are computed from samples of length
//! MW for every sensory output", 4·Nc features, native rates, no down-sampling).
//!
//! Definitions (biased estimators):
//! - mean `μ = Σx/n`;
//! - std: **population** `sqrt(m2)`, `m2 = Σ(x − μ)²/n` (numpy `std`, ddof = 0);
//! - skewness `m3 / m2^{3/2}` (scipy `stats.skew`, `bias=True`; MATLAB `skewness(x)`);
//! - kurtosis `m4 / m2²`, **Pearson** (not excess): scipy `stats.kurtosis(fisher=False)`,
//!   MATLAB's `kurtosis(x)` default, so a Gaussian gives 3.
//!
//! A constant channel (`m2 = 0`, where scipy returns NaN) gives skewness 0 and kurtosis 3
//! (the Gaussian values), so no NaN ever reaches a classifier. Sums run in `f64`, two
//! passes, no allocation.

use super::{check_channel, check_out};
use crate::error::Result;

/// Features per channel.
pub const MOMENTS_PER_CHANNEL: usize = 4;

/// `[mean, std, skewness, kurtosis]` of one channel (f64); errors on empty/non-finite.
pub fn channel_moments(x: &[f32]) -> Result<[f64; 4]> {
    check_channel(0, x, 1)?;
    Ok(moments_unchecked(x))
}

fn moments_unchecked(x: &[f32]) -> [f64; 4] {
    let n = x.len() as f64;
    let mean = x.iter().map(|&v| v as f64).sum::<f64>() / n;
    let (mut m2, mut m3, mut m4) = (0.0, 0.0, 0.0);
    for &v in x {
        let e = v as f64 - mean;
        let e2 = e * e;
        m2 += e2;
        m3 += e2 * e;
        m4 += e2 * e2;
    }
    m2 /= n;
    m3 /= n;
    m4 /= n;
    let tiny = (f64::EPSILON * mean.abs()).powi(2);
    if m2 <= tiny {
        return [mean, m2.max(0.0).sqrt(), 0.0, 3.0];
    }
    [mean, m2.sqrt(), m3 / m2.powf(1.5), m4 / (m2 * m2)]
}

/// Writes the 4 moments of every channel into `out` (length `4 · channels.len()`), layout
/// `[c0: mean, std, skew, kurt, c1: ...]` (channel-major).
pub fn moments_into(channels: &[&[f32]], out: &mut [f32]) -> Result<()> {
    check_out(out, MOMENTS_PER_CHANNEL * channels.len())?;
    for (c, (x, o)) in channels
        .iter()
        .zip(out.chunks_exact_mut(MOMENTS_PER_CHANNEL))
        .enumerate()
    {
        check_channel(c, x, 1)?;
        for (oj, v) in o.iter_mut().zip(moments_unchecked(x)) {
            *oj = v as f32;
        }
    }
    Ok(())
}

/// Allocating form of [`moments_into`].
pub fn moments(channels: &[&[f32]]) -> Result<Vec<f32>> {
    let mut out = vec![0.0; MOMENTS_PER_CHANNEL * channels.len()];
    moments_into(channels, &mut out)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_values() {
        // x = [1, 2, 3, 10]: mean 4, m2 = 12.5, m3 = 37.5, m4 = 518.5 / 4 ... computed below.
        let x = [1.0f32, 2.0, 3.0, 10.0];
        let [m, s, sk, ku] = channel_moments(&x).unwrap();
        let e: Vec<f64> = x.iter().map(|&v| v as f64 - 4.0).collect();
        let m2 = e.iter().map(|v| v * v).sum::<f64>() / 4.0;
        let m3 = e.iter().map(|v| v * v * v).sum::<f64>() / 4.0;
        let m4 = e.iter().map(|v| v.powi(4)).sum::<f64>() / 4.0;
        assert_eq!(m, 4.0);
        assert!((s - m2.sqrt()).abs() < 1e-12);
        assert!((sk - m3 / m2.powf(1.5)).abs() < 1e-12 && sk > 0.0);
        assert!((ku - m4 / (m2 * m2)).abs() < 1e-12);
    }

    #[test]
    fn constant_channel_has_no_nan() {
        let out = moments(&[&[2.5; 8]]).unwrap();
        assert_eq!(out, vec![2.5, 0.0, 0.0, 3.0]);
    }

    #[test]
    fn bad_input_errors() {
        assert!(moments(&[&[]]).is_err());
        assert!(moments(&[&[1.0, f32::NAN]]).is_err());
        let mut short = [0.0; 3];
        assert!(moments_into(&[&[1.0, 2.0]], &mut short).is_err());
    }
}
