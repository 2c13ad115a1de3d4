//! The feature extractors a preset (or `terrabench export --features NAME`) can ask for,
//! each with the one name the command line and task files use.

use std::fmt;
use std::str::FromStr;

use crate::error::{ModelError, Result};

/// The feature extractor a preset is meant to be fed with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FeatureKind {
    /// [`crate::features::moments`]: 4 moments per channel at native rate (paper 001).
    Moments,
    /// [`crate::features::fft_band`]: FFT magnitudes over 3–30 Hz of z-acceleration, pitch
    /// rate and roll rate (paper 003).
    FftBand,
    /// [`crate::features::rms`]: paper 000's three log RMS ratios over W = 128 samples.
    RmsLogRatios,
    /// [`crate::features::colour`]: 8×8×8 RGB histogram (pixel counts) of the central
    /// [`COLOUR_PATCH`]×[`COLOUR_PATCH`] patch of the window's first macro image (paper 000).
    ColourHistogram,
    /// Paper 000's visual track: the three RMS log-ratios, then the colour histogram
    /// (the proprioceptive block labels the visual one, [`crate::self_supervised`]).
    RmsAndColour,
    /// [`crate::features::spectrogram`]: paper 001's multichannel spectrogram of the IMU and
    /// wheel channels, `[Nwind, Nfreq, Nc]`, optionally Hamming-windowed.
    Spectrogram {
        /// Hamming window on each frame.
        hamming: bool,
    },
    /// IMU and wheel channels on the wheel clock, `[T, Nc]` (paper 001's LSTM input; the
    /// IMU is block-averaged over each wheel sample period).
    WheelClockSequence,
    /// The raw IMU channels at the IMU clock, `[T, Nc]`, followed by the wheel channels
    /// (when the windows carry them) linearly interpolated onto the IMU sample times
    /// (MiniRocket's input).
    ImuClockSequence,
    /// Calibrated reflectance, averaged over the window's readings, `[bands]` (paper 004).
    Reflectance,
    /// [`crate::features::imu_diff`]: paper 004's 10 consecutive IMU samples with
    /// derivatives, `[90]`.
    ImuDiff,
    /// The window's first macro image, box-downsampled to 32×32 RGB in [0, 1],
    /// `[32, 32, 3]`.
    ImageTile,
    /// The three blocks above in order: reflectance, IMU differences, image tile.
    Multimodal,
}

/// Shape of the image tiles of [`FeatureKind::ImageTile`].
pub const IMAGE_TILE: [usize; 3] = [32, 32, 3];

/// Side of the square image patch [`FeatureKind::ColourHistogram`] counts (paper 000's
/// 32 × 32 pixels).
pub const COLOUR_PATCH: usize = 32;

/// Every extractor that can be computed from windows, with its name.
const NAMES: [(&str, FeatureKind); 13] = [
    ("moments", FeatureKind::Moments),
    ("fft-band", FeatureKind::FftBand),
    ("rms-log-ratios", FeatureKind::RmsLogRatios),
    ("colour-histogram", FeatureKind::ColourHistogram),
    ("rms-log-ratios+colour-histogram", FeatureKind::RmsAndColour),
    ("spectrogram", FeatureKind::Spectrogram { hamming: false }),
    (
        "spectrogram-hamming",
        FeatureKind::Spectrogram { hamming: true },
    ),
    ("wheel-clock-sequence", FeatureKind::WheelClockSequence),
    ("imu-clock-sequence", FeatureKind::ImuClockSequence),
    ("reflectance", FeatureKind::Reflectance),
    ("imu-diff", FeatureKind::ImuDiff),
    ("image-tile", FeatureKind::ImageTile),
    ("multimodal", FeatureKind::Multimodal),
];

impl FeatureKind {
    /// The extractors `export --features` offers, in listing order.
    pub fn computable() -> impl Iterator<Item = FeatureKind> {
        NAMES.iter().map(|&(_, k)| k)
    }

    /// The extractor's name (`moments`, `fft-band`, ...).
    pub fn name(self) -> &'static str {
        NAMES
            .iter()
            .find(|(_, n)| *n == self)
            .expect("every kind is named")
            .0
    }
}

impl fmt::Display for FeatureKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for FeatureKind {
    type Err = ModelError;

    fn from_str(s: &str) -> Result<FeatureKind> {
        NAMES
            .iter()
            .find(|(n, _)| *n == s)
            .map(|&(_, k)| k)
            .ok_or_else(|| {
                let names: Vec<&str> = NAMES.iter().map(|(n, _)| *n).collect();
                ModelError::InvalidParameter(format!(
                    "unknown feature extractor {s:?}: use one of {}",
                    names.join(", ")
                ))
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for k in FeatureKind::computable() {
            assert_eq!(k.name().parse::<FeatureKind>().unwrap(), k);
        }
    }
}
