//! FFT-magnitude signature over a frequency band, the PNN features of paper 003 (Sec. III:
//! FFT magnitudes of z-acceleration, pitch rate and roll rate between 3 and 30 Hz; a 10-s
//! segment at 200 Hz with a 2048-point FFT gives 277 bins per axis, 831 features).
//!
//! For a channel `x` of `n` samples zero-padded to `n_fft` (default `n`), the feature is
//! `|X_k| = |Σ_t x_t e^{−2πi kt/n_fft}|` (numpy `abs(rfft(x, n_fft))`, no scaling) for
//! every bin `k` with `f_lo ≤ k·fs/n_fft ≤ f_hi`. Channels are concatenated in order.
//! Plans and buffers live in [`FftBand`] and are reused: no allocation per window once
//! the FFT length is planned.

use super::{check_channel, check_out};
use crate::error::{ModelError, Result};
use realfft::num_complex::Complex;
use realfft::{RealFftPlanner, RealToComplex};
use std::ops::RangeInclusive;
use std::sync::Arc;

/// Band and FFT parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct FftBandConfig {
    /// Sampling rate of the channels in Hz.
    pub fs: f64,
    /// Lower band edge in Hz (inclusive).
    pub f_lo: f64,
    /// Upper band edge in Hz (inclusive).
    pub f_hi: f64,
    /// FFT length (zero padding); `None` = the channel length. Must be ≥ the length.
    pub n_fft: Option<usize>,
    /// Subtract the channel mean before the FFT (off in paper 003; the DC bin is outside
    /// a 3–30 Hz band anyway, but leakage from a large offset is not).
    pub remove_mean: bool,
}

impl FftBandConfig {
    /// Paper 003: 3–30 Hz at `fs`, FFT length = window length.
    pub fn paper003(fs: f64) -> Self {
        Self {
            fs,
            f_lo: 3.0,
            f_hi: 30.0,
            n_fft: None,
            remove_mean: false,
        }
    }
}

/// Reusable FFT-band extractor.
pub struct FftBand {
    config: FftBandConfig,
    planner: RealFftPlanner<f64>,
    plan: Option<Arc<dyn RealToComplex<f64>>>,
    input: Vec<f64>,
    spectrum: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
}

impl FftBand {
    /// Validates the configuration (`fs > 0`, `0 ≤ f_lo ≤ f_hi`).
    pub fn new(config: FftBandConfig) -> Result<Self> {
        if config.fs.is_nan() || config.fs <= 0.0 {
            return Err(ModelError::parameter("FFT band", "fs", config.fs, "> 0 Hz"));
        }
        if config.f_lo.is_nan() || config.f_lo < 0.0 {
            return Err(ModelError::parameter(
                "FFT band",
                "f_lo",
                config.f_lo,
                "≥ 0 Hz",
            ));
        }
        if config.f_hi.is_nan() || config.f_hi < config.f_lo {
            let allowed = format!("≥ f_lo = {} Hz", config.f_lo);
            return Err(ModelError::parameter(
                "FFT band",
                "f_hi",
                config.f_hi,
                allowed,
            ));
        }
        Ok(Self {
            config,
            planner: RealFftPlanner::new(),
            plan: None,
            input: vec![],
            spectrum: vec![],
            scratch: vec![],
        })
    }

    fn n_fft(&self, len: usize) -> Result<usize> {
        let n = self.config.n_fft.unwrap_or(len);
        if n < len || n < 2 {
            let allowed = format!("≥ 2 and ≥ the channel length {len}");
            return Err(ModelError::parameter("FFT band", "n_fft", n, allowed));
        }
        Ok(n)
    }

    /// Bin indices `k` kept for channels of `len` samples; errors when the band holds no
    /// bin.
    pub fn bins(&self, len: usize) -> Result<RangeInclusive<usize>> {
        let n = self.n_fft(len)?;
        let df = self.config.fs / n as f64;
        let lo = (self.config.f_lo / df - 1e-9).ceil().max(0.0) as usize;
        let hi = ((self.config.f_hi / df + 1e-9).floor() as usize).min(n / 2);
        if lo > hi {
            let band = (self.config.f_lo, self.config.f_hi);
            let allowed = format!("a band holding an FFT bin at resolution {df} Hz");
            return Err(ModelError::parameter(
                "FFT band",
                "(f_lo, f_hi)",
                band,
                allowed,
            ));
        }
        Ok(lo..=hi)
    }

    /// Output length for `n_channels` channels of `len` samples.
    pub fn n_features(&self, len: usize, n_channels: usize) -> Result<usize> {
        Ok(self.bins(len)?.count() * n_channels)
    }

    /// Writes the band magnitudes of every channel (all the same length) into `out`,
    /// channel-major: `out[c · n_bins + (k − k_lo)]`.
    pub fn extract_into(&mut self, channels: &[&[f32]], out: &mut [f32]) -> Result<()> {
        let len = channels.first().map_or(0, |c| c.len());
        let bins = self.bins(len)?;
        let nb = bins.clone().count();
        check_out(out, nb * channels.len())?;
        let n = self.n_fft(len)?;
        if self.plan.as_ref().is_none_or(|p| p.len() != n) {
            let p = self.planner.plan_fft_forward(n);
            self.input = p.make_input_vec();
            self.spectrum = p.make_output_vec();
            self.scratch = p.make_scratch_vec();
            self.plan = Some(p);
        }
        let plan = self.plan.as_ref().expect("planned");
        for (c, (x, o)) in channels.iter().zip(out.chunks_exact_mut(nb)).enumerate() {
            check_channel(c, x, len.max(1))?;
            if x.len() != len {
                return Err(ModelError::LengthMismatch {
                    what: "FFT band channel length",
                    expected: len,
                    got: x.len(),
                });
            }
            let mean = if self.config.remove_mean {
                x.iter().map(|&v| v as f64).sum::<f64>() / len as f64
            } else {
                0.0
            };
            for (i, v) in self.input.iter_mut().enumerate() {
                *v = if i < len { x[i] as f64 - mean } else { 0.0 };
            }
            plan.process_with_scratch(&mut self.input, &mut self.spectrum, &mut self.scratch)
                .map_err(|e| ModelError::Numerical(format!("FFT: {e}")))?;
            for (oj, k) in o.iter_mut().zip(bins.clone()) {
                *oj = self.spectrum[k].norm() as f32;
            }
        }
        Ok(())
    }

    /// Allocating form of [`FftBand::extract_into`].
    pub fn extract(&mut self, channels: &[&[f32]]) -> Result<Vec<f32>> {
        let len = channels.first().map_or(0, |c| c.len());
        let mut out = vec![0.0; self.n_features(len, channels.len())?];
        self.extract_into(channels, &mut out)?;
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper003_bin_count() {
        // 10 s at 200 Hz, 2048-point FFT: 277 bins between 3 and 30 Hz (paper 003).
        let b = FftBand::new(FftBandConfig {
            n_fft: Some(2048),
            ..FftBandConfig::paper003(200.0)
        })
        .unwrap();
        assert_eq!(b.bins(2000).unwrap().count(), 277);
    }

    #[test]
    fn sinusoid_peaks_at_its_bin() {
        let fs = 100.0;
        let n = 200;
        let x: Vec<f32> = (0..n)
            .map(|t| (2.0 * std::f64::consts::PI * 10.0 * t as f64 / fs).sin() as f32)
            .collect();
        let mut b = FftBand::new(FftBandConfig::paper003(fs)).unwrap();
        let f = b.extract(&[&x]).unwrap();
        let bins = b.bins(n).unwrap();
        let peak = f
            .iter()
            .enumerate()
            .fold(0, |m, (i, &v)| if v > f[m] { i } else { m });
        assert_eq!(bins.start() + peak, 20); // 10 Hz at 0.5 Hz resolution
        assert!((f[peak] - n as f32 / 2.0).abs() < 1e-3);
    }

    #[test]
    fn bad_input_errors() {
        assert!(FftBand::new(FftBandConfig {
            f_lo: 5.0,
            f_hi: 1.0,
            ..FftBandConfig::paper003(50.0)
        })
        .is_err());
        let mut b = FftBand::new(FftBandConfig::paper003(50.0)).unwrap();
        assert!(b.extract(&[&[1.0; 64], &[1.0; 63]]).is_err());
        assert!(b.extract(&[&[f32::NAN; 64]]).is_err());
        assert!(b.extract(&[&[1.0; 1]]).is_err());
    }
}
