//! Verification levels: an entry made by a built-in preset is re-run from its recipe by
//! `leaderboard reproduce` and marked reproduced when the new prediction file is
//! byte-identical; a recipe that does not match the predictions (a changed seed, another
//! preset) is marked not reproduced, naming the first differing window.

use std::path::Path;

use serde_json::Value;
use terrabench_e2e::path_str as s;
use terrabench_e2e::{init_board, terrabench_ok, tiny_partition, write_task};

const MODELS: &str =
    "[[models]]\npreset = \"svm-paper001\"\n\n[[models]]\npreset = \"cnn\"\nmax_epochs = 2\n";

fn board_json(board: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(board.join("board.json")).unwrap()).unwrap()
}

fn level<'a>(board: &'a Value, entry: &str) -> &'a Value {
    &board["entries"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["name"] == entry)
        .unwrap_or_else(|| panic!("no entry {entry}"))["verification"]
}

#[test]
fn honest_entries_reproduce_and_forged_recipes_do_not() {
    let tmp = tempfile::tempdir().unwrap();
    tiny_partition(tmp.path(), "0.2");
    let task = write_task(
        tmp.path(),
        "ds",
        "split.json",
        "balancing = \"none\"\n",
        MODELS,
    );
    let run = tmp.path().join("run");
    terrabench_ok(&["bench", &s(&task), "--out", &s(&run)]);

    // Honest: both entries reproduce byte for byte; the re-measured latency is recorded.
    let board = tmp.path().join("board");
    init_board(&board, &task);
    terrabench_ok(&["leaderboard", "submit", &s(&run), "--board", &s(&board)]);
    let b = board_json(&board);
    assert_eq!(level(&b, "cnn")["level"], "rescored");
    let out = terrabench_ok(&["leaderboard", "reproduce", &s(&board)]);
    assert!(
        out.contains("reproduced: svm-paper001 (byte-identical"),
        "{out}"
    );
    assert!(out.contains("reproduced: cnn (byte-identical"), "{out}");
    let b = board_json(&board);
    for entry in ["svm-paper001", "cnn"] {
        let v = level(&b, entry);
        assert_eq!(v["level"], "reproduced", "{v}");
        assert!(v["latency"]["total_p50_ms"].as_f64().unwrap() > 0.0, "{v}");
        assert!(v["by"].as_str().unwrap().contains('@'), "{v}");
    }
    terrabench_ok(&["leaderboard", "verify", &s(&board)]);
    let readme = std::fs::read_to_string(board.join("README.md")).unwrap();
    assert!(readme.contains("reproduced"), "{readme}");

    // Forged: the run claims another seed for cnn and another preset for the SVM entry.
    let results = run.join("results.json");
    let mut r: Value = serde_json::from_slice(&std::fs::read(&results).unwrap()).unwrap();
    for e in r["entries"].as_array_mut().unwrap() {
        match e["name"].as_str().unwrap() {
            "cnn" => e["recipe"]["seed"] = Value::from(5),
            _ => e["recipe"]["preset"] = Value::from("pnn-paper003"),
        }
    }
    std::fs::write(&results, serde_json::to_vec_pretty(&r).unwrap()).unwrap();
    let forged = tmp.path().join("forged");
    init_board(&forged, &task);
    terrabench_ok(&["leaderboard", "submit", &s(&run), "--board", &s(&forged)]);
    let out = terrabench_ok(&["leaderboard", "reproduce", &s(&forged)]);
    assert!(out.contains("not reproduced: cnn: window "), "{out}");
    assert!(
        out.contains("not reproduced: svm-paper001: window "),
        "{out}"
    );
    let b = board_json(&forged);
    let v = level(&b, "svm-paper001");
    assert_eq!(v["level"], "not-reproduced", "{v}");
    let diff = v["first_difference"].as_str().unwrap();
    assert!(
        diff.contains("fold ") && diff.contains("in the other"),
        "{diff}"
    );
    assert!(
        diff.contains("the preset's configuration differs"),
        "{diff}"
    );
    // A not-reproduced entry keeps its (re-scored) figures.
    assert!(b["entries"][0]["scores"]["pooled"]["accuracy"].is_number());
}
