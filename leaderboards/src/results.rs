//! `results.json`, schema version 2 (documented field by field in `docs/results-format.md`):
//! one file per run directory, one [`EntryResult`] per (model, window length) of the run.
//! Figures are keyed by metric id ([`crate::metrics::Figures`]): a metric added since a
//! file was written is absent from it, which is no error.
//!
//! Everything except the `timing` objects (and [`Provenance::hostname`]) is a pure
//! function of the benchmark, the models' seeds and the code version, so a sharded run
//! merged and an unsharded run give the same bytes there.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::bootstrap::Interval;
use crate::error::Result;
use crate::metrics::{Figures, ACCURACY};
use crate::scoring::Metrics;

/// Value of [`ResultsFile::schema`].
pub const RESULTS_SCHEMA: &str = "terrabench-results";

/// Newest `results.json` schema version this build writes and reads.
pub const RESULTS_SCHEMA_VERSION: u32 = 2;

/// What a benchmark is: enough to recompute its id and to know which truth applies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BenchmarkInfo {
    /// Benchmark id: `sha256:` hash of dataset content hash + split hash + task hash.
    pub id: String,
    /// Task name (from the task file).
    pub task: String,
    /// Hash of the task's benchmark-defining part (docs/tasks.md).
    pub task_hash: String,
    /// Dataset name and version from its manifest.
    pub dataset: String,
    /// Dataset version.
    pub dataset_version: String,
    /// Dataset content hash.
    pub dataset_content_hash: String,
    /// Split file's own hash.
    pub split_hash: String,
    /// Split protocol (`partition`, `grouped`).
    pub protocol: String,
    /// Number of folds.
    pub folds: usize,
    /// Class names in dataset order.
    pub classes: Vec<String>,
    /// Window lengths (s) of the task.
    pub window_s: Vec<f64>,
    /// Base stride (s).
    pub stride_s: f64,
    /// Stride policy (`per-class` or `none`).
    pub balancing: String,
    /// Partition protocol: fraction of test partitions touching a training partition of
    /// the same recording in their fold (the protocol's optimism); absent for grouped.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adjacency: Option<f64>,
}

/// Scores of one set of predictions: per fold, pooled, and their dispersion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scores {
    /// Metrics over every test window of every fold.
    pub pooled: Metrics,
    /// Metrics of each fold's test windows, in fold order.
    pub folds: Vec<Metrics>,
    /// Mean of the per-fold accuracies (folds with test windows).
    pub fold_accuracy_mean: f64,
    /// Sample standard deviation (n − 1) of the per-fold accuracies.
    pub fold_accuracy_std: f64,
    /// 95 % intervals from a bootstrap over recordings.
    pub ci: ConfidenceIntervals,
}

/// Bootstrap confidence intervals (percentile method, resampling whole recordings).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConfidenceIntervals {
    /// Coverage, 0.95.
    pub level: f64,
    /// Bootstrap resamples.
    pub resamples: usize,
    /// Seed of the resampling generator.
    pub seed: u64,
    /// Resampling unit: `recording`.
    pub unit: String,
    /// Distinct recordings among the scored windows: the independent units the bootstrap
    /// resamples (fewer than two: every interval collapses to the point value). 0 in a
    /// `results.json` of schema version 1, which did not record it.
    #[serde(default)]
    pub units: usize,
    /// The classes macro-F1's interval averages over in every resample: the classes of
    /// the benchmark's test truth ([`crate::metrics::LabelSet::Fixed`]). Absent in a file
    /// written before the label set was fixed (its macro-F1 interval averaged over the
    /// classes each resample held): such an interval is re-derived, never compared
    /// ([`Scores::predates_fixed_labels`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub macro_f1_labels: Option<Vec<String>>,
    /// The interval of every interval-bearing metric, keyed by metric id and stored
    /// flattened here (`"accuracy": {"lo": …, "hi": …}, "macro_f1": …`).
    #[serde(flatten)]
    pub intervals: Figures<Interval>,
}

impl Scores {
    /// Whether the macro-F1 interval was made before its label set was fixed (no
    /// [`ConfidenceIntervals::macro_f1_labels`]).
    pub fn predates_fixed_labels(&self) -> bool {
        self.ci.macro_f1_labels.is_none()
    }
}

impl ConfidenceIntervals {
    /// The pooled accuracy's interval.
    pub fn accuracy(&self) -> Interval {
        self.intervals.required(ACCURACY)
    }
}

/// Per-window latency, single-threaded, batch 1 (milliseconds).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Latency {
    /// Windows timed.
    pub windows: usize,
    /// Feature extraction, median.
    pub features_p50_ms: f64,
    /// Feature extraction, 99th percentile.
    pub features_p99_ms: f64,
    /// Classification, median.
    pub classify_p50_ms: f64,
    /// Classification, 99th percentile.
    pub classify_p99_ms: f64,
    /// Features + classification, median.
    pub total_p50_ms: f64,
    /// Features + classification, 99th percentile.
    pub total_p99_ms: f64,
}

/// Wall-clock figures of one entry; the only part of an entry that differs run to run.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct EntryTiming {
    /// Fit time of each fold (s), in fold order.
    pub fit_s: Vec<f64>,
    /// Prediction time of each fold's test windows (s).
    pub predict_s: Vec<f64>,
    /// Latency of fold 0's model (absent for external predictions).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub latency: Option<Latency>,
}

/// A named alternative prediction of a composite model (fusion modality subset), scored
/// on the same windows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VariantScores {
    /// Variant name, e.g. `product spectral+image`.
    pub name: String,
    /// Pooled metrics.
    pub pooled: Metrics,
    /// Per-fold accuracy.
    pub fold_accuracy: Vec<f64>,
}

/// One (model, window length) of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EntryResult {
    /// Entry name, unique in the run: the model name, plus `-s<seed>` for a model run with
    /// several seeds and `@<window>s` in multi-window tasks
    /// ([`crate::entry_name::EntryName`]).
    pub name: String,
    /// Model preset (or the external model's name).
    pub model: String,
    /// Window length (s).
    pub window_s: f64,
    /// Prediction file, relative to the run directory.
    pub predictions: String,
    /// `sha256:` of the prediction file's bytes.
    pub predictions_sha256: String,
    /// Training seed (neural presets) or `null`.
    #[serde(default)]
    pub seed: Option<u64>,
    /// Scores recomputed from the prediction file by [`crate::evaluate::evaluate`].
    pub scores: Scores,
    /// Fusion ablation (empty for ordinary models).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub variants: Vec<VariantScores>,
    /// Accuracy on each fold's validation partitions, in fold order, for the models that
    /// report one (what model selection may look at; never the test folds). Absent when no
    /// fold has one.
    #[serde(default, skip_serializing_if = "none_known")]
    pub validation_accuracy: Vec<Option<f64>>,
    /// Fitted model size of fold 0 (bytes), when known.
    #[serde(default)]
    pub model_size_bytes: Option<usize>,
    /// How a built-in preset made these predictions, so anyone can make them again
    /// (`leaderboard reproduce`); absent for external predictions and custom models.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub recipe: Option<Recipe>,
    /// Per-fold notes of the fit (absent classes, chosen σ, early stopping epoch, ...).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
    /// Wall-clock figures.
    pub timing: EntryTiming,
}

/// What re-creates an entry's predictions on the same benchmark: the preset, the training
/// overrides the task gave it, and the hash of the configuration they resolved to (the
/// code version, tree state and backend are in the run's [`Provenance`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Recipe {
    /// Preset name.
    pub preset: String,
    /// Maximum epochs instead of the preset's (neural presets).
    #[serde(default)]
    pub max_epochs: Option<usize>,
    /// Initial learning rate instead of the preset's (neural presets).
    #[serde(default)]
    pub learning_rate: Option<f64>,
    /// Training seed instead of the preset's.
    #[serde(default)]
    pub seed: Option<u64>,
    /// `sha256:` of the resolved configuration (`Classifier::config`, fold 0's model).
    pub config_sha256: String,
}

/// Hardware the run used.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Hardware {
    /// CPU model name (`/proc/cpuinfo`) with its family, model and widest x86 vector
    /// extension when given (`AMD EPYC (family 26, model 2, avx512f)`), or `unknown`.
    pub cpu: String,
    /// Logical cores available.
    pub cores: usize,
    /// Physical memory (GiB), when known.
    pub memory_gib: Option<f64>,
    /// `std::env::consts::OS`.
    pub os: String,
    /// `std::env::consts::ARCH`.
    pub arch: String,
}

/// Where a result came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// terrabench package version.
    pub terrabench_version: String,
    /// Code version: git commit (with `-dirty` when the tree had changes), or `unknown`.
    pub code_version: String,
    /// Seeds that fixed the run (split seed, training seeds, bootstrap seed), by name.
    pub seeds: std::collections::BTreeMap<String, u64>,
    /// Hardware.
    pub hardware: Hardware,
    /// Worker threads (rayon) of the run.
    pub threads: usize,
    /// burn backend of the neural presets (`flex`, ...), when any ran.
    #[serde(default)]
    pub neural_backend: Option<String>,
    /// Who produced the predictions: `terrabench` (built-in runner) or `external`.
    pub producer: String,
}

/// A whole `results.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResultsFile {
    /// Always [`RESULTS_SCHEMA`].
    pub schema: String,
    /// [`RESULTS_SCHEMA_VERSION`] when written by this build.
    pub schema_version: u32,
    /// The benchmark.
    pub benchmark: BenchmarkInfo,
    /// One entry per (model, window length).
    pub entries: Vec<EntryResult>,
    /// Where it came from.
    pub provenance: Provenance,
    /// Wall-clock figures of the whole run, when one process ran it (absent for merged
    /// shards and external predictions).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timing: Option<RunTiming>,
}

/// Wall-clock figures of a whole run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunTiming {
    /// From claiming the run directory to the scored `results.json`: windows, features,
    /// every fit and prediction, latency measurements and scoring (the dataset already
    /// loaded), in seconds.
    pub total_s: f64,
    /// Peak resident memory of the process that scored the run (bytes, Linux `VmHWM`):
    /// dataset, windows, features and models included. `None` where it cannot be read.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub peak_rss_bytes: Option<u64>,
    /// The memory budget the run was given (`--max-memory`, bytes), if any. It never
    /// changes results, only how much the run did at once.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_memory_bytes: Option<u64>,
}

impl ResultsFile {
    /// Reads and checks `path`: refuses another schema, a newer version, bad JSON.
    pub fn read(path: &Path) -> Result<ResultsFile> {
        crate::read_versioned(path, RESULTS_SCHEMA, RESULTS_SCHEMA_VERSION)
    }

    /// Writes `path` atomically (pretty JSON, trailing newline).
    pub fn write(&self, path: &Path) -> Result<()> {
        crate::write_json(path, self)
    }
}

fn none_known(v: &[Option<f64>]) -> bool {
    v.iter().all(Option::is_none)
}
