//! 95 % confidence intervals by a bootstrap over recordings (cluster bootstrap): windows
//! of one recording are correlated (overlapping, same terrain patch, same run), so
//! resampling windows would understate the uncertainty; resampling whole recordings does
//! not. Percentile intervals; a seeded SplitMix64 generator makes them reproducible.

use serde::{Deserialize, Serialize};

/// A closed interval `[lo, hi]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}
