//! The named model configurations the benchmarks run. A [`Preset`] is parsed once (from a
//! command line with [`std::str::FromStr`], from a task file with serde) and knows
//! everything the runner asks of it: its one-line description, the features it reads
//! ([`FeatureKind`]), how it trains ([`Training`]: supervised on training + validation,
//! on training with early stopping on validation, or unsupervised clustering), whether it
//! is a neural net and how to build its model ([`Preset::build`]). All of it is declared
//! in one entry per preset of the `presets!` list below, which also makes the enum and
//! [`Preset::ALL`]; the CLI's `--help`, the task-file parser and the README's table come
//! from it.

mod configs;
mod feature_kind;

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use configs::Build;
pub use configs::{ensemble_config, CNN_ENSEMBLE_SIZE};
pub use feature_kind::{FeatureBlock, FeatureKind, COLOUR_PATCH, IMAGE_TILE};

use crate::classifier::Classifier;
use crate::error::{ModelError, Result};
use crate::neural::TrainConfig;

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

    /// Whether the model is fitted on the training partitions only and given the
    /// validation partitions to stop on (otherwise it is fitted on both).
    pub fn uses_validation(self) -> bool {
        match self {
            Training::EarlyStopping => true,
            Training::Supervised | Training::Unsupervised | Training::SelfSupervised => false,
        }
    }
}

/// Everything about a preset, declared in one entry of the list below.
struct Spec {
    name: &'static str,
    training: Training,
    features: FeatureKind,
    build: Build,
    description: &'static str,
}

/// Declares the presets from one list: the enum (variants in listing order, with their
/// docs), [`Preset::ALL`] and each preset's [`Spec`]. An entry lacking any fact does not
/// compile.
macro_rules! presets {
    ($(
        $(#[$doc:meta])*
        $variant:ident = $name:literal {
            training: $training:ident,
            features: $features:ident,
            build: $build:ident($recipe:expr),
            description: $description:literal $(,)?
        }
    )*) => {
        /// A model preset: a classifier configuration plus the features it is meant to be
        /// fed.
        #[derive(
            Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize,
        )]
        #[serde(into = "&'static str", try_from = "String")]
        pub enum Preset {
            $($(#[$doc])* $variant,)*
        }

        impl Preset {
            /// Every preset, in listing order.
            pub const ALL: [Preset; [$(stringify!($variant)),*].len()] = [$(Preset::$variant),*];

            /// The preset's entry.
            fn spec(self) -> Spec {
                match self {
                    $(Preset::$variant => Spec {
                        name: $name,
                        training: Training::$training,
                        features: FeatureKind::$features,
                        build: Build::$build($recipe),
                        description: $description,
                    },)*
                }
            }
        }
    };
}

presets! {
    /// Paper 001's SVM on moment features (MATLAB's per-learner configuration).
    SvmPaper001 = "svm-paper001" {
        training: Supervised,
        features: Moments,
        build: Classical(configs::svm_paper001),
        description: "paper 001: SVM (one-vs-one, polynomial degree 4, C = 100, per-machine scaling) on moments",
    }
    /// Paper 003's probabilistic neural network on FFT-band features.
    PnnPaper003 = "pnn-paper003" {
        training: Supervised,
        features: FftBand,
        build: Classical(configs::pnn_paper003),
        description: "paper 003: probabilistic neural network on FFT-band magnitudes of az, wy, wx (z-scored on the training rows)",
    }
    /// Paper 000's finite Gaussian mixture on RMS log-ratios (clustering, no labels).
    FmmPaper000 = "fmm-paper000" {
        training: Unsupervised,
        features: RmsLogRatios,
        build: Clustering(configs::fmm_paper000),
        description: "paper 000: Gaussian mixture clustering of RMS log-ratios (no labels)",
    }
    /// Paper 000's Gaussian HMM on RMS log-ratios (clustering, no labels).
    HmmPaper000 = "hmm-paper000" {
        training: Unsupervised,
        features: RmsLogRatios,
        build: Clustering(configs::hmm_paper000),
        description: "paper 000: Gaussian HMM clustering of RMS log-ratios (no labels)",
    }
    /// Paper 000's visual track: the colour-histogram SVM trained on the labels the
    /// proprioceptive clustering gives (no ground truth).
    SvmPaper000 = "svm-paper000" {
        training: SelfSupervised,
        features: RmsAndColour,
        build: Classical(configs::svm_paper000),
        description: "paper 000: colour-histogram SVM (one-vs-all RBF, C and width by grid search on held-out training segments) trained on the FMM clusters of the RMS log-ratios (no ground truth)",
    }
    /// The same colour-histogram SVM trained on the true labels (the visual track's upper
    /// bound).
    SvmPaper000Labels = "svm-paper000-labels" {
        training: Supervised,
        features: ColourHistogram,
        build: Classical(configs::svm_paper000_labels),
        description: "paper 000's colour-histogram SVM trained on the true labels (the visual track's upper bound)",
    }
    /// MiniRocket + ridge (Dempster et al. 2021) on the raw channels at the IMU clock.
    MiniRocket = "minirocket" {
        training: Supervised,
        features: ImuClockSequence,
        build: Classical(configs::minirocket),
        description: "MiniRocket (Dempster et al. 2021; 9,996 PPV features, aeon's defaults) + standardized ridge, alpha by leave-one-out",
    }
    /// MultiRocket-Hydra + ridge (Dempster et al. 2023; Tan et al. 2022) on the raw
    /// channels at the IMU clock.
    MultiRocketHydra = "multirocket-hydra" {
        training: Supervised,
        features: ImuClockSequence,
        build: Classical(configs::multirocket_hydra),
        description: "MultiRocket-Hydra (Hydra k=8, g=64 + MultiRocket's 49,728 features, aeon's defaults; sparse / standard scaling) + ridge, alpha by leave-one-out",
    }
    /// `cnn` and `multirocket-hydra` blended with weights fitted on validation.
    CnnMultiRocketHydra = "cnn-multirocket-hydra" {
        training: EarlyStopping,
        features: SpectrogramAndImuClock,
        build: NetBlend(configs::cnn_multirocket_hydra),
        description: "blend of `cnn` (spectrogram) and `multirocket-hydra` (IMU clock): both fitted on train, two weights by least log-loss on validation",
    }
    /// Paper 001's spectrogram CNN.
    CnnPaper001 = "cnn-paper001" {
        training: EarlyStopping,
        features: Spectrogram,
        build: Net(configs::cnn_paper001),
        description: "paper 001: spectrogram CNN (5 filters)",
    }
    /// The improved spectrogram CNN (Hamming frames, 16 filters, dropout).
    Cnn = "cnn" {
        training: EarlyStopping,
        features: SpectrogramHamming,
        build: Net(configs::cnn),
        description: "spectrogram CNN, Hamming frames, 16 filters, dropout 0.25",
    }
    /// A seed ensemble of [`Preset::Cnn`] (mean log-probabilities); its size was chosen
    /// on the validation partitions.
    CnnEnsemble = "cnn-ensemble" {
        training: EarlyStopping,
        features: SpectrogramHamming,
        build: NetEnsemble(configs::cnn_ensemble),
        description: "seed ensemble of 3 `cnn` nets (mean log-probabilities; size chosen on validation)",
    }
    /// The spectrogram CNN with a stack of conv → BN → ReLU stages; its depth and widths
    /// were chosen on the validation partitions.
    CnnDeep = "cnn-deep" {
        training: EarlyStopping,
        features: SpectrogramHamming,
        build: Net(configs::cnn_deep),
        description: "spectrogram CNN, Hamming frames, two conv-BN-ReLU stages of 16 planes, dropout 0.25 (depth chosen on validation)",
    }
    /// Paper 001's LSTM on the wheel-clock sequence.
    LstmPaper001 = "lstm-paper001" {
        training: EarlyStopping,
        features: WheelClockSequence,
        build: Net(configs::lstm_paper001),
        description: "paper 001: LSTM (15 units) on IMU + wheel channels at the wheel clock",
    }
    /// Paper 001's convolutional LSTM on the wheel-clock sequence.
    ClstmPaper001 = "clstm-paper001" {
        training: EarlyStopping,
        features: WheelClockSequence,
        build: Net(configs::clstm_paper001),
        description: "paper 001: convolutional LSTM on IMU + wheel channels at the wheel clock",
    }
    /// Paper 004's spectral MLP.
    MlpSpectral = "mlp-spectral" {
        training: EarlyStopping,
        features: Reflectance,
        build: Net(configs::mlp_spectral),
        description: "paper 004: MLP on calibrated reflectance spectra",
    }
    /// Paper 004's IMU MLP.
    MlpImu = "mlp-imu" {
        training: EarlyStopping,
        features: ImuDiff,
        build: Net(configs::mlp_imu),
        description: "paper 004: MLP on 10 IMU samples with derivatives",
    }
    /// A small image CNN on 32×32 tiles.
    ImageCnn = "image-cnn" {
        training: EarlyStopping,
        features: ImageTile,
        build: Net(configs::image_cnn),
        description: "small CNN on 32x32 macro-image tiles (no pretrained weights)",
    }
    /// Paper 004's learned fusion of the three modality networks.
    FusionLearned = "fusion-learned" {
        training: EarlyStopping,
        features: Multimodal,
        build: NetFusion(crate::neural::fusion::FusionMode::Learned),
        description: "paper 004: learned fusion head on the modality networks' out-of-fold logits",
    }
    /// Product-of-experts fusion of the three modality networks.
    FusionProduct = "fusion-product" {
        training: EarlyStopping,
        features: Multimodal,
        build: NetFusion(crate::neural::fusion::FusionMode::Product),
        description: "product-of-experts fusion of the spectral, IMU and image networks",
    }
}

impl Preset {
    /// The preset's name (`svm-paper001`, `cnn`, ...): task files and `--model` use it.
    pub fn name(self) -> &'static str {
        self.spec().name
    }

    /// One line saying what the preset is (`--help`, README).
    pub fn description(self) -> &'static str {
        self.spec().description
    }

    /// How it trains on a fold.
    pub fn training(self) -> Training {
        self.spec().training
    }

    /// Whether it is fitted on the training partitions only and given the validation
    /// partitions for early stopping ([`Training::uses_validation`]).
    pub fn uses_validation(self) -> bool {
        self.training().uses_validation()
    }

    /// Whether it is made of burn networks (trained epoch by epoch, one fold after
    /// another): a single network, a seed ensemble or a fusion.
    pub fn is_neural(self) -> bool {
        self.recipe().is_neural()
    }

    /// Whether it clusters without labels (paper 000's FMM / HMM).
    pub fn is_unsupervised(self) -> bool {
        self.training() == Training::Unsupervised
    }

    /// The feature extractor the preset reads.
    pub fn features(self) -> FeatureKind {
        self.spec().features
    }

    /// How its model is built.
    fn recipe(self) -> Build {
        self.spec().build
    }

    /// A fresh, unfitted model reading rows made of feature `blocks` (one row shape per
    /// block, as [`Preset::features`] produces them: one block for every preset but the
    /// fusion ones, which read reflectance, IMU differences and image tile), with
    /// `overrides` applied to the neural presets' training options. Classical presets
    /// ignore the shapes and the overrides, but for `minirocket` and `multirocket-hydra`,
    /// which read their `[T, C]` block shape and take `overrides.seed`.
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
        match self.recipe() {
            Build::Clustering(make) => Some(make()),
            Build::Classical(_)
            | Build::Net(_)
            | Build::NetEnsemble(_)
            | Build::NetFusion(_)
            | Build::NetBlend(_) => None,
        }
    }

    /// The network of a single-network neural preset for rows of shape `input`, with its
    /// normalization and training options (`None` for the classical, ensemble and fusion
    /// presets): for tools that train the network outside the runner, such as timing
    /// examples.
    pub fn neural_config(self, input: &[usize]) -> Option<crate::neural::NeuralConfig> {
        match self.recipe() {
            Build::Net(network) => Some(configs::neural_config(self, network, input)),
            Build::Classical(_)
            | Build::Clustering(_)
            | Build::NetEnsemble(_)
            | Build::NetFusion(_)
            | Build::NetBlend(_) => None,
        }
    }

    /// The configuration of a fusion preset (its experts and head) for feature `blocks`,
    /// for tools that compare its design choices; `None` for the other presets.
    pub fn fusion_config(
        self,
        blocks: &[Vec<usize>],
        overrides: &Overrides,
    ) -> Option<Result<crate::neural::fusion::FusionConfig>> {
        match self.recipe() {
            Build::NetFusion(mode) => Some(configs::fusion_config(self, mode, blocks, overrides)),
            Build::Classical(_)
            | Build::Clustering(_)
            | Build::Net(_)
            | Build::NetEnsemble(_)
            | Build::NetBlend(_) => None,
        }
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
        Preset::ALL
            .into_iter()
            .find(|p| p.name() == s)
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
    fn each_kind_of_model_answers_for_its_own_presets_only() {
        let input = [7, 11, 10];
        for p in Preset::ALL {
            let single = p.neural_config(&input);
            let fusion =
                p.fusion_config(&[vec![4], vec![90], vec![32, 32, 3]], &Overrides::default());
            assert_eq!(
                single.as_ref().map(|c| c.name.as_str()),
                single.is_some().then_some(p.name())
            );
            assert!(!(single.is_some() && fusion.is_some()), "{p}");
            if single.is_some() || fusion.is_some() {
                assert!(p.is_neural(), "{p}");
            }
            assert_eq!(p.clustering().is_some(), p.is_unsupervised(), "{p}");
            assert_eq!(p.uses_validation(), p.training() == Training::EarlyStopping);
            if p.is_neural() {
                let e = p
                    .build(&vec![vec![1]; 4], &Overrides::default())
                    .err()
                    .unwrap();
                assert!(matches!(e, ModelError::FeatureBlocks { .. }), "{p}: {e}");
            }
        }
        assert!(Preset::FusionProduct
            .fusion_config(&[], &Overrides::default())
            .unwrap()
            .is_err());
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
