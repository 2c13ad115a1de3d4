//! `terrabench bench` with the classical presets on the real Vulpi data (paper 001's
//! partition protocol and the grouped one; paper 000's unsupervised protocol), and its
//! bad-input errors.

use std::path::{Path, PathBuf};

use serde_json::Value;
use tempfile::TempDir;
use terrabench_e2e::{bench_json, fetch_vulpi, terrabench, terrabench_ok};

/// The Vulpi data converted into a new temporary folder, with its partition and grouped
/// split files.
struct Vulpi {
    tmp: TempDir,
    ds: PathBuf,
    partition: PathBuf,
    grouped: PathBuf,
}

impl Vulpi {
    /// Converts and splits the shared Vulpi data, or `None` when it is absent (skipped).
    fn convert() -> Option<Vulpi> {
        let tmp = tempfile::tempdir().unwrap();
        let ds = tmp.path().join("vulpi");
        fetch_vulpi(&ds)?;
        let (partition, grouped) = (
            tmp.path().join("partition.json"),
            tmp.path().join("grouped.json"),
        );
        for (protocol, out) in [("partition", &partition), ("grouped", &grouped)] {
            terrabench_ok(&[
                "split",
                ds.to_str()?,
                "--protocol",
                protocol,
                "--out",
                out.to_str()?,
            ]);
        }
        Some(Vulpi {
            tmp,
            ds,
            partition,
            grouped,
        })
    }
}

/// The pooled accuracy of a supervised entry of `bench --json`.
fn pooled_accuracy(entry: &Value) -> f64 {
    entry["scores"]["pooled"]["accuracy"].as_f64().unwrap()
}

/// `bench --json` of the flag form: results.json, whose one entry is returned for the
/// supervised presets (paper 000's clustering presets print their own report).
fn bench(ds: &Path, split: &Path, model: &str) -> Value {
    let mut r = bench_json(ds, split, model, &[]);
    match r.get_mut("entries") {
        Some(entries) => entries[0].take(),
        None => r,
    }
}

#[test]
fn svm_paper001_on_the_partition_split() {
    let Some(v) = Vulpi::convert() else {
        return;
    };
    let r = bench(&v.ds, &v.partition, "svm-paper001");
    let acc = pooled_accuracy(&r);
    // Measured 0.8447 (docs/results/vulpi-partition.md); paper 001's MATLAB code: 0.8333.
    assert!(
        acc >= 0.8333,
        "pooled accuracy {acc} below the MATLAB result"
    );
    let folds = r["scores"]["folds"].as_array().unwrap();
    assert_eq!(folds.len(), 5);
    let windows: u64 = folds.iter().map(|f| f["windows"].as_u64().unwrap()).sum();
    assert_eq!(
        windows,
        576 + 544 + 600 + 560,
        "every window tested exactly once"
    );
    assert_eq!(r["scores"]["pooled"]["windows"], windows);
    // The flag form reports the runner's confidence intervals (bootstrap over recordings).
    let ci = &r["scores"]["ci"];
    assert_eq!(ci["unit"], "recording");
    assert!(ci["accuracy"]["lo"].as_f64().unwrap() <= acc);
    assert!(ci["accuracy"]["hi"].as_f64().unwrap() >= acc);
    // Same inputs, same results (timings aside).
    let again = bench(&v.ds, &v.partition, "svm-paper001");
    assert_eq!(r["scores"], again["scores"]);
}

#[test]
fn grouped_protocol_cannot_learn_dirt_road() {
    let Some(v) = Vulpi::convert() else {
        return;
    };
    let r = bench(&v.ds, &v.grouped, "svm-paper001");
    let dirt = r["scores"]["pooled"]["per_class"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["class"] == "DIRT_ROAD")
        .unwrap();
    assert_eq!(
        dirt["f1"], 0.0,
        "DIRT_ROAD has one run: never in training when tested"
    );
    let notes: Vec<&str> = r["notes"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|n| n.as_str())
        .collect();
    assert!(
        notes
            .iter()
            .any(|n| n.contains("DIRT_ROAD has no training window")),
        "{notes:?}"
    );
    assert!(
        pooled_accuracy(&r) < 0.75,
        "grouped should be much harder than partition"
    );
}

#[test]
fn paper000_hmm_beats_fmm_and_the_screen_lowers_error() {
    let Some(v) = Vulpi::convert() else {
        return;
    };
    let fmm = bench(&v.ds, &v.partition, "fmm-paper000");
    let hmm = bench(&v.ds, &v.partition, "hmm-paper000");
    assert_eq!(fmm["window_samples"], 128.0);
    assert_eq!(fmm["windows"], hmm["windows"]);
    let (e_fmm, e_hmm) = (
        fmm["error_unscreened"].as_f64().unwrap(),
        hmm["error_unscreened"].as_f64().unwrap(),
    );
    assert!(
        e_hmm < e_fmm,
        "HMM error {e_hmm} not below FMM error {e_fmm}"
    );
    for r in [&fmm, &hmm] {
        assert!(r["error_screened"].as_f64().unwrap() <= r["error_unscreened"].as_f64().unwrap());
        assert!(r["kept_fraction"].as_f64().unwrap() < 1.0);
    }
}

/// Paper 000's HMM-beats-FMM figure is not an artefact of the sorted file order (3 class
/// changes in 310 windows): over 20 seeded random orderings of the 18 runs (9–15 changes)
/// the HMM still beats the FMM by far (docs/results/unsupervised.md: 83.06 ± 1.64 % against
/// 67.13 ± 4.06 %).
#[test]
fn paper000_hmm_beats_fmm_over_random_orderings() {
    let Some(v) = Vulpi::convert() else {
        return;
    };
    let run = |model: &str| bench_json(&v.ds, &v.partition, model, &["--orderings", "20"]);
    let (fmm, hmm) = (run("fmm-paper000"), run("hmm-paper000"));
    for r in [&fmm, &hmm] {
        assert_eq!(
            r["class_changes"], 3,
            "sorted order: one change per class boundary"
        );
        assert_eq!(r["recordings"], 18);
        assert_eq!(
            r["per_recording"]["class_changes"], 0,
            "one terrain per run"
        );
        assert_eq!(r["orderings"]["seed"], 21);
        assert!(r["orderings"]["class_changes_min"].as_u64().unwrap() > 3);
    }
    assert_eq!(
        fmm["orderings"]["per_ordering"][7]["order"],
        hmm["orderings"]["per_ordering"][7]["order"]
    );
    let mean = |r: &Value| r["orderings"]["accuracy_mean"].as_f64().unwrap();
    assert!(
        mean(&hmm) > mean(&fmm) + 0.1,
        "HMM {} vs FMM {} over random orderings",
        mean(&hmm),
        mean(&fmm)
    );
}

#[test]
fn pnn_standardised_reaches_its_recipe() {
    let Some(v) = Vulpi::convert() else {
        return;
    };
    let r = bench(&v.ds, &v.partition, "pnn-paper003");
    let acc = pooled_accuracy(&r);
    // Measured 0.7561 (docs/results/vulpi-partition.md); the independent numpy recipe:
    // 0.763 without the unclassifiable threshold; raw features (PnnConfig::paper003_raw):
    // 0.5075.
    assert!(
        acc >= 0.75,
        "pooled accuracy {acc} below the standardised recipe"
    );
    let declined = r["scores"]["pooled"]["declined"].as_u64().unwrap_or(0);
    assert!(
        declined > 0 && declined < 50,
        "the 1 % threshold declines a few: {declined}"
    );
    let notes = r["notes"].as_array().unwrap();
    assert_eq!(
        notes
            .iter()
            .filter(|n| n.as_str().unwrap().contains("leave-one-group-out"))
            .count(),
        5,
        "σ by leave-one-partition-out in every fold: {notes:?}"
    );
    assert!(r["timing"]["latency"]["total_p50_ms"].as_f64().unwrap() > 0.0);
}

#[test]
fn bad_bench_input_gives_clear_errors() {
    let Some(v) = Vulpi::convert() else {
        return;
    };
    let fail = |args: &[&str], expect: &str| {
        let r = terrabench(args);
        assert_ne!(r.code, Some(0));
        assert_eq!(r.stderr.trim_end().lines().count(), 1, "{}", r.stderr);
        assert!(r.stderr.contains(expect), "{:?} lacks {expect:?}", r.stderr);
    };
    let (d, p) = (v.ds.to_str().unwrap(), v.partition.to_str().unwrap());
    fail(
        &["bench", d, "--split", p, "--model", "svm-paper999"],
        "possible values: svm-paper001, pnn-paper003",
    );
    fail(
        &[
            "bench",
            d,
            "--split",
            "/nonexistent/split.json",
            "--model",
            "svm-paper001",
        ],
        "/nonexistent/split.json",
    );
    // A split made for another dataset (other content hash) is refused.
    let other = v.tmp.path().join("other");
    let src = terrabench_e2e::vulpi_source().unwrap();
    terrabench_ok(&[
        "convert",
        src.to_str().unwrap(),
        "--format",
        "csv-runs",
        "--out",
        other.to_str().unwrap(),
        "--dataset-version",
        "2",
    ]);
    fail(
        &[
            "bench",
            other.to_str().unwrap(),
            "--split",
            p,
            "--model",
            "svm-paper001",
        ],
        "split was made for dataset vulpi 1.0.0",
    );
    fail(
        &[
            "bench",
            d,
            "--split",
            p,
            "--model",
            "svm-paper001",
            "--window-s",
            "9",
        ],
        "no window of 9 s fits",
    );
    // Paper 000's visual track needs images: Vulpi has none.
    for model in ["svm-paper000", "svm-paper000-labels"] {
        fail(
            &["bench", d, "--split", p, "--model", model],
            "image features need image data; dataset vulpi has no image sensor",
        );
    }
}
