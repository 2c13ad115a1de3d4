//! The reference a benchmark's predictions are scored against: every test window of every
//! fold, with its recording and true class. The runner derives it from the dataset, the
//! split file and the task's window parameters; it is never read from a submission.

use serde::{Deserialize, Serialize};

/// Window lengths closer than this (s) are the same window length.
const WINDOW_EPS: f64 = 1e-9;

/// One test window.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct TruthWindow {
    /// Window id: index of the window in the benchmark's window order (segments in split
    /// order, then time), the id prediction files use.
    pub id: u32,
    /// Fold whose test side holds the window.
    pub fold: u32,
    /// Recording the window was cut from (the bootstrap's resampling unit).
    pub recording: String,
    /// Start of the window (ns, recording clock).
    pub start_ns: i64,
    /// End of the window, exclusive (ns).
    pub end_ns: i64,
    /// True class, index into [`Truth::classes`].
    pub label: u16,
}

/// Whether `a` and `b` (s) are the same window length.
pub fn same_window(a: f64, b: f64) -> bool {
    (a - b).abs() < WINDOW_EPS
}

/// The truth of `truths` (one per window length) at window length `window_s`.
pub fn at(truths: &[Truth], window_s: f64) -> Option<&Truth> {
    truths.iter().find(|t| same_window(t.window_s, window_s))
}

/// Every test window of one benchmark at one window length.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    /// Benchmark id (see `docs/tasks.md`): hash of dataset content, split file and task.
    pub benchmark_id: String,
    /// Content hash of the dataset the windows were cut from.
    pub dataset_content_hash: String,
    /// Class names, in dataset order.
    pub classes: Vec<String>,
    /// Number of folds of the split.
    pub folds: usize,
    /// Window length (s) of this truth.
    pub window_s: f64,
    /// Test windows sorted by id; each window appears once (it is test in one fold).
    pub windows: Vec<TruthWindow>,
}
