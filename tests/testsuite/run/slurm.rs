//! `terrabench slurm` on a live Slurm cluster: a task submitted as a 3-shard array job and
//! merged by the dependent job equals the unsharded local run (timing aside, prediction
//! files byte for byte); an array task made to fail is named by `slurm status`, and the
//! resubmit command it prints finishes the run.
//!
//! Needs a running cluster: `.ci/run` installs Debian's `slurm-wlm` and `munge` and starts a
//! single-node one (`scripts/slurm-single-node.sh start`). Without `sbatch`/`sinfo`, or
//! with the cluster down, the tests say `SKIPPED` on a developer machine and fail under CI
//! (`CI` set).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use terrabench_e2e::path_str as s;
use terrabench_e2e::{output_ok, run_outcome, terrabench_bin, terrabench_ok, tiny_task};

/// Two cheap models: 2 entries × 2 folds = 4 units over 3 shards (one shard holds 2).
const MODELS: &str =
    "[[models]]\npreset = \"svm-paper001\"\n\n[[models]]\npreset = \"pnn-paper003\"\n";

/// How long a test waits for its jobs.
const WAIT: Duration = Duration::from_secs(300);

/// True when `sinfo` answers and shows a node that can take jobs. Otherwise SKIPPED, or a
/// panic under CI.
fn cluster_up() -> bool {
    let why = match Command::new("sinfo").args(["-h", "-o", "%t"]).output() {
        Err(e) => format!("sinfo cannot run ({e}): Slurm is not installed"),
        Ok(o) if !o.status.success() => format!(
            "sinfo failed: {} (start one with scripts/slurm-single-node.sh start)",
            String::from_utf8_lossy(&o.stderr).trim()
        ),
        Ok(o) => {
            let states = String::from_utf8_lossy(&o.stdout).into_owned();
            let usable = states.lines().any(|l| {
                let t = l
                    .trim()
                    .trim_end_matches(['*', '~', '#', '!', '%', '$', '@', '^', '-']);
                matches!(
                    t,
                    "idle" | "mix" | "mixed" | "alloc" | "allocated" | "comp" | "completing"
                )
            });
            if usable && which("sbatch") && which("squeue") {
                return true;
            }
            format!(
                "no usable Slurm node (sinfo: {:?}) or no sbatch/squeue",
                states.trim()
            )
        }
    };
    let msg = format!("{why}; this test needs a live Slurm cluster (scripts/slurm-single-node.sh)");
    if std::env::var_os("CI").is_some() {
        panic!("{msg}");
    }
    eprintln!("SKIPPED: {msg}");
    false
}

fn which(program: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {program}")])
        .output()
        .is_ok_and(|o| o.status.success())
}

/// The tiny task in `dir` and its unsharded local run `dir/whole`, with one thread like
/// the array tasks (`--cpus-per-task 1`): the thread count is part of the provenance.
fn task_and_local_run(dir: &Path) -> (PathBuf, PathBuf) {
    let task = tiny_task(dir, MODELS);
    let whole = dir.join("whole");
    output_ok(
        Command::new(terrabench_bin())
            .args(["bench", &s(&task), "--out", &s(&whole)])
            .env("RAYON_NUM_THREADS", "1"),
    );
    (task, whole)
}

fn submit_args<'a>(task: &'a str, run: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec![
        "slurm",
        "submit",
        task,
        "--out",
        run,
        "--shards",
        "3",
        "--cpus-per-task",
        "1",
        "--mem",
        "500M",
        "--time",
        "00:10:00",
    ];
    a.extend_from_slice(extra);
    a
}

fn status(run: &Path) -> serde_json::Value {
    let out = terrabench_ok(&["slurm", "status", &s(run), "--json"]);
    serde_json::from_str(&out).unwrap()
}

/// Polls `slurm status` until `done` holds; panics with the last status and the logs
/// after [`WAIT`].
fn wait_for(run: &Path, what: &str, done: impl Fn(&serde_json::Value) -> bool) -> Duration {
    let t0 = Instant::now();
    loop {
        let st = status(run);
        if done(&st) {
            return t0.elapsed();
        }
        if t0.elapsed() > WAIT {
            let logs = std::fs::read_dir(PathBuf::from(format!("{}.slurm/logs", run.display())))
                .map(|d| {
                    d.flatten()
                        .map(|e| {
                            format!(
                                "== {}\n{}",
                                e.path().display(),
                                std::fs::read_to_string(e.path()).unwrap_or_default()
                            )
                        })
                        .collect::<Vec<_>>()
                        .join("\n")
                })
                .unwrap_or_default();
            panic!("{what}: not after {WAIT:?}; status {st:#}\n{logs}");
        }
        std::thread::sleep(Duration::from_millis(500));
    }
}

fn merged(st: &serde_json::Value) -> bool {
    st["merge"]["state"] == "done"
}

/// The merged run equals the local one: results (timing aside) and prediction files.
fn assert_same_run(merged: &Path, whole: &Path) {
    let (expected, files) = run_outcome(whole);
    assert_eq!(files.len(), 2);
    assert_eq!(run_outcome(merged), (expected, files));
}

#[test]
fn three_shard_array_job_merges_into_the_unsharded_run() {
    if !cluster_up() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let (task, whole) = task_and_local_run(tmp.path());
    let run = tmp.path().join("runs").join("tiny");
    let t0 = Instant::now();
    let out = terrabench_ok(&submit_args(&s(&task), &s(&run), &[]));
    assert!(out.contains("4 units in 3 shards"), "{out}");
    assert!(out.contains("submitted array job"), "{out}");
    assert!(out.contains("terrabench slurm status"), "{out}");
    let slurm = tmp.path().join("runs").join("tiny.slurm");
    let record: serde_json::Value =
        serde_json::from_slice(&std::fs::read(slurm.join("submission.json")).unwrap()).unwrap();
    assert_eq!(record["shards"], 3);
    assert_eq!(record["jobs"][0]["indices"], serde_json::json!([0, 1, 2]));
    wait_for(&run, "the merge job done", merged);
    eprintln!("submit → merged run: {:.1} s", t0.elapsed().as_secs_f64());
    assert_same_run(&run, &whole);
    let st = status(&run);
    for sh in st["shards"].as_array().unwrap() {
        assert_eq!(sh["state"], "done", "{st:#}");
    }
    assert!(st["resubmit"].is_null(), "{st:#}");
    let text = terrabench_ok(&["slurm", "status", &s(&run)]);
    assert!(text.contains("complete: "), "{text}");
    // A second submit of the same run is refused, naming the record.
    let again = terrabench_e2e::terrabench(&submit_args(&s(&task), &s(&run), &[]));
    assert_eq!(again.code, Some(1));
    again.assert_stderr_contains(&["the run directory exists"]);
}

#[test]
fn a_failed_array_task_is_named_and_the_printed_resubmit_finishes_the_run() {
    if !cluster_up() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let (task, whole) = task_and_local_run(tmp.path());
    let run = tmp.path().join("run");
    let out = terrabench_ok(&submit_args(&s(&task), &s(&run), &["--dry-run"]));
    assert!(out.contains("dry run: nothing submitted"), "{out}");
    let st = status(&run);
    assert_eq!(st["shards"][0]["state"], "unsubmitted", "{st:#}");
    // Shard 1's output path is taken by a plain file: `bench --force` refuses to replace
    // what is not a run directory, so array task 1 fails and the others succeed.
    let blocker = tmp.path().join("run.slurm").join("shards").join("1");
    std::fs::write(&blocker, "not a run").unwrap();
    terrabench_ok(&["slurm", "resubmit", &s(&run)]);
    wait_for(&run, "shard 1 failed, the others done", |st| {
        let sh = st["shards"].as_array().unwrap();
        sh[1]["state"] == "failed" && sh[0]["state"] == "done" && sh[2]["state"] == "done"
    });
    let st = status(&run);
    assert_ne!(st["merge"]["state"], "done", "{st:#}");
    assert_eq!(st["resubmit"]["indices"], serde_json::json!([1]), "{st:#}");
    let text = terrabench_ok(&["slurm", "status", &s(&run)]);
    let line = text
        .lines()
        .find(|l| l.starts_with("shard 1 "))
        .unwrap_or_else(|| panic!("{text}"));
    assert!(
        line.contains("failed") && line.contains("not a folder"),
        "{text}"
    );
    assert!(text.contains("failed shards 1: resubmit"), "{text}");
    assert!(text.contains("--array=1 "), "{text}");
    // The printed command, run as printed.
    let cmd = text
        .lines()
        .map(str::trim)
        .find(|l| l.starts_with("terrabench slurm resubmit "))
        .unwrap_or_else(|| panic!("{text}"));
    std::fs::remove_file(&blocker).unwrap();
    let args: Vec<&str> = cmd.split_whitespace().skip(1).collect();
    let again = terrabench_ok(&args);
    assert!(again.contains("(shards 1)"), "{again}");
    wait_for(&run, "the resubmitted run merged", merged);
    assert_same_run(&run, &whole);
    let st = status(&run);
    assert_eq!(st["shards"][1]["state"], "done", "{st:#}");
    let none = terrabench_ok(&["slurm", "resubmit", &s(&run)]);
    assert!(
        none.contains("nothing to resubmit: the run is complete"),
        "{none}"
    );
}

#[test]
fn dry_run_writes_the_scripts_and_submits_nothing() {
    // No cluster needed: nothing is submitted.
    let tmp = tempfile::tempdir().unwrap();
    let task = tiny_task(tmp.path(), MODELS);
    let run = tmp.path().join("run");
    let out = terrabench_ok(&submit_args(
        &s(&task),
        &s(&run),
        &[
            "--dry-run",
            "--partition",
            "short",
            "--sbatch-arg=--qos=low",
        ],
    ));
    assert!(out.contains("dry run: nothing submitted"), "{out}");
    let slurm = tmp.path().join("run.slurm");
    let array = std::fs::read_to_string(slurm.join("array.sh")).unwrap();
    let bin = std::fs::canonicalize(terrabench_bin()).unwrap();
    let task_abs = std::fs::canonicalize(&task).unwrap();
    for line in [
        "#SBATCH --cpus-per-task=1".to_string(),
        "#SBATCH --mem=500M".into(),
        "#SBATCH --time=00:10:00".into(),
        "#SBATCH --partition=short".into(),
        "#SBATCH --qos=low".into(),
        "N=3".into(),
        format!(
            "{} bench {} --shard \"$I/$N\" --out {}/\"$I\" --resume",
            bin.display(),
            task_abs.display(),
            slurm.join("shards").display()
        ),
    ] {
        assert!(
            array.lines().any(|l| l == line),
            "{line:?} missing from\n{array}"
        );
    }
    let merge = std::fs::read_to_string(slurm.join("merge.sh")).unwrap();
    assert!(
        merge.contains(&format!("--out {}\n", run.display())),
        "{merge}"
    );
    assert!(
        !run.exists(),
        "the run directory is the merge job's to write"
    );
    let record: serde_json::Value =
        serde_json::from_slice(&std::fs::read(slurm.join("submission.json")).unwrap()).unwrap();
    assert_eq!(record["jobs"], serde_json::json!([]));
    assert_eq!(record["units"], 4);
    // More shards than units are refused.
    let too_many = terrabench_e2e::terrabench(&[
        "slurm",
        "submit",
        &s(&task),
        "--out",
        &s(&tmp.path().join("r2")),
        "--shards",
        "5",
        "--dry-run",
    ]);
    assert_eq!(too_many.code, Some(1));
    too_many.assert_stderr_contains(&["has only 4 units"]);
}

#[test]
fn values_that_would_inject_commands_are_refused_and_nothing_is_written() {
    // No cluster needed: every case is refused before anything is written.
    let tmp = tempfile::tempdir().unwrap();
    let task = tiny_task(tmp.path(), MODELS);
    let pwned = tmp.path().join("pwned");
    let inject = format!("short\ntouch {}", pwned.display());
    let sbatch_arg = format!("--sbatch-arg=--qos=low\ntouch {}", pwned.display());
    let cases: [(&str, Vec<&str>); 5] = [
        ("--partition", vec!["--partition", &inject]),
        ("--account", vec!["--account", &inject]),
        ("--time", vec!["--time", &inject]),
        ("--mem", vec!["--mem", &inject]),
        ("--sbatch-arg", vec![&sbatch_arg]),
    ];
    for (i, (flag, extra)) in cases.iter().enumerate() {
        let run = tmp.path().join(format!("run{i}"));
        let (task, run_s) = (s(&task), s(&run));
        let mut args = vec!["slurm", "submit", &task, "--out", &run_s, "--dry-run"];
        args.extend(extra.iter().copied());
        let r = terrabench_e2e::terrabench(&args);
        assert_eq!(r.code, Some(1), "{flag}: {}", r.stderr);
        r.assert_stderr_contains(&[flag, "control character"]);
        assert!(!tmp.path().join(format!("run{i}.slurm")).exists(), "{flag}");
    }
    // A working directory whose name holds a newline (it would end `#SBATCH --chdir=`).
    let workdir = tmp.path().join(format!("w\ntouch {}", pwned.display()));
    std::fs::create_dir_all(&workdir).unwrap();
    let run = tmp.path().join("run-w");
    let r = Command::new(terrabench_bin())
        .args(["slurm", "submit", &s(&task), "--out", &s(&run), "--dry-run"])
        .current_dir(&workdir)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("the working directory") && stderr.contains("control character"),
        "{stderr}"
    );
    assert!(!tmp.path().join("run-w.slurm").exists());
    assert!(!pwned.exists());
}

#[test]
fn a_submission_record_claiming_huge_counts_is_refused_at_once() {
    let tmp = tempfile::tempdir().unwrap();
    let task = tiny_task(tmp.path(), MODELS);
    let run = tmp.path().join("run");
    terrabench_ok(&submit_args(&s(&task), &s(&run), &["--dry-run"]));
    let record = tmp.path().join("run.slurm/submission.json");
    let text = std::fs::read_to_string(&record).unwrap();
    for (shards, units) in [
        ("1000000000000", "1000000000000"),
        ("10000000", "4"),
        ("4", "1"),
    ] {
        let edited = text
            .replace("\"shards\": 3", &format!("\"shards\": {shards}"))
            .replace("\"units\": 4", &format!("\"units\": {units}"));
        std::fs::write(&record, edited).unwrap();
        let t = Instant::now();
        let r = terrabench_e2e::terrabench(&["slurm", "status", &s(&run)]);
        assert_eq!(r.code, Some(1), "{}", r.stderr);
        r.assert_stderr_contains(&["submission.json", "shards over"]);
        assert!(t.elapsed() < Duration::from_secs(10));
    }
}
