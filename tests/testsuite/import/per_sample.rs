//! `per-sample` importer (paper 004's layout): a generated folder of `NNNNNNN_img.png`,
//! `NNNNNNN_spec.npy`, `NNNNNNN_imu.npy` and `labels.csv`, written and reopened with the
//! values round-tripping; and bad input (wrong shapes, missing modality, unknown index).

use std::path::Path;

use terrabench_core::NoProgress;
use terrabench_dataset::importers::image_folder::decode_luma8;
use terrabench_dataset::importers::per_sample::{
    import_per_sample, write_npy_f32, PerSampleOptions,
};
use terrabench_dataset::{write_dataset, Dataset, SensorKind};

const BANDS: usize = 7;
const IMU_C: usize = 4;

fn opts() -> PerSampleOptions {
    PerSampleOptions {
        name: "p004-mini".into(),
        version: "1".into(),
        labels: None,
        imu_rate_hz: 50.0,
        imu_channels: None,
    }
}

fn spectrum(i: usize) -> Vec<f32> {
    (0..BANDS).map(|b| i as f32 + b as f32 * 0.125).collect()
}

/// `t` rows of `IMU_C` channels, row-major.
fn imu(i: usize, t: usize) -> Vec<f32> {
    (0..t * IMU_C)
        .map(|k| (i * 1000 + k) as f32 * 0.5 - 3.0)
        .collect()
}

/// Indexes 1..=n with IMU blocks of `10 + i` rows; labels for all but the last.
fn make_folder(dir: &Path, n: usize) {
    std::fs::create_dir_all(dir).unwrap();
    let mut csv = String::from("index,label\n");
    for i in 1..=n {
        let id = format!("{i:07}");
        std::fs::write(
            dir.join(format!("{id}_img.png")),
            terrabench_e2e::gray_png(8, 6, i as u8),
        )
        .unwrap();
        write_npy_f32(
            &dir.join(format!("{id}_spec.npy")),
            &[BANDS as u64],
            &spectrum(i),
        )
        .unwrap();
        let t = 10 + i;
        write_npy_f32(
            &dir.join(format!("{id}_imu.npy")),
            &[t as u64, IMU_C as u64],
            &imu(i, t),
        )
        .unwrap();
        if i < n {
            csv += &format!("{id},{}\n", if i % 2 == 0 { "grass" } else { "asphalt" });
        }
    }
    std::fs::write(dir.join("labels.csv"), csv).unwrap();
    std::fs::write(dir.join("README.txt"), "ignored").unwrap();
}

#[test]
fn generated_folder_round_trips() {
    let tmp = tempfile::tempdir().unwrap();
    let src = tmp.path().join("src");
    make_folder(&src, 4);
    let imported = import_per_sample(&src, &opts(), &NoProgress).unwrap();
    let out = tmp.path().join("ds");
    write_dataset(&out, false, imported.manifest, &imported.tables).unwrap();
    let ds = Dataset::open(&out).unwrap();
    let m = &ds.manifest;
    assert_eq!(m.import.format, "per-sample");
    assert_eq!(m.classes, ["asphalt", "grass"]);
    let ids: Vec<&str> = m.recordings.iter().map(|r| r.id.as_str()).collect();
    assert_eq!(ids, ["0000001", "0000002", "0000003", "0000004"]);
    // Index 4 is not in the CSV: unlabelled.
    assert_eq!(m.labels.len(), 3);
    assert!(m.labels.iter().all(|l| l.recording != "0000004"));
    let kinds: Vec<SensorKind> = m.sensors.iter().map(|s| s.kind).collect();
    assert_eq!(
        kinds,
        [SensorKind::Imu, SensorKind::Spectrum, SensorKind::Image]
    );
    assert_eq!(m.sensor(SensorKind::Imu).unwrap().nominal_rate_hz, 50.0);
    assert_eq!(m.sensor(SensorKind::Imu).unwrap().channels.len(), IMU_C);
    assert_eq!(
        m.sensor(SensorKind::Spectrum).unwrap().lists[0].width,
        BANDS
    );
    assert!(m.sensor(SensorKind::Image).unwrap().images);

    let imu_t = ds.table(SensorKind::Imu).unwrap();
    let spec_t = ds.table(SensorKind::Spectrum).unwrap();
    let img_t = ds.table(SensorKind::Image).unwrap();
    for (r, rec) in m.recordings.iter().enumerate() {
        let i = r + 1;
        assert_eq!(rec.sources.len(), 3);
        // Spectrum: one sample at t = 0, values exact.
        let rows = spec_t.rows_of(&rec.id).unwrap();
        assert_eq!(rows.len(), 1);
        assert_eq!(spec_t.t_ns[rows.start], 0);
        assert_eq!(spec_t.lists[0].row(rows.start), &spectrum(i)[..]);
        // Image: one sample at t = 0, the file's bytes unchanged.
        let rows = img_t.rows_of(&rec.id).unwrap();
        assert_eq!(rows.len(), 1);
        assert_eq!(img_t.t_ns[rows.start], 0);
        let img = img_t.images.as_ref().unwrap();
        let original = std::fs::read(src.join(format!("{}_img.png", rec.id))).unwrap();
        assert_eq!(img.data(rows.start), &original[..]);
        assert_eq!((img.width[rows.start], img.height[rows.start]), (8, 6));
        assert_eq!(decode_luma8(img.data(rows.start)).unwrap().0, 8);
        // IMU: 10 + i rows at k / 50 Hz, channels exact.
        let rows = imu_t.rows_of(&rec.id).unwrap();
        let t = 10 + i;
        assert_eq!(rows.len(), t);
        let want = imu(i, t);
        for (k, row) in rows.clone().enumerate() {
            assert_eq!(imu_t.t_ns[row], k as i64 * 20_000_000);
            for c in 0..IMU_C {
                assert_eq!(imu_t.channels[c][row], want[k * IMU_C + c]);
            }
        }
        // Span: the IMU block (t / 50 s) or the 1 s convention of single samples.
        let imu_end = t as i64 * 20_000_000;
        assert_eq!(rec.end_ns, imu_end.max(1_000_000_000));
        if let Some(l) = m.labels.iter().find(|l| l.recording == rec.id) {
            assert_eq!((l.start_ns, l.end_ns), (0, rec.end_ns));
        }
    }
}

fn import_err(src: &Path, o: &PerSampleOptions) -> String {
    import_per_sample(src, o, &NoProgress)
        .unwrap_err()
        .to_string()
}

/// Asserts importing `src` with `o` fails with a message holding every one of `parts`.
fn refused(src: &Path, o: &PerSampleOptions, parts: &[&str]) {
    let e = import_err(src, o);
    assert!(
        parts.iter().all(|p| e.contains(p)),
        "{e} lacks one of {parts:?}"
    );
}

#[test]
fn bad_files_are_named() {
    let tmp = tempfile::tempdir().unwrap();
    let src = tmp.path().join("src");
    // 2-D spectrum; spectrum with another band count.
    make_folder(&src, 3);
    let spec = src.join("0000002_spec.npy");
    write_npy_f32(&spec, &[1, BANDS as u64], &spectrum(2)).unwrap();
    refused(&src, &opts(), &["0000002_spec.npy", "1-D"]);
    write_npy_f32(&spec, &[3], &[1.0, 2.0, 3.0]).unwrap();
    refused(&src, &opts(), &["0000002_spec.npy", "3 spectral bands"]);
    make_folder(&src, 3);
    // IMU with a different channel count; 1-D IMU.
    write_npy_f32(&src.join("0000003_imu.npy"), &[2, 3], &[0.0; 6]).unwrap();
    refused(&src, &opts(), &["0000003_imu.npy", "3 IMU channels"]);
    write_npy_f32(&src.join("0000003_imu.npy"), &[6], &[0.0; 6]).unwrap();
    refused(&src, &opts(), &["0000003_imu.npy", "2-D"]);
    make_folder(&src, 3);
    // Wrong number of channel names.
    let mut o = opts();
    o.imu_channels = Some(vec!["wx".into()]);
    refused(&src, &o, &["channel names"]);
    // Not a .npy file at all; a corrupt image.
    std::fs::write(src.join("0000001_imu.npy"), b"garbage").unwrap();
    refused(&src, &opts(), &["0000001_imu.npy", "not a .npy"]);
    make_folder(&src, 3);
    std::fs::write(src.join("0000001_img.png"), [7u8; 64]).unwrap();
    refused(&src, &opts(), &["0000001_img.png"]);
    make_folder(&src, 3);
    // Missing modality file for an index.
    std::fs::remove_file(src.join("0000002_imu.npy")).unwrap();
    refused(&src, &opts(), &["0000002_imu.npy", "missing"]);
    // An empty folder.
    let empty = tmp.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    refused(&empty, &opts(), &["no per-sample files"]);
}

#[test]
fn bad_labels_and_rates_are_named() {
    let tmp = tempfile::tempdir().unwrap();
    let src = tmp.path().join("src");
    make_folder(&src, 3);
    // Label CSV naming an unknown index (line 3), bad header, duplicate.
    let labels = src.join("labels.csv");
    std::fs::write(&labels, "index,label\n0000001,grass\n0000009,sand\n").unwrap();
    refused(&src, &opts(), &["labels.csv:3", "0000009"]);
    std::fs::write(&labels, "id,terrain\n").unwrap();
    refused(&src, &opts(), &["labels.csv:1", "index,label"]);
    std::fs::write(&labels, "index,label\n1,grass\n0000001,sand\n").unwrap();
    refused(&src, &opts(), &["labels.csv:3", "twice"]);
    // Missing label file; explicit label file elsewhere; bad rate.
    std::fs::remove_file(&labels).unwrap();
    refused(&src, &opts(), &["labels.csv"]);
    let elsewhere = tmp.path().join("l.csv");
    std::fs::write(&elsewhere, "index,label\n2,grass\n").unwrap();
    let mut o = opts();
    o.labels = Some(elsewhere);
    let ok = import_per_sample(&src, &o, &NoProgress).unwrap();
    assert_eq!(ok.manifest.labels.len(), 1);
    assert_eq!(ok.manifest.labels[0].recording, "0000002");
    o.imu_rate_hz = 0.0;
    refused(&src, &o, &["IMU rate"]);
}
