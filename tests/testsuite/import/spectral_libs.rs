//! Spectral-library importers on the real libraries (the test mirror's `fixtures/spectra`): the USGS
//! Spectral Library 7 ASCII folder (62 spectra × 2151 channels) and the earthlib ENVI
//! library (per-class counts against an independent count over its metadata CSV), a
//! grouped split over the earthlib dataset, and damaged copies of both for the errors.

use std::collections::BTreeMap;
use std::path::Path;

use terrabench_dataset::importers::spectral_libs::{
    import_envi_sli, import_usgs_ascii, EnviSliOptions, UsgsOptions, USGS_ASD_WAVELENGTHS,
};
use terrabench_dataset::splits::{make_split, Protocol, SplitParams};
use terrabench_dataset::{write_dataset, Dataset, SensorKind};
use terrabench_e2e::test_data;

fn usgs_opts() -> UsgsOptions {
    UsgsOptions::new("usgs-splib07", "1")
}

fn earthlib_opts() -> EnviSliOptions {
    let mut o = EnviSliOptions::new("earthlib", "1.1.0", "LEVEL_3");
    o.exclude = vec![("LEVEL_4".into(), "simulated".into())];
    o
}

/// Per-class counts of `class_col` over rows whose `LEVEL_4` is not `simulated`, by a
/// plain split on commas (the earthlib CSV has no quoted fields).
fn csv_counts(csv: &Path, class_col: &str) -> BTreeMap<String, usize> {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let c = header.iter().position(|h| *h == class_col).unwrap();
    let l4 = header.iter().position(|h| *h == "LEVEL_4").unwrap();
    let mut out = BTreeMap::new();
    for line in lines.filter(|l| !l.is_empty()) {
        let f: Vec<&str> = line.split(',').collect();
        if f[l4] != "simulated" {
            *out.entry(f[c].to_string()).or_insert(0) += 1;
        }
    }
    out
}

fn label_counts(ds: &Dataset) -> BTreeMap<String, usize> {
    let mut out = BTreeMap::new();
    for l in &ds.manifest.labels {
        *out.entry(l.class.clone()).or_insert(0) += 1;
    }
    out
}

fn copy(from: &Path, to: &Path, name: &str) {
    std::fs::copy(from.join(name), to.join(name)).unwrap();
}

fn err_of<T: std::fmt::Debug>(r: terrabench_dataset::Result<T>) -> String {
    r.unwrap_err().to_string()
}

#[test]
fn usgs_folder_has_62_spectra_of_2151_channels() {
    let Some(src) = test_data("spectra/usgs-splib07") else {
        return;
    };
    let imported = import_usgs_ascii(&src, &usgs_opts()).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("usgs");
    write_dataset(&out, false, imported.manifest, &imported.tables).unwrap();
    let ds = Dataset::open(&out).unwrap();
    let m = &ds.manifest;
    assert_eq!(m.recordings.len(), 62);
    assert_eq!(m.labels.len(), 62);
    assert_eq!(m.import.format, "usgs-ascii");
    let spec = m.sensor(SensorKind::Spectrum).unwrap();
    assert_eq!(spec.nominal_rate_hz, 1.0);
    assert!(spec.channels.is_empty());
    assert_eq!(spec.wavelengths_nm.len(), 2151);
    assert_eq!(spec.wavelengths_nm[0], 350.0);
    assert_eq!(*spec.wavelengths_nm.last().unwrap(), 2500.0);
    let names: Vec<(&str, usize)> = spec
        .lists
        .iter()
        .map(|l| (l.name.as_str(), l.width))
        .collect();
    assert_eq!(names, vec![("values", 2151), ("valid", 2151)]);

    let table = ds.table(SensorKind::Spectrum).unwrap();
    assert_eq!(table.len(), 62);
    assert!(table.t_ns.iter().all(|&t| t == 0));
    assert!(m
        .recordings
        .iter()
        .all(|r| r.start_ns == 0 && r.end_ns == 1_000_000_000));
    let (values, valid) = (&table.lists[0], &table.lists[1]);
    assert!(values.values.iter().all(|v| v.is_finite()));

    // Read back one spectrum with a missing stretch against its source file.
    let id = "Asphalt_Tar_GDS346_Blck_Roof_ASDFRa_AREF";
    let row = table.rows_of(id).unwrap().start;
    let text = std::fs::read_to_string(src.join(format!("splib07a_{id}.txt"))).unwrap();
    let source: Vec<f64> = text
        .lines()
        .skip(1)
        .map(|l| l.trim().parse().unwrap())
        .collect();
    let missing = source.iter().filter(|&&v| v <= -1e30).count();
    assert_eq!(missing, 53);
    for (i, &v) in source.iter().enumerate() {
        if v <= -1e30 {
            assert_eq!((values.row(row)[i], valid.row(row)[i]), (0.0, 0.0));
        } else {
            assert_eq!((values.row(row)[i], valid.row(row)[i]), (v as f32, 1.0));
        }
    }
    let label = m.labels.iter().find(|l| l.recording == id).unwrap();
    assert_eq!(label.class, "Asphalt");
    let per_class = label_counts(&ds);
    eprintln!("usgs classes: {per_class:?}");
    assert_eq!(per_class["Melting"], 16);
    assert_eq!(per_class["Brick"], 7);
}

#[test]
fn usgs_class_map_takes_the_longest_prefix() {
    let Some(src) = test_data("spectra/usgs-splib07") else {
        return;
    };
    let mut opts = usgs_opts();
    let tmp = tempfile::tempdir().unwrap();
    for name in [
        USGS_ASD_WAVELENGTHS,
        "splib07a_Asphalt_GDS376_Blck_Road_old_ASDFRa_AREF.txt",
        "splib07a_Asphalt_Shingle_GDS366_Tan_ASDFRa_AREF.txt",
        "splib07a_Melting_snow_mSnw03_ASDFRa_AREF.txt",
    ] {
        copy(&src, tmp.path(), name);
    }
    opts.classes = BTreeMap::from([
        ("Asphalt".into(), "asphalt".into()),
        ("Asphalt_Shingle".into(), "roof".into()),
        ("Melting_snow".into(), "snow".into()),
    ]);
    let m = import_usgs_ascii(tmp.path(), &opts).unwrap().manifest;
    assert_eq!(m.classes, vec!["asphalt", "roof", "snow"]);
    opts.classes.remove("Melting_snow");
    let e = err_of(import_usgs_ascii(tmp.path(), &opts));
    assert!(
        e.contains("splib07a_Melting_snow_mSnw03_ASDFRa_AREF.txt") && e.contains("class map"),
        "{e}"
    );
}

#[test]
fn usgs_bad_inputs_name_the_file() {
    let Some(src) = test_data("spectra/usgs-splib07") else {
        return;
    };
    let spectrum = "splib07a_Brick_GDS347_Paving_Tan_ASDFRa_AREF.txt";
    let fresh = || {
        let tmp = tempfile::tempdir().unwrap();
        copy(&src, tmp.path(), USGS_ASD_WAVELENGTHS);
        copy(&src, tmp.path(), spectrum);
        copy(
            &src,
            tmp.path(),
            "splib07a_Concrete_WTC01-37A_ASDFRa_AREF.txt",
        );
        tmp
    };
    let tmp = fresh();
    assert_eq!(
        import_usgs_ascii(tmp.path(), &usgs_opts())
            .unwrap()
            .manifest
            .recordings
            .len(),
        2
    );

    // One value too few.
    let path = tmp.path().join(spectrum);
    let text = std::fs::read_to_string(&path).unwrap();
    let short: Vec<&str> = text.lines().take(2151).collect();
    std::fs::write(&path, short.join("\n")).unwrap();
    let e = err_of(import_usgs_ascii(tmp.path(), &usgs_opts()));
    assert!(
        e.contains(spectrum) && e.contains("2150 values, the wavelength file"),
        "{e}"
    );
    assert!(e.contains("has 2151"), "{e}");

    // A non-numeric line: file:line.
    let mut lines: Vec<&str> = text.lines().collect();
    lines[10] = "0.05x";
    std::fs::write(&path, lines.join("\n")).unwrap();
    let e = err_of(import_usgs_ascii(tmp.path(), &usgs_opts()));
    assert!(
        e.contains(&format!("{spectrum}:11: '0.05x' is not a number")),
        "{e}"
    );

    // No wavelength file.
    let tmp = fresh();
    std::fs::remove_file(tmp.path().join(USGS_ASD_WAVELENGTHS)).unwrap();
    let e = err_of(import_usgs_ascii(tmp.path(), &usgs_opts()));
    assert!(
        e.contains(USGS_ASD_WAVELENGTHS) && e.contains("wavelength file is missing"),
        "{e}"
    );

    // No spectra at all.
    let tmp = tempfile::tempdir().unwrap();
    copy(&src, tmp.path(), USGS_ASD_WAVELENGTHS);
    let e = err_of(import_usgs_ascii(tmp.path(), &usgs_opts()));
    assert!(e.contains("no splib07a_*_AREF.txt spectrum files"), "{e}");
}

#[test]
fn earthlib_class_counts_match_the_metadata_and_split_grouped() {
    let Some(src) = test_data("spectra/earthlib") else {
        return;
    };
    let imported = import_envi_sli(&src, &earthlib_opts()).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("earthlib");
    write_dataset(&out, false, imported.manifest, &imported.tables).unwrap();
    let ds = Dataset::open(&out).unwrap();
    let m = &ds.manifest;
    let expected = csv_counts(&src.join("spectra.csv"), "LEVEL_3");
    let got = label_counts(&ds);
    eprintln!("earthlib LEVEL_3 (measured): {got:?}");
    assert_eq!(got, expected);
    assert_eq!(m.recordings.len(), 5261);
    assert_eq!(m.classes, expected.keys().cloned().collect::<Vec<_>>());
    let spec = m.sensor(SensorKind::Spectrum).unwrap();
    assert_eq!(spec.wavelengths_nm.len(), 180);
    assert_eq!(
        (spec.wavelengths_nm[0], spec.wavelengths_nm[179]),
        (400.0, 2450.0)
    );
    assert_eq!(spec.lists.len(), 1);
    assert_eq!(
        (spec.lists[0].name.as_str(), spec.lists[0].width),
        ("values", 180)
    );
    assert_eq!(m.import.skipped.len(), 1);
    assert!(m.import.skipped[0]
        .reason
        .contains("2000 rows with LEVEL_4 = simulated"));

    // Row values are the library's float32s, bit for bit: spectrum 0 is row 0.
    let sli = std::fs::read(src.join("spectra.sli")).unwrap();
    let first: Vec<f32> = sli[..720]
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    let table = ds.table(SensorKind::Spectrum).unwrap();
    assert_eq!(m.recordings[0].id, "0000_FS15R_FS4275");
    assert_eq!(table.lists[0].row(0), first.as_slice());

    let params = SplitParams {
        protocol: Protocol::Grouped,
        folds: 5,
        seed: 21,
        validation_fraction: 0.1,
    };
    let split = make_split(m, &params, &[]).unwrap();
    assert_eq!(split.folds.len(), 5);
    let tested: usize = split.folds.iter().map(|f| f.test.len()).sum();
    assert_eq!(tested, 5261, "every spectrum is tested exactly once");

    // min_per_class drops small classes and says so.
    let mut opts = earthlib_opts();
    opts.min_per_class = 10;
    let m = import_envi_sli(&src, &opts).unwrap().manifest;
    let small: Vec<&String> = expected
        .iter()
        .filter(|(_, &n)| n < 10)
        .map(|(c, _)| c)
        .collect();
    assert!(!small.is_empty());
    assert!(small.iter().all(|c| !m.classes.contains(c)));
    assert_eq!(m.import.skipped.len(), 1 + small.len());
}

/// Asserts importing the library in `dir` with `opts` fails with a message holding
/// every one of `parts`.
fn envi_refused(dir: &Path, opts: &EnviSliOptions, parts: &[&str]) {
    let e = err_of(import_envi_sli(dir, opts));
    assert!(
        parts.iter().all(|p| e.contains(p)),
        "{e} lacks one of {parts:?}"
    );
}

/// A fresh copy of the earthlib library files from `src`.
fn earthlib_copy(src: &Path) -> tempfile::TempDir {
    let tmp = tempfile::tempdir().unwrap();
    for name in ["spectra.sli", "spectra.sli.hdr", "spectra.csv"] {
        copy(src, tmp.path(), name);
    }
    tmp
}

#[test]
fn earthlib_bad_inputs_name_the_file() {
    let Some(src) = test_data("spectra/earthlib") else {
        return;
    };
    let opts = earthlib_opts();
    // Truncated library.
    let tmp = earthlib_copy(&src);
    let sli = tmp.path().join("spectra.sli");
    let bytes = std::fs::read(&sli).unwrap();
    std::fs::write(&sli, &bytes[..bytes.len() - 4]).unwrap();
    envi_refused(
        tmp.path(),
        &opts,
        &["spectra.sli: 5227916 bytes", "= 5227920"],
    );
    // Metadata row missing.
    let tmp = earthlib_copy(&src);
    let csv = tmp.path().join("spectra.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    std::fs::write(&csv, lines[..lines.len() - 1].join("\n")).unwrap();
    let expect = ["spectra.csv: 7260 metadata rows", "lines = 7261"];
    envi_refused(tmp.path(), &opts, &expect);
    // A row with a missing field: csv:line.
    let mut broken = lines.clone();
    let cut = broken[5].rsplit_once(',').unwrap().0.to_string();
    broken[5] = &cut;
    std::fs::write(&csv, broken.join("\n")).unwrap();
    let expect = ["spectra.csv:6: 8 fields, the header has 9"];
    envi_refused(tmp.path(), &opts, &expect);
    // Unknown class column.
    let tmp = earthlib_copy(&src);
    let mut bad = opts.clone();
    bad.class_column = "LEVEL_9".into();
    let expect = ["spectra.csv: unknown class column \"LEVEL_9\""];
    envi_refused(tmp.path(), &bad, &expect);
    // Header without `byte order`, with a big-endian one, with another data type.
    let hdr = tmp.path().join("spectra.sli.hdr");
    let text = std::fs::read_to_string(&hdr).unwrap();
    let without: Vec<&str> = text
        .lines()
        .filter(|l| !l.starts_with("byte order"))
        .collect();
    std::fs::write(&hdr, without.join("\n")).unwrap();
    let expect = ["spectra.sli.hdr: header key 'byte order' is missing"];
    envi_refused(tmp.path(), &opts, &expect);
    std::fs::write(&hdr, text.replace("byte order = 0", "byte order = 1")).unwrap();
    let expect = ["spectra.sli.hdr:10: byte order = 1, expected 0"];
    envi_refused(tmp.path(), &opts, &expect);
    std::fs::write(&hdr, text.replace("data type = 4", "data type = 5")).unwrap();
    let expect = ["spectra.sli.hdr:7: data type = 5, expected 4"];
    envi_refused(tmp.path(), &opts, &expect);
}
