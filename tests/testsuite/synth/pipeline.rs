//! The embedded default, end to end: `synth --preset tiny` → `convert --format mcap` →
//! `split` works, and every modality the generator writes arrives in the dataset.

use std::path::{Path, PathBuf};

use tempfile::TempDir;
use terrabench_dataset::{Dataset, Manifest, SensorKind};
use terrabench_e2e::{bench_json, partition_split, python_has, run_python, synth_and_convert};

/// `synth --preset tiny --seed 3` converted into `TMP/ds` in a new temporary folder:
/// the folder, the dataset and `TMP/split.json` (not written yet).
fn tiny_dataset() -> (TempDir, PathBuf, PathBuf) {
    let tmp = tempfile::tempdir().unwrap();
    let (ds, split) = (tmp.path().join("ds"), tmp.path().join("split.json"));
    synth_and_convert(&tmp.path().join("bags"), &ds, "tiny", 3);
    (tmp, ds, split)
}

#[test]
fn synth_convert_split() {
    let (tmp, ds, split) = tiny_dataset();
    let d = Dataset::open(&ds).unwrap();
    assert_eq!(d.manifest.classes, ["asphalt", "grass", "gravel"]);
    for kind in [
        SensorKind::Imu,
        SensorKind::Wheel,
        SensorKind::Odometry,
        SensorKind::Spectrum,
        SensorKind::Image,
    ] {
        assert!(!d.table(kind).unwrap().is_empty(), "{kind} missing");
    }
    let spectrum = d.manifest.sensor(SensorKind::Spectrum).unwrap();
    assert_eq!(
        spectrum
            .lists
            .iter()
            .map(|l| l.name.as_str())
            .collect::<Vec<_>>(),
        ["values", "dark", "light"]
    );
    assert_eq!(spectrum.wavelengths_nm.len(), spectrum.lists[0].width);
    // The run with a transition carries two labels.
    let mixed: Vec<_> = d
        .manifest
        .labels
        .iter()
        .filter(|l| l.recording == "grass-gravel_1")
        .collect();
    assert_eq!(mixed.len(), 2);
    assert_eq!(mixed[0].end_ns, mixed[1].start_ns);
    let out = partition_split(&ds, &split, &["--json"]);
    let summary: serde_json::Value = serde_json::from_str(&out).unwrap();
    // 10 s asphalt, 6 s grass + 4 s gravel, 10 s gravel: 5 + 3 + (2 + 5) partitions.
    assert_eq!(
        summary["partitions_per_class"],
        serde_json::json!({"asphalt": 5, "grass": 3, "gravel": 7})
    );
    // Deterministic: the same seed gives the same dataset content hash.
    let (bags2, ds2) = (tmp.path().join("bags2"), tmp.path().join("ds2"));
    synth_and_convert(&bags2, &ds2, "tiny", 3);
    assert_eq!(
        Dataset::open(&ds2).unwrap().manifest.content_hash,
        d.manifest.content_hash
    );
}

/// `bench DS --split SPLIT --model MODEL --orderings N --ordering-seed SEED --json`.
fn orderings_report(
    ds: &Path,
    split: &Path,
    model: &str,
    n: usize,
    seed: u64,
) -> serde_json::Value {
    let (n, seed) = (n.to_string(), seed.to_string());
    bench_json(
        ds,
        split,
        model,
        &["--orderings", &n, "--ordering-seed", &seed],
    )
}

/// The indices in `v`, a JSON array of numbers.
fn indices(v: &serde_json::Value) -> Vec<usize> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|i| i.as_u64().unwrap() as usize)
        .collect()
}

/// The class changes of the recordings `ids` concatenated in `order`: each recording's
/// classes in time order, from `manifest`'s labels.
fn class_changes(manifest: &Manifest, ids: &[String], order: &[usize]) -> u64 {
    let classes_of = |id: &str| {
        let mut l: Vec<_> = manifest
            .labels
            .iter()
            .filter(|l| l.recording == id)
            .collect();
        l.sort_by_key(|l| l.start_ns);
        l.into_iter().map(|l| l.class.clone()).collect::<Vec<_>>()
    };
    let c: Vec<String> = order.iter().flat_map(|&b| classes_of(&ids[b])).collect();
    c.windows(2).filter(|p| p[0] != p[1]).count() as u64
}

/// `model`'s orderings report on the tiny data: per recording, the one real change; 6
/// seeded permutations (as many as 3 recordings have orderings) of the recordings with the class changes their order gives, the
/// same for the same seed and others for another.
fn assert_orderings(ds: &Path, split: &Path, model: &str, manifest: &Manifest) {
    let r = orderings_report(ds, split, model, 6, 21);
    assert_eq!(r["order"], "sorted recording ids, concatenated");
    assert_eq!(r["per_recording"]["sequences"], 3);
    assert_eq!(
        r["per_recording"]["class_changes"], 1,
        "the grass → gravel run"
    );
    let ids: Vec<String> = r["recording_ids"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect();
    let changes = |order: &[usize]| class_changes(manifest, &ids, order);
    assert_eq!(r["class_changes"].as_u64().unwrap(), changes(&[0, 1, 2]));
    let o = &r["orderings"];
    assert_eq!(o["n"], 6);
    let per = o["per_ordering"].as_array().unwrap();
    assert_eq!(per.len(), 6);
    for p in per {
        let order = indices(&p["order"]);
        let mut sorted = order.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, [0, 1, 2], "a permutation of the recordings");
        assert_eq!(p["class_changes"].as_u64().unwrap(), changes(&order));
    }
    // Same seed, same orderings and figures; another seed, other orderings.
    let again = orderings_report(ds, split, model, 6, 21);
    assert_eq!(again["orderings"]["per_ordering"], o["per_ordering"]);
    let other = orderings_report(ds, split, model, 6, 22);
    let orders = |v: &serde_json::Value| {
        v["orderings"]["per_ordering"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p["order"].clone())
            .collect::<Vec<_>>()
    };
    assert_ne!(orders(&other), orders(&r));
}

/// Paper 000's unsupervised protocol on synthetic runs with a real terrain transition
/// (tiny: asphalt, grass → gravel, gravel): each recording as its own sequence keeps the
/// one real change; random orderings are seeded permutations of the recordings whose
/// class-change counts follow from the recordings' labels in that order.
#[test]
fn paper000_orderings_and_natural_transitions() {
    let (_tmp, ds, split) = tiny_dataset();
    partition_split(&ds, &split, &[]);
    let manifest = Dataset::open(&ds).unwrap().manifest;
    for model in ["fmm-paper000", "hmm-paper000"] {
        assert_orderings(&ds, &split, model, &manifest);
    }
    // Orderings are refused where they mean nothing.
    let e = terrabench_e2e::terrabench(&[
        "bench",
        ds.to_str().unwrap(),
        "--split",
        split.to_str().unwrap(),
        "--model",
        "svm-paper001",
        "--orderings",
        "3",
    ]);
    e.assert_stderr_contains(&["--orderings"]);
}

/// polars reads every shard of a multimodal dataset (scalars, spectra as fixed-size lists,
/// images as binary) as pyarrow does, and each recording's rows through the v2 index
/// (`tests/python/read_shards_polars.py`).
#[test]
fn polars_reads_every_shard_as_pyarrow_does() {
    if !python_has(&["polars", "pyarrow"]) {
        return;
    }
    let (_tmp, ds, _) = tiny_dataset();
    let report = run_python("read_shards_polars.py", &[ds.to_str().unwrap()]);
    let report: serde_json::Value = serde_json::from_str(&report).unwrap();
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(ds.join("dataset.json")).unwrap()).unwrap();
    let shards = manifest["shards"].as_array().unwrap();
    assert_eq!(report["shards"].as_object().unwrap().len(), shards.len());
    let indexed: usize = shards
        .iter()
        .map(|s| s["index"].as_array().unwrap().len())
        .sum();
    assert_eq!(report["recordings_sliced"], indexed);
    let dtypes = report["shards"].to_string();
    assert!(
        dtypes.contains("Array(Float32") && dtypes.contains("Binary"),
        "{dtypes}"
    );
}
