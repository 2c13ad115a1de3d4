//! Unsupervised terrain clustering of paper 000 (Section III): a finite Gaussian mixture
//! ([`gmm`], FMM) and a Gaussian-emission HMM ([`hmm`]), both by EM with full covariances,
//! plus the robustness steps of Section III-B/C:
//!
//! - the HMM transition matrix constrained to `a·I + (1 − a)/K` with a uniform initial
//!   state ([`hmm::GaussianHmm::constrain`]);
//! - a diffuse outlier class 0 with the pooled mean and covariance of the training data,
//!   weight `ε` in the FMM (`[ε, (1 − ε)α]`) and the augmented transition matrix
//!   `[[1 − Kε, ε…], [ε, (1 − ε)A]]` in the HMM;
//! - posteriors `P(T(i) = k | data)` (responsibilities for the FMM, forward–backward for
//!   the HMM) and the screen: a row whose best posterior is below `τ` (0.7), or whose best
//!   class is the outlier class, is declined by [`Classifier::predict`].
//!
//! As classifiers, the clusters (K = `n_classes`) are fitted without labels; the labels
//! of the training rows are used only afterwards, to relabel clusters as classes by the
//! Hungarian algorithm ([`hungarian`]) — the scoring of paper 000. `predict_proba` gives
//! the class posteriors renormalised over the K terrain clusters (outlier mass removed).
//! Features are standardised on the training rows (EM is affine-equivariant; this only
//! conditions k-means and the covariance regulariser).
//!
//! The HMM sees a batch of rows as **one time-ordered sequence** through the trait; use
//! [`Clustering`] for several, which gives both models the same sequence-aware interface
//! (the FMM ignores the sequence boundaries, its posteriors are per row), or
//! [`HmmClassifier::posteriors`] for the HMM's state posteriors over several.

pub mod gaussian;
pub mod gmm;
pub mod hmm;
pub mod hungarian;
pub mod kmeans;

pub use gaussian::Gaussian;
pub use gmm::{EmConfig, Gmm};
pub use hmm::GaussianHmm;

use crate::classifier::{accuracy, check_len, Classifier, FitInput, FitReport};
use crate::error::{ModelError, Result};
use crate::matrix::{FeatureMatrix, Matrix};
use crate::standardize::Standardizer;
use serde::{Deserialize, Serialize};

/// Kind tags of the two models' saved forms ([`crate::registry::load_model`]).
pub(crate) const FMM_KIND: &str = "fmm";
/// See [`FMM_KIND`].
pub(crate) const HMM_KIND: &str = "hmm";

/// Settings of the paper-000 mixture classifiers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MixtureConfig {
    /// Name shown in reports.
    pub name: String,
    /// EM settings.
    pub em: EmConfig,
    /// Weight of the diffuse outlier class 0 (0 disables it).
    pub epsilon: f64,
    /// Posterior screen τ: rows with a best posterior below it are declined.
    pub tau: f64,
}

impl MixtureConfig {
    /// Paper 000: ε = 1e-3, τ = 0.7, 5 seeded k-means++ starts.
    pub fn paper000(name: &str) -> Self {
        Self {
            name: name.into(),
            em: EmConfig::default(),
            epsilon: 1e-3,
            tau: 0.7,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Common {
    scaler: Standardizer,
    /// Class of each state/component (index 0 = outlier → `None` when present).
    state_class: Vec<Option<u16>>,
    n_classes: usize,
    has_outlier: bool,
}

impl Common {
    /// The scaler and the class of each state by Hungarian relabelling of the training
    /// posteriors `post` (`n × s`; state 0 is the outlier class when `has_outlier`).
    fn relabelled(
        scaler: Standardizer,
        post: &[f64],
        s: usize,
        has_outlier: bool,
        labels: &[u16],
        n_classes: usize,
    ) -> Common {
        Common {
            scaler,
            state_class: relabel(post, s, usize::from(has_outlier), labels, n_classes),
            n_classes,
            has_outlier,
        }
    }
}

/// The training rows standardised (EM conditioning only, see the module docs): the scaler,
/// the `n × d` rows and `d`.
fn standardised(train: &FeatureMatrix) -> Result<(Standardizer, Vec<f64>, usize)> {
    let scaler = Standardizer::fit(train, true)?;
    let z = scaler.transform(train)?;
    let d = scaler.n_out();
    Ok((scaler, z, d))
}

fn pooled_outlier(z: &[f64], d: usize, reg: f64) -> Result<Gaussian> {
    Gaussian::fit_weighted(z, d, &vec![1.0; z.len() / d], reg)
}

/// Posteriors (n × S) → (class probabilities n × K, hard decisions).
fn decide(post: &[f64], c: &Common, tau: f64, n: usize) -> (Matrix, Vec<Option<u16>>) {
    let s = c.state_class.len();
    let k = c.n_classes;
    let mut p = Matrix::zeros(n, k);
    let mut hard = Vec::with_capacity(n);
    for i in 0..n {
        let row = &post[i * s..(i + 1) * s];
        let out = p.row_mut(i);
        let mut total = 0.0;
        for (st, &pr) in row.iter().enumerate() {
            if let Some(cl) = c.state_class[st] {
                out[cl as usize] += pr as f32;
                total += pr;
            }
        }
        if total > 0.0 {
            out.iter_mut().for_each(|v| *v /= total as f32);
        } else {
            out.iter_mut().for_each(|v| *v = 1.0 / k as f32);
        }
        let best = row
            .iter()
            .enumerate()
            .fold(0, |b, (j, &v)| if v > row[b] { j } else { b });
        hard.push(if row[best] >= tau {
            c.state_class[best]
        } else {
            None
        });
    }
    (p, hard)
}

/// Hungarian relabelling of the terrain states from training posteriors.
fn relabel(
    post: &[f64],
    s: usize,
    first_terrain: usize,
    labels: &[u16],
    n_classes: usize,
) -> Vec<Option<u16>> {
    let clusters: Vec<Option<usize>> = post
        .chunks_exact(s)
        .map(|row| {
            let t = &row[first_terrain..];
            Some(
                t.iter()
                    .enumerate()
                    .fold(0, |b, (j, &v)| if v > t[b] { j } else { b }),
            )
        })
        .collect();
    let map = hungarian::match_clusters(&clusters, labels, s - first_terrain, n_classes);
    let mut out = vec![None; first_terrain];
    out.extend(map);
    out
}

/// Paper 000's FMM as a classifier.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FmmClassifier {
    /// Settings.
    pub config: MixtureConfig,
    fitted: Option<(Common, Gmm)>,
}

impl FmmClassifier {
    /// Unfitted FMM classifier.
    pub fn new(config: MixtureConfig) -> Self {
        Self {
            config,
            fitted: None,
        }
    }

    /// Per-row posteriors over the states (`n × S`; state 0 is the outlier class when
    /// ε > 0), on raw (unstandardised) features.
    pub fn posteriors(&self, x: &FeatureMatrix) -> Result<Vec<f64>> {
        let (c, g) = self.fitted.as_ref().ok_or(ModelError::NotFitted)?;
        Ok(g.posteriors(&c.scaler.transform(x)?)?.0)
    }

    /// The fitted mixture (standardised feature space) with the outlier component first.
    pub fn mixture(&self) -> Option<&Gmm> {
        self.fitted.as_ref().map(|f| &f.1)
    }
}

impl Classifier for FmmClassifier {
    crate::classifier::described_by_config!(saved as FMM_KIND);

    fn fit_checked(&mut self, input: FitInput<'_>) -> Result<FitReport> {
        let (train, labels, n_classes) = (input.train(), input.labels(), input.n_classes());
        let cfg = &self.config;
        let (scaler, z, d) = standardised(train)?;
        let (mut g, ll, iters) = Gmm::fit(&z, d, n_classes, &cfg.em)?;
        let has_outlier = cfg.epsilon > 0.0;
        if has_outlier {
            let o = pooled_outlier(&z, d, cfg.em.reg_covar)?;
            let mut w = vec![cfg.epsilon];
            w.extend(g.weights.iter().map(|a| (1.0 - cfg.epsilon) * a));
            let mut comps = vec![o];
            comps.extend(g.components);
            g = Gmm {
                weights: w,
                components: comps,
            };
        }
        let (post, _) = g.posteriors(&z)?;
        let s = g.components.len();
        let common = Common::relabelled(scaler, &post, s, has_outlier, labels, n_classes);
        self.fitted = Some((common, g));
        let train_accuracy = accuracy(&self.predict(train)?, labels);
        let note =
            format!("EM log-likelihood {ll:.4} (standardised features, before the outlier class)");
        input.report(self, train_accuracy, iters, vec![note])
    }

    fn predict_proba(&self, x: &FeatureMatrix) -> Result<Matrix> {
        let (c, _) = self.fitted.as_ref().ok_or(ModelError::NotFitted)?;
        Ok(decide(&self.posteriors(x)?, c, self.config.tau, x.rows()).0)
    }

    fn predict(&self, x: &FeatureMatrix) -> Result<Vec<Option<u16>>> {
        let (c, _) = self.fitted.as_ref().ok_or(ModelError::NotFitted)?;
        Ok(decide(&self.posteriors(x)?, c, self.config.tau, x.rows()).1)
    }

    fn predict_with_proba(&self, x: &FeatureMatrix) -> Result<(Matrix, Vec<Option<u16>>)> {
        let (c, _) = self.fitted.as_ref().ok_or(ModelError::NotFitted)?;
        Ok(decide(&self.posteriors(x)?, c, self.config.tau, x.rows()))
    }

    fn size_bytes(&self) -> usize {
        self.fitted.as_ref().map_or(0, |(_, g)| {
            // Each component and its weight.
            g.components.iter().map(|c| c.size_bytes() + 8).sum()
        })
    }
}

/// Paper 000's HMM as a classifier.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HmmClassifier {
    /// Settings.
    pub config: MixtureConfig,
    fitted: Option<(Common, GaussianHmm)>,
}

impl HmmClassifier {
    /// Unfitted HMM classifier.
    pub fn new(config: MixtureConfig) -> Self {
        Self {
            config,
            fitted: None,
        }
    }

    /// The fitted (constrained, outlier-augmented) HMM in standardised feature space.
    pub fn hmm(&self) -> Option<&GaussianHmm> {
        self.fitted.as_ref().map(|f| &f.1)
    }

    /// Fits on several time-ordered sequences (rows of the input in order, `lengths` rows
    /// each): FMM EM for the emissions, Baum–Welch, the paper's transition constraint,
    /// the outlier state, then Hungarian relabelling on the labels
    /// ([`Clustering::fit_sequences`] is the public form).
    fn fit_sequences(&mut self, input: FitInput<'_>, lengths: &[usize]) -> Result<FitReport> {
        let (train, labels, n_classes) = (input.train(), input.labels(), input.n_classes());
        let cfg = &self.config;
        let (scaler, z, d) = standardised(train)?;
        let (g, _, it0) = Gmm::fit(&z, d, n_classes, &cfg.em)?;
        let (mut h, ll, it1) = GaussianHmm::fit(&z, lengths, &g, &cfg.em)?;
        let a_diag = (0..n_classes)
            .map(|i| h.trans[i * n_classes + i])
            .sum::<f64>()
            / n_classes as f64;
        h.constrain();
        let has_outlier = cfg.epsilon > 0.0;
        if has_outlier {
            let k = n_classes;
            let e = cfg.epsilon;
            let s = k + 1;
            let mut tr = vec![0.0; s * s];
            tr[0] = 1.0 - k as f64 * e;
            for j in 1..s {
                tr[j] = e;
                tr[j * s] = e;
                for m in 1..s {
                    tr[j * s + m] = (1.0 - e) * h.trans[(j - 1) * k + (m - 1)];
                }
            }
            let mut comps = vec![pooled_outlier(&z, d, cfg.em.reg_covar)?];
            comps.extend(h.components);
            h = GaussianHmm {
                start: vec![1.0 / s as f64; s],
                trans: tr,
                components: comps,
            };
        }
        let post = h.forward_backward(&z, lengths)?.gamma;
        let common =
            Common::relabelled(scaler, &post, h.n_states(), has_outlier, labels, n_classes);
        let (_, pred) = decide(&post, &common, cfg.tau, train.rows());
        self.fitted = Some((common, h));
        let note =
            format!("Baum-Welch log-likelihood {ll:.4}; constrained a = tr(A)/K = {a_diag:.4}");
        input.report(self, accuracy(&pred, labels), it0 + it1, vec![note])
    }

    /// Forward–backward posteriors over the states (`n × S`, state 0 = outlier when
    /// ε > 0) for rows forming sequences of `lengths`.
    pub fn posteriors(&self, x: &FeatureMatrix, lengths: &[usize]) -> Result<Vec<f64>> {
        let (c, h) = self.fitted.as_ref().ok_or(ModelError::NotFitted)?;
        Ok(h.forward_backward(&c.scaler.transform(x)?, lengths)?.gamma)
    }

    /// Class probabilities and decisions for sequences of `lengths`.
    pub fn predict_sequences(
        &self,
        x: &FeatureMatrix,
        lengths: &[usize],
    ) -> Result<(Matrix, Vec<Option<u16>>)> {
        let (c, _) = self.fitted.as_ref().ok_or(ModelError::NotFitted)?;
        Ok(decide(
            &self.posteriors(x, lengths)?,
            c,
            self.config.tau,
            x.rows(),
        ))
    }
}

fn one_sequence(n: usize) -> Vec<usize> {
    if n == 0 {
        vec![]
    } else {
        vec![n]
    }
}

impl Classifier for HmmClassifier {
    crate::classifier::described_by_config!(saved as HMM_KIND);

    fn fit_checked(&mut self, input: FitInput<'_>) -> Result<FitReport> {
        self.fit_sequences(input, &one_sequence(input.train().rows()))
    }

    fn predict_proba(&self, x: &FeatureMatrix) -> Result<Matrix> {
        Ok(self.predict_sequences(x, &one_sequence(x.rows()))?.0)
    }

    fn predict(&self, x: &FeatureMatrix) -> Result<Vec<Option<u16>>> {
        Ok(self.predict_sequences(x, &one_sequence(x.rows()))?.1)
    }

    fn predict_with_proba(&self, x: &FeatureMatrix) -> Result<(Matrix, Vec<Option<u16>>)> {
        self.predict_sequences(x, &one_sequence(x.rows()))
    }

    fn size_bytes(&self) -> usize {
        self.fitted.as_ref().map_or(0, |(_, h)| {
            h.components.iter().map(Gaussian::size_bytes).sum::<usize>()
                + h.trans.len() * 8
                + h.start.len() * 8
        })
    }
}

/// Either paper-000 model behind one sequence-aware interface: the rows of a batch form
/// time-ordered sequences of `lengths` rows (paper 000's concatenated series is one
/// sequence; the recordings in their own order are one sequence each). The FMM treats
/// every row alone and ignores `lengths`; the HMM's forward–backward runs per sequence.
#[derive(Clone, Debug, PartialEq)]
pub enum Clustering {
    /// Paper 000's finite mixture.
    Fmm(FmmClassifier),
    /// Paper 000's HMM.
    Hmm(HmmClassifier),
}

impl Clustering {
    /// Fits the clusters without labels on sequences of `lengths` rows, then names them by
    /// Hungarian matching on `labels` (the scoring of paper 000).
    pub fn fit_sequences(
        &mut self,
        train: &FeatureMatrix,
        labels: &[u16],
        lengths: &[usize],
        n_classes: usize,
    ) -> Result<FitReport> {
        check_lengths(train.rows(), lengths)?;
        let input = FitInput::check(train, labels, None, n_classes, None)?;
        match self {
            Clustering::Fmm(m) => m.fit_checked(input),
            Clustering::Hmm(m) => m.fit_sequences(input, lengths),
        }
    }

    /// Class probabilities and decisions (`None`: screened out) of rows forming sequences
    /// of `lengths`.
    pub fn predict_sequences(
        &self,
        x: &FeatureMatrix,
        lengths: &[usize],
    ) -> Result<(Matrix, Vec<Option<u16>>)> {
        check_lengths(x.rows(), lengths)?;
        match self {
            Clustering::Fmm(m) => m.predict_with_proba(x),
            Clustering::Hmm(m) => m.predict_sequences(x, lengths),
        }
    }

    /// The model as a [`Classifier`] (rows as one sequence), e.g. for latency timing.
    pub fn as_classifier(&self) -> &dyn Classifier {
        match self {
            Clustering::Fmm(m) => m,
            Clustering::Hmm(m) => m,
        }
    }

    /// The model as a boxed [`Classifier`].
    pub fn into_classifier(self) -> Box<dyn Classifier> {
        match self {
            Clustering::Fmm(m) => Box::new(m),
            Clustering::Hmm(m) => Box::new(m),
        }
    }
}

/// Refuses sequence `lengths` that do not add up to the `rows` of the batch.
fn check_lengths(rows: usize, lengths: &[usize]) -> Result<()> {
    check_len("sequence lengths (sum)", rows, lengths.iter().sum())
}

#[cfg(test)]
mod clustering_tests {
    use super::*;
    use crate::testdata::blobs;

    #[test]
    fn clustering_fits_on_sequences_and_checks_their_lengths() {
        let (x, y) = blobs(2, 2, 30, 8.0, 4);
        for mut c in [
            Clustering::Fmm(FmmClassifier::new(MixtureConfig::paper000("fmm"))),
            Clustering::Hmm(HmmClassifier::new(MixtureConfig::paper000("hmm"))),
        ] {
            assert!(c.fit_sequences(&x, &y, &[30, 29], 2).is_err());
            c.fit_sequences(&x, &y, &[30, 30], 2).unwrap();
            let (p, d) = c.predict_sequences(&x, &[30, 30]).unwrap();
            assert_eq!(p.rows(), 60);
            let right = d.iter().zip(&y).filter(|(d, y)| **d == Some(**y)).count();
            assert!(right >= 57, "{right}");
            assert_eq!(
                c.as_classifier().predict(&x).unwrap().len(),
                c.clone().into_classifier().predict(&x).unwrap().len()
            );
        }
    }
}
