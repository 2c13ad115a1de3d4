//! [`FeatureBlock::FftBand`](terrabench_models::presets::FeatureBlock::FftBand): paper
//! 003's FFT magnitudes over 3–30 Hz of z-acceleration, pitch rate wy and roll rate wx,
//! each channel cut to the IMU's samples of one window ([`FftBand`]).

use anyhow::Result;
use terrabench_dataset::windows::WindowSet;
use terrabench_dataset::SensorKind;
use terrabench_models::features::fft_band::{FftBand, FftBandConfig};

use super::{Binding, Block, ChannelRef};

/// az, wy, wx and the band at the IMU's window length.
pub(super) struct FftBandBlock {
    channels: [ChannelRef; 3],
    fft: FftBand,
    len: usize,
    width: usize,
}

impl FftBandBlock {
    pub(super) fn bind(b: &Binding) -> Result<Self> {
        let imu = SensorKind::Imu;
        let channels = [b.find(imu, "az")?, b.find(imu, "wy")?, b.find(imu, "wx")?];
        let rate = b.spec(imu).nominal_rate_hz;
        let len = (rate * b.window_ns as f64 / 1e9).round() as usize;
        let config = FftBandConfig {
            n_fft: Some(len),
            ..FftBandConfig::paper003(rate)
        };
        let fft = FftBand::new(config)?;
        let width = fft.n_features(len, 3)?;
        Ok(FftBandBlock {
            channels,
            fft,
            len,
            width,
        })
    }
}

impl Block for FftBandBlock {
    fn shape(&self) -> Vec<usize> {
        vec![self.width]
    }

    fn extract_into(&mut self, set: &WindowSet, i: usize, out: &mut [f32]) -> Result<()> {
        let slices: [&[f32]; 3] = self.channels.map(|(s, c)| {
            let x = set.samples(i, s).channel(c);
            &x[..x.len().min(self.len)]
        });
        self.fft.extract_into(&slices, out)?;
        Ok(())
    }
}
