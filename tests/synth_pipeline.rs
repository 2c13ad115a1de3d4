//! The embedded default, end to end: `synth --preset tiny` → `convert --format mcap` →
//! `split` works, and every modality the generator writes arrives in the dataset.

use terrabench_dataset::{Dataset, SensorKind};
use terrabench_e2e::{synth_and_convert, terrabench_ok};

#[test]
fn synth_convert_split() {
    let tmp = tempfile::tempdir().unwrap();
    let (bags, ds, split) = (
        tmp.path().join("bags"),
        tmp.path().join("ds"),
        tmp.path().join("split.json"),
    );
    let s = |p: &std::path::Path| p.to_str().unwrap().to_string();
    terrabench_ok(&[
        "synth",
        "--out",
        &s(&bags),
        "--preset",
        "tiny",
        "--seed",
        "3",
    ]);
    let labels = bags.join("labels.csv");
    terrabench_ok(&[
        "convert",
        &s(&bags),
        "--format",
        "mcap",
        "--labels",
        &s(&labels),
        "--out",
        &s(&ds),
        "--name",
        "ds",
    ]);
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
    let out = terrabench_ok(&[
        "split",
        &s(&ds),
        "--protocol",
        "partition",
        "--partition-s",
        "2",
        "--folds",
        "2",
        "--out",
        &s(&split),
        "--json",
    ]);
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
