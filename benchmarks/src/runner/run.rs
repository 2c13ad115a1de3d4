//! The run matrix of a task: every entry (model × seed × window length) on every fold.
//!
//! A run directory holds `run.json`, one unit file per (entry, fold) ([`super::units`])
//! and, once every unit is present (an unsharded run, or `merge`), one prediction file
//! per entry and `results.json` ([`super::finalize`]), scored exactly as a board
//! re-scores them. Units depend only on the task and their own seed, so `--shard i/n`
//! runs + `merge` give the same predictions and the same `results.json` (timings aside)
//! as one run. Everything is written through a staging folder ([`terrabench_core::output`]):
//! a failed or killed run leaves nothing in place of `RUN_DIR`.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use terrabench_core::output::{Output, OutputKind};
use terrabench_leaderboards::results::{Latency, ResultsFile, RunTiming};
use terrabench_leaderboards::truth::Truth;
use terrabench_models::presets::FeatureKind;
use terrabench_models::FeatureMatrix;

use super::finalize::finalize;
use super::latency::measure_latency_of;
use super::resume::{verified_units, write_unit, CODE_VERSION};
use super::units::{config_hash, unit_key, write_json, RunFile, UnitFile, RUN_SCHEMA};
use super::{features, run_fold, FoldInputs, ModelSource, Prepared};
use crate::featurize::Featurizer;
use crate::task::{EntrySpec, Task};

/// How to run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// `(i, n)`: run only units `u` with `u % n == i`.
    pub shard: Option<(usize, usize)>,
    /// Windows timed one by one for the latency figures.
    pub latency_windows: usize,
    /// Replace an existing output directory (only a run directory).
    pub force: bool,
    /// Also write each unit's fitted model to `DIR/<entry>/fold-<k>.json`.
    pub save_models: Option<PathBuf>,
    /// Run only these entries (by name) of the task, e.g. to reproduce one board entry;
    /// `None` runs every entry.
    pub only: Option<Vec<String>>,
    /// Continue a killed (or finished) run into the same output: units whose files
    /// verify are kept, the rest run ([`super::resume`]).
    pub resume: bool,
}

/// The windows of every window length of `task`, cut once.
pub fn prepare(task: &Task) -> Result<Vec<(f64, Prepared)>> {
    let w = &task.file.windows;
    w.length_s
        .iter()
        .map(|&l| Prepared::new(task, l).map(|p| (l, p)))
        .collect()
}

/// The truth of every window length.
pub fn truths(task: &Task, prepared: &[(f64, Prepared)]) -> Vec<Truth> {
    prepared
        .iter()
        .map(|(w, p)| p.truth(&task.manifest, &task.benchmark.id, *w))
        .collect()
}

/// Runs `task` (or its shard) into `out`, its `[[models]]` being presets. Returns the
/// results when the run is whole.
pub fn run(task: &Task, out: &Path, opts: &RunOptions) -> Result<Option<ResultsFile>> {
    // Every entry must be a preset: checked before anything runs.
    for e in task.file.entries() {
        e.preset
            .require_preset()
            .with_context(|| format!("entry {}", e.name))?;
    }
    run_with(task, out, opts, &|e: &EntrySpec| {
        Ok(ModelSource::preset(
            e.preset.require_preset()?,
            &e.overrides,
        ))
    })
}

/// Like [`run`], with each entry's model made by `sources` (a model of one's own under
/// the entry's `preset` name; `benchmarks/examples/custom_classifier.rs`). The output is
/// claimed (locked, checked against the task's inputs) before any work, and the task is
/// audited before anything is fitted.
pub fn run_with(
    task: &Task,
    out: &Path,
    opts: &RunOptions,
    sources: &dyn for<'e> Fn(&'e EntrySpec) -> Result<ModelSource<'e>>,
) -> Result<Option<ResultsFile>> {
    let started = std::time::Instant::now();
    let (output, models) = claim_outputs(task, out, opts)?;
    let entries = chosen_entries(task, opts.only.as_deref())?;
    let units = shard_units(task, entries.len(), opts.shard)?;
    let prepared = prepare(task)?;
    let report = super::audit::audit(task, &prepared)?;
    for shared in &report.shared_content {
        eprintln!("warning: {shared}, on the same side of every fold (reported, not refused)");
    }
    let stage = output.stage();
    let done = match opts.resume {
        true => {
            let done = verified_units(task, &prepared, &entries, &units, stage, sources)?;
            eprintln!(
                "resuming {}: {} of {} units done and verified, {} to run",
                out.display(),
                done.len(),
                units.len(),
                units.len() - done.len()
            );
            done
        }
        false => Default::default(),
    };
    let bar = unit_bar((units.len() - done.len()) as u64);
    let matrix = Matrix {
        task,
        prepared: &prepared,
        opts,
        save_models: models.as_ref().map(|m| m.stage()),
        sources,
        bar: &bar,
        stage,
    };
    let todo: Vec<(usize, usize)> = units
        .iter()
        .copied()
        .filter(|u| !done.contains(u))
        .collect();
    matrix.run(&entries, &todo)?;
    bar.finish_and_clear();
    write_run_file(task, stage, &entries, &units, opts.shard)?;
    let results = match opts.shard {
        Some(_) => None,
        None => {
            let timing = RunTiming {
                total_s: started.elapsed().as_secs_f64(),
                peak_rss_bytes: crate::provenance::peak_rss_bytes(),
                max_memory_bytes: terrabench_core::budget::max_memory(),
            };
            let truths = truths(task, &prepared);
            Some(finalize(task, &entries, &truths, stage, Some(timing))?)
        }
    };
    if let Some(m) = models {
        write_checkpoint_index(task, m.stage(), &entries, &units)?;
        m.publish()?;
    }
    output.publish()?;
    Ok(results)
}

/// Claims the run directory `out` (adopting a killed run's staging folder with
/// `resume`) and the `--save-models` folder, before any work.
fn claim_outputs(task: &Task, out: &Path, opts: &RunOptions) -> Result<(Output, Option<Output>)> {
    let inputs = task.inputs();
    let output = if opts.resume {
        Output::resume(out, OutputKind::Run, &inputs)?
    } else {
        Output::begin(out, OutputKind::Run, &inputs, opts.force)?
    };
    let models = match &opts.save_models {
        Some(dir) => {
            let mut inputs = inputs.clone();
            inputs.push(out);
            Some(Output::begin(
                dir,
                OutputKind::Checkpoints,
                &inputs,
                opts.force,
            )?)
        }
        None => None,
    };
    Ok((output, models))
}

/// The task's entries, or only those named in `only`; none is an error.
fn chosen_entries(task: &Task, only: Option<&[String]>) -> Result<Vec<EntrySpec>> {
    let mut entries = task.file.entries();
    if let Some(only) = only {
        if let Some(missing) = only.iter().find(|n| !entries.iter().any(|e| &e.name == *n)) {
            bail!("the task has no entry {missing:?}");
        }
        entries.retain(|e| only.contains(&e.name));
    }
    if entries.is_empty() {
        bail!("the task has no [[models]]: nothing to run");
    }
    Ok(entries)
}

/// What every unit of a run shares.
struct Matrix<'r> {
    task: &'r Task,
    prepared: &'r [(f64, Prepared)],
    opts: &'r RunOptions,
    save_models: Option<&'r Path>,
    sources: &'r dyn for<'e> Fn(&'e EntrySpec) -> Result<ModelSource<'e>>,
    bar: &'r ProgressBar,
    /// Where each unit is written as soon as it is done ([`write_unit`]).
    stage: &'r Path,
}

impl Matrix<'_> {
    /// Runs `units` (entry, fold position) entry by entry and writes each into the
    /// staging folder as soon as it is done: a classical entry's folds (fitted in
    /// parallel) together, an iterative model's fold by fold. Consecutive entries with
    /// the same extractor and window length (two recurrent nets, two fusion rules, seeds
    /// of one model) share their features.
    fn run(&self, entries: &[EntrySpec], units: &[(usize, usize)]) -> Result<()> {
        let mut features: Option<Features> = None;
        for (e, spec) in entries.iter().enumerate() {
            let folds: Vec<usize> = units.iter().filter(|u| u.0 == e).map(|u| u.1).collect();
            if folds.is_empty() {
                continue;
            }
            self.bar.set_message(spec.name.clone());
            let p = &self.prepared[spec.window].1;
            let source = (self.sources)(spec)?;
            let reuse = features
                .as_ref()
                .is_some_and(|f| f.kind == source.features && f.window == spec.window);
            if !reuse {
                features = Some(Features::compute(self.task, p, spec, source.features)?);
            }
            let ctx = EntryRun {
                task: self.task,
                spec,
                source: &source,
                latency_windows: self.opts.latency_windows,
                save_models: self.save_models,
                bar: self.bar,
            };
            let f = features.as_mut().expect("computed above");
            let batches: Vec<Vec<usize>> = match source.iterative {
                true => folds.iter().map(|&k| vec![k]).collect(),
                false => vec![folds],
            };
            for batch in batches {
                for unit in ctx.run(f, &batch)? {
                    write_unit(self.stage, &unit)?;
                }
            }
        }
        Ok(())
    }
}

/// The (entry, fold position) units of the run matrix that shard `shard` runs; a shard
/// count above the number of units (some shards would be empty) is refused.
fn shard_units(
    task: &Task,
    entries: usize,
    shard: Option<(usize, usize)>,
) -> Result<Vec<(usize, usize)>> {
    let n_folds = task.split.folds.len();
    let total = entries * n_folds;
    if let Some((i, n)) = shard.filter(|&(_, n)| n > total) {
        bail!(
            "--shard {i}/{n}: the run has only {total} units (entries × folds), so shards \
             past {total} would be empty; use at most {total} shards"
        );
    }
    Ok((0..entries)
        .flat_map(|e| (0..n_folds).map(move |f| (e, f)))
        .enumerate()
        .filter(|(u, _)| shard.is_none_or(|(i, n)| u % n == i))
        .map(|(_, x)| x)
        .collect())
}

fn write_run_file(
    task: &Task,
    stage: &Path,
    entries: &[EntrySpec],
    units: &[(usize, usize)],
    shard: Option<(usize, usize)>,
) -> Result<()> {
    let run_file = RunFile {
        schema: RUN_SCHEMA.into(),
        benchmark_id: task.benchmark.id.clone(),
        task_path: task.path.clone(),
        task_toml: toml::to_string(&task.file)?,
        shard: shard.map(|(i, n)| [i, n]),
        units: units
            .iter()
            .map(|&(e, f)| unit_key(&entries[e].name, task.split.folds[f].index))
            .collect(),
    };
    write_json(&stage.join("run.json"), &run_file)
}

/// `checkpoints.json`: which benchmark the saved models were fitted for, and where each
/// unit's model is.
fn write_checkpoint_index(
    task: &Task,
    dir: &Path,
    entries: &[EntrySpec],
    units: &[(usize, usize)],
) -> Result<()> {
    let files: Vec<String> = units
        .iter()
        .map(|&(e, f)| {
            format!(
                "{}.json",
                unit_key(&entries[e].name, task.split.folds[f].index)
            )
        })
        .collect();
    let index = serde_json::json!({
        "schema": OutputKind::Checkpoints.marker_tag().1,
        "benchmark_id": task.benchmark.id,
        "models": files,
        "load_with": "terrabench_models::load_model",
    });
    write_json(&dir.join(OutputKind::Checkpoints.marker()), &index)
}

/// One extractor's features of one window length's windows, with the featurizer that
/// made them (reused for the latency measurement).
struct Features<'p> {
    kind: FeatureKind,
    window: usize,
    prepared: &'p Prepared,
    featurizer: Featurizer,
    x: FeatureMatrix,
}

impl<'p> Features<'p> {
    fn compute(task: &Task, p: &'p Prepared, spec: &EntrySpec, kind: FeatureKind) -> Result<Self> {
        let (featurizer, x) = features(task, p, kind)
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

/// What one entry's folds run with.
struct EntryRun<'r> {
    task: &'r Task,
    spec: &'r EntrySpec,
    source: &'r ModelSource<'r>,
    latency_windows: usize,
    save_models: Option<&'r Path>,
    bar: &'r ProgressBar,
}

impl EntryRun<'_> {
    /// Runs `folds` (positions in the split's fold list) of the entry on `features`.
    fn run(&self, features: &mut Features, folds: &[usize]) -> Result<Vec<UnitFile>> {
        let outputs = self.fit_folds(features, folds)?;
        let Features {
            prepared: p,
            featurizer,
            ..
        } = features;
        let mut units = Vec::new();
        for o in outputs {
            // Latency of fold 0's model, one window at a time, on one thread.
            let latency = if o.fold == self.task.split.folds[0].index {
                let m = o.model.as_ref();
                Some(measure_latency_of(
                    featurizer,
                    self.task,
                    p,
                    m,
                    self.latency_windows,
                )?)
            } else {
                None
            };
            if let Some(dir) = self.save_models {
                let path = dir.join(format!("{}.json", unit_key(&self.spec.name, o.fold)));
                std::fs::create_dir_all(path.parent().expect("has parent"))?;
                std::fs::write(&path, o.model.save()?)
                    .with_context(|| format!("writing {}", path.display()))?;
            }
            units.push(self.unit(o, latency));
        }
        Ok(units)
    }

    /// Fits and predicts every fold: classical folds in parallel; neural ones in turn
    /// (each fit uses the backend's threads, and fits must not interleave their random
    /// draws).
    fn fit_folds(&self, features: &Features, folds: &[usize]) -> Result<Vec<super::FoldOutput>> {
        let (task, spec, source) = (self.task, self.spec, self.source);
        let blocks = features.featurizer.blocks().to_vec();
        // Fails early on a model that does not suit the features (shape, block count).
        (source.make)(&blocks).with_context(|| format!("entry {}", spec.name))?;
        let y: Vec<u16> = features.prepared.windows.iter().map(|w| w.class).collect();
        let inputs = FoldInputs {
            prepared: features.prepared,
            x: &features.x,
            y: &y,
            blocks: &blocks,
            classes: &task.manifest.classes,
        };
        let one = |&f: &usize| {
            let fold = &task.split.folds[f];
            let out = run_fold(&inputs, fold, f, &spec.name, source)
                .with_context(|| format!("entry {}", spec.name));
            self.bar.inc(1);
            out
        };
        if source.iterative {
            folds.iter().map(one).collect()
        } else {
            folds.par_iter().map(one).collect()
        }
    }

    fn unit(&self, o: super::FoldOutput, latency: Option<Latency>) -> UnitFile {
        UnitFile {
            benchmark_id: self.task.benchmark.id.clone(),
            entry: self.spec.name.clone(),
            preset: self.spec.preset.clone(),
            window_s: self.spec.window_s,
            fold: o.fold,
            test_ids: o.test_rows.iter().map(|&r| r as u32).collect(),
            decisions: o.decisions,
            probabilities: o.probabilities,
            variants: o.variants,
            validation_accuracy: o.validation_accuracy,
            notes: o.notes,
            config_sha256: config_hash(o.model.as_ref()),
            overrides: Some((&self.spec.overrides).into()),
            model_size_bytes: o.model.size_bytes(),
            code_version: CODE_VERSION.into(),
            fit_s: o.fit_s,
            predict_s: o.predict_s,
            latency,
        }
    }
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
