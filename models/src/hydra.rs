//! The Hydra transform (Dempster, Schmidt & Webb 2023, "HYDRA: competing convolutional
//! kernels for fast and accurate time series classification", Data Mining and Knowledge
//! Discovery 37, §3, Algorithm 1), as aeon 1.6's `HydraTransformer` (`_HydraInternal`)
//! computes it: `g` groups of `k` random kernels of length 9 per dilation
//! (`2^0 … 2^⌊log2((T − 1) / 8)⌋`), weights drawn standard normal, centred and scaled to
//! unit L1 norm; half the groups read the series, half its first difference
//! (`divisor = min(2, g)`); in a multivariate series each group reads the sum of
//! `clip(C / 2, 2, max_num_channels)` channels drawn with replacement. At every time
//! point the kernels of a group compete: the one with the largest output adds that
//! output to its "soft" count, the one with the smallest adds 1 to its "hard" count
//! (Algorithm 1's `argmax` / `argmin` counting). Features per dilation and
//! representation: `h · k` soft counts then `h · k` hard counts (`h = g / divisor`).
//!
//! aeon draws the weights and channels with torch's generator, which is not reproduced:
//! [`Parameters::draw`] uses the models' SplitMix64 with the same distributions, and
//! `tests/testsuite/golden/mr_hydra.rs` feeds aeon's weights and channels in
//! ([`Parameters::from_parts`]). [`SparseScaler`] is aeon's `_SparseScaler`, the
//! scaling its classifiers put after the transform.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{ModelError, Result};
use crate::matrix::FeatureMatrix;
use crate::rng::SplitMix64;

/// Kernel length.
pub const KERNEL_LEN: usize = 9;

/// A drawn Hydra transform (its only parameters: Hydra fits nothing to the data).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Parameters {
    /// Samples per channel of every series.
    pub n_timepoints: usize,
    /// Channels of every series.
    pub n_channels: usize,
    /// Kernels per group (`k`).
    pub n_kernels: usize,
    /// Groups per dilation and representation (`h = g / divisor`).
    pub n_groups_per: usize,
    /// Representations: 2 (series and difference), or 1 when `g = 1`.
    pub divisor: usize,
    /// Dilations, `2^0 … 2^⌊log2((T − 1) / 8)⌋`.
    pub dilations: Vec<usize>,
    /// Weights `[dilation][representation][group · k + kernel][9]`, flattened.
    pub weights: Vec<f32>,
    /// Channels summed per group (`clip(C / 2, 2, max_num_channels)`).
    pub channels_per_group: usize,
    /// Channels `[dilation][representation][group][channels_per_group]`, flattened (read
    /// only when `C > 1`).
    pub channels: Vec<usize>,
}

/// aeon's dilations for series of `n_timepoints` (≥ 9).
pub fn dilations(n_timepoints: usize) -> Result<Vec<usize>> {
    if n_timepoints < KERNEL_LEN {
        return Err(ModelError::input(format!(
            "Hydra needs series of at least {KERNEL_LEN} time points, got {n_timepoints}"
        )));
    }
    let max_exponent = ((n_timepoints - 1) as f64 / (KERNEL_LEN - 1) as f64).log2();
    Ok((0..=max_exponent as u32).map(|e| 1usize << e).collect())
}

impl Parameters {
    /// Draws a transform for series of `n_channels × n_timepoints`: `n_groups` groups of
    /// `n_kernels` kernels per dilation (aeon's `k`, `g`), channels per group capped at
    /// `max_num_channels`.
    pub fn draw(
        n_timepoints: usize,
        n_channels: usize,
        n_kernels: usize,
        n_groups: usize,
        max_num_channels: usize,
        rng: &mut SplitMix64,
    ) -> Result<Parameters> {
        let dilations = dilations(n_timepoints)?;
        let (divisor, per) = shape_of(n_kernels, n_groups, n_channels)?;
        let cpg = (n_channels / 2).clamp(2, max_num_channels.max(2));
        let rows = dilations.len() * divisor * per * n_kernels;
        let mut weights = Vec::with_capacity(rows * KERNEL_LEN);
        for _ in 0..rows {
            let w: Vec<f64> = (0..KERNEL_LEN).map(|_| rng.normal()).collect();
            let mean = w.iter().sum::<f64>() / KERNEL_LEN as f64;
            let l1: f64 = w.iter().map(|v| (v - mean).abs()).sum();
            weights.extend(w.iter().map(|v| ((v - mean) / l1) as f32));
        }
        let n_idx = dilations.len() * divisor * per * cpg;
        let channels = (0..n_idx).map(|_| rng.below(n_channels)).collect();
        Parameters::from_parts(
            n_timepoints,
            n_channels,
            n_kernels,
            n_groups,
            weights,
            cpg,
            channels,
        )
    }

    /// A transform from its parts, e.g. those of an aeon `HydraTransformer` (`W`
    /// flattened, `idx` concatenated over dilations); checks that they fit together.
    pub fn from_parts(
        n_timepoints: usize,
        n_channels: usize,
        n_kernels: usize,
        n_groups: usize,
        weights: Vec<f32>,
        channels_per_group: usize,
        channels: Vec<usize>,
    ) -> Result<Parameters> {
        let dilations = dilations(n_timepoints)?;
        let (divisor, per) = shape_of(n_kernels, n_groups, n_channels)?;
        let groups = dilations.len() * divisor * per;
        let bad = |what, got: usize, want: usize| {
            let allowed = format!("{want} values (dilations × representations × groups)");
            Err(ModelError::parameter("Hydra", what, got, allowed))
        };
        if weights.len() != groups * n_kernels * KERNEL_LEN {
            return bad("weights", weights.len(), groups * n_kernels * KERNEL_LEN);
        }
        if channels.len() != groups * channels_per_group
            || channels.iter().any(|&c| c >= n_channels)
        {
            return bad("channels", channels.len(), groups * channels_per_group);
        }
        Ok(Parameters {
            n_timepoints,
            n_channels,
            n_kernels,
            n_groups_per: per,
            divisor,
            dilations,
            weights,
            channels_per_group,
            channels,
        })
    }

    /// Output features: soft and hard counts of every kernel, per dilation and
    /// representation.
    pub fn n_features(&self) -> usize {
        self.dilations.len() * self.divisor * 2 * self.n_groups_per * self.n_kernels
    }

    /// Features of every series in `series` (channel-major `C × T` each, back to back):
    /// `n × n_features`, row-major, in parallel over series.
    pub fn transform(&self, series: &[f32]) -> Result<Vec<f32>> {
        let len = self.n_channels * self.n_timepoints;
        if len == 0 || !series.len().is_multiple_of(len) {
            return Err(ModelError::FeatureLength {
                expected: len,
                got: series.len(),
            });
        }
        let nf = self.n_features();
        let mut out = vec![0.0f32; series.len() / len * nf];
        out.par_chunks_mut(nf.max(1))
            .zip(series.par_chunks(len))
            .for_each_init(
                || Scratch::new(self),
                |s, (row, x)| self.transform_one(x, s, row),
            );
        Ok(out)
    }

    /// Features of one series into `out`.
    fn transform_one(&self, x: &[f32], s: &mut Scratch, out: &mut [f32]) {
        let (t, c, k, h) = (
            self.n_timepoints,
            self.n_channels,
            self.n_kernels,
            self.n_groups_per,
        );
        let diff = crate::multirocket::difference(x, c, t);
        let block = h * k;
        let mut o = 0;
        for (di, &d) in self.dilations.iter().enumerate() {
            for r in 0..self.divisor {
                let (src, l) = if r == 0 { (x, t) } else { (&diff[..], t - 1) };
                let (soft, hard) = out[o..o + 2 * block].split_at_mut(block);
                soft.fill(0.0);
                hard.fill(0.0);
                for g in 0..h {
                    let cell = (di * self.divisor + r) * h + g;
                    let input = &mut s.input[..l];
                    if c == 1 {
                        input.copy_from_slice(&src[..l]);
                    } else {
                        input.fill(0.0);
                        let cpg = self.channels_per_group;
                        for &ch in &self.channels[cell * cpg..(cell + 1) * cpg] {
                            input
                                .iter_mut()
                                .zip(&src[ch * l..(ch + 1) * l])
                                .for_each(|(a, v)| *a += v);
                        }
                    }
                    let w = &self.weights[cell * k * KERNEL_LEN..(cell + 1) * k * KERNEL_LEN];
                    convolve(input, w, d, &mut s.z[..k * l]);
                    compete(
                        &s.z[..k * l],
                        l,
                        &mut soft[g * k..(g + 1) * k],
                        &mut hard[g * k..(g + 1) * k],
                    );
                }
                o += 2 * block;
            }
        }
    }
}

/// (representations, groups per representation) for `k` kernels and `g` groups.
fn shape_of(n_kernels: usize, n_groups: usize, n_channels: usize) -> Result<(usize, usize)> {
    if n_kernels == 0 || n_groups == 0 || n_channels == 0 {
        let allowed = "n_kernels, n_groups and the series' channels all ≥ 1";
        return Err(ModelError::parameter(
            "Hydra",
            "n_kernels, n_groups",
            (n_kernels, n_groups),
            allowed,
        ));
    }
    let divisor = n_groups.min(2);
    Ok((divisor, n_groups / divisor))
}

/// Per-thread buffers.
struct Scratch {
    input: Vec<f32>,
    z: Vec<f32>,
}

impl Scratch {
    fn new(p: &Parameters) -> Scratch {
        Scratch {
            input: vec![0.0; p.n_timepoints],
            z: vec![0.0; p.n_kernels * p.n_timepoints],
        }
    }
}

/// The outputs `z[kernel][i] = Σ_j w[kernel][j] · x[i + (j − 4) d]` of `k` kernels
/// (cross-correlation with `4d` zeros at each end, as torch's `conv1d` with padding `4d`).
fn convolve(x: &[f32], w: &[f32], d: usize, z: &mut [f32]) {
    let l = x.len();
    for (zk, wk) in z.chunks_exact_mut(l).zip(w.chunks_exact(KERNEL_LEN)) {
        zk.fill(0.0);
        for (j, &wj) in wk.iter().enumerate() {
            let shift = j as isize - (KERNEL_LEN / 2) as isize;
            let s = shift.unsigned_abs() * d;
            if s >= l {
                continue;
            }
            if shift >= 0 {
                zk[..l - s]
                    .iter_mut()
                    .zip(&x[s..])
                    .for_each(|(a, v)| *a += wj * v);
            } else {
                zk[s..]
                    .iter_mut()
                    .zip(&x[..l - s])
                    .for_each(|(a, v)| *a += wj * v);
            }
        }
    }
}

/// Algorithm 1's competition over `k` outputs of length `l`: at each time point the
/// first largest output adds its value to `soft`, the first smallest adds 1 to `hard`.
fn compete(z: &[f32], l: usize, soft: &mut [f32], hard: &mut [f32]) {
    for i in 0..l {
        let (mut hi, mut lo) = (0, 0);
        for k in 1..soft.len() {
            let v = z[k * l + i];
            if v > z[hi * l + i] {
                hi = k;
            }
            if v < z[lo * l + i] {
                lo = k;
            }
        }
        soft[hi] += z[hi * l + i];
        hard[lo] += 1.0;
    }
}

/// aeon's `_SparseScaler` (mask on, exponent 4): features clamped at 0 and square-rooted,
/// `x' = (√x − μ) · [√x ≠ 0] / (σ + ε)` with μ, σ the training mean and sample standard
/// deviation (torch's `std`, `n − 1`) and `ε = (share of zeros)^4 + 1e-8` per column.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SparseScaler {
    /// Mean of each column's square roots.
    pub mu: Vec<f32>,
    /// Standard deviation + ε of each column.
    pub sigma: Vec<f32>,
}

impl SparseScaler {
    /// Fits on the rows of `x` (at least two).
    pub fn fit(x: &FeatureMatrix) -> Result<SparseScaler> {
        let (n, d) = (x.rows(), x.cols());
        if n < 2 {
            return Err(ModelError::input(format!(
                "Hydra's scaler needs at least 2 training rows, got {n}"
            )));
        }
        let (mut sum, mut zeros) = (vec![0f64; d], vec![0usize; d]);
        for r in x.iter_rows() {
            for ((s, z), &v) in sum.iter_mut().zip(zeros.iter_mut()).zip(r) {
                let v = v.max(0.0).sqrt();
                *s += v as f64;
                *z += usize::from(v == 0.0);
            }
        }
        let mu: Vec<f64> = sum.iter().map(|s| s / n as f64).collect();
        let mut var = vec![0f64; d];
        for r in x.iter_rows() {
            for ((s, m), &v) in var.iter_mut().zip(&mu).zip(r) {
                let e = v.max(0.0).sqrt() as f64 - m;
                *s += e * e;
            }
        }
        let sigma = var
            .iter()
            .zip(&zeros)
            .map(|(v, &z)| {
                ((v / (n - 1) as f64).sqrt() + (z as f64 / n as f64).powi(4) + 1e-8) as f32
            })
            .collect();
        Ok(SparseScaler {
            mu: mu.iter().map(|&m| m as f32).collect(),
            sigma,
        })
    }

    /// Scales one row of features into `out`.
    pub fn transform_row(&self, row: &[f32], out: &mut [f32]) {
        for (((o, &v), m), s) in out.iter_mut().zip(row).zip(&self.mu).zip(&self.sigma) {
            let r = v.max(0.0).sqrt();
            *o = if r != 0.0 { (r - m) / s } else { 0.0 };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dilations_and_feature_count_follow_aeon() {
        assert_eq!(dilations(85).unwrap(), [1, 2, 4, 8]);
        assert_eq!(dilations(9).unwrap(), [1]);
        assert!(dilations(8).is_err());
        let mut rng = SplitMix64::new(1);
        let p = Parameters::draw(85, 10, 8, 64, 8, &mut rng).unwrap();
        assert_eq!(p.n_features(), 4 * 2 * 2 * 32 * 8);
        assert_eq!(p.channels_per_group, 5);
        let w = &p.weights[..9];
        assert!(w.iter().sum::<f32>().abs() < 1e-6);
        assert!((w.iter().map(|v| v.abs()).sum::<f32>() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn competition_counts_every_time_point_once() {
        let mut rng = SplitMix64::new(4);
        let (c, t) = (3, 20);
        let x: Vec<f32> = (0..2 * c * t).map(|_| rng.next_f64() as f32).collect();
        let p = Parameters::draw(t, c, 4, 8, 8, &mut rng).unwrap();
        let f = p.transform(&x).unwrap();
        // Hard counts of each group sum to the representation's length.
        let (k, h) = (4, 4);
        for (di, r) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
            let o = (di * 2 + r) * 2 * h * k + h * k;
            let hard: f32 = f[o..o + k].iter().sum();
            assert_eq!(hard, (t - r) as f32);
        }
        assert_eq!(f.len(), 2 * p.n_features());
    }

    #[test]
    fn sparse_scaler_masks_zeros() {
        let x = FeatureMatrix::new(3, 2, vec![0.0, 4.0, 1.0, 9.0, 4.0, -1.0]).unwrap();
        let s = SparseScaler::fit(&x).unwrap();
        let mut out = [0.0f32; 2];
        s.transform_row(&[0.0, 4.0], &mut out);
        assert_eq!(out[0], 0.0);
        // Column 1: roots 2, 3, 0 → mean 5/3, sd √(7/3), a third zero → ε = 1/81 + 1e-8.
        let want = (2.0 - 5.0 / 3.0) / ((7.0f64 / 3.0).sqrt() + 1.0 / 81.0 + 1e-8);
        assert!((out[1] as f64 - want).abs() < 1e-6, "{out:?}");
    }
}
