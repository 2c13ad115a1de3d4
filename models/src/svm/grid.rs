//! Paper 000's model selection for its visual SVM (Sec. V): "we performed a grid search to
//! determine the best SVM parameters on the training data, selecting a regularization
//! coefficient of 50.0 and an RBF kernel with width 7.0". The width is on the scale of
//! the paper's features; on another camera's histograms the same search finds another
//! value, so the search, not its result, is the recipe.
//!
//! [`SvmGrid`] holds the candidates (C × RBF width σ); [`select`] fits each candidate on
//! the training rows outside a held-out share of the training **groups** (windows of one
//! segment or recording stay together, so overlapping or adjacent windows never score
//! each other) and keeps the candidate with the best held-out accuracy against the labels
//! it is given — for the self-supervised track, the clusters' labels, never ground truth.
//! Declined rows count as errors. Ties keep the earlier candidate (the grid lists the
//! paper's values first).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{GammaSpec, Svm, SvmConfig};
use crate::classes::ClassMap;
use crate::classifier::{accuracy, Classifier};
use crate::error::{ModelError, Result};
use crate::matrix::FeatureMatrix;

/// The candidates of a grid search over C and the RBF width.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SvmGrid {
    /// Box constraints C, in preference order.
    pub c: Vec<f64>,
    /// RBF widths σ (`γ = 1/(2σ²)`), in preference order.
    pub width: Vec<f64>,
    /// Every `holdout`-th training group (in ascending group id) is held out (≥ 2).
    pub holdout: u32,
}

impl SvmGrid {
    /// Paper 000's values first (C = 50, σ = 7), then a factor-10 step in C and factor-5
    /// steps in σ past the spread of 1024-pixel count histograms (distances between two
    /// patches' histograms reach √2·1024), a third of the groups held out. (The first
    /// run of this grid on the synthetic default chose σ = 875, then its largest value,
    /// in every fold, on held-out training groups: the grid was extended by one step.)
    pub fn paper000() -> Self {
        Self {
            c: vec![50.0, 5.0, 500.0],
            width: vec![7.0, 35.0, 175.0, 875.0, 4375.0],
            holdout: 3,
        }
    }
}

/// One candidate's held-out figure.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GridPoint {
    /// Box constraint.
    pub c: f64,
    /// RBF width σ.
    pub width: f64,
    /// Accuracy on the held-out groups against the labels given.
    pub holdout_accuracy: f64,
}

/// The chosen candidate, every candidate's figure and the configuration to refit with.
#[derive(Clone, Debug)]
pub struct GridChoice {
    /// `base` with the chosen C and width.
    pub config: SvmConfig,
    /// Every candidate, in grid order.
    pub points: Vec<GridPoint>,
    /// Index of the chosen one in `points`.
    pub chosen: usize,
}

impl GridChoice {
    /// One line for fit notes: the choice and what it was chosen on.
    pub fn note(&self) -> String {
        let p = &self.points[self.chosen];
        format!(
            "grid search over {} (C, RBF width) candidates on held-out training groups, \
             scored against the labels the SVM is trained on: C = {}, width = {} ({:.1} % \
             held-out accuracy)",
            self.points.len(),
            p.c,
            p.width,
            100.0 * p.holdout_accuracy
        )
    }
}

/// Rows of the held-out groups and the rest.
fn holdout_rows(groups: &[u32], every: u32) -> (Vec<usize>, Vec<usize>) {
    let mut ids: Vec<u32> = groups.to_vec();
    ids.sort_unstable();
    ids.dedup();
    let held: std::collections::HashSet<u32> = ids
        .iter()
        .enumerate()
        .filter(|(rank, _)| *rank as u32 % every == every - 1)
        .map(|(_, &g)| g)
        .collect();
    (0..groups.len()).partition(|&i| !held.contains(&groups[i]))
}

/// Chooses C and the RBF width of `base` by the held-out accuracy of each candidate of
/// `grid` (see the module docs). `labels` are in `0..n_classes`; a class absent from the
/// inner training rows is simply never predicted there.
pub fn select(
    base: &SvmConfig,
    grid: &SvmGrid,
    x: &FeatureMatrix,
    labels: &[u16],
    groups: &[u32],
    n_classes: usize,
) -> Result<GridChoice> {
    if grid.c.is_empty() || grid.width.is_empty() || grid.holdout < 2 {
        let allowed = "at least one C, one width and holdout ≥ 2";
        return Err(ModelError::parameter(&base.name, "grid", grid, allowed));
    }
    let (fit_rows, held) = holdout_rows(groups, grid.holdout);
    let x_fit = x.select_rows(&fit_rows);
    let y_fit: Vec<u16> = fit_rows.iter().map(|&i| labels[i]).collect();
    let map = ClassMap::new(&y_fit, n_classes);
    if held.is_empty() || map.len() < 2 {
        return Err(ModelError::InsufficientData(format!(
            "{}: the grid search needs held-out groups and two classes outside them \
             ({} groups, {} classes outside the held-out ones)",
            base.name,
            groups.len(),
            map.len()
        )));
    }
    // The candidates and the choice are plain fits (no nested search).
    let base = &SvmConfig {
        grid: None,
        ..base.clone()
    };
    let x_held = x.select_rows(&held);
    let y_held: Vec<u16> = held.iter().map(|&i| labels[i]).collect();
    let y_local = map.to_local(&y_fit);
    let candidates: Vec<(f64, f64)> = grid
        .c
        .iter()
        .flat_map(|&c| grid.width.iter().map(move |&w| (c, w)))
        .collect();
    // Independent fits, in parallel; collected in grid order (deterministic).
    let points = candidates
        .par_iter()
        .map(|&(c, width)| {
            let mut svm = Svm::new(SvmConfig {
                c,
                gamma: GammaSpec::RbfWidth(width),
                ..base.clone()
            });
            svm.fit(&x_fit, &y_local, map.len(), None)?;
            let pred = map.to_global(&svm.predict(&x_held)?);
            Ok(GridPoint {
                c,
                width,
                holdout_accuracy: accuracy(&pred, &y_held).unwrap_or(0.0),
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let chosen = (0..points.len()).fold(0, |best, i| {
        if points[i].holdout_accuracy > points[best].holdout_accuracy {
            i
        } else {
            best
        }
    });
    let config = SvmConfig {
        c: points[chosen].c,
        gamma: GammaSpec::RbfWidth(points[chosen].width),
        ..base.clone()
    };
    Ok(GridChoice {
        config,
        points,
        chosen,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testdata::blobs;

    #[test]
    fn holds_out_whole_groups() {
        let groups = [5, 5, 1, 1, 9, 9, 2, 7];
        let (fit, held) = holdout_rows(&groups, 2);
        // Ascending ids 1, 2, 5, 7, 9: ranks 1 and 3 (ids 2 and 7) are held out.
        assert_eq!(held, [6, 7]);
        assert_eq!(fit, [0, 1, 2, 3, 4, 5]);
    }

    #[test]
    fn picks_a_width_on_the_data_scale_and_prefers_earlier_ties() {
        // Blobs 60 apart with unit noise: σ = 0.01 isolates every row (held-out rows
        // are declined), σ = 10 separates the classes.
        let (x, y) = blobs(3, 4, 30, 60.0, 2);
        let groups: Vec<u32> = (0..x.rows() as u32).map(|i| i / 3).collect();
        let grid = SvmGrid {
            c: vec![50.0],
            width: vec![0.01, 10.0, 20.0],
            holdout: 3,
        };
        let choice = select(&SvmConfig::paper000(), &grid, &x, &y, &groups, 3).unwrap();
        assert_eq!(choice.points.len(), 3);
        assert!(
            choice.points[0].holdout_accuracy < 0.5,
            "{:?}",
            choice.points
        );
        assert_eq!(choice.chosen, 1, "{:?}", choice.points);
        assert_eq!(choice.config.gamma, GammaSpec::RbfWidth(10.0));
        assert!(choice.note().contains("width = 10"));
    }

    #[test]
    fn refuses_an_empty_grid_or_no_held_out_group() {
        let (x, y) = blobs(2, 2, 10, 5.0, 1);
        let empty = SvmGrid {
            c: vec![],
            width: vec![1.0],
            holdout: 3,
        };
        let base = SvmConfig::paper000();
        assert!(select(&base, &empty, &x, &y, &[0; 20], 2).is_err());
        let one_group = select(&base, &SvmGrid::paper000(), &x, &y, &[0; 20], 2);
        assert!(one_group.is_err());
    }
}
