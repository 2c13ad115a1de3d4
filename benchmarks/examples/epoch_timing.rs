//! Seconds per training epoch of a neural preset, on fold 0 of a split file, with the
//! windows and features dumped for a PyTorch re-implementation
//! (`benchmarks/scripts/torch_epoch_compare.py`, docs/performance.md "Neural training
//! speed").
//!
//! ```text
//! cargo run --release -p terrabench --example epoch_timing -- DATASET SPLIT \
//!     [--model cnn-paper001|lstm-paper001] [--epochs N] [--dump DIR] [--latency N]
//! ```
//!
//! Windows are cut as `terrabench bench` cuts them (MW 1.7 s, stride 0.1 s, per-class
//! balancing computed over every segment of the split; fold 0's training side is every
//! segment in neither its validation nor its test partitions), features come from the
//! preset's [`Featurizer`], and the model is the preset's network trained for exactly N
//! epochs (patience and plateau patience set to N so neither early stopping nor a learning
//! rate drop intervenes). The burn backend is the one `TERRABENCH_BACKEND` selects.
//!
//! `--dump DIR` writes `x_train.npy`, `y_train.npy`, `x_val.npy`, `y_val.npy` (float32 rows
//! of the flat feature layout, uint16 labels) and `meta.json` (row shape, classes, options).
//! Prints one JSON object on stdout.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::Parser;
use terrabench::featurize::Featurizer;
use terrabench::task::{DEFAULT_STRIDE_S, DEFAULT_WINDOW_S};
use terrabench_dataset::splits::{Fold, Segment, SplitFile};
use terrabench_dataset::windows::{Balancing, WindowPlan, WindowSet, WindowSpec};
use terrabench_dataset::Dataset;
use terrabench_models::neural::{
    backend, EpochReport, NeuralClassifier, NeuralConfig, Observer, TrainConfig,
};
use terrabench_models::presets::{Overrides, Preset};
use terrabench_models::{ClassMap, Classifier, FeatureMatrix, FitReport};

#[derive(Parser)]
struct Args {
    /// Converted dataset directory.
    dataset: PathBuf,
    /// Split file (`terrabench split`).
    split: PathBuf,
    /// Neural preset: cnn-paper001 or lstm-paper001.
    #[arg(long, default_value = "cnn-paper001")]
    model: String,
    /// Epochs to train (no early stop).
    #[arg(long, default_value_t = 10)]
    epochs: usize,
    /// Directory to write the windows' features and labels to (.npy + meta.json).
    #[arg(long)]
    dump: Option<PathBuf>,
    /// Single-window inference latency: number of predictions timed (0 = skip).
    #[arg(long, default_value_t = 200)]
    latency: usize,
}

/// The preset's network and standardisation, trained with paper 001's options and
/// patience = plateau patience = `epochs` (so every epoch runs).
fn config(preset: Preset, input: &[usize], epochs: usize) -> Result<NeuralConfig> {
    let mut config = preset
        .neural_config(input)
        .with_context(|| format!("--model {preset} is not a single-network neural preset"))?;
    config.train = TrainConfig {
        max_epochs: epochs,
        patience: epochs,
        plateau_patience: epochs,
        ..TrainConfig::paper001()
    };
    Ok(config)
}

/// A minimal `.npy` (format 1.0) writer for C-ordered arrays.
fn write_npy(path: &Path, descr: &str, shape: &[usize], data: &[u8]) -> Result<()> {
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let shape_s = if dims.len() == 1 {
        format!("({},)", dims[0])
    } else {
        format!("({})", dims.join(", "))
    };
    let mut header =
        format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape_s}, }}");
    // magic (6) + version (2) + header length (2) + header, padded to 64 bytes with '\n'.
    let total = 10 + header.len() + 1;
    header.push_str(&" ".repeat((64 - total % 64) % 64));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + data.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(data);
    std::fs::write(path, out).with_context(|| format!("writing {}", path.display()))
}

fn f32_bytes(x: &[f32]) -> Vec<u8> {
    x.iter().flat_map(|v| v.to_le_bytes()).collect()
}

fn u16_bytes(y: &[u16]) -> Vec<u8> {
    y.iter().flat_map(|v| v.to_le_bytes()).collect()
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        0.0
    } else {
        v[v.len() / 2]
    }
}

/// As `bench`: strides are fixed over every segment of the split; `fold`'s training side
/// is every segment outside its validation and test partitions, in split order. Returns
/// the window plan, the training segments and the validation segments.
fn fold_windows(
    ds: &Dataset,
    split: &SplitFile,
    fold: &Fold,
) -> Result<(WindowPlan, Vec<Segment>, Vec<Segment>)> {
    let every: Vec<Segment> = split.segments();
    let plan = WindowPlan::new(
        ds,
        &WindowSpec::from_seconds(DEFAULT_WINDOW_S, DEFAULT_STRIDE_S, Balancing::PerClass),
        &every,
    )?;
    let held: HashSet<&Segment> = fold.validation.iter().chain(&fold.test).collect();
    let train: Vec<Segment> = every
        .iter()
        .filter(|s| !held.contains(s))
        .cloned()
        .collect();
    let val: Vec<Segment> = every
        .iter()
        .filter(|s| fold.validation.contains(s))
        .cloned()
        .collect();
    Ok((plan, train, val))
}

/// Local class ids (the classes present in training), as bench maps them: the map, the
/// training labels, the validation rows of known classes and their labels.
fn local_labels(
    train: &WindowSet,
    val: &WindowSet,
    classes: usize,
) -> (ClassMap, Vec<u16>, Vec<usize>, Vec<u16>) {
    let labels = |set: &WindowSet| set.windows.iter().map(|w| w.class).collect::<Vec<u16>>();
    let tr_labels = labels(train);
    let map = ClassMap::new(&tr_labels, classes);
    let y_tr = map.to_local(&tr_labels);
    let (va_rows, y_va) = map.to_local_known(&labels(val));
    (map, y_tr, va_rows, y_va)
}

/// Writes the training and validation rows and labels as `.npy` files into `dir`, with
/// `meta` as `meta.json`.
fn dump(
    dir: &Path,
    (x_tr, y_tr): (&FeatureMatrix, &[u16]),
    (x_va, y_va): (&FeatureMatrix, &[u16]),
    meta: &serde_json::Value,
) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    for (name, x, y) in [("train", x_tr, y_tr), ("val", x_va, y_va)] {
        write_npy(
            &dir.join(format!("x_{name}.npy")),
            "<f4",
            &[x.rows(), x.cols()],
            &f32_bytes(x.as_slice()),
        )?;
        write_npy(
            &dir.join(format!("y_{name}.npy")),
            "<u2",
            &[y.len()],
            &u16_bytes(y),
        )?;
    }
    std::fs::write(dir.join("meta.json"), serde_json::to_vec_pretty(meta)?)?;
    Ok(())
}

/// Fits `model` for exactly `epochs` epochs and returns its report and the seconds of each
/// epoch (validation pass included), from the epoch observer's stamps.
fn fit_timed(
    model: &mut NeuralClassifier,
    (x_tr, y_tr): (&FeatureMatrix, &[u16]),
    (x_va, y_va): (&FeatureMatrix, &[u16]),
    n_classes: usize,
    epochs: usize,
) -> Result<(FitReport, Vec<f64>)> {
    let stamps: Arc<Mutex<Vec<Instant>>> = Arc::new(Mutex::new(Vec::new()));
    let s = stamps.clone();
    let observer: Observer = Arc::new(move |_: &EpochReport| {
        s.lock().unwrap().push(Instant::now());
    });
    model.observe(observer);
    let started = Instant::now();
    let report = model.fit(x_tr, y_tr, n_classes, Some((x_va, y_va)))?;
    let stamps = stamps.lock().unwrap().clone();
    if report.iterations != epochs || stamps.len() != epochs {
        bail!("ran {} epochs, asked for {epochs}", report.iterations);
    }
    let mut epoch_s: Vec<f64> = Vec::with_capacity(stamps.len());
    let mut prev = started;
    for &t in &stamps {
        epoch_s.push((t - prev).as_secs_f64());
        prev = t;
    }
    Ok((report, epoch_s))
}

/// Single-window inference times (standardise + forward + softmax) in µs, `n` rows of
/// `x` one at a time.
fn latency_us(model: &NeuralClassifier, x: &FeatureMatrix, n: usize) -> Result<Vec<f64>> {
    let mut lat_us = Vec::with_capacity(n);
    for i in 0..n {
        let r = (i * 7919) % x.rows();
        let row = FeatureMatrix::new(1, x.cols(), x.row(r).to_vec())?;
        let t0 = Instant::now();
        std::hint::black_box(model.predict_proba(&row)?);
        lat_us.push(t0.elapsed().as_secs_f64() * 1e6);
    }
    Ok(lat_us)
}

fn main() -> Result<()> {
    let args = Args::parse();
    let preset: Preset = args.model.parse()?;
    let kind = preset.features();
    let ds = Dataset::open(&args.dataset)?;
    let split = SplitFile::read(&args.split)?;
    split.check_dataset(&ds.manifest, &args.split)?;
    let fold = split.folds.first().context("split file has no fold")?;

    let (plan, train_segs, val_segs) = fold_windows(&ds, &split, fold)?;
    let mut featurizer = Featurizer::new(kind, &ds, plan.length_ns)?;
    let t = Instant::now();
    let train_set = plan.extract(&ds, &train_segs, featurizer.sensors())?;
    let val_set = plan.extract(&ds, &val_segs, featurizer.sensors())?;
    if train_set.is_empty() || val_set.is_empty() {
        bail!("fold 0 has no training or no validation window");
    }
    let x_tr = featurizer.matrix(&train_set)?;
    let x_va = featurizer.matrix(&val_set)?;
    let features_s = t.elapsed().as_secs_f64();
    let blocks = featurizer.blocks().to_vec();
    // The preset must accept these features (as bench checks).
    preset.build(
        &blocks,
        &Overrides {
            max_epochs: Some(args.epochs),
            ..Overrides::default()
        },
    )?;

    let (map, y_tr, va_rows, y_va) = local_labels(&train_set, &val_set, ds.manifest.classes.len());
    let n_classes = map.len();
    let x_va = x_va.select_rows(&va_rows);
    let cfg = config(preset, &blocks[0], args.epochs)?;
    if let Some(dir) = &args.dump {
        let meta = serde_json::json!({
            "model": args.model,
            "input_shape": blocks[0],
            "n_classes": n_classes,
            "classes": map.globals().iter()
                .map(|&c| ds.manifest.classes[c as usize].clone()).collect::<Vec<_>>(),
            "window_s": DEFAULT_WINDOW_S,
            "stride_s": DEFAULT_STRIDE_S,
            "balancing": "per-class",
            "fold": fold.index,
            "train": cfg.train,
        });
        dump(dir, (&x_tr, &y_tr[..]), (&x_va, &y_va[..]), &meta)?;
    }

    let mut model = NeuralClassifier::new(cfg)?;
    let (report, mut epoch_s) = fit_timed(
        &mut model,
        (&x_tr, &y_tr[..]),
        (&x_va, &y_va[..]),
        n_classes,
        args.epochs,
    )?;
    let mut lat_us = latency_us(&model, &x_va, args.latency)?;
    let out = serde_json::json!({
        "framework": "burn",
        "backend": backend::backend_name(),
        "model": args.model,
        "epochs": args.epochs,
        "train_windows": x_tr.rows(),
        "validation_windows": x_va.rows(),
        "input_shape": blocks[0],
        "n_classes": n_classes,
        "features_s": features_s,
        "seconds_per_epoch": epoch_s.iter().sum::<f64>() / args.epochs as f64,
        "median_epoch_s": median(&mut epoch_s),
        "epoch_s": epoch_s,
        "fit_seconds": report.fit_seconds,
        "validation_accuracy_best": report.validation_accuracy,
        "latency_median_us": if lat_us.is_empty() { None } else { Some(median(&mut lat_us)) },
        "threads": std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
    });
    println!("{out}");
    Ok(())
}
