//! Named model configurations run by the benchmarks (issue 4): each preset is a
//! classifier plus the feature extractor it expects.

use crate::classifier::Classifier;
use crate::error::{ModelError, Result};
use crate::mixture::{FmmClassifier, HmmClassifier, MixtureConfig};
use crate::pnn::{Pnn, PnnConfig};
use crate::svm::{Svm, SvmConfig};

/// Every valid preset name.
pub const PRESETS: &[&str] = &[
    "svm-paper001",
    "svm-paper000",
    "pnn-paper003",
    "fmm-paper000",
    "hmm-paper000",
];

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
    /// [`crate::features::colour`]: 8×8×8 RGB histogram of a 32×32 patch (paper 000).
    ColourHistogram,
}

/// A fresh, unfitted classifier for `name`; the error lists the valid names.
/// `svm-paper001` is MATLAB's per-binary-learner configuration ([`SvmConfig::paper001`]:
/// own standardisation and kernel scale "auto" per machine); the global scikit-learn-style
/// variant is [`SvmConfig::paper001_global`], not a preset.
pub fn preset(name: &str) -> Result<Box<dyn Classifier>> {
    Ok(match name {
        "svm-paper001" => Box::new(Svm::new(SvmConfig::paper001())),
        "svm-paper000" => Box::new(Svm::new(SvmConfig::paper000())),
        "pnn-paper003" => Box::new(Pnn::new(PnnConfig::paper003())),
        "fmm-paper000" => Box::new(FmmClassifier::new(MixtureConfig::paper000(name))),
        "hmm-paper000" => Box::new(HmmClassifier::new(MixtureConfig::paper000(name))),
        _ => return Err(unknown(name)),
    })
}

/// Which features `name` uses. `svm-paper000` is paper 000's visual classifier (colour
/// histograms); the benchmark may also run it on proprioceptive features.
pub fn preset_features(name: &str) -> Result<FeatureKind> {
    Ok(match name {
        "svm-paper001" => FeatureKind::Moments,
        "svm-paper000" => FeatureKind::ColourHistogram,
        "pnn-paper003" => FeatureKind::FftBand,
        "fmm-paper000" | "hmm-paper000" => FeatureKind::RmsLogRatios,
        _ => return Err(unknown(name)),
    })
}

fn unknown(name: &str) -> ModelError {
    ModelError::UnknownPreset {
        name: name.into(),
        valid: PRESETS.join(", "),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_builds_and_names_its_features() {
        for &p in PRESETS {
            assert_eq!(preset(p).unwrap().name(), p);
            preset_features(p).unwrap();
        }
    }

    #[test]
    fn unknown_preset_lists_valid_names() {
        let e = preset("svm-paper999").err().unwrap().to_string();
        for &p in PRESETS {
            assert!(e.contains(p), "{e}");
        }
    }
}
