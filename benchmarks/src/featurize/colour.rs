//! [`FeatureBlock::ColourHistogram`](terrabench_models::presets::FeatureBlock::ColourHistogram):
//! paper 000's visual features (Sec. IV), the 8×8×8 RGB histogram of a 32 × 32 patch, here
//! the central [`COLOUR_PATCH`]-pixel square of the window's first macro image (the ground
//! under the robot at the window's start), as pixel counts: the scale paper 000's RBF
//! width σ = 7 is set on ([`rgb_histogram_into`]).

use anyhow::Result;
use terrabench_dataset::windows::WindowSet;
use terrabench_models::features::colour::{rgb_histogram_into, HIST_BINS};
use terrabench_models::presets::COLOUR_PATCH;

use super::image::FirstImage;
use super::{Binding, Block};

/// The colour histogram of a window's first image.
pub(super) struct ColourHistogram {
    image: FirstImage,
    patch: Vec<u8>,
}

impl ColourHistogram {
    pub(super) fn bind(b: &Binding) -> Result<Self> {
        Ok(ColourHistogram {
            image: FirstImage::bind(b)?,
            patch: Vec::with_capacity(COLOUR_PATCH * COLOUR_PATCH * 3),
        })
    }
}

impl Block for ColourHistogram {
    fn shape(&self) -> Vec<usize> {
        vec![HIST_BINS]
    }

    fn extract_into(&mut self, set: &WindowSet, i: usize, out: &mut [f32]) -> Result<()> {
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
