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

pub mod kernel;
mod smo;

pub use kernel::{GammaSpec, Kernel, KernelKind};

use crate::classifier::{validate_training, validation_accuracy, Classifier, FitReport, SavedRef};
use crate::error::{ModelError, Result};
use crate::matrix::{FeatureMatrix, Matrix};
use crate::standardize::Standardizer;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use smo::{CachedQ, DenseQ};
use std::time::Instant;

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
    /// SMO stopping tolerance (LIBSVM's 1e-3).
    pub eps: f64,
    /// Kernel cache budget in MiB: the full Gram is precomputed when it fits, else rows
    /// are computed on demand with a FIFO row cache of this size.
    pub cache_mb: usize,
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
            eps: 1e-3,
            cache_mb: 256,
        }
    }
}

impl SvmConfig {
    /// Paper 001: polynomial order 4, one-vs-one, C = 100, standardised, kernel scale
    /// "auto" ([`GammaSpec::Scale`]), MATLAB's inhomogeneous kernel (coef0 = 1).
    pub fn paper001() -> Self {
        Self {
            name: "svm-paper001".into(),
            kernel: KernelKind::Polynomial { degree: 4 },
            c: 100.0,
            gamma: GammaSpec::Scale,
            coef0: 1.0,
            multiclass: Multiclass::OneVsOne,
            standardize: true,
            ..Self::default()
        }
    }
    /// Paper 000 (Section IV): one-vs-all, RBF of width σ = 7, C = 50, decline to classify;
    /// features unscaled (feed colour histograms as counts, see
    /// [`crate::features::colour::rgb_histogram_into`]).
    pub fn paper000() -> Self {
        Self {
            name: "svm-paper000".into(),
            kernel: KernelKind::Rbf,
            c: 50.0,
            gamma: GammaSpec::RbfWidth(7.0),
            coef0: 0.0,
            multiclass: Multiclass::OneVsAll,
            standardize: false,
            ..Self::default()
        }
    }
}

/// One binary machine: `f(x) = Σ coef_s K(sv_s, x) − rho`, positive = `pos`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Machine {
    /// Class on the positive side.
    pub pos: u16,
    /// Class on the negative side (`None` = all other classes).
    pub neg: Option<u16>,
    /// Indices into the support-vector pool.
    pub sv: Vec<u32>,
    /// `α_s y_s` per support vector.
    pub coef: Vec<f64>,
    /// Bias (LIBSVM's ρ).
    pub rho: f64,
}

/// One binary problem: positive class, negative class (`None` = rest), rows, signs.
type BinaryProblem = (u16, Option<u16>, Vec<usize>, Vec<i8>);

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Fitted {
    scaler: Standardizer,
    kernel: Kernel,
    /// Support-vector pool, `n_sv × d` (standardised), shared by all machines.
    pool: Vec<f64>,
    d: usize,
    n_classes: usize,
    machines: Vec<Machine>,
}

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

    /// Number of support vectors in the shared pool (0 before fit).
    pub fn n_support(&self) -> usize {
        self.fitted
            .as_ref()
            .map_or(0, |f| f.pool.len() / f.d.max(1))
    }

    /// The fitted machines (empty before fit).
    pub fn machines(&self) -> &[Machine] {
        self.fitted.as_ref().map_or(&[], |f| &f.machines)
    }

    /// Raw decision values, `n × n_machines` (machine order of [`Svm::machines`]).
    pub fn decision_function(&self, x: &FeatureMatrix) -> Result<Matrix> {
        let f = self.fitted.as_ref().ok_or(ModelError::NotFitted)?;
        let z = f.scaler.transform(x)?;
        let m = f.machines.len();
        let n_sv = f.pool.len() / f.d;
        let mut out = vec![0.0f32; x.rows() * m];
        let row = |kbuf: &mut Vec<f64>, (o, xi): (&mut [f32], &[f64])| {
            let nx = kernel::dot(xi, xi);
            for (k, sv) in kbuf.iter_mut().zip(f.pool.chunks_exact(f.d)) {
                let ns = if f.kernel.kind == KernelKind::Rbf {
                    kernel::dot(sv, sv)
                } else {
                    0.0
                };
                *k = f.kernel.from_dot(kernel::dot(xi, sv), nx, ns);
            }
            for (oj, mach) in o.iter_mut().zip(&f.machines) {
                let s: f64 = mach
                    .sv
                    .iter()
                    .zip(&mach.coef)
                    .map(|(&s, c)| c * kbuf[s as usize])
                    .sum();
                *oj = (s - mach.rho) as f32;
            }
        };
        if x.rows() < 32 {
            // Small batches (per-window latency): no hand-off to the thread pool.
            let mut kbuf = vec![0.0f64; n_sv];
            out.chunks_mut(m.max(1))
                .zip(z.chunks(f.d))
                .for_each(|pair| row(&mut kbuf, pair));
        } else {
            out.par_chunks_mut(m.max(1))
                .zip(z.par_chunks(f.d))
                .for_each_init(|| vec![0.0f64; n_sv], row);
        }
        Matrix::new(x.rows(), m, out)
    }

    fn scores_and_decisions(&self, x: &FeatureMatrix) -> Result<(Matrix, Vec<Option<u16>>)> {
        let f = self.fitted.as_ref().ok_or(ModelError::NotFitted)?;
        let dec = self.decision_function(x)?;
        let k = f.n_classes;
        let mut p = Matrix::zeros(x.rows(), k);
        let mut hard = Vec::with_capacity(x.rows());
        for i in 0..x.rows() {
            let dv = dec.row(i);
            let row = p.row_mut(i);
            match self.config.multiclass {
                Multiclass::OneVsOne => {
                    let mut votes = vec![0u32; k];
                    for (mach, &v) in f.machines.iter().zip(dv) {
                        let winner = if v > 0.0 {
                            mach.pos
                        } else {
                            mach.neg.unwrap_or(mach.pos)
                        };
                        votes[winner as usize] += 1;
                    }
                    let total = f.machines.len().max(1) as f32;
                    let mut best = 0;
                    for c in 0..k {
                        row[c] = votes[c] as f32 / total;
                        if votes[c] > votes[best] {
                            best = c;
                        }
                    }
                    hard.push(Some(best as u16));
                }
                Multiclass::OneVsAll => {
                    let mx = dv.iter().cloned().fold(f32::NEG_INFINITY, f32::max);
                    let mut s = 0.0;
                    for (r, &v) in row.iter_mut().zip(dv) {
                        *r = (v - mx).exp();
                        s += *r;
                    }
                    row.iter_mut().for_each(|r| *r /= s);
                    let best = dv
                        .iter()
                        .enumerate()
                        .fold(0, |b, (j, &v)| if v > dv[b] { j } else { b });
                    hard.push(if mx > 0.0 { Some(best as u16) } else { None });
                }
            }
        }
        Ok((p, hard))
    }
}

impl Classifier for Svm {
    fn name(&self) -> &str {
        &self.config.name
    }

    fn fit(
        &mut self,
        train: &FeatureMatrix,
        labels: &[u16],
        n_classes: usize,
        validation: Option<(&FeatureMatrix, &[u16])>,
    ) -> Result<FitReport> {
        let t0 = Instant::now();
        let cfg = &self.config;
        if !(cfg.c > 0.0 && cfg.c.is_finite()) {
            return Err(ModelError::InvalidParameter(format!(
                "SVM C must be > 0, got {}",
                cfg.c
            )));
        }
        if let KernelKind::Polynomial { degree: 0 } = cfg.kernel {
            return Err(ModelError::InvalidParameter(
                "polynomial degree must be >= 1".into(),
            ));
        }
        validate_training(train, labels, n_classes)?;
        let scaler = Standardizer::fit(train, cfg.standardize)?;
        let mut notes = Vec::new();
        if scaler.n_out() < train.cols() {
            notes.push(format!(
                "dropped {} constant feature(s)",
                train.cols() - scaler.n_out()
            ));
        }
        let z = scaler.transform(train)?;
        let d = scaler.n_out();
        let n = train.rows();
        let gamma = cfg.gamma.resolve(&z, d);
        if !(gamma > 0.0 && gamma.is_finite()) {
            return Err(ModelError::InvalidParameter(format!(
                "gamma must be > 0, got {gamma}"
            )));
        }
        let kern = Kernel {
            kind: cfg.kernel,
            gamma,
            coef0: cfg.coef0,
        };
        // Per binary problem: the whole Q by one GEMM when it fits `cache_mb`, else rows on
        // demand with a FIFO cache of that size.
        let budget = cfg.cache_mb * (1 << 20);

        // Binary problems: (pos class, neg class or rest, row indices, signs).
        let mut problems: Vec<BinaryProblem> = Vec::new();
        match cfg.multiclass {
            Multiclass::OneVsOne => {
                for a in 0..n_classes as u16 {
                    for b in a + 1..n_classes as u16 {
                        let idx: Vec<usize> = (0..n)
                            .filter(|&i| labels[i] == a || labels[i] == b)
                            .collect();
                        let y = idx
                            .iter()
                            .map(|&i| if labels[i] == a { 1 } else { -1 })
                            .collect();
                        problems.push((a, Some(b), idx, y));
                    }
                }
            }
            Multiclass::OneVsAll => {
                for a in 0..n_classes as u16 {
                    let y = labels
                        .iter()
                        .map(|&l| if l == a { 1 } else { -1 })
                        .collect();
                    problems.push((a, None, (0..n).collect(), y));
                }
            }
        }
        let eps = cfg.eps;
        let c = cfg.c;
        let solved: Vec<_> = problems
            .par_iter()
            .map(|(pos, neg, idx, y)| {
                let m = idx.len();
                let max_iter = 10_000_000usize.max(100 * m);
                let sub: Vec<f64> = idx
                    .iter()
                    .flat_map(|&i| z[i * d..(i + 1) * d].iter().copied())
                    .collect();
                let sol = if m * m * 8 <= budget {
                    let mut q = DenseQ::new(kern.gram(&sub, d), y);
                    smo::solve(&mut q, y, c, c, eps, max_iter)
                } else {
                    let mut q = CachedQ::new(&sub, d, y, kern, budget / (8 * m).max(1));
                    smo::solve(&mut q, y, c, c, eps, max_iter)
                };
                (*pos, *neg, sol)
            })
            .collect();

        // Shared support-vector pool.
        let mut pool_index = vec![u32::MAX; n];
        let mut pool = Vec::new();
        let mut machines = Vec::with_capacity(solved.len());
        let mut iterations = 0;
        for ((pos, neg, sol), (_, _, idx, y)) in solved.into_iter().zip(&problems) {
            iterations += sol.iterations;
            if !sol.converged {
                notes.push(format!(
                    "machine {pos} vs {neg:?}: SMO hit the iteration limit"
                ));
            }
            let mut sv = Vec::new();
            let mut coef = Vec::new();
            for (k, &a) in sol.alpha.iter().enumerate() {
                if a > 0.0 {
                    let i = idx[k];
                    if pool_index[i] == u32::MAX {
                        pool_index[i] = (pool.len() / d) as u32;
                        pool.extend_from_slice(&z[i * d..(i + 1) * d]);
                    }
                    sv.push(pool_index[i]);
                    coef.push(a * y[k] as f64);
                }
            }
            machines.push(Machine {
                pos,
                neg,
                sv,
                coef,
                rho: sol.rho,
            });
        }
        self.fitted = Some(Fitted {
            scaler,
            kernel: kern,
            pool,
            d,
            n_classes,
            machines,
        });
        // No training-accuracy pass: predicting the training set costs as much as the fit.
        let report = FitReport {
            train_accuracy: None,
            validation_accuracy: validation_accuracy(self, validation)?,
            iterations,
            fit_seconds: t0.elapsed().as_secs_f64(),
            notes,
        };
        Ok(report)
    }

    fn predict_proba(&self, x: &FeatureMatrix) -> Result<Matrix> {
        Ok(self.scores_and_decisions(x)?.0)
    }

    fn predict(&self, x: &FeatureMatrix) -> Result<Vec<Option<u16>>> {
        Ok(self.scores_and_decisions(x)?.1)
    }

    fn save(&self) -> Result<Vec<u8>> {
        SavedRef::Svm(self).to_bytes()
    }

    fn size_bytes(&self) -> usize {
        self.fitted.as_ref().map_or(0, |f| {
            let m: usize = f.machines.iter().map(|m| m.sv.len() * 12 + 8).sum();
            f.pool.len() * 8 + m + f.scaler.keep.len() * 24
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testdata::blobs;

    #[test]
    fn linear_separable_is_fitted_exactly_and_kernels_agree_with_cached_rows() {
        let (x, y) = blobs(3, 2, 30, 8.0, 2);
        for kernel in [
            KernelKind::Linear,
            KernelKind::Polynomial { degree: 3 },
            KernelKind::Rbf,
        ] {
            let cfg = SvmConfig {
                kernel,
                c: 10.0,
                coef0: 1.0,
                ..SvmConfig::default()
            };
            let mut dense = Svm::new(cfg.clone());
            dense.fit(&x, &y, 3, None).unwrap();
            // A zero cache forces on-demand rows with a 2-row FIFO: same solution.
            let mut cached = Svm::new(SvmConfig { cache_mb: 0, ..cfg });
            let r = cached.fit(&x, &y, 3, Some((&x, &y))).unwrap();
            assert!(r.validation_accuracy.unwrap() > 0.97, "{kernel:?} {r:?}");
            let (a, b) = (
                dense.decision_function(&x).unwrap(),
                cached.decision_function(&x).unwrap(),
            );
            for (u, v) in a.as_slice().iter().zip(b.as_slice()) {
                assert!(
                    (u - v).abs() < 1e-3 * (1.0 + u.abs()),
                    "{kernel:?}: {u} vs {v}"
                );
            }
        }
    }

    #[test]
    fn one_vs_all_declines_rows_no_machine_claims() {
        // Three 1-D clusters; a narrow RBF leaves a far point with f(x) = −ρ < 0 everywhere.
        let xs: Vec<f32> = (0..30)
            .map(|i| (i / 10) as f32 * 10.0 + (i % 10) as f32 * 0.1)
            .collect();
        let y: Vec<u16> = (0..30).map(|i| (i / 10) as u16).collect();
        let x = FeatureMatrix::new(30, 1, xs).unwrap();
        let mut m = Svm::new(SvmConfig {
            gamma: GammaSpec::RbfWidth(1.0),
            ..SvmConfig::paper000()
        });
        m.fit(&x, &y, 3, None).unwrap();
        let pred = m
            .predict(&FeatureMatrix::new(2, 1, vec![10.3, 500.0]).unwrap())
            .unwrap();
        assert_eq!(pred, vec![Some(1), None]);
    }

    #[test]
    fn gemm_gram_equals_row_by_row_gram() {
        let (x, _) = blobs(2, 5, 13, 2.0, 4);
        let z: Vec<f64> = x.as_slice().iter().map(|&v| v as f64).collect();
        for kind in [
            KernelKind::Linear,
            KernelKind::Polynomial { degree: 4 },
            KernelKind::Rbf,
        ] {
            let k = Kernel {
                kind,
                gamma: 0.3,
                coef0: 1.0,
            };
            for (a, b) in k.gram(&z, 5).iter().zip(k.gram_rows(&z, 5)) {
                assert!(
                    (a - b).abs() <= 1e-9 * (1.0 + b.abs()),
                    "{kind:?}: {a} vs {b}"
                );
            }
        }
    }

    #[test]
    fn invalid_parameters_are_errors() {
        let (x, y) = blobs(2, 2, 5, 4.0, 1);
        assert!(Svm::new(SvmConfig {
            c: 0.0,
            ..SvmConfig::default()
        })
        .fit(&x, &y, 2, None)
        .is_err());
        let poly0 = SvmConfig {
            kernel: KernelKind::Polynomial { degree: 0 },
            ..SvmConfig::default()
        };
        assert!(Svm::new(poly0).fit(&x, &y, 2, None).is_err());
    }
}
