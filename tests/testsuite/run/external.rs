//! Bring your own classifier (docs/external.md): `export` gives exactly the windows the
//! runner scores; predictions from scikit-learn come back through `score` with the same
//! accuracy scikit-learn computes and go onto a board; bad prediction files get errors
//! naming the row.

use std::path::{Path, PathBuf};

use terrabench_e2e::path_str as s;
use terrabench_e2e::{
    init_board, python_has, repo_root, run_python, shared_data, terrabench, terrabench_ok,
};
use terrabench_leaderboards::predictions::read_parquet;

/// Vulpi converted as the shipped tasks expect (`--name vulpi`, so the committed split
/// matches), and a copy of `vulpi-partition.toml` pointing at it with only the SVM.
fn vulpi_task(dir: &Path) -> Option<PathBuf> {
    let src = shared_data("vulpi")?;
    let ds = dir.join("vulpi");
    terrabench_ok(&[
        "convert",
        &s(&src),
        "--format",
        "csv-runs",
        "--out",
        &s(&ds),
        "--name",
        "vulpi",
    ]);
    let shipped = repo_root().join("benchmarks/tasks/vulpi-partition.toml");
    let text = std::fs::read_to_string(shipped).unwrap();
    let head = &text[..text.find("[[models]]").unwrap()];
    let split = repo_root().join("benchmarks/tasks/splits/vulpi-partition.json");
    let text =
        head.replace(
            "path = \"../../out/vulpi\"",
            &format!("path = {:?}", s(&ds)),
        )
        .replace(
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

    // Raw export: every fold's test windows, read by pyarrow, are the runner's.
    let raw = tmp.path().join("raw");
    terrabench_ok(&["export", &s(&task), "--out", &s(&raw)]);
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

    // Features export → scikit-learn per fold → score: the same accuracy exactly.
    let feats = tmp.path().join("moments");
    terrabench_ok(&[
        "export",
        &s(&task),
        "--out",
        &s(&feats),
        "--features",
        "moments",
    ]);
    let preds = tmp.path().join("rf.parquet");
    let sk: serde_json::Value = serde_json::from_str(&run_python(
        "external_sklearn.py",
        &[&s(&feats), &s(&preds)],
    ))
    .unwrap();
    let scored = tmp.path().join("scored");
    terrabench_ok(&[
        "score",
        &s(&task),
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
    // ... and a board takes it beside the built-in SVM, with the same verification.
    let board = tmp.path().join("board");
    init_board(&board, &task);
    terrabench_ok(&["leaderboard", "submit", &s(&run), "--board", &s(&board)]);
    let out = terrabench_ok(&["leaderboard", "submit", &s(&scored), "--board", &s(&board)]);
    assert!(out.contains("accepted (re-scored): sklearn-rf"), "{out}");

    // Bad prediction files: each error names the file and the row.
    let good = read_parquet(&preds).unwrap();
    let classes = &good.meta.classes;
    let header = format!(
        "window_id,fold,{}",
        classes
            .iter()
            .map(|c| format!("p_{c}"))
            .collect::<Vec<_>>()
            .join(",")
    );
    let line = |id: u32, fold: u32, p: &[&str]| format!("{id},{fold},{}", p.join(","));
    let rows: Vec<String> = good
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
            line(
                r.window_id,
                r.fold,
                &p.iter().map(|s| s.as_str()).collect::<Vec<_>>(),
            )
        })
        .collect();
    let check = |name: &str, header: &str, rows: &[String], want: &[&str]| {
        let path = tmp.path().join(format!("{name}.csv"));
        std::fs::write(&path, format!("{header}\n{}\n", rows.join("\n"))).unwrap();
        let out = terrabench(&[
            "score",
            &s(&task),
            "--predictions",
            &s(&path),
            "--out",
            &s(&tmp.path().join(name)),
        ]);
        assert_ne!(out.code, Some(0), "{name} accepted");
        for w in want {
            assert!(
                out.stderr.contains(w),
                "{name}: {w:?} not in {}",
                out.stderr
            );
        }
        assert!(!tmp.path().join(name).exists(), "{name}: no partial output");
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
    let short_header = header.rsplit_once(',').unwrap().0.to_string();
    let short_rows: Vec<String> = rows
        .iter()
        .map(|l| l.rsplit_once(',').unwrap().0.to_string())
        .collect();
    check(
        "class-count",
        &short_header,
        &short_rows,
        &["class-count.csv"],
    );
    let mut nan = rows.clone();
    nan[7] = line(
        good.rows[7].window_id,
        good.rows[7].fold,
        &["NaN", "0", "0", "1"],
    );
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
