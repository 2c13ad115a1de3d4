//! A leaderboard: a folder with `board.json` (the benchmark, the verified entries with the
//! metrics recomputed at submission, and the paired comparisons), the accepted prediction
//! files under `predictions/`, and the rendered `README.md` and `index.html`.
//!
//! An entry is accepted only when its benchmark id matches the board's, its prediction file
//! hashes to what `results.json` says, every test window is present exactly once with valid
//! probabilities, and the metrics `results.json` claims equal the re-scored ones.

use serde::{Deserialize, Serialize};

use crate::compare::Comparison;
use crate::results::{BenchmarkInfo, Latency, Provenance, Scores, VariantScores};

/// Value of [`BoardFile::schema`].
pub const BOARD_SCHEMA: &str = "terrabench-board";

/// Newest `board.json` schema version this build writes and reads.
pub const BOARD_SCHEMA_VERSION: u32 = 1;

/// One accepted entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoardEntry {
    /// Entry name, unique on the board (the run's entry name; a resubmission replaces it).
    pub name: String,
    /// Model preset or external model name.
    pub model: String,
    /// Window length (s).
    pub window_s: f64,
    /// Accepted prediction file, relative to the board folder.
    pub predictions: String,
    /// `sha256:` of that file.
    pub predictions_sha256: String,
    /// Metrics recomputed by the board from the prediction file.
    pub scores: Scores,
    /// Fusion ablation as the run reported it (not re-scored: the parts' predictions are
    /// not in the prediction file).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub variants: Vec<VariantScores>,
    /// Latency reported by the run (fold 0's model), when any.
    #[serde(default)]
    pub latency: Option<Latency>,
    /// Model size reported by the run, when any.
    #[serde(default)]
    pub model_size_bytes: Option<usize>,
    /// Total fit time over folds reported by the run (s).
    #[serde(default)]
    pub training_s: Option<f64>,
    /// Provenance of the run the entry came from.
    pub provenance: Provenance,
}

/// A whole `board.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoardFile {
    /// Always [`BOARD_SCHEMA`].
    pub schema: String,
    /// [`BOARD_SCHEMA_VERSION`] when written by this build.
    pub schema_version: u32,
    /// The benchmark every entry was scored on.
    pub benchmark: BenchmarkInfo,
    /// Entries, best pooled accuracy first (ties by name).
    pub entries: Vec<BoardEntry>,
    /// Paired comparisons: at each window length, the best entry against every other.
    pub comparisons: Vec<Comparison>,
}
