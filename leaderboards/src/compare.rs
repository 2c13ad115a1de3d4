//! Paired comparison of two entries on the same test windows: a paired bootstrap over
//! recordings of the accuracy difference (95 % percentile interval) and McNemar's exact
//! test on the windows one entry gets right and the other wrong.

use serde::{Deserialize, Serialize};

use crate::bootstrap::Interval;

/// `a` against `b` on the same windows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// Entry name of the first (the better-ranked) entry.
    pub a: String,
    /// Entry name of the second.
    pub b: String,
    /// Window length (s) both were scored at.
    pub window_s: f64,
    /// Windows compared.
    pub windows: usize,
    /// Pooled accuracy of `a`.
    pub accuracy_a: f64,
    /// Pooled accuracy of `b`.
    pub accuracy_b: f64,
    /// `accuracy_a - accuracy_b`.
    pub difference: f64,
    /// 95 % interval of the difference, paired bootstrap over recordings.
    pub difference_ci: Interval,
    /// Windows `a` classifies correctly and `b` does not.
    pub only_a_correct: usize,
    /// Windows `b` classifies correctly and `a` does not.
    pub only_b_correct: usize,
    /// Two-sided exact McNemar p-value (binomial on the discordant windows).
    pub mcnemar_p: f64,
}
