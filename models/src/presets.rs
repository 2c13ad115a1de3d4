//! Named model configurations run by the benchmarks: each preset is a classifier plus the
//! feature extractor it expects. Classical presets ([`PRESETS`]) need nothing else;
//! neural presets ([`NEURAL_PRESETS`]) are built for the row shape of their features
//! ([`build`]).

use crate::classifier::Classifier;
use crate::error::{ModelError, Result};
use crate::mixture::{FmmClassifier, HmmClassifier, MixtureConfig};
use crate::neural::fusion::{FusionClassifier, FusionConfig, FusionMode, ModalityConfig};
use crate::neural::{Architecture, NeuralClassifier, NeuralConfig, Normalization, TrainConfig};
use crate::pnn::{Pnn, PnnConfig};
use crate::svm::{Svm, SvmConfig};

/// The neural presets (burn), built with [`build`].
pub const NEURAL_PRESETS: &[&str] = &[
    "cnn-paper001",
    "cnn",
    "lstm-paper001",
    "clstm-paper001",
    "mlp-spectral",
    "mlp-imu",
    "image-cnn",
    "fusion-learned",
    "fusion-product",
];

/// The classical presets, built with [`preset`] (or [`build`]).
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
    /// [`crate::features::spectrogram`]: paper 001's multichannel spectrogram of the IMU and
    /// wheel channels, `[Nwind, Nfreq, Nc]`, optionally Hamming-windowed.
    Spectrogram {
        /// Hamming window on each frame.
        hamming: bool,
    },
    /// IMU and wheel channels on the wheel clock, `[T, Nc]` (paper 001's LSTM input; the
    /// IMU is block-averaged over each wheel sample period).
    WheelClockSequence,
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
        n if is_neural(n) => {
            return Err(ModelError::InvalidParameter(format!(
                "{n} is a neural preset: build it for its input shape with presets::build"
            )))
        }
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
        "cnn-paper001" => FeatureKind::Spectrogram { hamming: false },
        "cnn" => FeatureKind::Spectrogram { hamming: true },
        "lstm-paper001" | "clstm-paper001" => FeatureKind::WheelClockSequence,
        "mlp-spectral" => FeatureKind::Reflectance,
        "mlp-imu" => FeatureKind::ImuDiff,
        "image-cnn" => FeatureKind::ImageTile,
        "fusion-learned" | "fusion-product" => FeatureKind::Multimodal,
        _ => return Err(unknown(name)),
    })
}

/// Whether `name` is a neural preset: trained on the training partitions with early
/// stopping on the validation partitions (classical presets train on both).
pub fn is_neural(name: &str) -> bool {
    NEURAL_PRESETS.contains(&name)
}

/// Training options of paper 004's per-modality networks (our choice of optimiser values;
/// the paper gives architectures only).
fn modality_train() -> TrainConfig {
    TrainConfig {
        max_epochs: 60,
        batch_size: 32,
        learning_rate: 1e-3,
        patience: 6,
        plateau_patience: 3,
        ..TrainConfig::paper001()
    }
}

/// The recurrent nets learn slowly at paper 001's settings: a higher rate and more
/// patience (measured on the Vulpi partition task, docs/results.md).
fn recurrent_train() -> TrainConfig {
    TrainConfig {
        learning_rate: 5e-3,
        patience: 15,
        plateau_patience: 6,
        ..TrainConfig::paper001()
    }
}

/// The C-LSTM's batch norm after the per-step filters wants larger batches: batch 32
/// raised its fold-mean validation accuracy from 0.751 to 0.762 (the LSTM's fell, 0.833
/// to 0.808, so it keeps 10).
fn clstm_train() -> TrainConfig {
    TrainConfig {
        batch_size: 32,
        ..recurrent_train()
    }
}

fn neural_config(name: &str, input: &[usize]) -> Result<NeuralConfig> {
    let (arch, normalization, train) = match name {
        "cnn-paper001" => (
            Architecture::Cnn {
                filters: 5,
                dropout: 0.0,
            },
            Normalization::PerChannel,
            TrainConfig::paper001(),
        ),
        "cnn" => (
            Architecture::Cnn {
                filters: 16,
                dropout: 0.25,
            },
            Normalization::PerChannel,
            TrainConfig {
                batch_size: 16,
                patience: 12,
                plateau_patience: 5,
                ..TrainConfig::paper001()
            },
        ),
        "lstm-paper001" => (
            Architecture::Lstm { hidden: 15 },
            Normalization::PerChannel,
            recurrent_train(),
        ),
        "clstm-paper001" => (
            Architecture::CLstm {
                filters: 5,
                hidden: 15,
            },
            Normalization::PerChannel,
            clstm_train(),
        ),
        "mlp-spectral" => (
            Architecture::Mlp {
                hidden: vec![256, 128],
                dropout: 0.25,
            },
            Normalization::PerFeature,
            modality_train(),
        ),
        "mlp-imu" => (
            Architecture::Mlp {
                hidden: vec![512, 256],
                dropout: 0.25,
            },
            Normalization::PerFeature,
            modality_train(),
        ),
        "image-cnn" => (
            Architecture::ImageCnn {
                widths: vec![16, 32, 64],
                dropout: 0.25,
            },
            Normalization::PerChannel,
            TrainConfig {
                max_epochs: 40,
                learning_rate: 2e-3,
                ..modality_train()
            },
        ),
        _ => return Err(unknown(name)),
    };
    Ok(NeuralConfig {
        name: name.into(),
        arch,
        input: input.to_vec(),
        normalization,
        train,
    })
}

fn need_blocks(name: &str, blocks: &[Vec<usize>], n: usize) -> Result<()> {
    if blocks.len() == n {
        Ok(())
    } else {
        Err(ModelError::InvalidParameter(format!(
            "preset {name} reads {n} feature block(s), got {} ({blocks:?})",
            blocks.len()
        )))
    }
}

/// Command-line overrides of a neural preset's training options.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overrides {
    /// Replaces [`TrainConfig::max_epochs`] (of every expert and head).
    pub max_epochs: Option<usize>,
    /// Replaces [`TrainConfig::seed`].
    pub seed: Option<u64>,
    /// Replaces [`TrainConfig::learning_rate`].
    pub learning_rate: Option<f64>,
}

impl Overrides {
    fn apply(&self, t: &mut TrainConfig) {
        if let Some(e) = self.max_epochs {
            t.max_epochs = e;
        }
        if let Some(s) = self.seed {
            t.seed = s;
        }
        if let Some(lr) = self.learning_rate {
            t.learning_rate = lr;
        }
    }
}

/// A fresh classifier for `name` reading rows made of feature `blocks` (one row shape per
/// block, as the preset's [`FeatureKind`] produces them: one block for every preset except
/// the fusion ones, which read reflectance, IMU differences and image tile). Classical
/// presets ignore the shapes.
pub fn build(
    name: &str,
    blocks: &[Vec<usize>],
    overrides: &Overrides,
) -> Result<Box<dyn Classifier>> {
    if !is_neural(name) {
        return preset(name);
    }
    Ok(match name {
        "fusion-learned" | "fusion-product" => {
            need_blocks(name, blocks, 3)?;
            let modalities = [
                ("spectral", "mlp-spectral"),
                ("imu", "mlp-imu"),
                ("image", "image-cnn"),
            ]
            .iter()
            .zip(blocks)
            .map(|(&(m, p), shape)| {
                let mut expert = neural_config(p, shape)?;
                overrides.apply(&mut expert.train);
                Ok(ModalityConfig {
                    name: m.into(),
                    expert,
                })
            })
            .collect::<Result<_>>()?;
            let mut head_train = TrainConfig {
                learning_rate: 3e-3,
                ..modality_train()
            };
            overrides.apply(&mut head_train);
            Box::new(FusionClassifier::new(FusionConfig {
                name: name.into(),
                modalities,
                mode: if name == "fusion-learned" {
                    FusionMode::Learned
                } else {
                    FusionMode::Product
                },
                head_hidden: vec![32],
                head_train,
                inner_folds: 3,
            })?)
        }
        _ => {
            need_blocks(name, blocks, 1)?;
            let mut config = neural_config(name, &blocks[0])?;
            overrides.apply(&mut config.train);
            Box::new(NeuralClassifier::new(config)?)
        }
    })
}

fn unknown(name: &str) -> ModelError {
    ModelError::UnknownPreset {
        name: name.into(),
        valid: format!("{}, {}", PRESETS.join(", "), NEURAL_PRESETS.join(", ")),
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
