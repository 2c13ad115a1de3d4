//! A dataset in which one recording is a sample-exact prefix of another (CSV runs, the
//! copy written from the first lines of the original): `inspect` lists the pair; `split`
//! (partition and grouped) keeps it on one side of every fold, records it, and the audit
//! accepts the split; a split made blind to the copy is refused, and the refusal names
//! the option that drops it; `convert --exclude-recording` drops it, the manifest says
//! why, and an unknown id is refused with nothing written.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use terrabench_dataset::splits::{make_split, Fold, Protocol, Side, SplitFile, SplitParams};
use terrabench_dataset::{Dataset, Manifest};
use terrabench_e2e::path_str as s;
use terrabench_e2e::{terrabench, terrabench_ok, write_task, SVM_ONLY};

/// The original and its copy (the copy's first 60 % of samples are the original's).
const ORIGINAL: &str = "GRASS/1";
const COPY: &str = "GRASS/4";

/// A noisy value from `(run, row, column)`.
fn noise(run: u64, row: u64, col: u64) -> f64 {
    let mut x = run.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (row << 8) ^ col;
    x ^= x >> 31;
    x = x.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x ^= x >> 29;
    (x % 100_000) as f64 / 100_000.0 - 0.5
}

/// The lines of a run's CSV of `rows` rows at `rate` Hz with `header`'s columns.
fn run_csv(header: &str, run: u64, rate: f64, rows: u64) -> Vec<String> {
    let cols = header.split(',').count() as u64 - 1;
    let mut lines = vec![header.to_string()];
    for r in 0..rows {
        let values: Vec<String> = (0..cols)
            .map(|c| format!("{:.6}", noise(run, r, c) + c as f64))
            .collect();
        lines.push(format!("{},{}", r as f64 / rate, values.join(",")));
    }
    lines
}

/// Writes `src/CLASS/{imu,pro}_K.csv`: three 30 s runs per class, then `GRASS/4`, a copy
/// of the first 18 s of `GRASS/1`.
fn write_runs(src: &Path) {
    let files = [
        ("imu", "time,wx,wy,wz,ax,ay,az", 50.0),
        ("pro", "time,velL,velR,curL,curR", 15.0),
    ];
    for (c, class) in ["GRASS", "SAND"].iter().enumerate() {
        std::fs::create_dir_all(src.join(class)).unwrap();
        for k in 1..=3u64 {
            for (stem, header, rate) in files {
                let lines = run_csv(header, 10 * c as u64 + k, rate, (30.0 * rate) as u64);
                let path = src.join(class).join(format!("{stem}_{k}.csv"));
                std::fs::write(path, lines.join("\n") + "\n").unwrap();
            }
        }
    }
    for (stem, _, rate) in files {
        let original = std::fs::read_to_string(src.join(format!("GRASS/{stem}_1.csv"))).unwrap();
        let keep = 1 + (18.0 * rate) as usize;
        let prefix: Vec<&str> = original.lines().take(keep).collect();
        std::fs::write(
            src.join(format!("GRASS/{stem}_4.csv")),
            prefix.join("\n") + "\n",
        )
        .unwrap();
    }
}

/// `dir/src` written and converted into `dir/ds` with `extra` flags.
fn dataset(dir: &Path, extra: &[&str]) -> PathBuf {
    let (src, ds) = (dir.join("src"), dir.join("ds"));
    write_runs(&src);
    let (src_s, ds_s) = (s(&src), s(&ds));
    let mut args = vec!["convert", &src_s, "--format", "csv-runs"];
    args.extend_from_slice(&["--out", &ds_s, "--name", "copies"]);
    args.extend_from_slice(extra);
    terrabench_ok(&args);
    ds
}

/// The side of the segment `[start_ns, end_ns)` of `recording` in `fold` (`None`: in
/// no list).
fn side_of(fold: &Fold, recording: &str, start_ns: i64, end_ns: i64) -> Option<Side> {
    [
        (Side::Train, &fold.train),
        (Side::Validation, &fold.validation),
        (Side::Test, &fold.test),
    ]
    .into_iter()
    .find(|(_, list)| {
        list.iter()
            .any(|g| g.recording == recording && (g.start_ns, g.end_ns) == (start_ns, end_ns))
    })
    .map(|(side, _)| side)
}

/// Per fold, the sides (names, sorted) the segments of `recording` are on.
fn sides_of(split: &SplitFile, recording: &str) -> Vec<BTreeSet<&'static str>> {
    split
        .folds
        .iter()
        .map(|f| {
            let all = f.train.iter().chain(&f.validation).chain(&f.test);
            all.filter(|g| g.recording == recording)
                .filter_map(|g| side_of(f, recording, g.start_ns, g.end_ns))
                .map(Side::name)
                .collect()
        })
        .collect()
}

/// The end of `recording`'s segment in `fold` (grouped: one segment per recording).
fn fold_end(fold: &Fold, recording: &str) -> i64 {
    let all = fold.train.iter().chain(&fold.validation).chain(&fold.test);
    all.filter(|g| g.recording == recording)
        .map(|g| g.end_ns)
        .max()
        .unwrap_or(0)
}

#[test]
fn inspect_lists_a_recording_copied_as_a_prefix_of_another() {
    let tmp = tempfile::tempdir().unwrap();
    let ds = dataset(tmp.path(), &[]);
    let text = terrabench_ok(&["inspect", &s(&ds)]);
    assert!(
        text.contains(&format!("recordings {ORIGINAL} and {COPY} share")),
        "{text}"
    );
    assert!(text.contains("--exclude-recording"), "{text}");
    let json: serde_json::Value =
        serde_json::from_str(&terrabench_ok(&["inspect", &s(&ds), "--json"])).unwrap();
    let pairs = json["shared_content"].as_array().unwrap();
    assert_eq!(pairs.len(), 1, "{pairs:?}");
    assert_eq!(
        (&pairs[0]["a"], &pairs[0]["b"]),
        (&ORIGINAL.into(), &COPY.into())
    );
    // All of the copy's samples but its blocks' ragged ends: 18 s at 50 Hz and 15 Hz.
    let samples = pairs[0]["samples"].as_u64().unwrap();
    assert!((900..=1170).contains(&samples), "{samples} shared samples");
}

#[test]
fn split_keeps_the_copies_on_one_side_under_both_protocols_and_the_audit_accepts_it() {
    let tmp = tempfile::tempdir().unwrap();
    dataset(tmp.path(), &[]);
    let ds = s(&tmp.path().join("ds"));
    for (name, protocol) in [
        (
            "partition",
            &["--protocol", "partition", "--partition-s", "5"][..],
        ),
        ("grouped", &["--protocol", "grouped"][..]),
    ] {
        let file = tmp.path().join(format!("{name}.json"));
        let file_s = s(&file);
        let mut args = vec!["split", ds.as_str(), "--folds", "3", "--seed", "5"];
        args.extend_from_slice(protocol);
        args.extend_from_slice(&["--validation-fraction", "0.3", "--out", &file_s]);
        let out = terrabench(&args);
        assert_eq!(out.code, Some(0), "{name}: {}", out.stderr);
        out.assert_stderr_contains(&[ORIGINAL, COPY, "--exclude-recording"]);
        let split = SplitFile::read(&file).unwrap();
        assert_eq!(split.shared_content.len(), 1, "{name}");
        assert_eq!(split.shared_content[0].recordings, [ORIGINAL, COPY]);
        // The copy's timestamps are the original's: every segment of the copy is on the
        // side of the original's segment over the same span (partition), or the two
        // recordings are on the same sides (grouped).
        for fold in &split.folds {
            let copies = fold.train.iter().chain(&fold.validation).chain(&fold.test);
            for g in copies.filter(|g| g.recording == COPY) {
                let copy = side_of(fold, COPY, g.start_ns, g.end_ns);
                let original = match name {
                    "grouped" => side_of(fold, ORIGINAL, g.start_ns, fold_end(fold, ORIGINAL)),
                    _ => side_of(fold, ORIGINAL, g.start_ns, g.end_ns),
                };
                assert_eq!(copy, original, "{name} fold {}: {g}", fold.index);
            }
        }
        if name == "grouped" {
            assert_eq!(sides_of(&split, COPY), sides_of(&split, ORIGINAL));
        }
        let task = write_task(tmp.path(), "ds", &format!("{name}.json"), "", SVM_ONLY);
        let audit = terrabench(&["audit", &s(&task)]);
        assert_eq!(audit.code, Some(0), "{name}: {}", audit.stderr);
        assert!(
            audit.stdout.contains("on the same side of every fold"),
            "{}",
            audit.stdout
        );
    }
}

#[test]
fn a_split_blind_to_the_copy_is_refused_and_the_audit_says_what_to_do() {
    let tmp = tempfile::tempdir().unwrap();
    let ds = dataset(tmp.path(), &[]);
    let manifest: Manifest = Dataset::open_manifest(&ds).unwrap();
    let params = SplitParams {
        protocol: Protocol::Grouped,
        folds: 3,
        seed: 5,
        validation_fraction: 0.0,
    };
    // Seeds until the blind deal puts the copies in different folds.
    let blind = (0..64)
        .map(|seed| {
            make_split(
                &manifest,
                &SplitParams {
                    seed,
                    ..params.clone()
                },
                &[],
            )
            .unwrap()
        })
        .find(|split| sides_of(split, ORIGINAL) != sides_of(split, COPY))
        .expect("a seed that separates the copies");
    blind.write(&tmp.path().join("blind.json")).unwrap();
    let task = write_task(tmp.path(), "ds", "blind.json", "", SVM_ONLY);
    let audit = terrabench(&["audit", &s(&task)]);
    assert_ne!(audit.code, Some(0), "{}", audit.stdout);
    audit.assert_stderr_contains(&[
        ORIGINAL,
        COPY,
        "share raw samples",
        "terrabench split",
        "--exclude-recording",
    ]);
}

#[test]
fn import_exclude_recording_drops_the_copy_and_the_manifest_says_why() {
    let tmp = tempfile::tempdir().unwrap();
    let ds = dataset(
        tmp.path(),
        &["--exclude-recording", "GRASS/4=the first 18 s of GRASS/1"],
    );
    let m = Dataset::open(&ds).unwrap().manifest;
    assert!(m.recording_index(COPY).is_none());
    assert_eq!(m.recordings.len(), 6);
    let excluded = &m.import.excluded_recordings;
    assert_eq!(excluded.len(), 1);
    assert_eq!(
        (excluded[0].recording.as_str(), excluded[0].why.as_str()),
        (COPY, "the first 18 s of GRASS/1")
    );
    let text = terrabench_ok(&["inspect", &s(&ds), "--json"]);
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(json["shared_content"], serde_json::json!([]));
    // The same source converted without the copy's files: the same recordings and shards.
    let bare = tmp.path().join("bare");
    std::fs::create_dir_all(bare.join("src")).unwrap();
    write_runs(&bare.join("src"));
    for stem in ["imu", "pro"] {
        std::fs::remove_file(bare.join(format!("src/GRASS/{stem}_4.csv"))).unwrap();
    }
    let bare_ds = bare.join("ds");
    terrabench_ok(&[
        "convert",
        &s(&bare.join("src")),
        "--format",
        "csv-runs",
        "--out",
        &s(&bare_ds),
        "--name",
        "copies",
    ]);
    let b = Dataset::open(&bare_ds).unwrap().manifest;
    assert_eq!(m.recordings, b.recordings);
    assert_eq!(m.labels, b.labels);
    let sha = |m: &Manifest| {
        m.shards
            .iter()
            .map(|x| x.sha256.clone())
            .collect::<Vec<_>>()
    };
    assert_eq!(sha(&m), sha(&b));
}

#[test]
fn import_exclude_recording_of_an_unknown_id_is_refused_naming_it_with_nothing_written() {
    let tmp = tempfile::tempdir().unwrap();
    let src = tmp.path().join("src");
    write_runs(&src);
    let ds = tmp.path().join("ds");
    let out = terrabench(&[
        "convert",
        &s(&src),
        "--format",
        "csv-runs",
        "--out",
        &s(&ds),
        "--exclude-recording",
        "GRASS/9",
    ]);
    assert_ne!(out.code, Some(0));
    out.assert_stderr_contains(&["\"GRASS/9\"", "no such recording", "GRASS/4"]);
    assert!(!ds.exists());
    let left: Vec<_> = std::fs::read_dir(tmp.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(left, ["src"], "left behind: {left:?}");
}
