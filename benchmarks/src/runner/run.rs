//! The run matrix of a task: every entry (model × seed × window length) on every fold.
//!
//! A run directory holds:
//!
//! - `run.json`: the benchmark id, the task file's path and text, and which shard this is;
//! - `units/<entry>/fold-<k>.json`: what one (entry, fold) produced: test window ids,
//!   decisions, probabilities, variant decisions, fit notes, model size, timings (latency
//!   on fold 0's model);
//! - once every unit is present (an unsharded run, or `merge`): `predictions/<entry>.parquet`
//!   and `results.json`, scored by `terrabench_leaderboards::evaluate` exactly as a board
//!   re-scores them.
//!
//! Units depend only on the task and their own seed, so `--shard i/n` runs + `merge` give
//! the same predictions and the same `results.json` (timings aside) as one run. Output is
//! written into a sibling staging folder and renamed into place at the end: a failed run
//! leaves nothing behind.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use terrabench_leaderboards::bootstrap::DEFAULT_SEED;
use terrabench_leaderboards::evaluate::evaluate;
use terrabench_leaderboards::predictions::{
    write_parquet, Prediction, PredictionSet, PredictionsMeta,
};
use terrabench_leaderboards::results::{
    EntryResult, EntryTiming, Latency, Provenance, ResultsFile, VariantScores, RESULTS_SCHEMA,
    RESULTS_SCHEMA_VERSION,
};
use terrabench_leaderboards::truth::Truth;
use terrabench_models::presets::{is_neural, FeatureKind};
use terrabench_models::FeatureMatrix;

use super::latency::measure_latency;
use super::{run_fold, FoldInputs, ModelSource, Prepared};
use crate::featurize::Featurizer;
use crate::task::{EntrySpec, Task};

/// Value of [`RunFile::schema`].
pub const RUN_SCHEMA: &str = "terrabench-run";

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
    /// Preset.
    pub preset: String,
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
    /// Fitted model size (bytes).
    pub model_size_bytes: usize,
    /// Fit time (s).
    pub fit_s: f64,
    /// Prediction time (s).
    pub predict_s: f64,
    /// Per-window latency of this fold's model (fold 0 only).
    pub latency: Option<Latency>,
}

/// How to run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// `(i, n)`: run only units `u` with `u % n == i`.
    pub shard: Option<(usize, usize)>,
    /// Windows timed one by one for the latency figures.
    pub latency_windows: usize,
    /// Replace an existing output directory.
    pub force: bool,
}

/// The windows of every window length of `task`, cut once.
pub fn prepare(task: &Task) -> Result<Vec<(f64, Prepared<'_>)>> {
    let w = &task.file.windows;
    w.length_s
        .iter()
        .map(|&l| {
            Prepared::new(
                &task.dataset,
                &task.split,
                &task.sensors,
                l,
                w.stride_s,
                w.balancing,
            )
            .map(|p| (l, p))
            .with_context(|| format!("cutting windows of {l} s"))
        })
        .collect()
}

/// The truth of every window length.
pub fn truths(task: &Task, prepared: &[(f64, Prepared)]) -> Vec<Truth> {
    prepared
        .iter()
        .map(|(w, p)| p.truth(&task.benchmark.id, *w))
        .collect()
}

fn unit_key(entry: &str, fold: usize) -> String {
    format!("{entry}/fold-{fold}")
}

fn unit_path(dir: &Path, entry: &str, fold: usize) -> PathBuf {
    dir.join("units")
        .join(entry)
        .join(format!("fold-{fold}.json"))
}

pub(crate) fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("creating {}", parent.display()))?;
    }
    let mut bytes = serde_json::to_vec_pretty(value)?;
    bytes.push(b'\n');
    std::fs::write(path, bytes).with_context(|| format!("writing {}", path.display()))
}

fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_slice(&bytes).with_context(|| format!("{}: not a valid file", path.display()))
}

/// A staging folder next to `out`, renamed onto it by [`publish`].
fn staging(out: &Path, force: bool) -> Result<PathBuf> {
    if out.exists() && !force {
        bail!(
            "{} exists: choose another --out or pass --force to replace it",
            out.display()
        );
    }
    let name = out
        .file_name()
        .ok_or_else(|| anyhow!("--out {} has no folder name", out.display()))?;
    let prefix = format!(".{}.partial-", name.to_string_lossy());
    // Staging folders of earlier runs to the same --out that were killed.
    if let Ok(siblings) = std::fs::read_dir(out.parent().unwrap_or(Path::new("."))) {
        for s in siblings.flatten() {
            if s.file_name().to_string_lossy().starts_with(&prefix) {
                let _ = std::fs::remove_dir_all(s.path());
            }
        }
    }
    let stage = out.with_file_name(format!("{prefix}{}", std::process::id()));
    std::fs::create_dir_all(&stage).with_context(|| format!("creating {}", stage.display()))?;
    Ok(stage)
}

/// Runs `write` on a fresh staging folder next to `out` and renames it onto `out` when
/// `write` succeeds; on failure the staging folder is removed, so `out` is never
/// half-written.
pub(crate) fn in_staging<T>(
    out: &Path,
    force: bool,
    write: impl FnOnce(&Path) -> Result<T>,
) -> Result<T> {
    let stage = staging(out, force)?;
    match write(&stage) {
        Ok(r) => {
            publish(&stage, out)?;
            Ok(r)
        }
        Err(e) => {
            let _ = std::fs::remove_dir_all(&stage);
            Err(e)
        }
    }
}

fn publish(stage: &Path, out: &Path) -> Result<()> {
    if out.exists() {
        std::fs::remove_dir_all(out).with_context(|| format!("replacing {}", out.display()))?;
    }
    std::fs::rename(stage, out).with_context(|| format!("moving the run into {}", out.display()))
}

fn unit_bar(len: u64) -> ProgressBar {
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template("{prefix:8} [{bar:30}] {pos}/{len} units {msg} {elapsed}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_prefix("bench");
    bar
}

/// Runs `task` (or its shard) into `out`, its `[[models]]` being presets. Returns the
/// results when the run is whole.
pub fn run(task: &Task, out: &Path, opts: &RunOptions) -> Result<Option<ResultsFile>> {
    // Every preset is checked before anything runs.
    for e in task.file.entries() {
        ModelSource::preset(&e.preset, &e.overrides)
            .with_context(|| format!("entry {}", e.name))?;
    }
    run_with(task, out, opts, &|e: &EntrySpec| {
        ModelSource::preset(&e.preset, &e.overrides)
    })
}

/// Like [`run`], with each entry's model made by `sources` (a model of one's own under
/// the entry's `preset` name; `benchmarks/examples/custom_classifier.rs`).
pub fn run_with(
    task: &Task,
    out: &Path,
    opts: &RunOptions,
    sources: &dyn for<'e> Fn(&'e EntrySpec) -> Result<ModelSource<'e>>,
) -> Result<Option<ResultsFile>> {
    let prepared = prepare(task)?;
    super::audit::audit(task, &prepared)?;
    let entries = task.file.entries();
    if entries.is_empty() {
        bail!("the task has no [[models]]: nothing to run");
    }
    let n_folds = task.split.folds.len();
    let units: Vec<(usize, usize)> = (0..entries.len())
        .flat_map(|e| (0..n_folds).map(move |f| (e, f)))
        .enumerate()
        .filter(|(u, _)| opts.shard.is_none_or(|(i, n)| u % n == i))
        .map(|(_, x)| x)
        .collect();
    in_staging(out, opts.force, |stage| -> Result<Option<ResultsFile>> {
        let bar = unit_bar(units.len() as u64);
        // The last entry's features: consecutive entries with the same extractor and window
        // length (two recurrent nets, two fusion rules, seeds of one model) share them.
        let mut features: Option<Features> = None;
        for (e, spec) in entries.iter().enumerate() {
            let folds: Vec<usize> = units.iter().filter(|u| u.0 == e).map(|u| u.1).collect();
            if folds.is_empty() {
                continue;
            }
            bar.set_message(spec.name.clone());
            let p = &prepared[spec.window].1;
            let source = sources(spec)?;
            let reuse = features
                .as_ref()
                .is_some_and(|f| f.kind == source.features && f.window == spec.window);
            if !reuse {
                features = Some(Features::compute(task, p, spec, source.features)?);
            }
            let f = features.as_mut().expect("computed above");
            for unit in run_entry(task, spec, &source, f, &folds, opts.latency_windows, &bar)? {
                write_json(&unit_path(stage, &spec.name, unit.fold), &unit)?;
            }
        }
        bar.finish_and_clear();
        let run_file = RunFile {
            schema: RUN_SCHEMA.into(),
            benchmark_id: task.benchmark.id.clone(),
            task_path: task.path.clone(),
            task_toml: toml::to_string(&task.file)?,
            shard: opts.shard.map(|(i, n)| [i, n]),
            units: units
                .iter()
                .map(|&(e, f)| unit_key(&entries[e].name, task.split.folds[f].index))
                .collect(),
        };
        write_json(&stage.join("run.json"), &run_file)?;
        if opts.shard.is_some() {
            return Ok(None);
        }
        let truths = truths(task, &prepared);
        finalize(task, &truths, stage).map(Some)
    })
}

/// One extractor's features of one window length's windows, with the featurizer that
/// made them (reused for the latency measurement).
struct Features<'p> {
    kind: FeatureKind,
    window: usize,
    prepared: &'p Prepared<'p>,
    featurizer: Featurizer,
    x: FeatureMatrix,
}

impl<'p> Features<'p> {
    fn compute(task: &Task, p: &'p Prepared, spec: &EntrySpec, kind: FeatureKind) -> Result<Self> {
        let mut featurizer =
            Featurizer::with_sensors(kind, &task.dataset, &task.sensors, p.plan.length_ns)?;
        let x = featurizer
            .matrix(&p.set)
            .with_context(|| format!("{}: computing features", spec.name))?;
        Ok(Features {
            kind,
            window: spec.window,
            prepared: p,
            featurizer,
            x,
        })
    }
}

/// Runs `folds` (positions in the split's fold list) of one entry on `features`.
fn run_entry(
    task: &Task,
    spec: &EntrySpec,
    source: &ModelSource,
    features: &mut Features,
    folds: &[usize],
    latency_windows: usize,
    bar: &ProgressBar,
) -> Result<Vec<UnitFile>> {
    let Features {
        prepared: p,
        featurizer,
        x,
        ..
    } = features;
    // Fails early on a model that does not suit the features (shape, block count).
    (source.make)(featurizer.blocks()).with_context(|| format!("entry {}", spec.name))?;
    let y: Vec<u16> = p.set.windows.iter().map(|w| w.class).collect();
    let blocks = featurizer.blocks().to_vec();
    let inputs = FoldInputs {
        prepared: p,
        x,
        y: &y,
        blocks: &blocks,
        classes: &task.dataset.manifest.classes,
    };
    let one = |&f: &usize| {
        let fold = &task.split.folds[f];
        let out = run_fold(&inputs, fold, f, &spec.preset, source)
            .with_context(|| format!("entry {}", spec.name));
        bar.inc(1);
        out
    };
    // Classical folds in parallel; neural ones in turn (each fit uses the backend's
    // threads, and fits must not interleave their random draws).
    let outputs: Vec<Result<super::FoldOutput>> = if source.iterative {
        folds.iter().map(one).collect()
    } else {
        folds.par_iter().map(one).collect()
    };
    let mut units = Vec::new();
    for o in outputs {
        let o = o?;
        let latency = if o.fold == task.split.folds[0].index {
            Some(measure_latency(
                featurizer,
                &p.set,
                o.model.as_ref(),
                latency_windows,
            )?)
        } else {
            None
        };
        units.push(UnitFile {
            benchmark_id: task.benchmark.id.clone(),
            entry: spec.name.clone(),
            preset: spec.preset.clone(),
            window_s: spec.window_s,
            fold: o.fold,
            test_ids: o.test_rows.iter().map(|&r| r as u32).collect(),
            decisions: o.decisions,
            probabilities: o.probabilities,
            variants: o.variants,
            validation_accuracy: o.validation_accuracy,
            notes: o.notes,
            model_size_bytes: o.model.size_bytes(),
            fit_s: o.fit_s,
            predict_s: o.predict_s,
            latency,
        });
    }
    Ok(units)
}

/// Joins the units in `dir` into prediction files and `results.json` (written into `dir`).
pub fn finalize(task: &Task, truths: &[Truth], dir: &Path) -> Result<ResultsFile> {
    let classes = &task.dataset.manifest.classes;
    let mut entries = Vec::new();
    let mut any_neural = false;
    let mut seeds: BTreeMap<String, u64> = BTreeMap::new();
    seeds.insert("split".into(), task.split.params.seed);
    seeds.insert("bootstrap".into(), DEFAULT_SEED);
    for spec in task.file.entries() {
        any_neural |= is_neural(&spec.preset);
        if let Some(s) = spec.overrides.seed {
            seeds.insert(format!("train:{}", spec.name), s);
        }
        let truth = &truths[spec.window];
        let units: Vec<UnitFile> = task
            .split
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
            .collect::<Result<_>>()?;
        let mut rows = Vec::new();
        for u in &units {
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
        let set = PredictionSet {
            meta: PredictionsMeta {
                benchmark_id: Some(task.benchmark.id.clone()),
                dataset_content_hash: Some(task.dataset.manifest.content_hash.clone()),
                model: Some(spec.preset.clone()),
                window_s: Some(spec.window_s),
                classes: classes.clone(),
            },
            rows,
            decisions_given: true,
        };
        let rel = format!("predictions/{}.parquet", spec.name);
        let path = dir.join(&rel);
        std::fs::create_dir_all(path.parent().expect("has parent"))?;
        write_parquet(&path, &set)?;
        let bytes = std::fs::read(&path)?;
        let evaluation = evaluate(truth, &set, &rel)?;
        let variants = variant_scores(truth, &units, classes);
        entries.push(EntryResult {
            name: spec.name.clone(),
            model: spec.preset.clone(),
            window_s: spec.window_s,
            predictions: rel,
            predictions_sha256: terrabench_dataset::hash::sha256_hex(&bytes),
            seed: spec.overrides.seed,
            scores: evaluation.scores,
            variants,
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
        });
    }
    let results = ResultsFile {
        schema: RESULTS_SCHEMA.into(),
        schema_version: RESULTS_SCHEMA_VERSION,
        benchmark: task.benchmark.clone(),
        entries,
        provenance: provenance(seeds, any_neural, "terrabench"),
    };
    results.write(&dir.join("results.json"))?;
    Ok(results)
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

/// Provenance of a run on this machine.
pub fn provenance(seeds: BTreeMap<String, u64>, neural: bool, producer: &str) -> Provenance {
    Provenance {
        terrabench_version: env!("CARGO_PKG_VERSION").into(),
        code_version: env!("TERRABENCH_CODE_VERSION").into(),
        seeds,
        hardware: crate::provenance::hardware(),
        threads: rayon::current_num_threads(),
        neural_backend: neural
            .then(|| terrabench_models::neural::backend::backend_name().to_string()),
        producer: producer.into(),
    }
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

/// Reads `dir/run.json`.
pub fn read_run(dir: &Path) -> Result<RunFile> {
    let r: RunFile = read_json(&dir.join("run.json"))
        .with_context(|| format!("{} is not a run directory", dir.display()))?;
    if r.schema != RUN_SCHEMA {
        bail!("{}/run.json: not a terrabench run file", dir.display());
    }
    Ok(r)
}

/// `terrabench merge`: joins shard directories of one run into `out` and scores it.
pub fn merge(dirs: &[PathBuf], out: &Path, force: bool) -> Result<ResultsFile> {
    if dirs.is_empty() {
        bail!("merge needs at least one run directory");
    }
    let runs: Vec<RunFile> = dirs.iter().map(|d| read_run(d)).collect::<Result<_>>()?;
    let first = &runs[0];
    let n = first.shard.map_or(1, |s| s[1]);
    let mut seen = vec![false; n];
    for (r, d) in runs.iter().zip(dirs) {
        if r.benchmark_id != first.benchmark_id || r.task_toml != first.task_toml {
            bail!(
                "{}: a run of another task or benchmark than {}",
                d.display(),
                dirs[0].display()
            );
        }
        let (i, rn) = r.shard.map_or((0, 1), |s| (s[0], s[1]));
        if rn != n {
            bail!(
                "{}: shard {i}/{rn}, but {} is one of {n}",
                d.display(),
                dirs[0].display()
            );
        }
        if std::mem::replace(&mut seen[i], true) {
            bail!("{}: shard {i}/{n} given twice", d.display());
        }
    }
    if let Some(i) = seen.iter().position(|s| !s) {
        bail!("shard {i}/{n} is missing: merge needs every shard");
    }
    let task = reopen(first)?;
    in_staging(out, force, |stage| -> Result<ResultsFile> {
        let mut units = Vec::new();
        for (r, d) in runs.iter().zip(dirs) {
            for key in &r.units {
                let (entry, fold) = key.rsplit_once('/').expect("written as entry/fold-k");
                let to = stage.join("units").join(entry).join(format!("{fold}.json"));
                std::fs::create_dir_all(to.parent().expect("has parent"))?;
                let from = d.join("units").join(entry).join(format!("{fold}.json"));
                std::fs::copy(&from, &to).with_context(|| format!("copying {}", from.display()))?;
                units.push(key.clone());
            }
        }
        units.sort();
        let run_file = RunFile {
            shard: None,
            units,
            ..first.clone()
        };
        write_json(&stage.join("run.json"), &run_file)?;
        let prepared = prepare(&task)?;
        let truths = truths(&task, &prepared);
        finalize(&task, &truths, stage)
    })
}
