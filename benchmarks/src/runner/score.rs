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
    EntryResult, EntryTiming, ResultsFile, RESULTS_SCHEMA, RESULTS_SCHEMA_VERSION,
};

use super::run::prepare;
use super::units::{write_json, RunFile, RUN_SCHEMA};
use crate::provenance::provenance;
use crate::task::Task;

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
    check_name("entry name (--name, or the prediction file's model)", &name)?;
    let source = predictions.display().to_string();
    let evaluation = evaluate(&truth, &set, &source)?;
    let ext = predictions.extension().map_or("parquet".to_string(), |e| {
        e.to_string_lossy().to_lowercase()
    });
    let rel = format!("predictions/{name}.{ext}");
    let stage = output.stage();
    std::fs::create_dir_all(stage.join("predictions"))?;
    let bytes =
        std::fs::read(predictions).with_context(|| format!("reading {}", predictions.display()))?;
    std::fs::write(stage.join(&rel), &bytes)?;
    let mut seeds = BTreeMap::new();
    seeds.insert("split".to_string(), task.split.params.seed);
    seeds.insert("bootstrap".to_string(), DEFAULT_SEED);
    let results = ResultsFile {
        schema: RESULTS_SCHEMA.into(),
        schema_version: RESULTS_SCHEMA_VERSION,
        benchmark: task.benchmark.clone(),
        entries: vec![EntryResult {
            name: name.clone(),
            model: set.meta.model.clone().unwrap_or_else(|| name.clone()),
            window_s: *window_s,
            predictions: rel.clone(),
            predictions_sha256: terrabench_core::hash::sha256_hex(&bytes),
            seed: None,
            scores: evaluation.scores,
            variants: Vec::new(),
            validation_accuracy: Vec::new(),
            recipe: None,
            model_size_bytes: None,
            notes: vec![format!(
                "external predictions from {}",
                predictions.display()
            )],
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
