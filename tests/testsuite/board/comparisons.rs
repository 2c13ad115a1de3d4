//! The board's comparisons: the reference model is the declared baseline, else the best
//! mean validation accuracy when every entry reports one, else there is none (and the
//! board says why); a forged test figure cannot move it; models are compared over all
//! their seeds; the rendered boards say which p-value is Holm-adjusted; a board whose
//! comparisons are in the old shape still parses, verifies with a note and is re-derived
//! by `rescore`.

use std::path::Path;

use serde_json::json;
use terrabench_leaderboards::board::{
    init, set_baseline, submit, BoardFile, BoardTask, Reference, Writer,
};

use super::submit::{actor, benchmark, rescore_board, truth, verify_board, Run};
use super::support::with_against;

/// A board at `dir` declaring `baseline`, with the run in `run` submitted to it.
fn board_with(dir: &Path, baseline: Option<&str>, run: &Run) -> BoardFile {
    std::fs::create_dir_all(dir).unwrap();
    let task = BoardTask {
        path: "task.toml".into(),
        sha256: "sha256:task".into(),
    };
    init(dir, &benchmark(), task, baseline, &actor()).unwrap();
    with_against(&[truth()], |a| {
        submit(dir, &run.dir, a, false, &mut Writer::new(actor()))
    })
    .unwrap();
    BoardFile::read(&dir.join("board.json")).unwrap()
}

/// The honest run (`svm` right on 51 of 60 windows, `pnn` on 40) with `pnn` as two seeds
/// (the same predictions) and validation accuracies per fold: `svm` 0.6, `pnn` 0.9 / 0.8,
/// so validation prefers the model that is worse on test.
fn seeded_run(dir: &Path, validation: bool) -> Run {
    let mut run = Run::honest(dir);
    run.edit(|v| {
        let entries = v["entries"].as_array_mut().unwrap();
        let mut pnn = entries[1].clone();
        for (e, seed) in [(&mut entries[1], 1), (&mut pnn, 2)] {
            e["name"] = json!(format!("pnn-s{seed}"));
            e["seed"] = json!(seed);
            e["recipe"] = json!({"preset": "pnn", "seed": seed, "config_sha256": "sha256:00"});
        }
        entries.push(pnn);
        if validation {
            entries[0]["validation_accuracy"] = json!([0.6, 0.6]);
            entries[1]["validation_accuracy"] = json!([0.9, 0.8]);
            entries[2]["validation_accuracy"] = json!([0.8, 0.9]);
        }
    });
    run
}

#[test]
fn the_declared_baseline_is_the_reference_and_can_be_changed_through_the_tool() {
    let tmp = tempfile::tempdir().unwrap();
    let (dir, run) = (tmp.path().join("board"), tmp.path().join("run"));
    let board = board_with(&dir, Some("svm"), &seeded_run(&run, false));
    assert_eq!(board.baseline.as_deref(), Some("svm"));
    let refs = board.references.clone().unwrap();
    assert!(matches!(&refs[..], [Reference::Baseline { model, .. }] if model == "svm"));
    // One comparison, svm against the model pnn over both its seeds.
    assert_eq!(board.comparisons.len(), 1);
    let c = &board.comparisons[0];
    assert_eq!((c.a.as_str(), c.b.as_str()), ("svm", "pnn"));
    assert_eq!(c.entries_b, ["pnn-s1", "pnn-s2"]);
    // Both seeds decide alike, so the figures are the single-entry ones: 17 / 6 windows,
    // X² = 121 / 23 (tests/testsuite/board/submit.rs), one comparison: Holm leaves p.
    assert_eq!((c.only_a_correct, c.only_b_correct), (17.0, 6.0));
    assert!((c.clustered_mcnemar.statistic - 121.0 / 23.0).abs() < 1e-12);
    assert_eq!(c.p_holm, Some(c.clustered_mcnemar.p));
    terrabench_leaderboards::render::render(&dir, &board).unwrap();
    let md = std::fs::read_to_string(dir.join("README.md")).unwrap();
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    for page in [&md, &html] {
        assert!(
            page.contains("clustered McNemar p, Holm-adjusted"),
            "{page}"
        );
        assert!(page.contains("the baseline the board declares"), "{page}");
    }

    // Declared again through the tool: pnn is the reference now, recorded in the history.
    let set = |b: Option<&str>| {
        with_against(&[truth()], |a| {
            set_baseline(&dir, a, b, &mut Writer::new(actor()))
        })
    };
    set(Some("pnn")).unwrap();
    let board = BoardFile::read(&dir.join("board.json")).unwrap();
    let c = &board.comparisons[0];
    assert_eq!((c.a.as_str(), c.b.as_str()), ("pnn", "svm"));
    assert!(c.difference < 0.0);
    assert_eq!(board.history.last().unwrap().action, "baseline");
    verify_board(&dir).unwrap();
    // A baseline that names no model is refused; the board is unchanged.
    let before = std::fs::read(dir.join("board.json")).unwrap();
    let e = set(Some("knn")).unwrap_err().to_string();
    assert!(e.contains("no model \"knn\" on the board"), "{e}");
    assert_eq!(std::fs::read(dir.join("board.json")).unwrap(), before);
    // Removed: no validation figures, so no comparisons, and the board says why.
    set(None).unwrap();
    let board = BoardFile::read(&dir.join("board.json")).unwrap();
    assert!(board.comparisons.is_empty());
    terrabench_leaderboards::render::render(&dir, &board).unwrap();
    let md = std::fs::read_to_string(dir.join("README.md")).unwrap();
    assert!(
        md.contains("no comparison: the board declares no baseline"),
        "{md}"
    );
}

#[test]
fn without_a_baseline_the_best_mean_validation_accuracy_is_the_reference() {
    let tmp = tempfile::tempdir().unwrap();
    let (dir, run) = (tmp.path().join("board"), tmp.path().join("run"));
    let board = board_with(&dir, None, &seeded_run(&run, true));
    // pnn: validation 0.85 on both seeds, svm 0.6; on test svm is far better.
    assert_eq!(board.entries[0].name, "svm", "svm ranks first on test");
    match &board.references.as_ref().unwrap()[..] {
        [Reference::Validation {
            model,
            validation_accuracy,
            ..
        }] => {
            assert_eq!(model, "pnn");
            assert!((validation_accuracy - 0.85).abs() < 1e-12);
        }
        other => panic!("{other:?}"),
    }
    let c = &board.comparisons[0];
    assert_eq!((c.a.as_str(), c.b.as_str()), ("pnn", "svm"));
    assert_eq!(c.entries_a, ["pnn-s1", "pnn-s2"]);
    let pnn = board.entries.iter().find(|e| e.name == "pnn-s1").unwrap();
    assert!((pnn.validation_accuracy.unwrap() - 0.85).abs() < 1e-12);
    verify_board(&dir).unwrap();
}

#[test]
fn without_a_baseline_or_every_validation_figure_there_is_no_reference() {
    let tmp = tempfile::tempdir().unwrap();
    let (dir, run) = (tmp.path().join("board"), tmp.path().join("run"));
    let board = board_with(&dir, None, &Run::honest(&run));
    assert!(board.comparisons.is_empty());
    assert_eq!(
        board.references.unwrap(),
        [Reference::NoValidation {
            window_s: 2.0,
            lacking: vec!["svm".into(), "pnn".into()]
        }]
    );
    verify_board(&dir).unwrap();
}

#[test]
fn a_forged_test_figure_cannot_move_the_reference() {
    let tmp = tempfile::tempdir().unwrap();
    let (dir, run) = (tmp.path().join("board"), tmp.path().join("run"));
    let honest = board_with(&dir, None, &seeded_run(&run, true));
    // The careful forger: pnn's test accuracy raised, svm's lowered, the hash recomputed.
    let mut v = serde_json::to_value(&honest).unwrap();
    for e in v["entries"].as_array_mut().unwrap() {
        let acc = if e["model"] == "svm" { 0.1 } else { 0.999 };
        e["scores"]["pooled"]["accuracy"] = json!(acc);
    }
    let mut forged: BoardFile = serde_json::from_value(v).unwrap();
    terrabench_leaderboards::board::rank(&mut forged.entries);
    forged.write(&dir.join("board.json")).unwrap();
    let e = verify_board(&dir).unwrap_err().to_string();
    assert!(e.contains("its stored predictions give"), "{e}");
    // Whatever the test figures say, the reference the entries give is the same.
    let at: Vec<_> = forged.entries.iter().collect();
    let groups = terrabench_leaderboards::seeds::seed_groups(&forged.entries);
    let chosen = terrabench_leaderboards::board::choose_reference(2.0, None, &groups, &at);
    assert_eq!(Some(&vec![chosen]), honest.references.as_ref());
}

#[test]
fn old_comparisons_parse_verify_with_a_note_and_are_rederived_by_rescore() {
    let tmp = tempfile::tempdir().unwrap();
    let (dir, run) = (tmp.path().join("board"), tmp.path().join("run"));
    let full = board_with(&dir, Some("svm"), &seeded_run(&run, false));
    // The old shape: no references, no entry lists or Holm p, whole-number window counts,
    // macro-F1 intervals made before the label set was fixed.
    let mut v = serde_json::to_value(&full).unwrap();
    v.as_object_mut().unwrap().remove("references");
    for c in v["comparisons"].as_array_mut().unwrap() {
        let c = c.as_object_mut().unwrap();
        for k in ["entries_a", "entries_b", "p_holm"] {
            c.remove(k);
        }
        c.insert("only_a_correct".into(), json!(17));
        c.insert("only_b_correct".into(), json!(6));
    }
    for e in v["entries"].as_array_mut().unwrap() {
        let ci = e["scores"]["ci"].as_object_mut().unwrap();
        ci.remove("macro_f1_labels");
        ci.insert("macro_f1".into(), json!({"lo": 0.2, "hi": 0.9}));
    }
    let mut old: BoardFile = serde_json::from_value(v).unwrap();
    old.write(&dir.join("board.json")).unwrap();
    let report = verify_board(&dir).unwrap();
    assert_eq!(report.notes.len(), 2, "{:?}", report.notes);
    assert!(report.notes[0].contains("3 entries predate macro-F1 intervals"));
    assert!(report.notes[1].contains("comparisons predate"));
    terrabench_leaderboards::render::render(&dir, &old).unwrap();
    let md = std::fs::read_to_string(dir.join("README.md")).unwrap();
    assert!(md.contains("are not shown"), "{md}");
    rescore_board(&dir).unwrap();
    let new = BoardFile::read(&dir.join("board.json")).unwrap();
    assert_eq!(
        (&new.entries, &new.comparisons, &new.references),
        (&full.entries, &full.comparisons, &full.references)
    );
    let actions: Vec<&str> = new.history.iter().map(|h| h.action.as_str()).collect();
    assert_eq!(actions[actions.len() - 2..], ["rescore", "compare"]);
    assert!(verify_board(&dir).unwrap().notes.is_empty());
}
