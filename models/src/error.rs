//! The one error type of the crate: every bad input is reported, never a panic.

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
    /// A parameter out of its domain (C <= 0, window shorter than a frame, ...).
    #[error("invalid parameter: {0}")]
    InvalidParameter(String),
    /// A numerical failure (a covariance that stays singular after regularisation, ...).
    #[error("numerical failure: {0}")]
    Numerical(String),
    /// Unknown preset name.
    #[error("unknown preset {name:?}; valid presets: {valid}")]
    UnknownPreset { name: String, valid: String },
    /// Model (de)serialisation failed.
    #[error("model serialisation: {0}")]
    Serde(#[from] serde_json::Error),
}

/// Crate-wide result alias.
pub type Result<T> = std::result::Result<T, ModelError>;
