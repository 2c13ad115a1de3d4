//! Multichannel spectrogram of paper 001 (Vulpi et al., Sec. III-A, eq. 1–7), the CNN
//! input.
//!
//! For each channel `c` (rate `fs_c`, the window's `N_c = ⌊MW·fs_c⌋` samples):
//! - frames of `L_c = ⌈wL·fs_c⌉` samples starting every `wL − wO` seconds (eq. 3), i.e.
//!   at sample `⌊(w−1)(wL − wO)·fs_c⌋`;
//! - `Nwind = ⌊(N − L)/S⌋ + 1` frames, with `N, L, S = ⌊(wL − wO)·fs⌋` of the
//!   highest-rate channel (eq. 4 counts whole frames; where `(N − L)/S` is not an integer
//!   this equals the paper's `⌈(N − L)/S⌉`);
//! - DFT with the `1/N` normalisation of eq. 1–2 (`x̂ = F̄x / L_c`), optionally after a
//!   symmetric Hamming window `0.54 − 0.46 cos(2πt/(L−1))`;
//! - single-sided magnitude (eq. 5): `|x̂_0|`, `2|x̂_f|` for interior bins, and `|x̂|` at
//!   the Nyquist bin when `L_c` is even; `Nfreq_c = ⌊L_c/2⌋ + 1` bins (eq. 6);
//! - channels with fewer bins than the highest-rate one (wheel data at 15 Hz against the
//!   50 Hz IMU) have each element repeated to `Nfreq` bins: output bin `f` takes source
//!   bin `⌊f · Nfreq_c / Nfreq⌋` (the paper: "each element … is repeated as many times as
//!   needed to match dimensions").
//!
//! Output (eq. 7): `S[w, f, c]`, a row-major `f32` tensor of shape `[Nwind, Nfreq, Nc]`
//! (channel fastest): `out[(w · Nfreq + f) · Nc + c]`.

use super::{check_channel, check_out};
use crate::error::{ModelError, Result};
use realfft::num_complex::Complex;
use realfft::{RealFftPlanner, RealToComplex};
use std::sync::Arc;

/// Frame parameters (seconds).
#[derive(Clone, Debug, PartialEq)]
pub struct SpectrogramConfig {
    /// Frame length wL in seconds.
    pub window_s: f64,
    /// Overlap wO in seconds (`0 ≤ wO < wL`).
    pub overlap_s: f64,
    /// Apply a Hamming window to each frame.
    pub hamming: bool,
}

impl SpectrogramConfig {
    /// Paper 001: wL = 0.4 s, wO = 0.2 s, no window.
    pub fn paper001() -> Self {
        Self {
            window_s: 0.4,
            overlap_s: 0.2,
            hamming: false,
        }
    }
}

/// One input channel: samples and rate.
#[derive(Clone, Copy, Debug)]
pub struct Channel<'a> {
    /// Samples of the window at native rate.
    pub data: &'a [f32],
    /// Sampling rate in Hz.
    pub fs: f64,
}

/// Shape of the output tensor `[n_wind, n_freq, n_channels]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SpectrogramShape {
    /// Frames (time).
    pub n_wind: usize,
    /// Frequency bins (of the highest-rate channel).
    pub n_freq: usize,
    /// Channels.
    pub n_channels: usize,
}

impl SpectrogramShape {
    /// `n_wind · n_freq · n_channels`.
    pub fn len(&self) -> usize {
        self.n_wind * self.n_freq * self.n_channels
    }
    /// True when the tensor is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

struct Plan {
    len: usize,
    fft: Arc<dyn RealToComplex<f64>>,
    window: Vec<f64>,
}

/// Reusable spectrogram computer (FFT plans per frame length, buffers).
pub struct Spectrogram {
    config: SpectrogramConfig,
    planner: RealFftPlanner<f64>,
    plans: Vec<Plan>,
    input: Vec<f64>,
    spectrum: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
    mag: Vec<f64>,
}

fn frame_len(wl: f64, fs: f64) -> usize {
    (wl * fs - 1e-9).ceil() as usize
}

fn floor_eps(v: f64) -> usize {
    (v + 1e-9).floor().max(0.0) as usize
}

impl Spectrogram {
    /// Validates `0 ≤ wO < wL`.
    pub fn new(config: SpectrogramConfig) -> Result<Self> {
        if !(config.window_s > 0.0 && config.overlap_s >= 0.0 && config.overlap_s < config.window_s)
        {
            let allowed = format!(
                "≥ 0 s and < window_s = {} s (window_s > 0)",
                config.window_s
            );
            return Err(ModelError::parameter(
                "spectrogram",
                "overlap_s",
                config.overlap_s,
                allowed,
            ));
        }
        Ok(Self {
            config,
            planner: RealFftPlanner::new(),
            plans: vec![],
            input: vec![],
            spectrum: vec![],
            scratch: vec![],
            mag: vec![],
        })
    }

    /// Output shape for `channels`; errors when a channel is shorter than one frame, a
    /// rate is not positive, or a lower-rate channel cannot cover every frame.
    pub fn shape(&self, channels: &[Channel]) -> Result<SpectrogramShape> {
        let (wl, hop) = (
            self.config.window_s,
            self.config.window_s - self.config.overlap_s,
        );
        let r = (0..channels.len())
            .fold(None, |b: Option<usize>, c| {
                if b.is_none_or(|b| channels[c].fs > channels[b].fs) {
                    Some(c)
                } else {
                    b
                }
            })
            .ok_or_else(|| ModelError::input("spectrogram needs at least one channel"))?;
        for (c, ch) in channels.iter().enumerate() {
            if ch.fs.is_nan() || ch.fs <= 0.0 {
                return Err(ModelError::input(format!(
                    "channel {c}: sampling rate must be > 0, got {}",
                    ch.fs
                )));
            }
            let l = frame_len(wl, ch.fs);
            if l < 2 || floor_eps(hop * ch.fs) == 0 {
                return Err(ModelError::input(format!("channel {c}: frame {wl} s or hop {hop} s is under two samples / one sample at {} Hz", ch.fs)));
            }
            if ch.data.len() < l {
                return Err(ModelError::input(format!(
                    "channel {c}: window of {} samples is shorter than one frame ({l} samples = {wl} s at {} Hz)",
                    ch.data.len(),
                    ch.fs
                )));
            }
        }
        let ref_ch = channels[r];
        let (n, l, s) = (
            ref_ch.data.len(),
            frame_len(wl, ref_ch.fs),
            floor_eps(hop * ref_ch.fs),
        );
        let n_wind = (n - l) / s + 1;
        for (c, ch) in channels.iter().enumerate() {
            let last = floor_eps((n_wind - 1) as f64 * hop * ch.fs) + frame_len(wl, ch.fs);
            if last > ch.data.len() {
                return Err(ModelError::input(format!(
                    "channel {c}: {} samples at {} Hz cannot cover {n_wind} frames (needs {last})",
                    ch.data.len(),
                    ch.fs
                )));
            }
        }
        Ok(SpectrogramShape {
            n_wind,
            n_freq: l / 2 + 1,
            n_channels: channels.len(),
        })
    }

    fn plan_index(&mut self, len: usize) -> usize {
        if let Some(i) = self.plans.iter().position(|p| p.len == len) {
            return i;
        }
        let fft = self.planner.plan_fft_forward(len);
        let window = (0..len)
            .map(|t| 0.54 - 0.46 * (2.0 * std::f64::consts::PI * t as f64 / (len - 1) as f64).cos())
            .collect();
        self.plans.push(Plan { len, fft, window });
        self.plans.len() - 1
    }

    /// Computes `S` into `out` (length `shape.len()`), returning the shape.
    pub fn compute_into(
        &mut self,
        channels: &[Channel],
        out: &mut [f32],
    ) -> Result<SpectrogramShape> {
        let shape = self.shape(channels)?;
        check_out(out, shape.len())?;
        let (wl, hop) = (
            self.config.window_s,
            self.config.window_s - self.config.overlap_s,
        );
        let nc = channels.len();
        for (c, ch) in channels.iter().enumerate() {
            check_channel(c, ch.data, 1)?;
            let l = frame_len(wl, ch.fs);
            let nf_c = l / 2 + 1;
            let pi = self.plan_index(l);
            let plan = &self.plans[pi];
            self.input.resize(l, 0.0);
            self.spectrum.resize(nf_c, Complex::new(0.0, 0.0));
            self.scratch
                .resize(plan.fft.get_scratch_len(), Complex::new(0.0, 0.0));
            self.mag.resize(nf_c, 0.0);
            for w in 0..shape.n_wind {
                let start = floor_eps(w as f64 * hop * ch.fs);
                for (t, v) in self.input.iter_mut().enumerate() {
                    let s = ch.data[start + t] as f64;
                    *v = if self.config.hamming {
                        s * plan.window[t]
                    } else {
                        s
                    };
                }
                plan.fft
                    .process_with_scratch(&mut self.input, &mut self.spectrum, &mut self.scratch)
                    .map_err(|e| ModelError::Numerical(format!("FFT: {e}")))?;
                for (f, (m, z)) in self.mag.iter_mut().zip(&self.spectrum).enumerate() {
                    let single = f == 0 || (l.is_multiple_of(2) && f == l / 2);
                    *m = z.norm() / l as f64 * if single { 1.0 } else { 2.0 };
                }
                for f in 0..shape.n_freq {
                    let src = (f * nf_c / shape.n_freq).min(nf_c - 1);
                    out[(w * shape.n_freq + f) * nc + c] = self.mag[src] as f32;
                }
            }
        }
        Ok(shape)
    }

    /// Allocating form of [`Spectrogram::compute_into`].
    pub fn compute(&mut self, channels: &[Channel]) -> Result<(SpectrogramShape, Vec<f32>)> {
        let shape = self.shape(channels)?;
        let mut out = vec![0.0; shape.len()];
        self.compute_into(channels, &mut out)?;
        Ok((shape, out))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sine(f: f64, fs: f64, n: usize, a: f64) -> Vec<f32> {
        (0..n)
            .map(|t| (a * (2.0 * std::f64::consts::PI * f * t as f64 / fs).cos()) as f32)
            .collect()
    }

    #[test]
    fn paper001_shape_and_amplitude() {
        // MW = 1.7 s: IMU 85 samples at 50 Hz, wheel 25 samples at 15 Hz.
        let imu = sine(5.0, 50.0, 85, 2.0);
        let wheel = vec![1.5f32; 25];
        let mut s = Spectrogram::new(SpectrogramConfig::paper001()).unwrap();
        let chans = [
            Channel {
                data: &imu,
                fs: 50.0,
            },
            Channel {
                data: &wheel,
                fs: 15.0,
            },
        ];
        let (shape, out) = s.compute(&chans).unwrap();
        assert_eq!(
            shape,
            SpectrogramShape {
                n_wind: 7,
                n_freq: 11,
                n_channels: 2
            }
        );
        // 5 Hz at 2.5 Hz resolution (20-sample frames) is bin 2; single-sided amplitude 2.
        for w in 0..7 {
            let v = out[(w * 11 + 2) * 2];
            assert!((v - 2.0).abs() < 1e-4, "{v}");
            // Constant wheel channel: DC = 1.5 repeated over the first ⌈11/4⌉ bins, 0 after.
            assert!((out[(w * 11) * 2 + 1] - 1.5).abs() < 1e-5);
            assert!(out[(w * 11 + 10) * 2 + 1].abs() < 1e-5);
        }
    }

    #[test]
    fn too_short_window_is_an_error() {
        let mut s = Spectrogram::new(SpectrogramConfig::paper001()).unwrap();
        let x = vec![0.0f32; 19];
        let e = s
            .compute(&[Channel { data: &x, fs: 50.0 }])
            .unwrap_err()
            .to_string();
        assert!(e.contains("shorter than one frame"), "{e}");
        assert!(Spectrogram::new(SpectrogramConfig {
            window_s: 0.4,
            overlap_s: 0.4,
            hamming: false
        })
        .is_err());
    }

    #[test]
    fn hamming_reduces_leakage() {
        let x = sine(6.1, 50.0, 100, 1.0);
        let far = |hamming| {
            let mut s = Spectrogram::new(SpectrogramConfig {
                hamming,
                ..SpectrogramConfig::paper001()
            })
            .unwrap();
            let (sh, out) = s.compute(&[Channel { data: &x, fs: 50.0 }]).unwrap();
            (0..sh.n_wind).map(|w| out[w * sh.n_freq + 9]).sum::<f32>()
        };
        assert!(far(true) < far(false));
    }
}
