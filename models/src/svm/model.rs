//! The fitted SVM: binary machines `f(x) = Σ coef_s K(sv_s, x) − ρ` grouped in blocks that
//! share an input transform, a kernel and a support-vector pool, and the combination of
//! their decision values into scores and decisions: one-vs-one votes (LIBSVM's rule, ties
//! to the lower class index) or the one-vs-all softmax with "decline to classify" (paper
//! 000, Section IV). The [module docs](super) define both scores.

use super::config::Multiclass;
use super::kernel::{self, Kernel, KernelKind};
use crate::error::Result;
use crate::matrix::{FeatureMatrix, Matrix};
use crate::standardize::Standardizer;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// One binary machine: `f(x) = Σ coef_s K(sv_s, x) − rho`, positive = `pos`, evaluated on
/// its block's transform of `x` with its block's kernel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Machine {
    /// Class on the positive side.
    pub pos: u16,
    /// Class on the negative side (`None` = all other classes).
    pub neg: Option<u16>,
    /// Indices into the support-vector pool of this machine's block.
    pub sv: Vec<u32>,
    /// `α_s y_s` per support vector.
    pub coef: Vec<f64>,
    /// Bias (LIBSVM's ρ).
    pub rho: f64,
}

/// Machines sharing one input transform, kernel and support-vector pool: a single block
/// holding every machine (global configurations) or one block per machine.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct Block {
    /// Input transform (its `n_out()` is the pool width).
    pub(super) scaler: Standardizer,
    pub(super) kernel: Kernel,
    /// Support vectors, `n_sv × scaler.n_out()`, in the transformed space.
    pub(super) pool: Vec<f64>,
    /// The block's machines are `machines[first..first + count]`.
    pub(super) first: usize,
    pub(super) count: usize,
}

/// Everything a fit produces: the blocks and their machines.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct Fitted {
    pub(super) blocks: Vec<Block>,
    pub(super) n_classes: usize,
    pub(super) machines: Vec<Machine>,
}

impl Block {
    fn d(&self) -> usize {
        self.scaler.n_out()
    }

    /// Number of support vectors in the pool.
    pub(super) fn n_sv(&self) -> usize {
        self.pool.len() / self.d().max(1)
    }

    /// Writes the decision values of `machines` (this block's) into columns
    /// `first..first + count` of `out` (`x.rows() × n_cols`).
    fn decide(
        &self,
        machines: &[Machine],
        x: &FeatureMatrix,
        out: &mut [f32],
        n_cols: usize,
    ) -> Result<()> {
        let z = self.scaler.transform(x)?;
        let d = self.d();
        let cols = self.first..self.first + self.count;
        let row = |kbuf: &mut Vec<f64>, (o, xi): (&mut [f32], &[f64])| {
            let nx = kernel::dot(xi, xi);
            for (k, sv) in kbuf.iter_mut().zip(self.pool.chunks_exact(d)) {
                let ns = if self.kernel.kind == KernelKind::Rbf {
                    kernel::dot(sv, sv)
                } else {
                    0.0
                };
                *k = self.kernel.from_dot(kernel::dot(xi, sv), nx, ns);
            }
            for (oj, mach) in o[cols.clone()].iter_mut().zip(machines) {
                let s: f64 = mach
                    .sv
                    .iter()
                    .zip(&mach.coef)
                    .map(|(&s, c)| c * kbuf[s as usize])
                    .sum();
                *oj = (s - mach.rho) as f32;
            }
        };
        let n_sv = self.n_sv();
        if x.rows() < 32 {
            // Small batches (per-window latency): no hand-off to the thread pool.
            let mut kbuf = vec![0.0f64; n_sv];
            out.chunks_mut(n_cols.max(1))
                .zip(z.chunks(d))
                .for_each(|pair| row(&mut kbuf, pair));
        } else {
            out.par_chunks_mut(n_cols.max(1))
                .zip(z.par_chunks(d))
                .for_each_init(|| vec![0.0f64; n_sv], row);
        }
        Ok(())
    }
}

impl Fitted {
    /// Raw decision values, `n × n_machines` (machine order of `machines`).
    pub(super) fn decision_values(&self, x: &FeatureMatrix) -> Result<Matrix> {
        let m = self.machines.len();
        let mut out = vec![0.0f32; x.rows() * m];
        for b in &self.blocks {
            b.decide(&self.machines[b.first..b.first + b.count], x, &mut out, m)?;
        }
        Matrix::new(x.rows(), m, out)
    }

    /// Scores (`n × n_classes`, rows summing to 1) and decisions from the decision values
    /// `dec` of [`Fitted::decision_values`].
    pub(super) fn scores(
        &self,
        multiclass: Multiclass,
        dec: &Matrix,
    ) -> (Matrix, Vec<Option<u16>>) {
        let mut p = Matrix::zeros(dec.rows(), self.n_classes);
        let hard = (0..dec.rows())
            .map(|i| {
                let (dv, row) = (dec.row(i), p.row_mut(i));
                match multiclass {
                    Multiclass::OneVsOne => Some(self.vote(dv, row)),
                    Multiclass::OneVsAll => softmax_or_decline(dv, row),
                }
            })
            .collect();
        (p, hard)
    }

    /// One-vs-one: writes the normalised votes `votes_k / n_machines` into `row` and
    /// returns the most voted class (ties to the lower index).
    fn vote(&self, dv: &[f32], row: &mut [f32]) -> u16 {
        let mut votes = vec![0u32; self.n_classes];
        for (mach, &v) in self.machines.iter().zip(dv) {
            let winner = if v > 0.0 {
                mach.pos
            } else {
                mach.neg.unwrap_or(mach.pos)
            };
            votes[winner as usize] += 1;
        }
        let total = self.machines.len().max(1) as f32;
        let mut best = 0;
        for c in 0..self.n_classes {
            row[c] = votes[c] as f32 / total;
            if votes[c] > votes[best] {
                best = c;
            }
        }
        best as u16
    }
}

/// One-vs-all: writes the softmax of the decision values `dv` into `row` and returns the
/// class of the largest, or `None` when no machine claims the row (every value ≤ 0).
fn softmax_or_decline(dv: &[f32], row: &mut [f32]) -> Option<u16> {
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
    if mx > 0.0 {
        Some(best as u16)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Svm, SvmConfig};
    use super::*;
    use crate::classifier::Classifier;
    use crate::svm::GammaSpec;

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
            grid: None,
            ..SvmConfig::paper000()
        });
        m.fit(&x, &y, 3, None).unwrap();
        let pred = m
            .predict(&FeatureMatrix::new(2, 1, vec![10.3, 500.0]).unwrap())
            .unwrap();
        assert_eq!(pred, vec![Some(1), None]);
    }
}
