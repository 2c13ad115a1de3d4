//! SVM kernels and Gram matrices.
//!
//! - linear `x·y`;
//! - polynomial `(γ·x·y + coef0)^degree`: with `γ = 1/s²` and `coef0 = 1` this is MATLAB's
//!   inhomogeneous polynomial kernel `(1 + x·y/s²)^q` used by paper 001's original code
//!   (`coef0 = 0`, scikit-learn's default, costs about 13 points);
//! - RBF `exp(−γ‖x − y‖²)`; paper 000's "width 7" is `σ = 7`, `γ = 1/(2σ²)`.
//!
//! [`matlab_auto_scale`] is MATLAB's `'KernelScale','auto'` heuristic for a binary
//! classification problem (see the [module docs](super) for the source and the steps).

use crate::rng::SplitMix64;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Seed of the subsampling in [`GammaSpec::MatlabAuto`] used by `svm-paper001`; binary
/// machine `k` (in `Svm::machines` order) draws from `SplitMix64::new(seed + k)`.
pub const MATLAB_AUTO_SEED: u64 = 1;

/// Rows drawn per class by [`matlab_auto_scale`] (MATLAB's `M = 100`).
pub const MATLAB_AUTO_SAMPLE: usize = 100;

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
    /// public: on standardised features it gives `s² = d`, which scores about 84 % on the
    /// Vulpi protocol.
    Scale,
    /// MATLAB-style kernel scale `s`: `γ = 1/s²` (inputs divided by `s`).
    KernelScale(f64),
    /// RBF width `σ`: `γ = 1/(2σ²)`.
    RbfWidth(f64),
    /// MATLAB's `'KernelScale','auto'`: per binary machine, `γ = 1/s²` with `s` from
    /// [`matlab_auto_scale`] on that machine's (standardised) training rows, the
    /// subsampling driven by `SplitMix64::new(seed + k)` for machine `k`
    /// ([`MATLAB_AUTO_SEED`] in `svm-paper001`). Needs the binary labels, so it is
    /// resolved per machine ([`GammaSpec::resolve_binary`]), never globally.
    MatlabAuto {
        /// Base seed of the per-machine subsampling.
        seed: u64,
    },
}

impl GammaSpec {
    /// Whether γ depends on the binary labels (so each machine gets its own γ).
    pub fn needs_labels(&self) -> bool {
        matches!(self, GammaSpec::MatlabAuto { .. })
    }

    /// γ for training rows `x` (`n × d`, row-major `f64`); `None` for rules that need the
    /// binary labels ([`GammaSpec::needs_labels`]).
    pub fn resolve(&self, x: &[f64], d: usize) -> Option<f64> {
        Some(match *self {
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
            GammaSpec::MatlabAuto { .. } => return None,
        })
    }

    /// γ for binary machine number `machine` trained on rows `x` (`n × d`) with signs
    /// `y` (`+1` positive class, `−1` negative): [`GammaSpec::resolve`], or for
    /// [`GammaSpec::MatlabAuto`] `1/s²` with `s` from [`matlab_auto_scale`].
    pub fn resolve_binary(&self, x: &[f64], d: usize, y: &[i8], machine: usize) -> f64 {
        match *self {
            GammaSpec::MatlabAuto { seed } => {
                let mut rng = SplitMix64::new(seed.wrapping_add(machine as u64));
                let s = matlab_auto_scale(x, d, y, &mut rng);
                1.0 / (s * s)
            }
            GammaSpec::Value(_)
            | GammaSpec::Scale
            | GammaSpec::KernelScale(_)
            | GammaSpec::RbfWidth(_) => self.resolve(x, d).expect("label-free gamma rule"),
        }
    }
}

/// `m` of `0..n` drawn uniformly without replacement (partial Fisher–Yates), in draw order.
fn sample_without_replacement(n: usize, m: usize, rng: &mut SplitMix64) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..n).collect();
    for i in 0..m.min(n) {
        let j = i + rng.below(n - i);
        idx.swap(i, j);
    }
    idx.truncate(m.min(n));
    idx
}

/// MATLAB's kernel-scale heuristic (`'KernelScale','auto'`) for a binary classification
/// problem on rows `x` (`n × d`, row-major, already standardised when the SVM
/// standardises) with signs `y` (`+1` / `−1`):
///
/// 1. draw without replacement up to [`MATLAB_AUTO_SAMPLE`] rows of the negative class,
///    then up to as many of the positive class (`rng`);
/// 2. Euclidean distances between every sampled positive and every sampled negative row,
///    zero distances counted as `+∞`;
/// 3. `s` = median over the sampled positive rows of their minimum distance (mean of the
///    two middle values for an even count); `s = 1` when that median is infinite;
/// 4. `s ← s · (√((m₋/N₋)·(m₊/N₊)))^(1/d)`, with `m` the sample and `N` the class sizes.
///
/// Returns `s` (the kernel then sees `x/s`, i.e. `γ = 1/s²`). Each class must have a row.
pub fn matlab_auto_scale(x: &[f64], d: usize, y: &[i8], rng: &mut SplitMix64) -> f64 {
    let rows_of = |sign: i8| -> Vec<usize> {
        y.iter()
            .enumerate()
            .filter(|(_, &v)| v == sign)
            .map(|(i, _)| i)
            .collect()
    };
    let (neg, pos) = (rows_of(-1), rows_of(1));
    let (n_neg, n_pos) = (neg.len(), pos.len());
    let neg_s: Vec<usize> = sample_without_replacement(n_neg, MATLAB_AUTO_SAMPLE, rng)
        .into_iter()
        .map(|k| neg[k])
        .collect();
    let pos_s: Vec<usize> = sample_without_replacement(n_pos, MATLAB_AUTO_SAMPLE, rng)
        .into_iter()
        .map(|k| pos[k])
        .collect();
    let row = |i: usize| &x[i * d..(i + 1) * d];
    let mut minima: Vec<f64> = pos_s
        .iter()
        .map(|&p| {
            neg_s
                .iter()
                .map(|&q| {
                    // Direct differences, so identical rows give exactly 0.
                    let d2: f64 = row(p)
                        .iter()
                        .zip(row(q))
                        .map(|(a, b)| (a - b) * (a - b))
                        .sum();
                    if d2 > 0.0 {
                        d2.sqrt()
                    } else {
                        f64::INFINITY
                    }
                })
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    minima.sort_by(f64::total_cmp);
    let k = minima.len();
    let mut s = if k == 0 {
        f64::INFINITY
    } else if k % 2 == 1 {
        minima[k / 2]
    } else {
        0.5 * (minima[k / 2 - 1] + minima[k / 2])
    };
    if !s.is_finite() {
        s = 1.0;
    }
    let frac =
        (neg_s.len() as f64 / n_neg.max(1) as f64) * (pos_s.len() as f64 / n_pos.max(1) as f64);
    s * frac.sqrt().powf(1.0 / d.max(1) as f64)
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
            KernelKind::Linear | KernelKind::Polynomial { .. } => {
                self.from_dot(dot(a, b), 0.0, 0.0)
            }
        }
    }

    /// Full `n × n` Gram matrix of the rows of `x` (`n × d`), from one `X Xᵀ` product
    /// through faer's GEMM (which dispatches to the CPU's widest SIMD at run time) written
    /// straight into the output, then the kernel function applied in place by a loop
    /// specialised per kernel (so it vectorises). Sequential: callers parallelise over
    /// problems.
    pub fn gram(&self, x: &[f64], d: usize) -> Vec<f64> {
        let n = x.len() / d.max(1);
        let mut out = dot_rows(x, d, 0..n);
        let norms: Vec<f64> = (0..n).map(|i| out[i * n + i]).collect();
        self.apply(&mut out, &norms, &norms);
        out
    }

    /// Applies the kernel in place to `out`, a block of dot products (rows × `col_norms.len()`,
    /// row-major) whose rows have squared norms `row_norms` and columns `col_norms` (used by
    /// the RBF kernel only). The one place the kernel function meets a Gram block, so the
    /// whole Gram ([`Kernel::gram`]) and its row tiles ([`super::smo`]'s cache) agree bit
    /// for bit.
    pub(crate) fn apply(&self, out: &mut [f64], row_norms: &[f64], col_norms: &[f64]) {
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
                let n = col_norms.len().max(1);
                for (row, &ni) in out.chunks_exact_mut(n).zip(row_norms) {
                    for (v, &nj) in row.iter_mut().zip(col_norms) {
                        *v = (-gamma * (ni + nj - 2.0 * *v).max(0.0)).exp();
                    }
                }
            }
        }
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

/// Dot products of the rows `rows` of `x` (`n × d`, row-major) with every row of `x`:
/// a `rows.len() × n` row-major block, by one faer GEMM.
///
/// faer gives each element the same bits whatever the number of rows in the block, as long
/// as the block has at least [`MIN_TILE_ROWS`] rows or is the whole matrix (with fewer
/// rows it takes a matrix-vector path that sums in another order; measured on faer
/// 0.24.4 for n up to 4,100 and d up to 600, and kept by the unit test
/// `tiles_equal_the_whole_gram`). That is what lets a tiled kernel cache reproduce the
/// whole Gram exactly.
pub(crate) fn dot_rows(x: &[f64], d: usize, rows: std::ops::Range<usize>) -> Vec<f64> {
    let n = x.len() / d.max(1);
    let mut out = vec![0.0f64; rows.len() * n];
    dot_rows_into(x, d, rows, &mut out);
    out
}

/// [`dot_rows`] written into `out` (`rows.len() × n`, overwritten): the kernel cache fills
/// its slab's slots with it, so a cache is one allocation however often it is refilled.
pub(crate) fn dot_rows_into(x: &[f64], d: usize, rows: std::ops::Range<usize>, out: &mut [f64]) {
    let n = x.len() / d.max(1);
    let b = rows.len();
    debug_assert_eq!(out.len(), b * n);
    // Exactly what a fresh block would hold before the product, whatever a refilled slot
    // held before.
    out.fill(0.0);
    if b == 0 || n == 0 {
        return;
    }
    // X is row-major n × d, i.e. column-major d × n: Xᵀ as a faer view, no copy; the
    // output, row-major b × n, is column-major n × b = X · X_rowsᵀ.
    let xt = faer::MatRef::from_column_major_slice(x, d, n);
    let xb = faer::MatRef::from_column_major_slice(&x[rows.start * d..rows.end * d], d, b);
    let g = faer::MatMut::from_column_major_slice_mut(out, n, b);
    faer::linalg::matmul::matmul(
        g,
        faer::Accum::Replace,
        xt.transpose(),
        xb,
        1.0,
        faer::Par::Seq,
    );
}

/// The fewest rows a Gram tile may have and still equal the whole Gram's rows bit for bit
/// (see [`dot_rows`]).
pub(crate) const MIN_TILE_ROWS: usize = 4;

/// Every kernel family, the polynomial one of `degree` (tests run each).
#[cfg(test)]
pub(crate) fn every_kind(degree: u32) -> [KernelKind; 3] {
    [
        KernelKind::Linear,
        KernelKind::Polynomial { degree },
        KernelKind::Rbf,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testdata::blobs;

    /// The tiled kernel cache relies on this: a block of at least `MIN_TILE_ROWS` rows
    /// from `dot_rows`, with the kernel applied by `apply`, equals those rows of `gram`
    /// bit for bit (sizes around faer's blocking and off the tile grid).
    #[test]
    fn tiles_equal_the_whole_gram() {
        let mut rng = SplitMix64::new(5);
        for (n, d) in [(5, 3), (17, 13), (70, 40), (257, 77), (600, 9)] {
            let x: Vec<f64> = (0..n * d).map(|_| rng.next_f64() * 4.0 - 2.0).collect();
            for kind in every_kind(4) {
                let k = Kernel {
                    kind,
                    gamma: 0.3,
                    coef0: 1.0,
                };
                let whole = k.gram(&x, d);
                let full = dot_rows(&x, d, 0..n);
                let norms: Vec<f64> = (0..n).map(|i| full[i * n + i]).collect();
                for tile in [MIN_TILE_ROWS, 16, 33] {
                    let mut a = 0;
                    while a < n {
                        let b = if n - a < 2 * tile { n } else { a + tile };
                        let mut rows = dot_rows(&x, d, a..b);
                        k.apply(&mut rows, &norms[a..b], &norms);
                        let want = &whole[a * n..b * n];
                        assert!(
                            rows.iter()
                                .zip(want)
                                .all(|(u, v)| u.to_bits() == v.to_bits()),
                            "n {n} d {d} {kind:?} tile {tile} rows {a}..{b}"
                        );
                        a = b;
                    }
                }
            }
        }
    }

    #[test]
    fn gemm_gram_equals_row_by_row_gram() {
        let (x, _) = blobs(2, 5, 13, 2.0, 4);
        let z: Vec<f64> = x.as_slice().iter().map(|&v| v as f64).collect();
        for kind in every_kind(4) {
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

    fn m(rows: usize, cols: usize, v: &[f64]) -> Vec<f64> {
        assert_eq!(v.len(), rows * cols);
        v.to_vec()
    }

    #[test]
    fn matlab_auto_scale_on_hand_checkable_examples() {
        let mut rng = SplitMix64::new(7);
        // 1-D, 3 vs 3 (all rows sampled, factor 1). Positive 2 is at 1, 0 (→ ∞), 2 from
        // the negatives (min 1), positive 5 at min 3, positive 10 at min 8: median 3.
        let x = m(6, 1, &[0.0, 1.0, 2.0, 2.0, 5.0, 10.0]);
        let y = [-1, -1, -1, 1, 1, 1];
        assert_eq!(matlab_auto_scale(&x, 1, &y, &mut rng), 3.0);
        // Even count: median of {1, 3, 8, 9} = 5.5 (positive 11 added, min 9).
        let x = m(7, 1, &[0.0, 1.0, 2.0, 2.0, 5.0, 10.0, 11.0]);
        let y = [-1, -1, -1, 1, 1, 1, 1];
        assert_eq!(matlab_auto_scale(&x, 1, &y, &mut rng), 5.5);
        // 2-D, 150 identical negatives at the origin (100 sampled), positives at distances
        // 5, 10 and 0 (→ ∞): median 10, times (√(100/150 · 3/3))^(1/2).
        let mut v = vec![0.0; 300];
        v.extend_from_slice(&[3.0, 4.0, 6.0, 8.0, 0.0, 0.0]);
        let mut y = vec![-1i8; 150];
        y.extend_from_slice(&[1, 1, 1]);
        let s = matlab_auto_scale(&v, 2, &y, &mut rng);
        let want = 10.0 * (100.0f64 / 150.0).sqrt().powf(0.5);
        assert!((s - want).abs() < 1e-12, "{s} vs {want}");
        // Every distance zero: median ∞ → s = 1.
        let x = m(2, 2, &[1.0, 1.0, 1.0, 1.0]);
        assert_eq!(matlab_auto_scale(&x, 2, &[-1, 1], &mut rng), 1.0);
    }

    #[test]
    fn matlab_auto_subsample_is_seeded_and_takes_m_rows_per_class() {
        // 1-D: negatives 0..300, positives 1000 + 0..200; the sampled positives' nearest
        // sampled negative depends on the draw, so the seed matters and is reproducible.
        let mut x: Vec<f64> = (0..300).map(|i| i as f64).collect();
        x.extend((0..200).map(|i| 1000.0 + i as f64));
        let mut y = vec![-1i8; 300];
        y.extend(vec![1i8; 200]);
        let s = |seed| matlab_auto_scale(&x, 1, &y, &mut SplitMix64::new(seed));
        assert_eq!(s(1), s(1));
        assert_ne!(s(1), s(2));
        // Every positive's nearest sampled negative is the largest sampled negative
        // (≤ 299), so before the factor √(100/300 · 100/200) the scale is the median
        // sampled positive (≈ 1100) minus that: 700 < · < 1000.
        let f = (100.0f64 / 300.0 * 100.0 / 200.0).sqrt();
        let base = s(1) / f;
        assert!(base > 700.0 && base < 1000.0, "{base}");
    }
}
