//! Multimodal fusion (paper 004, VAST, Sec. IV-D and eq. 6).
//!
//! A row is the concatenation of one feature block per modality (e.g. spectrum, IMU
//! differences, image tile); one expert network per modality reads its block.
//!
//! - **Product of experts** (eq. 6): `p(c | x) ∝ ∏_m p_m(c | x_m)`, computed as a sum of
//!   log-probabilities (each clamped at 1e-6) and renormalised.
//! - **Learned fusion**: an MLP on the concatenated per-modality log-probabilities. Paper
//!   004 trains it on logits of samples the experts were trained on; here it only ever sees
//!   *out-of-fold* logits: the training rows are cut into `inner_folds` folds by group
//!   (recording or segment, stratified by class), and each fold's logits come from the
//!   experts trained on the other folds. At test time each modality's output is the mean
//!   of those `inner_folds` experts (cross-fitting), so the head sees outputs of the same
//!   kind of expert it was trained on. (Retraining one expert on all training rows for test
//!   time was measured and rejected: on the synthetic grouped task its outputs are far
//!   more confident than the out-of-fold ones and the head, calibrated on the latter,
//!   fell below the best single modality, 95.6 % against 99.6 %.) Validation rows (the
//!   split file's validation partitions) drive early stopping and are never trained on.
//! - **Ablation**: [`Classifier::variants`] gives every single modality, the product of
//!   every subset of two or more modalities, and (learned mode) a head trained for every
//!   such subset, all from one fit: the rows of paper 004 Tables I–III.

mod fit;

use serde::{Deserialize, Serialize};

/// Kind tag of this model's saved form ([`crate::registry::load_model`]).
pub(crate) const SAVED_KIND: &str = "fusion";

use super::{
    require_validation, NeuralClassifier, NeuralConfig, Observer, SavedNeural, TrainConfig,
};
use crate::classes::ClassMap;
use crate::classifier::{accuracy, Classifier, FitInput, FitReport, Predictions};
use crate::error::{ModelError, Result};
use crate::matrix::{FeatureMatrix, Matrix};
use fit::FitData;

/// Floor of probabilities before taking logs.
const P_FLOOR: f32 = 1e-6;

/// How the experts' outputs are combined.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FusionMode {
    /// MLP on out-of-fold log-probabilities.
    Learned,
    /// Product of experts (paper 004 eq. 6).
    Product,
}

/// One modality: its name and its expert (whose input width is the block width).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModalityConfig {
    /// Modality name (`spectral`, `imu`, `image`).
    pub name: String,
    /// The expert network.
    pub expert: NeuralConfig,
}

/// A fusion model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FusionConfig {
    /// Preset name.
    pub name: String,
    /// Modalities in row-block order.
    pub modalities: Vec<ModalityConfig>,
    /// Combination rule.
    pub mode: FusionMode,
    /// Hidden widths of the learned-fusion MLP (paper 004: two layers).
    pub head_hidden: Vec<usize>,
    /// Training of the learned-fusion MLP.
    pub head_train: TrainConfig,
    /// Inner folds for the out-of-fold logits.
    pub inner_folds: usize,
    /// Learned mode: the head starts at the product of experts (`Σ log p` plus a
    /// zero-initialised correction) rather than as a free MLP.
    #[serde(default = "yes")]
    pub head_prior: bool,
    /// Learned mode: which experts feed the head at test time.
    #[serde(default)]
    pub test_experts: TestExperts,
}

/// Which experts give a learned-fusion head its test-time inputs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TestExperts {
    /// The mean of the cross-fitted inner-fold experts: the same kind of inputs the head
    /// was trained on (out-of-fold outputs).
    #[default]
    CrossFitted,
    /// One expert per modality retrained on every training row.
    Retrained,
}

fn yes() -> bool {
    true
}

impl FusionConfig {
    fn offsets(&self) -> Vec<usize> {
        let mut o = vec![0];
        for m in &self.modalities {
            o.push(o.last().expect("non-empty") + m.expert.width());
        }
        o
    }

    /// The modalities' column blocks of `x`, in modality order.
    fn blocks(&self, x: &FeatureMatrix) -> Vec<FeatureMatrix> {
        let o = self.offsets();
        (0..o.len() - 1)
            .map(|m| x.select_columns(o[m], o[m + 1]))
            .collect()
    }

    /// Row width: the sum of the block widths.
    pub fn width(&self) -> usize {
        *self.offsets().last().expect("non-empty")
    }

    fn subset_name(&self, mask: u32) -> String {
        self.modalities
            .iter()
            .enumerate()
            .filter(|(i, _)| mask >> i & 1 == 1)
            .map(|(_, m)| m.name.as_str())
            .collect::<Vec<_>>()
            .join("+")
    }

    /// Masks of every subset with two or more modalities, the full set last.
    fn subsets(&self) -> Vec<u32> {
        let m = self.modalities.len() as u32;
        let full = (1u32 << m) - 1;
        let mut v: Vec<u32> = (1..full).filter(|s| s.count_ones() >= 2).collect();
        v.sort_by_key(|s| (s.count_ones(), *s));
        v.push(full);
        v
    }
}

/// One trained expert and the classes it was trained on (an inner-fold expert may lack a
/// class).
struct Member {
    classes: ClassMap,
    model: NeuralClassifier,
}

impl Member {
    /// Probabilities over all `n_classes` (zero for classes it never saw).
    fn predict(&self, x: &FeatureMatrix, n_classes: usize) -> Result<Matrix> {
        Ok(self.classes.widen(&self.model.predict_proba(x)?, n_classes))
    }
}

struct FittedFusion {
    n_classes: usize,
    /// Per modality: one expert (product mode) or the inner-fold experts (learned mode).
    experts: Vec<Vec<Member>>,
    heads: Vec<(u32, NeuralClassifier)>,
}

/// Experts plus a fusion rule, behind the [`Classifier`] trait.
pub struct FusionClassifier {
    config: FusionConfig,
    fitted: Option<FittedFusion>,
    observer: Option<Observer>,
}

/// Checkpoint of a fusion model.
#[derive(Serialize, Deserialize)]
pub(crate) struct SavedFusion {
    config: FusionConfig,
    n_classes: usize,
    experts: Vec<Vec<(Vec<u16>, SavedNeural)>>,
    heads: Vec<(u32, SavedNeural)>,
}

/// Concatenated clamped log-probabilities of the modalities in `mask`.
fn log_features(probs: &[Matrix], mask: u32) -> Result<FeatureMatrix> {
    let chosen: Vec<&Matrix> = probs
        .iter()
        .enumerate()
        .filter(|(i, _)| mask >> i & 1 == 1)
        .map(|(_, p)| p)
        .collect();
    let n = chosen[0].rows();
    let width: usize = chosen.iter().map(|p| p.cols()).sum();
    let mut data = Vec::with_capacity(n * width);
    for r in 0..n {
        for p in &chosen {
            data.extend(p.row(r).iter().map(|&v| v.max(P_FLOOR).ln()));
        }
    }
    FeatureMatrix::new(n, width, data)
}

/// Mean of the members' probabilities on `x`.
fn ensemble(members: &[Member], x: &FeatureMatrix, n_classes: usize) -> Result<Matrix> {
    let mut sum = Matrix::zeros(x.rows(), n_classes);
    for m in members {
        let p = m.predict(x, n_classes)?;
        for (a, b) in sum.as_mut_slice().iter_mut().zip(p.as_slice()) {
            *a += b / members.len() as f32;
        }
    }
    Ok(sum)
}

/// Normalised product of the experts in `mask` (eq. 6).
fn product(probs: &[Matrix], mask: u32) -> Result<Matrix> {
    let mut logp = log_features(probs, mask)?;
    let k = probs[0].cols();
    let m = mask.count_ones() as usize;
    let mut out = Vec::with_capacity(logp.rows() * k);
    for r in 0..logp.rows() {
        let row = logp.row_mut(r);
        out.extend((0..k).map(|c| (0..m).map(|j| row[j * k + c]).sum::<f32>()));
    }
    let mut p = Matrix::new(logp.rows(), k, out)?;
    super::softmax_rows(&mut p);
    Ok(p)
}

impl FusionClassifier {
    /// An unfitted fusion model.
    pub fn new(config: FusionConfig) -> Result<Self> {
        if config.modalities.is_empty() || config.modalities.len() > 8 {
            let n = config.modalities.len();
            return Err(ModelError::parameter(
                &config.name,
                "modalities",
                n,
                "1 to 8",
            ));
        }
        if config.mode == FusionMode::Learned && config.inner_folds < 2 {
            return Err(ModelError::parameter(
                &config.name,
                "inner_folds",
                config.inner_folds,
                "≥ 2 for learned fusion's out-of-fold logits",
            ));
        }
        for m in &config.modalities {
            NeuralClassifier::new(m.expert.clone())?;
        }
        Ok(FusionClassifier {
            config,
            fitted: None,
            observer: None,
        })
    }

    fn expert_probs(&self, x: &FeatureMatrix) -> Result<Vec<Matrix>> {
        let f = self.fitted.as_ref().ok_or(ModelError::NotFitted)?;
        x.check_width(self.config.width())?;
        f.experts
            .iter()
            .zip(self.config.blocks(x))
            .map(|(members, b)| ensemble(members, &b, f.n_classes))
            .collect()
    }

    /// The fused probabilities from the experts' `probs` (the configured fusion rule over
    /// every modality).
    fn fused(&self, probs: &[Matrix]) -> Result<Matrix> {
        let f = self.fitted.as_ref().ok_or(ModelError::NotFitted)?;
        let full = (1u32 << probs.len()) - 1;
        match self.config.mode {
            FusionMode::Product => product(probs, full),
            FusionMode::Learned => {
                let (_, head) = f.heads.last().ok_or(ModelError::NotFitted)?;
                head.predict_proba(&log_features(probs, full)?)
            }
        }
    }

    /// [`Classifier::variants`] from the experts' `probs`.
    fn variants_of(&self, probs: &[Matrix]) -> Result<Vec<(String, Matrix)>> {
        let f = self.fitted.as_ref().ok_or(ModelError::NotFitted)?;
        let mut out: Vec<(String, Matrix)> = self
            .config
            .modalities
            .iter()
            .zip(probs)
            .map(|(m, p)| (m.name.clone(), p.clone()))
            .collect();
        for mask in self.config.subsets() {
            out.push((
                format!("product {}", self.config.subset_name(mask)),
                product(probs, mask)?,
            ));
        }
        for (mask, head) in &f.heads {
            out.push((
                format!("learned {}", self.config.subset_name(*mask)),
                head.predict_proba(&log_features(probs, *mask)?)?,
            ));
        }
        Ok(out)
    }

    pub(crate) fn from_saved(s: SavedFusion) -> Result<Self> {
        Ok(FusionClassifier {
            fitted: Some(FittedFusion {
                n_classes: s.n_classes,
                experts: s
                    .experts
                    .into_iter()
                    .map(|members| {
                        members
                            .into_iter()
                            .map(|(classes, m)| {
                                Ok(Member {
                                    classes: ClassMap::from_present(classes, s.n_classes),
                                    model: NeuralClassifier::from_saved(m)?,
                                })
                            })
                            .collect::<Result<_>>()
                    })
                    .collect::<Result<_>>()?,
                heads: s
                    .heads
                    .into_iter()
                    .map(|(m, h)| Ok((m, NeuralClassifier::from_saved(h)?)))
                    .collect::<Result<_>>()?,
            }),
            config: s.config,
            observer: None,
        })
    }
}

impl Classifier for FusionClassifier {
    crate::classifier::described_by_config!();

    fn fit_checked(&mut self, input: FitInput<'_>) -> Result<FitReport> {
        let (train, labels, n_classes) = (input.train(), input.labels(), input.n_classes());
        train.check_width(self.config.width())?;
        let who = "fusion experts and heads";
        let (vx, vy) = require_validation(input.validation(), &self.config.name, who)?;
        vx.check_width(train.cols())?;
        let groups = input.groups_or_rows();
        let data = FitData {
            blocks: self.config.blocks(train),
            labels,
            groups: &groups,
            n_classes,
            val_blocks: self.config.blocks(vx),
            val_labels: vy,
        };
        let mut notes = Vec::new();
        let (experts, heads) = match self.config.mode {
            FusionMode::Product => (self.fit_product(&data, &mut notes)?, Vec::new()),
            FusionMode::Learned => self.fit_learned(&data, &mut notes)?,
        };
        self.fitted = Some(FittedFusion {
            n_classes,
            experts,
            heads,
        });
        let train_accuracy = accuracy(&self.predict(train)?, labels);
        input.report(self, train_accuracy, 0, notes)
    }

    fn predict_proba(&self, x: &FeatureMatrix) -> Result<Matrix> {
        self.fused(&self.expert_probs(x)?)
    }

    fn predict_with_proba(&self, x: &FeatureMatrix) -> Result<(Matrix, Vec<Option<u16>>)> {
        Ok(crate::classifier::with_argmax(self.predict_proba(x)?))
    }

    fn variants(&self, x: &FeatureMatrix) -> Result<Vec<(String, Matrix)>> {
        self.variants_of(&self.expert_probs(x)?)
    }

    fn predict_with_variants(&self, x: &FeatureMatrix) -> Result<Predictions> {
        let probs = self.expert_probs(x)?;
        let (proba, decisions) = crate::classifier::with_argmax(self.fused(&probs)?);
        Ok(Predictions {
            proba,
            decisions,
            variants: self.variants_of(&probs)?,
        })
    }

    fn save(&self) -> Result<Vec<u8>> {
        let f = self.fitted.as_ref().ok_or(ModelError::NotFitted)?;
        let saved = SavedFusion {
            config: self.config.clone(),
            n_classes: f.n_classes,
            experts: f
                .experts
                .iter()
                .map(|members| {
                    members
                        .iter()
                        .map(|m| Ok((m.classes.globals().to_vec(), m.model.saved()?)))
                        .collect::<Result<_>>()
                })
                .collect::<Result<_>>()?,
            heads: f
                .heads
                .iter()
                .map(|(m, h)| Ok((*m, h.saved()?)))
                .collect::<Result<_>>()?,
        };
        crate::classifier::save_tagged(SAVED_KIND, &saved)
    }

    fn size_bytes(&self) -> usize {
        self.fitted.as_ref().map_or(0, |f| {
            f.experts
                .iter()
                .flatten()
                .map(|m| m.model.size_bytes())
                .sum::<usize>()
                + f.heads.iter().map(|(_, h)| h.size_bytes()).sum::<usize>()
        })
    }

    fn observe(&mut self, observer: Observer) {
        self.observer = Some(observer);
    }
}
