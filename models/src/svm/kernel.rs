//! SVM kernels and Gram matrices.
//!
//! - linear `x·y`;
//! - polynomial `(γ·x·y + coef0)^degree`: with `γ = 1/s²` and `coef0 = 1` this is MATLAB's
//!   inhomogeneous polynomial kernel `(1 + x·y/s²)^q` used by paper 001's original code
//!   (reference.md: `coef0 = 0`, scikit-learn's default, costs about 13 points);
//! - RBF `exp(−γ‖x − y‖²)`; paper 000's "width 7" is `σ = 7`, `γ = 1/(2σ²)`.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Kernel family.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum KernelKind {
    /// `x·y` (γ and coef0 ignored, as in LIBSVM).
    Linear,
    /// `(γ·x·y + coef0)^degree`.
    Polynomial {
        /// Polynomial order `q`.
        degree: u32,
    },
    /// `exp(−γ‖x − y‖²)`.
    Rbf,
}

/// How γ is chosen, resolved on the (standardised) training data at fit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum GammaSpec {
    /// A fixed γ.
    Value(f64),
    /// `γ = 1 / (d · Var(X))` over all training entries (scikit-learn's `gamma='scale'`).
    /// Stand-in for MATLAB's "kernel scale auto", whose subsampling heuristic is not
    /// public: on standardised features it gives `s² = d`, the setting reference.md
    /// measured at about 84 % on the Vulpi protocol.
    Scale,
    /// MATLAB-style kernel scale `s`: `γ = 1/s²` (inputs divided by `s`).
    KernelScale(f64),
    /// RBF width `σ`: `γ = 1/(2σ²)`.
    RbfWidth(f64),
}

impl GammaSpec {
    /// γ for training rows `x` (`n × d`, row-major `f64`).
    pub fn resolve(&self, x: &[f64], d: usize) -> f64 {
        match *self {
            GammaSpec::Value(g) => g,
            GammaSpec::KernelScale(s) => 1.0 / (s * s),
            GammaSpec::RbfWidth(s) => 1.0 / (2.0 * s * s),
            GammaSpec::Scale => {
                let n = x.len().max(1) as f64;
                let mean = x.iter().sum::<f64>() / n;
                let var = x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
                if var > 0.0 {
                    1.0 / (d as f64 * var)
                } else {
                    1.0
                }
            }
        }
    }
}

/// A resolved kernel: family plus numeric parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Kernel {
    /// Family (and degree).
    pub kind: KernelKind,
    /// γ (unused by the linear kernel).
    pub gamma: f64,
    /// Additive constant of the polynomial kernel.
    pub coef0: f64,
}

/// `b^e` by repeated squaring (inlined; `powi` is an out-of-line call).
#[inline(always)]
fn ipow(mut b: f64, mut e: u32) -> f64 {
    let mut r = 1.0;
    while e > 0 {
        if e & 1 == 1 {
            r *= b;
        }
        b *= b;
        e >>= 1;
    }
    r
}

#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    // Four accumulators let the compiler vectorise without reassociation flags.
    let mut s = [0.0f64; 4];
    let (ca, ra) = a.split_at(a.len() / 4 * 4);
    let (cb, rb) = b.split_at(ca.len());
    for (x, y) in ca.chunks_exact(4).zip(cb.chunks_exact(4)) {
        s[0] += x[0] * y[0];
        s[1] += x[1] * y[1];
        s[2] += x[2] * y[2];
        s[3] += x[3] * y[3];
    }
    let mut t = (s[0] + s[1]) + (s[2] + s[3]);
    for (x, y) in ra.iter().zip(rb) {
        t += x * y;
    }
    t
}

impl Kernel {
    /// `K(a, b)` from the dot product and squared norms (RBF needs the norms).
    #[inline]
    pub fn from_dot(&self, dot_ab: f64, na: f64, nb: f64) -> f64 {
        match self.kind {
            KernelKind::Linear => dot_ab,
            KernelKind::Polynomial { degree } => ipow(self.gamma * dot_ab + self.coef0, degree),
            KernelKind::Rbf => (-self.gamma * (na + nb - 2.0 * dot_ab).max(0.0)).exp(),
        }
    }

    /// `K(a, b)`.
    pub fn eval(&self, a: &[f64], b: &[f64]) -> f64 {
        match self.kind {
            KernelKind::Rbf => self.from_dot(dot(a, b), dot(a, a), dot(b, b)),
            _ => self.from_dot(dot(a, b), 0.0, 0.0),
        }
    }

    /// Full `n × n` Gram matrix of the rows of `x` (`n × d`), from one `X Xᵀ` product
    /// through faer's GEMM (which dispatches to the CPU's widest SIMD at run time) written
    /// straight into the output, then the kernel function applied in place by a loop
    /// specialised per kernel (so it vectorises). Sequential: callers parallelise over
    /// problems.
    pub fn gram(&self, x: &[f64], d: usize) -> Vec<f64> {
        let n = x.len() / d.max(1);
        let mut out = vec![0.0f64; n * n];
        if n == 0 {
            return out;
        }
        // X is row-major n × d, i.e. column-major d × n: Xᵀ as a faer view, no copy.
        let xt = faer::MatRef::from_column_major_slice(x, d, n);
        let g = faer::MatMut::from_column_major_slice_mut(&mut out, n, n);
        faer::linalg::matmul::matmul(
            g,
            faer::Accum::Replace,
            xt.transpose(),
            xt,
            1.0,
            faer::Par::Seq,
        );
        // G is symmetric, so its column-major storage is also row-major.
        let (gamma, coef0) = (self.gamma, self.coef0);
        match self.kind {
            KernelKind::Linear => {}
            KernelKind::Polynomial { degree } => match degree {
                1 => out.iter_mut().for_each(|v| *v = gamma * *v + coef0),
                2 => out
                    .iter_mut()
                    .for_each(|v| *v = (gamma * *v + coef0) * (gamma * *v + coef0)),
                3 => out.iter_mut().for_each(|v| {
                    let t = gamma * *v + coef0;
                    *v = t * t * t
                }),
                4 => out.iter_mut().for_each(|v| {
                    let t = gamma * *v + coef0;
                    let t2 = t * t;
                    *v = t2 * t2
                }),
                _ => out
                    .iter_mut()
                    .for_each(|v| *v = ipow(gamma * *v + coef0, degree)),
            },
            KernelKind::Rbf => {
                let norms: Vec<f64> = (0..n).map(|i| out[i * n + i]).collect();
                for (row, &ni) in out.chunks_exact_mut(n).zip(&norms) {
                    for (v, &nj) in row.iter_mut().zip(&norms) {
                        *v = (-gamma * (ni + nj - 2.0 * *v).max(0.0)).exp();
                    }
                }
            }
        }
        out
    }

    /// Row-by-row Gram (parallel over rows, plain dot products); the reference that
    /// [`Kernel::gram`] is tested against.
    pub fn gram_rows(&self, x: &[f64], d: usize) -> Vec<f64> {
        let n = x.len() / d.max(1);
        let norms: Vec<f64> = x.chunks_exact(d).map(|r| dot(r, r)).collect();
        let mut g = vec![0.0f64; n * n];
        g.par_chunks_mut(n.max(1)).enumerate().for_each(|(i, row)| {
            let xi = &x[i * d..(i + 1) * d];
            for (j, (out, xj)) in row.iter_mut().zip(x.chunks_exact(d)).enumerate() {
                *out = self.from_dot(dot(xi, xj), norms[i], norms[j]);
            }
        });
        g
    }
}
