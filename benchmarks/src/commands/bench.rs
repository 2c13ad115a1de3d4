//! `terrabench bench DATASET --split SPLIT --model PRESET`: one model preset over every
//! fold of a split file (flag form; the task-file runner builds on it).
//!
//! Windows are cut once from every segment of the split (each segment is in exactly one
//! test fold), features computed once per window, and each fold gathers its train /
//! validation / test rows by segment, so no window crosses a segment and no feature is
//! computed twice. Normalization happens inside the models, on training rows only.

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use rayon::prelude::*;
use serde::Serialize;
use terrabench_dataset::splits::SplitFile;
use terrabench_dataset::windows::Balancing;
use terrabench_dataset::Dataset;
use terrabench_leaderboards::results::Latency;
use terrabench_models::presets::{build, is_neural, preset_features, Overrides};

use crate::cli::{BalancingArg, BenchArgs};
use crate::featurize::Featurizer;
use crate::runner::latency::measure_latency;
use crate::runner::{
    run_fold, uses_validation, variant_scores, FoldInputs, FoldOutput, FoldVariants, ModelSource,
    Prepared,
};
use terrabench_leaderboards::scoring::{score, Metrics};

/// Paper 001's best moving window MW (s).
pub const DEFAULT_WINDOW_S: f64 = 1.7;

/// Paper 001's stride ST (s).
pub const DEFAULT_STRIDE_S: f64 = 0.1;

/// Results of one fold.
#[derive(Debug, Serialize)]
struct FoldResult {
    index: usize,
    /// Windows the model was fitted on (train, plus validation for models that select
    /// nothing on it).
    train_windows: usize,
    validation_windows: usize,
    test_windows: usize,
    accuracy: f64,
    validation_accuracy: Option<f64>,
    fit_s: f64,
    predict_s: f64,
    notes: Vec<String>,
}

/// Wall-clock phases of the run (seconds).
#[derive(Debug, Serialize)]
struct Timing {
    load_s: f64,
    windows_and_features_s: f64,
    folds_s: f64,
    total_s: f64,
    threads: usize,
    /// burn backend the neural presets ran on (`flex` unless `TERRABENCH_BACKEND` picks
    /// another compiled-in one); absent for classical presets.
    #[serde(skip_serializing_if = "Option::is_none")]
    neural_backend: Option<&'static str>,
}

/// What `bench --json` prints.
#[derive(Debug, Serialize)]
struct Report {
    model: String,
    dataset: String,
    dataset_content_hash: String,
    split_hash: String,
    protocol: String,
    window_s: f64,
    stride_s: f64,
    balancing: Balancing,
    class_stride_s: Vec<f64>,
    features: usize,
    pooled_accuracy: f64,
    fold_accuracy_mean: f64,
    fold_accuracy_std: f64,
    folds: Vec<FoldResult>,
    pooled: Metrics,
    /// A composite model's parts scored on the same test windows (fusion ablation).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    variants: Vec<VariantResult>,
    model_size_bytes: usize,
    latency: Latency,
    timing: Timing,
}

/// One named variant of a composite model (a modality subset of a fusion model).
#[derive(Debug, Serialize)]
struct VariantResult {
    name: String,
    pooled_accuracy: f64,
    macro_f1: f64,
    fold_accuracy: Vec<f64>,
}

/// (truth, decision) pairs.
type Pairs = Vec<(u16, Option<u16>)>;

/// Paper 000's clustering presets are scored without folds (see `bench_unsupervised`).
pub(crate) fn is_unsupervised(preset: &str) -> bool {
    matches!(preset, "fmm-paper000" | "hmm-paper000")
}

/// The flag form's split and model, checked present.
pub(crate) struct Flags<'a> {
    pub(crate) args: &'a BenchArgs,
    pub(crate) split: &'a Path,
    pub(crate) model: &'a str,
}

/// The stride policy a `--balancing` flag names.
pub(crate) fn balancing_of(arg: BalancingArg) -> Balancing {
    match arg {
        BalancingArg::PerClass => Balancing::PerClass,
        BalancingArg::None => Balancing::None,
    }
}

/// Runs `bench`: a task file, or the flag form (an ad-hoc task of one model).
pub fn run(args: &BenchArgs, out: &mut dyn Write) -> Result<()> {
    if is_task_file(&args.dataset) {
        if args.split.is_some() || args.model.is_some() {
            bail!(
                "{} is a task file: its [split] and [[models]] say what runs; drop --split / --model",
                args.dataset.display()
            );
        }
        return super::run_task::run(args, out);
    }
    let (Some(split), Some(model)) = (args.split.as_deref(), args.model.as_deref()) else {
        bail!(
            "bench DATASET needs --split SPLIT and --model PRESET (or give a task file: bench TASK.toml)"
        );
    };
    let flags = Flags { args, split, model };
    if args.out.is_some() || args.shard.is_some() {
        return super::run_task::run_flags(&flags, out);
    }
    if is_unsupervised(model) {
        return super::bench_unsupervised::run(&flags, out);
    }
    run_flags(&flags, out)
}

/// Whether the `bench` target is a task file rather than a dataset folder.
pub(crate) fn is_task_file(path: &Path) -> bool {
    path.extension().is_some_and(|e| e == "toml")
}

fn run_flags(flags: &Flags, out: &mut dyn Write) -> Result<()> {
    let args = flags.args;
    let started = Instant::now();
    let kind = preset_features(flags.model)?;
    let overrides = Overrides {
        max_epochs: args.max_epochs,
        seed: args.seed,
        learning_rate: args.learning_rate,
    };
    let window_s = args.window_s.unwrap_or(DEFAULT_WINDOW_S);
    let stride_s = args.stride_s.unwrap_or(DEFAULT_STRIDE_S);
    let ds = Dataset::open(&args.dataset)?;
    let split = SplitFile::read(flags.split)?;
    split.check_dataset(&ds.manifest, flags.split)?;
    let classes = &ds.manifest.classes;
    let load_s = started.elapsed().as_secs_f64();

    // Windows and features of every segment, once.
    let t = Instant::now();
    let balancing = balancing_of(args.balancing);
    let sensors: Vec<_> = ds.manifest.sensors.iter().map(|s| s.kind).collect();
    let prepared = Prepared::new(&ds, &split, &sensors, window_s, stride_s, balancing)?;
    let plan = &prepared.plan;
    let set = &prepared.set;
    let mut featurizer = Featurizer::new(kind, &ds, plan.length_ns)?;
    let x_all = featurizer.matrix(set).context("computing features")?;
    // Fails early on a preset that does not suit the features (shape, block count).
    build(flags.model, featurizer.blocks(), &overrides)?;
    let y_all: Vec<u16> = set.windows.iter().map(|w| w.class).collect();
    let windows_and_features_s = t.elapsed().as_secs_f64();

    // Folds: classical ones in parallel; neural ones one after the other (each fit uses
    // the backend's threads, and fits must not interleave their random draws, see
    // terrabench_models::neural::train).
    let t = Instant::now();
    let blocks = featurizer.blocks().to_vec();
    let inputs = FoldInputs {
        prepared: &prepared,
        x: &x_all,
        y: &y_all,
        blocks: &blocks,
        classes,
    };
    let source = ModelSource::preset(flags.model, &overrides)?;
    let one = |(pos, fold): (usize, &terrabench_dataset::splits::Fold)| {
        run_fold(&inputs, fold, pos, flags.model, &source)
    };
    let fold_runs: Vec<Result<FoldOutput>> = if is_neural(flags.model) {
        split.folds.iter().enumerate().map(one).collect()
    } else {
        split.folds.par_iter().enumerate().map(one).collect()
    };
    let mut folds = Vec::new();
    let mut pairs: Pairs = Vec::new();
    let mut models = Vec::new();
    let mut fold_variants: Vec<FoldVariants> = Vec::new();
    for r in fold_runs {
        let o = r?;
        let y_te: Vec<u16> = o.test_rows.iter().map(|&i| y_all[i]).collect();
        let correct = o
            .decisions
            .iter()
            .zip(&y_te)
            .filter(|(p, t)| **p == Some(**t))
            .count();
        folds.push(FoldResult {
            index: o.fold,
            train_windows: o.fit_windows,
            validation_windows: o.validation_windows,
            test_windows: y_te.len(),
            accuracy: correct as f64 / y_te.len().max(1) as f64,
            validation_accuracy: o.validation_accuracy,
            fit_s: o.fit_s,
            predict_s: o.predict_s,
            notes: o.notes,
        });
        pairs.extend(y_te.iter().copied().zip(o.decisions));
        fold_variants.push((y_te, o.variants));
        models.push(o.model);
    }
    let variants: Vec<VariantResult> = variant_scores(&fold_variants, classes)
        .into_iter()
        .map(|v| VariantResult {
            name: v.name,
            pooled_accuracy: v.pooled.accuracy,
            macro_f1: v.pooled.macro_f1,
            fold_accuracy: v.fold_accuracy,
        })
        .collect();
    let folds_s = t.elapsed().as_secs_f64();
    if let Some(dir) = &args.save_models {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        for (f, m) in folds.iter().zip(&models) {
            let path = dir.join(format!("fold-{}.json", f.index));
            let tmp = path.with_extension("partial");
            std::fs::write(&tmp, m.save()?)
                .and_then(|_| std::fs::rename(&tmp, &path))
                .with_context(|| format!("writing {}", path.display()))?;
        }
    }
    let truth: Vec<u16> = pairs.iter().map(|p| p.0).collect();
    let predicted: Vec<Option<u16>> = pairs.iter().map(|p| p.1).collect();
    let pooled = score(classes, &truth, &predicted);

    // Latency of fold 0's model, one window at a time, on one thread.
    let latency = measure_latency(
        &mut featurizer,
        set,
        models[0].as_ref(),
        args.latency_windows,
    )?;

    let accs: Vec<f64> = folds.iter().map(|f| f.accuracy).collect();
    let mean = accs.iter().sum::<f64>() / accs.len() as f64;
    let std = (accs.iter().map(|a| (a - mean).powi(2)).sum::<f64>()
        / (accs.len().max(2) - 1) as f64)
        .sqrt();
    let report = Report {
        model: flags.model.to_string(),
        dataset: format!("{} {}", ds.manifest.name, ds.manifest.version),
        dataset_content_hash: ds.manifest.content_hash.clone(),
        split_hash: split.split_hash.clone(),
        protocol: split.params.protocol.name().into(),
        window_s,
        stride_s,
        balancing,
        class_stride_s: plan
            .class_stride_ns
            .iter()
            .map(|&s| s as f64 / 1e9)
            .collect(),
        features: featurizer.width(),
        pooled_accuracy: pooled.accuracy,
        fold_accuracy_mean: mean,
        fold_accuracy_std: std,
        folds,
        model_size_bytes: models[0].size_bytes(),
        pooled,
        variants,
        latency,
        timing: Timing {
            load_s,
            windows_and_features_s,
            folds_s,
            total_s: started.elapsed().as_secs_f64(),
            threads: rayon::current_num_threads(),
            neural_backend: is_neural(flags.model)
                .then(terrabench_models::neural::backend::backend_name),
        },
    };
    if args.json {
        return super::print_json(out, &report);
    }
    print_text(out, &report)
}

fn print_text(out: &mut dyn Write, r: &Report) -> Result<()> {
    writeln!(
        out,
        "{} on {} ({} split {}), MW {} s, stride {} s, balancing {:?}, {} features",
        r.model,
        r.dataset,
        r.protocol,
        &r.split_hash[..19],
        r.window_s,
        r.stride_s,
        r.balancing,
        r.features
    )?;
    let fitted_on = if uses_validation(&r.model) {
        "train only; val = early stopping"
    } else {
        "classical models fit on train + val"
    };
    writeln!(
        out,
        "  fold    fit   val  test  accuracy   (fit = windows fitted on: {fitted_on})"
    )?;
    for f in &r.folds {
        writeln!(
            out,
            "  {:>4} {:>6} {:>5} {:>5}  {:>7.2} %",
            f.index,
            f.train_windows,
            f.validation_windows,
            f.test_windows,
            100.0 * f.accuracy
        )?;
    }
    writeln!(
        out,
        "  pooled accuracy {:.2} %  (per fold {:.2} ± {:.2} %), macro-F1 {:.3}",
        100.0 * r.pooled_accuracy,
        100.0 * r.fold_accuracy_mean,
        100.0 * r.fold_accuracy_std,
        r.pooled.macro_f1
    )?;
    writeln!(
        out,
        "  {:<16} {:>9} {:>7} {:>6} {:>7}",
        "class", "precision", "recall", "F1", "support"
    )?;
    for c in &r.pooled.per_class {
        writeln!(
            out,
            "  {:<16} {:>9.3} {:>7.3} {:>6.3} {:>7}",
            c.class, c.precision, c.recall, c.f1, c.support
        )?;
    }
    if !r.variants.is_empty() {
        writeln!(
            out,
            "  {:<32} {:>9} {:>9}  per fold",
            "variant (same test windows)", "accuracy", "macro-F1"
        )?;
        for v in &r.variants {
            let folds: Vec<String> = v
                .fold_accuracy
                .iter()
                .map(|a| format!("{:.1}", 100.0 * a))
                .collect();
            writeln!(
                out,
                "  {:<32} {:>7.2} % {:>9.3}  {}",
                v.name,
                100.0 * v.pooled_accuracy,
                v.macro_f1,
                folds.join(" ")
            )?;
        }
    }
    if r.pooled.declined > 0 {
        writeln!(out, "  declined to classify: {} windows", r.pooled.declined)?;
    }
    let l = &r.latency;
    writeln!(
        out,
        "  latency per window (1 thread, batch 1): features p50 {:.4} ms, classify p50 {:.4} ms, total p50 {:.4} / p99 {:.4} ms; model {} bytes",
        l.features_p50_ms, l.classify_p50_ms, l.total_p50_ms, l.total_p99_ms, r.model_size_bytes
    )?;
    let t = &r.timing;
    writeln!(
        out,
        "  time: load {:.3} s, windows + features {:.3} s, folds {:.3} s, total {:.3} s ({} threads)",
        t.load_s, t.windows_and_features_s, t.folds_s, t.total_s, t.threads
    )?;
    Ok(())
}
