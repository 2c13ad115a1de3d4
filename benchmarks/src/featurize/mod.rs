//! Windows → feature rows: binds the models crate's extractors (pure functions over
//! channel slices) to the dataset's windows, by channel name. One home for "which
//! channels feed which extractor", shared by every benchmark command.
//!
//! A feature row is a list of blocks ([`FeatureKind::blocks`]); each [`FeatureBlock`] is
//! one type in its own file here, implementing `Block`: it binds itself once to a
//! dataset's channels (`Binding`: the manifest, the window set's sensor order, the
//! window length), reports its row shape and writes window `i`'s features into its slice
//! of the row. `bind` is the one place that maps a block to its type.

mod colour;
mod fft_band;
mod image;
mod imu_clock;
mod imu_diff;
mod moments;
mod reflectance;
mod rms;
mod spectrogram;
mod wheel_clock;

use anyhow::{anyhow, bail, Context, Result};
use terrabench_dataset::manifest::SensorSpec;
use terrabench_dataset::windows::WindowSet;
use terrabench_dataset::{Dataset, Manifest, SensorKind};
use terrabench_models::presets::{FeatureBlock, FeatureKind};
use terrabench_models::FeatureMatrix;

/// Position of a channel: (index in the window set's sensors, channel index).
type ChannelRef = (usize, usize);

/// Most memory the feature rows of one window set may take.
pub const MAX_FEATURE_BYTES: u64 = 8_000_000_000;

/// One extractor bound to a dataset's channels.
trait Block: Send {
    /// Row shape of the block (its width is the product).
    fn shape(&self) -> Vec<usize>;

    /// Writes the block's features of window `i` of `set` into `out` (its width long).
    fn extract_into(&mut self, set: &WindowSet, i: usize, out: &mut [f32]) -> Result<()>;
}

/// What a block binds to: the dataset's manifest, the sensors the windows carry (in their
/// order) and the window length.
struct Binding<'a> {
    ds: &'a Manifest,
    sensors: &'a [SensorKind],
    window_ns: i64,
}

impl Binding<'_> {
    /// Position of the `kind` sensor among the window set's sensors; the error names what
    /// needed it and the dataset.
    fn sensor_index(&self, kind: SensorKind, what: &str) -> Result<usize> {
        self.sensors.iter().position(|&s| s == kind).ok_or_else(|| {
            anyhow!(
                "{what} need {kind} data; dataset {} has no {kind} sensor",
                self.ds.name
            )
        })
    }

    /// The manifest's entry of a sensor the windows carry.
    fn spec(&self, kind: SensorKind) -> &SensorSpec {
        self.ds
            .sensor(kind)
            .expect("the featurizer checked every sensor of the windows against the manifest")
    }

    /// Samples of the window length at `fs` Hz (`⌊MW · fs⌋`).
    fn fixed_len(&self, fs: f64) -> usize {
        (self.window_ns as f64 / 1e9 * fs + 1e-9).floor() as usize
    }

    /// The window length in seconds (messages).
    fn window_s(&self) -> f64 {
        self.window_ns as f64 / 1e9
    }

    /// The channel `name` of the `kind` sensor.
    fn find(&self, kind: SensorKind, name: &str) -> Result<ChannelRef> {
        self.find_any(kind, &[name])
    }

    /// The first of `names` that `kind` has (one channel known under several names, e.g.
    /// a CSV column and a ROS 2 joint name).
    fn find_any(&self, kind: SensorKind, names: &[&str]) -> Result<ChannelRef> {
        let s = self
            .sensors
            .iter()
            .position(|&k| k == kind)
            .ok_or_else(|| anyhow!("no {kind} sensor"))?;
        let spec = self
            .ds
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
}

/// `block` bound to the channels of `b`.
fn bind(block: FeatureBlock, b: &Binding) -> Result<Box<dyn Block>> {
    Ok(match block {
        FeatureBlock::Moments => Box::new(moments::Moments::bind(b)?),
        FeatureBlock::FftBand => Box::new(fft_band::FftBandBlock::bind(b)?),
        FeatureBlock::RmsLogRatios => Box::new(rms::LogRatios::bind(b)?),
        FeatureBlock::ColourHistogram => Box::new(colour::ColourHistogram::bind(b)?),
        FeatureBlock::Spectrogram { hamming } => {
            Box::new(spectrogram::SpectrogramBlock::bind(b, hamming)?)
        }
        FeatureBlock::WheelClockSequence => Box::new(wheel_clock::WheelClock::bind(b)?),
        FeatureBlock::ImuClockSequence => Box::new(imu_clock::ImuClock::bind(b)?),
        FeatureBlock::Reflectance => Box::new(reflectance::Reflectance::bind(b)?),
        FeatureBlock::ImuDiff => Box::new(imu_diff::ImuDiff::bind(b)?),
        FeatureBlock::ImageTile => Box::new(image::ImageTile::bind(b)?),
    })
}

/// A feature extractor bound to a dataset's channels: its blocks side by side.
pub struct Featurizer {
    sensors: Vec<SensorKind>,
    blocks: Vec<Box<dyn Block>>,
    /// Row shape of each block.
    shapes: Vec<Vec<usize>>,
    width: usize,
}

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
        for &k in sensors {
            if ds.sensor(k).is_none() {
                bail!("dataset {} has no {k} sensor", ds.name);
            }
        }
        let binding = Binding {
            ds,
            sensors,
            window_ns,
        };
        let blocks = kind
            .blocks()
            .iter()
            .map(|&block| bind(block, &binding))
            .collect::<Result<Vec<_>>>()
            .with_context(|| format!("features {kind} on dataset {}", ds.name))?;
        let shapes: Vec<Vec<usize>> = blocks.iter().map(|b| b.shape()).collect();
        let width = shapes.iter().map(|s| s.iter().product::<usize>()).sum();
        Ok(Featurizer {
            sensors: sensors.to_vec(),
            blocks,
            shapes,
            width,
        })
    }

    /// Sensors the windows must carry, in the order the featurizer expects.
    pub fn sensors(&self) -> &[SensorKind] {
        &self.sensors
    }

    /// Features per window.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Row shape of each feature block, for [`terrabench_models::presets::Preset::build`].
    pub fn blocks(&self) -> &[Vec<usize>] {
        &self.shapes
    }

    /// Writes the features of window `i` of `set` into `out` (length [`Self::width`]),
    /// each block into its slice.
    pub fn extract_into(&mut self, set: &WindowSet, i: usize, out: &mut [f32]) -> Result<()> {
        let mut rest = out;
        for (block, shape) in self.blocks.iter_mut().zip(&self.shapes) {
            let (head, tail) = rest.split_at_mut(shape.iter().product());
            block.extract_into(set, i, head)?;
            rest = tail;
        }
        Ok(())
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

#[cfg(test)]
mod tests {
    use super::*;
    use terrabench_dataset::windows::{Balancing, WindowPlan, WindowSpec};

    /// Every kind's rows on the synthetic `tiny` dataset are its blocks' rows side by
    /// side: a composite kind's row equals, bit for bit, the rows of the one-block kinds
    /// of its parts, and its width is the sum of its block shapes.
    #[test]
    fn composite_rows_are_their_blocks_side_by_side() {
        let tmp = tempfile::tempdir().unwrap();
        let task = crate::testing::tiny_task(tmp.path(), 1.0, 0.5, "");
        let ds = Dataset::open(&task.root).unwrap();
        let spec = WindowSpec::from_seconds(1.0, 0.5, Balancing::None);
        let segs = &task.split.folds[0].train;
        let plan = WindowPlan::new(&ds, &spec, segs).unwrap();
        let rows = |kind: FeatureKind| {
            let mut f = Featurizer::new(kind, &ds, plan.length_ns).unwrap();
            let set = plan.extract(&ds, segs, f.sensors()).unwrap();
            let widths: Vec<usize> = f.blocks().iter().map(|b| b.iter().product()).collect();
            assert_eq!(f.width(), widths.iter().sum::<usize>(), "{kind}");
            let x = f.matrix(&set).unwrap();
            assert!(x.rows() > 0, "{kind}");
            (x, widths)
        };
        for kind in FeatureKind::ALL
            .into_iter()
            .filter(|k| k.blocks().len() > 1)
        {
            let (x, widths) = rows(kind);
            let parts: Vec<_> = kind
                .blocks()
                .iter()
                .map(|&b| {
                    let single = FeatureKind::ALL.into_iter().find(|k| k.blocks() == [b]);
                    rows(single.expect("every block is a kind of its own"))
                })
                .collect();
            for r in 0..x.rows() {
                let joined: Vec<u32> = parts
                    .iter()
                    .flat_map(|(p, _)| p.row(r).iter().map(|v| v.to_bits()))
                    .collect();
                let row: Vec<u32> = x.row(r).iter().map(|v| v.to_bits()).collect();
                assert_eq!(row, joined, "{kind} row {r}");
            }
            assert_eq!(widths, parts.iter().map(|p| p.1[0]).collect::<Vec<_>>());
        }
    }

    #[test]
    fn blocks_refuse_windows_without_their_channels_naming_them() {
        let tmp = tempfile::tempdir().unwrap();
        let task = crate::testing::tiny_task(tmp.path(), 1.0, 0.5, "");
        let bind = |kind, sensors: &[SensorKind]| {
            let f = Featurizer::for_manifest(kind, &task.manifest, sensors, 1_000_000_000);
            format!("{:#}", f.err().expect("refused"))
        };
        let e = bind(FeatureKind::Moments, &[SensorKind::Spectrum]);
        assert!(e.contains("moments need sample channels"), "{e}");
        let e = bind(
            FeatureKind::Multimodal,
            &[SensorKind::Imu, SensorKind::Image],
        );
        assert!(
            e.contains("features multimodal") && e.contains("spectrum"),
            "{e}"
        );
        let e = bind(FeatureKind::FftBand, &[SensorKind::Wheel]);
        assert!(e.contains("no imu sensor"), "{e}");
    }
}
