//! Schema evolution of results and boards: a newer `results.json` is refused by name; a
//! figure that a run or a board predates (a metric added since) is no error for `submit`
//! and `verify`, and `leaderboard rescore` (or the next submit) adds it from the stored
//! prediction files, recorded in the history, every other field unchanged; a figure this
//! build does not know fails verification.

use terrabench_leaderboards::board::BoardFile;
use terrabench_leaderboards::results::RESULTS_SCHEMA_VERSION;
use terrabench_leaderboards::Error;

use super::submit::{rescore_board, snapshot, submit_to, truth, verify_board, Run};

#[test]
fn a_newer_results_schema_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let run = Run::honest(&tmp.path().join("run"));
    let path = run.dir.join("results.json");
    let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    v["schema_version"] = serde_json::json!(RESULTS_SCHEMA_VERSION + 1);
    v["a_field_from_the_future"] = serde_json::json!(true);
    std::fs::write(&path, serde_json::to_vec(&v).unwrap()).unwrap();
    let board = tmp.path().join("board");
    let err = submit_to(&board, &run.dir, &[truth()]).unwrap_err();
    match &err {
        Error::NewerSchema {
            found, supported, ..
        } => {
            assert_eq!(
                (*found, *supported),
                (RESULTS_SCHEMA_VERSION + 1, RESULTS_SCHEMA_VERSION)
            );
        }
        other => panic!("expected NewerSchema, got {other}"),
    }
    assert!(err.to_string().contains("upgrade terrabench"), "{err}");
    let entries = BoardFile::read(&board.join("board.json")).unwrap().entries;
    assert!(entries.is_empty(), "nothing submitted");
}

/// `v` with every `balanced_accuracy` key removed: a file written before that figure.
fn predating_balanced_accuracy(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(map) => {
            map.remove("balanced_accuracy");
            map.values_mut().for_each(predating_balanced_accuracy);
        }
        serde_json::Value::Array(items) => items.iter_mut().for_each(predating_balanced_accuracy),
        _ => {}
    }
}

#[test]
fn figures_a_board_or_run_predates_are_no_error_and_rescore_adds_them() {
    let tmp = tempfile::tempdir().unwrap();
    let (board_dir, run_dir) = (tmp.path().join("board"), tmp.path().join("run"));
    let mut run = Run::honest(&run_dir);
    let path = board_dir.join("board.json");
    // A run scored before the figure existed is accepted, and the board scores it fully.
    run.edit(predating_balanced_accuracy);
    submit_to(&board_dir, &run_dir, &[truth()]).unwrap();
    let full = BoardFile::read(&path).unwrap();
    let ba = terrabench_leaderboards::metrics::find("balanced_accuracy").unwrap();
    assert!(full
        .entries
        .iter()
        .all(|e| e.scores.pooled.figure(ba).is_some()));
    // A board written before the figure: it verifies, with a note, and renders a dash.
    let mut v = serde_json::to_value(&full).unwrap();
    predating_balanced_accuracy(&mut v);
    let mut old: BoardFile = serde_json::from_value(v).unwrap();
    old.write(&path).unwrap();
    let report = verify_board(&board_dir).unwrap();
    assert_eq!(
        report.notes,
        [
            "2 entries predate the figure balanced_accuracy (terrabench leaderboard rescore adds \
          it from the stored predictions)"
        ]
    );
    terrabench_leaderboards::render::render(&board_dir, &old).unwrap();
    let md = std::fs::read_to_string(board_dir.join("README.md")).unwrap();
    assert!(md.contains("balanced accuracy —"), "{md}");
    // `rescore` adds it from the stored files: every other field as it was.
    let names = rescore_board(&board_dir).unwrap();
    assert_eq!(names, ["svm", "pnn"]);
    let new = BoardFile::read(&path).unwrap();
    assert_eq!(new.entries, full.entries);
    assert_eq!(new.comparisons, full.comparisons);
    let last = new.history.last().unwrap();
    assert_eq!((last.action.as_str(), &last.entries), ("rescore", &names));
    assert_eq!(new.history.len(), old.history.len() + 1);
    let report = verify_board(&board_dir).unwrap();
    assert!(report.notes.is_empty());
    // Nothing left to add: nothing written.
    let before = snapshot(&board_dir);
    let none = rescore_board(&board_dir).unwrap();
    assert!(none.is_empty());
    assert_eq!(snapshot(&board_dir), before);
    // The next submit fills a board that predates the figure before adding entries.
    old.write(&path).unwrap();
    submit_to(&board_dir, &run_dir, &[truth()]).unwrap();
    let after = BoardFile::read(&path).unwrap();
    assert_eq!(after.entries, full.entries);
    let actions: Vec<&str> = after.history.iter().map(|e| e.action.as_str()).collect();
    assert_eq!(actions[actions.len() - 2..], ["rescore", "replace"]);
}

#[test]
fn a_figure_this_build_does_not_know_fails_verification() {
    let tmp = tempfile::tempdir().unwrap();
    let (board_dir, run_dir) = (tmp.path().join("board"), tmp.path().join("run"));
    Run::honest(&run_dir);
    submit_to(&board_dir, &run_dir, &[truth()]).unwrap();
    let path = board_dir.join("board.json");
    let mut v = serde_json::to_value(BoardFile::read(&path).unwrap()).unwrap();
    v["entries"][0]["scores"]["pooled"]["figure_from_the_future"] = serde_json::json!(0.5);
    let mut newer: BoardFile = serde_json::from_value(v).unwrap();
    newer.write(&path).unwrap();
    let e = verify_board(&board_dir).unwrap_err().to_string();
    assert!(
        e.contains("board.json says pooled.figure_from_the_future = 0.5, its stored predictions give nothing"),
        "{e}"
    );
}
