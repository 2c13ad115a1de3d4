//! The named model configurations the benchmarks run. A [`Preset`] is parsed once (from a
//! command line with [`std::str::FromStr`], from a task file with serde) and knows
//! everything the runner asks of it: its one-line description, the features it reads
//! ([`FeatureKind`]), how it trains ([`Training`]: supervised on training + validation,
//! on training with early stopping on validation, or unsupervised clustering) and how to
//! build its model ([`Preset::build`]). Names are matched in one place, [`Preset::ALL`];
//! the CLI's `--help`, the task-file parser and the README's table come from it.

mod configs;
mod feature_kind;

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

pub use configs::{ensemble_config, CNN_ENSEMBLE_SIZE};
pub use feature_kind::{FeatureKind, COLOUR_PATCH, IMAGE_TILE};

use crate::classifier::Classifier;
use crate::error::{ModelError, Result};
use crate::neural::TrainConfig;

/// A model preset: a classifier configuration plus the features it is meant to be fed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(into = "&'static str", try_from = "String")]
pub enum Preset {
    /// Paper 001's SVM on moment features (MATLAB's per-learner configuration).
    SvmPaper001,
    /// Paper 003's probabilistic neural network on FFT-band features.
    PnnPaper003,
    /// Paper 000's finite Gaussian mixture on RMS log-ratios (clustering, no labels).
    FmmPaper000,
    /// Paper 000's Gaussian HMM on RMS log-ratios (clustering, no labels).
    HmmPaper000,
    /// Paper 000's visual track: the colour-histogram SVM trained on the labels the
    /// proprioceptive clustering gives (no ground truth).
    SvmPaper000,
    /// The same colour-histogram SVM trained on the true labels (the visual track's upper
    /// bound).
    SvmPaper000Labels,
    /// MiniRocket + ridge (Dempster et al. 2021) on the raw channels at the IMU clock.
    MiniRocket,
    /// Paper 001's spectrogram CNN.
    CnnPaper001,
    /// The improved spectrogram CNN (Hamming frames, 16 filters, dropout).
    Cnn,
    /// A seed ensemble of [`Preset::Cnn`] (mean log-probabilities); its size was chosen
    /// on the validation partitions.
    CnnEnsemble,
    /// The spectrogram CNN with a stack of conv → BN → ReLU stages; its depth and widths
    /// were chosen on the validation partitions.
    CnnDeep,
    /// Paper 001's LSTM on the wheel-clock sequence.
    LstmPaper001,
    /// Paper 001's convolutional LSTM on the wheel-clock sequence.
    ClstmPaper001,
    /// Paper 004's spectral MLP.
    MlpSpectral,
    /// Paper 004's IMU MLP.
    MlpImu,
    /// A small image CNN on 32×32 tiles.
    ImageCnn,
    /// Paper 004's learned fusion of the three modality networks.
    FusionLearned,
    /// Product-of-experts fusion of the three modality networks.
    FusionProduct,
}

/// How a preset uses a fold's training and validation partitions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Training {
    /// Fitted on training + validation; selects nothing on validation (PNN picks σ by
    /// leave-one-partition-out inside the training rows, MiniRocket's ridge its α by
    /// leave-one-out).
    Supervised,
    /// Fitted on training only, epoch by epoch, with early stopping and learning-rate
    /// decay on the validation partitions.
    EarlyStopping,
    /// Clusters fitted without labels; training labels only name the clusters afterwards
    /// (Hungarian matching, paper 000). Also runs paper 000's no-fold protocol.
    Unsupervised,
    /// Fitted on training + validation with labels made by clustering another modality
    /// (paper 000's visual track: the proprioceptive clusters label the images); the true
    /// training labels only name the clusters.
    SelfSupervised,
}

impl Training {
    /// What a fold's model is fitted on, in a few words (tables, `--help`).
    pub fn summary(self) -> &'static str {
        match self {
            Training::Supervised => "train + validation",
            Training::EarlyStopping => "train; early stopping on validation",
            Training::Unsupervised => "clusters, no labels",
            Training::SelfSupervised => "train + validation, labelled by clusters",
        }
    }
}

/// Name, training, features and description of every preset, in the order `--help` and
/// the README list them.
const TABLE: [(Preset, &str, Training, &str); 18] = [
    (
        Preset::SvmPaper001,
        "svm-paper001",
        Training::Supervised,
        "paper 001: SVM (one-vs-one, polynomial degree 4, C = 100, per-machine scaling) on moments",
    ),
    (
        Preset::PnnPaper003,
        "pnn-paper003",
        Training::Supervised,
        "paper 003: probabilistic neural network on FFT-band magnitudes of az, wy, wx (z-scored on the training rows)",
    ),
    (
        Preset::FmmPaper000,
        "fmm-paper000",
        Training::Unsupervised,
        "paper 000: Gaussian mixture clustering of RMS log-ratios (no labels)",
    ),
    (
        Preset::HmmPaper000,
        "hmm-paper000",
        Training::Unsupervised,
        "paper 000: Gaussian HMM clustering of RMS log-ratios (no labels)",
    ),
    (
        Preset::SvmPaper000,
        "svm-paper000",
        Training::SelfSupervised,
        "paper 000: colour-histogram SVM (one-vs-all RBF, C and width by grid search on held-out training segments) trained on the FMM clusters of the RMS log-ratios (no ground truth)",
    ),
    (
        Preset::SvmPaper000Labels,
        "svm-paper000-labels",
        Training::Supervised,
        "paper 000's colour-histogram SVM trained on the true labels (the visual track's upper bound)",
    ),
    (
        Preset::MiniRocket,
        "minirocket",
        Training::Supervised,
        "MiniRocket (Dempster et al. 2021; 9,996 PPV features, aeon's defaults) + standardized ridge, alpha by leave-one-out",
    ),
    (
        Preset::CnnPaper001,
        "cnn-paper001",
        Training::EarlyStopping,
        "paper 001: spectrogram CNN (5 filters)",
    ),
    (
        Preset::Cnn,
        "cnn",
        Training::EarlyStopping,
        "spectrogram CNN, Hamming frames, 16 filters, dropout 0.25",
    ),
    (
        Preset::CnnEnsemble,
        "cnn-ensemble",
        Training::EarlyStopping,
        "seed ensemble of 3 `cnn` nets (mean log-probabilities; size chosen on validation)",
    ),
    (
        Preset::CnnDeep,
        "cnn-deep",
        Training::EarlyStopping,
        "spectrogram CNN, Hamming frames, two conv-BN-ReLU stages of 16 planes, dropout 0.25 (depth chosen on validation)",
    ),
    (
        Preset::LstmPaper001,
        "lstm-paper001",
        Training::EarlyStopping,
        "paper 001: LSTM (15 units) on IMU + wheel channels at the wheel clock",
    ),
    (
        Preset::ClstmPaper001,
        "clstm-paper001",
        Training::EarlyStopping,
        "paper 001: convolutional LSTM on IMU + wheel channels at the wheel clock",
    ),
    (
        Preset::MlpSpectral,
        "mlp-spectral",
        Training::EarlyStopping,
        "paper 004: MLP on calibrated reflectance spectra",
    ),
    (
        Preset::MlpImu,
        "mlp-imu",
        Training::EarlyStopping,
        "paper 004: MLP on 10 IMU samples with derivatives",
    ),
    (
        Preset::ImageCnn,
        "image-cnn",
        Training::EarlyStopping,
        "small CNN on 32x32 macro-image tiles (no pretrained weights)",
    ),
    (
        Preset::FusionLearned,
        "fusion-learned",
        Training::EarlyStopping,
        "paper 004: learned fusion head on the modality networks' out-of-fold logits",
    ),
    (
        Preset::FusionProduct,
        "fusion-product",
        Training::EarlyStopping,
        "product-of-experts fusion of the spectral, IMU and image networks",
    ),
];

impl Preset {
    /// Every preset, in listing order.
    pub const ALL: [Preset; TABLE.len()] = {
        let mut all = [Preset::SvmPaper001; TABLE.len()];
        let mut i = 0;
        while i < TABLE.len() {
            all[i] = TABLE[i].0;
            i += 1;
        }
        all
    };

    fn row(self) -> &'static (Preset, &'static str, Training, &'static str) {
        TABLE
            .iter()
            .find(|r| r.0 == self)
            .expect("every preset has a row")
    }

    /// The preset's name (`svm-paper001`, `cnn`, ...): task files and `--model` use it.
    pub fn name(self) -> &'static str {
        self.row().1
    }

    /// One line saying what the preset is (`--help`, README).
    pub fn description(self) -> &'static str {
        self.row().3
    }

    /// How it trains on a fold.
    pub fn training(self) -> Training {
        self.row().2
    }

    /// Whether it is fitted on the training partitions only and given the validation
    /// partitions for early stopping (the neural presets).
    pub fn uses_validation(self) -> bool {
        self.training() == Training::EarlyStopping
    }

    /// Whether it is a burn network (trained epoch by epoch, one fold after another).
    pub fn is_neural(self) -> bool {
        self.uses_validation()
    }

    /// Whether it clusters without labels (paper 000's FMM / HMM).
    pub fn is_unsupervised(self) -> bool {
        self.training() == Training::Unsupervised
    }

    /// The feature extractor the preset reads.
    pub fn features(self) -> FeatureKind {
        match self {
            Preset::SvmPaper001 => FeatureKind::Moments,
            Preset::PnnPaper003 => FeatureKind::FftBand,
            Preset::FmmPaper000 | Preset::HmmPaper000 => FeatureKind::RmsLogRatios,
            Preset::SvmPaper000 => FeatureKind::RmsAndColour,
            Preset::SvmPaper000Labels => FeatureKind::ColourHistogram,
            Preset::MiniRocket => FeatureKind::ImuClockSequence,
            Preset::CnnPaper001 => FeatureKind::Spectrogram { hamming: false },
            Preset::Cnn | Preset::CnnEnsemble | Preset::CnnDeep => {
                FeatureKind::Spectrogram { hamming: true }
            }
            Preset::LstmPaper001 | Preset::ClstmPaper001 => FeatureKind::WheelClockSequence,
            Preset::MlpSpectral => FeatureKind::Reflectance,
            Preset::MlpImu => FeatureKind::ImuDiff,
            Preset::ImageCnn => FeatureKind::ImageTile,
            Preset::FusionLearned | Preset::FusionProduct => FeatureKind::Multimodal,
        }
    }

    /// A fresh, unfitted model reading rows made of feature `blocks` (one row shape per
    /// block, as [`Preset::features`] produces them: one block for every preset but the
    /// fusion ones, which read reflectance, IMU differences and image tile), with
    /// `overrides` applied to the neural presets' training options. Classical presets
    /// ignore the shapes and the overrides, but for `minirocket`, which reads its `[T, C]`
    /// block shape and takes `overrides.seed`.
    pub fn build(
        self,
        blocks: &[Vec<usize>],
        overrides: &Overrides,
    ) -> Result<Box<dyn Classifier>> {
        configs::build(self, blocks, overrides)
    }

    /// The model of a clustering preset (`fmm-paper000`, `hmm-paper000`) behind the
    /// sequence-aware [`crate::mixture::Clustering`] interface, for protocols that decide
    /// where the sequences of the time series begin (paper 000's concatenated recordings,
    /// their random orderings, one sequence per recording); `None` for the other presets.
    pub fn clustering(self) -> Option<crate::mixture::Clustering> {
        configs::clustering(self)
    }

    /// The network of a single-network neural preset for rows of shape `input`, with its
    /// normalization and training options (`None` for the classical and fusion presets):
    /// for tools that train the network outside the runner, such as timing examples.
    pub fn neural_config(self, input: &[usize]) -> Option<crate::neural::NeuralConfig> {
        if !self.is_neural() || matches!(self, Preset::FusionLearned | Preset::FusionProduct) {
            return None;
        }
        configs::neural_config(self, input).ok()
    }

    /// The configuration of a fusion preset (its experts and head) for feature `blocks`,
    /// for tools that compare its design choices; an error for the other presets.
    pub fn fusion_config(
        self,
        blocks: &[Vec<usize>],
        overrides: &Overrides,
    ) -> Result<crate::neural::fusion::FusionConfig> {
        configs::fusion_config(self, blocks, overrides)
    }

    /// The valid names, comma-separated (error messages).
    pub fn names() -> String {
        Preset::ALL.map(Preset::name).join(", ")
    }
}

impl fmt::Display for Preset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Preset {
    type Err = ModelError;

    fn from_str(s: &str) -> Result<Preset> {
        TABLE
            .iter()
            .find(|r| r.1 == s)
            .map(|r| r.0)
            .ok_or_else(|| ModelError::UnknownPreset {
                name: s.to_string(),
                valid: Preset::names(),
            })
    }
}

impl From<Preset> for &'static str {
    fn from(p: Preset) -> &'static str {
        p.name()
    }
}

impl TryFrom<String> for Preset {
    type Error = ModelError;

    fn try_from(s: String) -> Result<Preset> {
        s.parse()
    }
}

/// Command-line (or task-file) overrides of a neural preset's training options.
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
    /// Writes the overrides that are set into `t`.
    pub fn apply(&self, t: &mut TrainConfig) {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back_and_are_unique() {
        for p in Preset::ALL {
            assert_eq!(p.name().parse::<Preset>().unwrap(), p);
            assert_eq!(p.to_string(), p.name());
            let json = serde_json::to_string(&p).unwrap();
            assert_eq!(json, format!("\"{}\"", p.name()));
            assert_eq!(serde_json::from_str::<Preset>(&json).unwrap(), p);
            assert!(!p.description().is_empty());
        }
        let mut names: Vec<&str> = Preset::ALL.iter().map(|p| p.name()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), Preset::ALL.len());
    }

    #[test]
    fn unknown_preset_lists_valid_names() {
        let e = "svm-paper999".parse::<Preset>().unwrap_err().to_string();
        for p in Preset::ALL {
            assert!(e.contains(p.name()), "{e}");
        }
    }

    #[test]
    fn every_classical_preset_builds_under_its_name() {
        for p in Preset::ALL.into_iter().filter(|p| !p.is_neural()) {
            assert_eq!(
                p.build(&[], &Overrides::default()).unwrap().name(),
                p.name()
            );
        }
    }
}
