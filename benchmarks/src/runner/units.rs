//! The files of a run directory besides predictions and results: `run.json` (what was
//! run, and which shard) and one `units/<entry>/fold-<k>.json` per (entry, fold), the
//! unit of work that shards split and `merge` joins (layout: `docs/results-format.md`).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use terrabench_leaderboards::results::Latency;

use terrabench_models::presets::Overrides;
use terrabench_models::Classifier;

use crate::task::ModelRef;

/// Value of [`RunFile::schema`].
pub const RUN_SCHEMA: &str = terrabench_core::output::OutputKind::Run.marker_tag().1;

/// `run.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunFile {
    /// Always [`RUN_SCHEMA`].
    pub schema: String,
    /// Benchmark id of the task.
    pub benchmark_id: String,
    /// Absolute path of the task file (`merge` and `leaderboard submit` reopen it).
    pub task_path: Option<PathBuf>,
    /// Text of the task file as run.
    pub task_toml: String,
    /// `[i, n]` for a shard, `None` for a whole run.
    pub shard: Option<[usize; 2]>,
    /// Units this directory holds, as `<entry>/fold-<k>`.
    pub units: Vec<String>,
}

/// `units/<entry>/fold-<k>.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnitFile {
    /// Benchmark id.
    pub benchmark_id: String,
    /// Entry name.
    pub entry: String,
    /// The model.
    pub preset: ModelRef,
    /// Window length (s).
    pub window_s: f64,
    /// Fold index.
    pub fold: usize,
    /// Test window ids, ascending.
    pub test_ids: Vec<u32>,
    /// Decision per test window (class index; `None` = declined).
    pub decisions: Vec<Option<u16>>,
    /// Probabilities per test window over every class.
    pub probabilities: Vec<Vec<f32>>,
    /// Variants' decisions on the same windows.
    pub variants: super::Variants,
    /// Validation accuracy reported by the fit.
    pub validation_accuracy: Option<f64>,
    /// Remarks of the fit.
    pub notes: Vec<String>,
    /// `sha256:` of the model's configuration (`Classifier::config`), `None` for models
    /// that do not describe themselves.
    #[serde(default)]
    pub config_sha256: Option<String>,
    /// The entry's training overrides it was fitted with (`bench --resume` reuses only
    /// units fitted with the task's); `None` in units written before they were recorded.
    #[serde(default)]
    pub overrides: Option<UnitOverrides>,
    /// Fitted model size (bytes).
    pub model_size_bytes: usize,
    /// Code version that fitted it (`bench --resume` reuses only units of its own).
    #[serde(default)]
    pub code_version: String,
    /// Fit time (s).
    pub fit_s: f64,
    /// Prediction time (s).
    pub predict_s: f64,
    /// Per-window latency of this fold's model (fold 0 only).
    pub latency: Option<Latency>,
}

/// The training overrides of a task entry (`max_epochs`, `seed`, `learning_rate`), as a
/// unit records them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct UnitOverrides {
    /// `max_epochs` of the entry, if set.
    pub max_epochs: Option<usize>,
    /// The entry's seed, if set.
    pub seed: Option<u64>,
    /// `learning_rate` of the entry, if set.
    pub learning_rate: Option<f64>,
}

impl From<&Overrides> for UnitOverrides {
    fn from(o: &Overrides) -> Self {
        UnitOverrides {
            max_epochs: o.max_epochs,
            seed: o.seed,
            learning_rate: o.learning_rate,
        }
    }
}

impl std::fmt::Display for UnitOverrides {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let show = |v: Option<String>| v.unwrap_or_else(|| "unset".into());
        write!(
            f,
            "max_epochs {}, seed {}, learning_rate {}",
            show(self.max_epochs.map(|v| v.to_string())),
            show(self.seed.map(|v| v.to_string())),
            show(self.learning_rate.map(|v| v.to_string()))
        )
    }
}

/// `sha256:` of a model's configuration (`Classifier::config`), `None` for models that do
/// not describe themselves: what a unit records and a resumed run compares.
pub(crate) fn config_hash(model: &dyn Classifier) -> Option<String> {
    match model.config() {
        serde_json::Value::Null => None,
        config => Some(terrabench_core::hash::json_hash(&config)),
    }
}

/// `<entry>/fold-<k>`, a unit's key in [`RunFile::units`].
pub(crate) fn unit_key(entry: &str, fold: usize) -> String {
    format!("{entry}/fold-{fold}")
}

/// The entry name and fold of a unit key read from a `run.json`, checked to name a file
/// inside the run directory.
pub(crate) fn parse_unit_key(key: &str) -> Result<(&str, usize)> {
    let parsed = key.rsplit_once('/').and_then(|(entry, fold)| {
        let k = fold.strip_prefix("fold-")?.parse().ok()?;
        terrabench_core::output::check_name("entry name", entry).ok()?;
        Some((entry, k))
    });
    parsed.with_context(|| format!("run.json: unit {key:?} is not <entry>/fold-<k>"))
}

/// `dir/units/<entry>/fold-<k>.json`.
pub(crate) fn unit_path(dir: &Path, entry: &str, fold: usize) -> PathBuf {
    dir.join("units")
        .join(entry)
        .join(format!("fold-{fold}.json"))
}

/// Writes `value` as pretty JSON (into a staging folder: creates the parent folders).
pub(crate) fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    write_json_bytes(path, value).map(drop)
}

/// [`write_json`], returning the bytes written (what a checksum of the file covers).
pub(crate) fn write_json_bytes<T: Serialize>(path: &Path, value: &T) -> Result<Vec<u8>> {
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("creating {}", parent.display()))?;
    }
    let mut bytes = serde_json::to_vec_pretty(value)?;
    bytes.push(b'\n');
    std::fs::write(path, &bytes).with_context(|| format!("writing {}", path.display()))?;
    Ok(bytes)
}

/// Reads a JSON file of the run directory.
pub(crate) fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_slice(&bytes).with_context(|| format!("{}: not a valid file", path.display()))
}

/// Reads `dir/run.json`.
pub fn read_run(dir: &Path) -> Result<RunFile> {
    let r: RunFile = read_json(&dir.join("run.json"))
        .with_context(|| format!("{} is not a run directory", dir.display()))?;
    if r.schema != RUN_SCHEMA {
        bail!("{}/run.json: not a terrabench run file", dir.display());
    }
    Ok(r)
}
