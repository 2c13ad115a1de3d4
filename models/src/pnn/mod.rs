//! Probabilistic neural network (Specht 1990) as used by paper 003 (DuPont et al.,
//! "Frequency response method for terrain classification", eq. 6–8): input vectors are
//! normalised to unit length, the pattern layer computes `z = tᵀt_j` (eq. 6) and the
//! activation `exp(−(1 − z)/σ²)` (= `exp(−‖t − t_j‖²/(2σ²))` on unit vectors), and each
//! class's density is the mean activation over its training patterns (eq. 8; the common
//! factor `(2π)^{N/2} σ^N` is dropped since it is equal for all classes). Equal priors.
//!
//! Improvements the project makes:
//! - the features are **z-scored on the training rows** before the unit-length
//!   normalisation ([`PnnConfig::paper003`]): paper 003's three axes mix units (m/s² for
//!   z-acceleration, rad/s for the two rates), and raw, the acceleration spectrum dominates
//!   the dot product `tᵀt_j`; standardised, every bin counts alike. The paper's form
//!   without it is [`PnnConfig::paper003_raw`] (docs/results/vulpi-partition.md, "Against
//!   the papers");
//! - σ is chosen on a log grid by **leave-one-group-out** on the training set
//!   ([`Classifier::fit_grouped`]: a whole partition is held out at a time, because
//!   leaving out one overlapping window leaks its neighbours);
//!   each training row's kernel row is computed once and reused for every σ. Without
//!   groups, validation data (if any) picks σ, else plain leave-one-out (with a note);
//! - an "unclassifiable" threshold: a row whose winning class density falls below the
//!   `reject_quantile` quantile of the held-out winning densities at the chosen σ is
//!   declined ([`Classifier::predict`] gives `None`).
//!
//! `predict_proba` returns the class densities normalised to sum to 1 (posteriors under
//! equal priors), computed in log space so they never underflow to 0/0.

mod select;

use select::{best_sigma, reject_threshold, HeldOut, HeldOutScores};

use crate::classifier::{accuracy, check_len, Classifier, FitInput, FitReport};
use crate::error::{ModelError, Result};
use crate::matrix::{argmax, FeatureMatrix, Matrix};
use crate::standardize::Standardizer;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Kind tag of this model's saved form ([`crate::registry::load_model`]).
pub(crate) const SAVED_KIND: &str = "pnn";

/// PNN hyper-parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PnnConfig {
    /// Name shown in reports.
    pub name: String,
    /// Candidate smoothing parameters σ (on unit-normalised vectors).
    pub sigma_grid: Vec<f64>,
    /// Fraction of held-out training rows whose winning density defines the
    /// "unclassifiable" threshold (0 disables rejection).
    pub reject_quantile: f64,
    /// z-score features on the training rows (sample std, constant columns dropped) before
    /// the unit-length normalisation, so that features of different units (paper 003's
    /// m/s² and rad/s spectra) weigh alike in the kernel; off = paper 003 as printed.
    pub standardize: bool,
}

impl PnnConfig {
    /// Paper 003 with the project's improvements (the `pnn-paper003` preset): features
    /// z-scored on the training rows, 30 σ values log-spaced over [0.003, 3],
    /// leave-one-group-out selection, 1 % unclassifiable threshold. The standardisation is
    /// fixed a priori (unit mismatch of the three axes), not selected on any score.
    pub fn paper003() -> Self {
        Self {
            name: "pnn-paper003".into(),
            standardize: true,
            ..Self::paper003_raw()
        }
    }

    /// [`PnnConfig::paper003`] without the standardisation: unit-normalised raw FFT
    /// magnitudes as paper 003 prints them (where the m/s² axis outweighs the rad/s axes;
    /// 50.75 % against 75.61 % on the Vulpi partition task,
    /// docs/results/vulpi-partition.md).
    pub fn paper003_raw() -> Self {
        let sigma_grid = (0..30)
            .map(|i| 0.003 * 1000f64.powf(i as f64 / 29.0))
            .collect();
        Self {
            name: "pnn-paper003-raw".into(),
            sigma_grid,
            reject_quantile: 0.01,
            standardize: false,
        }
    }

    /// Refuses an empty or non-positive σ grid and a reject quantile outside `[0, 1)`.
    fn check(&self) -> Result<()> {
        let grid = &self.sigma_grid;
        if grid.is_empty() || grid.iter().any(|s| !(*s > 0.0 && s.is_finite())) {
            return Err(ModelError::parameter(
                "PNN",
                "sigma_grid",
                grid,
                "a non-empty list of positive finite widths",
            ));
        }
        if !(0.0..1.0).contains(&self.reject_quantile) {
            return Err(ModelError::parameter(
                "PNN",
                "reject_quantile",
                self.reject_quantile,
                "in [0, 1)",
            ));
        }
        Ok(())
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Fitted {
    d: usize,
    /// Training-set z-scoring (when enabled).
    scaler: Option<Standardizer>,
    /// Unit-normalised training rows, `n × d`.
    patterns: Vec<f32>,
    labels: Vec<u16>,
    n_classes: usize,
    sigma: f64,
    /// Log of the winning-density threshold (−inf = never reject).
    log_reject: f64,
}

/// A fitted or unfitted PNN.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pnn {
    /// Hyper-parameters.
    pub config: PnnConfig,
    fitted: Option<Fitted>,
}

/// Kernel terms `exp(−t)` with `t` above this (< 1e-20 of the class's largest term) are
/// skipped: they cannot change a sum that already holds a term equal to 1.
const NEGLIGIBLE: f64 = 46.0;

/// `exp(−t)` for `t ∈ [0, NEGLIGIBLE]` by range reduction `t/ln 2 = k + f`, `|f| ≤ ½`, and
/// a degree-11 Taylor polynomial of `e^{−f ln 2}` (relative error < 1e-14). Branch-free
/// and inlined, so the kernel sums vectorise; libm's `exp` was the PNN's bottleneck.
#[inline(always)]
fn exp_neg(t: f64) -> f64 {
    let y = t * std::f64::consts::LOG2_E;
    let k = y.round();
    let g = (k - y) * std::f64::consts::LN_2; // e^{−t} = 2^{−k} · e^{g}, |g| ≤ ln2/2
    let mut p = 1.0 / 39_916_800.0;
    for c in [
        3_628_800.0,
        362_880.0,
        40_320.0,
        5_040.0,
        720.0,
        120.0,
        24.0,
        6.0,
        2.0,
        1.0,
        1.0,
    ] {
        p = p * g + 1.0 / c;
    }
    p * f64::from_bits(((1023 - k as i64) as u64) << 52)
}

/// Unit-length rows (after optional z-scoring); zero rows stay zero.
fn unit_rows(x: &FeatureMatrix, scaler: Option<&Standardizer>) -> Result<Vec<f32>> {
    let d = scaler.map_or(x.cols(), |s| s.n_out());
    let z: Vec<f64> = match scaler {
        Some(s) => s.transform(x)?,
        None => x.as_slice().iter().map(|&v| v as f64).collect(),
    };
    let mut out = Vec::with_capacity(z.len());
    for r in z.chunks_exact(d.max(1)) {
        let n = r.iter().map(|v| v * v).sum::<f64>().sqrt();
        let s = if n > 0.0 { 1.0 / n } else { 0.0 };
        out.extend(r.iter().map(|&v| (v * s) as f32));
    }
    Ok(out)
}

fn dot32(a: &[f32], b: &[f32]) -> f64 {
    let mut s = [0.0f32; 8];
    let (ca, ra) = a.split_at(a.len() / 8 * 8);
    let (cb, rb) = b.split_at(ca.len());
    for (x, y) in ca.chunks_exact(8).zip(cb.chunks_exact(8)) {
        for k in 0..8 {
            s[k] += x[k] * y[k];
        }
    }
    let mut t: f64 = s.iter().map(|&v| v as f64).sum();
    for (x, y) in ra.iter().zip(rb) {
        t += (*x as f64) * (*y as f64);
    }
    t
}

/// Per-class log mean activation for distances `dist` (1 − z) of one query, with a mask
/// of included training rows; `scratch_min` holds the per-class minimum distance.
fn class_log_density(
    dist: &[f64],
    labels: &[u16],
    include: impl Fn(usize) -> bool,
    k: usize,
    sigma: f64,
    dmin: &[f64],
    out: &mut [f64],
) {
    let inv = 1.0 / (sigma * sigma);
    let mut sum = vec![0.0f64; k];
    let mut cnt = vec![0usize; k];
    for (j, (&dj, &l)) in dist.iter().zip(labels).enumerate() {
        if include(j) {
            let c = l as usize;
            let t = (dj - dmin[c]) * inv;
            if t <= NEGLIGIBLE {
                sum[c] += exp_neg(t);
            }
            cnt[c] += 1;
        }
    }
    for c in 0..k {
        out[c] = if cnt[c] == 0 {
            f64::NEG_INFINITY
        } else {
            (sum[c] / cnt[c] as f64).ln() - dmin[c] * inv
        };
    }
}

impl Pnn {
    /// An unfitted PNN.
    pub fn new(config: PnnConfig) -> Self {
        Self {
            config,
            fitted: None,
        }
    }

    /// The σ chosen at fit.
    pub fn sigma(&self) -> Option<f64> {
        self.fitted.as_ref().map(|f| f.sigma)
    }

    /// Per-row log class densities (`n × K`, f64) of `x` against all patterns.
    fn log_densities(&self, x: &FeatureMatrix) -> Result<(Vec<f64>, &Fitted)> {
        let f = self.fitted.as_ref().ok_or(ModelError::NotFitted)?;
        x.check_features(f.d, "features")?;
        let q = unit_rows(x, f.scaler.as_ref())?;
        let dp = f.scaler.as_ref().map_or(f.d, |s| s.n_out()).max(1);
        let k = f.n_classes;
        let mut out = vec![0.0f64; x.rows() * k];
        out.par_chunks_mut(k)
            .zip(q.par_chunks(dp))
            .for_each(|(o, qi)| {
                let dist: Vec<f64> = f
                    .patterns
                    .chunks_exact(dp)
                    .map(|p| 1.0 - dot32(qi, p))
                    .collect();
                let mut dmin = vec![f64::INFINITY; k];
                for (&dj, &l) in dist.iter().zip(&f.labels) {
                    dmin[l as usize] = dmin[l as usize].min(dj);
                }
                class_log_density(&dist, &f.labels, |_| true, k, f.sigma, &dmin, o);
            });
        Ok((out, f))
    }
}

/// Class posteriors (softmax of the log densities, uniform where every density is 0) of
/// rows of `k` log densities.
fn posteriors(ld: &[f64], k: usize) -> Result<Matrix> {
    let mut out = Vec::with_capacity(ld.len());
    for row in ld.chunks_exact(k) {
        let m = row.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        if !m.is_finite() {
            out.extend(std::iter::repeat_n(1.0 / k as f32, k));
            continue;
        }
        let s: f64 = row.iter().map(|v| (v - m).exp()).sum();
        out.extend(row.iter().map(|v| ((v - m).exp() / s) as f32));
    }
    Matrix::new(ld.len() / k.max(1), k, out)
}

/// The most probable class of each row, or `None` below the reject threshold.
fn decisions(ld: &[f64], f: &Fitted) -> Vec<Option<u16>> {
    ld.chunks_exact(f.n_classes)
        .map(|row| {
            let w = argmax(row);
            (row[w].is_finite() && row[w] >= f.log_reject).then_some(w as u16)
        })
        .collect()
}

impl Classifier for Pnn {
    crate::classifier::described_by_config!(saved as SAVED_KIND);

    /// Fits; σ is chosen on held-out `groups` when given, else on the validation rows, else
    /// leave-one-out.
    fn fit_checked(&mut self, input: FitInput<'_>) -> Result<FitReport> {
        let (train, labels, n_classes) = (input.train(), input.labels(), input.n_classes());
        self.config.check()?;
        let scaler = if self.config.standardize {
            Some(Standardizer::fit(train, true)?)
        } else {
            None
        };
        let patterns = unit_rows(train, scaler.as_ref())?;
        let mut notes = Vec::new();
        let (held_out, queries, qlabels) = match (input.groups(), input.validation()) {
            (Some(g), _) => (HeldOut::Groups(g), patterns.clone(), labels.to_vec()),
            (None, Some((vx, vy))) => {
                check_len("validation labels", vx.rows(), vy.len())?;
                vx.check_features(train.cols(), "validation features")?;
                let queries = unit_rows(vx, scaler.as_ref())?;
                (HeldOut::Validation, queries, vy.to_vec())
            }
            (None, None) => (HeldOut::LeaveOneOut, patterns.clone(), labels.to_vec()),
        };
        notes.push(held_out.note().into());
        let d = scaler.as_ref().map_or(train.cols(), |s| s.n_out());
        let scores = HeldOutScores {
            patterns: &patterns,
            labels,
            d,
            n_classes,
            held_out,
        }
        .score(&queries, &qlabels, &self.config.sigma_grid);
        let (best, correct) = best_sigma(&scores, self.config.sigma_grid.len());
        let sigma = self.config.sigma_grid[best];
        let log_reject = reject_threshold(&scores, best, self.config.reject_quantile);
        notes.push(format!(
            "sigma = {sigma:.5} (held-out accuracy {:.4})",
            correct as f64 / qlabels.len().max(1) as f64
        ));
        self.fitted = Some(Fitted {
            d: train.cols(),
            scaler,
            patterns,
            labels: labels.to_vec(),
            n_classes,
            sigma,
            log_reject,
        });
        let train_accuracy = accuracy(&self.predict(train)?, labels);
        input.report(self, train_accuracy, self.config.sigma_grid.len(), notes)
    }

    fn predict_proba(&self, x: &FeatureMatrix) -> Result<Matrix> {
        let (ld, f) = self.log_densities(x)?;
        posteriors(&ld, f.n_classes)
    }

    fn predict(&self, x: &FeatureMatrix) -> Result<Vec<Option<u16>>> {
        let (ld, f) = self.log_densities(x)?;
        Ok(decisions(&ld, f))
    }

    fn predict_with_proba(&self, x: &FeatureMatrix) -> Result<(Matrix, Vec<Option<u16>>)> {
        let (ld, f) = self.log_densities(x)?;
        Ok((posteriors(&ld, f.n_classes)?, decisions(&ld, f)))
    }

    fn size_bytes(&self) -> usize {
        self.fitted
            .as_ref()
            .map_or(0, |f| f.patterns.len() * 4 + f.labels.len() * 2 + 16)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testdata::blobs;

    #[test]
    fn exp_neg_matches_libm() {
        for i in 0..=4600 {
            let t = i as f64 * 0.01;
            let (a, b) = (exp_neg(t), (-t).exp());
            assert!((a - b).abs() <= 1e-13 * b, "{t}: {a} vs {b}");
        }
    }

    #[test]
    fn grouped_selection_and_unclassifiable_threshold() {
        // Positive-orthant classes; the query −e1 points away from every pattern.
        let (mut x, y) = blobs(2, 3, 40, 3.0, 8);
        for r in 0..x.rows() {
            for v in x.row_mut(r) {
                *v = v.abs() + 0.1;
            }
        }
        let groups: Vec<u32> = (0..80).map(|i| i / 8).collect();
        // Raw rows: the geometry of the positive orthant is what is tested.
        let mut m = Pnn::new(PnnConfig::paper003_raw());
        let r = m.fit_grouped(&x, &y, &groups, 2, None).unwrap();
        assert!(r.notes.iter().any(|n| n.contains("leave-one-group-out")));
        assert!(m.sigma().unwrap() > 0.0);
        let q = FeatureMatrix::new(
            2,
            3,
            vec![-1.0, 0.0, 0.0, x.get(0, 0), x.get(0, 1), x.get(0, 2)],
        )
        .unwrap();
        let pred = m.predict(&q).unwrap();
        assert_eq!(pred[0], None);
        assert_eq!(pred[1], Some(y[0]));
        assert!(m.fit_grouped(&x, &y, &groups[1..], 2, None).is_err());
    }

    /// Paper 003's mixed units in miniature: columns 0–1 (m/s²-like, 100× larger) are
    /// class-blind noise, columns 2–3 (rad/s-like) carry the class. Raw, the direction of a
    /// row is mostly its noise; z-scored on the training rows, the informative columns count.
    #[test]
    fn standardisation_lets_small_unit_features_count() {
        let (mut x, y) = blobs(2, 4, 60, 4.0, 5);
        let mut rng = crate::rng::SplitMix64::new(9);
        for r in 0..x.rows() {
            let row = x.row_mut(r);
            row[0] = 100.0 * (0.2 + 2.0 * rng.next_f64() as f32);
            row[1] = 100.0 * (0.2 + 2.0 * rng.next_f64() as f32);
            row[2] = 5.0 + row[2] * 0.3;
            row[3] = 5.0 + row[3] * 0.3;
        }
        let groups: Vec<u32> = (0..x.rows() as u32).map(|i| i / 6).collect();
        let (tr, te): (Vec<usize>, Vec<usize>) = (0..x.rows()).partition(|i| i % 4 != 0);
        let (xtr, xte) = (x.select_rows(&tr), x.select_rows(&te));
        let ytr: Vec<u16> = tr.iter().map(|&i| y[i]).collect();
        let gtr: Vec<u32> = tr.iter().map(|&i| groups[i]).collect();
        let acc = |cfg: PnnConfig| {
            let mut m = Pnn::new(cfg);
            m.fit_grouped(&xtr, &ytr, &gtr, 2, None).unwrap();
            let p = m.predict(&xte).unwrap();
            te.iter()
                .zip(&p)
                .filter(|(&i, p)| **p == Some(y[i]))
                .count() as f64
                / te.len() as f64
        };
        let (raw, z) = (acc(PnnConfig::paper003_raw()), acc(PnnConfig::paper003()));
        assert!(z >= 0.9, "standardised accuracy {z}");
        assert!(z > raw + 0.2, "standardised {z} vs raw {raw}");
    }
}
