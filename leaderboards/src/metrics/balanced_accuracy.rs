//! Balanced accuracy (Brodersen, Ong, Stephan & Buhmann 2010, "The balanced accuracy and
//! its posterior distribution", ICPR 2010, pp. 3121–3124, Sec. 2: the mean of the
//! per-class accuracies, here over k classes): the mean over the classes that have
//! scored windows of the per-class recall,
//!
//! ```text
//!   BA = Σ_{c : support_c > 0} TP_c / support_c  /  |{c : support_c > 0}|
//! ```
//!
//! 0 when no class has a window. A declined window is an error (a miss of its true
//! class), as in accuracy. A class that is only decided, never true, is left out. This is
//! scikit-learn's `balanced_accuracy_score(y_true, y_pred)` (not adjusted), which leaves
//! out labels with no true sample, with a declined window given a label outside the
//! classes.

use super::{Counts, Direction, Format, Metric};

/// Balanced accuracy: the mean per-class recall over the classes with windows.
pub(super) static METRIC: Metric = Metric {
    id: "balanced_accuracy",
    name: "balanced accuracy",
    definition: "the mean over the classes with windows of the share of each class's \
                 windows classified as it (a declined window is an error)",
    citation: "Brodersen et al. 2010 (ICPR), Sec. 2, over k classes; scikit-learn's \
               `balanced_accuracy_score`",
    direction: Direction::HigherIsBetter,
    format: Format::Percent,
    interval: true,
    required: false,
    compute,
};

fn compute(c: &Counts) -> f64 {
    c.mean_over(|k| c.support[k] > 0, |k| c.recall(k))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_recall_over_the_classes_with_windows() {
        // truth a a a a b c, decided a a (declined) b b d: recalls a 2/4, b 1/1, c 0/1;
        // d is only decided, never true, and is left out.
        let c = Counts::of(
            4,
            [
                (0, Some(0)),
                (0, Some(0)),
                (0, None),
                (0, Some(1)),
                (1, Some(1)),
                (2, Some(3)),
            ],
        );
        assert_eq!(METRIC.value(&c), (0.5 + 1.0 + 0.0) / 3.0);
        assert_eq!(METRIC.value(&Counts::of(4, [])), 0.0);
    }
}
