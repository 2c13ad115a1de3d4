//! The rows a model is fitted on, checked at every fit. Normalization statistics live
//! inside the models (each standardizes on what `fit` receives), so "training-only
//! normalization" holds exactly when `fit` receives the fold's training rows (plus its
//! validation rows for models that select nothing on them) and no test row. The rows are
//! selected through [`Prepared::sides`]; [`check_fit_rows`] re-derives them from the fold's
//! lists in the split file instead, and a difference is an error, not a warning.

use std::collections::HashSet;

use anyhow::{bail, Result};
use terrabench_dataset::splits::{Fold, Segment};

use super::{Prepared, Side};

/// The rows of one fold that a model sees.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FoldRows {
    /// Rows handed to `fit` (ascending).
    pub fit: Vec<usize>,
    /// Validation rows (early stopping, selection; ascending).
    pub validation: Vec<usize>,
    /// Test rows, only ever predicted (ascending).
    pub test: Vec<usize>,
}

impl Prepared {
    /// The rows of fold `fold_pos` (position in the split's fold list): `fit` is its
    /// training rows, plus its validation rows unless the model `uses_validation` (early
    /// stopping on them instead).
    pub fn fold_rows(&self, fold_pos: usize, uses_validation: bool) -> FoldRows {
        let (mut fit, validation, test) = (
            self.rows(fold_pos, Side::Train),
            self.rows(fold_pos, Side::Validation),
            self.rows(fold_pos, Side::Test),
        );
        if !uses_validation {
            fit.extend_from_slice(&validation);
            fit.sort_unstable();
        }
        FoldRows {
            fit,
            validation,
            test,
        }
    }
}

/// Refuses `rows` unless `rows.fit` is exactly the windows of `fold`'s train list (and
/// validation list, unless `uses_validation`) and `rows.validation` lies in its
/// validation list, with no test window in either: the fold's lists are read from the
/// split file, not from the sides the rows were selected by.
pub fn check_fit_rows(
    p: &Prepared,
    fold: &Fold,
    rows: &FoldRows,
    uses_validation: bool,
) -> Result<()> {
    fn set<'a>(lists: &[&'a Vec<Segment>]) -> HashSet<&'a Segment> {
        lists.iter().flat_map(|l| l.iter()).collect()
    }
    let (fitted, fitted_name) = if uses_validation {
        (set(&[&fold.train]), "train")
    } else {
        (
            set(&[&fold.train, &fold.validation]),
            "train and validation",
        )
    };
    let (validation, test) = (set(&[&fold.validation]), set(&[&fold.test]));
    let segment_of = |i: usize| &p.segments[p.windows[i].segment as usize];
    for (what, list, allowed, name) in [
        ("fit", &rows.fit, &fitted, fitted_name),
        ("validation", &rows.validation, &validation, "validation"),
    ] {
        for &i in list {
            let seg = segment_of(i);
            if test.contains(seg) {
                bail!(
                    "fold {}: window {i} handed to {what} is a test window (segment {seg})",
                    fold.index
                );
            }
            if !allowed.contains(seg) {
                bail!(
                    "fold {}: window {i} handed to {what} is not in the fold's {name} lists \
                     (segment {seg})",
                    fold.index
                );
            }
        }
    }
    let expected = (0..p.len())
        .filter(|&i| fitted.contains(segment_of(i)))
        .count();
    if rows.fit.len() != expected || rows.fit.windows(2).any(|w| w[0] >= w[1]) {
        bail!(
            "fold {}: {} rows handed to fit, the fold's {fitted_name} lists hold {expected} \
             distinct windows",
            fold.index,
            rows.fit.len()
        );
    }
    Ok(())
}
