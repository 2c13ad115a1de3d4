//! Neural classifiers in burn (papers 001 and 004) behind the [`Classifier`] trait.
//!
//! - [`nets`]: the networks (spectrogram CNN, LSTM, C-LSTM, MLP, image CNN);
//! - [`train`]: the training loop (AdamW, clipping, plateau LR drop, early stopping on the
//!   split file's validation partitions, class weights, seeded);
//! - [`backend`]: the burn device (flex on CPU by default, GPU backends by feature);
//! - [`ensemble`]: seed ensembles of one network (mean log-probabilities);
//! - [`fusion`]: learned fusion on out-of-fold logits and product-of-experts fusion
//!   (paper 004, eq. 6), with modality ablation.
//!
//! A [`NeuralClassifier`] reads flat feature rows whose row shape it is built for
//! ([`NeuralConfig::input`]); it standardises them with statistics of the training rows
//! only ([`Normalizer`]) and saves its weights with burn's recorder (burnpack bytes inside
//! the JSON checkpoint of [`Classifier::save`]).

mod architecture;
pub mod backend;
mod checkpoint;
pub mod ensemble;
mod fast;
pub mod fusion;
pub mod nets;
mod normalize;
mod recurrence;
pub mod train;

/// Kind tag of this model's saved form ([`crate::registry::load_model`]).
pub(crate) const SAVED_KIND: &str = "neural";

use burn::module::Module;
use serde::{Deserialize, Serialize};

use crate::classifier::{check_len, Classifier, FitInput, FitReport};
use crate::error::{ModelError, Result};
use crate::matrix::{FeatureMatrix, Matrix};
pub use crate::progress::{EpochReport, Observer};
pub(crate) use checkpoint::SavedNeural;
pub use nets::{Architecture, Net};
pub use normalize::{Normalization, Normalizer};
use train::Rows;
pub use train::TrainConfig;

/// Everything that defines an unfitted neural model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NeuralConfig {
    /// Preset name.
    pub name: String,
    /// The network.
    pub arch: Architecture,
    /// Shape of one feature row (its product is the row width), e.g. `[Nwind, Nfreq, Nc]`.
    pub input: Vec<usize>,
    /// How rows are standardised before the net sees them.
    pub normalization: Normalization,
    /// Optimiser and stopping rules.
    pub train: TrainConfig,
}

impl NeuralConfig {
    /// Row width `∏ input`.
    pub fn width(&self) -> usize {
        self.input.iter().product()
    }
}

struct Fitted {
    normalizer: Normalizer,
    n_classes: usize,
    net: Net,
    /// Plain-`f32` twin of a recurrent or spectrogram net for small batches ([`fast`]).
    fast: Option<fast::FastNet>,
}

/// Batches up to this size take the [`fast`] path when the net has one.
const FAST_ROWS: usize = 8;

impl Fitted {
    fn new(normalizer: Normalizer, n_classes: usize, net: Net) -> Result<Fitted> {
        Ok(Fitted {
            fast: fast::FastNet::from_net(&net)?,
            normalizer,
            n_classes,
            net,
        })
    }
}

/// A burn network behind the [`Classifier`] trait.
pub struct NeuralClassifier {
    config: NeuralConfig,
    fitted: Option<Fitted>,
    observer: Option<Observer>,
}

impl NeuralClassifier {
    /// An unfitted model; errors when the input shape does not suit the network.
    pub fn new(config: NeuralConfig) -> Result<Self> {
        config.arch.check_input(&config.input)?;
        Ok(NeuralClassifier {
            config,
            fitted: None,
            observer: None,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &NeuralConfig {
        &self.config
    }

    fn check_rows(&self, x: &FeatureMatrix, what: &'static str) -> Result<()> {
        x.check_features(self.config.width(), what)
    }

    /// Raw logits (`n × n_classes`) of rows `x`.
    pub fn logits(&self, x: &FeatureMatrix) -> Result<Matrix> {
        let f = self.fitted.as_ref().ok_or(ModelError::NotFitted)?;
        self.check_rows(x, "features")?;
        let xn = f.normalizer.apply(x);
        let l = match &f.fast {
            Some(fast) if x.rows() <= FAST_ROWS => xn
                .chunks_exact(x.cols())
                .flat_map(|row| fast.logits(row))
                .collect(),
            _ => train::logits(&f.net, &xn, x.cols())?,
        };
        Matrix::new(x.rows(), f.n_classes, l)
    }
}

/// The validation rows of `model`, which early-stops on them; an error naming the model
/// (and `who` stops on them) when there are none.
pub(crate) fn require_validation<'a>(
    validation: Option<(&'a FeatureMatrix, &'a [u16])>,
    model: &str,
    who: &str,
) -> Result<(&'a FeatureMatrix, &'a [u16])> {
    validation
        .filter(|(vx, _)| vx.rows() > 0)
        .ok_or_else(|| ModelError::NoValidation {
            model: model.to_string(),
            who: who.to_string(),
        })
}

/// Row-wise softmax of logits, in place.
pub(crate) fn softmax_rows(m: &mut Matrix) {
    let k = m.cols().max(1);
    for row in m.as_mut_slice().chunks_exact_mut(k) {
        let max = row.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        let mut sum = 0.0f32;
        for v in row.iter_mut() {
            *v = (*v - max).exp();
            sum += *v;
        }
        row.iter_mut().for_each(|v| *v /= sum);
    }
}

impl Classifier for NeuralClassifier {
    crate::classifier::described_by_config!();

    fn fit_checked(&mut self, input: FitInput<'_>) -> Result<FitReport> {
        let (train, labels, n_classes) = (input.train(), input.labels(), input.n_classes());
        self.check_rows(train, "training features")?;
        let (vx, vy) = require_validation(input.validation(), &self.config.name, "neural models")?;
        check_len("validation labels", vx.rows(), vy.len())?;
        self.check_rows(vx, "validation features")?;
        if let Some(row) = vy.iter().position(|&l| l as usize >= n_classes) {
            return Err(ModelError::LabelOutOfRange {
                label: vy[row],
                row,
                n_classes,
            });
        }
        let normalizer = match self.config.normalization {
            Normalization::PerChannel => {
                Normalizer::fit(train, *self.config.input.last().expect("checked rank"))
            }
            Normalization::PerFeature => Normalizer::fit(train, self.config.width()),
            Normalization::None => Normalizer::identity(),
        };
        let (xt, xv) = (normalizer.apply(train), normalizer.apply(vx));
        let d = train.cols();
        let trained = train::train(
            &self.config.arch,
            &self.config.input,
            n_classes,
            &Rows {
                x: &xt,
                y: labels,
                d,
            },
            &Rows { x: &xv, y: vy, d },
            &self.config.train,
            self.observer.as_ref(),
        )?;
        let train_logits = train::logits(&trained.net, &xt, d)?;
        let (_, train_acc) = train::loss_and_accuracy(&train_logits, labels, n_classes);
        let best = &trained.history[trained.best_epoch.max(1) - 1];
        let report = FitReport {
            train_accuracy: Some(train_acc),
            validation_accuracy: Some(best.validation_accuracy),
            iterations: trained.history.len(),
            fit_seconds: trained.seconds,
            notes: vec![format!(
                "{} epochs, best validation loss {:.4} at epoch {} (lr {:.0e})",
                trained.history.len(),
                best.validation_loss,
                trained.best_epoch,
                best.learning_rate
            )],
        };
        self.fitted = Some(Fitted::new(normalizer, n_classes, trained.net)?);
        Ok(report)
    }

    fn predict_proba(&self, x: &FeatureMatrix) -> Result<Matrix> {
        let mut m = self.logits(x)?;
        softmax_rows(&mut m);
        Ok(m)
    }

    fn predict_with_proba(&self, x: &FeatureMatrix) -> Result<(Matrix, Vec<Option<u16>>)> {
        Ok(crate::classifier::with_argmax(self.predict_proba(x)?))
    }

    fn save(&self) -> Result<Vec<u8>> {
        crate::classifier::save_tagged(SAVED_KIND, &self.saved()?)
    }

    fn size_bytes(&self) -> usize {
        self.fitted
            .as_ref()
            .map_or(0, |f| f.net.num_params() * std::mem::size_of::<f32>())
    }

    fn observe(&mut self, observer: Observer) {
        self.observer = Some(observer);
    }
}

#[cfg(test)]
mod tests {
    //! Every neural preset learns separable blobs, round-trips through its checkpoint with
    //! identical predictions, trains deterministically, and refuses bad input clearly.
    use super::*;
    use crate::presets::{Overrides, Preset};
    use crate::registry::load_model;
    use crate::testdata::{blobs, check_fitted};

    /// Row shapes per preset for the blob tests (products: 12, 12 + 24, or 12 + 12 + 192).
    fn blocks(name: &str) -> Vec<Vec<usize>> {
        match name {
            "cnn-paper001" | "cnn" | "cnn-ensemble" | "cnn-deep" => vec![vec![2, 3, 2]],
            "cnn-multirocket-hydra" => vec![vec![2, 3, 2], vec![12, 2]],
            "lstm-paper001" | "clstm-paper001" => vec![vec![3, 4]],
            "mlp-spectral" | "mlp-imu" => vec![vec![12]],
            "image-cnn" => vec![vec![8, 8, 3]],
            _ => vec![vec![12], vec![12], vec![8, 8, 3]],
        }
    }

    fn data(name: &str, seed: u64) -> (FeatureMatrix, Vec<u16>) {
        let d: usize = blocks(name)
            .iter()
            .map(|b| b.iter().product::<usize>())
            .sum();
        blobs(3, d, 30, 4.0, seed)
    }

    fn fitted(name: &str) -> (Box<dyn Classifier>, FeatureMatrix, Vec<u16>) {
        fitted_on(name, &blocks(name))
    }

    /// [`fitted`] on rows of the given blocks.
    fn fitted_on(
        name: &str,
        blocks: &[Vec<usize>],
    ) -> (Box<dyn Classifier>, FeatureMatrix, Vec<u16>) {
        let d = blocks.iter().map(|b| b.iter().product::<usize>()).sum();
        let (x, y) = blobs(3, d, 30, 4.0, 7);
        let (xv, yv) = (x.clone(), y.clone());
        let o = Overrides {
            max_epochs: Some(12),
            seed: Some(5),
            learning_rate: None,
        };
        let preset: Preset = name.parse().unwrap();
        let mut m = preset.build(blocks, &o).unwrap();
        let groups: Vec<u32> = (0..x.rows() as u32).map(|i| i / 5).collect();
        m.fit_grouped(&x, &y, &groups, 3, Some((&xv, &yv))).unwrap();
        (m, x, y)
    }

    #[test]
    fn every_neural_preset_learns_and_round_trips() {
        for name in Preset::ALL
            .iter()
            .filter(|p| p.is_neural())
            .map(|p| p.name())
        {
            let (m, x, y) = fitted(name);
            let acc = crate::classifier::accuracy(&m.predict(&x).unwrap(), &y).unwrap();
            assert!(acc > 0.8, "{name}: accuracy {acc}");
            check_fitted(name, m.as_ref(), &x);
            assert!(m.size_bytes() > 0, "{name}");
        }
    }

    #[test]
    fn fast_path_matches_burn() {
        // The spectrogram nets on planes of distinct sides (4 × 5, 3 channels), so a
        // transposed layout or a misplaced border tap cannot pass.
        for (name, blocks) in [
            ("lstm-paper001", vec![vec![3, 4]]),
            ("clstm-paper001", vec![vec![3, 4]]),
            ("cnn-paper001", vec![vec![4, 5, 3]]),
            ("cnn", vec![vec![4, 5, 3]]),
            ("cnn-deep", vec![vec![4, 5, 3]]),
            ("cnn-ensemble", vec![vec![4, 5, 3]]),
        ] {
            let (m, x, _) = fitted_on(name, &blocks);
            let saved = load_model(&m.save().unwrap()).unwrap();
            // Whole matrix: burn's forward; one row at a time: the fast path.
            let burn = saved.predict_proba(&x).unwrap();
            for r in 0..x.rows() {
                let one = FeatureMatrix::new(1, x.cols(), x.row(r).to_vec()).unwrap();
                let p = saved.predict_proba(&one).unwrap();
                for (a, b) in p.row(0).iter().zip(burn.row(r)) {
                    assert!((a - b).abs() < 1e-5, "{name} row {r}: {a} vs {b}");
                }
            }
        }
    }

    #[test]
    fn same_seed_same_predictions() {
        for name in ["cnn-paper001", "clstm-paper001"] {
            let (a, x, _) = fitted(name);
            let (b, _, _) = fitted(name);
            assert_eq!(
                a.predict_proba(&x).unwrap(),
                b.predict_proba(&x).unwrap(),
                "{name}"
            );
        }
    }

    #[test]
    fn mixup_learns_deterministically() {
        let (x, y) = blobs(3, 12, 30, 4.0, 7);
        let fit = || {
            let train = TrainConfig {
                max_epochs: 12,
                mixup_alpha: Some(0.2),
                ..TrainConfig::paper001()
            };
            let config = crate::testdata::small_cnn("mixup", train);
            let mut m = NeuralClassifier::new(config).unwrap();
            m.fit(&x, &y, 3, Some((&x, &y))).unwrap();
            m
        };
        let (a, b) = (fit(), fit());
        let acc = crate::classifier::accuracy(&a.predict(&x).unwrap(), &y).unwrap();
        assert!(acc > 0.8, "accuracy {acc}");
        assert_eq!(a.predict_proba(&x).unwrap(), b.predict_proba(&x).unwrap());
    }

    #[test]
    fn fusion_variants_cover_every_subset() {
        let (m, x, _) = fitted("fusion-learned");
        let variants = m.variants(&x).unwrap();
        // One pass over the experts gives what the separate calls give.
        let all = m.predict_with_variants(&x).unwrap();
        assert_eq!(all.variants, variants);
        assert_eq!(
            (all.proba, all.decisions),
            m.predict_with_proba(&x).unwrap()
        );
        let names: Vec<String> = variants.into_iter().map(|v| v.0).collect();
        assert_eq!(
            names,
            [
                "spectral",
                "imu",
                "image",
                "product spectral+imu",
                "product spectral+image",
                "product imu+image",
                "product spectral+imu+image",
                "learned spectral+imu",
                "learned spectral+image",
                "learned imu+image",
                "learned spectral+imu+image"
            ]
        );
    }

    #[test]
    fn empty_validation_is_a_clear_error() {
        for name in ["cnn-paper001", "fusion-product"] {
            let (x, y) = data(name, 1);
            let preset: Preset = name.parse().unwrap();
            let mut m = preset.build(&blocks(name), &Overrides::default()).unwrap();
            let e = m.fit(&x, &y, 3, None).unwrap_err().to_string();
            assert!(e.contains("validation set is empty"), "{name}: {e}");
            let empty = FeatureMatrix::new(0, x.cols(), vec![]).unwrap();
            let e = m
                .fit(&x, &y, 3, Some((&empty, &[])))
                .unwrap_err()
                .to_string();
            assert!(e.contains("validation set is empty"), "{name}: {e}");
        }
    }

    #[test]
    fn checkpoint_of_another_model_or_shape_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("cnn.json");
        let (x, y) = data("cnn", 3);
        let config = |arch: Architecture, input: Vec<usize>| NeuralConfig {
            name: "t".into(),
            arch,
            input,
            normalization: Normalization::PerChannel,
            train: TrainConfig {
                max_epochs: 2,
                ..TrainConfig::paper001()
            },
        };
        let cnn = || Architecture::Cnn {
            filters: 2,
            dropout: 0.0,
        };
        let mut m = NeuralClassifier::new(config(cnn(), vec![2, 3, 2])).unwrap();
        m.fit(&x, &y, 3, Some((&x, &y))).unwrap();
        m.save_checkpoint(&path).unwrap();
        let mut same = NeuralClassifier::new(config(cnn(), vec![2, 3, 2])).unwrap();
        same.load_checkpoint(&path).unwrap();
        assert_eq!(
            same.predict_proba(&x).unwrap(),
            m.predict_proba(&x).unwrap()
        );
        let mut lstm =
            NeuralClassifier::new(config(Architecture::Lstm { hidden: 4 }, vec![3, 4])).unwrap();
        let e = lstm.load_checkpoint(&path).unwrap_err().to_string();
        assert!(
            e.contains("checkpoint is t Cnn") && e.contains("this model is t Lstm"),
            "{e}"
        );
        let mut wider = NeuralClassifier::new(config(cnn(), vec![3, 2, 2])).unwrap();
        let e = wider.load_checkpoint(&path).unwrap_err().to_string();
        assert!(e.contains("[2, 3, 2]") && e.contains("[3, 2, 2]"), "{e}");
        std::fs::write(&path, b"{\"kind\":\"neural\"}").unwrap();
        assert!(wider.load_checkpoint(&path).is_err());
        assert!(m.predict_proba(&FeatureMatrix::zeros(1, 13)).is_err());
    }
}
