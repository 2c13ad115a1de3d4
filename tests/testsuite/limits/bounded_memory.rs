//! Streaming bag conversion: `convert --format mcap` writes the same bytes as
//! the in-memory import, restarts with fewer columns when a later bag lacks optional
//! values, and its peak memory follows the largest recording, not the archive: 3 seeds of
//! the synthetic default (about 400 MB of bags) convert under a virtual-memory limit the
//! in-memory path exceeds, peak under 400 MB RSS, within 30 % of the 1-seed peak; and
//! `bench --model svm-paper001`, which reads one recording at a time, keeps the same
//! bounds on those datasets; `export` of raw samples, which also reads one recording at a
//! time but holds its output, stays under 300 MB and grows with its columns only; and
//! `inspect` and the flag form of `fmm-paper000` run on 3 seeds under a 300,000 kB
//! virtual-memory limit.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use terrabench_core::NoProgress;
use terrabench_dataset::importers::{import_mcap, BagOptions, Labels};
use terrabench_dataset::ros2::{self, Header, Imu, JointState, RosMessage, Time, Vector3};
use terrabench_dataset::{write_dataset, Dataset, SensorKind};
use terrabench_e2e::path_str as s;
use terrabench_e2e::{synth, terrabench, terrabench_bin, terrabench_ok};

/// Every file of the dataset folder `ds` (relative path → bytes).
fn files(ds: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = dir_files(ds, ds);
    out.append(&mut dir_files(ds, &ds.join("shards")));
    out
}

/// The files directly in `dir` (path relative to `root` → bytes).
fn dir_files(root: &Path, dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_file() {
            let rel = p.strip_prefix(root).unwrap().to_string_lossy().into_owned();
            out.insert(rel, std::fs::read(&p).unwrap());
        }
    }
    out
}

/// `convert SRC --format mcap --out OUT` (the streaming path) with `extra` flags, and the
/// in-memory import of the same source written by `write_dataset` into `mem`; asserts
/// both folders hold the same bytes.
fn same_as_in_memory(src: &Path, labels: Labels, extra: &[&str], out: &Path, mem: &Path) {
    let mut args = vec!["convert", src.to_str().unwrap(), "--format", "mcap"];
    args.extend_from_slice(extra);
    args.extend_from_slice(&["--name", "ds", "--out", out.to_str().unwrap()]);
    terrabench_ok(&args);
    let opts = BagOptions {
        name: "ds".into(),
        version: "1.0.0".into(),
        topics: None,
        labels,
    };
    let imported = import_mcap(src, &opts, &NoProgress).unwrap();
    write_dataset(mem, false, imported.manifest, &imported.tables).unwrap();
    let (a, b) = (files(out), files(mem));
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "same files"
    );
    for (name, bytes) in &a {
        assert!(
            bytes == &b[name],
            "{name} differs from the in-memory import's"
        );
    }
}

#[test]
fn streamed_conversion_is_byte_identical_to_the_in_memory_import() {
    let tmp = tempfile::tempdir().unwrap();
    let bags = tmp.path().join("bags");
    synth(&bags, "tiny", 7);
    let labels = bags.join("labels.csv");
    same_as_in_memory(
        &bags,
        Labels::Csv(labels.clone()),
        &["--labels", &s(&labels)],
        &tmp.path().join("streamed"),
        &tmp.path().join("in-memory"),
    );
}

/// A 100 Hz IMU-only bag of 200 messages, with an orientation in every message or in
/// none (covariance[0] = -1 marks it missing).
fn imu_bag(path: &Path, orientation: bool) {
    bag(path, orientation, 10_000_000, None);
}

/// An IMU bag of 200 messages every `period_ns`, with or without orientation, and with
/// `joints` a JointState topic of those joints on every fifth message.
fn bag(path: &Path, orientation: bool, period_ns: i64, joints: Option<&[&str]>) {
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .create(file)
        .unwrap();
    let schema = w
        .add_schema(Imu::NAME, "ros2msg", Imu::schema().as_bytes())
        .unwrap();
    let ch = w
        .add_channel(schema, "/imu", "cdr", &BTreeMap::new())
        .unwrap();
    let js_schema = w
        .add_schema(JointState::NAME, "ros2msg", JointState::schema().as_bytes())
        .unwrap();
    let js_ch = w
        .add_channel(js_schema, "/wheels", "cdr", &BTreeMap::new())
        .unwrap();
    for k in 0..200u32 {
        let t = 1_700_000_000_000_000_000i64 + k as i64 * period_ns;
        let mut orientation_covariance = [0.0; 9];
        if !orientation {
            orientation_covariance[0] = -1.0;
        }
        let imu = Imu {
            header: Header {
                stamp: Time::from_ns(t),
                frame_id: "imu".into(),
            },
            orientation_covariance,
            angular_velocity: Vector3 {
                x: k as f64,
                y: 0.5,
                z: -0.5,
            },
            linear_acceleration: Vector3 {
                x: 0.1,
                y: 0.2,
                z: 9.8,
            },
            ..Default::default()
        };
        let header = mcap::records::MessageHeader {
            channel_id: ch,
            sequence: k,
            log_time: t as u64,
            publish_time: t as u64,
        };
        w.write_to_known_channel(&header, &ros2::encode(&imu))
            .unwrap();
        if let Some(joints) = joints.filter(|_| k % 5 == 0) {
            let js = JointState {
                header: Header {
                    stamp: Time::from_ns(t),
                    frame_id: "base".into(),
                },
                name: joints.iter().map(|j| j.to_string()).collect(),
                velocity: vec![0.5; joints.len()],
                effort: vec![2.0; joints.len()],
                ..Default::default()
            };
            let header = mcap::records::MessageHeader {
                channel_id: js_ch,
                sequence: k,
                log_time: t as u64,
                publish_time: t as u64,
            };
            w.write_to_known_channel(&header, &ros2::encode(&js))
                .unwrap();
        }
    }
    w.finish().unwrap();
}

#[test]
fn a_bag_without_orientation_gives_the_in_memory_columns_in_either_order() {
    let tmp = tempfile::tempdir().unwrap();
    // `a` is written first. With an orientation in `a` only, the shard started with 10
    // columns must end with 6 (a second pass); with one in `b` only, it has 6 from the
    // start.
    for (name, a_has, b_has) in [("first", true, false), ("second", false, true)] {
        let bags = tmp.path().join(name);
        std::fs::create_dir(&bags).unwrap();
        imu_bag(&bags.join("a.mcap"), a_has);
        imu_bag(&bags.join("b.mcap"), b_has);
        let out = tmp.path().join(format!("{name}-streamed"));
        same_as_in_memory(
            &bags,
            Labels::Whole("grass".into()),
            &["--label", "grass"],
            &out,
            &tmp.path().join(format!("{name}-in-memory")),
        );
        let ds = Dataset::open(&out).unwrap();
        assert_eq!(ds.table(SensorKind::Imu).unwrap().channels.len(), 6);
    }
}

/// `convert BAGS --format mcap --label grass --out OUT` fails with `expect` in its
/// message and leaves no `OUT`.
fn refused(bags: &Path, out: &Path, expect: &str) {
    let r = terrabench(&[
        "convert",
        &s(bags),
        "--format",
        "mcap",
        "--label",
        "grass",
        "--out",
        &s(out),
    ]);
    assert_ne!(r.code, Some(0), "converted {}", bags.display());
    assert!(r.stderr.contains(expect), "no {expect:?} in\n{}", r.stderr);
    assert!(!out.exists(), "nothing published");
}

#[test]
fn checks_across_bags_still_refuse_while_streaming() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("never");
    // Other joints in the second bag: its wheel channels differ from the first bag's.
    let joints = tmp.path().join("joints");
    std::fs::create_dir(&joints).unwrap();
    bag(
        &joints.join("a.mcap"),
        true,
        10_000_000,
        Some(&["left", "right"]),
    );
    bag(&joints.join("b.mcap"), true, 10_000_000, Some(&["l", "r"]));
    refused(&joints, &out, "b.mcap: sensor wheel has channels");
    // A bag sampled at half the others' rate, found only after two bags were written.
    let rates = tmp.path().join("rates");
    std::fs::create_dir(&rates).unwrap();
    for name in ["a", "b", "c"] {
        imu_bag(&rates.join(format!("{name}.mcap")), true);
    }
    bag(&rates.join("d.mcap"), true, 20_000_000, None);
    refused(&rates, &out, "differs from the other imu files");
    // Two bags that give one recording id, refused before any is decoded.
    let twice = tmp.path().join("twice");
    std::fs::create_dir_all(twice.join("a")).unwrap();
    imu_bag(&twice.join("a.mcap"), true);
    imu_bag(&twice.join("a/a.mcap"), true);
    refused(&twice, &out, "two bags give the recording id \"a\"");
}

/// Peak RSS (bytes) and wall time of `convert --format mcap` of `src` (with its
/// `labels.csv`) into `out` with `extra` arguments, run under `ulimit -v limit_kb` with
/// two decoding threads.
fn convert_limited(src: &Path, out: &Path, limit_kb: u64, extra: &[&str]) -> (u64, f64) {
    let labels = src.join("labels.csv");
    let (src, labels, out) = (s(src), s(&labels), s(out));
    let mut args = vec![
        "convert", &src, "--format", "mcap", "--labels", &labels, "--out", &out, "--json",
    ];
    args.extend_from_slice(extra);
    let summary: serde_json::Value = serde_json::from_slice(&run_limited(&args, limit_kb)).unwrap();
    (
        summary["peak_rss_bytes"]
            .as_u64()
            .expect("peak RSS on Linux"),
        summary["elapsed_s"].as_f64().unwrap(),
    )
}

/// `terrabench ARGS` under `ulimit -v limit_kb` with two worker threads (each thread adds
/// a stack and a malloc arena to the virtual size: the count is fixed); asserts it
/// succeeds and returns its stdout.
fn run_limited(args: &[&str], limit_kb: u64) -> Vec<u8> {
    let run = Command::new("bash")
        .args(["-c", &format!("ulimit -v {limit_kb} && exec \"$0\" \"$@\"")])
        .arg(terrabench_bin())
        .args(args)
        .env("RAYON_NUM_THREADS", "2")
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "terrabench {args:?} under ulimit -v {limit_kb} failed: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    run.stdout
}

/// `seeds` of the synthetic default in `dir/seedN/` with one `labels.csv` naming
/// `seedN/<bag>`.
fn default_seeds(dir: &Path, seeds: &[u64]) -> PathBuf {
    std::fs::create_dir(dir).unwrap();
    let mut labels = String::from("bag,start_s,end_s,terrain\n");
    for &seed in seeds {
        let sub = dir.join(format!("seed{seed}"));
        synth(&sub, "default", seed);
        let own = sub.join("labels.csv");
        let text = std::fs::read_to_string(&own).unwrap();
        for line in text.lines().skip(1) {
            labels.push_str(&format!("seed{seed}/{line}\n"));
        }
        std::fs::remove_file(own).unwrap();
    }
    std::fs::write(dir.join("labels.csv"), labels).unwrap();
    dir.to_path_buf()
}

/// The task of `svm-paper001` on `ds` with 2 s windows and stride (`dir/task.toml`),
/// after splitting `ds` into 4 grouped folds (`dir/split.json`).
fn svm_task(ds: &Path, dir: &Path) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let split = dir.join("split.json");
    terrabench_ok(&[
        "split",
        &s(ds),
        "--protocol",
        "grouped",
        "--folds",
        "4",
        "--seed",
        "21",
        "--out",
        &s(&split),
    ]);
    let task = dir.join("task.toml");
    let toml = format!(
        "name = \"bounded\"\n[dataset]\npath = {:?}\n[split]\npath = {:?}\n[windows]\n\
         length_s = [2.0]\nstride_s = 2.0\n[[models]]\npreset = \"svm-paper001\"\n",
        s(ds),
        s(&split)
    );
    std::fs::write(&task, toml).unwrap();
    task
}

/// The budget `bench` runs under in [`bench_and_export_peaks`]: above what the 1-seed run
/// needs, below what the 3-seed run takes without one (about 47 and 115 MB).
const BENCH_BUDGET: &str = "64M";

/// Peak RSS (bytes) of one run of `bench` and `export` of a task.
struct Peaks {
    /// `bench TASK` (`results.json`'s `timing.peak_rss_bytes`).
    bench: u64,
    /// The same under `--max-memory` [`BENCH_BUDGET`].
    budgeted: u64,
    /// `export TASK --features moments` (`--json`'s `peak_rss_bytes`).
    moments: u64,
    /// `export TASK` of raw samples (`--json`'s `peak_rss_bytes`).
    raw: u64,
    /// Bytes of the raw export's columns in memory: windows × values per window × 4.
    raw_columns: u64,
}

/// [`Peaks`] of `bench` (without and with a budget, asserting the same predictions) and
/// `export` (features and raw) of `task`, with two worker threads.
fn bench_and_export_peaks(task: &Path, dir: &Path) -> Peaks {
    let run = |args: &[&str]| {
        let out = Command::new(terrabench_bin())
            .args(args)
            .env("RAYON_NUM_THREADS", "2")
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "terrabench {args:?} failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        out.stdout
    };
    let peak = |run_dir: &Path| {
        let results: serde_json::Value =
            serde_json::from_slice(&std::fs::read(run_dir.join("results.json")).unwrap()).unwrap();
        let timing = &results["timing"];
        (
            timing["peak_rss_bytes"]
                .as_u64()
                .expect("peak RSS on Linux"),
            timing["max_memory_bytes"].as_u64(),
        )
    };
    let (run_dir, budgeted) = (dir.join("run"), dir.join("run-budget"));
    run(&["bench", &s(task), "--out", &s(&run_dir)]);
    run(&[
        "bench",
        &s(task),
        "--max-memory",
        BENCH_BUDGET,
        "--out",
        &s(&budgeted),
    ]);
    let (bench, none) = peak(&run_dir);
    let (bench_budget, budget) = peak(&budgeted);
    assert_eq!((none, budget), (None, Some(64 << 20)));
    // The budget shrinks the kernel cache, never the fit: the same prediction files.
    let predictions = |d: &Path| dir_files(d, &d.join("predictions"));
    assert_eq!(
        predictions(&run_dir),
        predictions(&budgeted),
        "{}",
        task.display()
    );
    let summary = run(&[
        "export",
        &s(task),
        "--features",
        "moments",
        "--json",
        "--out",
        &s(&dir.join("export")),
    ]);
    let summary: serde_json::Value = serde_json::from_slice(&summary).unwrap();
    let moments = summary["peak_rss_bytes"]
        .as_u64()
        .expect("peak RSS on Linux");
    let summary = run(&[
        "export",
        &s(task),
        "--json",
        "--out",
        &s(&dir.join("export-raw")),
    ]);
    let summary: serde_json::Value = serde_json::from_slice(&summary).unwrap();
    let raw = summary["peak_rss_bytes"]
        .as_u64()
        .expect("peak RSS on Linux");
    let per_window: u64 = summary["task"]["columns"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["length"].as_u64().unwrap())
        .sum();
    let fold = &summary["task"]["folds"][0];
    let windows: u64 = ["train", "validation", "test"]
        .iter()
        .map(|side| fold[side][1].as_u64().unwrap())
        .sum();
    Peaks {
        bench,
        budgeted: bench_budget,
        moments,
        raw,
        raw_columns: windows * per_window * 4,
    }
}

/// Asserts the 3-seed peak is under 400 MB and within 30 % of the 1-seed peak.
fn bounded(what: &str, rss1: u64, rss3: u64) {
    let mb = |b: u64| b as f64 / 1e6;
    assert!(
        rss3 < 400_000_000,
        "{what}: 3 seeds peak at {:.1} MB",
        mb(rss3)
    );
    let growth = (rss3 as f64 - rss1 as f64) / rss1 as f64;
    assert!(
        growth.abs() < 0.30,
        "{what}: peak RSS 1 seed {:.1} MB, 3 seeds {:.1} MB: {:.0} % apart",
        mb(rss1),
        mb(rss3),
        growth * 100.0
    );
}

/// Conversion and `bench` alike: peak memory follows the largest recording,
/// not the dataset.
#[test]
fn convert_and_bench_peak_memory_follow_the_largest_recording() {
    let tmp = tempfile::tempdir().unwrap();
    let three = default_seeds(&tmp.path().join("three"), &[1, 2, 3]);
    let one = tmp.path().join("one");
    std::fs::create_dir_all(one.join("seed1")).unwrap();
    for e in std::fs::read_dir(three.join("seed1")).unwrap() {
        let p = e.unwrap().path();
        std::fs::hard_link(&p, one.join("seed1").join(p.file_name().unwrap())).unwrap();
    }
    let labels = std::fs::read_to_string(three.join("labels.csv")).unwrap();
    let seed1: String = labels
        .lines()
        .filter(|l| !l.starts_with("seed2/") && !l.starts_with("seed3/"))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(one.join("labels.csv"), seed1).unwrap();

    // 625 MB of address space: enough for the streaming path with two threads, well
    // short of what the in-memory path needs for 3 seeds (over 1 GB resident).
    let limit_kb = 625_000;
    let (rss1, s1) = convert_limited(&one, &tmp.path().join("ds1"), limit_kb, &[]);
    let (rss3, s3) = convert_limited(&three, &tmp.path().join("ds3"), limit_kb, &[]);
    let mb = |b: u64| b as f64 / 1e6;
    eprintln!(
        "convert peak RSS: 1 seed {:.1} MB ({s1:.2} s), 3 seeds {:.1} MB ({s3:.2} s)",
        mb(rss1),
        mb(rss3)
    );
    bounded("convert", rss1, rss3);
    // The 3-seed dataset is whole: every recording of the 3 seeds, opened and checked.
    let ds = Dataset::open_manifest(&tmp.path().join("ds3")).unwrap();
    assert_eq!(
        ds.recordings.len(),
        3 * Dataset::open_manifest(&tmp.path().join("ds1"))
            .unwrap()
            .recordings
            .len()
    );

    // A budget admitting one bag at a time gives the same bytes with less memory; one
    // that cannot hold the largest bag is refused before anything is written.
    let budgeted = tmp.path().join("ds1-budget");
    let (rss_budget, _) = convert_limited(&one, &budgeted, limit_kb, &["--max-memory", "40M"]);
    assert_eq!(files(&budgeted), files(&tmp.path().join("ds1")));
    assert!(rss_budget < rss1, "budgeted {rss_budget} against {rss1}");
    let refused = terrabench(&[
        "convert",
        &s(&one),
        "--format",
        "mcap",
        "--labels",
        &s(&one.join("labels.csv")),
        "--max-memory",
        "16M",
        "--out",
        &s(&tmp.path().join("ds1-refused")),
    ]);
    let err = &refused.stderr;
    assert_eq!(refused.code, Some(1), "{err}");
    assert!(
        err.contains("memory budget exceeded: decoding ") && err.contains(".mcap needs about"),
        "{err}"
    );
    assert!(!tmp.path().join("ds1-refused").exists());

    // bench and export read one recording at a time and keep windows and features only:
    // the data path's peak stays within 30 % (export: no model), bench's under 400 MB
    // (it grows further with the SVM's kernel matrices, quadratic in training windows),
    // and near the budget when one caps those matrices.
    let one = bench_and_export_peaks(
        &svm_task(&tmp.path().join("ds1"), &tmp.path().join("t1")),
        &tmp.path().join("t1"),
    );
    let three = bench_and_export_peaks(
        &svm_task(&tmp.path().join("ds3"), &tmp.path().join("t3")),
        &tmp.path().join("t3"),
    );
    // A budget below what the features need stops the run before it starts, with no
    // output left behind.
    let tight = tmp.path().join("t3").join("run-tight");
    let refused = terrabench(&[
        "bench",
        &s(&tmp.path().join("t3").join("task.toml")),
        "--max-memory",
        "8M",
        "--out",
        &s(&tight),
    ]);
    assert_eq!(refused.code, Some(1), "{}", refused.stderr);
    assert!(
        refused
            .stderr
            .contains("memory budget exceeded: the feature matrix of 8535 windows × 48 features"),
        "{}",
        refused.stderr
    );
    assert!(!tight.exists());
    let (bench1, export1, bench3, export3) = (one.bench, one.moments, three.bench, three.moments);
    let (budget1, budget3) = (one.budgeted, three.budgeted);
    eprintln!(
        "svm-paper001 peak RSS: bench 1 seed {:.1} MB, 3 seeds {:.1} MB; with --max-memory \
         {BENCH_BUDGET} {:.1} and {:.1} MB; export --features moments 1 seed {:.1} MB, 3 \
         seeds {:.1} MB",
        mb(bench1),
        mb(bench3),
        mb(budget1),
        mb(budget3),
        mb(export1),
        mb(export3)
    );
    // Under the budget the 3-seed run follows the budget, not its input: its peak stays
    // under 64 MiB (67.1 MB; 52.6 MB since large buffers are mapped alone under a budget,
    // 68.7 MB before) where it takes 117 MB without. The 1-seed run does not need the
    // budget (41 MB), so the two are not compared.
    let budget_bytes = 64u64 << 20;
    assert!(
        budget3 < budget_bytes,
        "bench --max-memory {BENCH_BUDGET}: 3 seeds peak at {:.1} MB",
        mb(budget3)
    );
    assert!(
        budget3 < bench3,
        "{budget3} against {bench3} without a budget"
    );
    assert!(
        bench3 < 400_000_000,
        "bench: 3 seeds peak at {:.1} MB",
        mb(bench3)
    );
    bounded("export --features moments", export1, export3);

    // Raw export reads one recording at a time too, but its output is the windows' raw
    // samples: the columns of every window (2 s of every channel) are held until the fold
    // files are written (each file one column at a time), so its peak grows with the
    // output, not within 30 %. What holds: under 300 MB (main, holding the dataset as
    // well: 564.8 MB), and the growth from 1 to 3 seeds within twice the growth of the
    // columns (the columns, plus one column's rows copied, levelled and encoded at a
    // time), which the dataset's decoded samples would exceed (main: 351 MB).
    eprintln!(
        "raw export peak RSS: 1 seed {:.1} MB ({:.1} MB of columns), 3 seeds {:.1} MB \
         ({:.1} MB of columns)",
        mb(one.raw),
        mb(one.raw_columns),
        mb(three.raw),
        mb(three.raw_columns)
    );
    assert!(
        three.raw < 300_000_000,
        "raw export: 3 seeds peak at {:.1} MB",
        mb(three.raw)
    );
    let growth = three.raw.saturating_sub(one.raw);
    let columns = three.raw_columns - one.raw_columns;
    assert!(
        growth < 2 * columns,
        "raw export: peak RSS grows by {:.1} MB from 1 to 3 seeds, more than 2 × the {:.1} MB \
         its columns grow by",
        mb(growth),
        mb(columns)
    );

    // inspect (stamps only) and the flag form of fmm-paper000 (windows, features, the
    // mixture) read one recording at a time and hold no output of the data's size: 3
    // seeds run under 300,000 kB of address space (15.5 MB and 41.4 MB resident when
    // added; main, which loaded the dataset, aborts there at about 545 MB).
    let ds3 = s(&tmp.path().join("ds3"));
    run_limited(&["inspect", &ds3, "--json"], 300_000);
    let split3 = s(&tmp.path().join("t3").join("split.json"));
    run_limited(
        &[
            "bench",
            &ds3,
            "--split",
            &split3,
            "--model",
            "fmm-paper000",
            "--json",
        ],
        300_000,
    );
}
