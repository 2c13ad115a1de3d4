//! The end of a run: the units of every (entry, fold) joined into one prediction file per
//! entry and scored into `results.json` by `terrabench_leaderboards::evaluate`, exactly
//! as a board re-scores a submission; and the task a finished run directory was made by.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use terrabench_leaderboards::bootstrap::DEFAULT_SEED;
use terrabench_leaderboards::evaluate::evaluate;
use terrabench_leaderboards::predictions::{
    write_parquet, Prediction, PredictionSet, PredictionsMeta,
};
use terrabench_leaderboards::results::{
    EntryResult, EntryTiming, Recipe, ResultsFile, RunTiming, VariantScores, RESULTS_SCHEMA,
    RESULTS_SCHEMA_VERSION,
};
use terrabench_leaderboards::truth::Truth;

use super::units::{read_json, unit_key, unit_path, RunFile, UnitFile};
use crate::provenance::provenance;
use crate::task::{EntrySpec, Task};

/// Joins the units of `entries` in `dir` into prediction files and `results.json`
/// (written into `dir`), with the run's wall-clock `timing` when one process ran it.
pub fn finalize(
    task: &Task,
    entries: &[EntrySpec],
    truths: &[Truth],
    dir: &Path,
    timing: Option<RunTiming>,
) -> Result<ResultsFile> {
    let mut results = Vec::new();
    let mut any_neural = false;
    let mut seeds: BTreeMap<String, u64> = BTreeMap::new();
    seeds.insert("split".into(), task.split.params.seed);
    seeds.insert("bootstrap".into(), DEFAULT_SEED);
    for spec in entries {
        any_neural |= spec.preset.preset().is_some_and(|p| p.is_neural());
        if let Some(s) = spec.overrides.seed {
            seeds.insert(format!("train:{}", spec.name), s);
        }
        let truth = &truths[spec.window];
        let units = read_units(task, dir, spec)?;
        results.push(entry_result(task, dir, spec, truth, &units)?);
    }
    let file = ResultsFile {
        schema: RESULTS_SCHEMA.into(),
        schema_version: RESULTS_SCHEMA_VERSION,
        benchmark: task.benchmark.clone(),
        entries: results,
        provenance: provenance(seeds, any_neural, "terrabench"),
        timing,
    };
    file.write(&dir.join("results.json"))?;
    Ok(file)
}

/// The units of `spec`, one per fold in fold order, each checked to be present and made
/// for this benchmark.
fn read_units(task: &Task, dir: &Path, spec: &EntrySpec) -> Result<Vec<UnitFile>> {
    task.split
        .folds
        .iter()
        .map(|f| {
            let path = unit_path(dir, &spec.name, f.index);
            if !path.exists() {
                bail!(
                    "unit {} is missing from {}: merge every shard of the run",
                    unit_key(&spec.name, f.index),
                    dir.display()
                );
            }
            let u: UnitFile = read_json(&path)?;
            if u.benchmark_id != task.benchmark.id {
                bail!(
                    "{}: made for another benchmark ({})",
                    path.display(),
                    u.benchmark_id
                );
            }
            Ok(u)
        })
        .collect()
}

/// Writes `spec`'s prediction file into `dir` and scores it.
fn entry_result(
    task: &Task,
    dir: &Path,
    spec: &EntrySpec,
    truth: &Truth,
    units: &[UnitFile],
) -> Result<EntryResult> {
    let classes = &task.manifest.classes;
    let set = prediction_set(task, spec, truth, units);
    let rel = format!("predictions/{}.parquet", spec.name);
    let path = dir.join(&rel);
    std::fs::create_dir_all(path.parent().expect("has parent"))?;
    write_parquet(&path, &set)?;
    let bytes = std::fs::read(&path)?;
    let evaluation = evaluate(truth, &set, &rel)?;
    Ok(EntryResult {
        name: spec.name.clone(),
        model: spec.preset.name().to_string(),
        window_s: spec.window_s,
        predictions: rel,
        predictions_sha256: terrabench_core::hash::sha256_hex(&bytes),
        seed: spec.overrides.seed,
        scores: evaluation.scores,
        variants: variant_scores(truth, units, classes),
        validation_accuracy: units.iter().map(|u| u.validation_accuracy).collect(),
        recipe: recipe(spec, units),
        model_size_bytes: units.first().map(|u| u.model_size_bytes),
        notes: units
            .iter()
            .flat_map(|u| u.notes.iter().map(move |n| format!("fold {}: {n}", u.fold)))
            .collect(),
        timing: EntryTiming {
            fit_s: units.iter().map(|u| u.fit_s).collect(),
            predict_s: units.iter().map(|u| u.predict_s).collect(),
            latency: units.first().and_then(|u| u.latency.clone()),
        },
    })
}

/// The recipe of a preset's entry: its overrides and fold 0's configuration hash.
fn recipe(spec: &EntrySpec, units: &[UnitFile]) -> Option<Recipe> {
    let preset = spec.preset.preset()?;
    Some(Recipe {
        preset: preset.name().to_string(),
        max_epochs: spec.overrides.max_epochs,
        learning_rate: spec.overrides.learning_rate,
        seed: spec.overrides.seed,
        config_sha256: units.first()?.config_sha256.clone()?,
    })
}

/// Every test window of every fold of `spec`, sorted by window id.
fn prediction_set(
    task: &Task,
    spec: &EntrySpec,
    truth: &Truth,
    units: &[UnitFile],
) -> PredictionSet {
    let classes = &task.manifest.classes;
    let mut rows = Vec::new();
    for u in units {
        for (k, &id) in u.test_ids.iter().enumerate() {
            let t = &truth.windows[id as usize];
            rows.push(Prediction {
                window_id: id,
                fold: u.fold as u32,
                recording: Some(t.recording.clone()),
                start_ns: Some(t.start_ns),
                end_ns: Some(t.end_ns),
                label: Some(classes[t.label as usize].clone()),
                predicted: u.decisions[k].map(|c| classes[c as usize].clone()),
                probabilities: Some(u.probabilities[k].clone()),
            });
        }
    }
    rows.sort_by_key(|r| r.window_id);
    PredictionSet {
        meta: PredictionsMeta {
            benchmark_id: Some(task.benchmark.id.clone()),
            dataset_content_hash: Some(task.manifest.content_hash.clone()),
            model: Some(spec.preset.name().to_string()),
            window_s: Some(spec.window_s),
            classes: classes.clone(),
        },
        rows,
        decisions_given: true,
    }
}

fn variant_scores(truth: &Truth, units: &[UnitFile], classes: &[String]) -> Vec<VariantScores> {
    let folds: Vec<super::FoldVariants> = units
        .iter()
        .map(|u| {
            let labels = u
                .test_ids
                .iter()
                .map(|&i| truth.windows[i as usize].label)
                .collect();
            (labels, u.variants.clone())
        })
        .collect();
    super::variant_scores(&folds, classes)
}

/// The task a run directory ran, from the text `run.json` recorded (relative paths
/// resolved against the task file's folder), checked to still give the same benchmark.
pub fn reopen(run: &RunFile) -> Result<Task> {
    let file: crate::task::TaskFile =
        toml::from_str(&run.task_toml).context("run.json: task_toml is not a task")?;
    let base = run
        .task_path
        .as_ref()
        .and_then(|p| p.parent())
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf);
    let task = Task::from_file(file, run.task_path.clone(), &base)?;
    if task.benchmark.id != run.benchmark_id {
        bail!(
            "the run was made for benchmark {}; its task now gives {}: the dataset, split or \
             task changed since",
            run.benchmark_id,
            task.benchmark.id
        );
    }
    Ok(task)
}
