//! `convert --format csv-runs` on the real Vulpi data (paper 001): shape of the dataset,
//! an independent read-back with pyarrow against the source CSVs, and determinism.

use std::collections::BTreeMap;
use std::path::Path;

use terrabench_dataset::{Dataset, SensorKind};
use terrabench_e2e::{fetch_vulpi, python_has, run_python, terrabench_ok};

fn files_of(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    for sub in ["", "shards"] {
        for e in std::fs::read_dir(dir.join(sub)).unwrap() {
            let p = e.unwrap().path();
            if p.is_file() {
                out.insert(
                    format!("{sub}/{}", p.file_name().unwrap().to_string_lossy()),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    out
}

#[test]
fn vulpi_has_18_recordings_4_classes_and_native_rates() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("vulpi");
    let Some(_) = fetch_vulpi(&out) else { return };
    let ds = Dataset::open(&out).unwrap();
    let m = &ds.manifest;
    assert_eq!(m.recordings.len(), 18);
    assert_eq!(
        m.classes,
        ["CONCRETE", "DIRT_ROAD", "PLOUGHED", "UNPLOUGHED"]
    );
    let imu = m.sensor(SensorKind::Imu).unwrap();
    let wheel = m.sensor(SensorKind::Wheel).unwrap();
    assert_eq!((imu.nominal_rate_hz, imu.channels.len()), (50.0, 6));
    assert_eq!((wheel.nominal_rate_hz, wheel.channels.len()), (15.0, 4));
    let names: Vec<&str> = wheel.channels.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["velL", "velR", "curL", "curR"]);
    assert_eq!(imu.channels[0].unit, "rad/s");
    assert_eq!(imu.channels[3].unit, "m/s^2");
    // One label per run, over its whole duration, with its folder's class.
    assert_eq!(m.labels.len(), 18);
    for (label, rec) in m.labels.iter().zip(&m.recordings) {
        assert_eq!((label.start_ns, label.end_ns), (rec.start_ns, rec.end_ns));
        assert!(rec.id.starts_with(&format!("{}/", label.class)));
    }
    // Row counts: the CSVs have 41,025 IMU and 12,320 wheel data rows in all.
    assert_eq!(ds.table(SensorKind::Imu).unwrap().len(), 41_025);
    assert_eq!(ds.table(SensorKind::Wheel).unwrap().len(), 12_320);

    let report: serde_json::Value = serde_json::from_str(&terrabench_ok(&[
        "inspect",
        out.to_str().unwrap(),
        "--json",
    ]))
    .unwrap();
    assert_eq!(report["recordings"].as_array().unwrap().len(), 18);
    assert_eq!(report["sensors"][0]["measured_rate_hz"], 50.0);
    assert_eq!(report["sensors"][1]["gaps"]["count"], 0);
}

#[test]
fn pyarrow_reads_every_shard_and_values_equal_the_csv() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("vulpi");
    let Some(src) = fetch_vulpi(&out) else {
        return;
    };
    if !python_has(&["pyarrow", "numpy"]) {
        return;
    }
    let report = run_python(
        "check_shards.py",
        &[out.to_str().unwrap(), src.to_str().unwrap()],
    );
    let report: serde_json::Value = serde_json::from_str(&report).unwrap();
    assert_eq!(report["timestamps_compared"], 41_025 + 12_320);
    assert_eq!(report["values_compared"], 41_025 * 6 + 12_320 * 4);
    assert_eq!(
        report["max_ulp"], 0,
        "values differ from the CSV's float32: {report}"
    );
    assert_eq!(report["shards"]["imu"]["compression"], "ZSTD");
    // 18 recordings with both sensors, each read alone through the v2 index.
    assert_eq!(report["indexed_recordings"], 2 * 18);
    // polars reads the same shards to the same values.
    if python_has(&["polars"]) {
        let polars = run_python("read_shards_polars.py", &[out.to_str().unwrap()]);
        let polars: serde_json::Value = serde_json::from_str(&polars).unwrap();
        assert_eq!(polars["shards"]["imu"]["rows"], 41_025);
        assert_eq!(polars["recordings_sliced"], 2 * 18);
    }
}

#[test]
fn converting_twice_gives_byte_identical_shards_and_manifest() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    let Some(_) = fetch_vulpi(&a) else { return };
    fetch_vulpi(&b);
    let (fa, fb) = (files_of(&a), files_of(&b));
    assert_eq!(
        fa.keys().collect::<Vec<_>>(),
        [
            "/dataset.json",
            "shards/imu.parquet",
            "shards/wheel.parquet"
        ]
    );
    assert!(fa == fb, "two conversions differ");
}
