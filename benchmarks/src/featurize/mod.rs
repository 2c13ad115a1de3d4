//! Windows → feature rows: binds the models crate's extractors (pure functions over
//! channel slices) to the dataset's windows, by channel name. One home for "which
//! channels feed which extractor", shared by every benchmark command. The neural presets'
//! fixed-shape inputs live in [`neural`].

mod colour;
mod imu_clock;
mod neural;

use anyhow::{anyhow, bail, Context, Result};
use terrabench_dataset::windows::WindowSet;
use terrabench_dataset::{Dataset, Manifest, SensorKind};
use terrabench_models::features::fft_band::{FftBand, FftBandConfig};
use terrabench_models::features::moments::{moments_into, MOMENTS_PER_CHANNEL};
use terrabench_models::features::rms::{log_ratios, LogRatioInput, RMS_LOG_RATIOS};
use terrabench_models::presets::FeatureKind;
use terrabench_models::FeatureMatrix;

use colour::ColourInput;
use imu_clock::ImuClockInput;
use neural::{ImageInput, ImuDiffInput, ReflectanceInput, SequenceInput, SpectrogramInput};

/// Most channels one window may have (a fixed stack buffer keeps extraction allocation-free).
const MAX_CHANNELS: usize = 64;

/// Position of a channel: (index in the window set's sensors, channel index).
pub(crate) type ChannelRef = (usize, usize);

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
    /// Row shape of each feature block (one block except for multimodal rows).
    blocks: Vec<Vec<usize>>,
    spectrogram: Option<SpectrogramInput>,
    sequence: Option<SequenceInput>,
    imu_clock: Option<ImuClockInput>,
    reflectance: Option<ReflectanceInput>,
    imu_diff: Option<ImuDiffInput>,
    image: Option<ImageInput>,
    colour: Option<ColourInput>,
}

pub(crate) fn find(
    ds: &Manifest,
    sensors: &[SensorKind],
    kind: SensorKind,
    name: &str,
) -> Result<ChannelRef> {
    find_any(ds, sensors, kind, &[name])
}

/// The first of `names` that `kind` has (one channel known under several names, e.g. a
/// CSV column and a ROS 2 joint name).
pub(crate) fn find_any(
    ds: &Manifest,
    sensors: &[SensorKind],
    kind: SensorKind,
    names: &[&str],
) -> Result<ChannelRef> {
    let s = sensors
        .iter()
        .position(|&k| k == kind)
        .ok_or_else(|| anyhow!("no {kind} sensor"))?;
    let spec = ds
        .sensor(kind)
        .ok_or_else(|| anyhow!("dataset has no {kind} sensor"))?;
    let c = names
        .iter()
        .find_map(|name| spec.channels.iter().position(|c| c.name == *name))
        .ok_or_else(|| {
            let wanted = names.iter().map(|n| format!("{n:?}")).collect::<Vec<_>>();
            anyhow!(
                "{kind} has no channel {} (it has {:?})",
                wanted.join(" or "),
                spec.channels.iter().map(|c| &c.name).collect::<Vec<_>>()
            )
        })?;
    Ok((s, c))
}

/// Most memory the feature rows of one window set may take.
pub const MAX_FEATURE_BYTES: u64 = 8_000_000_000;

impl Featurizer {
    /// Binds `kind` to the channels of every sensor of `ds` for windows of `window_ns`.
    pub fn new(kind: FeatureKind, ds: &Dataset, window_ns: i64) -> Result<Featurizer> {
        let sensors: Vec<SensorKind> = ds.manifest.sensors.iter().map(|s| s.kind).collect();
        Self::with_sensors(kind, ds, &sensors, window_ns)
    }

    /// Binds `kind` to the channels of `sensors` (a task's sensor list, in the order the
    /// window set carries them) for windows of `window_ns`.
    pub fn with_sensors(
        kind: FeatureKind,
        ds: &Dataset,
        sensors: &[SensorKind],
        window_ns: i64,
    ) -> Result<Featurizer> {
        Self::for_manifest(kind, &ds.manifest, sensors, window_ns)
    }

    /// [`Featurizer::with_sensors`] from the dataset's manifest alone (binding reads no
    /// sample), for windows cut from its recordings one part at a time.
    pub fn for_manifest(
        kind: FeatureKind,
        ds: &Manifest,
        sensors: &[SensorKind],
        window_ns: i64,
    ) -> Result<Featurizer> {
        let sensors = sensors.to_vec();
        let mut all: Vec<ChannelRef> = Vec::new();
        for (s, &k) in sensors.iter().enumerate() {
            let spec = ds
                .sensor(k)
                .ok_or_else(|| anyhow!("dataset {} has no {k} sensor", ds.name))?;
            all.extend((0..spec.channels.len()).map(|c| (s, c)));
        }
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
            blocks: Vec::new(),
            spectrogram: None,
            sequence: None,
            imu_clock: None,
            reflectance: None,
            imu_diff: None,
            image: None,
            colour: None,
        };
        let ctx = || format!("features {kind} on dataset {}", ds.name);
        if f.all.len() > MAX_CHANNELS {
            bail!(
                "{}: {} channels, moments support at most {MAX_CHANNELS}",
                ds.name,
                f.all.len()
            );
        }
        f.bind(ds, window_ns).with_context(ctx)?;
        if f.blocks.is_empty() {
            f.blocks.push(vec![f.width]);
        } else {
            f.width = f.blocks.iter().map(|b| b.iter().product::<usize>()).sum();
        }
        Ok(f)
    }

    /// Binds the extractor of `self.kind` to `ds`'s channels (by name) and sets its width
    /// or its feature blocks.
    fn bind(&mut self, ds: &Manifest, window_ns: i64) -> Result<()> {
        let sensors = self.sensors.clone();
        match self.kind {
            FeatureKind::Moments => self.width = MOMENTS_PER_CHANNEL * self.all.len(),
            FeatureKind::FftBand => self.bind_fft_band(ds, window_ns)?,
            FeatureKind::RmsLogRatios | FeatureKind::RmsAndColour => {
                // Wheel speeds: Vulpi's CSV columns, or the ROS 2 JointState names of
                // the synthetic bags (only log ratios are used: the unit cancels out of
                // the clustering, an affine change of the feature).
                self.ratio_channels = [
                    (SensorKind::Imu, &["wx"][..]),
                    (SensorKind::Imu, &["wy"]),
                    (SensorKind::Imu, &["ax"]),
                    (SensorKind::Imu, &["ay"]),
                    (SensorKind::Wheel, &["velL", "left_wheel.velocity"]),
                    (SensorKind::Wheel, &["velR", "right_wheel.velocity"]),
                ]
                .iter()
                .map(|&(k, n)| find_any(ds, &sensors, k, n))
                .collect::<Result<_>>()?;
                self.width = RMS_LOG_RATIOS;
                if self.kind == FeatureKind::RmsAndColour {
                    self.colour = Some(ColourInput::new(ds, &sensors)?);
                    self.blocks = vec![vec![RMS_LOG_RATIOS], vec![ColourInput::WIDTH]];
                }
            }
            FeatureKind::ColourHistogram => {
                self.colour = Some(ColourInput::new(ds, &sensors)?);
                self.width = ColourInput::WIDTH;
            }
            FeatureKind::Spectrogram { hamming } => {
                let s = SpectrogramInput::new(ds, &sensors, window_ns, hamming)?;
                self.blocks.push(s.shape.clone());
                self.spectrogram = Some(s);
            }
            FeatureKind::WheelClockSequence => {
                let s = SequenceInput::new(ds, &sensors, window_ns)?;
                self.blocks.push(s.shape.clone());
                self.sequence = Some(s);
            }
            FeatureKind::ImuClockSequence => {
                let s = ImuClockInput::new(ds, &sensors, window_ns)?;
                self.blocks.push(s.shape.clone());
                self.imu_clock = Some(s);
            }
            FeatureKind::Reflectance | FeatureKind::Multimodal => {
                let r = ReflectanceInput::new(ds, &sensors)?;
                self.blocks.push(vec![r.width()]);
                self.reflectance = Some(r);
            }
            FeatureKind::ImuDiff | FeatureKind::ImageTile => {}
        }
        if matches!(self.kind, FeatureKind::ImuDiff | FeatureKind::Multimodal) {
            self.imu_diff = Some(ImuDiffInput::new(ds, &sensors)?);
            self.blocks.push(vec![ImuDiffInput::WIDTH]);
        }
        if matches!(self.kind, FeatureKind::ImageTile | FeatureKind::Multimodal) {
            self.image = Some(ImageInput::new(ds, &sensors)?);
            self.blocks
                .push(terrabench_models::presets::IMAGE_TILE.to_vec());
        }
        Ok(())
    }

    /// Paper 003's FFT band of az, wy, wx at the IMU's native window length.
    fn bind_fft_band(&mut self, ds: &Manifest, window_ns: i64) -> Result<()> {
        let imu = SensorKind::Imu;
        self.fft_channels = ["az", "wy", "wx"]
            .iter()
            .map(|n| find(ds, &self.sensors, imu, n))
            .collect::<Result<_>>()?;
        let rate = ds.sensor(imu).expect("found above").nominal_rate_hz;
        self.fft_len = (rate * window_ns as f64 / 1e9).round() as usize;
        let config = FftBandConfig {
            n_fft: Some(self.fft_len),
            ..FftBandConfig::paper003(rate)
        };
        let fft = FftBand::new(config)?;
        self.width = fft.n_features(self.fft_len, 3)?;
        self.fft = Some(fft);
        Ok(())
    }

    /// Sensors the windows must carry, in the order the featurizer expects.
    pub fn sensors(&self) -> &[SensorKind] {
        &self.sensors
    }

    /// Features per window.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Row shape of each feature block, for [`terrabench_models::presets::build`].
    pub fn blocks(&self) -> &[Vec<usize>] {
        &self.blocks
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
            FeatureKind::RmsLogRatios => self.log_ratios_into(set, i, out)?,
            FeatureKind::ColourHistogram => self.colour_into(set, i, out)?,
            FeatureKind::RmsAndColour => {
                let (head, tail) = out.split_at_mut(RMS_LOG_RATIOS);
                self.log_ratios_into(set, i, head)?;
                self.colour_into(set, i, tail)?;
            }
            FeatureKind::Spectrogram { .. } => self
                .spectrogram
                .as_mut()
                .expect("built in new")
                .extract_into(set, i, out)?,
            FeatureKind::WheelClockSequence => self
                .sequence
                .as_ref()
                .expect("built in new")
                .extract_into(set, i, out)?,
            FeatureKind::ImuClockSequence => self
                .imu_clock
                .as_ref()
                .expect("built in new")
                .extract_into(set, i, out)?,
            FeatureKind::Reflectance
            | FeatureKind::ImuDiff
            | FeatureKind::ImageTile
            | FeatureKind::Multimodal => {
                let mut rest = out;
                if let Some(r) = self.reflectance.as_mut() {
                    let (head, tail) = rest.split_at_mut(r.width());
                    r.extract_into(set, i, head)?;
                    rest = tail;
                }
                if let Some(d) = &self.imu_diff {
                    let (head, tail) = rest.split_at_mut(ImuDiffInput::WIDTH);
                    d.extract_into(set, i, head)?;
                    rest = tail;
                }
                if let Some(im) = &self.image {
                    im.extract_into(set, i, rest)?;
                }
            }
        }
        Ok(())
    }

    /// Paper 000's three RMS log-ratios of window `i` into `out`.
    fn log_ratios_into(&mut self, set: &WindowSet, i: usize, out: &mut [f32]) -> Result<()> {
        let ch = |r: ChannelRef| set.samples(i, r.0).channel(r.1);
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
        Ok(())
    }

    /// Paper 000's colour histogram of window `i`'s first image into `out`.
    fn colour_into(&mut self, set: &WindowSet, i: usize, out: &mut [f32]) -> Result<()> {
        self.colour
            .as_mut()
            .expect("built in new")
            .extract_into(set, i, out)
    }

    /// Zeroed feature rows for `n` windows, refused beyond [`MAX_FEATURE_BYTES`].
    pub fn zero_rows(&self, n: usize) -> Result<Vec<f32>> {
        let bytes = (n as u64).saturating_mul(self.width as u64 * 4);
        if bytes > MAX_FEATURE_BYTES {
            bail!(
                "{n} windows × {} features would take {:.1} GB of memory (more than {} GB): \
                 use a longer stride or fewer windows",
                self.width,
                bytes as f64 / 1e9,
                MAX_FEATURE_BYTES / 1_000_000_000
            );
        }
        terrabench_core::budget::check(
            &format!(
                "the feature matrix of {n} windows × {} features",
                self.width
            ),
            bytes,
        )?;
        Ok(vec![0.0f32; n * self.width])
    }

    /// Feature matrix of all windows of `set`.
    pub fn matrix(&mut self, set: &WindowSet) -> Result<FeatureMatrix> {
        let mut data = self.zero_rows(set.len())?;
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
