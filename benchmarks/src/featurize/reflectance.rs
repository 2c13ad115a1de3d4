//! [`FeatureBlock::Reflectance`](terrabench_models::presets::FeatureBlock::Reflectance):
//! paper 004's calibrated reflectance ([`calibrate_into`]) averaged over the window's
//! readings that are not near dark (all readings when every one is); spectra already in
//! reflectance (spectral libraries such as earthlib) are averaged as they are.

use anyhow::{anyhow, bail, Result};
use terrabench_dataset::windows::{SensorWindow, WindowSet};
use terrabench_dataset::SensorKind;
use terrabench_models::features::spectral::calibrate_into;

use super::{Binding, Block};

/// Fraction of the reference span below which a reading counts as dark (paper 004
/// discards such readings).
const DARK_FRACTION: f32 = 0.05;

/// The spectrum sensor's lists and a calibration buffer.
pub(super) struct Reflectance {
    sensor: usize,
    /// The `values` list.
    values: usize,
    /// The `dark` and `light` reference lists of raw spectrometer counts; `None` when the
    /// values are already reflectance.
    references: Option<[usize; 2]>,
    bands: usize,
    buf: Vec<f32>,
}

impl Reflectance {
    pub(super) fn bind(b: &Binding) -> Result<Self> {
        let sensor = b.sensor_index(SensorKind::Spectrum, "reflectance features")?;
        let spec = b.spec(SensorKind::Spectrum);
        let list = |name: &str| {
            spec.lists
                .iter()
                .position(|l| l.name == name)
                .ok_or_else(|| anyhow!("spectrum sensor of {} has no {name:?} list", b.ds.name))
        };
        let values = list("values")?;
        let references = if spec.lists[values].unit == "reflectance" {
            None
        } else {
            Some([list("dark")?, list("light")?])
        };
        let bands = spec.lists[values].width;
        Ok(Reflectance {
            sensor,
            values,
            references,
            bands,
            buf: vec![0.0; bands],
        })
    }
}

impl Block for Reflectance {
    fn shape(&self) -> Vec<usize> {
        vec![self.bands]
    }

    fn extract_into(&mut self, set: &WindowSet, i: usize, out: &mut [f32]) -> Result<()> {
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
