//! Paper 000's visual features (Sec. IV): the 8×8×8 RGB histogram of a 32 × 32 patch,
//! here the central [`COLOUR_PATCH`]-pixel square of the window's first macro image (the
//! ground under the robot at the window's start), as pixel counts: the scale paper 000's
//! RBF width σ = 7 is set on ([`terrabench_models::features::colour::rgb_histogram_into`]).

use anyhow::Result;
use terrabench_dataset::windows::WindowSet;
use terrabench_dataset::{Manifest, SensorKind};
use terrabench_models::features::colour::{rgb_histogram_into, HIST_BINS};
use terrabench_models::presets::COLOUR_PATCH;

use super::neural::FirstImage;

/// The colour histogram of a window's first image.
pub(super) struct ColourInput {
    image: FirstImage,
    patch: Vec<u8>,
}

impl ColourInput {
    pub(super) fn new(ds: &Manifest, sensors: &[SensorKind]) -> Result<Self> {
        Ok(ColourInput {
            image: FirstImage::new(ds, sensors)?,
            patch: Vec::with_capacity(COLOUR_PATCH * COLOUR_PATCH * 3),
        })
    }

    /// Features per window.
    pub(super) const WIDTH: usize = HIST_BINS;

    pub(super) fn extract_into(
        &mut self,
        set: &WindowSet,
        i: usize,
        out: &mut [f32],
    ) -> Result<()> {
        let p = COLOUR_PATCH;
        let (iw, ih, px) = self.image.decode(set, i, (p, p), "colour patch")?;
        let (x0, y0) = ((iw - p) / 2, (ih - p) / 2);
        self.patch.clear();
        for y in y0..y0 + p {
            let row = (y * iw + x0) * 3;
            self.patch.extend_from_slice(&px[row..row + p * 3]);
        }
        rgb_histogram_into(&self.patch, false, out)?;
        Ok(())
    }
}
