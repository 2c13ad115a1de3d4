//! Support vector machines: SMO-trained C-SVC (module `smo`: LIBSVM's algorithm) with linear,
//! polynomial and RBF kernels ([`kernel`]), combined one-vs-one (paper 001's MATLAB
//! `fitcecoc` default, voting) or one-vs-all with "decline to classify" (paper 000,
//! Section IV: a patch no machine claims gets no label). Features are standardised on the
//! training rows only ([`crate::standardize`]).
//!
//! Scores from [`Classifier::predict_proba`] (documented choice, not calibrated
//! probabilities): one-vs-one gives normalised votes `votes_k / (K(K−1)/2)` (argmax =
//! LIBSVM's vote, ties to the lower class index); one-vs-all gives the softmax of the K
//! decision values. Both sum to 1 per row.
//!
//! # Global or per-machine transforms
//!
//! Two ways of preparing the binary machines' inputs:
//!
//! - **global** (`standardize_per_machine = false` with a label-free [`GammaSpec`]): one
//!   [`Standardizer`] fitted on all training rows and one γ for every machine, which share
//!   one support-vector pool. This is scikit-learn's `StandardScaler` + `SVC` (LIBSVM)
//!   and is what the golden test `tests/testsuite/golden/svm.rs` checks against `sklearn.svm.SVC`.
//! - **per machine** (`standardize_per_machine = true`, or [`GammaSpec::MatlabAuto`]):
//!   each binary machine gets its own standardiser (fitted on its own training rows, i.e.
//!   the two classes' rows in one-vs-one), its own γ and its own support vectors, and is
//!   evaluated with its own transform and kernel at prediction. This is MATLAB's
//!   `fitcecoc` with a `templateSVM`: `Standardize` and `KernelScale` are applied by each
//!   binary `fitcsvm` learner to the data it is given.
//!
//! # `svm-paper001` = MATLAB's configuration of paper 001
//!
//! Paper 001 (Sec. III-D) trains `fitcecoc` one-vs-one with
//! `templateSVM('KernelFunction','polynomial','PolynomialOrder',4,'BoxConstraint',100,
//! 'KernelScale','auto','Standardize',true)`. [`SvmConfig::paper001`] reproduces it per
//! binary learner:
//!
//! 1. z-score that learner's training rows with their own mean and standard deviation;
//! 2. kernel scale `s` by MATLAB's `'KernelScale','auto'` heuristic for classification
//!    (fitcsvm documentation; steps in [`kernel::matlab_auto_scale`]): up to 100 random rows
//!    per class, median over the positive sample of the nearest-negative distance (zero
//!    distances ignored), `s = 1` if none, times `(√((m₋/N₋)(m₊/N₊)))^(1/P)`. MATLAB's
//!    random draw cannot be replicated; ours is SplitMix64 with the fixed seed
//!    [`MATLAB_AUTO_SEED`] (machine `k` uses `seed + k`), so fits are deterministic;
//! 3. MATLAB's inhomogeneous polynomial kernel `K(x, y) = (1 + (x/s)·(y/s))^q`
//!    (`(1 + x·y/s²)^q`), i.e. `γ = 1/s²`, `coef0 = 1`, `q = 4`.
//!
//! Known differences: our [`Standardizer`] drops a column that is constant on a learner's
//! rows (MATLAB keeps it with σ = 1); the subsample differs from MATLAB's RNG stream.
//! The earlier global stand-in (one γ = 1/(d·Var) = 1/d on standardised data, one global
//! standardisation) remains available as [`SvmConfig::paper001_global`].
//!
//! [`Standardizer`]: crate::standardize::Standardizer
//!
//! Files: `config` (hyper-parameters and presets), [`kernel`] (kernels, Gram matrices, the
//! kernel-scale heuristic), `fit` (the binary problems and their assembly), `smo` (the
//! solver), `model` (the fitted machines and their scores).

mod config;
mod fit;
pub mod grid;
pub mod kernel;
mod model;
mod smo;

pub use config::{Multiclass, SvmConfig};
pub use grid::SvmGrid;
pub use kernel::{
    matlab_auto_scale, GammaSpec, Kernel, KernelKind, MATLAB_AUTO_SAMPLE, MATLAB_AUTO_SEED,
};
pub use model::Machine;

use crate::classifier::{Classifier, FitInput, FitReport};
use crate::error::{ModelError, Result};
use crate::matrix::{FeatureMatrix, Matrix};
use model::{Block, Fitted};
use serde::{Deserialize, Serialize};

/// Kind tag of this model's saved form ([`crate::registry::load_model`]).
pub(crate) const SAVED_KIND: &str = "svm";

/// A multiclass SVM ([`SvmConfig`] + fitted machines).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Svm {
    /// Hyper-parameters.
    pub config: SvmConfig,
    fitted: Option<Fitted>,
}

impl Svm {
    /// An unfitted SVM.
    pub fn new(config: SvmConfig) -> Self {
        Self {
            config,
            fitted: None,
        }
    }

    /// Number of stored support vectors (0 before fit): the shared pool of a global
    /// configuration, the sum of the machines' own sets of a per-machine one.
    pub fn n_support(&self) -> usize {
        self.fitted
            .as_ref()
            .map_or(0, |f| f.blocks.iter().map(Block::n_sv).sum())
    }

    /// The fitted machines (empty before fit).
    pub fn machines(&self) -> &[Machine] {
        self.fitted.as_ref().map_or(&[], |f| &f.machines)
    }

    /// γ of each fitted machine (in [`Svm::machines`] order; empty before fit).
    pub fn machine_gammas(&self) -> Vec<f64> {
        self.fitted.as_ref().map_or(Vec::new(), |f| {
            f.blocks
                .iter()
                .flat_map(|b| std::iter::repeat_n(b.kernel.gamma, b.count))
                .collect()
        })
    }

    /// Raw decision values, `n × n_machines` (machine order of [`Svm::machines`]).
    pub fn decision_function(&self, x: &FeatureMatrix) -> Result<Matrix> {
        self.fitted
            .as_ref()
            .ok_or(ModelError::NotFitted)?
            .decision_values(x)
    }

    fn scores_and_decisions(&self, x: &FeatureMatrix) -> Result<(Matrix, Vec<Option<u16>>)> {
        let f = self.fitted.as_ref().ok_or(ModelError::NotFitted)?;
        Ok(f.scores(self.config.multiclass, &f.decision_values(x)?))
    }
}

impl Classifier for Svm {
    crate::classifier::described_by_config!(saved as SAVED_KIND);

    /// Fits; with a [`SvmConfig::grid`], C and the RBF width are first chosen on held-out
    /// groups of the training rows ([`grid::select`]; without groups every row is its own).
    fn fit_checked(&mut self, input: FitInput<'_>) -> Result<FitReport> {
        self.config.check()?;
        let (train, labels, n_classes) = (input.train(), input.labels(), input.n_classes());
        let (config, note) = match &self.config.grid {
            Some(g) => {
                let groups = input.groups_or_rows();
                let choice = grid::select(&self.config, g, train, labels, &groups, n_classes)?;
                let note = choice.note();
                (choice.config, Some(note))
            }
            None => (self.config.clone(), None),
        };
        let mut out = fit::fit(&config, train, labels, n_classes)?;
        out.notes.extend(note);
        self.fitted = Some(out.fitted);
        // No training-accuracy pass: predicting the training set costs as much as the fit.
        input.report(self, None, out.iterations, out.notes)
    }

    fn predict_proba(&self, x: &FeatureMatrix) -> Result<Matrix> {
        Ok(self.scores_and_decisions(x)?.0)
    }

    fn predict(&self, x: &FeatureMatrix) -> Result<Vec<Option<u16>>> {
        Ok(self.scores_and_decisions(x)?.1)
    }

    fn predict_with_proba(&self, x: &FeatureMatrix) -> Result<(Matrix, Vec<Option<u16>>)> {
        self.scores_and_decisions(x)
    }

    fn size_bytes(&self) -> usize {
        self.fitted.as_ref().map_or(0, |f| {
            // Per machine: SV index (4) + coefficient (8) each, plus ρ.
            let m: usize = f.machines.iter().map(|m| m.sv.len() * 12 + 8).sum();
            // Per block: pool, scaler (kept index + mean + 1/std per column), kernel (γ,
            // coef0, kind) and machine range.
            let b: usize = f
                .blocks
                .iter()
                .map(|b| b.pool.len() * 8 + b.scaler.keep.len() * 24 + 24 + 16)
                .sum();
            m + b
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testdata::blobs;

    #[test]
    fn paper001_fits_are_deterministic_and_round_trip() {
        // 3 classes of 130 rows: more than M = 100 per class, so the subsampling is used.
        let (x, y) = blobs(3, 4, 130, 6.0, 11);
        let fit = || {
            let mut s = Svm::new(SvmConfig::paper001());
            s.fit(&x, &y, 3, None).unwrap();
            s
        };
        let (a, b) = (fit(), fit());
        assert_eq!(a, b);
        assert_eq!(
            a.decision_function(&x).unwrap().as_slice(),
            b.decision_function(&x).unwrap().as_slice()
        );
        let g = a.machine_gammas();
        assert_eq!(g.len(), 3);
        assert!(g.iter().all(|v| v.is_finite() && *v > 0.0), "{g:?}");
        // Another seed draws other rows, hence (here) other scales.
        let mut c = Svm::new(SvmConfig {
            gamma: GammaSpec::MatlabAuto { seed: 99 },
            ..SvmConfig::paper001()
        });
        c.fit(&x, &y, 3, None).unwrap();
        assert_ne!(c.machine_gammas(), g);
        // JSON keeps floats to about the last ulp (serde_json without `float_roundtrip`).
        let back: Svm = serde_json::from_slice(&serde_json::to_vec(&a).unwrap()).unwrap();
        assert_eq!(back.machines().len(), a.machines().len());
        assert_eq!(back.predict(&x).unwrap(), a.predict(&x).unwrap());
        let (u, v) = (
            back.decision_function(&x).unwrap(),
            a.decision_function(&x).unwrap(),
        );
        for (p, q) in u.as_slice().iter().zip(v.as_slice()) {
            assert!((p - q).abs() <= 1e-4 * (1.0 + q.abs()), "{p} vs {q}");
        }
    }
}
