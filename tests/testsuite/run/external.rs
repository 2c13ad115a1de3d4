//! Bring your own classifier (docs/external.md): `export` gives exactly the windows the
//! runner scores; predictions from scikit-learn come back through `score` with the same
//! accuracy scikit-learn computes and go onto a board; bad prediction files get errors
//! naming the row.

use std::path::{Path, PathBuf};

use terrabench_e2e::path_str as s;
use terrabench_e2e::{
    init_board, python_has, repo_root, run_python, terrabench, terrabench_ok, vulpi_source,
};
use terrabench_leaderboards::predictions::{read_parquet, PredictionSet};

/// A copy of `vulpi-partition.toml` (its dataset named by catalogue name, so fetched
/// into the test cache from the loopback mirror) with only the SVM.
fn vulpi_task(dir: &Path) -> Option<PathBuf> {
    vulpi_source()?;
    let shipped = repo_root().join("benchmarks/tasks/vulpi-partition.toml");
    let text = std::fs::read_to_string(shipped).unwrap();
    let head = &text[..text.find("[[models]]").unwrap()];
    let split = repo_root().join("benchmarks/tasks/splits/vulpi-partition.json");
    assert!(head.contains("catalogue = \"vulpi\""), "{head}");
    let text = head.replace(
        "path = \"splits/vulpi-partition.json\"",
        &format!("path = {:?}", s(&split)),
    ) + "[[models]]\npreset = \"svm-paper001\"\n";
    let task = dir.join("task.toml");
    std::fs::write(&task, text).unwrap();
    Some(task)
}

#[test]
fn exported_windows_are_the_runners_and_sklearn_predictions_score_exactly() {
    if !python_has(&["pyarrow", "sklearn", "numpy"]) {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let Some(task) = vulpi_task(tmp.path()) else {
        return;
    };
    let run = tmp.path().join("run");
    terrabench_ok(&["bench", &s(&task), "--out", &s(&run)]);
    let builtin = read_parquet(&run.join("predictions/svm-paper001.parquet")).unwrap();
    raw_export_is_the_runners(tmp.path(), &task, &builtin);
    let preds = sklearn_scores_exactly_and_goes_on_a_board(tmp.path(), &task, &run);
    bad_prediction_files_name_the_file_and_row(tmp.path(), &task, &preds);
}

/// Raw export: every fold's test windows, read by pyarrow, are the runner's (`builtin`
/// is its prediction file).
fn raw_export_is_the_runners(dir: &Path, task: &Path, builtin: &PredictionSet) {
    let raw = dir.join("raw");
    terrabench_ok(&["export", &s(task), "--out", &s(&raw)]);
    let folds: serde_json::Value =
        serde_json::from_str(&run_python("read_export.py", &[&s(&raw)])).unwrap();
    let folds = folds.as_array().unwrap();
    assert_eq!(folds.len(), 5);
    let mut seen = 0;
    for f in folds {
        let fold = f["fold"].as_u64().unwrap() as u32;
        let want: Vec<(u32, String)> = builtin
            .rows
            .iter()
            .filter(|r| r.fold == fold)
            .map(|r| (r.window_id, r.label.clone().unwrap()))
            .collect();
        let got: Vec<(u32, String)> = f["test_ids"]
            .as_array()
            .unwrap()
            .iter()
            .zip(f["test_labels"].as_array().unwrap())
            .map(|(i, l)| (i.as_u64().unwrap() as u32, l.as_str().unwrap().to_string()))
            .collect();
        assert_eq!(got, want, "fold {fold}: same ids, count and labels");
        seen += got.len();
        let columns: Vec<&str> = f["columns"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c.as_str().unwrap())
            .collect();
        assert!(
            columns.contains(&"imu.az") && columns.contains(&"wheel.velL"),
            "{columns:?}"
        );
    }
    assert_eq!(seen, builtin.rows.len());
}

/// Features export → scikit-learn per fold → score: the same accuracy exactly, and a
/// board takes it beside the built-in SVM's `run`. Returns the prediction file.
fn sklearn_scores_exactly_and_goes_on_a_board(dir: &Path, task: &Path, run: &Path) -> PathBuf {
    let feats = dir.join("moments");
    terrabench_ok(&[
        "export",
        &s(task),
        "--out",
        &s(&feats),
        "--features",
        "moments",
    ]);
    let preds = dir.join("rf.parquet");
    let sk: serde_json::Value = serde_json::from_str(&run_python(
        "external_sklearn.py",
        &[&s(&feats), &s(&preds)],
    ))
    .unwrap();
    let scored = dir.join("scored");
    terrabench_ok(&[
        "score",
        &s(task),
        "--predictions",
        &s(&preds),
        "--out",
        &s(&scored),
        "--name",
        "sklearn-rf",
    ]);
    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(scored.join("results.json")).unwrap()).unwrap();
    let e = &r["entries"][0];
    assert_eq!(
        e["scores"]["pooled"]["accuracy"].as_f64().unwrap(),
        sk["accuracy"].as_f64().unwrap()
    );
    assert_eq!(e["scores"]["pooled"]["windows"], sk["windows"]);
    assert_eq!(r["provenance"]["producer"], "external");
    let board = dir.join("board");
    init_board(&board, task);
    terrabench_ok(&["leaderboard", "submit", &s(run), "--board", &s(&board)]);
    let out = terrabench_ok(&["leaderboard", "submit", &s(&scored), "--board", &s(&board)]);
    assert!(out.contains("accepted (re-scored): sklearn-rf"), "{out}");
    preds
}

/// The prediction set `preds` as a CSV header and rows of probabilities.
fn csv_rows(preds: &PredictionSet) -> (String, Vec<String>) {
    let header = format!(
        "window_id,fold,{}",
        preds
            .meta
            .classes
            .iter()
            .map(|c| format!("p_{c}"))
            .collect::<Vec<_>>()
            .join(",")
    );
    let rows = preds
        .rows
        .iter()
        .map(|r| {
            let p: Vec<String> = r
                .probabilities
                .as_ref()
                .unwrap()
                .iter()
                .map(|v| v.to_string())
                .collect();
            format!("{},{},{}", r.window_id, r.fold, p.join(","))
        })
        .collect();
    (header, rows)
}

/// Bad prediction files, made from the good file `preds`: each error names the file and
/// the row, and nothing is written.
fn bad_prediction_files_name_the_file_and_row(dir: &Path, task: &Path, preds: &Path) {
    let good = read_parquet(preds).unwrap();
    let (header, rows) = csv_rows(&good);
    let check = |name: &str, header: &str, rows: &[String], want: &[&str]| {
        refused_prediction_file(
            dir,
            task,
            name,
            &format!("{header}\n{}\n", rows.join("\n")),
            want,
        )
    };
    let mut unknown = rows.clone();
    unknown[3] = unknown[3].replacen(&format!("{},", good.rows[3].window_id), "999999,", 1);
    check(
        "unknown-id",
        &header,
        &unknown,
        &["unknown-id.csv", "999999"],
    );
    let no_fold4: Vec<String> = rows
        .iter()
        .zip(&good.rows)
        .filter(|(_, r)| r.fold != 4)
        .map(|(l, _)| l.clone())
        .collect();
    check(
        "missing-fold",
        &header,
        &no_fold4,
        &["fold 4 has no predictions"],
    );
    check(
        "wrong-classes",
        &header.replace("p_CONCRETE", "p_ASPHALT"),
        &rows,
        &["wrong-classes.csv", "class"],
    );
    let cut = |l: &String| l.rsplit_once(',').unwrap().0.to_string();
    let short_rows: Vec<String> = rows.iter().map(cut).collect();
    check(
        "class-count",
        &cut(&header),
        &short_rows,
        &["class-count.csv"],
    );
    let mut nan = rows.clone();
    nan[7] = format!("{},{},NaN,0,0,1", good.rows[7].window_id, good.rows[7].fold);
    check("nan", &header, &nan, &["nan.csv", "row 7"]);
    let labelled: Vec<String> = good
        .rows
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let label = if i == 5 {
                "LAVA".to_string()
            } else {
                r.predicted.clone().unwrap()
            };
            format!("{},{},{label}", r.window_id, r.fold)
        })
        .collect();
    check(
        "bad-label",
        "window_id,fold,predicted",
        &labelled,
        &["bad-label.csv", "row 5", "LAVA"],
    );
}

/// `score TASK --predictions DIR/NAME.csv` with `text` as the file: refused, with every
/// one of `want` in the error and no output left.
fn refused_prediction_file(dir: &Path, task: &Path, name: &str, text: &str, want: &[&str]) {
    let path = dir.join(format!("{name}.csv"));
    std::fs::write(&path, text).unwrap();
    let out = terrabench(&[
        "score",
        &s(task),
        "--predictions",
        &s(&path),
        "--out",
        &s(&dir.join(name)),
    ]);
    assert_ne!(out.code, Some(0), "{name} accepted");
    for w in want {
        assert!(
            out.stderr.contains(w),
            "{name}: {w:?} not in {}",
            out.stderr
        );
    }
    assert!(!dir.join(name).exists(), "{name}: no partial output");
}
