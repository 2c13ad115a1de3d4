//! Ridge classification with the regularisation chosen by exact leave-one-out, as
//! MiniRocket's authors use it (Dempster et al. 2021, §4: `RidgeClassifierCV`) and as
//! scikit-learn 1.9's `RidgeClassifierCV` computes it for more features than rows
//! (`_RidgeGCV`, `gcv_mode="gram"`; Rifkin & Lippert 2007, "Notes on Regularized Least
//! Squares"): one-vs-rest targets in {−1, 1}, X and Y centred (the intercept), the
//! eigendecomposition `K = X Xᵀ = Q Λ Qᵀ` once, and for each α with `D = (Λ + α)⁻¹`
//! the dual weights `c = Q D Qᵀ y`, the leave-one-out residuals `c / d` with
//! `d = diag(Q D Qᵀ) − (Q D Qᵀ 1) / n` (the intercept's correction), and the α whose mean
//! squared residual over all targets is smallest (the first on ties). The weights are
//! `w = Xᵀ c`. Features are standardised first on the training rows (scikit-learn's
//! `StandardScaler`: population standard deviation; constant columns, which it maps
//! to 0, are dropped, which gives the same fit).

use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::{Accum, Mat, MatRef, Par, Side};
use serde::{Deserialize, Serialize};

use crate::error::{ModelError, Result};
use crate::matrix::{FeatureMatrix, Matrix};
use crate::standardize::Standardizer;

/// The α grid of the practitioner's default pipeline: `np.logspace(-3, 3, 10)`.
pub fn default_alphas() -> Vec<f64> {
    (0..10)
        .map(|i| 10f64.powf(-3.0 + i as f64 * (6.0 / 9.0)))
        .collect()
}

/// A fitted `StandardScaler` + `RidgeClassifierCV`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RidgeClassifier {
    /// Training-row standardisation.
    pub scaler: Standardizer,
    /// The α chosen by leave-one-out.
    pub alpha: f64,
    /// Mean squared leave-one-out residual at each α of the grid, in grid order.
    pub loo_mse: Vec<f64>,
    /// Weights, `n_classes × n_kept` row-major (on standardised features).
    pub coef: Vec<f64>,
    /// Intercept per class.
    pub intercept: Vec<f64>,
}

/// The centred design, transposed: `p × n` column-major is the row-major `n × p` rows.
struct Centred {
    z: Vec<f64>,
    n: usize,
    p: usize,
    mean: Vec<f64>,
}

impl Centred {
    fn new(mut z: Vec<f64>, n: usize, p: usize) -> Centred {
        let mut mean = vec![0.0; p];
        for row in z.chunks_exact(p) {
            mean.iter_mut().zip(row).for_each(|(m, v)| *m += v);
        }
        mean.iter_mut().for_each(|m| *m /= n as f64);
        for row in z.chunks_exact_mut(p) {
            row.iter_mut().zip(&mean).for_each(|(v, m)| *v -= m);
        }
        Centred { z, n, p, mean }
    }

    /// `Xᵀ` as a `p × n` view.
    fn xt(&self) -> MatRef<'_, f64> {
        MatRef::from_column_major_slice(&self.z, self.p, self.n)
    }

    /// The lower triangle of the Gram matrix `X Xᵀ`.
    fn gram_lower(&self) -> Mat<f64> {
        let mut k = Mat::<f64>::zeros(self.n, self.n);
        let xt = self.xt();
        triangular::matmul(
            &mut k,
            BlockStructure::TriangularLower,
            Accum::Replace,
            xt.transpose(),
            BlockStructure::Rectangular,
            xt,
            BlockStructure::Rectangular,
            1.0,
            Par::Seq,
        );
        k
    }
}

/// The eigendecomposition of the Gram matrix and the projections every α reuses.
struct Decomposition {
    eigenvalues: Vec<f64>,
    q: Mat<f64>,
    /// `Q ∘ Q`, for `diag(Q D Qᵀ) = (Q ∘ Q) D`.
    q_sq: Mat<f64>,
    /// `Qᵀ Y` (centred targets), `n × K`.
    qt_y: Mat<f64>,
    /// `Qᵀ 1`.
    qt_one: Vec<f64>,
}

impl Decomposition {
    fn new(x: &Centred, y: &Mat<f64>) -> Result<Decomposition> {
        let evd = x
            .gram_lower()
            .self_adjoint_eigen(Side::Lower)
            .map_err(|e| ModelError::Numerical(format!("ridge: eigendecomposition: {e:?}")))?;
        let q = evd.U().to_owned();
        let s = evd.S().column_vector();
        let eigenvalues: Vec<f64> = (0..x.n).map(|i| s[i]).collect();
        let qt_y = q.transpose() * y.as_ref();
        let qt_one = (0..x.n)
            .map(|j| (0..x.n).map(|i| q[(i, j)]).sum())
            .collect();
        let q_sq = Mat::from_fn(x.n, x.n, |i, j| q[(i, j)] * q[(i, j)]);
        Ok(Decomposition {
            eigenvalues,
            q,
            q_sq,
            qt_y,
            qt_one,
        })
    }

    /// Dual weights `c` (`n × K`) and mean squared leave-one-out residual at `alpha`.
    fn solve(&self, alpha: f64) -> (Mat<f64>, f64) {
        let n = self.eigenvalues.len();
        let d: Vec<f64> = self.eigenvalues.iter().map(|l| 1.0 / (l + alpha)).collect();
        let dqt_y = Mat::from_fn(n, self.qt_y.ncols(), |i, j| d[i] * self.qt_y[(i, j)]);
        let c = &self.q * &dqt_y;
        let d_col = faer::Col::from_fn(n, |i| d[i]);
        let dqt_one = faer::Col::from_fn(n, |i| d[i] * self.qt_one[i]);
        let diag = &self.q_sq * &d_col;
        let ginv_one = &self.q * &dqt_one;
        let mut sse = 0.0;
        for i in 0..n {
            let di = diag[i] - ginv_one[i] / n as f64;
            for k in 0..c.ncols() {
                let e = c[(i, k)] / di;
                sse += e * e;
            }
        }
        let mse = sse / (n * c.ncols()) as f64;
        (c, mse)
    }
}

impl RidgeClassifier {
    /// Standardises `x` on its own rows and fits one-vs-rest ridge regressions on
    /// targets in {−1, 1}, α chosen from `alphas` by exact leave-one-out (module docs).
    /// Labels in `0..n_classes` (validated by the caller).
    pub fn fit(
        x: &FeatureMatrix,
        labels: &[u16],
        n_classes: usize,
        alphas: &[f64],
    ) -> Result<RidgeClassifier> {
        let scaler = Standardizer::fit_population(x)?;
        Self::fit_with(x, labels, n_classes, alphas, scaler)
    }

    /// [`RidgeClassifier::fit`] with the features' preprocessing given: `scaler`, fitted
    /// on `x` by the caller (MultiRocket-Hydra scales its two blocks itself and hands a
    /// scaler that only drops constant columns, which leaves the fit unchanged).
    pub fn fit_with(
        x: &FeatureMatrix,
        labels: &[u16],
        n_classes: usize,
        alphas: &[f64],
        scaler: Standardizer,
    ) -> Result<RidgeClassifier> {
        if alphas.is_empty() || alphas.iter().any(|&a| !(a > 0.0 && a.is_finite())) {
            return Err(ModelError::parameter(
                "ridge",
                "alphas",
                alphas,
                "a non-empty list of positive finite numbers",
            ));
        }
        let (n, p) = (x.rows(), scaler.n_out());
        let centred = Centred::new(scaler.transform(x)?, n, p);
        let targets = Mat::from_fn(n, n_classes, |i, k| {
            if labels[i] as usize == k {
                1.0
            } else {
                -1.0
            }
        });
        let y_mean: Vec<f64> = (0..n_classes)
            .map(|k| (0..n).map(|i| targets[(i, k)]).sum::<f64>() / n as f64)
            .collect();
        let y = Mat::from_fn(n, n_classes, |i, k| targets[(i, k)] - y_mean[k]);
        let dec = Decomposition::new(&centred, &y)?;
        let (mut best, mut loo_mse) = (None::<(f64, Mat<f64>, f64)>, Vec::new());
        for &alpha in alphas {
            let (c, mse) = dec.solve(alpha);
            loo_mse.push(mse);
            if best.as_ref().is_none_or(|b| mse < b.2) {
                best = Some((alpha, c, mse));
            }
        }
        let (alpha, c, _) = best.expect("alphas is not empty");
        let w = centred.xt() * c.as_ref(); // p × K
        let coef: Vec<f64> = (0..n_classes)
            .flat_map(|k| (0..p).map(move |j| (k, j)))
            .map(|(k, j)| w[(j, k)])
            .collect();
        let intercept = (0..n_classes)
            .map(|k| y_mean[k] - (0..p).map(|j| centred.mean[j] * w[(j, k)]).sum::<f64>())
            .collect();
        Ok(RidgeClassifier {
            scaler,
            alpha,
            loo_mse,
            coef,
            intercept,
        })
    }

    /// Decision values `n × n_classes` (scikit-learn's `decision_function`; for two
    /// classes its one column is class 1's, the negative of class 0's here).
    pub fn decision(&self, x: &FeatureMatrix) -> Result<Vec<f64>> {
        let z = self.scaler.transform(x)?;
        let (p, k) = (self.scaler.n_out(), self.intercept.len());
        let mut out = Vec::with_capacity(x.rows() * k);
        for row in z.chunks_exact(p.max(1)).take(x.rows()) {
            for (c, b) in self.coef.chunks_exact(p.max(1)).zip(&self.intercept) {
                out.push(b + row.iter().zip(c).map(|(a, w)| a * w).sum::<f64>());
            }
        }
        Ok(out)
    }

    /// Softmax of the decision values, rows summing to 1 with the decision's argmax (the
    /// ridge gives scores, not calibrated probabilities).
    pub fn scores(&self, x: &FeatureMatrix) -> Result<Matrix> {
        let k = self.intercept.len();
        let d = self.decision(x)?;
        let mut out = Vec::with_capacity(d.len());
        for row in d.chunks_exact(k.max(1)) {
            let max = row.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            let e: Vec<f64> = row.iter().map(|v| (v - max).exp()).collect();
            let sum: f64 = e.iter().sum();
            out.extend(e.iter().map(|v| (v / sum) as f32));
        }
        Matrix::new(x.rows(), k, out)
    }

    /// Parameters held, in bytes (weights, intercepts, scaler).
    pub fn size_bytes(&self) -> usize {
        8 * (self.coef.len() + self.intercept.len() + 2 * self.scaler.n_out())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testdata::blobs;
    use faer::linalg::solvers::Solve;

    #[test]
    fn alpha_grid_is_numpy_logspace() {
        let a = default_alphas();
        assert_eq!(a.len(), 10);
        assert!((a[0] - 1e-3).abs() < 1e-15 && (a[9] - 1e3).abs() < 1e-9);
    }

    /// Leave-one-out by refitting on n − 1 rows (with intercept) equals the shortcut.
    #[test]
    fn shortcut_equals_refitting_without_each_row() {
        let (x, y) = blobs(3, 5, 4, 1.0, 9);
        let (n, p, alpha) = (x.rows(), x.cols(), 0.7);
        let z: Vec<f64> = x.as_slice().iter().map(|&v| v as f64).collect();
        let t = |i: usize, k: usize| if y[i] as usize == k { 1.0 } else { -1.0 };
        let mut sse = 0.0;
        for out in 0..n {
            let keep: Vec<usize> = (0..n).filter(|&i| i != out).collect();
            let rows: Vec<f64> = keep
                .iter()
                .flat_map(|&i| z[i * p..(i + 1) * p].to_vec())
                .collect();
            let c = Centred::new(rows, n - 1, p);
            // Primal ridge on the centred rows: (XᵀX + αI) w = Xᵀ y.
            let xt = c.xt();
            let mut a = xt * xt.transpose();
            for j in 0..p {
                a[(j, j)] += alpha;
            }
            let llt = a.llt(Side::Lower).unwrap();
            for k in 0..3 {
                let ym = keep.iter().map(|&i| t(i, k)).sum::<f64>() / (n - 1) as f64;
                let yc = Mat::from_fn(n - 1, 1, |r, _| t(keep[r], k) - ym);
                let w = llt.solve(xt * yc.as_ref());
                let b = ym - (0..p).map(|j| c.mean[j] * w[(j, 0)]).sum::<f64>();
                let pred = b + (0..p).map(|j| z[out * p + j] * w[(j, 0)]).sum::<f64>();
                sse += (t(out, k) - pred).powi(2);
            }
        }
        let centred = Centred::new(z, n, p);
        let ym: Vec<f64> = (0..3)
            .map(|k| (0..n).map(|i| t(i, k)).sum::<f64>() / n as f64)
            .collect();
        let yc = Mat::from_fn(n, 3, |i, k| t(i, k) - ym[k]);
        let (_, mse) = Decomposition::new(&centred, &yc).unwrap().solve(alpha);
        let want = sse / (3 * n) as f64;
        assert!((mse - want).abs() < 1e-9, "{mse} vs {want}");
    }
}
