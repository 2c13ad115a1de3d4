//! What each preset builds: the classical models' configurations of their papers, the
//! neural presets' architectures and training options (measured choices are explained
//! where they are made, with the figure that chose them; `docs/results.md`), and the
//! fusion presets' experts.

use super::{Overrides, Preset};
use crate::classifier::Classifier;
use crate::error::{ModelError, Result};
use crate::features::rms::RMS_LOG_RATIOS;
use crate::minirocket::{MiniRocket, MiniRocketConfig};
use crate::mixture::{Clustering, FmmClassifier, HmmClassifier, MixtureConfig};
use crate::neural::ensemble::{EnsembleConfig, SeedEnsemble};
use crate::neural::fusion::{
    FusionClassifier, FusionConfig, FusionMode, ModalityConfig, TestExperts,
};
use crate::neural::{Architecture, NeuralClassifier, NeuralConfig, Normalization, TrainConfig};
use crate::pnn::{Pnn, PnnConfig};
use crate::self_supervised::{SelfSupervisedConfig, SelfSupervisedSvm};
use crate::svm::{Svm, SvmConfig};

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

/// The C-LSTM's batch norm after the per-step filters wants larger batches: batch 32
/// raised its fold-mean validation accuracy from 0.751 to 0.762 (the LSTM's fell, 0.833
/// to 0.808, so it keeps 10).
fn clstm_train() -> TrainConfig {
    TrainConfig {
        batch_size: 32,
        ..recurrent_train()
    }
}

pub(super) fn neural_config(preset: Preset, input: &[usize]) -> Result<NeuralConfig> {
    let (arch, normalization, train) = match preset {
        Preset::CnnPaper001 => (
            Architecture::Cnn {
                filters: 5,
                dropout: 0.0,
            },
            Normalization::PerChannel,
            TrainConfig::paper001(),
        ),
        Preset::Cnn => (
            Architecture::Cnn {
                filters: 16,
                dropout: 0.25,
            },
            Normalization::PerChannel,
            cnn_train(),
        ),
        // `cnn`'s input and training, its one convolution replaced by stages: 16,16 had the
        // best fold-mean validation accuracy of the designs fixed before the run (cnn,
        // 16,16, 16,32, 32,32; docs/results/neural-design.md, "A deeper spectrogram CNN").
        Preset::CnnDeep => (
            Architecture::DeepCnn {
                widths: vec![16, 16],
                dropout: 0.25,
            },
            Normalization::PerChannel,
            cnn_train(),
        ),
        Preset::LstmPaper001 => (
            Architecture::Lstm { hidden: 15 },
            Normalization::PerChannel,
            recurrent_train(),
        ),
        Preset::ClstmPaper001 => (
            Architecture::CLstm {
                filters: 5,
                hidden: 15,
            },
            Normalization::PerChannel,
            clstm_train(),
        ),
        Preset::MlpSpectral => (
            Architecture::Mlp {
                hidden: vec![256, 128],
                dropout: 0.25,
            },
            Normalization::PerFeature,
            modality_train(),
        ),
        Preset::MlpImu => (
            Architecture::Mlp {
                hidden: vec![512, 256],
                dropout: 0.25,
            },
            Normalization::PerFeature,
            modality_train(),
        ),
        Preset::ImageCnn => (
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
        other => {
            return Err(ModelError::InvalidParameter(format!(
                "{other} is not a single-network preset"
            )))
        }
    };
    Ok(NeuralConfig {
        name: preset.name().into(),
        arch,
        input: input.to_vec(),
        normalization,
        train,
    })
}

fn need_blocks(preset: Preset, blocks: &[Vec<usize>], n: usize) -> Result<()> {
    if blocks.len() == n {
        Ok(())
    } else {
        Err(ModelError::InvalidParameter(format!(
            "preset {preset} reads {n} feature block(s), got {} ({blocks:?})",
            blocks.len()
        )))
    }
}

/// The model of `preset` (see [`Preset::build`]). `svm-paper001` is MATLAB's
/// per-binary-learner configuration ([`SvmConfig::paper001`]: own standardisation and
/// kernel scale "auto" per machine); the global scikit-learn-style variant is
/// [`SvmConfig::paper001_global`], not a preset.
pub(super) fn build(
    preset: Preset,
    blocks: &[Vec<usize>],
    overrides: &Overrides,
) -> Result<Box<dyn Classifier>> {
    Ok(match preset {
        Preset::SvmPaper001 => Box::new(Svm::new(SvmConfig::paper001())),
        Preset::PnnPaper003 => Box::new(Pnn::new(PnnConfig::paper003())),
        Preset::SvmPaper000 => Box::new(SelfSupervisedSvm::new(SelfSupervisedConfig::paper000(
            preset.name(),
            RMS_LOG_RATIOS,
        ))),
        Preset::SvmPaper000Labels => Box::new(Svm::new(SvmConfig {
            name: preset.name().into(),
            ..SvmConfig::paper000()
        })),
        Preset::MiniRocket => Box::new(minirocket(blocks, overrides)?),
        Preset::FmmPaper000 | Preset::HmmPaper000 => clustering(preset)
            .expect("a clustering preset")
            .into_classifier(),
        Preset::FusionLearned | Preset::FusionProduct => fusion(preset, blocks, overrides)?,
        Preset::CnnEnsemble => {
            need_blocks(preset, blocks, 1)?;
            Box::new(SeedEnsemble::new(ensemble_config(
                &blocks[0],
                CNN_ENSEMBLE_SIZE,
                overrides,
            )?)?)
        }
        _ => {
            need_blocks(preset, blocks, 1)?;
            let mut config = neural_config(preset, &blocks[0])?;
            overrides.apply(&mut config.train);
            Box::new(NeuralClassifier::new(config)?)
        }
    })
}

/// Members of `cnn-ensemble`. The sizes admitted before any run were those whose estimated
/// batch-1 latency (features 0.013 ms + 0.026 ms per `cnn` net,
/// docs/results/neural-design.md "Seed ensembles") stays under the 0.1 ms budget: 1 to 3.
/// Among them the Vulpi partition task's validation partitions preferred 3 (fold-mean
/// validation accuracy over seeds 21–25: 0.9652 / 0.9674 / 0.9676 for 1 / 2 / 3 members; 4
/// members, not admitted, 0.9689; `ensemble_sizes` example, docs/results.md "What was
/// selected on what").
pub const CNN_ENSEMBLE_SIZE: usize = 3;

/// A seed ensemble of `size` [`Preset::Cnn`] nets for rows of shape `input`, named
/// `cnn-ensemble`; `overrides` apply to every member (`seed` is member 0's).
pub fn ensemble_config(
    input: &[usize],
    size: usize,
    overrides: &Overrides,
) -> Result<EnsembleConfig> {
    let mut member = neural_config(Preset::Cnn, input)?;
    overrides.apply(&mut member.train);
    Ok(EnsembleConfig {
        name: Preset::CnnEnsemble.name().into(),
        member,
        size,
    })
}

/// MiniRocket with aeon's defaults for rows of the one `[T, C]` block (univariate rows
/// when no shape is given); `overrides.seed` replaces its seed.
fn minirocket(blocks: &[Vec<usize>], overrides: &Overrides) -> Result<MiniRocket> {
    let input = match blocks {
        [] => None,
        [b] if b.len() == 2 => Some([b[0], b[1]]),
        _ => {
            return Err(ModelError::InvalidParameter(format!(
                "minirocket reads one [T, C] block, got {blocks:?}"
            )))
        }
    };
    let mut config = MiniRocketConfig::default_for(Preset::MiniRocket.name(), input);
    if let Some(seed) = overrides.seed {
        config.seed = seed;
    }
    Ok(MiniRocket::new(config))
}

/// Paper 000's clustering models (ε = 1e-3, τ = 0.7) for the FMM and HMM presets, `None`
/// for the others.
pub(super) fn clustering(preset: Preset) -> Option<Clustering> {
    let config = MixtureConfig::paper000(preset.name());
    match preset {
        Preset::FmmPaper000 => Some(Clustering::Fmm(FmmClassifier::new(config))),
        Preset::HmmPaper000 => Some(Clustering::Hmm(HmmClassifier::new(config))),
        _ => None,
    }
}

/// Paper 004's three experts (spectral, IMU, image) and the head of a fusion preset.
fn fusion(
    preset: Preset,
    blocks: &[Vec<usize>],
    overrides: &Overrides,
) -> Result<Box<dyn Classifier>> {
    Ok(Box::new(FusionClassifier::new(fusion_config(
        preset, blocks, overrides,
    )?)?))
}

/// The configuration of a fusion preset for feature `blocks` (see
/// [`Preset::fusion_config`]).
pub(super) fn fusion_config(
    preset: Preset,
    blocks: &[Vec<usize>],
    overrides: &Overrides,
) -> Result<FusionConfig> {
    need_blocks(preset, blocks, 3)?;
    let modalities = [
        ("spectral", Preset::MlpSpectral),
        ("imu", Preset::MlpImu),
        ("image", Preset::ImageCnn),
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
    let mode = match preset {
        Preset::FusionLearned => FusionMode::Learned,
        Preset::FusionProduct => FusionMode::Product,
        other => {
            return Err(ModelError::InvalidParameter(format!(
                "{other} is not a fusion preset"
            )))
        }
    };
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
