//! `terrabench score TASK --predictions FILE --out RUN_DIR`: predictions made outside the
//! suite (Parquet or CSV: `window_id`, `fold`, `p_<class>` columns or a `predicted`
//! label; `docs/external.md`) scored against the task's truth by the same
//! `terrabench_leaderboards::evaluate` as built-in models, into a run directory that
//! `leaderboard submit` accepts with the same verification.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{anyhow, Context, Result};
use terrabench_core::output::{check_name, Output, OutputKind};
use terrabench_leaderboards::bootstrap::DEFAULT_SEED;
use terrabench_leaderboards::evaluate::evaluate;
use terrabench_leaderboards::predictions::read;
use terrabench_leaderboards::results::{
    EntryResult, EntryTiming, ResultsFile, Scores, RESULTS_SCHEMA, RESULTS_SCHEMA_VERSION,
};

use super::run::prepare;
use super::units::{write_json, RunFile, RUN_SCHEMA};
use crate::provenance::provenance;
use crate::task::Task;

/// What an external run's entry name is called in its refusal.
const ENTRY_NAME: &str = "entry name (--name, or the prediction file's model)";

/// Scores `predictions` for window length index `window` of `task`, writing `out`. The
/// entry is called `name`, else the file's model metadata, else its file stem; the name
/// becomes a file name in the run directory, so it is checked to stay inside it.
pub fn score_external(
    task: &Task,
    predictions: &Path,
    out: &Path,
    name: Option<&str>,
    window: usize,
    force: bool,
) -> Result<ResultsFile> {
    let mut inputs = task.inputs();
    inputs.push(predictions);
    let output = Output::begin(out, OutputKind::Run, &inputs, force)?;
    let prepared = prepare(task)?;
    super::audit::audit(task, &prepared)?;
    let (window_s, p) = prepared
        .get(window)
        .ok_or_else(|| anyhow!("the task has no window length #{window}"))?;
    let truth = p.truth(&task.manifest, &task.benchmark.id, *window_s);
    let set = read(predictions)?;
    let name = match (name, &set.meta.model) {
        (Some(n), _) => n.to_string(),
        (None, Some(m)) => m.clone(),
        (None, None) => predictions
            .file_stem()
            .map_or("external".into(), |s| s.to_string_lossy().into_owned()),
    };
    // Refused before the predictions are evaluated, as `bench` refuses it before running.
    check_name(ENTRY_NAME, &name)?;
    let source = predictions.display().to_string();
    let evaluation = evaluate(&truth, &set, &source)?;
    let ext = predictions.extension().map_or("parquet".to_string(), |e| {
        e.to_string_lossy().to_lowercase()
    });
    let bytes =
        std::fs::read(predictions).with_context(|| format!("reading {}", predictions.display()))?;
    let run = ExternalRun {
        name,
        model: set.meta.model.clone(),
        window_s: *window_s,
        scores: evaluation.scores,
        file_ext: &ext,
        file_bytes: &bytes,
        note: format!("external predictions from {source}"),
    };
    write_external_run(task, output, run)
}

/// An external entry scored, ready to be written as a run directory.
pub struct ExternalRun<'a> {
    /// Entry name: becomes the prediction file's name in the run directory.
    pub name: String,
    /// Model name from the prediction file's metadata, if any (else the entry name).
    pub model: Option<String>,
    /// Window length (s) the predictions are for.
    pub window_s: f64,
    /// Its figures, from [`evaluate`].
    pub scores: Scores,
    /// Extension of the prediction file (`parquet` or `csv`).
    pub file_ext: &'a str,
    /// The prediction file's bytes, copied into the run directory and hashed.
    pub file_bytes: &'a [u8],
    /// The entry's note (where the predictions came from).
    pub note: String,
}

/// Writes `run` into the claimed run directory `output` (`results.json` with `producer:
/// external`, the prediction file, `run.json`) and publishes it: what `score --out` and
/// the Python package's `Results.save` write. The entry name is checked to stay a file
/// name inside the run directory.
pub fn write_external_run(task: &Task, output: Output, run: ExternalRun) -> Result<ResultsFile> {
    let name = run.name;
    check_name(ENTRY_NAME, &name)?;
    let rel = format!("predictions/{name}.{}", run.file_ext);
    let stage = output.stage();
    std::fs::create_dir_all(stage.join("predictions"))?;
    std::fs::write(stage.join(&rel), run.file_bytes)?;
    let mut seeds = BTreeMap::new();
    seeds.insert("split".to_string(), task.split.params.seed);
    seeds.insert("bootstrap".to_string(), DEFAULT_SEED);
    let results = ResultsFile {
        schema: RESULTS_SCHEMA.into(),
        schema_version: RESULTS_SCHEMA_VERSION,
        benchmark: task.benchmark.clone(),
        entries: vec![EntryResult {
            model: run.model.unwrap_or_else(|| name.clone()),
            name,
            window_s: run.window_s,
            predictions: rel,
            predictions_sha256: terrabench_core::hash::sha256_hex(run.file_bytes),
            seed: None,
            scores: run.scores,
            variants: Vec::new(),
            validation_accuracy: Vec::new(),
            recipe: None,
            model_size_bytes: None,
            notes: vec![run.note],
            timing: EntryTiming::default(),
        }],
        provenance: provenance(seeds, false, "external"),
        timing: None,
    };
    results.write(&stage.join("results.json"))?;
    write_json(
        &stage.join("run.json"),
        &RunFile {
            schema: RUN_SCHEMA.into(),
            benchmark_id: task.benchmark.id.clone(),
            task_path: task.path.clone(),
            task_toml: toml::to_string(&task.file)?,
            shard: None,
            units: Vec::new(),
        },
    )?;
    output.publish()?;
    Ok(results)
}
