//! The task runner end to end on the synthetic `tiny` preset: task file → audit → bench →
//! run directory (predictions + results.json) → leaderboard; sharded + merged runs equal
//! an unsharded run; the audit refuses leaky tasks; bad task input gets clear errors.

use std::path::{Path, PathBuf};

use terrabench_dataset::splits::{Protocol, SplitFile};
use terrabench_e2e::path_str as s;
use terrabench_e2e::SVM_AND_QUICK_CNN as MODELS;
use terrabench_e2e::{
    init_board, output_ok, partition_split, results, run_outcome, synth_and_convert, terrabench,
    terrabench_ok, tiny_partition, tiny_task, write_task,
};

#[test]
fn task_run_writes_predictions_results_and_a_board() {
    let tmp = tempfile::tempdir().unwrap();
    let task = tiny_task(tmp.path(), MODELS);
    let audit = terrabench_ok(&["audit", &s(&task)]);
    assert!(audit.contains("audit passed"), "{audit}");
    let run = tmp.path().join("run");
    terrabench_ok(&["bench", &s(&task), "--out", &s(&run)]);
    let r = results(&run);
    check_results(&r, &run);

    // A board accepts it with the same (re-scored) numbers and renders it.
    let board = tmp.path().join("board");
    init_board(&board, &task);
    let out = terrabench_ok(&["leaderboard", "submit", &s(&run), "--board", &s(&board)]);
    assert!(out.contains("accepted (re-scored): svm-paper001"), "{out}");
    let b: serde_json::Value =
        serde_json::from_slice(&std::fs::read(board.join("board.json")).unwrap()).unwrap();
    assert_eq!(b["benchmark"]["id"], r["benchmark"]["id"]);
    for e in r["entries"].as_array().unwrap() {
        let on_board = b["entries"]
            .as_array()
            .unwrap()
            .iter()
            .find(|x| x["name"] == e["name"])
            .expect("every entry on the board");
        assert_eq!(on_board["scores"], e["scores"]);
    }
    assert!(board.join("index.html").exists() && board.join("README.md").exists());
    edited_results_are_refused(&run, &board, r);
}

/// `results.json` `r` of the tiny task's run `run`: two entries scored on both folds,
/// each interval around its accuracy, prediction files present, provenance recorded, and
/// every window a test window exactly once.
fn check_results(r: &serde_json::Value, run: &Path) {
    assert_eq!(r["schema"], "terrabench-results");
    assert_eq!(r["schema_version"], 2);
    let entries = r["entries"].as_array().unwrap();
    assert_eq!(entries.len(), 2);
    for e in entries {
        let acc = e["scores"]["pooled"]["accuracy"].as_f64().unwrap();
        let ci = &e["scores"]["ci"]["accuracy"];
        assert!(
            ci["lo"].as_f64().unwrap() <= acc && acc <= ci["hi"].as_f64().unwrap(),
            "{e}"
        );
        assert_eq!(e["scores"]["folds"].as_array().unwrap().len(), 2);
        assert!(run.join(e["predictions"].as_str().unwrap()).exists());
    }
    let p = &r["provenance"];
    assert_eq!(p["producer"], "terrabench");
    assert!(p["code_version"].as_str().unwrap().len() >= 7);
    assert!(p["hardware"]["cores"].as_u64().unwrap() >= 1);
    assert_eq!(p["neural_backend"], "flex");
    let windows: u64 = entries[0]["scores"]["folds"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["windows"].as_u64().unwrap())
        .sum();
    assert_eq!(
        windows,
        entries[0]["scores"]["pooled"]["windows"].as_u64().unwrap()
    );
}

/// Edited metrics in `run`'s results.json (`r`) are caught at submission to `board`, and
/// a results file of a newer schema is refused by name.
fn edited_results_are_refused(run: &Path, board: &Path, mut edited: serde_json::Value) {
    let submit = |v: &serde_json::Value| {
        std::fs::write(run.join("results.json"), serde_json::to_vec(v).unwrap()).unwrap();
        terrabench(&["leaderboard", "submit", &s(run), "--board", &s(board)])
    };
    edited["entries"][0]["scores"]["pooled"]["accuracy"] = serde_json::json!(0.999);
    let bad = submit(&edited);
    assert_ne!(bad.code, Some(0));
    bad.assert_stderr_contains(&["rejected", "accuracy"]);
    edited["schema_version"] = serde_json::json!(99);
    let newer = submit(&edited);
    newer.assert_stderr_contains(&["schema version 99 is newer"]);
}

#[test]
fn sharded_and_merged_equals_unsharded() {
    let tmp = tempfile::tempdir().unwrap();
    let task = tiny_task(tmp.path(), MODELS);
    let whole = tmp.path().join("whole");
    terrabench_ok(&["bench", &s(&task), "--out", &s(&whole)]);
    let shards: Vec<PathBuf> = (0..2)
        .map(|i| tmp.path().join(format!("shard-{i}")))
        .collect();
    for (i, dir) in shards.iter().enumerate() {
        let out = terrabench_ok(&[
            "bench",
            &s(&task),
            "--shard",
            &format!("{i}/2"),
            "--out",
            &s(dir),
        ]);
        assert!(out.contains(&format!("shard {i}/2")), "{out}");
        assert!(
            !dir.join("results.json").exists(),
            "a shard is not scored alone"
        );
    }
    // Merging needs every shard.
    let partial = terrabench(&["merge", &s(&shards[0]), "--out", &s(&tmp.path().join("p"))]);
    partial.assert_stderr_contains(&["shard 1/2 is missing"]);
    let merged = tmp.path().join("merged");
    terrabench_ok(&[
        "merge",
        &s(&shards[0]),
        &s(&shards[1]),
        "--out",
        &s(&merged),
    ]);
    // Results (timing aside) and every prediction file identical.
    assert_eq!(run_outcome(&merged), run_outcome(&whole));
}

#[test]
fn audit_refuses_leaky_tasks() {
    let tmp = tempfile::tempdir().unwrap();
    let task = tiny_task(tmp.path(), MODELS);
    // Normalization over every window.
    let text = std::fs::read_to_string(&task).unwrap();
    let global = tmp.path().join("global.toml");
    std::fs::write(
        &global,
        text.replace(
            "stride_s = 0.5",
            "stride_s = 0.5\nnormalization = \"global\"",
        ),
    )
    .unwrap();
    let out = terrabench(&["audit", &s(&global)]);
    out.assert_stderr_contains(&["normalization", "training-only"]);
    let bench = terrabench(&["bench", &s(&global), "--out", &s(&tmp.path().join("r"))]);
    assert_ne!(bench.code, Some(0), "bench audits first");
    assert!(!tmp.path().join("r").exists(), "nothing written");

    // A partition split relabelled as grouped (hash recomputed, so it is "intact"): its
    // recordings sit on both sides of a fold, which the audit refuses.
    let mut split = SplitFile::read(&tmp.path().join("split.json")).unwrap();
    split.params.protocol = Protocol::Grouped;
    split.split_hash = split.compute_hash();
    split.write(&tmp.path().join("mixed.json")).unwrap();
    let mixed = write_task(tmp.path(), "ds", "mixed.json", "", MODELS);
    let out = terrabench(&["audit", &s(&mixed)]);
    out.assert_stderr_contains(&["recording", "in both train and"]);
}

#[test]
fn bad_task_input_gets_clear_errors() {
    let tmp = tempfile::tempdir().unwrap();
    tiny_partition(tmp.path(), "0.2");
    let run = |t: &Path| terrabench(&["bench", &s(t), "--out", &s(&tmp.path().join("r"))]);

    // Each task is refused, naming what is wrong.
    let refused = |split: &str, models: &str, expect: &[&str]| {
        run(&write_task(tmp.path(), "ds", split, "", models)).assert_stderr_contains(expect);
    };
    refused("nope.json", MODELS, &["split file", "nope.json", "missing"]);

    // A split of another dataset version: the tiny recordings generated with another seed.
    let other = tmp.path().join("other");
    std::fs::create_dir_all(&other).unwrap();
    synth_and_convert(&other.join("bags"), &other.join("ds"), "tiny", 4);
    partition_split(&other.join("ds"), &other.join("split.json"), &[]);
    refused("other/split.json", MODELS, &["split was made for dataset"]);

    let unknown = "[[models]]\npreset = \"svm-paper999\"\n";
    refused("split.json", unknown, &["svm-paper999"]);
    let typo = "[[models]]\npreset = \"svm-paper001\"\nmax_epoch = 3\n";
    refused("split.json", typo, &["max_epoch"]);
    assert!(!tmp.path().join("r").exists(), "no partial output");
}

#[test]
fn demo_runs_the_whole_pipeline_on_the_tiny_preset() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("demo");
    let log = terrabench_ok(&[
        "demo",
        "--preset",
        "tiny",
        "--max-epochs",
        "1",
        "--out",
        &s(&out),
    ]);
    for step in [
        "synthesize",
        "convert",
        "split",
        "audit",
        "benchmark",
        "leaderboard",
    ] {
        assert!(
            log.contains(&format!("== {step}:")),
            "{step} missing:\n{log}"
        );
    }
    assert!(log.contains("audit passed"), "{log}");
    let board: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("board/board.json")).unwrap()).unwrap();
    let task: toml::Value =
        toml::from_str(&std::fs::read_to_string(out.join("task.toml")).unwrap()).unwrap();
    let models = task["models"].as_array().unwrap();
    let entries = board["entries"].as_array().unwrap();
    assert_eq!(
        entries.len(),
        models.len(),
        "every model of the task is on the board"
    );
    let html = std::fs::read_to_string(out.join("board/index.html")).unwrap();
    for e in entries {
        assert!(html.contains(e["name"].as_str().unwrap()), "{e}");
    }
}

#[test]
fn flag_form_with_out_runs_an_ad_hoc_task_with_the_same_scores() {
    let tmp = tempfile::tempdir().unwrap();
    let (ds, split) = tiny_partition(tmp.path(), "0.2");
    let (ds, split) = (s(&ds), s(&split));
    let flags = [
        "bench",
        &ds,
        "--split",
        &split,
        "--model",
        "svm-paper001",
        "--window-s",
        "1",
        "--stride-s",
        "0.5",
    ];
    let report: serde_json::Value =
        serde_json::from_str(&terrabench_ok(&[&flags[..], &["--json"]].concat())).unwrap();
    let run = tmp.path().join("adhoc");
    terrabench_ok(&[&flags[..], &["--out", &s(&run)]].concat());
    let r = results(&run);
    let entries = r["entries"].as_array().unwrap();
    assert_eq!(entries.len(), 1);
    assert_eq!(
        entries[0]["scores"], report["entries"][0]["scores"],
        "one scorer for both forms"
    );
}

#[test]
fn a_rust_classifier_of_ones_own_runs_through_the_runner_and_the_board() {
    let tmp = tempfile::tempdir().unwrap();
    let task = tiny_task(tmp.path(), MODELS);
    // `cargo test` builds the workspace's examples next to the binary.
    let example = terrabench_e2e::terrabench_bin()
        .with_file_name("examples")
        .join(format!("custom_classifier{}", std::env::consts::EXE_SUFFIX));
    if !example.exists() {
        let msg = format!("{} is not built (cargo test builds it)", example.display());
        assert!(std::env::var_os("CI").is_none(), "{msg}");
        eprintln!("SKIPPED: {msg}");
        return;
    }
    let run = tmp.path().join("knn");
    let stdout = output_ok(std::process::Command::new(&example).args([s(&task), s(&run)]));
    assert!(String::from_utf8_lossy(&stdout).contains("knn-moments: pooled accuracy"));
    let r = results(&run);
    assert_eq!(r["entries"][0]["model"], "knn-moments");
    assert!(
        r["entries"][0]["timing"]["latency"]["total_p50_ms"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    let board = tmp.path().join("board");
    init_board(&board, &task);
    let out = terrabench_ok(&["leaderboard", "submit", &s(&run), "--board", &s(&board)]);
    assert!(out.contains("accepted (re-scored): knn-moments"), "{out}");
}
