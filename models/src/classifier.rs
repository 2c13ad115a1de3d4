//! The [`Classifier`] interface: one trait for the classical and the neural models, so the
//! benchmark runner treats them alike.

use std::borrow::Cow;
use std::time::Instant;

use crate::error::{ModelError, Result};
use crate::matrix::{FeatureMatrix, Matrix};
use serde::{Deserialize, Serialize};

/// What a fit did, for logs and results files.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct FitReport {
    /// Accuracy on the training rows (declined rows count as errors), when computed.
    pub train_accuracy: Option<f64>,
    /// Accuracy on the validation rows, when validation data was given.
    pub validation_accuracy: Option<f64>,
    /// Optimiser iterations (SMO steps summed over machines, EM iterations, ...).
    pub iterations: usize,
    /// Wall-clock fit time in seconds.
    pub fit_seconds: f64,
    /// Human-readable remarks: dropped constant features, chosen σ, non-convergence, ...
    pub notes: Vec<String>,
}

/// A trainable classifier over feature rows.
///
/// Contract: `fit` returns a [`ModelError`] (never panics) for an empty training set, a
/// class in `0..n_classes` without rows, NaN/inf, or labels/rows length mismatch (all
/// checked by [`FitInput::check`] before the model sees a row) and for only-constant
/// features (each model checks what it cannot use); `predict_proba` errors on a width
/// other than the fitted one. Probabilities are `n × n_classes`, each row summing to 1.
pub trait Classifier: Send + Sync {
    /// Preset or model name, for reports.
    fn name(&self) -> &str;

    /// Fits on `train` (`n × d`) with `labels` in `0..n_classes`. `validation` is used by
    /// models with model selection or early stopping; others report accuracy on it.
    /// Checks the input ([`FitInput`]) and hands it to [`Classifier::fit_checked`], which is
    /// what a model implements.
    fn fit(
        &mut self,
        train: &FeatureMatrix,
        labels: &[u16],
        n_classes: usize,
        validation: Option<(&FeatureMatrix, &[u16])>,
    ) -> Result<FitReport> {
        self.fit_checked(FitInput::check(train, labels, None, n_classes, validation)?)
    }

    /// Like [`Classifier::fit`], with a group id per training row (e.g. the partition or
    /// recording a window came from) for models whose hyper-parameter selection must leave
    /// whole groups out (overlapping windows leak otherwise).
    /// Models without such selection ignore `groups`.
    fn fit_grouped(
        &mut self,
        train: &FeatureMatrix,
        labels: &[u16],
        groups: &[u32],
        n_classes: usize,
        validation: Option<(&FeatureMatrix, &[u16])>,
    ) -> Result<FitReport> {
        self.fit_checked(FitInput::check(
            train,
            labels,
            Some(groups),
            n_classes,
            validation,
        )?)
    }

    /// Fits on input that [`Classifier::fit`] or [`Classifier::fit_grouped`] checked: the
    /// one fit method a model implements, so the contract's input checks live in one place
    /// ([`FitInput::check`]) and every model gets them.
    fn fit_checked(&mut self, input: FitInput<'_>) -> Result<FitReport>;

    /// Class probabilities (or normalised scores, see each model), `n × n_classes`.
    fn predict_proba(&self, x: &FeatureMatrix) -> Result<Matrix>;

    /// Hard decisions: the argmax class, or `None` where the model declines to classify
    /// (one-vs-all with no machine claiming the row, PNN unclassifiable threshold, mixture
    /// outlier class or posterior screen).
    fn predict(&self, x: &FeatureMatrix) -> Result<Vec<Option<u16>>> {
        Ok(self.predict_proba(x)?.argmax_rows())
    }

    /// Probabilities and decisions of the same rows, from one pass where the model can
    /// (what a benchmark writes into its prediction files). The default calls both
    /// methods; models whose decision is the argmax, or that compute both together,
    /// override it so the rows are predicted once.
    fn predict_with_proba(&self, x: &FeatureMatrix) -> Result<(Matrix, Vec<Option<u16>>)> {
        Ok((self.predict_proba(x)?, self.predict(x)?))
    }

    /// [`Classifier::predict_with_proba`] and [`Classifier::variants`] of the same rows (what
    /// a benchmark fold records). The default calls both; a composite model overrides it so
    /// its parts predict the rows once for all of them.
    fn predict_with_variants(&self, x: &FeatureMatrix) -> Result<Predictions> {
        let (proba, decisions) = self.predict_with_proba(x)?;
        Ok(Predictions {
            proba,
            decisions,
            variants: self.variants(x)?,
        })
    }

    /// Serialises the fitted model (JSON bytes, tagged with its kind; see
    /// [`crate::registry::load_model`]).
    fn save(&self) -> Result<Vec<u8>>;

    /// The model's configuration as JSON (hyper-parameters, training options, input
    /// shapes), independent of what it learned: a benchmark records its hash so that a
    /// reproduction can tell "same recipe, different result" from "another recipe".
    /// `null` for models that do not describe themselves.
    fn config(&self) -> serde_json::Value {
        serde_json::Value::Null
    }

    /// Approximate in-memory size of the fitted parameters in bytes (support vectors,
    /// kernels' training vectors, means and covariances), for the latency/size tables.
    fn size_bytes(&self) -> usize;

    /// Receives a report after every training epoch (progress bars). Only iterative
    /// trainers (the neural models) call it; the default ignores it.
    fn observe(&mut self, _observer: crate::progress::Observer) {}

    /// Named alternative predictions (`n × n_classes` probabilities) of a composite model's
    /// parts: a fusion model's single modalities and every modality subset, the ablation of
    /// paper 004 Tables I–III, from one fit. Empty for ordinary models.
    fn variants(&self, _x: &FeatureMatrix) -> Result<Vec<(String, Matrix)>> {
        Ok(Vec::new())
    }
}

/// Everything a model predicts for a set of rows: see
/// [`Classifier::predict_with_variants`].
#[derive(Clone, Debug, PartialEq)]
pub struct Predictions {
    /// `n × n_classes` probabilities.
    pub proba: Matrix,
    /// Hard decisions (`None`: declined).
    pub decisions: Vec<Option<u16>>,
    /// [`Classifier::variants`]: named probabilities of a composite model's parts.
    pub variants: Vec<(String, Matrix)>,
}

/// The JSON form of a saved model, `{"kind": KIND, "model": ...}`: what
/// [`Classifier::save`] writes and [`crate::registry::load_model`] reads. Each model kind
/// names its own tag (`SAVED_KIND` in its module).
#[derive(Serialize)]
struct Tagged<'a, T> {
    kind: &'a str,
    model: &'a T,
}

/// Serialises `model` under the kind tag `kind`.
pub(crate) fn save_tagged<T: Serialize>(kind: &str, model: &T) -> Result<Vec<u8>> {
    Ok(serde_json::to_vec(&Tagged { kind, model })?)
}

/// The [`Classifier`] methods of a model whose `config` field holds its name and recipe:
/// [`Classifier::name`] and [`Classifier::config`] (the field as JSON); with `saved as
/// KIND`, also [`Classifier::save`] of a model saved as its own serde form under the tag
/// `KIND` ([`save_tagged`]). Invoked inside the model's `impl Classifier`, so every model
/// describes and saves itself the same way.
macro_rules! described_by_config {
    () => {
        fn name(&self) -> &str {
            &self.config.name
        }

        fn config(&self) -> serde_json::Value {
            serde_json::to_value(&self.config).unwrap_or_default()
        }
    };
    (saved as $kind:expr) => {
        $crate::classifier::described_by_config!();

        fn save(&self) -> $crate::error::Result<Vec<u8>> {
            $crate::classifier::save_tagged($kind, self)
        }
    };
}
pub(crate) use described_by_config;

/// A saved model read back as far as its kind: the payload stays raw text until the
/// type its kind names parses it.
#[derive(Deserialize)]
pub(crate) struct Envelope<'a> {
    /// The kind tag.
    pub kind: String,
    /// The payload, unparsed.
    #[serde(borrow)]
    pub model: &'a serde_json::value::RawValue,
}

impl<'a> Envelope<'a> {
    /// Reads the kind tag of saved-model `bytes`.
    pub(crate) fn read(bytes: &'a [u8]) -> Result<Envelope<'a>> {
        Ok(serde_json::from_slice(bytes)?)
    }

    /// The payload parsed as `T`.
    pub(crate) fn model<T: Deserialize<'a>>(&self) -> Result<T> {
        Ok(serde_json::from_str(self.model.get())?)
    }
}

pub(crate) fn check_len(what: &'static str, expected: usize, got: usize) -> Result<()> {
    if expected == got {
        Ok(())
    } else {
        Err(ModelError::LengthMismatch {
            what,
            expected,
            got,
        })
    }
}

/// Fraction of `pred` equal to `truth` (declined = wrong); `None` for no rows.
pub fn accuracy(pred: &[Option<u16>], truth: &[u16]) -> Option<f64> {
    if truth.is_empty() {
        return None;
    }
    let ok = pred
        .iter()
        .zip(truth)
        .filter(|(p, t)| **p == Some(**t))
        .count();
    Some(ok as f64 / truth.len() as f64)
}

/// Accuracy of `model` on optional validation data (validated for labels length).
fn validation_accuracy<C: Classifier + ?Sized>(
    model: &C,
    validation: Option<(&FeatureMatrix, &[u16])>,
) -> Result<Option<f64>> {
    match validation {
        None => Ok(None),
        Some((x, y)) => {
            check_len("validation labels", x.rows(), y.len())?;
            Ok(accuracy(&model.predict(x)?, y))
        }
    }
}

/// `(p, argmax of p)`: [`Classifier::predict_with_proba`] of a model whose decision is
/// the most probable class.
pub(crate) fn with_argmax(p: Matrix) -> (Matrix, Vec<Option<u16>>) {
    let d = p.argmax_rows();
    (p, d)
}

/// The training rows' part of [`FitInput::check`]: non-empty, finite, labels in range,
/// every class present.
fn validate_training(x: &FeatureMatrix, labels: &[u16], n_classes: usize) -> Result<()> {
    if x.rows() == 0 {
        return Err(ModelError::EmptyTrainingSet);
    }
    if x.cols() == 0 {
        return Err(ModelError::input("feature rows have zero width"));
    }
    check_len("labels", x.rows(), labels.len())?;
    if n_classes < 2 {
        return Err(ModelError::parameter("fit", "n_classes", n_classes, "≥ 2"));
    }
    x.check_finite("training features")?;
    let mut counts = vec![0usize; n_classes];
    for (row, &l) in labels.iter().enumerate() {
        if l as usize >= n_classes {
            return Err(ModelError::LabelOutOfRange {
                label: l,
                row,
                n_classes,
            });
        }
        counts[l as usize] += 1;
    }
    match counts.iter().position(|&c| c == 0) {
        Some(c) => Err(ModelError::ClassAbsent {
            class: c as u16,
            n_classes,
        }),
        None => Ok(()),
    }
}

/// Training input that [`FitInput::check`] accepted, and the clock of the fit (started
/// before the check): what [`Classifier::fit_checked`] receives. Only the check makes one
/// and its parts cannot be swapped afterwards, so a model never sees rows that break the
/// trait's contract, and a composite model can hand the same input on to its members.
#[derive(Clone, Copy, Debug)]
pub struct FitInput<'a> {
    train: &'a FeatureMatrix,
    labels: &'a [u16],
    groups: Option<&'a [u32]>,
    n_classes: usize,
    validation: Option<(&'a FeatureMatrix, &'a [u16])>,
    started: Instant,
}

impl<'a> FitInput<'a> {
    /// Starts the clock and checks the training input: rows non-empty, of non-zero width
    /// and finite, one label per row, `n_classes ≥ 2`, every label below `n_classes` and
    /// every class present, then one group per row when `groups` are given. The
    /// validation rows are each model's to check (whether it needs them, their width).
    pub(crate) fn check(
        train: &'a FeatureMatrix,
        labels: &'a [u16],
        groups: Option<&'a [u32]>,
        n_classes: usize,
        validation: Option<(&'a FeatureMatrix, &'a [u16])>,
    ) -> Result<FitInput<'a>> {
        let started = Instant::now();
        validate_training(train, labels, n_classes)?;
        if let Some(g) = groups {
            check_len("groups", labels.len(), g.len())?;
        }
        Ok(FitInput {
            train,
            labels,
            groups,
            n_classes,
            validation,
            started,
        })
    }

    /// The training rows, `n × d`.
    pub fn train(&self) -> &'a FeatureMatrix {
        self.train
    }

    /// One label per training row, each in `0..n_classes`.
    pub fn labels(&self) -> &'a [u16] {
        self.labels
    }

    /// One group id per training row, when the caller gave them ([`Classifier::fit_grouped`]).
    pub fn groups(&self) -> Option<&'a [u32]> {
        self.groups
    }

    /// The given groups, or each row its own group: what a model that holds out whole
    /// groups uses when none were given.
    pub fn groups_or_rows(&self) -> Cow<'a, [u32]> {
        match self.groups {
            Some(g) => Cow::Borrowed(g),
            None => Cow::Owned((0..self.labels.len() as u32).collect()),
        }
    }

    /// The number of classes (at least 2).
    pub fn n_classes(&self) -> usize {
        self.n_classes
    }

    /// Seconds since the input was checked (the fit's clock).
    pub fn elapsed_s(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    /// The validation rows and their labels, as the caller gave them (unchecked).
    pub fn validation(&self) -> Option<(&'a FeatureMatrix, &'a [u16])> {
        self.validation
    }

    /// The report of the fitted `model`: its `train_accuracy` (as the model measured it),
    /// its accuracy on the validation rows (an error if their labels are not one per row)
    /// and the time since the check, the validation pass included.
    pub fn report<C: Classifier + ?Sized>(
        &self,
        model: &C,
        train_accuracy: Option<f64>,
        iterations: usize,
        notes: Vec<String>,
    ) -> Result<FitReport> {
        Ok(FitReport {
            train_accuracy,
            validation_accuracy: validation_accuracy(model, self.validation)?,
            iterations,
            fit_seconds: self.elapsed_s(),
            notes,
        })
    }
}

#[cfg(test)]
mod tests {
    //! The contract of the trait, checked on every preset.
    use super::*;
    use crate::presets::{Overrides, Preset};
    use crate::testdata::{blobs, check_fitted};

    /// Every classical preset, plus paper 000's visual SVM configuration (one-vs-all, not
    /// a benchmark preset yet), each fresh.
    fn classical() -> Vec<Box<dyn Classifier>> {
        let mut models: Vec<Box<dyn Classifier>> = Preset::ALL
            .into_iter()
            .filter(|p| !p.is_neural())
            .map(|p| p.build(&[], &Overrides::default()).unwrap())
            .collect();
        models.push(Box::new(crate::svm::Svm::new(
            crate::svm::SvmConfig::paper000(),
        )));
        models.push(Box::new(crate::pnn::Pnn::new(
            crate::pnn::PnnConfig::paper003_raw(),
        )));
        models
    }

    #[test]
    fn every_preset_fits_predicts_and_round_trips() {
        let (x, y) = blobs(3, 4, 40, 6.0, 11);
        for mut m in classical() {
            let name = m.name().to_string();
            let groups: Vec<u32> = (0..x.rows() as u32).map(|i| i / 5).collect();
            let r = m.fit_grouped(&x, &y, &groups, 3, Some((&x, &y))).unwrap();
            let acc = accuracy(&m.predict(&x).unwrap(), &y).unwrap();
            assert!(acc > 0.85, "{name}: {acc} {r:?}");
            assert_eq!(r.validation_accuracy, Some(acc), "{name}");
            let (p, back) = check_fitted(&name, m.as_ref(), &x);
            assert_eq!((p.rows(), p.cols()), (x.rows(), 3));
            let valid = |v: &f32| v.is_finite() && *v >= 0.0;
            assert!(p.as_slice().iter().all(valid), "{name}");
            assert_eq!(back.predict(&x).unwrap(), m.predict(&x).unwrap(), "{name}");
            let all = m.predict_with_variants(&x).unwrap();
            let both = (p, m.predict(&x).unwrap());
            assert_eq!((all.proba, all.decisions), both, "{name}");
            assert_eq!(all.variants, m.variants(&x).unwrap(), "{name}");
            assert!(m.size_bytes() > 0, "{name}");
        }
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        let (x, y) = blobs(2, 3, 10, 5.0, 3);
        // svm-paper000 reads two column blocks (3 + visual): its own module checks it.
        for mut m in classical()
            .into_iter()
            .filter(|m| m.name() != "svm-paper000")
        {
            let name = m.name().to_string();
            assert!(
                matches!(m.predict_proba(&x), Err(ModelError::NotFitted)),
                "{name}"
            );
            let empty = FeatureMatrix::new(0, 3, vec![]).unwrap();
            assert!(
                matches!(
                    m.fit(&empty, &[], 2, None),
                    Err(ModelError::EmptyTrainingSet)
                ),
                "{name}"
            );
            assert!(
                matches!(
                    m.fit(&x, &y, 3, None),
                    Err(ModelError::ClassAbsent { class: 2, .. })
                ),
                "{name}"
            );
            assert!(
                matches!(
                    m.fit(&x, &y[1..], 2, None),
                    Err(ModelError::LengthMismatch { .. })
                ),
                "{name}"
            );
            let mut nan = x.clone();
            nan.row_mut(4)[1] = f32::NAN;
            assert!(
                matches!(
                    m.fit(&nan, &y, 2, None),
                    Err(ModelError::NonFinite { row: 4, col: 1, .. })
                ),
                "{name}"
            );
            let constant = FeatureMatrix::new(20, 2, vec![1.0; 40]).unwrap();
            let r = m.fit(&constant, &y, 2, None);
            // The raw PNN needs no variance (unit vectors); the others (the standardised
            // PNN included) must refuse, never NaN.
            if name == "pnn-paper003-raw" {
                assert!(m
                    .predict_proba(&constant)
                    .unwrap()
                    .as_slice()
                    .iter()
                    .all(|v| v.is_finite()));
            } else {
                assert!(
                    matches!(r, Err(ModelError::ConstantFeatures(2))),
                    "{name}: {r:?}"
                );
            }
            m.fit(&x, &y, 2, None).unwrap();
            let wide = FeatureMatrix::zeros(2, 4);
            assert!(
                matches!(
                    m.predict_proba(&wide),
                    Err(ModelError::FeatureLength {
                        expected: 3,
                        got: 4
                    })
                ),
                "{name}"
            );
            let mut bad = FeatureMatrix::zeros(1, 3);
            bad.row_mut(0)[0] = f32::INFINITY;
            assert!(m.predict(&bad).is_err(), "{name}");
        }
    }

    #[test]
    fn constant_feature_among_informative_ones_is_dropped() {
        let (x, y) = blobs(2, 2, 20, 5.0, 5);
        let mut data = Vec::new();
        for r in x.iter_rows() {
            data.extend_from_slice(r);
            data.push(7.0);
        }
        let x3 = FeatureMatrix::new(x.rows(), 3, data).unwrap();
        for preset in [
            Preset::SvmPaper001,
            Preset::FmmPaper000,
            Preset::HmmPaper000,
        ] {
            let name = preset.name();
            let mut m = preset.build(&[], &Overrides::default()).unwrap();
            m.fit(&x3, &y, 2, None).unwrap();
            assert!(
                m.predict_proba(&x3)
                    .unwrap()
                    .as_slice()
                    .iter()
                    .all(|v| v.is_finite()),
                "{name}"
            );
        }
    }
}
