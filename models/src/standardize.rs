//! Feature standardisation fitted on training data only (paper 001's "standardized
//! features"; the leakage audit requires training-only statistics, `docs/tasks.md`).

use crate::error::{ModelError, Result};
use crate::matrix::FeatureMatrix;
use serde::{Deserialize, Serialize};

/// Per-feature z-scoring `(x - mean) / std` with the *sample* standard deviation (n − 1,
/// as MATLAB's `Standardize`); constant features (std = 0 on training data) are dropped,
/// so they can never produce NaN or dominate a kernel. Output rows are `f64`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Standardizer {
    /// Input width seen at fit.
    pub n_in: usize,
    /// Kept input columns (non-constant).
    pub keep: Vec<usize>,
    /// Mean of each kept column.
    pub mean: Vec<f64>,
    /// 1 / std of each kept column (1 when scaling is off).
    pub inv_std: Vec<f64>,
}

impl Standardizer {
    /// Fits on `x`; `scale = false` keeps the columns as they are (no centring either) but
    /// still drops constant ones. Errors when every column is constant or `x` is empty.
    pub fn fit(x: &FeatureMatrix, scale: bool) -> Result<Self> {
        Self::fit_ddof(x, scale, 1)
    }

    /// Like [`Standardizer::fit`] with the *population* standard deviation (n, as
    /// scikit-learn's `StandardScaler`), for pipelines checked against scikit-learn.
    pub fn fit_population(x: &FeatureMatrix) -> Result<Self> {
        Self::fit_ddof(x, true, 0)
    }

    /// The fit with standard deviations over `n − ddof`.
    fn fit_ddof(x: &FeatureMatrix, scale: bool, ddof: usize) -> Result<Self> {
        let (n, d) = (x.rows(), x.cols());
        if n == 0 {
            return Err(ModelError::EmptyTrainingSet);
        }
        let mut mean = vec![0.0f64; d];
        for r in x.iter_rows() {
            for (m, &v) in mean.iter_mut().zip(r) {
                *m += v as f64;
            }
        }
        mean.iter_mut().for_each(|m| *m /= n as f64);
        let mut var = vec![0.0f64; d];
        for r in x.iter_rows() {
            for ((s, &v), m) in var.iter_mut().zip(r).zip(&mean) {
                let e = v as f64 - m;
                *s += e * e;
            }
        }
        let denom = (n.max(2) - ddof) as f64;
        let mut keep = Vec::new();
        let (mut km, mut ks) = (Vec::new(), Vec::new());
        for j in 0..d {
            let sd = (var[j] / denom).sqrt();
            // Relative test: a column whose spread is at rounding level of its magnitude.
            if sd > 1e-12 * (1.0 + mean[j].abs()) && n > 1 {
                keep.push(j);
                if scale {
                    km.push(mean[j]);
                    ks.push(1.0 / sd);
                } else {
                    km.push(0.0);
                    ks.push(1.0);
                }
            }
        }
        if keep.is_empty() {
            return Err(ModelError::ConstantFeatures(d));
        }
        Ok(Self {
            n_in: d,
            keep,
            mean: km,
            inv_std: ks,
        })
    }

    /// Output width (kept columns).
    pub fn n_out(&self) -> usize {
        self.keep.len()
    }

    /// Transforms `x` into a row-major `f64` buffer of `rows × n_out`; checks width and
    /// finiteness.
    pub fn transform(&self, x: &FeatureMatrix) -> Result<Vec<f64>> {
        x.check_features(self.n_in, "features")?;
        let mut out = Vec::with_capacity(x.rows() * self.keep.len());
        for r in x.iter_rows() {
            for ((&j, m), s) in self.keep.iter().zip(&self.mean).zip(&self.inv_std) {
                out.push((r[j] as f64 - m) * s);
            }
        }
        Ok(out)
    }
}
