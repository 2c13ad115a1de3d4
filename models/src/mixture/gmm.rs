//! Finite Gaussian mixture (paper 000's FMM, eq. 4–5 and 8) fitted by EM with full,
//! regularised covariances, initialised by k-means++ with seeded restarts.

use super::gaussian::{exp_or_zero, logsumexp, Gaussian};
use super::kmeans::kmeans;
use crate::error::{ModelError, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// EM settings shared by the FMM and the HMM.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EmConfig {
    /// Maximum EM iterations per start.
    pub max_iter: usize,
    /// Stop when the mean log-likelihood per sample improves by less than this.
    pub tol: f64,
    /// Added to covariance diagonals (scikit-learn's `reg_covar`).
    pub reg_covar: f64,
    /// Independent starts (k-means++ seeds); the best log-likelihood wins.
    pub n_init: usize,
    /// Seed of the first start (deterministic).
    pub seed: u64,
}

impl Default for EmConfig {
    fn default() -> Self {
        Self {
            max_iter: 200,
            tol: 1e-4,
            reg_covar: 1e-6,
            n_init: 5,
            seed: 0,
        }
    }
}

/// `p(x) = Σ_k w_k N(x | μ_k, Σ_k)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Gmm {
    /// Mixture weights (sum 1).
    pub weights: Vec<f64>,
    /// Components.
    pub components: Vec<Gaussian>,
}

pub(crate) fn check_rows(x: &[f64], d: usize) -> Result<usize> {
    if d == 0 || !x.len().is_multiple_of(d) {
        return Err(ModelError::LengthMismatch {
            what: "rows (multiple of d)",
            expected: d,
            got: x.len(),
        });
    }
    if let Some(p) = x.iter().position(|v| !v.is_finite()) {
        return Err(ModelError::NonFinite {
            what: "mixture input",
            row: p / d,
            col: p % d,
        });
    }
    Ok(x.len() / d)
}

impl Gmm {
    /// A mixture from explicit parameters (`means[k]` length d, `covs[k]` d×d row-major).
    pub fn from_params(
        weights: Vec<f64>,
        means: Vec<Vec<f64>>,
        covs: Vec<Vec<f64>>,
    ) -> Result<Self> {
        if weights.len() != means.len() || means.len() != covs.len() || weights.is_empty() {
            let sizes = [weights.len(), means.len(), covs.len()];
            let allowed = "one weight, mean and covariance per component, at least one";
            return Err(ModelError::parameter(
                "GMM",
                "(weights, means, covs) sizes",
                sizes,
                allowed,
            ));
        }
        if weights.iter().any(|w| w.is_nan() || *w < 0.0) {
            return Err(ModelError::parameter(
                "GMM",
                "weights",
                &weights,
                "every weight ≥ 0",
            ));
        }
        let d = means[0].len();
        let components = means
            .into_iter()
            .zip(covs)
            .map(|(m, c)| {
                if m.len() != d {
                    return Err(ModelError::LengthMismatch {
                        what: "mean",
                        expected: d,
                        got: m.len(),
                    });
                }
                Gaussian::new(m, c)
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Self {
            weights,
            components,
        })
    }

    /// Dimension.
    pub fn dim(&self) -> usize {
        self.components[0].dim()
    }

    /// `log w_k + log N(x_i | k)` for every row (`n × K`).
    pub fn weighted_log_pdf(&self, x: &[f64]) -> Vec<f64> {
        let d = self.dim();
        let k = self.components.len();
        let lw: Vec<f64> = self.weights.iter().map(|w| w.ln()).collect();
        let mut out = vec![0.0; (x.len() / d) * k];
        out.par_chunks_mut(k).zip(x.par_chunks(d)).for_each_init(
            || vec![0.0; d],
            |s, (o, r)| {
                for ((oj, c), l) in o.iter_mut().zip(&self.components).zip(&lw) {
                    *oj = l + c.log_pdf(r, s);
                }
            },
        );
        out
    }

    /// Per-row log-likelihood `log p(x_i)` (scikit-learn's `score_samples`).
    pub fn score_samples(&self, x: &[f64]) -> Result<Vec<f64>> {
        let d = self.dim();
        check_rows(x, d)?;
        Ok(self
            .weighted_log_pdf(x)
            .chunks_exact(self.components.len())
            .map(logsumexp)
            .collect())
    }

    /// Posterior `P(k | x_i)` (`n × K`) and total log-likelihood.
    pub fn posteriors(&self, x: &[f64]) -> Result<(Vec<f64>, f64)> {
        check_rows(x, self.dim())?;
        let k = self.components.len();
        let mut lp = self.weighted_log_pdf(x);
        let mut total = 0.0;
        for row in lp.chunks_exact_mut(k) {
            let l = logsumexp(row);
            total += l;
            row.iter_mut().for_each(|v| *v = exp_or_zero(*v - l));
        }
        Ok((lp, total))
    }

    /// M-step from responsibilities `resp` (`n × K`).
    pub(crate) fn m_step(x: &[f64], d: usize, resp: &[f64], k: usize, reg: f64) -> Result<Self> {
        let n = x.len() / d;
        let mut weights = Vec::with_capacity(k);
        let components = (0..k)
            .into_par_iter()
            .map(|j| {
                let w: Vec<f64> = (0..n).map(|i| resp[i * k + j]).collect();
                Gaussian::fit_weighted(x, d, &w, reg)
            })
            .collect::<Result<Vec<_>>>()?;
        for j in 0..k {
            weights.push(
                ((0..n).map(|i| resp[i * k + j]).sum::<f64>() + 10.0 * f64::EPSILON) / n as f64,
            );
        }
        let s: f64 = weights.iter().sum();
        weights.iter_mut().for_each(|w| *w /= s);
        Ok(Self {
            weights,
            components,
        })
    }

    /// Hard k-means assignment → initial mixture.
    pub(crate) fn from_assignment(
        x: &[f64],
        d: usize,
        assign: &[usize],
        k: usize,
        reg: f64,
    ) -> Result<Self> {
        let mut resp = vec![0.0; assign.len() * k];
        for (i, &a) in assign.iter().enumerate() {
            resp[i * k + a] = 1.0;
        }
        Self::m_step(x, d, &resp, k, reg)
    }

    /// EM from `n_init` k-means++ starts; returns the best mixture, its total
    /// log-likelihood and the EM iterations summed over starts.
    pub fn fit(x: &[f64], d: usize, k: usize, cfg: &EmConfig) -> Result<(Self, f64, usize)> {
        let n = check_rows(x, d)?;
        if k == 0 {
            return Err(ModelError::parameter("GMM", "k", 0, "≥ 1 component"));
        }
        if n < k {
            return Err(ModelError::InsufficientData(format!(
                "{n} rows cannot fit {k} components"
            )));
        }
        let mut best: Option<(Self, f64)> = None;
        let mut iters = 0;
        for s in 0..cfg.n_init.max(1) {
            let km = kmeans(x, d, k, 1, cfg.seed.wrapping_add(s as u64));
            let mut g = Self::from_assignment(x, d, &km.assign, k, cfg.reg_covar)?;
            let mut prev = f64::NEG_INFINITY;
            let mut ll = prev;
            for _ in 0..cfg.max_iter {
                iters += 1;
                let (resp, total) = g.posteriors(x)?;
                ll = total;
                if (total - prev) / n as f64 <= cfg.tol && prev.is_finite() {
                    break;
                }
                prev = total;
                g = Self::m_step(x, d, &resp, k, cfg.reg_covar)?;
            }
            if best.as_ref().is_none_or(|(_, b)| ll > *b) {
                best = Some((g, ll));
            }
        }
        let (g, ll) = best.expect("one start");
        Ok((g, ll, iters))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn score_samples_matches_closed_form_1d() {
        let g = Gmm::from_params(
            vec![0.3, 0.7],
            vec![vec![0.0], vec![3.0]],
            vec![vec![1.0], vec![4.0]],
        )
        .unwrap();
        let n = |x: f64, m: f64, v: f64| {
            (-(x - m) * (x - m) / (2.0 * v)).exp() / (2.0 * std::f64::consts::PI * v).sqrt()
        };
        for (x, s) in [0.5, 2.0, -3.0]
            .iter()
            .zip(g.score_samples(&[0.5, 2.0, -3.0]).unwrap())
        {
            let want = (0.3 * n(*x, 0.0, 1.0) + 0.7 * n(*x, 3.0, 4.0)).ln();
            assert!((s - want).abs() < 1e-12);
        }
        assert!(Gmm::from_params(vec![1.0], vec![vec![0.0]], vec![vec![-1.0]]).is_err());
    }

    #[test]
    fn em_recovers_separated_blobs_deterministically() {
        let (x, _) = crate::testdata::blobs(3, 2, 100, 8.0, 9);
        let xs: Vec<f64> = x.as_slice().iter().map(|&v| v as f64).collect();
        let cfg = EmConfig::default();
        let (a, la, _) = Gmm::fit(&xs, 2, 3, &cfg).unwrap();
        let (b, lb, _) = Gmm::fit(&xs, 2, 3, &cfg).unwrap();
        assert_eq!(a, b);
        assert_eq!(la, lb);
        // EM from k-means++ must do at least as well as the mixture of the true classes.
        let truth: Vec<usize> = (0..300).map(|i| i / 100).collect();
        let t = Gmm::from_assignment(&xs, 2, &truth, 3, cfg.reg_covar).unwrap();
        let lt: f64 = t.score_samples(&xs).unwrap().iter().sum();
        assert!(la >= lt - 1e-6, "EM {la} < truth {lt}");
    }
}
