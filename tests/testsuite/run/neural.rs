//! Neural presets end to end: the CNN trains deterministically on the synthetic `tiny`
//! preset, `bench` runs neural presets on real and synthetic data, and bad input (a window
//! shorter than a spectrogram frame, a split without validation partitions) is a clear
//! error.

use std::path::Path;

use terrabench::featurize::Featurizer;
use terrabench_dataset::splits::SplitFile;
use terrabench_dataset::windows::{Balancing, WindowPlan, WindowSpec};
use terrabench_dataset::Dataset;
use terrabench_e2e::path_str as s;
use terrabench_e2e::{fetch_vulpi, terrabench, terrabench_ok, tiny_partition};
use terrabench_models::presets::{Overrides, Preset};
use terrabench_models::FeatureMatrix;

/// synth tiny → convert → split (partition 2 s, 2 folds, `val` validation fraction).
fn tiny(dir: &Path, val: &str) -> (String, String) {
    let (ds, split) = tiny_partition(dir, val);
    (s(&ds), s(&split))
}

/// Trains `cnn-paper001` on fold 0 of the tiny split and predicts its test windows.
fn train_and_predict(ds: &Dataset, split: &SplitFile) -> Vec<f32> {
    let spec = WindowSpec::from_seconds(1.0, 0.25, Balancing::None);
    let fold = &split.folds[0];
    let plan = WindowPlan::new(ds, &spec, &fold.train).unwrap();
    let kind = Preset::CnnPaper001.features();
    let mut f = Featurizer::new(kind, ds, plan.length_ns).unwrap();
    let mut side = |segs| {
        let set = plan.extract(ds, segs, f.sensors()).unwrap();
        let y: Vec<u16> = set.windows.iter().map(|w| w.class).collect();
        (f.matrix(&set).unwrap(), y)
    };
    let (xt, yt): (FeatureMatrix, _) = side(&fold.train);
    let (xv, yv) = side(&fold.validation);
    let (xs, _) = side(&fold.test);
    assert!(xv.rows() > 0 && xs.rows() > 0);
    let overrides = Overrides {
        max_epochs: Some(4),
        ..Overrides::default()
    };
    let mut m = Preset::CnnPaper001.build(f.blocks(), &overrides).unwrap();
    m.fit(&xt, &yt, ds.manifest.classes.len(), Some((&xv, &yv)))
        .unwrap();
    m.predict_proba(&xs).unwrap().into_vec()
}

#[test]
fn cnn_twice_with_the_same_seed_gives_identical_predictions() {
    let tmp = tempfile::tempdir().unwrap();
    let (ds, split) = tiny(tmp.path(), "0.2");
    let ds = Dataset::open(Path::new(&ds)).unwrap();
    let split = SplitFile::read(Path::new(&split)).unwrap();
    let a = train_and_predict(&ds, &split);
    let b = train_and_predict(&ds, &split);
    assert!(!a.is_empty());
    // Bit for bit, not approximately.
    assert_eq!(
        a.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        b.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
}

#[test]
fn neural_bench_on_tiny_and_its_bad_input() {
    let tmp = tempfile::tempdir().unwrap();
    let (ds, split) = tiny(tmp.path(), "0.2");
    let out = terrabench_ok(&[
        "bench",
        &ds,
        "--split",
        &split,
        "--model",
        "cnn",
        "--window-s",
        "1",
        "--stride-s",
        "0.5",
        "--max-epochs",
        "2",
        "--json",
    ]);
    let r: serde_json::Value = serde_json::from_str(&out).unwrap();
    let e = &r["entries"][0];
    assert_eq!(e["model"], "cnn");
    assert_eq!(e["scores"]["folds"].as_array().unwrap().len(), 2);
    // Neural folds fit on training partitions only and stop early on the validation
    // partitions, whose accuracy every fold reports.
    let val = e["validation_accuracy"].as_array().unwrap();
    assert_eq!(val.len(), 2);
    assert!(val.iter().all(|v| v.as_f64().is_some()), "{val:?}");
    assert!(e["timing"]["latency"]["total_p50_ms"].as_f64().unwrap() > 0.0);
    assert_eq!(r["provenance"]["neural_backend"], "flex");
    saved_models_reload(tmp.path(), &ds, &split);
    bad_neural_input_is_a_clear_error(tmp.path(), &ds, &split);
}

/// `bench --save-models DIR`: the saved fold models reload and name their preset.
fn saved_models_reload(dir: &Path, ds: &str, split: &str) {
    let models = dir.join("models");
    terrabench_ok(&[
        "bench",
        ds,
        "--split",
        split,
        "--model",
        "lstm-paper001",
        "--window-s",
        "1",
        "--max-epochs",
        "1",
        "--save-models",
        &s(&models),
    ]);
    let saved = models.join("lstm-paper001").join("fold-0.json");
    let m = terrabench_models::load_model(&std::fs::read(saved).unwrap()).unwrap();
    assert_eq!(m.name(), "lstm-paper001");
    assert!(models.join("checkpoints.json").is_file());
}

/// A window shorter than a spectrogram frame, a split without validation partitions and
/// an unknown preset are clear errors.
fn bad_neural_input_is_a_clear_error(dir: &Path, ds: &str, split: &str) {
    let bench = |split: &str, model: &str, extra: &[&str]| {
        let args = [
            &["bench", ds, "--split", split, "--model", model][..],
            extra,
        ]
        .concat();
        let e = terrabench(&args);
        assert_ne!(e.code, Some(0), "{args:?} succeeded");
        e.stderr
    };
    // Shorter than one 0.4-s spectrogram frame.
    let err = bench(split, "cnn-paper001", &["--window-s", "0.3"]);
    assert!(err.contains("shorter than one frame"), "{err}");
    // No validation partitions: neural presets refuse to train without early stopping.
    let noval = dir.join("noval");
    std::fs::create_dir(&noval).unwrap();
    let (_, split0) = tiny(&noval, "0");
    let one_epoch = ["--window-s", "1", "--max-epochs", "1"];
    let err = bench(&split0, "lstm-paper001", &one_epoch);
    assert!(err.contains("validation set is empty"), "{err}");
    // An unknown preset lists the valid ones.
    let err = bench(split, "nope", &[]);
    assert!(err.contains("cnn-paper001"), "{err}");
}

#[test]
fn cnn_on_vulpi_learns_in_three_epochs() {
    let tmp = tempfile::tempdir().unwrap();
    let ds = tmp.path().join("vulpi");
    if fetch_vulpi(&ds).is_none() {
        return;
    }
    let split = tmp.path().join("split.json");
    terrabench_ok(&["split", &s(&ds), "--seed", "21", "--out", &s(&split)]);
    let out = terrabench_ok(&[
        "bench",
        &s(&ds),
        "--split",
        &s(&split),
        "--model",
        "cnn-paper001",
        "--max-epochs",
        "3",
        "--latency-windows",
        "50",
        "--json",
    ]);
    let r: serde_json::Value = serde_json::from_str(&out).unwrap();
    // 91.5 % after 3 epochs when measured; far above chance (25 %).
    let acc = r["entries"][0]["scores"]["pooled"]["accuracy"]
        .as_f64()
        .unwrap();
    assert!(acc > 0.8, "{out}");
}
