//! The one error type of the crate: every bad input is reported, never a panic. Variants
//! say whose fault an error is: the caller's configuration ([`ModelError::InvalidParameter`],
//! [`ModelError::FeatureBlocks`], the unknown names), the data ([`ModelError::InvalidInput`],
//! [`ModelError::InsufficientData`] and the typed checks of training rows), a file
//! ([`ModelError::Checkpoint`], [`ModelError::Io`]), or this crate
//! ([`ModelError::Internal`]).

use thiserror::Error;

/// What went wrong in feature extraction, fitting, prediction or (de)serialisation.
#[derive(Debug, Error)]
pub enum ModelError {
    /// `fit` got no rows.
    #[error("empty training set: fit needs at least one row")]
    EmptyTrainingSet,
    /// A class in `0..n_classes` has no training row (a model cannot learn it).
    #[error("class {class} of {n_classes} is absent from the training labels")]
    ClassAbsent { class: u16, n_classes: usize },
    /// A label is `>= n_classes`.
    #[error("label {label} at row {row} is out of range for {n_classes} classes")]
    LabelOutOfRange {
        label: u16,
        row: usize,
        n_classes: usize,
    },
    /// `labels.len()` (or `groups.len()`) differs from the number of rows.
    #[error("{what}: expected {expected} entries, got {got}")]
    LengthMismatch {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    /// Every feature is constant on the training set: nothing to learn from.
    #[error("all {0} features are constant (zero variance) on the training set")]
    ConstantFeatures(usize),
    /// A NaN or infinite value in the input.
    #[error("non-finite value (NaN or inf) in {what} at row {row}, column {col}")]
    NonFinite {
        what: &'static str,
        row: usize,
        col: usize,
    },
    /// `predict` got rows of another width than `fit`.
    #[error("feature length mismatch: model was fitted on {expected} features, got {got}")]
    FeatureLength { expected: usize, got: usize },
    /// `predict` before `fit`.
    #[error("model is not fitted")]
    NotFitted,
    /// A configuration value outside its domain, the caller's to fix: names what it
    /// configures, the parameter, the value given and what is allowed.
    #[error("{owner}: parameter {parameter} = {value} is not allowed ({allowed})")]
    InvalidParameter {
        /// What the parameter configures (`SVM`, `FFT band`, a preset's name, ...).
        owner: String,
        /// The parameter's name, as in its configuration.
        parameter: &'static str,
        /// The value given (Rust debug form).
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// Input data that cannot be used as given (a window shorter than a frame, an image
    /// whose bytes do not match its size, rows without the block a model reads): what is
    /// wrong with it.
    #[error("invalid input: {0}")]
    InvalidInput(String),
    /// Valid data that holds too little for the model (too few rows, groups or named
    /// classes for what it fits).
    #[error("not enough data: {0}")]
    InsufficientData(String),
    /// Feature blocks that are not what a preset reads.
    #[error("preset {preset} reads {expected}, got feature blocks {got:?}")]
    FeatureBlocks {
        /// The preset.
        preset: &'static str,
        /// The blocks it reads, in words.
        expected: &'static str,
        /// The row shapes given.
        got: Vec<Vec<usize>>,
    },
    /// A model that early-stops on validation rows was given none.
    #[error(
        "{model}: the validation set is empty; {who} early-stop on the split file's \
         validation partitions"
    )]
    NoValidation {
        /// The model.
        model: String,
        /// Which networks stop on it.
        who: String,
    },
    /// A checkpoint or saved model that this model cannot load (another kind, another
    /// architecture or input shape, damaged weights).
    #[error("checkpoint {checkpoint}: {reason}")]
    Checkpoint {
        /// The checkpoint (its file, or the model it was saved from).
        checkpoint: String,
        /// What does not fit.
        reason: String,
    },
    /// Reading or writing a checkpoint file failed (the cause names the file).
    #[error("{action} checkpoint {source}")]
    Io {
        /// `reading` or `writing`.
        action: &'static str,
        /// The cause, with the file.
        #[source]
        source: terrabench_core::Error,
    },
    /// A broken invariant of this crate's own code: a bug, never a bad input.
    #[error("internal error (a bug in terrabench-models): {0}")]
    Internal(String),
    /// A numerical failure (a covariance that stays singular after regularisation, ...).
    #[error("numerical failure: {0}")]
    Numerical(String),
    /// Unknown preset name.
    #[error("unknown preset {name:?}; valid presets: {valid}")]
    UnknownPreset { name: String, valid: String },
    /// Unknown feature-extractor name.
    #[error("unknown feature extractor {name:?}: use one of {valid}")]
    UnknownFeatureKind { name: String, valid: String },
    /// A saved model of a kind this build does not know.
    #[error("unknown saved model kind {kind:?} (known kinds: {known})")]
    UnknownModelKind { kind: String, known: String },
    /// Model (de)serialisation failed.
    #[error("model serialisation: {0}")]
    Serde(#[from] serde_json::Error),
}

impl ModelError {
    /// [`ModelError::InvalidParameter`]: `owner`'s `parameter` set to `value`, and what is
    /// `allowed`.
    pub(crate) fn parameter(
        owner: impl Into<String>,
        parameter: &'static str,
        value: impl std::fmt::Debug,
        allowed: impl Into<String>,
    ) -> ModelError {
        ModelError::InvalidParameter {
            owner: owner.into(),
            parameter,
            value: format!("{value:?}"),
            allowed: allowed.into(),
        }
    }

    /// [`ModelError::InvalidInput`] saying what is wrong.
    pub(crate) fn input(what: impl Into<String>) -> ModelError {
        ModelError::InvalidInput(what.into())
    }
}

/// Crate-wide result alias.
pub type Result<T> = std::result::Result<T, ModelError>;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Classifier;

    #[test]
    fn a_bad_parameter_names_its_owner_value_and_domain() {
        let e = ModelError::parameter("SVM", "c", -1.0, "a positive finite number");
        assert_eq!(
            e.to_string(),
            "SVM: parameter c = -1.0 is not allowed (a positive finite number)"
        );
        let e = crate::svm::Svm::new(crate::svm::SvmConfig {
            c: 0.0,
            ..crate::svm::SvmConfig::paper001()
        })
        .fit(&crate::FeatureMatrix::zeros(4, 2), &[0, 1, 0, 1], 2, None)
        .unwrap_err();
        assert!(
            matches!(e, ModelError::InvalidParameter { parameter: "c", .. }),
            "{e}"
        );
    }
}
