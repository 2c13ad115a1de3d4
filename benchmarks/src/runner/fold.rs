//! One model on one fold ([`run_fold`]): features gathered by segment side, fitted on the
//! training rows only (normalization inside the models, on those rows, which
//! [`super::fit_rows`] rechecks against the split file before every fit), early stopping
//! on the validation rows, predictions on the test rows; and what an entry's model is
//! ([`ModelSource`]: a preset, or a classifier of one's own).

use std::time::Instant;

use anyhow::{Context, Result};
use terrabench_dataset::splits::Fold;
use terrabench_models::presets::{FeatureKind, Overrides, Preset};
use terrabench_models::ClassMap;
use terrabench_models::{Classifier, FeatureMatrix};

use super::{fit_rows, Prepared, Variants};

/// Notes for the classes a fold's training side lacks.
fn absent_notes(map: &ClassMap, classes: &[String]) -> Vec<String> {
    map.absent()
        .map(|c| {
            format!(
                "class {} has no training window in this fold: never predicted",
                classes[c as usize]
            )
        })
        .collect()
}

/// Makes a fresh, unfitted model from the feature block shapes (called once per fold).
pub type ModelFactory<'f> = dyn Fn(&[Vec<usize>]) -> Result<Box<dyn Classifier>> + Sync + 'f;

/// What an entry runs: which features feed it and how to make its model. Presets come
/// from [`ModelSource::preset`]; a model of one's own implements
/// [`terrabench_models::Classifier`] and comes in through [`ModelSource::custom`]
/// (`benchmarks/examples/custom_classifier.rs`).
pub struct ModelSource<'f> {
    /// Features computed for every window.
    pub features: FeatureKind,
    /// Fit on the training partitions only and hand the validation partitions to `fit`
    /// (early stopping, selection); otherwise fit on training + validation.
    pub uses_validation: bool,
    /// Iterative trainer: folds run one after the other with an epoch bar.
    pub iterative: bool,
    /// The factory.
    pub make: Box<ModelFactory<'f>>,
}

impl<'f> ModelSource<'f> {
    /// A model preset with training overrides.
    pub fn preset(preset: Preset, overrides: &Overrides) -> ModelSource<'f> {
        let overrides = overrides.clone();
        ModelSource {
            features: preset.features(),
            uses_validation: preset.uses_validation(),
            iterative: preset.is_neural(),
            make: Box::new(move |blocks| Ok(preset.build(blocks, &overrides)?)),
        }
    }

    /// A classifier of one's own, fitted on training + validation windows.
    pub fn custom(
        features: FeatureKind,
        make: impl Fn() -> Box<dyn Classifier> + Sync + 'f,
    ) -> ModelSource<'f> {
        ModelSource {
            features,
            uses_validation: false,
            iterative: false,
            make: Box::new(move |_| Ok(make())),
        }
    }
}

/// What one fold of one model produced.
pub struct FoldOutput {
    /// Fold index (the split file's).
    pub fold: usize,
    /// Windows fitted on (train, plus validation for models that select nothing on it).
    pub fit_windows: usize,
    /// Validation windows.
    pub validation_windows: usize,
    /// Test window rows (window ids), ascending.
    pub test_rows: Vec<usize>,
    /// Decision per test row (global class ids; `None` = declined).
    pub decisions: Vec<Option<u16>>,
    /// Probabilities per test row over every class of the dataset.
    pub probabilities: Vec<Vec<f32>>,
    /// Named variants' decisions on the same rows (fusion ablation).
    pub variants: Variants,
    /// Validation accuracy the fit reported.
    pub validation_accuracy: Option<f64>,
    /// Fit time (s).
    pub fit_s: f64,
    /// Prediction time of the test rows, variants included (s).
    pub predict_s: f64,
    /// Remarks of the fit.
    pub notes: Vec<String>,
    /// The fitted model.
    pub model: Box<dyn Classifier>,
}

/// Everything a fold needs besides the fold itself.
pub struct FoldInputs<'p> {
    /// The windows.
    pub prepared: &'p Prepared,
    /// Feature rows of every window.
    pub x: &'p FeatureMatrix,
    /// Class of every window.
    pub y: &'p [u16],
    /// Feature block shapes (for building the preset).
    pub blocks: &'p [Vec<usize>],
    /// Class names.
    pub classes: &'p [String],
}

/// Fits the model `name` of `source` on fold `fold_pos` (position in the split's fold
/// list) and predicts its test windows. Iterative trainers show an epoch bar.
pub fn run_fold(
    inputs: &FoldInputs,
    fold: &Fold,
    fold_pos: usize,
    name: &str,
    source: &ModelSource,
) -> Result<FoldOutput> {
    let p = inputs.prepared;
    let rows = p.fold_rows(fold_pos, source.uses_validation);
    // Normalization lives inside the models: what `fit` gets is what they standardize on.
    fit_rows::check_fit_rows(p, fold, &rows, source.uses_validation)
        .with_context(|| format!("refusing to fit {name}"))?;
    let fit_rows::FoldRows {
        fit: tr,
        validation: va,
        test: te,
    } = rows;
    // The fold's copies of its rows (a model then holds its training set, not the
    // dataset): checked against the memory budget before they are made.
    let copies = tr.len() + 2 * va.len() + te.len();
    terrabench_core::budget::check(
        &format!(
            "fold {}'s copies of its rows ({copies} rows × {} features)",
            fold.index,
            inputs.x.cols()
        ),
        copies as u64 * inputs.x.cols() as u64 * 4,
    )?;
    let labels = |r: &[usize]| r.iter().map(|&i| inputs.y[i]).collect::<Vec<u16>>();
    let (x_tr, y_tr) = (inputs.x.select_rows(&tr), labels(&tr));
    let groups: Vec<u32> = tr.iter().map(|&i| p.windows[i].segment).collect();
    let (x_va, y_va) = (inputs.x.select_rows(&va), labels(&va));
    // A class with no training window (grouped protocol, a class with fewer recordings
    // than folds) cannot be learned: the model is fitted on the classes present and never
    // predicts the absent one, which is noted in the results.
    let map = ClassMap::new(&y_tr, inputs.classes.len());
    let y_tr_local = map.to_local(&y_tr);
    let y_va_local = map.to_local_known(&y_va);
    let x_va_known = x_va.select_rows(&y_va_local.0);
    // Models that select nothing on validation were fitted on it: no validation figure.
    let validation = (source.uses_validation && !y_va_local.0.is_empty())
        .then_some((&x_va_known, &y_va_local.1[..]));
    let mut model = (source.make)(inputs.blocks)?;
    let bar = source.iterative.then(|| {
        let (bar, observer) = crate::progress::epoch_bar(format!("fold {}", fold.index));
        model.observe(observer);
        bar
    });
    let t_fit = Instant::now();
    let report = model
        .fit_grouped(&x_tr, &y_tr_local, &groups, map.len(), validation)
        .with_context(|| format!("fold {}: fitting {name}", fold.index))?;
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    let fitted = Fitted {
        model,
        notes: absent_notes(&map, inputs.classes)
            .into_iter()
            .chain(report.notes)
            .collect(),
        validation_accuracy: report.validation_accuracy,
        fit_s: t_fit.elapsed().as_secs_f64(),
        fit_windows: tr.len(),
        validation_windows: va.len(),
    };
    predict_fold(fitted, &map, inputs, fold, te)
}

/// A fold's fitted model and what its fit reported.
struct Fitted {
    model: Box<dyn Classifier>,
    notes: Vec<String>,
    validation_accuracy: Option<f64>,
    fit_s: f64,
    fit_windows: usize,
    validation_windows: usize,
}

/// Predicts the test rows `te` of `fold` with the fitted model, its decisions and
/// variants mapped back from the fold's classes (`map`) to the dataset's.
fn predict_fold(
    fitted: Fitted,
    map: &ClassMap,
    inputs: &FoldInputs,
    fold: &Fold,
    te: Vec<usize>,
) -> Result<FoldOutput> {
    let x_te = inputs.x.select_rows(&te);
    let t_pred = Instant::now();
    let predicted = fitted
        .model
        .predict_with_variants(&x_te)
        .with_context(|| format!("fold {}: predicting", fold.index))?;
    let predict_s = t_pred.elapsed().as_secs_f64();
    let (proba, decisions) = (predicted.proba, map.to_global(&predicted.decisions));
    let variants = predicted
        .variants
        .into_iter()
        .map(|(name, v)| (name, map.to_global(&v.argmax_rows())))
        .collect();
    Ok(FoldOutput {
        fold: fold.index,
        fit_windows: fitted.fit_windows,
        validation_windows: fitted.validation_windows,
        probabilities: {
            let p = map.widen(&proba, inputs.classes.len());
            (0..p.rows()).map(|r| p.row(r).to_vec()).collect()
        },
        test_rows: te,
        decisions,
        variants,
        validation_accuracy: fitted.validation_accuracy,
        fit_s: fitted.fit_s,
        predict_s,
        notes: fitted.notes,
        model: fitted.model,
    })
}
