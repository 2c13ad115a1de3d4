//! Bad input to `convert`: each case exits non-zero with one line on stderr naming the
//! file (and line) and the problem, and leaves no output folder behind.

use std::fs;
use std::path::{Path, PathBuf};

use terrabench_e2e::terrabench;

const IMU_HEADER: &str = "time,wx,wy,wz,ax,ay,az";
const PRO_HEADER: &str = "time,velL,velR,curL,curR";

fn imu_rows(n: usize) -> String {
    let mut s = format!("{IMU_HEADER}\n");
    for k in 0..n {
        s.push_str(&format!("{},0.1,0.2,0.3,0.4,0.5,9.8\n", k as f64 * 0.02));
    }
    s
}

fn pro_rows(n: usize) -> String {
    let mut s = format!("{PRO_HEADER}\n");
    for k in 0..n {
        s.push_str(&format!("{},0.5,0.5,2.0,2.1\n", k as f64 / 15.0));
    }
    s
}

/// A valid source tree: two classes, two runs each.
fn good_source(root: &Path) -> PathBuf {
    let src = root.join("src");
    for class in ["GRASS", "GRAVEL"] {
        fs::create_dir_all(src.join(class)).unwrap();
        for run in 1..=2 {
            fs::write(
                src.join(class).join(format!("imu_{run}.csv")),
                imu_rows(200),
            )
            .unwrap();
            fs::write(src.join(class).join(format!("pro_{run}.csv")), pro_rows(60)).unwrap();
        }
    }
    src
}

/// `convert SRC --format csv-runs --out OUT`, then `extra`.
fn convert(src: &Path, out: &Path, extra: &[&str]) -> terrabench_e2e::CliOutput {
    let (src, out) = (src.to_str().unwrap(), out.to_str().unwrap());
    let mut args = vec!["convert", src, "--format", "csv-runs", "--out", out];
    args.extend_from_slice(extra);
    terrabench(&args)
}

/// Converts `src` into `root/out` and asserts the failure contract; returns stderr.
fn fails(root: &Path, src: &Path, expect: &[&str]) -> String {
    fails_with(root, src, &[], expect)
}

/// [`fails`] with `extra` flags after `convert SRC --format csv-runs --out OUT`.
fn fails_with(root: &Path, src: &Path, extra: &[&str], expect: &[&str]) -> String {
    let out = root.join("out");
    let r = convert(src, &out, extra);
    assert_ne!(r.code, Some(0), "conversion should fail");
    let err = r.stderr.trim_end();
    assert_eq!(err.lines().count(), 1, "not one line: {err}");
    assert!(err.starts_with("error: "), "{err}");
    for e in expect {
        assert!(err.contains(e), "{err:?} does not contain {e:?}");
    }
    assert!(!out.exists(), "output folder left behind");
    let leftovers: Vec<_> = fs::read_dir(root)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n.to_string_lossy().starts_with(".out"))
        .collect();
    assert!(
        leftovers.is_empty(),
        "temporary folders left behind: {leftovers:?}"
    );
    err.to_string()
}

#[test]
fn the_good_source_converts() {
    let tmp = tempfile::tempdir().unwrap();
    let src = good_source(tmp.path());
    let (err, manifest) = convert_with(tmp.path(), &src, "out", &[]);
    assert!(!manifest.is_null(), "{err}");
}

#[test]
fn missing_partner_file_is_an_error_unless_skip_incomplete() {
    let tmp = tempfile::tempdir().unwrap();
    let src = good_source(tmp.path());
    fs::remove_file(src.join("GRAVEL/pro_2.csv")).unwrap();
    fails(
        tmp.path(),
        &src,
        &["GRAVEL/imu_2.csv", "no partner file pro_2.csv"],
    );

    let (err, manifest) = convert_with(tmp.path(), &src, "out", &["--skip-incomplete"]);
    assert!(err.contains("skipped GRAVEL/imu_2.csv"), "{err}");
    assert_eq!(manifest["recordings"].as_array().unwrap().len(), 3);
    assert_eq!(manifest["import"]["skipped"][0]["path"], "GRAVEL/imu_2.csv");
}

#[test]
fn non_monotonic_and_duplicated_time() {
    let tmp = tempfile::tempdir().unwrap();
    let src = good_source(tmp.path());
    let f = src.join("GRASS/imu_1.csv");
    fs::write(
        &f,
        format!("{IMU_HEADER}\n0.0,1,1,1,1,1,1\n0.04,1,1,1,1,1,1\n0.02,1,1,1,1,1,1\n"),
    )
    .unwrap();
    fails(
        tmp.path(),
        &src,
        &["GRASS/imu_1.csv:4:", "non-monotonic time"],
    );
    fs::write(
        &f,
        format!("{IMU_HEADER}\n0.0,1,1,1,1,1,1\n0.02,1,1,1,1,1,1\n0.02,1,1,1,1,1,1\n"),
    )
    .unwrap();
    fails(
        tmp.path(),
        &src,
        &[
            "GRASS/imu_1.csv:4:",
            "duplicated time 0.02 s (same as line 3)",
        ],
    );
}

#[test]
fn nan_and_non_numeric_values_name_file_and_line() {
    let tmp = tempfile::tempdir().unwrap();
    let src = good_source(tmp.path());
    let f = src.join("GRAVEL/pro_1.csv");
    let mut text = pro_rows(60);
    text = text.replacen("0.5,0.5,2.0,2.1\n", "0.5,NaN,2.0,2.1\n", 3);
    fs::write(&f, &text).unwrap();
    fails(
        tmp.path(),
        &src,
        &["GRAVEL/pro_1.csv:2:", "column 'velR'", "not finite"],
    );
    fs::write(
        &f,
        pro_rows(60).replace(
            "0.3333333333333333,0.5,0.5,2.0",
            "0.3333333333333333,0.5,0.5,two",
        ),
    )
    .unwrap();
    fails(
        tmp.path(),
        &src,
        &[
            "GRAVEL/pro_1.csv:7:",
            "column 'curL': 'two' is not a number",
        ],
    );
}

#[test]
fn missing_required_column_and_empty_file() {
    let tmp = tempfile::tempdir().unwrap();
    let src = good_source(tmp.path());
    let f = src.join("GRASS/pro_2.csv");
    fs::write(&f, "time,velL,velR,curL\n0,1,1,1\n0.1,1,1,1\n").unwrap();
    fails(
        tmp.path(),
        &src,
        &["GRASS/pro_2.csv:1:", "missing required column 'curR'"],
    );
    fs::write(&f, "").unwrap();
    fails(tmp.path(), &src, &["GRASS/pro_2.csv", "empty file"]);
}

#[test]
fn class_folder_without_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let src = good_source(tmp.path());
    fs::create_dir(src.join("SNOW")).unwrap();
    fs::write(src.join("SNOW/notes.txt"), "nothing here").unwrap();
    fails(
        tmp.path(),
        &src,
        &["SNOW", "class folder has no complete runs"],
    );
}

/// `convert SRC --format csv-runs --out ROOT/NAME` with `extra` flags; returns the run and
/// the manifest (`Null` when it failed).
fn convert_with(
    root: &Path,
    src: &Path,
    name: &str,
    extra: &[&str],
) -> (String, serde_json::Value) {
    let out = root.join(name);
    let r = convert(src, &out, extra);
    let manifest = match r.code {
        Some(0) => serde_json::from_slice(&fs::read(out.join("dataset.json")).unwrap()).unwrap(),
        _ => serde_json::Value::Null,
    };
    (r.stderr, manifest)
}

#[test]
fn a_class_of_incomplete_runs_is_skipped_or_deselected() {
    // A public dataset's "mixed terrain" folder beside the classes, with incomplete runs.
    let tmp = tempfile::tempdir().unwrap();
    let src = good_source(tmp.path());
    fs::create_dir(src.join("MIXED")).unwrap();
    fs::write(src.join("MIXED/imu_1.csv"), imu_rows(200)).unwrap();
    fails(tmp.path(), &src, &["MIXED/imu_1.csv", "no partner file"]);

    let classes = |m: &serde_json::Value| m["classes"].as_array().unwrap().len();
    let (err, m) = convert_with(tmp.path(), &src, "skip", &["--skip-incomplete"]);
    assert!(
        err.contains("warning: skipped MIXED/: no complete run"),
        "{err}"
    );
    assert_eq!(classes(&m), 2, "{m}");
    let skipped: Vec<&str> = m["import"]["skipped"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["path"].as_str().unwrap())
        .collect();
    assert_eq!(skipped, ["MIXED/", "MIXED/imu_1.csv"]);

    let (err, m) = convert_with(tmp.path(), &src, "excl", &["--exclude-class", "MIXED"]);
    assert!(
        err.contains("warning: skipped MIXED/: class not selected"),
        "{err}"
    );
    assert_eq!(classes(&m), 2);
    let (_, m) = convert_with(tmp.path(), &src, "only", &["--classes", "GRASS"]);
    assert_eq!(m["classes"], serde_json::json!(["GRASS"]));
    assert_eq!(m["recordings"].as_array().unwrap().len(), 2);

    let (err, m) = convert_with(tmp.path(), &src, "nope", &["--exclude-class", "SAND"]);
    assert!(
        m.is_null()
            && err.contains("no class folder \"SAND\" (class folders: GRASS, GRAVEL, MIXED)"),
        "{err}"
    );
    assert!(!tmp.path().join("nope").exists());
}

#[test]
fn blank_lines_between_rows_are_errors_and_quoted_headers_read() {
    let tmp = tempfile::tempdir().unwrap();
    let src = good_source(tmp.path());
    let f = src.join("GRASS/imu_1.csv");
    let mut lines: Vec<String> = imu_rows(200).lines().map(String::from).collect();
    lines.insert(3, String::new());
    fs::write(&f, lines.join("\n")).unwrap();
    fails(
        tmp.path(),
        &src,
        &["GRASS/imu_1.csv:4:", "blank line between data rows"],
    );

    // Trailing blank lines and a header quoted by a spreadsheet are fine.
    let quoted = IMU_HEADER
        .split(',')
        .map(|c| format!("\"{c}\""))
        .collect::<Vec<_>>()
        .join(",");
    fs::write(
        &f,
        format!("{}\n\n\n", imu_rows(200).replacen(IMU_HEADER, &quoted, 1)),
    )
    .unwrap();
    let (err, m) = convert_with(tmp.path(), &src, "ok", &[]);
    assert!(!m.is_null(), "{err}");
}

#[test]
fn unreadable_source() {
    let tmp = tempfile::tempdir().unwrap();
    let missing = tmp.path().join("does-not-exist");
    fails(
        tmp.path(),
        &missing,
        &["does-not-exist", "No such file or directory"],
    );
    // A directory where a CSV file is expected cannot be read as a file.
    let src = good_source(tmp.path());
    fs::remove_file(src.join("GRASS/imu_2.csv")).unwrap();
    fs::create_dir(src.join("GRASS/imu_2.csv")).unwrap();
    fails(tmp.path(), &src, &["GRASS/imu_2.csv"]);
    // Bytes that are not text.
    fs::remove_dir(src.join("GRASS/imu_2.csv")).unwrap();
    fs::write(
        src.join("GRASS/imu_2.csv"),
        [IMU_HEADER.as_bytes(), b"\n0,\xff\xfe,1,1,1,1,1\n"].concat(),
    )
    .unwrap();
    fails(tmp.path(), &src, &["GRASS/imu_2.csv:2:", "not UTF-8"]);
}

#[test]
fn existing_output_is_refused_unless_force() {
    let tmp = tempfile::tempdir().unwrap();
    let src = good_source(tmp.path());
    let out = tmp.path().join("out");
    fs::create_dir(&out).unwrap();
    fs::write(out.join("keep.txt"), "mine").unwrap();
    let r = convert(&src, &out, &[]);
    assert_ne!(r.code, Some(0));
    assert!(
        r.stderr
            .contains("output already exists (pass --force to replace it)"),
        "{}",
        r.stderr
    );
    assert_eq!(
        fs::read_to_string(out.join("keep.txt")).unwrap(),
        "mine",
        "existing output touched"
    );

    // --force never replaces a folder that is not a dataset.
    let convert = |out: &Path, force: bool| {
        let mut args = vec![
            "convert".to_string(),
            src.to_str().unwrap().into(),
            "--format".into(),
            "csv-runs".into(),
            "--out".into(),
            out.to_str().unwrap().into(),
        ];
        if force {
            args.push("--force".into());
        }
        terrabench(&args.iter().map(String::as_str).collect::<Vec<_>>())
    };
    let r = convert(&out, true);
    assert_ne!(r.code, Some(0));
    assert!(r.stderr.contains("it is not a dataset"), "{}", r.stderr);
    assert_eq!(fs::read_to_string(out.join("keep.txt")).unwrap(), "mine");

    // It replaces a dataset only with a complete one: a failing conversion keeps it.
    let ds = tmp.path().join("ds");
    assert_eq!(convert(&ds, false).code, Some(0));
    let manifest = fs::read(ds.join("dataset.json")).unwrap();
    fs::write(src.join("GRASS/imu_1.csv"), "").unwrap();
    assert_ne!(convert(&ds, true).code, Some(0));
    assert_eq!(
        fs::read(ds.join("dataset.json")).unwrap(),
        manifest,
        "a failed --force conversion destroyed the old output"
    );
    fs::write(src.join("GRASS/imu_2.csv"), imu_rows(300)).unwrap();
    fs::write(src.join("GRASS/imu_1.csv"), imu_rows(200)).unwrap();
    assert_eq!(convert(&ds, true).code, Some(0));
    assert_ne!(
        fs::read(ds.join("dataset.json")).unwrap(),
        manifest,
        "replaced"
    );
}

#[test]
fn inconsistent_rate_is_an_error() {
    let tmp = tempfile::tempdir().unwrap();
    let src = good_source(tmp.path());
    let mut s = format!("{IMU_HEADER}\n");
    for k in 0..100 {
        s.push_str(&format!("{},0.1,0.2,0.3,0.4,0.5,9.8\n", k as f64 * 0.01));
    }
    fs::write(src.join("GRAVEL/imu_2.csv"), s).unwrap();
    fails(
        tmp.path(),
        &src,
        &[
            "GRAVEL/imu_2.csv",
            "inferred rate 100.000 Hz differs from the other imu files (50.000 Hz)",
        ],
    );
}

#[test]
fn flags_of_other_formats_are_refused_by_name() {
    let tmp = tempfile::tempdir().unwrap();
    let src = good_source(tmp.path());
    for (flags, expect) in [
        (
            &["--salvage"][..],
            "--salvage applies to --format mcap, ros1-bag only",
        ),
        (
            &["--tiles", "4x3"],
            "--tiles applies to --format image-folder only",
        ),
        (
            &["--label", "GRASS"],
            "--label applies to --format mcap, ros1-bag only",
        ),
        (
            &["--labels", "l.csv"],
            "--labels applies to --format mcap, ros1-bag, per-sample only",
        ),
        (
            &["--class-column", "X"],
            "--class-column applies to --format envi-sli only",
        ),
        (
            &["--imu-rate-hz", "50"],
            "--imu-rate-hz applies to --format per-sample only",
        ),
    ] {
        let read_as = "(this source is read as --format csv-runs)";
        fails_with(tmp.path(), &src, flags, &[expect, read_as]);
    }
}

#[test]
fn a_source_whose_format_cannot_be_detected_lists_the_formats_to_name() {
    let tmp = tempfile::tempdir().unwrap();
    let src = good_source(tmp.path());
    let out = tmp.path().join("out");
    let r = terrabench(&[
        "convert",
        src.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_ne!(r.code, Some(0));
    let err = r.stderr.trim_end();
    assert_eq!(err.lines().count(), 1, "not one line: {err}");
    for part in [
        "holds neither an MCAP file nor a ROS 1 bag, so its format cannot be detected",
        "pass --format (csv-runs, usgs-ascii, envi-sli, image-folder, per-sample)",
    ] {
        assert!(err.contains(part), "{err:?} lacks {part:?}");
    }
    assert!(!out.exists(), "output folder left behind");
}

#[test]
fn a_budget_too_small_for_the_largest_run_is_refused_before_writing() {
    let tmp = tempfile::tempdir().unwrap();
    let src = good_source(tmp.path());
    let expect = ["memory budget", "converting the run of", "imu_1.csv"];
    fails_with(tmp.path(), &src, &["--max-memory", "1K"], &expect);
    // A budget that holds one run converts, to the same bytes as without one.
    let (unbudgeted, budgeted) = (tmp.path().join("a"), tmp.path().join("b"));
    assert_eq!(convert(&src, &unbudgeted, &[]).code, Some(0));
    assert_eq!(
        convert(&src, &budgeted, &["--max-memory", "64M"]).code,
        Some(0)
    );
    for file in ["dataset.json", "shards/imu.parquet", "shards/wheel.parquet"] {
        let read = |d: &Path| fs::read(d.join(file)).unwrap();
        assert_eq!(read(&unbudgeted), read(&budgeted), "{file}");
    }
}
