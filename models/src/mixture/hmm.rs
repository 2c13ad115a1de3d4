//! Gaussian-emission hidden Markov model (paper 000 eq. 4 and 6) fitted by Baum–Welch EM
//! with full covariances, log-space forward–backward (posteriors `P(T(i) = k | data)`,
//! paper 000 Section III-C) and the transition-matrix constraint of Section III-B:
//! `A = a·I + (1 − a)/K · 11ᵀ` with `a = tr(Â)/K`.

use super::gaussian::{exp_or_zero, logsumexp, Gaussian};
use super::gmm::{check_rows, EmConfig, Gmm};
use crate::error::{ModelError, Result};
use serde::{Deserialize, Serialize};

/// `P(T(1) = k) = start_k`, `P(T(i) = k' | T(i−1) = k) = trans[k·K + k']`, Gaussian
/// emissions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GaussianHmm {
    /// Initial state distribution.
    pub start: Vec<f64>,
    /// Row-stochastic `K × K` transition matrix, row-major.
    pub trans: Vec<f64>,
    /// Emission densities.
    pub components: Vec<Gaussian>,
}

/// Forward–backward output for a set of sequences.
pub struct Posteriors {
    /// `γ_t(k)`, `T × K`.
    pub gamma: Vec<f64>,
    /// `Σ_t ξ_t(j, k)`, `K × K`.
    pub xi_sum: Vec<f64>,
    /// Total log-likelihood.
    pub log_likelihood: f64,
    /// `Σ over sequences of γ_0(k)`.
    pub start_sum: Vec<f64>,
}

fn check_lengths(lengths: &[usize], n: usize) -> Result<()> {
    let total: usize = lengths.iter().sum();
    if total != n || lengths.contains(&0) {
        return Err(ModelError::LengthMismatch {
            what: "sequence lengths (sum = rows, none 0)",
            expected: n,
            got: total,
        });
    }
    Ok(())
}

impl GaussianHmm {
    /// An HMM from explicit parameters.
    pub fn from_params(
        start: Vec<f64>,
        trans: Vec<f64>,
        means: Vec<Vec<f64>>,
        covs: Vec<Vec<f64>>,
    ) -> Result<Self> {
        let k = start.len();
        if trans.len() != k * k || means.len() != k || covs.len() != k || k == 0 {
            let sizes = [start.len(), trans.len(), means.len(), covs.len()];
            let allowed = "K ≥ 1 start probabilities, K×K transitions, K means and K covariances";
            return Err(ModelError::parameter(
                "HMM",
                "(start, trans, means, covs) sizes",
                sizes,
                allowed,
            ));
        }
        if start.iter().chain(&trans).any(|p| p.is_nan() || *p < 0.0) {
            let allowed = "probabilities ≥ 0";
            return Err(ModelError::parameter(
                "HMM",
                "(start, trans)",
                (&start, &trans),
                allowed,
            ));
        }
        let g = Gmm::from_params(vec![1.0; k], means, covs)?;
        Ok(Self {
            start,
            trans,
            components: g.components,
        })
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.start.len()
    }

    fn log_emissions(&self, x: &[f64]) -> Vec<f64> {
        let g = Gmm {
            weights: vec![1.0; self.n_states()],
            components: self.components.clone(),
        };
        g.weighted_log_pdf(x)
    }

    /// Log-space forward–backward over concatenated sequences of `lengths`.
    pub fn forward_backward(&self, x: &[f64], lengths: &[usize]) -> Result<Posteriors> {
        let d = self.components[0].dim();
        let n = check_rows(x, d)?;
        check_lengths(lengths, n)?;
        let k = self.n_states();
        let lb = self.log_emissions(x);
        let la: Vec<f64> = self.trans.iter().map(|p| p.ln()).collect();
        let ls: Vec<f64> = self.start.iter().map(|p| p.ln()).collect();
        let mut gamma = vec![0.0; n * k];
        let mut xi_sum = vec![0.0; k * k];
        let mut start_sum = vec![0.0; k];
        let mut total = 0.0;
        let mut off = 0;
        let mut tmp = vec![0.0; k];
        for &len in lengths {
            let b = &lb[off * k..(off + len) * k];
            let mut alpha = vec![0.0; len * k];
            for j in 0..k {
                alpha[j] = ls[j] + b[j];
            }
            for t in 1..len {
                for j in 0..k {
                    for i in 0..k {
                        tmp[i] = alpha[(t - 1) * k + i] + la[i * k + j];
                    }
                    alpha[t * k + j] = logsumexp(&tmp) + b[t * k + j];
                }
            }
            let mut beta = vec![0.0; len * k];
            for t in (0..len.saturating_sub(1)).rev() {
                for i in 0..k {
                    for j in 0..k {
                        tmp[j] = la[i * k + j] + b[(t + 1) * k + j] + beta[(t + 1) * k + j];
                    }
                    beta[t * k + i] = logsumexp(&tmp);
                }
            }
            let ll = logsumexp(&alpha[(len - 1) * k..len * k]);
            if !ll.is_finite() {
                return Err(ModelError::Numerical(
                    "sequence has zero likelihood under the HMM".into(),
                ));
            }
            total += ll;
            for t in 0..len {
                for j in 0..k {
                    gamma[(off + t) * k + j] = exp_or_zero(alpha[t * k + j] + beta[t * k + j] - ll);
                }
            }
            for j in 0..k {
                start_sum[j] += gamma[off * k + j];
            }
            for t in 0..len.saturating_sub(1) {
                for i in 0..k {
                    for j in 0..k {
                        xi_sum[i * k + j] += exp_or_zero(
                            alpha[t * k + i]
                                + la[i * k + j]
                                + b[(t + 1) * k + j]
                                + beta[(t + 1) * k + j]
                                - ll,
                        );
                    }
                }
            }
            off += len;
        }
        Ok(Posteriors {
            gamma,
            xi_sum,
            log_likelihood: total,
            start_sum,
        })
    }

    /// Total log-likelihood of the sequences (hmmlearn's `GaussianHMM.score`).
    pub fn score(&self, x: &[f64], lengths: &[usize]) -> Result<f64> {
        Ok(self.forward_backward(x, lengths)?.log_likelihood)
    }

    /// Baum–Welch from the emission densities of `init` (a fitted mixture), uniform
    /// start and a mildly persistent `A = 0.5·I + 0.5/K`. Returns the HMM, its total
    /// log-likelihood and the iterations run.
    pub fn fit(
        x: &[f64],
        lengths: &[usize],
        init: &Gmm,
        cfg: &EmConfig,
    ) -> Result<(Self, f64, usize)> {
        let d = init.dim();
        let n = check_rows(x, d)?;
        check_lengths(lengths, n)?;
        let k = init.components.len();
        let mut trans = vec![0.5 / k as f64; k * k];
        for i in 0..k {
            trans[i * k + i] += 0.5;
        }
        let mut hmm = Self {
            start: vec![1.0 / k as f64; k],
            trans,
            components: init.components.clone(),
        };
        let mut prev = f64::NEG_INFINITY;
        let mut ll = prev;
        let mut iters = 0;
        for _ in 0..cfg.max_iter {
            iters += 1;
            let p = hmm.forward_backward(x, lengths)?;
            ll = p.log_likelihood;
            if prev.is_finite() && (ll - prev) / n as f64 <= cfg.tol {
                break;
            }
            prev = ll;
            let seqs = lengths.len() as f64;
            let start: Vec<f64> = p.start_sum.iter().map(|s| (s / seqs).max(1e-300)).collect();
            let mut trans = p.xi_sum.clone();
            for i in 0..k {
                let row = &mut trans[i * k..(i + 1) * k];
                let s: f64 = row.iter().sum();
                if s > 0.0 {
                    row.iter_mut().for_each(|v| *v = (*v / s).max(1e-300));
                } else {
                    row.iter_mut().for_each(|v| *v = 1.0 / k as f64);
                }
            }
            let g = Gmm::m_step(x, d, &p.gamma, k, cfg.reg_covar)?;
            hmm = Self {
                start,
                trans,
                components: g.components,
            };
        }
        Ok((hmm, ll, iters))
    }

    /// Paper 000's constraint: `A ← a·I + (1 − a)/K · 11ᵀ`, `a = tr(A)/K`, and a uniform
    /// initial state.
    pub fn constrain(&mut self) {
        let k = self.n_states();
        let a = (0..k).map(|i| self.trans[i * k + i]).sum::<f64>() / k as f64;
        for i in 0..k {
            for j in 0..k {
                self.trans[i * k + j] = (1.0 - a) / k as f64 + if i == j { a } else { 0.0 };
            }
        }
        self.start = vec![1.0 / k as f64; k];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn toy() -> GaussianHmm {
        GaussianHmm::from_params(
            vec![0.6, 0.4],
            vec![0.7, 0.3, 0.2, 0.8],
            vec![vec![0.0, 0.0], vec![2.0, 1.0]],
            vec![vec![1.0, 0.3, 0.3, 1.0], vec![0.5, 0.0, 0.0, 2.0]],
        )
        .unwrap()
    }

    #[test]
    fn forward_matches_brute_force_over_paths() {
        let h = toy();
        let x = [0.1, -0.2, 1.9, 1.2, 0.5, 0.4, 2.5, -1.0];
        let mut s = [0.0; 2];
        let lb: Vec<[f64; 2]> = x
            .chunks(2)
            .map(|r| {
                [
                    h.components[0].log_pdf(r, &mut s),
                    h.components[1].log_pdf(r, &mut s),
                ]
            })
            .collect();
        let mut total = 0.0;
        for path in 0..16usize {
            let st: Vec<usize> = (0..4).map(|t| (path >> t) & 1).collect();
            let mut p = h.start[st[0]] * lb[0][st[0]].exp();
            for t in 1..4 {
                p *= h.trans[st[t - 1] * 2 + st[t]] * lb[t][st[t]].exp();
            }
            total += p;
        }
        let ll = h.score(&x, &[4]).unwrap();
        assert!((ll - total.ln()).abs() < 1e-10, "{ll} vs {}", total.ln());
        let post = h.forward_backward(&x, &[2, 2]).unwrap();
        for r in post.gamma.chunks(2) {
            assert!((r[0] + r[1] - 1.0).abs() < 1e-12);
        }
        assert!(h.score(&x, &[3]).is_err());
    }

    #[test]
    fn constraint_is_a_identity_plus_uniform() {
        let mut h = toy();
        h.constrain();
        // a = (0.7 + 0.8)/2 = 0.75: diagonal 0.75 + 0.25/2, off-diagonal 0.25/2.
        assert!((h.trans[0] - 0.875).abs() < 1e-12 && (h.trans[1] - 0.125).abs() < 1e-12);
        assert_eq!(h.start, vec![0.5, 0.5]);
    }

    #[test]
    fn hmm_beats_fmm_on_sticky_overlapping_data() {
        // Two overlapping 1-D classes in long runs: temporal linkage must help.
        let mut rng = crate::rng::SplitMix64::new(4);
        let (mut x, mut y) = (vec![], vec![]);
        for run in 0..20 {
            for _ in 0..50 {
                let c = run % 2;
                x.push(c as f64 * 1.5 + crate::testdata::normal(&mut rng));
                y.push(c as u16);
            }
        }
        let cfg = EmConfig::default();
        let (g, _, _) = Gmm::fit(&x, 1, 2, &cfg).unwrap();
        let (h, _, _) = GaussianHmm::fit(&x, &[x.len()], &g, &cfg).unwrap();
        let err = |post: Vec<f64>| {
            let hard: Vec<Option<usize>> = post
                .chunks(2)
                .map(|r| Some(usize::from(r[1] > r[0])))
                .collect();
            let map = super::super::hungarian::match_clusters(&hard, &y, 2, 2);
            hard.iter()
                .zip(&y)
                .filter(|(c, t)| map[c.unwrap()] != Some(**t))
                .count()
        };
        let e_fmm = err(g.posteriors(&x).unwrap().0);
        let e_hmm = err(h.forward_backward(&x, &[x.len()]).unwrap().gamma);
        assert!(e_hmm * 2 < e_fmm, "hmm {e_hmm} vs fmm {e_fmm}");
    }
}
