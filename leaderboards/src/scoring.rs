//! Classification metrics over hard decisions (paper 001 §IV: accuracy, sensitivity =
//! recall, specificity, precision, F1; confusion matrix). A declined window (no class)
//! counts as an error for accuracy and recall and is kept in its own confusion column.

use serde::{Deserialize, Serialize};

/// Per-class figures.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct ClassMetrics {
    /// Class name.
    pub class: String,
    /// Test windows of this class.
    pub support: usize,
    /// TP / (TP + FP); 0 when nothing was predicted as this class.
    pub precision: f64,
    /// TP / (TP + FN), the sensitivity; 0 when the class has no window.
    pub recall: f64,
    /// TN / (TN + FP).
    pub specificity: f64,
    /// Harmonic mean of precision and recall; 0 when both are 0.
    pub f1: f64,
}

/// Metrics of one set of predictions.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Metrics {
    /// Windows scored.
    pub windows: usize,
    /// Fraction of windows whose decision equals the truth.
    pub accuracy: f64,
    /// Unweighted mean of per-class F1.
    pub macro_f1: f64,
    /// Windows the model declined to classify.
    pub declined: usize,
    /// Per class, in class order.
    pub per_class: Vec<ClassMetrics>,
    /// `confusion[true][predicted]`; the last column counts declined windows.
    pub confusion: Vec<Vec<usize>>,
}

/// `a / b`, 0 when `b` is 0 (the zero-division rule of every ratio here, as
/// scikit-learn's `zero_division=0`).
fn ratio(a: usize, b: usize) -> f64 {
    if b == 0 {
        0.0
    } else {
        a as f64 / b as f64
    }
}

/// Precision, recall and F1 of one class from its true positives, support (windows of
/// the class) and windows predicted as it.
fn precision_recall_f1(tp: usize, support: usize, predicted: usize) -> (f64, f64, f64) {
    let precision = ratio(tp, predicted);
    let recall = ratio(tp, support);
    let f1 = if precision + recall == 0.0 {
        0.0
    } else {
        2.0 * precision * recall / (precision + recall)
    };
    (precision, recall, f1)
}

/// Accuracy and macro-F1 of the windows `idx` (repeats allowed) of `truth` /
/// `predicted` with `k` classes, without building a [`Metrics`] (the bootstrap calls this
/// a thousand times per interval). Accuracy is [`score`]'s on that subset; macro-F1
/// averages over the classes the subset holds (true or predicted), which equals
/// [`score`]'s whenever every class appears.
pub fn accuracy_and_macro_f1(
    k: usize,
    truth: &[u16],
    predicted: &[Option<u16>],
    idx: &[usize],
) -> (f64, f64) {
    let (mut tp, mut support, mut pred) = (vec![0usize; k], vec![0usize; k], vec![0usize; k]);
    for &i in idx {
        let t = truth[i] as usize;
        support[t] += 1;
        if let Some(p) = predicted[i] {
            pred[p as usize] += 1;
            if p as usize == t {
                tp[t] += 1;
            }
        }
    }
    let correct: usize = tp.iter().sum();
    // Macro over the classes the resample holds (true or predicted), scikit-learn's
    // default label set: a resample that happens to draw no recording of a class would
    // otherwise score that class's F1 as 0 and drag the interval far below the point.
    let seen: Vec<usize> = (0..k).filter(|&c| support[c] + pred[c] > 0).collect();
    let f1: f64 = seen
        .iter()
        .map(|&c| precision_recall_f1(tp[c], support[c], pred[c]).2)
        .sum();
    (ratio(correct, idx.len()), f1 / seen.len().max(1) as f64)
}

/// Scores `predicted` against `truth` for `classes` (paper 001 §IV): `truth[i]` and
/// `predicted[i]` index `classes`; `None` is a declined window.
pub fn score(classes: &[String], truth: &[u16], predicted: &[Option<u16>]) -> Metrics {
    let k = classes.len();
    let mut confusion = vec![vec![0usize; k + 1]; k];
    for (&t, p) in truth.iter().zip(predicted) {
        let col = p.map_or(k, |p| p as usize);
        confusion[t as usize][col] += 1;
    }
    let n = truth.len();
    let correct: usize = (0..k).map(|c| confusion[c][c]).sum();
    let per_class: Vec<ClassMetrics> = (0..k)
        .map(|c| {
            let tp = confusion[c][c];
            let support: usize = confusion[c].iter().sum();
            let predicted_c: usize = (0..k).map(|t| confusion[t][c]).sum();
            let fp = predicted_c - tp;
            let negatives = n - support;
            let (precision, recall, f1) = precision_recall_f1(tp, support, predicted_c);
            ClassMetrics {
                class: classes[c].clone(),
                support,
                precision,
                recall,
                specificity: ratio(negatives - fp, negatives),
                f1,
            }
        })
        .collect();
    Metrics {
        windows: n,
        accuracy: ratio(correct, n),
        macro_f1: per_class.iter().map(|c| c.f1).sum::<f64>() / k.max(1) as f64,
        declined: confusion.iter().map(|r| r[k]).sum(),
        per_class,
        confusion,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subset_summary_agrees_with_score() {
        let classes: Vec<String> = ["a", "b", "c"].map(String::from).to_vec();
        let truth = [0u16, 0, 1, 2, 2, 1, 0];
        let pred = [Some(0), None, Some(1), Some(1), Some(2), Some(0), Some(0)];
        let idx = [0usize, 2, 2, 3, 5, 6, 6];
        let (t, p): (Vec<u16>, Vec<Option<u16>>) = idx.iter().map(|&i| (truth[i], pred[i])).unzip();
        let m = score(&classes, &t, &p);
        assert_eq!(
            accuracy_and_macro_f1(3, &truth, &pred, &idx),
            (m.accuracy, m.macro_f1)
        );
    }

    #[test]
    fn hand_computed_example() {
        let classes = vec!["a".to_string(), "b".to_string()];
        // truth a a a b b; predicted a b (declined) b b
        let m = score(
            &classes,
            &[0, 0, 0, 1, 1],
            &[Some(0), Some(1), None, Some(1), Some(1)],
        );
        assert_eq!(m.confusion, vec![vec![1, 1, 1], vec![0, 2, 0]]);
        assert!((m.accuracy - 0.6).abs() < 1e-12);
        assert_eq!(m.declined, 1);
        let a = &m.per_class[0];
        assert_eq!(
            (a.precision, a.recall, a.specificity),
            (1.0, 1.0 / 3.0, 1.0)
        );
        let b = &m.per_class[1];
        assert!((b.precision - 2.0 / 3.0).abs() < 1e-12 && b.recall == 1.0);
        assert!((b.specificity - 2.0 / 3.0).abs() < 1e-12);
        assert!((b.f1 - 0.8).abs() < 1e-12);
    }
}
