//! Inputs of the neural presets: fixed-shape tensors per window (paper 001's spectrogram
//! and wheel-clock sequences, paper 004's reflectance, IMU differences and image tiles).
//!
//! Windows hold a sample more or less depending on where their edges fall; every tensor
//! here has a fixed shape, so each channel is cut to `⌊MW · fs⌋` samples and, where a
//! window has fewer, padded by repeating its last sample (the declared length policy).

use anyhow::{anyhow, bail, Result};
use terrabench_dataset::importers::image_folder::decode_rgb8;
use terrabench_dataset::windows::{SensorWindow, WindowSet};
use terrabench_dataset::{Manifest, SensorKind};
use terrabench_models::features::imu_diff::{imu_diff_into, PER_STEP, STEPS};
use terrabench_models::features::spectral::calibrate_into;
use terrabench_models::features::spectrogram::{Channel, Spectrogram, SpectrogramConfig};
use terrabench_models::presets::IMAGE_TILE;

use super::{find, ChannelRef};

/// Fraction of the reference span below which a reading counts as dark (paper 004
/// discards such readings).
const DARK_FRACTION: f32 = 0.05;

/// Samples of `MW` seconds at `fs` Hz.
pub(super) fn fixed_len(window_ns: i64, fs: f64) -> usize {
    (window_ns as f64 / 1e9 * fs + 1e-9).floor() as usize
}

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

/// Position of the `kind` sensor among the window set's `sensors`; the error names what
/// needed it and the dataset.
pub(super) fn sensor_index(
    ds: &Manifest,
    sensors: &[SensorKind],
    kind: SensorKind,
    what: &str,
) -> Result<usize> {
    sensors.iter().position(|&s| s == kind).ok_or_else(|| {
        anyhow!(
            "{what} need {kind} data; dataset {} has no {kind} sensor",
            ds.name
        )
    })
}

/// IMU + wheel channels of a dataset, in manifest order, with rates.
fn proprioceptive(ds: &Manifest, sensors: &[SensorKind]) -> Vec<(ChannelRef, f64)> {
    let mut v = Vec::new();
    for (s, kind) in sensors.iter().enumerate() {
        if matches!(kind, SensorKind::Imu | SensorKind::Wheel) {
            let spec = ds.sensor(*kind).expect("sensor of the dataset");
            for c in 0..spec.channels.len() {
                v.push(((s, c), spec.nominal_rate_hz));
            }
        }
    }
    v
}

/// Paper 001's multichannel spectrogram of the IMU and wheel channels.
pub(super) struct SpectrogramInput {
    spectrogram: Spectrogram,
    channels: Vec<(ChannelRef, f64, usize)>,
    bufs: Vec<Vec<f32>>,
    pub(super) shape: Vec<usize>,
}

impl SpectrogramInput {
    pub(super) fn new(
        ds: &Manifest,
        sensors: &[SensorKind],
        window_ns: i64,
        hamming: bool,
    ) -> Result<Self> {
        let channels: Vec<(ChannelRef, f64, usize)> = proprioceptive(ds, sensors)
            .into_iter()
            .map(|(r, fs)| (r, fs, fixed_len(window_ns, fs)))
            .collect();
        if channels.is_empty() {
            bail!(
                "the spectrogram needs IMU or wheel channels; dataset {} has none",
                ds.name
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
                window_ns as f64 / 1e9
            )
        })?;
        Ok(SpectrogramInput {
            bufs: vec![Vec::new(); channels.len()],
            channels,
            spectrogram,
            shape: vec![s.n_wind, s.n_freq, s.n_channels],
        })
    }

    pub(super) fn extract_into(
        &mut self,
        set: &WindowSet,
        i: usize,
        out: &mut [f32],
    ) -> Result<()> {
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

/// IMU and wheel channels on the wheel clock, `[T, Nc]`, IMU channels first. Policy:
/// **decimation** — wheel sample `k` takes the first IMU sample at or after its time (the
/// last one when none is), like MATLAB's `downsample`. No anti-aliasing filter, on
/// purpose: vibration above the wheel rate's Nyquist frequency aliases into the sequence
/// instead of being averaged away, and that energy is what separates the terrains (a box
/// mean over each wheel period scored 79.6 % against 81.3 % on the Vulpi partition task,
/// docs/results/neural-design.md).
pub(super) struct SequenceInput {
    imu: usize,
    wheel: usize,
    n_imu: usize,
    n_wheel: usize,
    steps: usize,
    pub(super) shape: Vec<usize>,
}

impl SequenceInput {
    pub(super) fn new(ds: &Manifest, sensors: &[SensorKind], window_ns: i64) -> Result<Self> {
        let pos = |k| sensor_index(ds, sensors, k, "wheel-clock sequences");
        let (imu, wheel) = (pos(SensorKind::Imu)?, pos(SensorKind::Wheel)?);
        let spec = |k| ds.sensor(k).expect("found above");
        let fs = spec(SensorKind::Wheel).nominal_rate_hz;
        let steps = fixed_len(window_ns, fs);
        if steps < 2 {
            bail!(
                "a window of {} s holds under two wheel samples at {fs} Hz",
                window_ns as f64 / 1e9
            );
        }
        let (n_imu, n_wheel) = (
            spec(SensorKind::Imu).channels.len(),
            spec(SensorKind::Wheel).channels.len(),
        );
        Ok(SequenceInput {
            imu,
            wheel,
            n_imu,
            n_wheel,
            steps,
            shape: vec![steps, n_imu + n_wheel],
        })
    }

    pub(super) fn extract_into(&self, set: &WindowSet, i: usize, out: &mut [f32]) -> Result<()> {
        let (imu, wheel) = (set.samples(i, self.imu), set.samples(i, self.wheel));
        if imu.is_empty() || wheel.is_empty() {
            bail!("window {i} holds no IMU or no wheel sample");
        }
        let nc = self.n_imu + self.n_wheel;
        let (ti, tw) = (imu.t_ns(), wheel.t_ns());
        for k in 0..self.steps {
            let kw = k.min(tw.len() - 1);
            let t = tw[kw];
            let j = ti.partition_point(|&x| x < t).min(ti.len() - 1);
            let row = &mut out[k * nc..(k + 1) * nc];
            let (row_imu, row_wheel) = row.split_at_mut(self.n_imu);
            for (c, v) in row_imu.iter_mut().enumerate() {
                *v = imu.channel(c)[j];
            }
            for (c, v) in row_wheel.iter_mut().enumerate() {
                *v = wheel.channel(c)[kw];
            }
        }
        Ok(())
    }
}

/// Calibrated reflectance averaged over the window's readings that are not near dark
/// (all readings when every one is).
pub(super) struct ReflectanceInput {
    sensor: usize,
    /// The `values` list.
    values: usize,
    /// The `dark` and `light` reference lists of raw spectrometer counts; `None` when the
    /// values are already reflectance (spectral libraries such as earthlib).
    references: Option<[usize; 2]>,
    bands: usize,
    buf: Vec<f32>,
}

impl ReflectanceInput {
    pub(super) fn new(ds: &Manifest, sensors: &[SensorKind]) -> Result<Self> {
        let sensor = sensor_index(ds, sensors, SensorKind::Spectrum, "reflectance features")?;
        let spec = ds.sensor(SensorKind::Spectrum).expect("found above");
        let list = |name: &str| {
            spec.lists
                .iter()
                .position(|l| l.name == name)
                .ok_or_else(|| anyhow!("spectrum sensor of {} has no {name:?} list", ds.name))
        };
        let values = list("values")?;
        let references = if spec.lists[values].unit == "reflectance" {
            None
        } else {
            Some([list("dark")?, list("light")?])
        };
        let bands = spec.lists[values].width;
        Ok(ReflectanceInput {
            sensor,
            values,
            references,
            bands,
            buf: vec![0.0; bands],
        })
    }

    pub(super) fn width(&self) -> usize {
        self.bands
    }

    pub(super) fn extract_into(
        &mut self,
        set: &WindowSet,
        i: usize,
        out: &mut [f32],
    ) -> Result<()> {
        let w: SensorWindow = set.samples(i, self.sensor);
        if w.is_empty() {
            bail!("window {i} holds no spectrum");
        }
        out.iter_mut().for_each(|v| *v = 0.0);
        let Some([dark, light]) = self.references else {
            // Already reflectance: the mean spectrum of the window.
            for k in 0..w.len() {
                out.iter_mut()
                    .zip(w.list_row(self.values, k))
                    .for_each(|(o, v)| *o += v);
            }
            out.iter_mut().for_each(|o| *o /= w.len() as f32);
            return Ok(());
        };
        let mut used = 0usize;
        for pass in 0..2 {
            for k in 0..w.len() {
                let [v, d, l] = [self.values, dark, light].map(|li| w.list_row(li, k));
                let cal = calibrate_into(v, d, l, DARK_FRACTION, &mut self.buf)?;
                if pass == 1 || !cal.near_dark {
                    out.iter_mut().zip(&self.buf).for_each(|(o, b)| *o += b);
                    used += 1;
                }
            }
            if used > 0 {
                break;
            }
        }
        out.iter_mut().for_each(|o| *o /= used as f32);
        Ok(())
    }
}

/// Paper 004's IMU differences over the window's last 11 IMU samples.
pub(super) struct ImuDiffInput {
    gyro: [ChannelRef; 3],
    accel: [ChannelRef; 3],
    fs: f64,
}

impl ImuDiffInput {
    pub(super) fn new(ds: &Manifest, sensors: &[SensorKind]) -> Result<Self> {
        let f = |n: &str| find(ds, sensors, SensorKind::Imu, n);
        Ok(ImuDiffInput {
            gyro: [f("wx")?, f("wy")?, f("wz")?],
            accel: [f("ax")?, f("ay")?, f("az")?],
            fs: ds
                .sensor(SensorKind::Imu)
                .expect("found above")
                .nominal_rate_hz,
        })
    }

    pub(super) const WIDTH: usize = STEPS * PER_STEP;

    pub(super) fn extract_into(&self, set: &WindowSet, i: usize, out: &mut [f32]) -> Result<()> {
        let ch = |r: ChannelRef| set.samples(i, r.0).channel(r.1);
        imu_diff_into(self.gyro.map(ch), self.accel.map(ch), self.fs, out)?;
        Ok(())
    }
}

/// The first macro image of a window: the image sensor's position in the window set.
pub(super) struct FirstImage {
    sensor: usize,
}

impl FirstImage {
    pub(super) fn new(ds: &Manifest, sensors: &[SensorKind]) -> Result<Self> {
        let sensor = sensor_index(ds, sensors, SensorKind::Image, "image features")?;
        Ok(FirstImage { sensor })
    }

    /// Width, height and RGB bytes of window `i`'s first image, refused when smaller
    /// than `min_w × min_h` (`what` names the use in the message).
    pub(super) fn decode(
        &self,
        set: &WindowSet,
        i: usize,
        (min_w, min_h): (usize, usize),
        what: &str,
    ) -> Result<(usize, usize, Vec<u8>)> {
        let bytes = set
            .samples(i, self.sensor)
            .image(0)
            .ok_or_else(|| anyhow!("window {i} holds no image"))?;
        let (iw, ih, px) =
            decode_rgb8(bytes).map_err(|e| anyhow!("window {i}: image does not decode: {e}"))?;
        let (iw, ih) = (iw as usize, ih as usize);
        if iw < min_w || ih < min_h {
            bail!("window {i}: image {iw}×{ih} is smaller than the {min_w}×{min_h} {what}");
        }
        Ok((iw, ih, px))
    }
}

/// The window's first macro image, box-downsampled to [`IMAGE_TILE`], values in [0, 1],
/// `[h, w, 3]` row-major.
pub(super) struct ImageInput {
    image: FirstImage,
}

impl ImageInput {
    pub(super) fn new(ds: &Manifest, sensors: &[SensorKind]) -> Result<Self> {
        Ok(ImageInput {
            image: FirstImage::new(ds, sensors)?,
        })
    }

    pub(super) fn extract_into(&self, set: &WindowSet, i: usize, out: &mut [f32]) -> Result<()> {
        let [th, tw, _] = IMAGE_TILE;
        let (iw, ih, px) = self.image.decode(set, i, (tw, th), "tile")?;
        let (fy, fx) = (ih / th, iw / tw);
        let norm = 1.0 / (255.0 * (fx * fy) as f32);
        for y in 0..th {
            for x in 0..tw {
                for c in 0..3 {
                    let mut sum = 0u32;
                    for dy in 0..fy {
                        for dx in 0..fx {
                            sum += px[((y * fy + dy) * iw + x * fx + dx) * 3 + c] as u32;
                        }
                    }
                    out[(y * tw + x) * 3 + c] = sum as f32 * norm;
                }
            }
        }
        Ok(())
    }
}
