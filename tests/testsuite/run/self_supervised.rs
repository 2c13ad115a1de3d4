//! Paper 000's self-supervised visual track end to end on the synthetic data (IMU, wheels
//! and macro images aligned): `svm-paper000` clusters the proprioceptive windows, learns
//! the images from the cluster labels and is scored against the truth beside the same SVM
//! trained on the true labels (`svm-paper000-labels`) and the clusters alone (the entry's
//! variant). Vulpi's refusal (no images) is in `bench_classical.rs`.

use serde_json::Value;
use terrabench_e2e::{flag_bench, strs, terrabench_ok, tiny_partition};

/// The flag form's one entry (1-s windows, `--json`).
fn entry(ds: &std::path::Path, split: &std::path::Path, model: &str) -> Value {
    let args = flag_bench(ds, split, model, &["--json"]);
    let r: Value = serde_json::from_str(&terrabench_ok(&strs(&args))).expect("results.json");
    r["entries"][0].clone()
}

#[test]
fn images_learned_from_clusters_beat_chance_and_trail_the_true_labels() {
    let tmp = tempfile::tempdir().unwrap();
    let (ds, split) = tiny_partition(tmp.path(), "0");
    let ss = entry(&ds, &split, "svm-paper000");
    let acc = ss["scores"]["pooled"]["accuracy"].as_f64().unwrap();
    // 3 balanced classes: chance is 1/3.
    assert!(acc > 0.5, "self-supervised accuracy {acc}");
    let variant = &ss["variants"][0];
    assert_eq!(variant["name"], "proprioceptive clusters", "{variant}");
    let notes = ss["notes"].to_string();
    assert!(
        notes.contains("trained on the cluster labels of"),
        "{notes}"
    );
    assert!(notes.contains("grid search over 15"), "{notes}");
    // Deterministic: the same predictions again.
    assert_eq!(
        entry(&ds, &split, "svm-paper000")["predictions_sha256"],
        ss["predictions_sha256"]
    );
    let upper = entry(&ds, &split, "svm-paper000-labels");
    let bound = upper["scores"]["pooled"]["accuracy"].as_f64().unwrap();
    assert!(
        bound > 0.6 && bound + 1e-9 >= acc,
        "upper bound {bound} vs {acc}"
    );
}
