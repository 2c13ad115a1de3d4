//! SVM hyper-parameters ([`SvmConfig`]) and the named configurations of papers 000 and 001
//! (the [module docs](super) give the sources and the MATLAB correspondence).

use super::grid::SvmGrid;
use super::kernel::{GammaSpec, KernelKind, MATLAB_AUTO_SEED};
use crate::error::{ModelError, Result};
use serde::{Deserialize, Serialize};

/// How binary machines are combined.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Multiclass {
    /// K(K−1)/2 machines, majority vote.
    OneVsOne,
    /// K machines "class k vs rest"; a row with every decision value < 0 is declined.
    OneVsAll,
}

/// SVM hyper-parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SvmConfig {
    /// Name shown in reports.
    pub name: String,
    /// Kernel family.
    pub kernel: KernelKind,
    /// Box constraint C (> 0).
    pub c: f64,
    /// γ rule.
    pub gamma: GammaSpec,
    /// Polynomial kernel constant (1 = MATLAB's inhomogeneous kernel).
    pub coef0: f64,
    /// Multiclass scheme.
    pub multiclass: Multiclass,
    /// Standardise features (z-score on training data); constant features are dropped
    /// either way.
    pub standardize: bool,
    /// Fit the standardiser of each binary machine on that machine's own training rows
    /// (MATLAB `fitcecoc` + `templateSVM('Standardize', …)`) instead of one on all rows;
    /// label-free γ rules are then also resolved per machine, on its own rows. With
    /// `standardize = false` the per-machine standardiser only drops that machine's
    /// constant columns.
    #[serde(default)]
    pub standardize_per_machine: bool,
    /// SMO stopping tolerance (LIBSVM's 1e-3).
    pub eps: f64,
    /// Kernel cache budget in MiB: the full Gram is precomputed when it fits, else tiles of
    /// rows are computed on demand in an LRU cache of this size. Both give the same
    /// kernel values bit for bit, so this (and `--max-memory`, which can lower it) changes
    /// the speed and memory of a fit, never its result.
    pub cache_mb: usize,
    /// Grid search over C and the RBF width on held-out training groups before the fit
    /// ([`super::grid`]); `c` and `gamma` above are then replaced by the chosen values.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grid: Option<SvmGrid>,
}

impl Default for SvmConfig {
    fn default() -> Self {
        Self {
            name: "svm".into(),
            kernel: KernelKind::Rbf,
            c: 1.0,
            gamma: GammaSpec::Scale,
            coef0: 0.0,
            multiclass: Multiclass::OneVsOne,
            standardize: true,
            standardize_per_machine: false,
            eps: 1e-3,
            cache_mb: 256,
            grid: None,
        }
    }
}

impl SvmConfig {
    /// Paper 001 as run in MATLAB: polynomial order 4, one-vs-one, C = 100, each binary
    /// machine standardised on its own rows with its own kernel scale "auto"
    /// ([`GammaSpec::MatlabAuto`] with [`MATLAB_AUTO_SEED`]), inhomogeneous kernel
    /// (coef0 = 1). See the [module docs](super).
    pub fn paper001() -> Self {
        Self {
            name: "svm-paper001".into(),
            gamma: GammaSpec::MatlabAuto {
                seed: MATLAB_AUTO_SEED,
            },
            standardize_per_machine: true,
            ..Self::paper001_global()
        }
    }
    /// Paper 001's hyper-parameters in the scikit-learn-equivalent global form (the
    /// configuration family the golden test against `sklearn.svm.SVC` checks): one
    /// standardisation over all training rows and one γ = 1/(d·Var) ([`GammaSpec::Scale`],
    /// `= 1/d` on standardised features) for every machine. Same name as
    /// [`SvmConfig::paper001`]; not a preset.
    pub fn paper001_global() -> Self {
        Self {
            name: "svm-paper001".into(),
            kernel: KernelKind::Polynomial { degree: 4 },
            c: 100.0,
            gamma: GammaSpec::Scale,
            coef0: 1.0,
            multiclass: Multiclass::OneVsOne,
            standardize: true,
            standardize_per_machine: false,
            ..Self::default()
        }
    }
    /// Paper 000 (Sections IV–V): one-vs-all RBF with decline to classify, features
    /// unscaled (colour histograms as counts, see
    /// [`crate::features::colour::rgb_histogram_into`]), C and the width chosen by the
    /// paper's grid search on the training data ([`SvmGrid::paper000`], whose first
    /// candidate is the paper's result C = 50, σ = 7; the fields below).
    pub fn paper000() -> Self {
        Self {
            name: "svm-paper000".into(),
            kernel: KernelKind::Rbf,
            c: 50.0,
            gamma: GammaSpec::RbfWidth(7.0),
            coef0: 0.0,
            multiclass: Multiclass::OneVsAll,
            standardize: false,
            grid: Some(SvmGrid::paper000()),
            ..Self::default()
        }
    }

    /// Whether machines get their own transform, γ and support vectors.
    pub(super) fn per_machine(&self) -> bool {
        self.standardize_per_machine || self.gamma.needs_labels()
    }

    /// Refuses a box constraint that is not a positive finite number and a polynomial of
    /// degree 0 (checked before the training data).
    pub(super) fn check(&self) -> Result<()> {
        if !(self.c > 0.0 && self.c.is_finite()) {
            let allowed = "a positive finite number";
            return Err(ModelError::parameter(&self.name, "c", self.c, allowed));
        }
        if let KernelKind::Polynomial { degree: 0 } = self.kernel {
            return Err(ModelError::parameter(&self.name, "degree", 0, "≥ 1"));
        }
        Ok(())
    }
}
