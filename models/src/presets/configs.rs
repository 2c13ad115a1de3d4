//! How each preset is built ([`Build`]): the classical models' configurations of their
//! papers, the neural presets' architectures and training options (measured choices are
//! explained where they are made, with the figure that chose them; `docs/results.md`),
//! the seed ensemble's members and the fusion presets' experts. The preset list in
//! `presets/mod.rs` names one of these per preset.

use super::{Overrides, Preset};
use crate::blend::{Blend, BlendConfig, MemberConfig, Output};
use crate::classifier::Classifier;
use crate::error::{ModelError, Result};
use crate::features::rms::RMS_LOG_RATIOS;
use crate::minirocket::{MiniRocket, MiniRocketConfig};
use crate::mixture::{Clustering, FmmClassifier, HmmClassifier, MixtureConfig};
use crate::mr_hydra::{MultiRocketHydra, MultiRocketHydraConfig};
use crate::neural::ensemble::{EnsembleConfig, SeedEnsemble};
use crate::neural::fusion::{
    FusionClassifier, FusionConfig, FusionMode, ModalityConfig, TestExperts,
};
use crate::neural::{Architecture, NeuralClassifier, NeuralConfig, Normalization, TrainConfig};
use crate::pnn::{Pnn, PnnConfig};
use crate::self_supervised::{SelfSupervisedConfig, SelfSupervisedSvm};
use crate::svm::{Svm, SvmConfig};

/// Builds a classical model for rows of feature `blocks` under `overrides`.
pub(super) type MakeClassical = fn(&[Vec<usize>], &Overrides) -> Result<Box<dyn Classifier>>;

/// How a preset's model is built: the kind of model (a classical one, a clustering, one
/// burn network, a seed ensemble of networks, a fusion of networks) and its recipe.
#[derive(Clone, Copy)]
pub(super) enum Build {
    /// A classical model from the feature blocks and overrides it reads.
    Classical(MakeClassical),
    /// Paper 000's clustering models, also behind [`Clustering`] for protocols of their own.
    Clustering(fn() -> Clustering),
    /// One burn network.
    Net(fn() -> Network),
    /// A seed ensemble of networks for rows of one block's shape.
    NetEnsemble(fn(&[usize], &Overrides) -> Result<EnsembleConfig>),
    /// Fusion of the modality networks [`EXPERTS`] with a head.
    NetFusion(FusionMode),
    /// A [`Blend`] of a network and a classical model, one feature block each.
    NetBlend(MakeClassical),
}

impl Build {
    /// Whether the model is made of burn networks (trained epoch by epoch).
    pub(super) fn is_neural(self) -> bool {
        match self {
            Build::Classical(_) | Build::Clustering(_) => false,
            Build::Net(_) | Build::NetEnsemble(_) | Build::NetFusion(_) | Build::NetBlend(_) => {
                true
            }
        }
    }
}

/// A network preset's architecture, input normalization and training options.
pub(super) struct Network {
    arch: Architecture,
    normalization: Normalization,
    train: TrainConfig,
}

/// Refuses feature blocks other than `n` (`expected` says what they are).
fn need_blocks(
    preset: Preset,
    blocks: &[Vec<usize>],
    n: usize,
    expected: &'static str,
) -> Result<()> {
    if blocks.len() == n {
        Ok(())
    } else {
        Err(ModelError::FeatureBlocks {
            preset: preset.name(),
            expected,
            got: blocks.to_vec(),
        })
    }
}

/// The model of `preset` (see [`Preset::build`]).
pub(super) fn build(
    preset: Preset,
    blocks: &[Vec<usize>],
    overrides: &Overrides,
) -> Result<Box<dyn Classifier>> {
    Ok(match preset.recipe() {
        Build::Classical(make) => make(blocks, overrides)?,
        Build::Clustering(make) => make().into_classifier(),
        Build::Net(network) => {
            need_blocks(preset, blocks, 1, "one block")?;
            let mut config = neural_config(preset, network, &blocks[0]);
            overrides.apply(&mut config.train);
            Box::new(NeuralClassifier::new(config)?)
        }
        Build::NetEnsemble(make) => {
            need_blocks(preset, blocks, 1, "one block")?;
            Box::new(SeedEnsemble::new(make(&blocks[0], overrides)?)?)
        }
        Build::NetFusion(mode) => Box::new(FusionClassifier::new(fusion_config(
            preset, mode, blocks, overrides,
        )?)?),
        Build::NetBlend(make) => make(blocks, overrides)?,
    })
}

/// `network`'s configuration under `preset`'s name for rows of shape `input`.
pub(super) fn neural_config(
    preset: Preset,
    network: fn() -> Network,
    input: &[usize],
) -> NeuralConfig {
    let Network {
        arch,
        normalization,
        train,
    } = network();
    NeuralConfig {
        name: preset.name().into(),
        arch,
        input: input.to_vec(),
        normalization,
        train,
    }
}

/// `svm-paper001`: MATLAB's per-binary-learner configuration ([`SvmConfig::paper001`]: own
/// standardisation and kernel scale "auto" per machine); the global scikit-learn-style
/// variant is [`SvmConfig::paper001_global`], not a preset.
pub(super) fn svm_paper001(_: &[Vec<usize>], _: &Overrides) -> Result<Box<dyn Classifier>> {
    Ok(Box::new(Svm::new(SvmConfig::paper001())))
}

/// `pnn-paper003`: paper 003's PNN.
pub(super) fn pnn_paper003(_: &[Vec<usize>], _: &Overrides) -> Result<Box<dyn Classifier>> {
    Ok(Box::new(Pnn::new(PnnConfig::paper003())))
}

/// `svm-paper000`: the colour SVM labelled by the FMM clusters of the leading RMS
/// log-ratios.
pub(super) fn svm_paper000(_: &[Vec<usize>], _: &Overrides) -> Result<Box<dyn Classifier>> {
    let config = SelfSupervisedConfig::paper000(Preset::SvmPaper000.name(), RMS_LOG_RATIOS);
    Ok(Box::new(SelfSupervisedSvm::new(config)))
}

/// `svm-paper000-labels`: paper 000's colour SVM on the true labels.
pub(super) fn svm_paper000_labels(_: &[Vec<usize>], _: &Overrides) -> Result<Box<dyn Classifier>> {
    Ok(Box::new(Svm::new(SvmConfig {
        name: Preset::SvmPaper000Labels.name().into(),
        ..SvmConfig::paper000()
    })))
}

/// The one `[T, C]` block of a MiniRocket-family preset's rows (`None`: univariate rows).
fn series_shape(preset: Preset, blocks: &[Vec<usize>]) -> Result<Option<[usize; 2]>> {
    match blocks {
        [] => Ok(None),
        [b] if b.len() == 2 => Ok(Some([b[0], b[1]])),
        _ => Err(ModelError::FeatureBlocks {
            preset: preset.name(),
            expected: "one [T, C] block (or none, for univariate rows)",
            got: blocks.to_vec(),
        }),
    }
}

/// MiniRocket with aeon's defaults for rows of the one `[T, C]` block (univariate rows
/// when no shape is given); `overrides.seed` replaces its seed.
pub(super) fn minirocket(
    blocks: &[Vec<usize>],
    overrides: &Overrides,
) -> Result<Box<dyn Classifier>> {
    let input = series_shape(Preset::MiniRocket, blocks)?;
    let mut config = MiniRocketConfig::default_for(Preset::MiniRocket.name(), input);
    if let Some(seed) = overrides.seed {
        config.seed = seed;
    }
    Ok(Box::new(MiniRocket::new(config)))
}

/// MultiRocket-Hydra with aeon's defaults for rows of the one `[T, C]` block;
/// `overrides.seed` replaces its seed.
pub(super) fn multirocket_hydra(
    blocks: &[Vec<usize>],
    overrides: &Overrides,
) -> Result<Box<dyn Classifier>> {
    let preset = Preset::MultiRocketHydra;
    let input = series_shape(preset, blocks)?;
    let mut config = MultiRocketHydraConfig::default_for(preset.name(), input);
    if let Some(seed) = overrides.seed {
        config.seed = seed;
    }
    Ok(Box::new(MultiRocketHydra::new(config)))
}

/// `cnn` on the spectrogram blended with `multirocket-hydra` on the IMU-clock sequence,
/// weighted on validation ([`Blend`]). The members were fixed before any run: the
/// untuned single spectrogram network, cheap enough for the pair to train within the
/// 3-minute budget, and the time-series classifier of the raw channels
/// (docs/results/mr-hydra.md, "A blend with the CNN").
pub(super) fn cnn_multirocket_hydra(
    blocks: &[Vec<usize>],
    overrides: &Overrides,
) -> Result<Box<dyn Classifier>> {
    let preset = Preset::CnnMultiRocketHydra;
    need_blocks(
        preset,
        blocks,
        2,
        "a spectrogram block and a [T, C] sequence block",
    )?;
    let member = |p: Preset, block: &Vec<usize>, output| -> Result<_> {
        let config = MemberConfig {
            name: p.name().into(),
            width: block.iter().product(),
            output,
        };
        Ok((config, build(p, std::slice::from_ref(block), overrides)?))
    };
    let (c0, m0) = member(Preset::Cnn, &blocks[0], Output::Probabilities)?;
    let (c1, m1) = member(Preset::MultiRocketHydra, &blocks[1], Output::Scores)?;
    let config = BlendConfig {
        name: preset.name().into(),
        members: [c0, c1],
    };
    Ok(Box::new(Blend::new(config, [m0, m1])))
}

/// Paper 000's finite Gaussian mixture (ε = 1e-3, τ = 0.7).
pub(super) fn fmm_paper000() -> Clustering {
    let config = MixtureConfig::paper000(Preset::FmmPaper000.name());
    Clustering::Fmm(FmmClassifier::new(config))
}

/// Paper 000's Gaussian HMM (ε = 1e-3, τ = 0.7).
pub(super) fn hmm_paper000() -> Clustering {
    let config = MixtureConfig::paper000(Preset::HmmPaper000.name());
    Clustering::Hmm(HmmClassifier::new(config))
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

/// `cnn`'s training options (batch 16, more patience than paper 001's).
fn cnn_train() -> TrainConfig {
    TrainConfig {
        batch_size: 16,
        patience: 12,
        plateau_patience: 5,
        ..TrainConfig::paper001()
    }
}

/// The recurrent nets learn slowly at paper 001's settings: a higher rate and more
/// patience (measured on the Vulpi partition task, docs/results/neural-design.md).
fn recurrent_train() -> TrainConfig {
    TrainConfig {
        learning_rate: 5e-3,
        patience: 15,
        plateau_patience: 6,
        ..TrainConfig::paper001()
    }
}

/// Paper 001's spectrogram CNN (5 filters).
pub(super) fn cnn_paper001() -> Network {
    Network {
        arch: Architecture::Cnn {
            filters: 5,
            dropout: 0.0,
        },
        normalization: Normalization::PerChannel,
        train: TrainConfig::paper001(),
    }
}

/// The improved spectrogram CNN.
pub(super) fn cnn() -> Network {
    Network {
        arch: Architecture::Cnn {
            filters: 16,
            dropout: 0.25,
        },
        normalization: Normalization::PerChannel,
        train: cnn_train(),
    }
}

/// `cnn`'s input and training, its one convolution replaced by stages: 16,16 had the best
/// fold-mean validation accuracy of the designs fixed before the run (cnn, 16,16, 16,32,
/// 32,32; docs/results/neural-design.md, "A deeper spectrogram CNN").
pub(super) fn cnn_deep() -> Network {
    Network {
        arch: Architecture::DeepCnn {
            widths: vec![16, 16],
            dropout: 0.25,
        },
        normalization: Normalization::PerChannel,
        train: cnn_train(),
    }
}

/// Paper 001's LSTM (15 units).
pub(super) fn lstm_paper001() -> Network {
    Network {
        arch: Architecture::Lstm { hidden: 15 },
        normalization: Normalization::PerChannel,
        train: recurrent_train(),
    }
}

/// Paper 001's C-LSTM. Its batch norm after the per-step filters wants larger batches:
/// batch 32 raised its fold-mean validation accuracy from 0.751 to 0.762 (the LSTM's
/// fell, 0.833 to 0.808, so it keeps 10).
pub(super) fn clstm_paper001() -> Network {
    Network {
        arch: Architecture::CLstm {
            filters: 5,
            hidden: 15,
        },
        normalization: Normalization::PerChannel,
        train: TrainConfig {
            batch_size: 32,
            ..recurrent_train()
        },
    }
}

/// Paper 004's spectral MLP.
pub(super) fn mlp_spectral() -> Network {
    Network {
        arch: Architecture::Mlp {
            hidden: vec![256, 128],
            dropout: 0.25,
        },
        normalization: Normalization::PerFeature,
        train: modality_train(),
    }
}

/// Paper 004's IMU MLP.
pub(super) fn mlp_imu() -> Network {
    Network {
        arch: Architecture::Mlp {
            hidden: vec![512, 256],
            dropout: 0.25,
        },
        normalization: Normalization::PerFeature,
        train: modality_train(),
    }
}

/// The small image CNN on 32×32 tiles.
pub(super) fn image_cnn() -> Network {
    Network {
        arch: Architecture::ImageCnn {
            widths: vec![16, 32, 64],
            dropout: 0.25,
        },
        normalization: Normalization::PerChannel,
        train: TrainConfig {
            max_epochs: 40,
            learning_rate: 2e-3,
            ..modality_train()
        },
    }
}

/// Members of `cnn-ensemble`. The sizes admitted before any run were those whose
/// estimated batch-1 latency (features 0.013 ms + 0.026 ms per `cnn` net,
/// docs/results/neural-design.md "Seed ensembles") stays under a 0.1 ms budget: 1 to 3. Among them the Vulpi
/// partition task's validation partitions preferred 3 (fold-mean validation accuracy over
/// seeds 21–25: 0.9652 / 0.9674 / 0.9676 for 1 / 2 / 3 members; 4 members, not admitted,
/// 0.9689; `ensemble_sizes` example, docs/results.md "What was selected on what").
pub const CNN_ENSEMBLE_SIZE: usize = 3;

/// A seed ensemble of `size` [`Preset::Cnn`] nets for rows of shape `input`, named
/// `cnn-ensemble`; `overrides` apply to every member (`seed` is member 0's).
pub fn ensemble_config(
    input: &[usize],
    size: usize,
    overrides: &Overrides,
) -> Result<EnsembleConfig> {
    let mut member = Preset::Cnn
        .neural_config(input)
        .expect("cnn is a single-network preset");
    overrides.apply(&mut member.train);
    Ok(EnsembleConfig {
        name: Preset::CnnEnsemble.name().into(),
        member,
        size,
    })
}

/// `cnn-ensemble`: [`CNN_ENSEMBLE_SIZE`] `cnn` nets.
pub(super) fn cnn_ensemble(input: &[usize], overrides: &Overrides) -> Result<EnsembleConfig> {
    ensemble_config(input, CNN_ENSEMBLE_SIZE, overrides)
}

/// Paper 004's three experts (spectral, IMU, image), in the order of the
/// [`super::FeatureKind::Multimodal`] blocks they read.
const EXPERTS: [(&str, Preset); 3] = [
    ("spectral", Preset::MlpSpectral),
    ("imu", Preset::MlpImu),
    ("image", Preset::ImageCnn),
];

/// The configuration of fusion preset `preset` (combining by `mode`) for feature
/// `blocks` (see [`Preset::fusion_config`]).
pub(super) fn fusion_config(
    preset: Preset,
    mode: FusionMode,
    blocks: &[Vec<usize>],
    overrides: &Overrides,
) -> Result<FusionConfig> {
    let expected = "three blocks (reflectance, IMU differences, image tile)";
    need_blocks(preset, blocks, EXPERTS.len(), expected)?;
    let modalities = EXPERTS
        .iter()
        .zip(blocks)
        .map(|(&(m, p), shape)| {
            let mut expert = p
                .neural_config(shape)
                .expect("paper 004's experts are single-network presets");
            overrides.apply(&mut expert.train);
            ModalityConfig {
                name: m.into(),
                expert,
            }
        })
        .collect();
    let mut head_train = TrainConfig {
        learning_rate: 3e-3,
        ..modality_train()
    };
    overrides.apply(&mut head_train);
    Ok(FusionConfig {
        name: preset.name().into(),
        modalities,
        mode,
        head_hidden: vec![32],
        head_train,
        inner_folds: 3,
        head_prior: true,
        test_experts: TestExperts::CrossFitted,
    })
}
