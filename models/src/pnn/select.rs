//! Selection of the PNN's σ on held-out rows (leave one group out, the validation rows,
//! or leave one window out): each query's distances to the patterns it is scored against
//! are computed once and summed for every σ of the grid, and the winning densities at
//! the chosen σ set the "unclassifiable" threshold.

use rayon::prelude::*;

use super::{argmax, dot32, exp_neg, NEGLIGIBLE};

/// Which rows σ is selected on, and which training patterns each of them is scored
/// against.
pub(super) enum HeldOut<'a> {
    /// Leave one group out: query `i` against the patterns of the other groups.
    Groups(&'a [u32]),
    /// The validation rows, against every pattern.
    Validation,
    /// Leave one window out (no groups, no validation rows).
    LeaveOneOut,
}

impl HeldOut<'_> {
    /// Whether training pattern `j` counts for query `i`.
    fn includes(&self, i: usize, j: usize) -> bool {
        match self {
            HeldOut::Validation => true,
            HeldOut::Groups(g) => g[j] != g[i],
            HeldOut::LeaveOneOut => j != i,
        }
    }

    /// The fit report's remark on how σ was chosen.
    pub(super) fn note(&self) -> &'static str {
        match self {
            HeldOut::Validation => "sigma chosen on the validation rows",
            HeldOut::Groups(_) => "sigma chosen by leave-one-group-out",
            HeldOut::LeaveOneOut => "sigma chosen by leave-one-window-out (no groups given): optimistic with overlapping windows; use fit_grouped",
        }
    }
}

/// Scoring of held-out queries against the unit-normalised training patterns.
pub(super) struct HeldOutScores<'a> {
    /// `n × d` unit rows.
    pub(super) patterns: &'a [f32],
    pub(super) labels: &'a [u16],
    pub(super) d: usize,
    pub(super) n_classes: usize,
    pub(super) held_out: HeldOut<'a>,
}

impl HeldOutScores<'_> {
    /// Per query (`queries`: unit rows, `qlabels` their classes), for each σ of `grid`:
    /// whether the winning class is the true one, and the winning log density.
    pub(super) fn score(
        &self,
        queries: &[f32],
        qlabels: &[u16],
        grid: &[f64],
    ) -> Vec<Vec<(bool, f64)>> {
        let d = self.d;
        (0..qlabels.len())
            .into_par_iter()
            .map(|i| {
                let (per_class, dmin) = self.class_distances(i, &queries[i * d..(i + 1) * d]);
                let mut dens = vec![0.0; self.n_classes];
                grid.iter()
                    .map(|&s| {
                        sorted_log_density(&per_class, &dmin, s, &mut dens);
                        let w = argmax(&dens);
                        (w == qlabels[i] as usize && dens[w].is_finite(), dens[w])
                    })
                    .collect()
            })
            .collect()
    }

    /// Distances `1 − z` from query `i` (unit row `qi`) to the patterns it is scored
    /// against, per class, shifted by the class minimum (returned) and sorted: every σ then
    /// sums only the terms that are not negligible.
    fn class_distances(&self, i: usize, qi: &[f32]) -> (Vec<Vec<f64>>, Vec<f64>) {
        let k = self.n_classes;
        let mut per_class: Vec<Vec<f64>> = vec![Vec::new(); k];
        for (j, p) in self.patterns.chunks_exact(self.d).enumerate() {
            if self.held_out.includes(i, j) {
                per_class[self.labels[j] as usize].push(1.0 - dot32(qi, p));
            }
        }
        let mut dmin = vec![f64::INFINITY; k];
        for (c, v) in per_class.iter_mut().enumerate() {
            v.sort_by(f64::total_cmp);
            if let Some(&m) = v.first() {
                dmin[c] = m;
                v.iter_mut().for_each(|x| *x -= m);
            }
        }
        (per_class, dmin)
    }
}

/// Per-class log mean activation at `sigma` from the shifted, sorted distances of
/// [`HeldOutScores::class_distances`] (`−inf` for a class without patterns), into `dens`.
fn sorted_log_density(per_class: &[Vec<f64>], dmin: &[f64], sigma: f64, dens: &mut [f64]) {
    let inv = 1.0 / (sigma * sigma);
    for (c, v) in per_class.iter().enumerate() {
        dens[c] = if v.is_empty() {
            f64::NEG_INFINITY
        } else {
            let mut sum = 0.0;
            for &x in v {
                let t = x * inv;
                if t > NEGLIGIBLE {
                    break;
                }
                sum += exp_neg(t);
            }
            (sum / v.len() as f64).ln() - dmin[c] * inv
        };
    }
}

/// The σ index of best held-out accuracy (ties go to the larger σ: smoother boundaries)
/// and its number of correct queries.
pub(super) fn best_sigma(scores: &[Vec<(bool, f64)>], n_sigma: usize) -> (usize, usize) {
    let correct: Vec<usize> = (0..n_sigma)
        .map(|s| scores.iter().filter(|q| q[s].0).count())
        .collect();
    let best = (0..n_sigma).fold(0, |b, s| if correct[s] >= correct[b] { s } else { b });
    (best, correct[best])
}

/// Log of the "unclassifiable" threshold: the `quantile` quantile of the held-out winning
/// log densities at σ number `best` (`−inf`, never reject, for quantile 0).
pub(super) fn reject_threshold(scores: &[Vec<(bool, f64)>], best: usize, quantile: f64) -> f64 {
    let mut wins: Vec<f64> = scores
        .iter()
        .map(|q| q[best].1)
        .filter(|v| v.is_finite())
        .collect();
    wins.sort_by(|a, b| a.total_cmp(b));
    if quantile > 0.0 && !wins.is_empty() {
        wins[((wins.len() as f64 * quantile) as usize).min(wins.len() - 1)]
    } else {
        f64::NEG_INFINITY
    }
}
