//! Classification metrics over hard decisions (paper 001 §IV: accuracy, sensitivity =
//! recall, specificity, precision, F1; confusion matrix). A declined window (no class)
//! counts as an error for accuracy and recall and is kept in its own confusion column.
//!
//! The scalar figures (accuracy, macro-F1, ...) are the registered [`crate::metrics`],
//! each computed from the scored set's one [`Counts`]; this module adds the per-class
//! figures and the confusion matrix.

use serde::{Deserialize, Serialize};

use crate::metrics::{Counts, Figures, Metric, ACCURACY};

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
    /// Every registered metric's value ([`crate::metrics::ALL`]), keyed by metric id and
    /// stored flattened here (`"accuracy": …, "macro_f1": …`).
    #[serde(flatten)]
    pub figures: Figures<f64>,
    /// Windows the model declined to classify.
    pub declined: usize,
    /// Per class, in class order.
    pub per_class: Vec<ClassMetrics>,
    /// `confusion[true][predicted]`; the last column counts declined windows.
    pub confusion: Vec<Vec<usize>>,
}

impl Metrics {
    /// Fraction of windows whose decision equals the truth.
    pub fn accuracy(&self) -> f64 {
        self.figures.required(ACCURACY)
    }

    /// The value of metric `m`; `None` when the file these metrics were read from
    /// predates `m`.
    pub fn figure(&self, m: &Metric) -> Option<f64> {
        self.figures.get(m)
    }
}

/// Mean and sample standard deviation (n − 1) of `v`, as fold accuracies are summarised
/// (mean ± sd); `(0, 0)` for no values and sd 0 for one.
pub fn mean_sd(v: &[f64]) -> (f64, f64) {
    if v.is_empty() {
        return (0.0, 0.0);
    }
    let n = v.len();
    let mean = v.iter().sum::<f64>() / n as f64;
    let var = v.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / (n.max(2) - 1) as f64;
    (mean, var.sqrt())
}

/// Scores `predicted` against `truth` for `classes` (paper 001 §IV): `truth[i]` and
/// `predicted[i]` index `classes`; `None` is a declined window. Every registered metric is
/// computed from the set's [`Counts`].
pub fn score(classes: &[String], truth: &[u16], predicted: &[Option<u16>]) -> Metrics {
    let k = classes.len();
    let mut confusion = vec![vec![0usize; k + 1]; k];
    for (&t, p) in truth.iter().zip(predicted) {
        let col = p.map_or(k, |p| p as usize);
        confusion[t as usize][col] += 1;
    }
    let counts = Counts::from_confusion(&confusion);
    let per_class: Vec<ClassMetrics> = (0..k)
        .map(|c| ClassMetrics {
            class: classes[c].clone(),
            support: counts.support[c],
            precision: counts.precision(c),
            recall: counts.recall(c),
            specificity: counts.specificity(c),
            f1: counts.f1(c),
        })
        .collect();
    Metrics {
        windows: counts.windows,
        figures: Figures::from_fn(|m| m.value(&counts)),
        declined: counts.declined(),
        per_class,
        confusion,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::MACRO_F1;

    #[test]
    fn mean_sd_is_the_sample_standard_deviation() {
        assert_eq!(mean_sd(&[]), (0.0, 0.0));
        assert_eq!(mean_sd(&[2.0]), (2.0, 0.0));
        let (m, s) = mean_sd(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(m, 2.5);
        assert!((s - 1.290_994_448_735_805_6).abs() < 1e-12);
    }

    #[test]
    fn subset_counts_agree_with_score() {
        let classes: Vec<String> = ["a", "b", "c"].map(String::from).to_vec();
        let truth = [0u16, 0, 1, 2, 2, 1, 0];
        let pred = [Some(0), None, Some(1), Some(1), Some(2), Some(0), Some(0)];
        let idx = [0usize, 2, 2, 3, 5, 6, 6];
        let (t, p): (Vec<u16>, Vec<Option<u16>>) = idx.iter().map(|&i| (truth[i], pred[i])).unzip();
        let m = score(&classes, &t, &p);
        let c = Counts::of(3, idx.iter().map(|&i| (truth[i], pred[i])));
        for metric in crate::metrics::ALL {
            assert_eq!(Some(metric.value(&c)), m.figure(metric), "{}", metric.id);
        }
    }

    #[test]
    fn macro_f1_leaves_out_classes_no_window_holds() {
        let classes: Vec<String> = ["a", "b", "c", "d"].map(String::from).to_vec();
        // Class c is never true but predicted once (F1 0, counted); d is neither true nor
        // predicted (left out); one window of b is declined (a miss of b, no prediction).
        let truth = [0u16, 0, 1, 1, 1];
        let pred = [Some(0), Some(2), Some(1), Some(1), None];
        let m = score(&classes, &truth, &pred);
        let (fa, fb) = (2.0 / 3.0, 0.8);
        assert_eq!(m.per_class[2].f1, 0.0);
        let f1 = m.figure(MACRO_F1).unwrap();
        assert!((f1 - (fa + fb + 0.0) / 3.0).abs() < 1e-15);
        // Nothing scored, or only declined windows of one class.
        assert_eq!(score(&classes, &[], &[]).figure(MACRO_F1), Some(0.0));
        assert_eq!(score(&classes, &[3], &[None]).figure(MACRO_F1), Some(0.0));
        assert_eq!(MACRO_F1.value(&Counts::of(4, [])), 0.0);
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
        assert!((m.accuracy() - 0.6).abs() < 1e-12);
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

    #[test]
    fn metrics_json_keeps_the_schema_1_layout() {
        let m = score(&["a".to_string()], &[0], &[Some(0)]);
        let text = serde_json::to_string(&m).unwrap();
        assert!(
            text.starts_with(r#"{"windows":1,"accuracy":1.0,"#),
            "{text}"
        );
        assert_eq!(serde_json::from_str::<Metrics>(&text).unwrap(), m);
    }
}
