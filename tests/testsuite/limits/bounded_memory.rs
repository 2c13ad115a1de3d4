//! Peak memory follows the largest recording, not the archive: 3 seeds of the synthetic
//! default (about 400 MB of bags) convert under a virtual-memory limit the in-memory path
//! exceeds, peak under 400 MB RSS, within 30 % of the 1-seed peak; `bench --model
//! svm-paper001`, which reads one recording at a time, keeps the same bounds on those
//! datasets; `export` of raw samples, which also reads one recording at a time but holds
//! its output, stays under 300 MB and grows with its columns only; and `inspect` and the
//! flag form of `fmm-paper000` run on 3 seeds under a 300,000 kB virtual-memory limit.
//! (That streaming conversion writes the in-memory import's bytes: `streaming.rs`.)

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;
use terrabench_dataset::Dataset;
use terrabench_e2e::path_str as s;
use terrabench_e2e::terrabench_ok;
use terrabench_e2e::{dataset_files, dir_files, output_ok, synth, terrabench, terrabench_bin};

/// `terrabench ARGS` with two worker threads (each thread adds a stack and a malloc arena
/// to the virtual size: the count is fixed), under `ulimit -v LIMIT_KB` when a limit is
/// given; asserts it succeeds and returns its stdout.
fn run_two_threads(args: &[&str], limit_kb: Option<u64>) -> Vec<u8> {
    let mut cmd = match limit_kb {
        Some(kb) => {
            let mut limited = Command::new("bash");
            limited
                .args(["-c", &format!("ulimit -v {kb} && exec \"$0\" \"$@\"")])
                .arg(terrabench_bin());
            limited
        }
        None => Command::new(terrabench_bin()),
    };
    output_ok(cmd.args(args).env("RAYON_NUM_THREADS", "2"))
}

/// The `peak_rss_bytes` of a `--json` summary (or of `results.json`'s timing).
fn peak_rss(summary: &Value) -> u64 {
    summary["peak_rss_bytes"]
        .as_u64()
        .expect("peak RSS on Linux")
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
    let summary: Value = serde_json::from_slice(&run_two_threads(&args, Some(limit_kb))).unwrap();
    (peak_rss(&summary), summary["elapsed_s"].as_f64().unwrap())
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

/// The budget `bench` runs under in [`bench_peaks`]: above what the 1-seed run needs,
/// below what the 3-seed run takes without one (about 47 and 115 MB).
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

/// Peak RSS of `bench` of `task` into `dir/run`, and under [`BENCH_BUDGET`] into
/// `dir/run-budget`, with two worker threads; asserts both write the same predictions.
fn bench_peaks(task: &Path, dir: &Path) -> (u64, u64) {
    let timing = |run_dir: &Path| {
        let results: Value =
            serde_json::from_slice(&std::fs::read(run_dir.join("results.json")).unwrap()).unwrap();
        let timing = &results["timing"];
        (peak_rss(timing), timing["max_memory_bytes"].as_u64())
    };
    let (run_dir, budgeted) = (dir.join("run"), dir.join("run-budget"));
    let (task_arg, budget_dir) = (s(task), s(&budgeted));
    run_two_threads(&["bench", &task_arg, "--out", &s(&run_dir)], None);
    let with_budget = [
        "bench",
        &task_arg,
        "--max-memory",
        BENCH_BUDGET,
        "--out",
        &budget_dir,
    ];
    run_two_threads(&with_budget, None);
    let (bench, none) = timing(&run_dir);
    let (bench_budget, budget) = timing(&budgeted);
    assert_eq!((none, budget), (None, Some(64 << 20)));
    // The budget shrinks the kernel cache, never the fit: the same prediction files.
    let predictions = |d: &Path| dir_files(d, &d.join("predictions"));
    assert_eq!(
        predictions(&run_dir),
        predictions(&budgeted),
        "{}",
        task.display()
    );
    (bench, bench_budget)
}

/// [`Peaks`] of `bench` ([`bench_peaks`]) and `export` (features and raw) of `task`, with
/// two worker threads.
fn bench_and_export_peaks(task: &Path, dir: &Path) -> Peaks {
    let (bench, budgeted) = bench_peaks(task, dir);
    let export = |extra: &[&str], out: &str| -> Value {
        let (task, out) = (s(task), s(&dir.join(out)));
        let mut args = vec!["export", &task];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--json", "--out", &out]);
        serde_json::from_slice(&run_two_threads(&args, None)).unwrap()
    };
    let moments = peak_rss(&export(&["--features", "moments"], "export"));
    let summary = export(&[], "export-raw");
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
        budgeted,
        moments,
        raw: peak_rss(&summary),
        raw_columns: windows * per_window * 4,
    }
}

/// Asserts the 3-seed peak is under 400 MB and within 30 % of the 1-seed peak.
fn bounded(what: &str, rss1: u64, rss3: u64) {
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

fn mb(bytes: u64) -> f64 {
    bytes as f64 / 1e6
}

/// `dir/one`: seed 1 of the 3-seed folder `three` (hard links) with its own labels.
fn first_seed(three: &Path, dir: &Path) -> PathBuf {
    let one = dir.join("one");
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
    one
}

/// `terrabench ARGS` fails (exit status 1) with `memory budget exceeded: EXPECT` (and
/// `more`) in its message, and leaves no `out`.
fn over_budget(args: &[&str], out: &Path, expect: &str, more: &[&str]) {
    let refused = terrabench(args);
    assert_eq!(refused.code, Some(1), "{}", refused.stderr);
    refused.assert_stderr_contains(&[&format!("memory budget exceeded: {expect}")]);
    refused.assert_stderr_contains(more);
    assert!(
        !out.exists(),
        "{} written despite the refusal",
        out.display()
    );
}

/// Converts seed 1 (`one`) and 3 seeds (`three`) into `dir/ds1`, `dir/ds3`: peaks
/// bounded, the 3-seed dataset whole; a budget admitting one bag at a time gives the same
/// bytes with less memory, one that cannot hold the largest bag is refused before
/// anything is written.
fn conversion_follows_the_largest_recording(one: &Path, three: &Path, dir: &Path) {
    // 625 MB of address space: enough for the streaming path with two threads, well
    // short of what the in-memory path needs for 3 seeds (over 1 GB resident).
    let limit_kb = 625_000;
    let (ds1, ds3) = (dir.join("ds1"), dir.join("ds3"));
    let (rss1, s1) = convert_limited(one, &ds1, limit_kb, &[]);
    let (rss3, s3) = convert_limited(three, &ds3, limit_kb, &[]);
    eprintln!(
        "convert peak RSS: 1 seed {:.1} MB ({s1:.2} s), 3 seeds {:.1} MB ({s3:.2} s)",
        mb(rss1),
        mb(rss3)
    );
    bounded("convert", rss1, rss3);
    // The 3-seed dataset is whole: every recording of the 3 seeds, opened and checked.
    let recordings = |ds: &Path| Dataset::open_manifest(ds).unwrap().recordings.len();
    assert_eq!(recordings(&ds3), 3 * recordings(&ds1));

    let budgeted = dir.join("ds1-budget");
    let (rss_budget, _) = convert_limited(one, &budgeted, limit_kb, &["--max-memory", "40M"]);
    assert_eq!(dataset_files(&budgeted), dataset_files(&ds1));
    assert!(rss_budget < rss1, "budgeted {rss_budget} against {rss1}");
    let refused = dir.join("ds1-refused");
    let labels = s(&one.join("labels.csv"));
    over_budget(
        &[
            "convert",
            &s(one),
            "--format",
            "mcap",
            "--labels",
            &labels,
            "--max-memory",
            "16M",
            "--out",
            &s(&refused),
        ],
        &refused,
        "decoding ",
        &[".mcap needs about"],
    );
}

/// `bench` and `export --features` of the 1- and 3-seed tasks read one recording at a
/// time and keep windows and features only: the data path's peak stays within 30 %
/// (export: no model), bench's under 400 MB (it grows further with the SVM's kernel
/// matrices, quadratic in training windows), and near the budget when one caps those
/// matrices; a budget below what the features need stops the run before it starts.
fn bench_and_features_follow_the_largest_recording(one: &Peaks, three: &Peaks, t3: &Path) {
    let tight = t3.join("run-tight");
    let task = s(&t3.join("task.toml"));
    over_budget(
        &["bench", &task, "--max-memory", "8M", "--out", &s(&tight)],
        &tight,
        "the feature matrix of 8535 windows × 48 features",
        &[],
    );
    eprintln!(
        "svm-paper001 peak RSS: bench 1 seed {:.1} MB, 3 seeds {:.1} MB; with --max-memory \
         {BENCH_BUDGET} {:.1} and {:.1} MB; export --features moments 1 seed {:.1} MB, 3 \
         seeds {:.1} MB",
        mb(one.bench),
        mb(three.bench),
        mb(one.budgeted),
        mb(three.budgeted),
        mb(one.moments),
        mb(three.moments)
    );
    // Under the budget the 3-seed run follows the budget, not its input: its peak stays
    // under 64 MiB (67.1 MB; 52.6 MB since large buffers are mapped alone under a budget,
    // 68.7 MB before) where it takes 117 MB without. The 1-seed run does not need the
    // budget (41 MB), so the two are not compared.
    let (budget3, bench3) = (three.budgeted, three.bench);
    assert!(
        budget3 < 64u64 << 20,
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
    bounded("export --features moments", one.moments, three.moments);
}

/// Raw export reads one recording at a time too, but its output is the windows' raw
/// samples: the columns of every window (2 s of every channel) are held until the fold
/// files are written (each file one column at a time), so its peak grows with the output,
/// not within 30 %. What holds: under 300 MB (main, holding the dataset as well: 564.8
/// MB), and the growth from 1 to 3 seeds within twice the growth of the columns (the
/// columns, plus one column's rows copied, levelled and encoded at a time), which the
/// dataset's decoded samples would exceed (main: 351 MB).
fn raw_export_grows_with_its_columns(one: &Peaks, three: &Peaks) {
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
}

/// Conversion and `bench` alike: peak memory follows the largest recording,
/// not the dataset.
#[test]
fn convert_and_bench_peak_memory_follow_the_largest_recording() {
    let tmp = tempfile::tempdir().unwrap();
    let three = default_seeds(&tmp.path().join("three"), &[1, 2, 3]);
    let one = first_seed(&three, tmp.path());
    conversion_follows_the_largest_recording(&one, &three, tmp.path());

    let (t1, t3) = (tmp.path().join("t1"), tmp.path().join("t3"));
    let one = bench_and_export_peaks(&svm_task(&tmp.path().join("ds1"), &t1), &t1);
    let three = bench_and_export_peaks(&svm_task(&tmp.path().join("ds3"), &t3), &t3);
    bench_and_features_follow_the_largest_recording(&one, &three, &t3);
    raw_export_grows_with_its_columns(&one, &three);

    // inspect (stamps only) and the flag form of fmm-paper000 (windows, features, the
    // mixture) read one recording at a time and hold no output of the data's size: 3
    // seeds run under 300,000 kB of address space (15.5 MB and 41.4 MB resident when
    // added; main, which loaded the dataset, aborts there at about 545 MB).
    let ds3 = s(&tmp.path().join("ds3"));
    run_two_threads(&["inspect", &ds3, "--json"], Some(300_000));
    let split3 = s(&t3.join("split.json"));
    let fmm = [
        "bench",
        &ds3,
        "--split",
        &split3,
        "--model",
        "fmm-paper000",
        "--json",
    ];
    run_two_threads(&fmm, Some(300_000));
}
