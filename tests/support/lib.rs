//! Shared helpers of the end-to-end tests: where the real data comes from ([`data`]: the
//! test mirror, fetched through a loopback HTTP server, [`http`]), how to run the
//! `terrabench` CLI, and how to call the Python reference implementations
//! (pyarrow, numpy, scikit-learn, ...) that the golden tests compare against.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

pub mod data;
pub mod http;

pub use data::{fetch_vulpi, mirror_path, test_data, test_env, vulpi_source, GET_DATA};

/// Root of the repository (the workspace).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ is inside the repo")
        .to_path_buf()
}

/// The Python interpreter used for reference checks (`TERRABENCH_PYTHON` or `python3`).
pub fn python() -> String {
    std::env::var("TERRABENCH_PYTHON").unwrap_or_else(|_| "python3".into())
}

/// True when Python can import every module in `modules`. When one is missing this
/// prints why the test is skipped, and under CI it fails instead: `.ci/run` installs
/// them (`tests/python/requirements.txt`).
pub fn python_has(modules: &[&str]) -> bool {
    let code = modules
        .iter()
        .map(|m| format!("import {m}"))
        .collect::<Vec<_>>()
        .join("; ");
    let ok = Command::new(python())
        .args(["-c", &code])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !ok {
        let msg = format!(
            "Python modules {modules:?} are not importable by {}: pip install -r tests/python/requirements.txt",
            python()
        );
        if std::env::var_os("CI").is_some() {
            panic!("{msg}");
        }
        eprintln!("SKIPPED: {msg}");
    }
    ok
}

/// Runs `tests/python/<script>` with `args`; panics with its stderr when it fails, and
/// returns its stdout.
pub fn run_python(script: &str, args: &[&str]) -> String {
    let path = repo_root().join("tests").join("python").join(script);
    let out = Command::new(python())
        .arg(&path)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot start {}: {e}", python()));
    assert!(
        out.status.success(),
        "{} failed:\n{}\n{}",
        path.display(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8 output")
}

/// Runs `tests/python/<script> IN.json OUT.json` with `payload` as `IN.json` (in a
/// temporary folder) and returns what it wrote to `OUT.json`.
pub fn run_python_json(script: &str, payload: &serde_json::Value) -> serde_json::Value {
    let dir = tempfile::tempdir().expect("temporary folder");
    let (inp, outp) = (dir.path().join("in.json"), dir.path().join("out.json"));
    std::fs::write(&inp, serde_json::to_vec(payload).expect("JSON")).expect("write IN.json");
    run_python(script, &[inp.to_str().unwrap(), outp.to_str().unwrap()]);
    let out = std::fs::read(&outp).unwrap_or_else(|e| panic!("{}: {e}", outp.display()));
    serde_json::from_slice(&out).unwrap_or_else(|e| panic!("{script} wrote bad JSON: {e}"))
}

/// Path of the `terrabench` binary of the current build profile, brought up to date once
/// per test process: the suite is one test binary of the `terrabench-e2e` package, so cargo
/// does not build the `terrabench` binary for it. `cargo build --workspace --bins` resolves
/// features as the README's test command does (the whole workspace, so with `terrabench`'s
/// `test-hooks`; `tests/Cargo.toml` keeps dev-dependencies from changing shared crates'
/// features), so after `cargo test --workspace` every library is fresh and only the binary
/// target itself is compiled; a binary left by an older build, or by `cargo build -p
/// terrabench` (no test hooks), is never run.
pub fn terrabench_bin() -> PathBuf {
    static BUILT: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    BUILT
        .get_or_init(|| {
            let exe = std::env::current_exe().expect("test executable path");
            // target/<profile>/deps/<test> -> target/<profile>/terrabench
            let profile_dir = exe
                .parent()
                .and_then(Path::parent)
                .expect("target/<profile>/deps");
            let release = profile_dir.file_name().is_some_and(|n| n == "release");
            let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
            let mut cmd = Command::new(cargo);
            cmd.args(["build", "--quiet", "--workspace", "--bins"])
                .current_dir(repo_root());
            if release {
                cmd.arg("--release");
            }
            let status = cmd.status().expect("cargo runs");
            assert!(status.success(), "building the terrabench binary failed");
            profile_dir.join(format!("terrabench{}", std::env::consts::EXE_SUFFIX))
        })
        .clone()
}

/// Output of one `terrabench` invocation.
#[derive(Debug)]
pub struct CliOutput {
    /// Exit code (`None` if killed by a signal).
    pub code: Option<i32>,
    /// Standard output.
    pub stdout: String,
    /// Standard error.
    pub stderr: String,
}

impl CliOutput {
    /// Asserts that standard error contains every one of `parts` (the message shows it).
    pub fn assert_stderr_contains(&self, parts: &[&str]) {
        for part in parts {
            assert!(
                self.stderr.contains(part),
                "no {part:?} in\n{}",
                self.stderr
            );
        }
    }
}

/// Runs `cmd` and panics with its stderr unless it succeeds; returns its stdout.
pub fn output_ok(cmd: &mut Command) -> Vec<u8> {
    let out = cmd.output().expect("the command starts");
    assert!(
        out.status.success(),
        "{cmd:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// The files directly in `dir` (path relative to `root` → bytes).
pub fn dir_files(root: &Path, dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    for e in std::fs::read_dir(dir).expect("a readable folder") {
        let p = e.expect("a folder entry").path();
        if p.is_file() {
            let rel = p.strip_prefix(root).expect("inside root");
            let bytes = std::fs::read(&p).expect("a readable file");
            out.insert(rel.to_string_lossy().into_owned(), bytes);
        }
    }
    out
}

/// Every file of the dataset folder `ds`, its shards included (relative path → bytes).
pub fn dataset_files(ds: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = dir_files(ds, ds);
    out.append(&mut dir_files(ds, &ds.join("shards")));
    out
}

/// Runs the `terrabench` binary with `args` in the tests' environment ([`test_env`]).
pub fn terrabench(args: &[&str]) -> CliOutput {
    terrabench_env(args, &[])
}

/// Runs the `terrabench` binary with `args` in the tests' environment ([`test_env`]: the
/// test cache and mirror) plus `env`.
pub fn terrabench_env(args: &[&str], env: &[(&str, &str)]) -> CliOutput {
    let out = Command::new(terrabench_bin())
        .args(args)
        .envs(test_env())
        .envs(env.iter().copied())
        .output()
        .expect("terrabench starts");
    CliOutput {
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// Runs `terrabench` and panics with its stderr unless it succeeds; returns stdout.
pub fn terrabench_ok(args: &[&str]) -> String {
    let out = terrabench(args);
    assert_eq!(
        out.code,
        Some(0),
        "terrabench {args:?} failed:\n{}",
        out.stderr
    );
    out.stdout
}

/// `p` as a command-line argument (test paths are UTF-8).
pub fn path_str(p: &Path) -> String {
    p.to_str().expect("utf-8 path").to_string()
}

/// `terrabench synth --out BAGS --preset PRESET --seed SEED`.
pub fn synth(bags: &Path, preset: &str, seed: u64) {
    let seed = seed.to_string();
    terrabench_ok(&[
        "synth",
        "--out",
        &path_str(bags),
        "--preset",
        preset,
        "--seed",
        &seed,
    ]);
}

/// [`synth`] into `bags`, then `convert --format mcap` with its `labels.csv` into `ds`.
pub fn synth_and_convert(bags: &Path, ds: &Path, preset: &str, seed: u64) {
    synth(bags, preset, seed);
    convert_bags(bags, ds);
}

/// `terrabench convert BAGS --format mcap --labels BAGS/labels.csv --out DS --name ds`.
pub fn convert_bags(bags: &Path, ds: &Path) {
    let s = path_str;
    terrabench_ok(&[
        "convert",
        &s(bags),
        "--format",
        "mcap",
        "--labels",
        &s(&bags.join("labels.csv")),
        "--out",
        &s(ds),
        "--name",
        "ds",
    ]);
}

/// `terrabench split DS --partition-s 2 --folds 2 --out SPLIT`, then `extra` flags;
/// returns its stdout.
pub fn partition_split(ds: &Path, split: &Path, extra: &[&str]) -> String {
    let (ds, split) = (path_str(ds), path_str(split));
    let mut args = vec![
        "split",
        &ds,
        "--partition-s",
        "2",
        "--folds",
        "2",
        "--out",
        &split,
    ];
    args.extend_from_slice(extra);
    terrabench_ok(&args)
}

/// synth `tiny` (seed 3) → convert → partition split (2 s partitions, 2 folds, validation
/// fraction `val`) in `dir/{bags,ds,split.json}`; returns the dataset and split paths.
pub fn tiny_partition(dir: &Path, val: &str) -> (PathBuf, PathBuf) {
    let (bags, ds, split) = (dir.join("bags"), dir.join("ds"), dir.join("split.json"));
    synth_and_convert(&bags, &ds, "tiny", 3);
    partition_split(&ds, &split, &["--validation-fraction", val]);
    (ds, split)
}

/// Writes `dir/task.toml`: dataset and split at `ds` and `split` (relative to `dir`, or
/// absolute), windows of 1 s at stride 0.5 s plus `windows` (more `[windows]` lines), then
/// `models` (`[[models]]` tables).
pub fn write_task(dir: &Path, ds: &str, split: &str, windows: &str, models: &str) -> PathBuf {
    let task = dir.join("task.toml");
    std::fs::write(
        &task,
        format!(
            "name = \"tiny\"\n[dataset]\npath = \"{ds}\"\n[split]\npath = \"{split}\"\n\
             [windows]\nlength_s = [1.0]\nstride_s = 0.5\n{windows}{models}"
        ),
    )
    .expect("task file written");
    task
}

/// The split with fold 0's first training partition stretched (in every fold that lists
/// it) over the test partition right after it, and the lists left unsorted, re-hashed so
/// the file itself reads as intact.
pub fn leaking_split(split: &Path, out: &Path) {
    let mut f = terrabench_dataset::splits::SplitFile::read(split).unwrap();
    let fold0 = &f.folds[0];
    let (train, test) = fold0
        .train
        .iter()
        .find_map(|a| {
            fold0
                .test
                .iter()
                .find(|t| t.recording == a.recording && t.start_ns == a.end_ns)
                .map(|t| (a.clone(), t.clone()))
        })
        .expect("a training partition right before a test partition");
    let mut stretched = train.clone();
    stretched.end_ns = test.start_ns + test.len_ns() / 2;
    for fold in &mut f.folds {
        for list in [&mut fold.train, &mut fold.validation, &mut fold.test] {
            if let Some(pos) = list.iter().position(|x| *x == train) {
                list.remove(pos);
                list.push(stretched.clone());
            }
        }
    }
    f.split_hash = f.compute_hash();
    f.write(out).unwrap();
}

/// `[[models]]` of the one preset `svm-paper001`.
pub const SVM_ONLY: &str = "[[models]]\npreset = \"svm-paper001\"\n";

/// `[[models]]` of `svm-paper001` and of `cnn-paper001` trained for 2 epochs: a classical
/// and a neural entry that run in seconds.
pub const SVM_AND_QUICK_CNN: &str =
    "[[models]]\npreset = \"svm-paper001\"\n\n[[models]]\npreset = \"cnn-paper001\"\nmax_epochs = 2\n";

/// [`tiny_partition`] in `dir` (validation fraction 0.2) and a task file over it with
/// `models` (`dir/task.toml`, [`write_task`]).
pub fn tiny_task(dir: &Path, models: &str) -> PathBuf {
    tiny_partition(dir, "0.2");
    write_task(dir, "ds", "split.json", "", models)
}

/// `bench DATASET --split SPLIT --model MODEL` on the tiny data's 1-s windows, then
/// `extra`: the flag form as the end-to-end tests run it.
pub fn flag_bench(ds: &Path, split: &Path, model: &str, extra: &[&str]) -> Vec<String> {
    let mut args: Vec<String> = [
        "bench",
        &path_str(ds),
        "--split",
        &path_str(split),
        "--model",
        model,
        "--window-s",
        "1",
    ]
    .iter()
    .map(|a| a.to_string())
    .collect();
    args.extend(extra.iter().map(|a| a.to_string()));
    args
}

/// `bench DATASET --split SPLIT --model MODEL` with `extra` flags and `--json`: the flag
/// form's JSON (results.json, or paper 000's report for its clustering presets).
pub fn bench_json(ds: &Path, split: &Path, model: &str, extra: &[&str]) -> serde_json::Value {
    let (ds, split) = (path_str(ds), path_str(split));
    let mut args = vec!["bench", &ds, "--split", &split, "--model", model];
    args.extend_from_slice(extra);
    args.push("--json");
    serde_json::from_str(&terrabench_ok(&args)).expect("bench --json prints JSON")
}

/// `RUN_DIR/results.json`, parsed.
pub fn results(run: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(run.join("results.json")).expect("results.json"))
        .expect("results.json is JSON")
}

/// `results` without its timing objects (the only run-to-run difference), pretty-printed.
pub fn without_timing(mut v: serde_json::Value) -> String {
    v.as_object_mut().expect("an object").remove("timing");
    for e in v["entries"].as_array_mut().expect("entries") {
        e.as_object_mut().expect("an entry").remove("timing");
    }
    serde_json::to_string_pretty(&v).expect("serializable")
}

/// A run's `results.json` without timing, and every prediction file's bytes: what two
/// runs of the same task must share.
pub fn run_outcome(run: &Path) -> (String, Vec<(String, Vec<u8>)>) {
    let r = results(run);
    let files = r["entries"]
        .as_array()
        .expect("entries")
        .iter()
        .map(|e| {
            let rel = e["predictions"]
                .as_str()
                .expect("a prediction file")
                .to_string();
            let bytes = std::fs::read(run.join(&rel)).expect("prediction file readable");
            (rel, bytes)
        })
        .collect();
    (without_timing(r), files)
}

/// `terrabench leaderboard init BOARD --task TASK`: a new board bound to `task`.
pub fn init_board(board: &Path, task: &Path) {
    terrabench_ok(&[
        "leaderboard",
        "init",
        &path_str(board),
        "--task",
        &path_str(task),
    ]);
}

/// `args` as the `&[&str]` that [`terrabench`] and [`terrabench_ok`] take.
pub fn strs(args: &[String]) -> Vec<&str> {
    args.iter().map(String::as_str).collect()
}

/// A small in-memory dataset for property tests: `runs[i] = (class index, seconds)`;
/// an IMU at `imu_hz` and a wheel sensor at `wheel_hz`, both starting at t = 0, with
/// channel values encoding (run, sample) so tests can tell samples apart.
pub fn toy_dataset(
    classes: usize,
    runs: &[(usize, f64)],
    imu_hz: f64,
    wheel_hz: f64,
) -> terrabench_dataset::Dataset {
    use terrabench_dataset::manifest::*;

    let class_names: Vec<String> = (0..classes).map(|c| format!("C{c}")).collect();
    let mut ids: Vec<(String, usize, f64)> = runs
        .iter()
        .enumerate()
        .map(|(i, &(c, s))| (format!("{}/{i:03}", class_names[c]), c, s))
        .collect();
    ids.sort_by(|a, b| a.0.cmp(&b.0));
    let (sensors, tables) = toy_tables(&ids, imu_hz, wheel_hz);
    let (recordings, labels) = toy_recordings(&ids, &sensors, &tables, &class_names);
    let mut manifest = Manifest {
        format: FORMAT_NAME.into(),
        format_version: FORMAT_VERSION,
        name: "toy".into(),
        version: "1".into(),
        classes: class_names,
        sensors,
        recordings,
        labels,
        shards: Vec::new(),
        import: ImportInfo {
            format: "toy".into(),
            tool_version: "0".into(),
            skipped: Vec::new(),
            topics: Vec::new(),
            salvaged: Vec::new(),
            clipped: Vec::new(),
            excluded_recordings: Vec::new(),
        },
        provenance: None,
        content_hash: String::new(),
    };
    manifest.content_hash = manifest.compute_hash();
    terrabench_dataset::Dataset {
        root: PathBuf::from("toy"),
        manifest,
        tables,
    }
}

/// The toy dataset's sensors and tables: for each run `(id, class, seconds)` of `ids`, an
/// IMU (2 channels) at `imu_hz` and a wheel sensor (1 channel) at `wheel_hz` from t = 0,
/// channel values `run * 100000 + sample`.
fn toy_tables(
    ids: &[(String, usize, f64)],
    imu_hz: f64,
    wheel_hz: f64,
) -> (
    Vec<terrabench_dataset::manifest::SensorSpec>,
    Vec<terrabench_dataset::SensorTable>,
) {
    use terrabench_dataset::manifest::*;
    use terrabench_dataset::shards::RecordingRows;
    use terrabench_dataset::time::period_ns;
    use terrabench_dataset::SensorTable;

    let mut sensors = Vec::new();
    let mut tables = Vec::new();
    for (kind, hz, n_ch) in [
        (SensorKind::Imu, imu_hz, 2usize),
        (SensorKind::Wheel, wheel_hz, 1),
    ] {
        let mut table = SensorTable::new(kind, (0..n_ch).map(|c| format!("ch{c}")).collect());
        for (r, (id, _, secs)) in ids.iter().enumerate() {
            let n = (secs * hz).floor() as usize;
            let start = table.t_ns.len();
            for k in 0..n {
                table.t_ns.push(k as i64 * period_ns(hz));
                for ch in table.channels.iter_mut() {
                    ch.push((r * 100_000 + k) as f32);
                }
            }
            table.recordings.push(RecordingRows {
                id: id.clone(),
                rows: start..table.t_ns.len(),
            });
        }
        let channels = table
            .channel_names
            .iter()
            .map(|n| Channel {
                name: n.clone(),
                unit: "1".into(),
            })
            .collect();
        sensors.push(SensorSpec::scalar(kind, hz, channels));
        tables.push(table);
    }
    (sensors, tables)
}

/// The toy dataset's recordings (those with samples of both sensors) and one label over
/// each whole recording.
fn toy_recordings(
    ids: &[(String, usize, f64)],
    sensors: &[terrabench_dataset::manifest::SensorSpec],
    tables: &[terrabench_dataset::SensorTable],
    class_names: &[String],
) -> (
    Vec<terrabench_dataset::manifest::Recording>,
    Vec<terrabench_dataset::manifest::LabelInterval>,
) {
    use std::collections::BTreeMap;
    use terrabench_dataset::manifest::*;

    let mut recordings = Vec::new();
    let mut labels = Vec::new();
    for (id, c, _) in ids {
        let mut spans = BTreeMap::new();
        let (mut start, mut end) = (i64::MAX, i64::MIN);
        for (spec, table) in sensors.iter().zip(tables) {
            let rows = table.rows_of(id).unwrap();
            if rows.is_empty() {
                continue;
            }
            let t = &table.t_ns[rows];
            spans.insert(
                spec.kind,
                SensorSpan {
                    samples: t.len() as u64,
                    first_ns: t[0],
                    last_ns: *t.last().unwrap(),
                },
            );
            start = start.min(t[0]);
            end = end.max(t.last().unwrap() + spec.period_ns());
        }
        if spans.len() < 2 {
            continue;
        }
        labels.push(LabelInterval {
            recording: id.clone(),
            start_ns: start,
            end_ns: end,
            class: class_names[*c].clone(),
        });
        recordings.push(Recording {
            id: id.clone(),
            sources: Vec::new(),
            start_ns: start,
            end_ns: end,
            sensors: spans,
        });
    }
    (recordings, labels)
}

/// A small grayscale PNG whose pixels are `(x + y) ^ seed`, for image-importer tests.
pub fn gray_png(w: u32, h: u32, seed: u8) -> Vec<u8> {
    let img = image::GrayImage::from_fn(w, h, |x, y| image::Luma([((x + y) as u8) ^ seed]));
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png)
        .expect("in-memory PNG encoding");
    out.into_inner()
}
