//! Prediction files (Parquet; documented in `docs/results-format.md`): one row per test
//! window: `window_id` u32, `fold` u32, `recording` utf8, `start_ns` i64, `end_ns` i64,
//! `label` utf8 (true class, checked against the truth), `predicted` utf8 nullable (null =
//! the model declined), then one float column `p_<class>` per class (nullable as a whole:
//! a file may carry only labels). Key-value metadata `terrabench.benchmark_id`,
//! `terrabench.dataset_content_hash`, `terrabench.model`, `terrabench.window_s`,
//! `terrabench.classes` (JSON list) identify what the file is for. Rows are written sorted
//! by window id; readers accept any order.

use serde::{Deserialize, Serialize};

/// What a prediction file says it is for (Parquet key-value metadata).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PredictionsMeta {
    /// Benchmark id the predictions were made for.
    pub benchmark_id: Option<String>,
    /// Content hash of the dataset the model saw.
    pub dataset_content_hash: Option<String>,
    /// Model name.
    pub model: Option<String>,
    /// Window length (s).
    pub window_s: Option<f64>,
    /// Class names, in the order of the probability columns.
    pub classes: Vec<String>,
}

/// One window's prediction.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// Window id (see [`crate::truth::TruthWindow::id`]).
    pub window_id: u32,
    /// Fold the prediction belongs to.
    pub fold: u32,
    /// Recording (informative; checked against the truth when present).
    pub recording: Option<String>,
    /// Window start (ns), when present.
    pub start_ns: Option<i64>,
    /// Window end (ns), when present.
    pub end_ns: Option<i64>,
    /// True class name as the producer saw it (checked against the truth when present).
    pub label: Option<String>,
    /// Decision: a class name, or `None` where the model declined (or gave only
    /// probabilities; then the decision is their argmax).
    pub predicted: Option<String>,
    /// Probability per class, in [`PredictionsMeta::classes`] order, when given.
    pub probabilities: Option<Vec<f32>>,
}

/// A whole prediction file.
#[derive(Debug, Clone, PartialEq)]
pub struct PredictionSet {
    /// Metadata.
    pub meta: PredictionsMeta,
    /// Rows.
    pub rows: Vec<Prediction>,
}
