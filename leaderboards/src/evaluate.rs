//! Verified scoring of a prediction file against a benchmark's [`Truth`]: the one function
//! that turns predictions into [`Scores`], used by the runner for its own models and by
//! boards and `score` for submissions.
//!
//! Verification comes first and refuses rather than guesses: a file made for another
//! benchmark or dataset version, a window that is unknown, duplicated, in the wrong fold
//! or missing, a probability vector that is not a distribution. Only a complete, clean set
//! of decisions (one per test window) is scored, with paper 001 §IV's metrics pooled and
//! per fold, and 95 % intervals from a bootstrap over recordings.

use std::collections::{BTreeMap, HashMap};

use crate::bootstrap::{group_members, DEFAULT_RESAMPLES, DEFAULT_SEED};
use crate::error::{Error, Result};
use crate::metrics::{bootstrap_intervals, Counts, LabelSet};
use crate::predictions::{Prediction, PredictionSet, PredictionsMeta};
use crate::results::{ConfidenceIntervals, Scores};
use crate::scoring::{mean_sd, score};
use crate::truth::{Truth, TruthWindow};

/// Largest negative probability accepted (rounding of a producer's softmax).
pub const PROBABILITY_NEGATIVE_TOLERANCE: f64 = 1e-6;

/// Largest accepted distance of a probability row's sum from 1.
pub const PROBABILITY_SUM_TOLERANCE: f64 = 1e-3;

/// Window ids listed in the "missing windows" message.
const MISSING_SHOWN: usize = 5;

/// A verified, scored prediction file.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// Metrics recomputed from the predictions.
    pub scores: Scores,
    /// Decision per truth window, in [`Truth::windows`] order (`None` = declined).
    pub decisions: Vec<Option<u16>>,
}

/// Verifies `set` against `truth` and scores it; `source` names the file in messages.
/// See [`decisions`] for what is refused.
pub fn evaluate(truth: &Truth, set: &PredictionSet, source: &str) -> Result<Evaluation> {
    let decisions = decisions(truth, set, source)?;
    Ok(Evaluation {
        scores: scores(truth, &decisions),
        decisions,
    })
}

/// Verifies `set` against `truth` and returns the decision per truth window (in
/// [`Truth::windows`] order), without scoring. Each row's decision is its `predicted`
/// class when given; else, in a file with a `predicted` column
/// ([`PredictionSet::decisions_given`]), declined; else the argmax of its probabilities
/// (the first on ties). Probability columns are in [`crate::predictions::PredictionsMeta::classes`]
/// order, or the truth's when the file names none.
///
/// Refused ([`Error::Rejected`], naming `source` and the 0-based data row or window id):
/// metadata for another benchmark, dataset version, window length or class list; an
/// unknown window id; a window given twice; a fold, label, recording or time span that
/// differs from the truth; a `predicted` that is not a class; probabilities of the wrong
/// length, not finite, negative (below −1e-6) or not summing to 1 (±1e-3); a row with
/// neither a decision nor probabilities where decisions are not given; then, after all
/// rows, a fold without any prediction, and missing windows.
pub fn decisions(truth: &Truth, set: &PredictionSet, source: &str) -> Result<Vec<Option<u16>>> {
    check_meta(truth, &set.meta, source)?;
    let class_of: HashMap<&str, u16> = truth
        .classes
        .iter()
        .enumerate()
        .map(|(i, c)| (c.as_str(), i as u16))
        .collect();
    let index_of: HashMap<u32, usize> = truth
        .windows
        .iter()
        .enumerate()
        .map(|(i, w)| (w.id, i))
        .collect();

    // Row that gave each truth window, and the decision.
    let mut given: Vec<Option<usize>> = vec![None; truth.windows.len()];
    let mut decisions: Vec<Option<u16>> = vec![None; truth.windows.len()];
    let mut fold_rows = vec![0usize; truth.folds];
    for (r, row) in set.rows.iter().enumerate() {
        let id = row.window_id;
        let reject =
            |what: String| Error::rejected(format!("{source}: row {r} (window {id}): {what}"));
        let &i = index_of
            .get(&id)
            .ok_or_else(|| reject("not a test window of this benchmark".into()))?;
        if let Some(first) = given[i] {
            return Err(reject(format!("window given twice, rows {first} and {r}")));
        }
        given[i] = Some(r);
        let w = &truth.windows[i];
        check_row(truth, w, row).map_err(reject)?;
        if let Some(n) = fold_rows.get_mut(w.fold as usize) {
            *n += 1;
        }
        decisions[i] = decision(truth, &class_of, row, set.decisions_given).map_err(reject)?;
    }
    check_complete(truth, &given, &fold_rows, source)?;
    Ok(decisions)
}

/// Refuses metadata made for another benchmark, dataset version, window length or class
/// list (a field the file leaves out is not checked).
fn check_meta(truth: &Truth, meta: &PredictionsMeta, source: &str) -> Result<()> {
    if let Some(id) = &meta.benchmark_id {
        if *id != truth.benchmark_id {
            return Err(Error::rejected(format!(
                "{source}: made for benchmark {id}, this benchmark is {}",
                truth.benchmark_id
            )));
        }
    }
    if let Some(hash) = &meta.dataset_content_hash {
        if *hash != truth.dataset_content_hash {
            return Err(Error::rejected(format!(
                "{source}: made on a different dataset version (content hash {hash}, this \
                 benchmark's dataset is {})",
                truth.dataset_content_hash
            )));
        }
    }
    if let Some(w) = meta.window_s {
        if !crate::truth::same_window(w, truth.window_s) {
            return Err(Error::rejected(format!(
                "{source}: made for {w} s windows, this truth has {} s windows",
                truth.window_s
            )));
        }
    }
    if !meta.classes.is_empty() && meta.classes != truth.classes {
        return Err(Error::rejected(format!(
            "{source}: classes {:?} ({}) differ from the benchmark's {:?} ({})",
            meta.classes,
            meta.classes.len(),
            truth.classes,
            truth.classes.len()
        )));
    }
    Ok(())
}

/// What is wrong with `row` as a prediction for truth window `w`: its fold, or a label,
/// recording or time span it gives that differs from the truth.
fn check_row(truth: &Truth, w: &TruthWindow, row: &Prediction) -> std::result::Result<(), String> {
    if row.fold != w.fold {
        return Err(format!(
            "fold {}, the window is a test window of fold {}",
            row.fold, w.fold
        ));
    }
    let true_class = &truth.classes[w.label as usize];
    if let Some(label) = row.label.as_ref().filter(|l| *l != true_class) {
        return Err(format!("label {label:?}, the truth is {true_class:?}"));
    }
    if let Some(rec) = row.recording.as_ref().filter(|r| **r != w.recording) {
        return Err(format!("recording {rec:?}, the truth is {:?}", w.recording));
    }
    for (name, got, want) in [
        ("start_ns", row.start_ns, w.start_ns),
        ("end_ns", row.end_ns, w.end_ns),
    ] {
        if let Some(got) = got.filter(|&g| g != want) {
            return Err(format!("{name} {got}, the truth is {want}"));
        }
    }
    Ok(())
}

/// The decision of `row` (see [`decisions`]), or what is wrong with its `predicted` class
/// or its probabilities.
fn decision(
    truth: &Truth,
    class_of: &HashMap<&str, u16>,
    row: &Prediction,
    decisions_given: bool,
) -> std::result::Result<Option<u16>, String> {
    let predicted = row
        .predicted
        .as_deref()
        .map(|p| {
            class_of.get(p).copied().ok_or_else(|| {
                format!(
                    "predicted {p:?} is not a class of this benchmark {:?}",
                    truth.classes
                )
            })
        })
        .transpose()?;
    let most_probable = row
        .probabilities
        .as_deref()
        .map(|p| argmax(&truth.classes, p))
        .transpose()?;
    match (predicted, decisions_given) {
        (Some(p), _) => Ok(Some(p)),
        (None, true) => Ok(None),
        (None, false) => most_probable.map(Some).ok_or_else(|| {
            "neither a decision nor probabilities (the file has no predicted column)".into()
        }),
    }
}

/// The most probable class of `p` (the first on ties), or why `p` is not a distribution
/// over `classes`: the wrong length, a value not finite or negative (below
/// −[`PROBABILITY_NEGATIVE_TOLERANCE`]), a sum off 1 by more than
/// [`PROBABILITY_SUM_TOLERANCE`].
fn argmax(classes: &[String], p: &[f32]) -> std::result::Result<u16, String> {
    let k = classes.len();
    if p.len() != k {
        return Err(format!("{} probabilities for {k} classes", p.len()));
    }
    if let Some((c, v)) = p.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(format!("probability of {:?} is {v}", classes[c]));
    }
    if let Some((c, v)) = p
        .iter()
        .enumerate()
        .find(|(_, &v)| (v as f64) < -PROBABILITY_NEGATIVE_TOLERANCE)
    {
        return Err(format!("probability of {:?} is negative ({v})", classes[c]));
    }
    let sum: f64 = p.iter().map(|&v| v as f64).sum();
    if (sum - 1.0).abs() > PROBABILITY_SUM_TOLERANCE {
        return Err(format!(
            "probabilities sum to {sum}, not 1 (±{PROBABILITY_SUM_TOLERANCE})"
        ));
    }
    let mut best = 0;
    for (c, &v) in p.iter().enumerate() {
        if v > p[best] {
            best = c;
        }
    }
    Ok(best as u16)
}

/// After all rows: refuses a fold with test windows but no prediction (`fold_rows`: rows
/// per fold), then missing windows (`given`: the row of each truth window).
fn check_complete(
    truth: &Truth,
    given: &[Option<usize>],
    fold_rows: &[usize],
    source: &str,
) -> Result<()> {
    let mut truth_folds = vec![0usize; truth.folds];
    for w in &truth.windows {
        if let Some(n) = truth_folds.get_mut(w.fold as usize) {
            *n += 1;
        }
    }
    if let Some(f) = (0..truth.folds).find(|&f| truth_folds[f] > 0 && fold_rows[f] == 0) {
        return Err(Error::rejected(format!(
            "{source}: fold {f} has no predictions ({} test windows)",
            truth_folds[f]
        )));
    }
    let missing: Vec<u32> = given
        .iter()
        .zip(&truth.windows)
        .filter(|(g, _)| g.is_none())
        .map(|(_, w)| w.id)
        .collect();
    if !missing.is_empty() {
        let shown: Vec<String> = missing
            .iter()
            .take(MISSING_SHOWN)
            .map(u32::to_string)
            .collect();
        return Err(Error::rejected(format!(
            "{source}: {} test windows missing, first: ids {}",
            missing.len(),
            shown.join(", ")
        )));
    }
    Ok(())
}

/// Recording index of each truth window (recordings numbered in name order): the groups
/// of the bootstrap over recordings.
pub fn recording_groups(truth: &Truth) -> Vec<u32> {
    let names: BTreeMap<&str, u32> = truth
        .windows
        .iter()
        .map(|w| (w.recording.as_str(), 0))
        .collect();
    let names: BTreeMap<&str, u32> = names
        .into_keys()
        .enumerate()
        .map(|(i, n)| (n, i as u32))
        .collect();
    truth
        .windows
        .iter()
        .map(|w| names[w.recording.as_str()])
        .collect()
}

/// Scores of `decisions` (one per truth window, in [`Truth::windows`] order): pooled and
/// per fold `0..truth.folds` with [`score`], the mean and sample standard deviation (n − 1)
/// of the accuracies of the folds that have test windows, and 95 % intervals of every
/// interval-bearing metric from one bootstrap over the windows' recordings
/// ([`bootstrap_intervals`], [`DEFAULT_RESAMPLES`], [`DEFAULT_SEED`]), with the number of
/// those recordings. Macro-F1's resamples all average over the classes of the test truth
/// ([`LabelSet::Fixed`], recorded as [`crate::results::ConfidenceIntervals::macro_f1_labels`]).
///
/// # Panics
/// When `decisions` is not one per truth window (a caller bug).
pub fn scores(truth: &Truth, decisions: &[Option<u16>]) -> Scores {
    assert_eq!(
        decisions.len(),
        truth.windows.len(),
        "one decision per truth window"
    );
    let labels: Vec<u16> = truth.windows.iter().map(|w| w.label).collect();
    let pooled = score(&truth.classes, &labels, decisions);
    let folds: Vec<_> = (0..truth.folds)
        .map(|f| {
            let (t, d): (Vec<u16>, Vec<Option<u16>>) = truth
                .windows
                .iter()
                .zip(decisions)
                .filter(|(w, _)| w.fold as usize == f)
                .map(|(w, d)| (w.label, *d))
                .unzip();
            score(&truth.classes, &t, &d)
        })
        .collect();
    let acc: Vec<f64> = folds
        .iter()
        .filter(|m| m.windows > 0)
        .map(|m| m.accuracy())
        .collect();
    let (mean, std) = mean_sd(&acc);
    let groups = recording_groups(truth);
    let k = truth.classes.len();
    let level = 0.95;
    let mut fixed = vec![false; k];
    for &t in &labels {
        fixed[t as usize] = true;
    }
    let intervals = bootstrap_intervals(&groups, DEFAULT_RESAMPLES, DEFAULT_SEED, level, |idx| {
        Counts::of(k, idx.iter().map(|&i| (labels[i], decisions[i])))
            .over(LabelSet::Fixed(fixed.clone()))
    });
    let macro_f1_labels = (0..k)
        .filter(|&c| fixed[c])
        .map(|c| truth.classes[c].clone())
        .collect();
    Scores {
        pooled,
        folds,
        fold_accuracy_mean: mean,
        fold_accuracy_std: std,
        ci: ConfidenceIntervals {
            level,
            resamples: DEFAULT_RESAMPLES,
            seed: DEFAULT_SEED,
            unit: "recording".into(),
            units: group_members(&groups).len(),
            macro_f1_labels: Some(macro_f1_labels),
            intervals,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn truth() -> Truth {
        Truth {
            benchmark_id: "sha256:bench".into(),
            dataset_content_hash: "sha256:data".into(),
            classes: vec!["a".into(), "b".into()],
            folds: 2,
            window_s: 1.0,
            windows: (0..8)
                .map(|i| TruthWindow {
                    id: i * 2,
                    fold: i % 2,
                    recording: format!("r{}", i / 2),
                    start_ns: i as i64 * 10,
                    end_ns: i as i64 * 10 + 10,
                    label: (i % 3 == 0) as u16,
                })
                .collect(),
        }
    }

    fn honest(t: &Truth) -> PredictionSet {
        PredictionSet {
            meta: PredictionsMeta {
                benchmark_id: Some(t.benchmark_id.clone()),
                dataset_content_hash: Some(t.dataset_content_hash.clone()),
                model: Some("m".into()),
                window_s: Some(1.0),
                classes: t.classes.clone(),
            },
            rows: t
                .windows
                .iter()
                .map(|w| Prediction {
                    window_id: w.id,
                    fold: w.fold,
                    recording: Some(w.recording.clone()),
                    start_ns: Some(w.start_ns),
                    end_ns: Some(w.end_ns),
                    label: Some(t.classes[w.label as usize].clone()),
                    predicted: None,
                    probabilities: Some(if w.id % 6 == 0 {
                        vec![0.3, 0.7]
                    } else {
                        vec![0.6, 0.4]
                    }),
                })
                .collect(),
            decisions_given: false,
        }
    }

    fn rejected(t: &Truth, set: &PredictionSet) -> String {
        match evaluate(t, set, "p.parquet") {
            Err(Error::Rejected { what }) => what,
            other => panic!("expected a rejection, got {other:?}"),
        }
    }

    #[test]
    fn honest_set_scores_its_argmax() {
        let t = truth();
        let e = evaluate(&t, &honest(&t), "p.parquet").unwrap();
        let want: Vec<Option<u16>> = t
            .windows
            .iter()
            .map(|w| Some((w.id % 6 == 0) as u16))
            .collect();
        assert_eq!(e.decisions, want);
        assert_eq!(e.scores.folds.len(), 2);
        let labels: Vec<u16> = t.windows.iter().map(|w| w.label).collect();
        assert_eq!(e.scores.pooled, score(&t.classes, &labels, &want));
        let ci = &e.scores.ci;
        assert_eq!(
            (ci.resamples, ci.seed, ci.unit.as_str(), ci.units),
            (1000, DEFAULT_SEED, "recording", 4)
        );
        let (acc, ci) = (e.scores.pooled.accuracy(), ci.accuracy());
        assert!(ci.lo <= acc + 1e-12 && ci.hi >= acc - 1e-12);
        let m = (e.scores.folds[0].accuracy() + e.scores.folds[1].accuracy()) / 2.0;
        assert!((e.scores.fold_accuracy_mean - m).abs() < 1e-12);
        // Sample standard deviation of two folds: |a0 - a1| / sqrt(2).
        let d = (e.scores.folds[0].accuracy() - e.scores.folds[1].accuracy()).abs();
        assert!((e.scores.fold_accuracy_std - d / 2f64.sqrt()).abs() < 1e-12);
        // Deterministic.
        assert_eq!(e, evaluate(&t, &honest(&t), "p.parquet").unwrap());
    }

    #[test]
    fn explicit_decisions_and_declines() {
        let t = truth();
        let mut s = honest(&t);
        s.decisions_given = true;
        s.rows[0].predicted = Some("a".into());
        s.rows[1].probabilities = None;
        let e = evaluate(&t, &s, "p").unwrap();
        assert_eq!(e.decisions[0], Some(0));
        assert_eq!(e.decisions[1], None);
        assert_eq!(e.scores.pooled.declined, 7);
    }

    /// Asserts that `edit` of the honest set is rejected with a message naming the file
    /// and containing `want`.
    fn assert_rejected(edit: &dyn Fn(&mut PredictionSet), want: &str) {
        let t = truth();
        let mut s = honest(&t);
        edit(&mut s);
        let msg = rejected(&t, &s);
        assert!(msg.contains("p.parquet") && msg.contains(want), "{msg}");
    }

    #[test]
    fn metadata_for_another_benchmark_is_rejected() {
        assert_rejected(
            &|s| s.meta.benchmark_id = Some("x".into()),
            "made for benchmark x, this benchmark is sha256:bench",
        );
        assert_rejected(
            &|s| s.meta.dataset_content_hash = Some("x".into()),
            "made on a different dataset version",
        );
        assert_rejected(&|s| s.meta.window_s = Some(2.0), "made for 2 s windows");
        assert_rejected(&|s| s.meta.classes.reverse(), "differ from the benchmark's");
        assert_rejected(&|s| s.meta.classes.push("c".into()), "(3) differ");
    }

    #[test]
    fn rows_that_differ_from_the_truth_are_rejected_with_row_and_reason() {
        assert_rejected(
            &|s| s.rows[3].window_id = 1,
            "row 3 (window 1): not a test window",
        );
        assert_rejected(
            &|s| s.rows[5] = s.rows[2].clone(),
            "row 5 (window 4): window given twice, rows 2 and 5",
        );
        assert_rejected(
            &|s| s.rows[1].fold = 0,
            "row 1 (window 2): fold 0, the window is a test window of fold 1",
        );
        assert_rejected(
            &|s| s.rows[1].label = Some("b".into()),
            "row 1 (window 2): label \"b\"",
        );
        assert_rejected(
            &|s| s.rows[1].recording = Some("r9".into()),
            "recording \"r9\"",
        );
        assert_rejected(
            &|s| s.rows[1].start_ns = Some(11),
            "start_ns 11, the truth is 10",
        );
        assert_rejected(
            &|s| s.rows[1].end_ns = Some(11),
            "end_ns 11, the truth is 20",
        );
        assert_rejected(
            &|s| s.rows[2].predicted = Some("z".into()),
            "row 2 (window 4): predicted \"z\" is not a class",
        );
    }

    #[test]
    fn probabilities_that_are_not_a_distribution_are_rejected() {
        assert_rejected(
            &|s| s.rows[2].probabilities = Some(vec![1.0]),
            "1 probabilities for 2 classes",
        );
        assert_rejected(
            &|s| s.rows[2].probabilities = Some(vec![f32::NAN, 1.0]),
            "probability of \"a\" is NaN",
        );
        assert_rejected(
            &|s| s.rows[2].probabilities = Some(vec![f32::INFINITY, 1.0]),
            "is inf",
        );
        assert_rejected(
            &|s| s.rows[2].probabilities = Some(vec![-0.1, 1.1]),
            "negative (-0.1)",
        );
        assert_rejected(
            &|s| s.rows[2].probabilities = Some(vec![0.5, 0.6]),
            "probabilities sum to 1.1",
        );
        assert_rejected(
            &|s| s.rows[2].probabilities = None,
            "row 2 (window 4): neither a decision nor probabilities",
        );
    }

    #[test]
    fn incomplete_sets_are_rejected() {
        assert_rejected(
            &|s| s.rows.retain(|r| r.fold != 1),
            "fold 1 has no predictions (4 test windows)",
        );
        assert_rejected(
            &|s| s.rows.retain(|r| r.window_id != 6 && r.window_id != 10),
            "2 test windows missing, first: ids 6, 10",
        );
    }

    #[test]
    fn tolerances_accept_rounding() {
        let t = truth();
        let mut s = honest(&t);
        s.rows[0].probabilities = Some(vec![-5e-7, 1.0005]);
        assert!(evaluate(&t, &s, "p").is_ok());
    }

    #[test]
    fn recording_groups_number_by_name() {
        let t = truth();
        assert_eq!(recording_groups(&t), vec![0, 0, 1, 1, 2, 2, 3, 3]);
    }
}
