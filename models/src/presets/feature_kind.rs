//! The feature extractors a preset (or `terrabench export --features NAME`) can ask for,
//! each with the one name the command line and task files use, and the blocks its rows
//! are made of ([`FeatureBlock`]: one extractor each, bound to a dataset's channels by
//! the `terrabench` crate's `featurize` module). Every kind is one entry of the list
//! below: a new kind made of existing blocks is one line there.

use std::fmt;
use std::str::FromStr;

use crate::error::{ModelError, Result};

/// One extractor's part of a feature row, in the order a [`FeatureKind`] lists them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FeatureBlock {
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
    /// [`crate::features::spectrogram`]: paper 001's multichannel spectrogram of the IMU and
    /// wheel channels, `[Nwind, Nfreq, Nc]`, optionally Hamming-windowed.
    Spectrogram {
        /// Hamming window on each frame.
        hamming: bool,
    },
    /// IMU and wheel channels on the wheel clock, `[T, Nc]` (paper 001's LSTM input; the
    /// IMU decimated to the wheel samples' times).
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
    /// `[32, 32, 3]` ([`IMAGE_TILE`]).
    ImageTile,
}

/// Shape of the image tiles of [`FeatureBlock::ImageTile`].
pub const IMAGE_TILE: [usize; 3] = [32, 32, 3];

/// Side of the square image patch [`FeatureBlock::ColourHistogram`] counts (paper 000's
/// 32 × 32 pixels).
pub const COLOUR_PATCH: usize = 32;

/// Declares the feature kinds from one list: the enum (variants in listing order), each
/// kind's name and its blocks.
macro_rules! feature_kinds {
    ($(
        $(#[$doc:meta])*
        $variant:ident = $name:literal => [$($block:expr),+ $(,)?];
    )*) => {
        /// The feature extractor a preset is meant to be fed with: one or more
        /// [`FeatureBlock`]s side by side in each row.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum FeatureKind {
            $($(#[$doc])* $variant,)*
        }

        impl FeatureKind {
            /// Every kind, in listing order.
            pub const ALL: [FeatureKind; [$(stringify!($variant)),*].len()] =
                [$(FeatureKind::$variant),*];

            /// The extractor's name (`moments`, `fft-band`, ...).
            pub fn name(self) -> &'static str {
                match self {
                    $(FeatureKind::$variant => $name,)*
                }
            }

            /// The blocks of its rows, in row order.
            pub fn blocks(self) -> &'static [FeatureBlock] {
                match self {
                    $(FeatureKind::$variant => &[$($block),+],)*
                }
            }
        }
    };
}

feature_kinds! {
    /// Paper 001's moments of every channel.
    Moments = "moments" => [FeatureBlock::Moments];
    /// Paper 003's FFT band of az, wy, wx.
    FftBand = "fft-band" => [FeatureBlock::FftBand];
    /// Paper 000's three RMS log-ratios.
    RmsLogRatios = "rms-log-ratios" => [FeatureBlock::RmsLogRatios];
    /// Paper 000's colour histogram.
    ColourHistogram = "colour-histogram" => [FeatureBlock::ColourHistogram];
    /// Paper 000's visual track: the three RMS log-ratios, then the colour histogram
    /// (the proprioceptive block labels the visual one, [`crate::self_supervised`]).
    RmsAndColour = "rms-log-ratios+colour-histogram" =>
        [FeatureBlock::RmsLogRatios, FeatureBlock::ColourHistogram];
    /// Paper 001's spectrogram (rectangular frames).
    Spectrogram = "spectrogram" => [FeatureBlock::Spectrogram { hamming: false }];
    /// Paper 001's spectrogram with Hamming-windowed frames.
    SpectrogramHamming = "spectrogram-hamming" => [FeatureBlock::Spectrogram { hamming: true }];
    /// IMU and wheel channels on the wheel clock.
    WheelClockSequence = "wheel-clock-sequence" => [FeatureBlock::WheelClockSequence];
    /// IMU and wheel channels on the IMU clock.
    ImuClockSequence = "imu-clock-sequence" => [FeatureBlock::ImuClockSequence];
    /// The Hamming spectrogram, then the IMU-clock sequence: a CNN's and a time-series
    /// classifier's inputs side by side ([`crate::blend`]).
    SpectrogramAndImuClock = "spectrogram-hamming+imu-clock-sequence" =>
        [FeatureBlock::Spectrogram { hamming: true }, FeatureBlock::ImuClockSequence];
    /// Paper 004's calibrated reflectance.
    Reflectance = "reflectance" => [FeatureBlock::Reflectance];
    /// Paper 004's IMU differences.
    ImuDiff = "imu-diff" => [FeatureBlock::ImuDiff];
    /// The image tile.
    ImageTile = "image-tile" => [FeatureBlock::ImageTile];
    /// Paper 004's three modalities in order: reflectance, IMU differences, image tile.
    Multimodal = "multimodal" =>
        [FeatureBlock::Reflectance, FeatureBlock::ImuDiff, FeatureBlock::ImageTile];
}

impl FeatureKind {
    /// The extractors `export --features` offers, in listing order.
    pub fn computable() -> impl Iterator<Item = FeatureKind> {
        FeatureKind::ALL.into_iter()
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
        FeatureKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| ModelError::UnknownFeatureKind {
                name: s.to_string(),
                valid: FeatureKind::ALL.map(FeatureKind::name).join(", "),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_are_unique() {
        for k in FeatureKind::computable() {
            assert_eq!(k.name().parse::<FeatureKind>().unwrap(), k);
            assert!(!k.blocks().is_empty());
        }
        let mut names = FeatureKind::ALL.map(FeatureKind::name).to_vec();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), FeatureKind::ALL.len());
        let e = "moment".parse::<FeatureKind>().unwrap_err().to_string();
        assert!(e.contains("\"moment\"") && e.contains("multimodal"), "{e}");
    }
}
