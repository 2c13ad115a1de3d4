//! Accuracy (Vulpi et al. 2021, paper 001 §IV): the share of scored windows whose decision
//! is their true class, `Σ_c TP_c / N`. A declined window is an error.

use super::{ratio, Counts, Direction, Format, Metric};

/// Accuracy: correct windows over scored windows.
pub(super) static METRIC: Metric = Metric {
    id: "accuracy",
    name: "accuracy",
    definition: "the share of windows classified as their true class (a declined window is \
                 an error)",
    citation: "Vulpi et al. 2021 (paper 001), Sec. IV",
    direction: Direction::HigherIsBetter,
    format: Format::Percent,
    interval: true,
    required: true,
    compute,
};

fn compute(c: &Counts) -> f64 {
    ratio(c.correct(), c.windows)
}
