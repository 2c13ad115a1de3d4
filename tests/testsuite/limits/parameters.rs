//! Absurd parameters are refused before anything is allocated: each case is a clear
//! one-line error in well under a second, under an address-space limit (`ulimit -v`) that
//! the old behaviour (allocating until the out-of-memory killer, or a 1.3 TB allocation
//! abort) could never pass.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use terrabench_e2e::path_str as s;
use terrabench_e2e::{terrabench_bin, tiny_partition};

/// Address space the refusals must fit in (KiB): 1 GiB.
const LIMIT_KIB: u64 = 1 << 20;

/// Runs `terrabench args` under `ulimit -v LIMIT_KIB`; expects a one-line error with
/// `expect` within a second.
fn refused_quickly(args: &[String], expect: &str) {
    let quoted: Vec<String> = std::iter::once(s(&terrabench_bin()))
        .chain(args.iter().cloned())
        .map(|a| format!("'{}'", a.replace('\'', "'\\''")))
        .collect();
    let script = format!("ulimit -v {LIMIT_KIB} && exec {}", quoted.join(" "));
    let t = Instant::now();
    let out = Command::new("bash").args(["-c", &script]).output().unwrap();
    let took = t.elapsed();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    assert!(err.contains(expect), "{args:?}: {err:?} lacks {expect:?}");
    assert!(took < Duration::from_secs(1), "{args:?} took {took:?}");
}

fn args(list: &[&str]) -> Vec<String> {
    list.iter().map(|a| a.to_string()).collect()
}

fn bench(ds: &Path, split: &Path, extra: &[&str]) -> Vec<String> {
    let mut a = args(&[
        "bench",
        &s(ds),
        "--split",
        &s(split),
        "--model",
        "svm-paper001",
    ]);
    a.extend(args(extra));
    a
}

#[test]
fn absurd_windows_partitions_and_folds_are_refused_at_once() {
    let tmp = tempfile::tempdir().unwrap();
    let (ds, split) = tiny_partition(tmp.path(), "0.2");
    let out = s(&tmp.path().join("x.json"));
    refused_quickly(
        &bench(&ds, &split, &["--stride-s", "1e-9"]),
        "stride 0.000000001 s is shorter than one sample period of the imu sensor",
    );
    refused_quickly(
        &bench(&ds, &split, &["--window-s", "1e-9"]),
        "window length 0.000000001 s is shorter than one sample period",
    );
    refused_quickly(
        &bench(&ds, &split, &["--window-s", "1e6"]),
        "no window of 1000000 s fits in the split's segments (the longest is 2 s: use a \
         shorter window)",
    );
    refused_quickly(
        &args(&["split", &s(&ds), "--partition-s", "1e-9", "--out", &out]),
        "--partition-s 0.000000001 is shorter than one sample period of the imu sensor",
    );
    refused_quickly(
        &args(&["split", &s(&ds), "--folds", "1000", "--out", &out]),
        "--folds 1000 is more than the",
    );
    refused_quickly(
        &args(&[
            "split",
            &s(&ds),
            "--protocol",
            "grouped",
            "--folds",
            "1000",
            "--out",
            &out,
        ]),
        "labelled recordings of dataset ds: some folds would test nothing",
    );
    refused_quickly(
        &args(&["split", &s(&ds), "--partition-s", "1e6", "--out", &out]),
        "no partition of 1000000 s fits in a labelled span of dataset ds",
    );
    assert!(!tmp.path().join("x.json").exists());
}

/// Runs `terrabench args` under `ulimit -v LIMIT_KIB × 4` (threads reserve address space);
/// expects success.
fn succeeds_within_limit(args: &[String]) {
    let quoted: Vec<String> = std::iter::once(s(&terrabench_bin()))
        .chain(args.iter().cloned())
        .map(|a| format!("'{}'", a.replace('\'', "'\\''")))
        .collect();
    let script = format!("ulimit -v {} && exec {}", LIMIT_KIB * 4, quoted.join(" "));
    let out = Command::new("bash").args(["-c", &script]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
}

#[test]
fn counts_from_flags_are_bounded_before_anything_is_allocated() {
    let tmp = tempfile::tempdir().unwrap();
    let (ds, split) = tiny_partition(tmp.path(), "0.2");
    let run = s(&tmp.path().join("run"));
    refused_quickly(
        &bench(&ds, &split, &["--shard", "0/99999999999", "--out", &run]),
        "--shard 0/99999999999: the run has only 2 units",
    );
    let mut orderings = bench(&ds, &split, &["--orderings", "1000000000"]);
    orderings[5] = "fmm-paper000".into();
    refused_quickly(&orderings, "--orderings 1000000000: ");
    // Latency windows are capped at the windows there are (a huge count once panicked on
    // capacity overflow, or aborted allocating 100 GB).
    for (i, n) in ["18446744073709551615", "4294967296"].iter().enumerate() {
        let out = s(&tmp.path().join(format!("lat{i}")));
        succeeds_within_limit(&bench(
            &ds,
            &split,
            &["--latency-windows", n, "--out", &out],
        ));
        let results: serde_json::Value =
            serde_json::from_slice(&std::fs::read(Path::new(&out).join("results.json")).unwrap())
                .unwrap();
        let timed = results["entries"][0]["timing"]["latency"]["windows"]
            .as_u64()
            .unwrap();
        assert!(timed > 0 && timed < 10_000, "{timed}");
    }
    assert!(!tmp.path().join("run").exists());
}

#[test]
fn export_and_synth_honour_or_refuse_the_memory_budget() {
    let tmp = tempfile::tempdir().unwrap();
    let task = terrabench_e2e::tiny_task(tmp.path(), terrabench_e2e::SVM_ONLY);
    let exported = tmp.path().join("export");
    refused_quickly(
        &args(&[
            "export",
            &s(&task),
            "--out",
            &s(&exported),
            "--max-memory",
            "1",
        ]),
        "memory budget exceeded",
    );
    assert!(!exported.exists());
    let bags = tmp.path().join("synth");
    let synth = |out: &Path, extra: &[&str]| {
        let mut a = args(&["synth", "--preset", "tiny", "--seed", "5", "--out", &s(out)]);
        a.extend(args(extra));
        a
    };
    refused_quickly(
        &synth(&bags, &["--max-memory", "1"]),
        "memory budget exceeded: simulating run",
    );
    assert!(!bags.exists());
    // A budget that holds one run at a time gives the same bytes.
    let (free, budgeted) = (tmp.path().join("free"), tmp.path().join("budgeted"));
    succeeds_within_limit(&synth(&free, &[]));
    succeeds_within_limit(&synth(&budgeted, &["--max-memory", "40M"]));
    for e in std::fs::read_dir(&free).unwrap() {
        let name = e.unwrap().file_name();
        assert_eq!(
            std::fs::read(free.join(&name)).unwrap(),
            std::fs::read(budgeted.join(&name)).unwrap(),
            "{name:?}"
        );
    }
}

#[test]
fn scenes_honour_or_refuse_the_memory_budget() {
    let tmp = tempfile::tempdir().unwrap();
    let scenes = |out: &Path, extra: &[&str]| {
        let mut a = args(&[
            "synth",
            "--preset",
            "scenes",
            "--seed",
            "5",
            "--out",
            &s(out),
        ]);
        a.extend(args(extra));
        a
    };
    let refused = tmp.path().join("refused");
    refused_quickly(
        &scenes(&refused, &["--max-memory", "1"]),
        "memory budget exceeded: rendering one scene",
    );
    assert!(!refused.exists());
    let (free, budgeted) = (tmp.path().join("free"), tmp.path().join("budgeted"));
    succeeds_within_limit(&scenes(&free, &[]));
    succeeds_within_limit(&scenes(&budgeted, &["--max-memory", "20M"]));
    assert_eq!(
        terrabench_e2e::dir_files(&free, &free),
        terrabench_e2e::dir_files(&budgeted, &budgeted)
    );
}
