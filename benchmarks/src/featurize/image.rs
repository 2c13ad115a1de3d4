//! [`FeatureBlock::ImageTile`](terrabench_models::presets::FeatureBlock::ImageTile): the
//! window's first macro image, box-downsampled to [`IMAGE_TILE`], values in [0, 1],
//! `[h, w, 3]` row-major (the image CNN's and paper 004's fusion input); and the first
//! image of a window, which the colour histogram reads too.

use anyhow::{anyhow, bail, Result};
use terrabench_dataset::importers::image_folder::decode_rgb8;
use terrabench_dataset::windows::WindowSet;
use terrabench_dataset::SensorKind;
use terrabench_models::presets::IMAGE_TILE;

use super::{Binding, Block};

/// The first macro image of a window: the image sensor's position in the window set.
pub(super) struct FirstImage {
    sensor: usize,
}

impl FirstImage {
    pub(super) fn bind(b: &Binding) -> Result<Self> {
        let sensor = b.sensor_index(SensorKind::Image, "image features")?;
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

/// The tile of a window's first image.
pub(super) struct ImageTile {
    image: FirstImage,
}

impl ImageTile {
    pub(super) fn bind(b: &Binding) -> Result<Self> {
        Ok(ImageTile {
            image: FirstImage::bind(b)?,
        })
    }
}

impl Block for ImageTile {
    fn shape(&self) -> Vec<usize> {
        IMAGE_TILE.to_vec()
    }

    fn extract_into(&mut self, set: &WindowSet, i: usize, out: &mut [f32]) -> Result<()> {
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
