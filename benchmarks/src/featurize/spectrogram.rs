//! [`FeatureBlock::Spectrogram`](terrabench_models::presets::FeatureBlock::Spectrogram):
//! paper 001's multichannel spectrogram ([`Spectrogram`], eq. 1–7) of the IMU and wheel
//! channels, `[Nwind, Nfreq, Nc]`.
//!
//! Windows hold a sample more or less depending on where their edges fall; the tensor has
//! a fixed shape, so each channel is cut to `⌊MW · fs⌋` samples and, where a window has
//! fewer, padded by repeating its last sample (the declared length policy).

use anyhow::{anyhow, bail, Result};
use terrabench_dataset::windows::WindowSet;
use terrabench_dataset::SensorKind;
use terrabench_models::features::spectrogram::{Channel, Spectrogram, SpectrogramConfig};

use super::{Binding, Block, ChannelRef};

/// `x` cut or edge-padded to `n` samples, into `buf`.
fn fit_len(x: &[f32], n: usize, buf: &mut Vec<f32>) -> Result<()> {
    let last = *x
        .last()
        .ok_or_else(|| anyhow!("window holds no sample of a channel"))?;
    buf.clear();
    buf.extend_from_slice(&x[..x.len().min(n)]);
    buf.resize(n, last);
    Ok(())
}

/// Every IMU and wheel channel (window-set order), its rate and fixed length.
pub(super) struct SpectrogramBlock {
    spectrogram: Spectrogram,
    channels: Vec<(ChannelRef, f64, usize)>,
    bufs: Vec<Vec<f32>>,
    shape: Vec<usize>,
}

impl SpectrogramBlock {
    pub(super) fn bind(b: &Binding, hamming: bool) -> Result<Self> {
        let mut channels: Vec<(ChannelRef, f64, usize)> = Vec::new();
        for (s, &kind) in b.sensors.iter().enumerate() {
            if matches!(kind, SensorKind::Imu | SensorKind::Wheel) {
                let spec = b.spec(kind);
                let (fs, n) = (spec.nominal_rate_hz, b.fixed_len(spec.nominal_rate_hz));
                channels.extend((0..spec.channels.len()).map(|c| ((s, c), fs, n)));
            }
        }
        if channels.is_empty() {
            bail!(
                "the spectrogram needs IMU or wheel channels; dataset {} has none",
                b.ds.name
            );
        }
        let spectrogram = Spectrogram::new(SpectrogramConfig {
            hamming,
            ..SpectrogramConfig::paper001()
        })?;
        let zeros: Vec<Vec<f32>> = channels.iter().map(|c| vec![0.0; c.2]).collect();
        let probe: Vec<Channel> = channels
            .iter()
            .zip(&zeros)
            .map(|(c, z)| Channel { data: z, fs: c.1 })
            .collect();
        let s = spectrogram.shape(&probe).map_err(|e| {
            anyhow!(
                "a window of {} s does not fit paper 001's spectrogram (frames of 0.4 s every 0.2 s): {e}",
                b.window_s()
            )
        })?;
        Ok(SpectrogramBlock {
            bufs: vec![Vec::new(); channels.len()],
            channels,
            spectrogram,
            shape: vec![s.n_wind, s.n_freq, s.n_channels],
        })
    }
}

impl Block for SpectrogramBlock {
    fn shape(&self) -> Vec<usize> {
        self.shape.clone()
    }

    fn extract_into(&mut self, set: &WindowSet, i: usize, out: &mut [f32]) -> Result<()> {
        for (buf, &((s, c), _, n)) in self.bufs.iter_mut().zip(&self.channels) {
            fit_len(set.samples(i, s).channel(c), n, buf)?;
        }
        let chans: Vec<Channel> = self
            .bufs
            .iter()
            .zip(&self.channels)
            .map(|(b, c)| Channel { data: b, fs: c.1 })
            .collect();
        self.spectrogram.compute_into(&chans, out)?;
        Ok(())
    }
}
