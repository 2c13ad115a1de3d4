//! The blend preset end to end (`cnn-multirocket-hydra`): both members fitted on the
//! training partitions, the weights on the validation partitions, reported in the notes
//! with a cross-fitted validation accuracy; the saved fold models reload; without
//! validation partitions it is a clear error.

use terrabench_e2e::path_str as s;
use terrabench_e2e::{terrabench, terrabench_ok, tiny_partition};

#[test]
fn blend_bench_on_tiny_reports_its_weights_and_reloads() {
    let tmp = tempfile::tempdir().unwrap();
    let (ds, split) = tiny_partition(tmp.path(), "0.5");
    let (ds, split) = (s(&ds), s(&split));
    let models = tmp.path().join("models");
    let common = [
        "bench",
        &ds,
        "--split",
        &split,
        "--model",
        "cnn-multirocket-hydra",
        "--window-s",
        "1",
        "--stride-s",
        "0.1",
        "--max-epochs",
        "2",
    ];
    let models_arg = s(&models);
    let args = [&common[..], &["--save-models", &models_arg, "--json"]].concat();
    let r: serde_json::Value = serde_json::from_str(&terrabench_ok(&args)).unwrap();
    let e = &r["entries"][0];
    assert_eq!(e["model"], "cnn-multirocket-hydra");
    let val = e["validation_accuracy"].as_array().unwrap();
    assert_eq!(val.len(), 2);
    assert!(
        val.iter()
            .all(|v| v.as_f64().is_some_and(|a| (0.0..=1.0).contains(&a))),
        "{val:?}"
    );
    let notes = e["notes"].to_string() + &r["notes"].to_string();
    assert!(notes.contains("weights a = "), "{notes}");
    assert!(
        notes.contains("cross-fitted validation accuracy"),
        "{notes}"
    );
    let saved = models.join("cnn-multirocket-hydra").join("fold-0.json");
    let m = terrabench_models::load_model(&std::fs::read(saved).unwrap()).unwrap();
    assert_eq!(m.name(), "cnn-multirocket-hydra");
    // Its weights are fitted on validation: a split without validation partitions is refused.
    let noval = tmp.path().join("noval");
    std::fs::create_dir(&noval).unwrap();
    let (ds2, split2) = tiny_partition(&noval, "0");
    let (ds2, split2) = (s(&ds2), s(&split2));
    let args = [&["bench", &ds2, "--split", &split2][..], &common[4..]].concat();
    let out = terrabench(&args);
    assert_ne!(out.code, Some(0));
    assert!(out.stderr.contains("validation"), "{}", out.stderr);
}
