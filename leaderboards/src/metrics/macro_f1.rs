//! Macro-F1: the per-class F1 of paper 001 §IV (`F1_c = 2 P_c R_c / (P_c + R_c)`, 0 when
//! `P_c + R_c = 0`) averaged without weights, `Σ_{c present} F1_c / |present|`, over the
//! classes *present*, those among the scored windows' true labels or non-declined
//! decisions (`support_c + predicted_c > 0`); 0 when no class is present. This is the mean
//! of the per-class F1s (scikit-learn's `average="macro"`), not the F1 of the mean
//! precision and recall.
//!
//! A declined window is an error: a miss (false negative) of its true class and a
//! prediction of no class. This equals scikit-learn's `f1_score(y_true, y_pred,
//! labels=sorted(set(y_true) | set(p for p in y_pred if p is not declined)),
//! average="macro", zero_division=0)` with a declined window given a label outside the
//! classes. Pooled and per fold, a class that no window holds, truly or as a decision, is
//! left out rather than counted as an F1 of 0.
//!
//! In the bootstrap resamples the label set is fixed instead ([`super::LabelSet::Fixed`]):
//! the classes of the benchmark's test truth, in every resample, with F1 = 0 for a class
//! no drawn window holds, as `f1_score(..., labels=L, average="macro", zero_division=0)`.
//! With recordings of one class each, a resample often misses a class; letting the set
//! follow the resample would average over 3 classes in one resample and 4 in the next,
//! which makes the interval erratic (it can then lie mostly above the point figure).

use super::{Counts, Direction, Format, Metric};

/// Macro-F1 over the classes present.
pub(super) static METRIC: Metric = Metric {
    id: "macro_f1",
    name: "macro-F1",
    definition: "the unweighted mean of the per-class F1 over the classes among the windows' \
                 true labels or decisions",
    citation: "Vulpi et al. 2021 (paper 001), Sec. IV (per-class F1), averaged as \
               scikit-learn's `average=\"macro\"`",
    direction: Direction::HigherIsBetter,
    format: Format::Fraction,
    interval: true,
    required: true,
    compute,
};

fn compute(c: &Counts) -> f64 {
    c.mean_over(|k| c.in_label_set(k), |k| c.f1(k))
}
