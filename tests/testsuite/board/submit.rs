//! Submitting a run to a board: an honest run is accepted with the board's own
//! recomputed scores; each kind of tampering (edited metrics, a missing or duplicated
//! window, another split's benchmark, probabilities that are not a distribution, another
//! dataset version, a prediction file edited after the run, a newer results schema) is
//! rejected with a message that says what is wrong, and a rejected submission leaves the
//! board folder exactly as it was.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use terrabench_leaderboards::board::{
    init, submit, Actor, BoardFile, BoardTask, SubmitReport, Writer,
};
use terrabench_leaderboards::evaluate::evaluate;
use terrabench_leaderboards::predictions::{
    write_parquet, Prediction, PredictionSet, PredictionsMeta,
};
use terrabench_leaderboards::results::{
    BenchmarkInfo, EntryResult, EntryTiming, Hardware, Provenance, ResultsFile, RESULTS_SCHEMA,
    RESULTS_SCHEMA_VERSION,
};
use terrabench_leaderboards::truth::{Truth, TruthWindow};
use terrabench_leaderboards::{sha256_hex, Error};

use super::support::with_against;
pub(super) use super::support::{rescore_board, snapshot, verify_board};

const CLASSES: [&str; 3] = ["asphalt", "grass", "gravel"];
const WINDOW_S: f64 = 2.0;

pub(super) fn benchmark() -> BenchmarkInfo {
    BenchmarkInfo {
        id: "sha256:1111111111111111111111111111111111111111111111111111111111111111".into(),
        task: "fabricated".into(),
        task_hash: "sha256:task".into(),
        dataset: "fabricated".into(),
        dataset_version: "1".into(),
        dataset_content_hash: "sha256:data-v1".into(),
        split_hash: "sha256:split".into(),
        protocol: "grouped".into(),
        folds: 2,
        classes: CLASSES.map(String::from).to_vec(),
        window_s: vec![WINDOW_S],
        stride_s: 1.0,
        balancing: "none".into(),
        adjacency: None,
    }
}

/// 6 recordings of 10 windows; recordings alternate between the two folds' test sides.
pub(super) fn truth() -> Truth {
    let b = benchmark();
    Truth {
        benchmark_id: b.id,
        dataset_content_hash: b.dataset_content_hash,
        classes: b.classes,
        folds: 2,
        window_s: WINDOW_S,
        windows: (0..60u32)
            .map(|id| {
                let (rec, j) = (id / 10, id % 10);
                TruthWindow {
                    id,
                    fold: rec % 2,
                    recording: format!("rec-{rec}"),
                    start_ns: j as i64 * 1_000_000_000,
                    end_ns: j as i64 * 1_000_000_000 + 2_000_000_000,
                    label: ((rec + j / 5) % 3) as u16,
                }
            })
            .collect(),
    }
}

/// Predictions that get a window wrong when `wrong(id)`: probabilities 0.6 / 0.2 / 0.2.
fn predictions(truth: &Truth, model: &str, wrong: impl Fn(u32) -> bool) -> PredictionSet {
    let k = truth.classes.len();
    PredictionSet {
        meta: PredictionsMeta {
            benchmark_id: Some(truth.benchmark_id.clone()),
            dataset_content_hash: Some(truth.dataset_content_hash.clone()),
            model: Some(model.into()),
            window_s: Some(truth.window_s),
            classes: truth.classes.clone(),
        },
        rows: truth
            .windows
            .iter()
            .map(|w| {
                let c = if wrong(w.id) {
                    (w.label as usize + 1) % k
                } else {
                    w.label as usize
                };
                Prediction {
                    window_id: w.id,
                    fold: w.fold,
                    recording: Some(w.recording.clone()),
                    start_ns: Some(w.start_ns),
                    end_ns: Some(w.end_ns),
                    label: Some(truth.classes[w.label as usize].clone()),
                    predicted: None,
                    probabilities: Some((0..k).map(|i| if i == c { 0.6 } else { 0.2 }).collect()),
                }
            })
            .collect(),
        decisions_given: false,
    }
}

fn provenance() -> Provenance {
    Provenance {
        terrabench_version: "0.1.0".into(),
        code_version: "2920a7e".into(),
        seeds: BTreeMap::from([
            ("split".to_string(), 21),
            ("bootstrap".to_string(), 0x7e44_a1b0),
        ]),
        hardware: Hardware {
            cpu: "Test CPU @ 2.0GHz".into(),
            cores: 2,
            memory_gib: Some(8.0),
            os: "linux".into(),
            arch: "x86_64".into(),
        },
        threads: 2,
        neural_backend: None,
        producer: "external".into(),
    }
}

/// A run directory with results.json and its prediction files.
pub(super) struct Run {
    pub(super) dir: PathBuf,
    results: ResultsFile,
}

impl Run {
    /// Two honest entries: `svm` (wrong on every 7th window) and `pnn` (every 3rd).
    pub(super) fn honest(dir: &Path) -> Run {
        let t = truth();
        let mut run = Run {
            dir: dir.to_path_buf(),
            results: ResultsFile {
                schema: RESULTS_SCHEMA.into(),
                schema_version: RESULTS_SCHEMA_VERSION,
                benchmark: benchmark(),
                entries: Vec::new(),
                provenance: provenance(),
                timing: None,
            },
        };
        std::fs::create_dir_all(dir.join("predictions")).unwrap();
        for (name, every) in [("svm", 7), ("pnn", 3)] {
            let set = predictions(&t, name, |id| id % every == 0);
            let rel = format!("predictions/{name}.parquet");
            write_parquet(&dir.join(&rel), &set).unwrap();
            let scores = evaluate(&t, &set, &rel).unwrap().scores;
            run.results.entries.push(EntryResult {
                name: name.into(),
                model: name.into(),
                window_s: WINDOW_S,
                predictions: rel.clone(),
                predictions_sha256: sha256_hex(&std::fs::read(dir.join(&rel)).unwrap()),
                seed: None,
                scores,
                variants: Vec::new(),
                validation_accuracy: Vec::new(),
                recipe: None,
                model_size_bytes: Some(1234),
                notes: Vec::new(),
                timing: EntryTiming {
                    fit_s: vec![1.5, 2.5],
                    predict_s: vec![0.1, 0.1],
                    latency: None,
                },
            });
        }
        run.save();
        run
    }

    fn save(&self) {
        self.results.write(&self.dir.join("results.json")).unwrap();
    }

    /// Edits results.json as JSON text (a hand edit of a figure) and saves it.
    pub(super) fn edit(&mut self, f: impl FnOnce(&mut serde_json::Value)) {
        let mut v = serde_json::to_value(&self.results).unwrap();
        f(&mut v);
        self.results = serde_json::from_value(v).unwrap();
        self.save();
    }

    /// Replaces entry `i`'s prediction file by `set` and records its new hash, as a
    /// careful forger would (so only the content checks can catch it).
    fn forge_predictions(&mut self, i: usize, set: &PredictionSet) {
        let e = &mut self.results.entries[i];
        let path = self.dir.join(&e.predictions);
        write_parquet(&path, set).unwrap();
        e.predictions_sha256 = sha256_hex(&std::fs::read(&path).unwrap());
        self.save();
    }
}

/// Who the tests are.
pub(super) fn actor() -> Actor {
    Actor {
        at: "2026-12-16T00:00:00Z".into(),
        by: "test@host".into(),
        code_version: "test".into(),
    }
}

/// Creates the board at `dir` (bound to a task) unless it exists.
fn ensure_board(dir: &Path) {
    if !dir.join("board.json").exists() {
        std::fs::create_dir_all(dir).unwrap();
        let task = BoardTask {
            path: "task.toml".into(),
            sha256: "sha256:task".into(),
        };
        init(dir, &benchmark(), task, Some("svm"), &actor()).unwrap();
    }
}

/// Submits `run_dir` to the board at `board` (created first when missing), replacing
/// entries of the same names.
pub(super) fn submit_to(
    board: &Path,
    run_dir: &Path,
    truths: &[Truth],
) -> terrabench_leaderboards::Result<SubmitReport> {
    ensure_board(board);
    with_against(truths, |a| {
        submit(board, run_dir, a, true, &mut Writer::new(actor()))
    })
}

/// The error of submitting `run_dir` to `board` without `--replace` (no board is made).
fn submit_without_replace(board: &Path, run_dir: &Path) -> String {
    let mut w = Writer::new(actor());
    with_against(&[truth()], |a| submit(board, run_dir, a, false, &mut w))
        .unwrap_err()
        .to_string()
}

/// Submits `run` and expects a rejection whose message contains every one of `want`;
/// checks the board folder did not change.
fn rejected(board: &Path, run: &Run, want: &[&str]) {
    ensure_board(board);
    let before = snapshot(board);
    let err = submit_to(board, &run.dir, &[truth()]).unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(err, Error::Rejected { .. }),
        "not a rejection: {msg}"
    );
    for w in want {
        assert!(msg.contains(w), "message lacks {w:?}: {msg}");
    }
    assert_eq!(
        snapshot(board),
        before,
        "a rejected submission changed the board"
    );
}

#[test]
fn honest_run_is_accepted_with_recomputed_scores() {
    let tmp = tempfile::tempdir().unwrap();
    let (board_dir, run_dir) = (tmp.path().join("board"), tmp.path().join("run"));
    Run::honest(&run_dir);
    let report = submit_to(&board_dir, &run_dir, &[truth()]).unwrap();
    assert_eq!(
        report,
        SubmitReport {
            accepted: vec!["svm".into(), "pnn".into()],
            replaced: vec![],
        }
    );
    let board = BoardFile::read(&board_dir.join("board.json")).unwrap();
    assert_eq!(board.benchmark, benchmark());
    let names: Vec<&str> = board.entries.iter().map(|e| e.name.as_str()).collect();
    assert_eq!(names, ["svm", "pnn"], "ranked by pooled accuracy");
    // Both files read back: the same figures (JSON text parsed alike).
    let results = ResultsFile::read(&run_dir.join("results.json")).unwrap();
    for e in &board.entries {
        let claimed = results.entries.iter().find(|r| r.name == e.name).unwrap();
        assert_eq!(e.scores, claimed.scores);
        assert_eq!(e.training_s, Some(4.0));
        assert_eq!(e.model_size_bytes, Some(1234));
        assert_eq!(e.provenance, provenance());
        assert_eq!(e.predictions, format!("predictions/{}.parquet", e.name));
        let stored = std::fs::read(board_dir.join(&e.predictions)).unwrap();
        assert_eq!(
            stored,
            std::fs::read(run_dir.join(&claimed.predictions)).unwrap()
        );
        assert_eq!(sha256_hex(&stored), e.predictions_sha256);
    }
    // svm wrong on ids 0, 7, ..., 56 (9 windows); pnn on 0, 3, ..., 57 (20).
    assert!((board.entries[0].scores.pooled.accuracy() - 51.0 / 60.0).abs() < 1e-12);
    assert!((board.entries[1].scores.pooled.accuracy() - 40.0 / 60.0).abs() < 1e-12);
    assert_eq!(board.comparisons.len(), 1);
    let c = &board.comparisons[0];
    assert_eq!((c.a.as_str(), c.b.as_str(), c.windows), ("svm", "pnn", 60));
    // Discordant: svm right where pnn wrong = multiples of 3 that are not of 7 (20 - 3);
    // pnn right where svm wrong = multiples of 7 that are not of 3 (9 - 3).
    assert_eq!((c.only_a_correct, c.only_b_correct), (17.0, 6.0));
    assert!(c.difference_ci.lo <= c.difference && c.difference <= c.difference_ci.hi);
    // Per recording (b_k, c_k) = (3, 1), (3, 1), (2, 1), (4, 1), (2, 1), (3, 1): Σ d = 11,
    // Σ d² = 23, X² = 121 / 23; scipy.stats.chi2.sf(121 / 23, 1) = 0.021810119143722443.
    assert_eq!(c.recordings, 6);
    let t = c.clustered_mcnemar;
    assert!((t.statistic - 121.0 / 23.0).abs() < 1e-12);
    assert!((t.p - 0.021810119143722443).abs() < 1e-12, "{}", t.p);
    assert_eq!(board.entries[0].scores.ci.units, 6);

    // Submitting again with replace replaces both entries and gives the same entries and
    // comparisons, with the replacement in the history.
    let report = submit_to(&board_dir, &run_dir, &[truth()]).unwrap();
    assert_eq!(report.replaced, vec!["svm".to_string(), "pnn".to_string()]);
    let again = BoardFile::read(&board_dir.join("board.json")).unwrap();
    assert_eq!(
        (&again.entries, &again.comparisons),
        (&board.entries, &board.comparisons)
    );
    let actions: Vec<&str> = again.history.iter().map(|e| e.action.as_str()).collect();
    assert_eq!(actions, ["init", "submit", "replace"]);
    // Without replace, a second submission of the same names is refused.
    let err = submit_without_replace(&board_dir, &run_dir);
    assert!(
        err.contains("\"svm\" is already on the board; pass --replace"),
        "{err}"
    );
}

#[test]
fn a_board_must_exist_and_a_hand_edit_is_caught() {
    let tmp = tempfile::tempdir().unwrap();
    let (board_dir, run_dir) = (tmp.path().join("board"), tmp.path().join("run"));
    Run::honest(&run_dir);
    std::fs::create_dir_all(&board_dir).unwrap();
    let err = submit_without_replace(&board_dir, &run_dir);
    assert!(err.contains("leaderboard init"), "{err}");
    submit_to(&board_dir, &run_dir, &[truth()]).unwrap();
    verify_board(&board_dir).unwrap();
    // Any figure edited by hand breaks the content hash: read, render and verify refuse.
    let path = board_dir.join("board.json");
    let text = std::fs::read_to_string(&path).unwrap();
    let acc = format!("\"accuracy\": {}", 51.0 / 60.0);
    assert!(text.contains(&acc), "{acc}");
    std::fs::write(&path, text.replacen(&acc, "\"accuracy\": 0.999", 1)).unwrap();
    let edited = BoardFile::read(&path).unwrap();
    for e in [
        BoardFile::open(&board_dir).unwrap_err().to_string(),
        terrabench_leaderboards::render::render(&board_dir, &edited)
            .unwrap_err()
            .to_string(),
        verify_board(&board_dir).unwrap_err().to_string(),
    ] {
        assert!(e.contains("does not match its hash"), "{e}");
    }
    // Re-hashed by a forger, the edit is still caught by re-scoring.
    let mut forged = edited;
    forged.write(&path).unwrap();
    let e = verify_board(&board_dir).unwrap_err().to_string();
    assert!(e.contains("board.json says pooled.accuracy = 0.999"), "{e}");
}

#[test]
fn edited_metrics_are_rejected() {
    let tmp = tempfile::tempdir().unwrap();
    let mut run = Run::honest(&tmp.path().join("run"));
    run.edit(|v| v["entries"][1]["scores"]["pooled"]["accuracy"] = (40.0 / 60.0 + 0.1).into());
    rejected(
        &tmp.path().join("board"),
        &run,
        &[
            "entry \"pnn\"",
            "claims pooled.accuracy = 0.7666",
            "recomputed from the predictions: 0.6666",
        ],
    );
}

#[test]
fn an_edited_confidence_interval_is_rejected() {
    let tmp = tempfile::tempdir().unwrap();
    let mut run = Run::honest(&tmp.path().join("run"));
    run.edit(|v| v["entries"][0]["scores"]["ci"]["accuracy"]["hi"] = 1.0.into());
    rejected(
        &tmp.path().join("board"),
        &run,
        &["entry \"svm\"", "claims ci.accuracy.hi = 1.0"],
    );
}

#[test]
fn a_missing_window_is_rejected() {
    let tmp = tempfile::tempdir().unwrap();
    let mut run = Run::honest(&tmp.path().join("run"));
    let mut set = predictions(&truth(), "svm", |id| id % 7 == 0);
    set.rows.retain(|r| r.window_id != 42);
    run.forge_predictions(0, &set);
    rejected(
        &tmp.path().join("board"),
        &run,
        &["svm.parquet", "1 test windows missing, first: ids 42"],
    );
}

#[test]
fn a_duplicated_window_is_rejected() {
    let tmp = tempfile::tempdir().unwrap();
    let mut run = Run::honest(&tmp.path().join("run"));
    let mut set = predictions(&truth(), "svm", |id| id % 7 == 0);
    let mut dup = set.rows[10].clone();
    dup.probabilities = Some(vec![0.2, 0.2, 0.6]);
    set.rows.push(dup);
    run.forge_predictions(0, &set);
    // Rows are written sorted by window id: the copy lands right after the original.
    rejected(
        &tmp.path().join("board"),
        &run,
        &[
            "svm.parquet",
            "window 10",
            "window given twice, rows 10 and 11",
        ],
    );
}

#[test]
fn another_splits_benchmark_id_is_rejected() {
    let tmp = tempfile::tempdir().unwrap();
    let mut run = Run::honest(&tmp.path().join("run"));
    run.results.benchmark.id = "sha256:2222".into();
    run.results.benchmark.split_hash = "sha256:other-split".into();
    run.save();
    rejected(
        &tmp.path().join("board"),
        &run,
        &[
            "results.json is for benchmark sha256:2222; the task gives sha256:1111",
            "another split, dataset or task?",
        ],
    );
}

#[test]
fn probabilities_that_do_not_sum_to_one_are_rejected() {
    let tmp = tempfile::tempdir().unwrap();
    let mut run = Run::honest(&tmp.path().join("run"));
    let mut set = predictions(&truth(), "pnn", |id| id % 3 == 0);
    set.rows[5].probabilities = Some(vec![0.6, 0.3, 0.3]);
    run.forge_predictions(1, &set);
    rejected(
        &tmp.path().join("board"),
        &run,
        &[
            "pnn.parquet",
            "row 5 (window 5)",
            "probabilities sum to 1.2",
        ],
    );
}

#[test]
fn predictions_from_another_dataset_version_are_rejected() {
    let tmp = tempfile::tempdir().unwrap();
    let mut run = Run::honest(&tmp.path().join("run"));
    let mut set = predictions(&truth(), "svm", |id| id % 7 == 0);
    set.meta.dataset_content_hash = Some("sha256:data-v2".into());
    run.forge_predictions(0, &set);
    rejected(
        &tmp.path().join("board"),
        &run,
        &[
            "svm.parquet",
            "made on a different dataset version",
            "sha256:data-v2",
        ],
    );
}

#[test]
fn a_prediction_file_edited_after_the_run_is_rejected() {
    let tmp = tempfile::tempdir().unwrap();
    let run = Run::honest(&tmp.path().join("run"));
    // Turn pnn into a better model without updating results.json.
    let better = predictions(&truth(), "pnn", |_| false);
    write_parquet(&run.dir.join("predictions/pnn.parquet"), &better).unwrap();
    rejected(
        &tmp.path().join("board"),
        &run,
        &["entry \"pnn\"", "prediction file changed after the run"],
    );
}

#[test]
fn a_rejected_submission_leaves_the_board_unchanged() {
    let tmp = tempfile::tempdir().unwrap();
    let board = tmp.path().join("board");
    // An accepted board with two entries.
    let first = Run::honest(&tmp.path().join("first"));
    submit_to(&board, &first.dir, &[truth()]).unwrap();
    let before = snapshot(&board);
    assert!(before.contains_key(Path::new("board.json")));
    assert!(before.contains_key(Path::new("predictions/svm.parquet")));

    // A second run: its first entry is a clean resubmission that would replace `svm`, its
    // second has a forged metric. All or nothing: neither lands.
    let mut second = Run::honest(&tmp.path().join("second"));
    let better = predictions(&truth(), "svm", |_| false);
    second.results.entries[0].scores = evaluate(&truth(), &better, "x").unwrap().scores;
    second.forge_predictions(0, &better);
    second.edit(|v| v["entries"][1]["scores"]["pooled"]["macro_f1"] = 0.99.into());
    rejected(
        &board,
        &second,
        &["entry \"pnn\"", "claims pooled.macro_f1 = 0.99"],
    );
    assert_eq!(snapshot(&board), before);

    // A truth for another window length only: the board's own entries no longer verify
    // against it, so nothing is built on the board.
    let mut t = truth();
    t.window_s = 4.0;
    let err = submit_to(&board, &first.dir, &[t]).unwrap_err().to_string();
    assert!(err.contains("no window length 2 s in the task"), "{err}");
    assert_eq!(snapshot(&board), before);
}

#[test]
fn a_board_for_another_benchmark_refuses_the_run() {
    let tmp = tempfile::tempdir().unwrap();
    let board = tmp.path().join("board");
    let run = Run::honest(&tmp.path().join("run"));
    submit_to(&board, &run.dir, &[truth()]).unwrap();
    let path = board.join("board.json");
    let mut b = BoardFile::read(&path).unwrap();
    b.benchmark.id = "sha256:3333".into();
    b.write(&path).unwrap();
    rejected(&board, &run, &["the board is for benchmark sha256:3333"]);
}

#[test]
fn a_name_bench_and_score_refuse_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let mut run = Run::honest(&tmp.path().join("run"));
    run.results.entries[1].name = "pnn v2/../x".into();
    run.save();
    rejected(
        &tmp.path().join("board"),
        &run,
        &[
            "entry \"pnn v2/../x\"",
            "cannot be a file name: it contains ' '",
            "bench and score refuse such a name too",
        ],
    );
}
