//! Windows → feature rows: binds the models crate's extractors (pure functions over
//! channel slices) to the dataset's windows, by channel name. One home for "which
//! channels feed which extractor", shared by every benchmark command.

use anyhow::{anyhow, bail, Context, Result};
use terrabench_dataset::windows::WindowSet;
use terrabench_dataset::{Dataset, SensorKind};
use terrabench_models::features::fft_band::{FftBand, FftBandConfig};
use terrabench_models::features::moments::{moments_into, MOMENTS_PER_CHANNEL};
use terrabench_models::features::rms::{log_ratios, LogRatioInput};
use terrabench_models::presets::FeatureKind;
use terrabench_models::FeatureMatrix;

/// Most channels one window may have (a fixed stack buffer keeps extraction allocation-free).
const MAX_CHANNELS: usize = 64;

/// Position of a channel: (index in the window set's sensors, channel index).
type ChannelRef = (usize, usize);

/// A feature extractor bound to a dataset's channels.
pub struct Featurizer {
    kind: FeatureKind,
    sensors: Vec<SensorKind>,
    /// Every channel of every sensor, for moments.
    all: Vec<ChannelRef>,
    /// az, pitch rate wy, roll rate wx (paper 003) for the FFT band.
    fft_channels: Vec<ChannelRef>,
    fft: Option<FftBand>,
    fft_len: usize,
    /// wx, wy, ax, ay, velL, velR for paper 000's log ratios.
    ratio_channels: Vec<ChannelRef>,
    width: usize,
    speed: Vec<f32>,
}

fn find(ds: &Dataset, sensors: &[SensorKind], kind: SensorKind, name: &str) -> Result<ChannelRef> {
    let s = sensors
        .iter()
        .position(|&k| k == kind)
        .ok_or_else(|| anyhow!("no {kind} sensor"))?;
    let spec = ds
        .manifest
        .sensor(kind)
        .ok_or_else(|| anyhow!("dataset has no {kind} sensor"))?;
    let c = spec
        .channels
        .iter()
        .position(|c| c.name == name)
        .ok_or_else(|| {
            anyhow!(
                "{kind} has no channel {name:?} (it has {:?})",
                spec.channels.iter().map(|c| &c.name).collect::<Vec<_>>()
            )
        })?;
    Ok((s, c))
}

impl Featurizer {
    /// Binds `kind` to the channels of `ds` for windows of `window_ns`.
    pub fn new(kind: FeatureKind, ds: &Dataset, window_ns: i64) -> Result<Featurizer> {
        let sensors: Vec<SensorKind> = ds.manifest.sensors.iter().map(|s| s.kind).collect();
        let all: Vec<ChannelRef> = ds
            .manifest
            .sensors
            .iter()
            .enumerate()
            .flat_map(|(s, spec)| (0..spec.channels.len()).map(move |c| (s, c)))
            .collect();
        let mut f = Featurizer {
            kind,
            sensors: sensors.clone(),
            width: 0,
            all,
            fft_channels: Vec::new(),
            fft: None,
            fft_len: 0,
            ratio_channels: Vec::new(),
            speed: Vec::new(),
        };
        let ctx = || format!("features {kind:?} on dataset {}", ds.manifest.name);
        if f.all.len() > MAX_CHANNELS {
            bail!(
                "{}: {} channels, moments support at most {MAX_CHANNELS}",
                ds.manifest.name,
                f.all.len()
            );
        }
        match kind {
            FeatureKind::Moments => f.width = MOMENTS_PER_CHANNEL * f.all.len(),
            FeatureKind::FftBand => {
                let imu = SensorKind::Imu;
                f.fft_channels = ["az", "wy", "wx"]
                    .iter()
                    .map(|n| find(ds, &sensors, imu, n))
                    .collect::<Result<_>>()
                    .with_context(ctx)?;
                let rate = ds
                    .manifest
                    .sensor(imu)
                    .expect("found above")
                    .nominal_rate_hz;
                f.fft_len = (rate * window_ns as f64 / 1e9).round() as usize;
                let config = FftBandConfig {
                    n_fft: Some(f.fft_len),
                    ..FftBandConfig::paper003(rate)
                };
                let fft = FftBand::new(config)?;
                f.width = fft.n_features(f.fft_len, 3)?;
                f.fft = Some(fft);
            }
            FeatureKind::RmsLogRatios => {
                f.ratio_channels = [
                    (SensorKind::Imu, "wx"),
                    (SensorKind::Imu, "wy"),
                    (SensorKind::Imu, "ax"),
                    (SensorKind::Imu, "ay"),
                    (SensorKind::Wheel, "velL"),
                    (SensorKind::Wheel, "velR"),
                ]
                .iter()
                .map(|&(k, n)| find(ds, &sensors, k, n))
                .collect::<Result<_>>()
                .with_context(ctx)?;
                f.width = 3;
            }
            FeatureKind::ColourHistogram => {
                bail!(
                    "colour-histogram features need image windows; dataset {} has no image sensor",
                    ds.manifest.name
                )
            }
        }
        Ok(f)
    }

    /// Sensors the windows must carry, in the order the featurizer expects.
    pub fn sensors(&self) -> &[SensorKind] {
        &self.sensors
    }

    /// Features per window.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Writes the features of window `i` of `set` into `out` (length [`Self::width`]).
    pub fn extract_into(&mut self, set: &WindowSet, i: usize, out: &mut [f32]) -> Result<()> {
        let ch = |r: ChannelRef| set.samples(i, r.0).channel(r.1);
        match self.kind {
            FeatureKind::Moments => {
                let mut slices: [&[f32]; MAX_CHANNELS] = [&[]; MAX_CHANNELS];
                let n = self.all.len();
                for (slot, &r) in slices.iter_mut().zip(&self.all) {
                    *slot = ch(r);
                }
                moments_into(&slices[..n], out)?;
            }
            FeatureKind::FftBand => {
                let len = self.fft_len;
                let slices: [&[f32]; 3] = std::array::from_fn(|k| {
                    let x = ch(self.fft_channels[k]);
                    &x[..x.len().min(len)]
                });
                self.fft
                    .as_mut()
                    .expect("built in new")
                    .extract_into(&slices, out)?;
            }
            FeatureKind::RmsLogRatios => {
                let r = &self.ratio_channels;
                let (vl, vr) = (ch(r[4]), ch(r[5]));
                self.speed.clear();
                self.speed
                    .extend(vl.iter().zip(vr).map(|(a, b)| 0.5 * (a + b)));
                let input = LogRatioInput {
                    roll_rate: ch(r[0]),
                    pitch_rate: ch(r[1]),
                    ax: ch(r[2]),
                    ay: ch(r[3]),
                    speed: &self.speed,
                };
                out.copy_from_slice(&log_ratios(&input)?);
            }
            FeatureKind::ColourHistogram => unreachable!("refused in new"),
        }
        Ok(())
    }

    /// Feature matrix of all windows of `set`.
    pub fn matrix(&mut self, set: &WindowSet) -> Result<FeatureMatrix> {
        let mut data = vec![0.0f32; set.len() * self.width];
        for (i, row) in data
            .chunks_exact_mut(self.width.max(1))
            .enumerate()
            .take(set.len())
        {
            self.extract_into(set, i, row)?;
        }
        Ok(FeatureMatrix::new(set.len(), self.width, data)?)
    }
}
