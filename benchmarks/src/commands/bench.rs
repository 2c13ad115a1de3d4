//! `terrabench bench DATASET --split SPLIT --model PRESET`: one model preset over every
//! fold of a split file (flag form; the task-file runner builds on it).
//!
//! Windows are cut once from every segment of the split (each segment is in exactly one
//! test fold), features computed once per window, and each fold gathers its train /
//! validation / test rows by segment, so no window crosses a segment and no feature is
//! computed twice. Normalization happens inside the models, on training rows only.

use std::collections::HashMap;
use std::io::Write;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use rayon::prelude::*;
use serde::Serialize;
use terrabench_dataset::splits::{Segment, SplitFile};
use terrabench_dataset::windows::{Balancing, WindowPlan, WindowSpec};
use terrabench_dataset::Dataset;
use terrabench_models::presets::{build, is_neural, preset_features, Overrides};
use terrabench_models::{Classifier, FeatureMatrix};

use crate::cli::{BalancingArg, BenchArgs};
use crate::featurize::Featurizer;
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

/// Per-window latency, single-threaded, batch 1 (milliseconds).
#[derive(Debug, Serialize)]
pub(crate) struct Latency {
    pub(crate) windows: usize,
    pub(crate) features_p50_ms: f64,
    pub(crate) features_p99_ms: f64,
    pub(crate) classify_p50_ms: f64,
    pub(crate) classify_p99_ms: f64,
    pub(crate) total_p50_ms: f64,
    pub(crate) total_p99_ms: f64,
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

/// A fold's result, its pairs, its variants' pairs and its fitted model.
type FoldRun = (FoldResult, Pairs, Vec<(String, Pairs)>, Box<dyn Classifier>);

/// Which side of a fold a segment is on.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Side {
    Train,
    Validation,
    Test,
}

/// Class ids of the classes present in a fold's training labels.
struct ClassMap {
    /// Global class id of each local id.
    global: Vec<u16>,
    /// Local id of each global class, if present.
    local: Vec<Option<u16>>,
}

impl ClassMap {
    fn new(labels: &[u16], n_classes: usize) -> ClassMap {
        let mut present = vec![false; n_classes];
        for &l in labels {
            present[l as usize] = true;
        }
        let global: Vec<u16> = (0..n_classes as u16)
            .filter(|&c| present[c as usize])
            .collect();
        let mut local = vec![None; n_classes];
        for (i, &g) in global.iter().enumerate() {
            local[g as usize] = Some(i as u16);
        }
        ClassMap { global, local }
    }

    fn len(&self) -> usize {
        self.global.len()
    }

    fn to_local(&self, labels: &[u16]) -> Vec<u16> {
        labels
            .iter()
            .map(|&l| self.local[l as usize].expect("training labels define the map"))
            .collect()
    }

    /// Rows whose class is known to the model, and their local labels.
    fn to_local_known(&self, labels: &[u16]) -> (Vec<usize>, Vec<u16>) {
        labels
            .iter()
            .enumerate()
            .filter_map(|(i, &l)| self.local[l as usize].map(|c| (i, c)))
            .unzip()
    }

    fn to_global(&self, pred: &[Option<u16>]) -> Vec<Option<u16>> {
        pred.iter()
            .map(|p| p.map(|c| self.global[c as usize]))
            .collect()
    }

    fn absent_notes(&self, classes: &[String]) -> Vec<String> {
        (0..classes.len())
            .filter(|&c| self.local[c].is_none())
            .map(|c| {
                format!(
                    "class {} has no training window in this fold: never predicted",
                    classes[c]
                )
            })
            .collect()
    }
}

/// Paper 000's clustering presets are scored without folds (see `bench_unsupervised`).
pub(crate) fn is_unsupervised(preset: &str) -> bool {
    matches!(preset, "fmm-paper000" | "hmm-paper000")
}

/// Whether a preset selects hyper-parameters or stops early on the validation
/// partitions: the neural ones do; the classical presets do not (PNN picks σ by
/// leave-one-partition-out).
fn uses_validation(preset: &str) -> bool {
    is_neural(preset)
}

fn rows_merged(a: &[usize], b: &[usize]) -> Vec<usize> {
    let mut v: Vec<usize> = a.iter().chain(b).copied().collect();
    v.sort_unstable();
    v
}

fn percentile_ms(sorted_ns: &[u64], q: f64) -> f64 {
    if sorted_ns.is_empty() {
        return 0.0;
    }
    let i = ((sorted_ns.len() - 1) as f64 * q).round() as usize;
    sorted_ns[i] as f64 / 1e6
}

/// Runs `bench`.
pub fn run(args: &BenchArgs, out: &mut dyn Write) -> Result<()> {
    if is_unsupervised(&args.model) {
        return super::bench_unsupervised::run(args, out);
    }
    let started = Instant::now();
    let kind = preset_features(&args.model)?;
    let overrides = Overrides {
        max_epochs: args.max_epochs,
        seed: args.seed,
        learning_rate: args.learning_rate,
    };
    let window_s = args.window_s.unwrap_or(DEFAULT_WINDOW_S);
    let stride_s = args.stride_s.unwrap_or(DEFAULT_STRIDE_S);
    let ds = Dataset::open(&args.dataset)?;
    let split = SplitFile::read(&args.split)?;
    split.check_dataset(&ds.manifest, &args.split)?;
    let classes = &ds.manifest.classes;
    let load_s = started.elapsed().as_secs_f64();

    // Windows and features of every segment, once.
    let t = Instant::now();
    let balancing = match args.balancing {
        BalancingArg::PerClass => Balancing::PerClass,
        BalancingArg::None => Balancing::None,
    };
    let every: Vec<Segment> = split.segments();
    let plan = WindowPlan::new(
        &ds,
        &WindowSpec::from_seconds(window_s, stride_s, balancing),
        &every,
    )?;
    let mut featurizer = Featurizer::new(kind, &ds, plan.length_ns)?;
    let set = plan.extract(&ds, &every, featurizer.sensors())?;
    if set.is_empty() {
        bail!("no window of {window_s} s fits in the split's segments");
    }
    let x_all = featurizer.matrix(&set).context("computing features")?;
    // Fails early on a preset that does not suit the features (shape, block count).
    build(&args.model, featurizer.blocks(), &overrides)?;
    let y_all: Vec<u16> = set.windows.iter().map(|w| w.class).collect();
    let windows_and_features_s = t.elapsed().as_secs_f64();

    // Folds: classical ones in parallel; neural ones one after the other (each fit uses
    // the backend's threads, and fits must not interleave their random draws, see
    // terrabench_models::neural::train).
    let t = Instant::now();
    let index: HashMap<&Segment, usize> = every.iter().enumerate().map(|(i, s)| (s, i)).collect();
    let blocks = featurizer.blocks().to_vec();
    let run_fold = |fold: &terrabench_dataset::splits::Fold| -> Result<FoldRun> {
        let mut side = vec![Side::Train; every.len()];
        for (list, s) in [
            (&fold.validation, Side::Validation),
            (&fold.test, Side::Test),
        ] {
            for seg in list {
                side[index[seg]] = s;
            }
        }
        let rows = |s: Side| -> Vec<usize> {
            (0..set.len())
                .filter(|&i| side[set.windows[i].segment as usize] == s)
                .collect()
        };
        let (mut tr, va, te) = (rows(Side::Train), rows(Side::Validation), rows(Side::Test));
        // Classical models select nothing on validation data: they train on the whole
        // training side (train + validation partitions), as the paper's protocol does.
        if !uses_validation(&args.model) {
            tr = rows_merged(&tr, &va);
        }
        let labels = |r: &[usize]| r.iter().map(|&i| y_all[i]).collect::<Vec<u16>>();
        let (x_tr, y_tr) = (x_all.select_rows(&tr), labels(&tr));
        let groups: Vec<u32> = tr.iter().map(|&i| set.windows[i].segment).collect();
        let (x_va, y_va) = (x_all.select_rows(&va), labels(&va));
        let (x_te, y_te) = (x_all.select_rows(&te), labels(&te));
        // A class with no training window (grouped protocol, a class with fewer
        // recordings than folds) cannot be learned: the model is fitted on the classes
        // present and never predicts the absent one, which is noted in the results.
        let map = ClassMap::new(&y_tr, classes.len());
        let mut notes = map.absent_notes(classes);
        let y_tr_local = map.to_local(&y_tr);
        let y_va_local = map.to_local_known(&y_va);
        let x_va_known = x_va.select_rows(&y_va_local.0);
        let mut model = build(&args.model, &blocks, &overrides)?;
        let bar = is_neural(&args.model).then(|| {
            let (bar, observer) = crate::progress::epoch_bar(format!("fold {}", fold.index));
            model.observe(observer);
            bar
        });
        let t_fit = Instant::now();
        let validation = (!y_va_local.0.is_empty()).then_some((&x_va_known, &y_va_local.1[..]));
        let report = model
            .fit_grouped(&x_tr, &y_tr_local, &groups, map.len(), validation)
            .with_context(|| format!("fold {}: fitting {}", fold.index, args.model))?;
        if let Some(bar) = bar {
            bar.finish_and_clear();
        }
        let fit_s = t_fit.elapsed().as_secs_f64();
        let t_pred = Instant::now();
        let pred = model
            .predict(&x_te)
            .with_context(|| format!("fold {}: predicting", fold.index))?;
        let pred = map.to_global(&pred);
        let predict_s = t_pred.elapsed().as_secs_f64();
        let variants = model
            .variants(&x_te)?
            .into_iter()
            .map(|(name, p)| {
                let pred = map.to_global(&p.argmax_rows());
                (name, y_te.iter().copied().zip(pred).collect())
            })
            .collect();
        notes.extend(report.notes);
        let correct = pred
            .iter()
            .zip(&y_te)
            .filter(|(p, t)| **p == Some(**t))
            .count();
        let result = FoldResult {
            index: fold.index,
            train_windows: tr.len(),
            validation_windows: va.len(),
            test_windows: te.len(),
            accuracy: correct as f64 / te.len().max(1) as f64,
            validation_accuracy: report.validation_accuracy,
            fit_s,
            predict_s,
            notes,
        };
        Ok((
            result,
            y_te.into_iter().zip(pred).collect(),
            variants,
            model,
        ))
    };
    let fold_runs: Vec<Result<FoldRun>> = if is_neural(&args.model) {
        split.folds.iter().map(run_fold).collect()
    } else {
        split.folds.par_iter().map(run_fold).collect()
    };
    let mut folds = Vec::new();
    let mut pairs = Vec::new();
    let mut models = Vec::new();
    let mut variant_pairs: Vec<(String, Pairs, Vec<f64>)> = Vec::new();
    for r in fold_runs {
        let (f, p, v, m) = r?;
        folds.push(f);
        pairs.extend(p);
        models.push(m);
        for (name, vp) in v {
            let acc =
                vp.iter().filter(|(t, p)| *p == Some(*t)).count() as f64 / vp.len().max(1) as f64;
            match variant_pairs.iter_mut().find(|e| e.0 == name) {
                Some(e) => {
                    e.1.extend(vp);
                    e.2.push(acc);
                }
                None => variant_pairs.push((name, vp, vec![acc])),
            }
        }
    }
    let variants: Vec<VariantResult> = variant_pairs
        .into_iter()
        .map(|(name, vp, fold_accuracy)| {
            let truth: Vec<u16> = vp.iter().map(|p| p.0).collect();
            let pred: Vec<Option<u16>> = vp.iter().map(|p| p.1).collect();
            let m = score(classes, &truth, &pred);
            VariantResult {
                name,
                pooled_accuracy: m.accuracy,
                macro_f1: m.macro_f1,
                fold_accuracy,
            }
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
    let latency = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()?
        .install(|| {
            measure_latency(
                &mut featurizer,
                &set,
                models[0].as_ref(),
                args.latency_windows,
            )
        })?;

    let accs: Vec<f64> = folds.iter().map(|f| f.accuracy).collect();
    let mean = accs.iter().sum::<f64>() / accs.len() as f64;
    let std = (accs.iter().map(|a| (a - mean).powi(2)).sum::<f64>()
        / (accs.len().max(2) - 1) as f64)
        .sqrt();
    let report = Report {
        model: args.model.clone(),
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
            neural_backend: is_neural(&args.model)
                .then(terrabench_models::neural::backend::backend_name),
        },
    };
    if args.json {
        return super::print_json(out, &report);
    }
    print_text(out, &report)
}

pub(crate) fn measure_latency(
    featurizer: &mut Featurizer,
    set: &terrabench_dataset::windows::WindowSet,
    model: &dyn Classifier,
    n: usize,
) -> Result<Latency> {
    let n = n.min(set.len());
    let step = (set.len() / n.max(1)).max(1);
    let mut row = vec![0.0f32; featurizer.width()];
    let (mut feat_ns, mut cls_ns, mut total_ns) = (
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    );
    for i in (0..set.len()).step_by(step).take(n) {
        let t0 = Instant::now();
        featurizer.extract_into(set, i, &mut row)?;
        let t1 = Instant::now();
        let x = FeatureMatrix::new(1, row.len(), row.clone())?;
        std::hint::black_box(model.predict_proba(&x)?);
        let t2 = Instant::now();
        feat_ns.push((t1 - t0).as_nanos() as u64);
        cls_ns.push((t2 - t1).as_nanos() as u64);
        total_ns.push((t2 - t0).as_nanos() as u64);
    }
    for v in [&mut feat_ns, &mut cls_ns, &mut total_ns] {
        v.sort_unstable();
    }
    Ok(Latency {
        windows: total_ns.len(),
        features_p50_ms: percentile_ms(&feat_ns, 0.5),
        features_p99_ms: percentile_ms(&feat_ns, 0.99),
        classify_p50_ms: percentile_ms(&cls_ns, 0.5),
        classify_p99_ms: percentile_ms(&cls_ns, 0.99),
        total_p50_ms: percentile_ms(&total_ns, 0.5),
        total_p99_ms: percentile_ms(&total_ns, 0.99),
    })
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
