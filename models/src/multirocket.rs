//! The MultiRocket transform (Tan, Dempster, Bergmeir & Webb 2022, "MultiRocket: multiple
//! pooling operators and transformations for fast and effective time series
//! classification", Data Mining and Knowledge Discovery 36, §3.2–3.3): MiniRocket's 84
//! kernels, dilations, channel combinations and quantile biases
//! ([`crate::minirocket::kernels`], the convolution of [`crate::minirocket::transform`]:
//! one home) applied to the series and to its first difference, each output pooled by
//! four operators per bias `b`, as aeon 1.6's `MultiRocket` computes them
//! (`_transform_multi`):
//!
//! - PPV, the proportion of positive values of `z − b` (Eq. 1);
//! - LSPV, the longest stretch of positive values (Eq. 3), in aeon's form: the largest gap
//!   between consecutive indices of `{0} ∪ {j : z_j < b} ∪ {n − 1}`;
//! - MPV, the mean of positive values (Eq. 2), in aeon's form: the mean of `z_j + b` over
//!   `z_j > b` (0 when none);
//! - MIPV, the mean of the indices of positive values (Eq. 4; −1 when none).
//!
//! Rows are `[PPV, LSPV, MPV, MIPV]` blocks of the series' features, then the same of the
//! difference's. aeon's defaults: `n_kernels = 6250` (74 features per kernel, 6,216 per
//! representation and operator: 49,728 in all), at most 32 dilations per kernel. As in
//! aeon, the difference's biases are fitted with channel combinations drawn for it, and
//! its transform then reads the series' combinations (`_transform_multi` takes
//! `n_channels_per_combination` and `channel_indices` from the first parameter set for
//! both); [`Parameters::from_aeon`] keeps that. Its transform of the difference also
//! sizes the four look-back positions by the series' length `T`, not `T − 1`: they reach
//! `(4 − k)d − 1` samples back (its bias fit reaches `(4 − k)d`); kept too.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{ModelError, Result};
use crate::minirocket::kernels;
use crate::minirocket::transform::{self, combinations, for_each_output, n_series, Scratch};
use crate::rng::SplitMix64;

/// Pooling operators per bias (PPV, LSPV, MPV, MIPV).
pub const N_POOLING: usize = 4;

/// A fitted MultiRocket transform: the series' parameters and the difference's.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Parameters {
    /// Kernels, dilations, channel combinations and biases of the series.
    pub base: kernels::Parameters,
    /// The same for the first difference (`T − 1` samples), with the series'
    /// channel combinations (module docs).
    pub diff: kernels::Parameters,
}

/// First difference of every series (channel-major `C × T` each, `T ≥ 1`): `C × (T − 1)`
/// each (MultiRocket's and Hydra's second representation).
pub fn difference(series: &[f32], n_channels: usize, n_timepoints: usize) -> Vec<f32> {
    let mut out = Vec::with_capacity(series.len() / n_timepoints.max(1) * (n_timepoints - 1));
    for ch in series.chunks_exact(n_timepoints) {
        out.extend(ch.windows(2).map(|w| w[1] - w[0]));
    }
    debug_assert_eq!(out.len() % n_channels.max(1), 0);
    out
}

impl Parameters {
    /// Draws and fits the transform on `series` (channel-major `C × T` each, `T ≥ 10`):
    /// channel combinations and biases of the series, then of its first difference, from
    /// `rng` (aeon's `_fit`); `n_kernels` as aeon's (features per kernel `n_kernels / 84`).
    pub fn fit(
        series: &[f32],
        n_timepoints: usize,
        n_channels: usize,
        n_kernels: usize,
        max_dilations: usize,
        rng: &mut SplitMix64,
    ) -> Result<Parameters> {
        if n_timepoints <= kernels::KERNEL_LEN {
            return Err(ModelError::input(format!(
                "MultiRocket needs series of at least {} time points (its difference at least {}), got {n_timepoints}",
                kernels::KERNEL_LEN + 1,
                kernels::KERNEL_LEN
            )));
        }
        let draw = |t, rng: &mut SplitMix64| {
            kernels::Parameters::draw(t, n_channels, n_kernels, max_dilations, rng)
        };
        let mut base = draw(n_timepoints, rng)?;
        transform::fit_biases(&mut base, series, rng)?;
        let mut diff = draw(n_timepoints - 1, rng)?;
        let d = difference(series, n_channels, n_timepoints);
        transform::fit_biases(&mut diff, &d, rng)?;
        Parameters::from_aeon(base, diff)
    }

    /// The transform from aeon's two fitted parameter sets (`parameter`, `parameter1`):
    /// the difference keeps its dilations and biases and takes the series' channel
    /// combinations (module docs). Errors when the difference has more combinations than
    /// the series (aeon would read past its arrays).
    pub fn from_aeon(
        base: kernels::Parameters,
        diff_fitted: kernels::Parameters,
    ) -> Result<Parameters> {
        let n = diff_fitted.n_combinations();
        if n > base.n_combinations() || base.biases.len() != base.n_features() {
            let allowed = format!(
                "fitted biases and at most {} combinations (the series')",
                base.n_combinations()
            );
            return Err(ModelError::parameter("MultiRocket", "diff", n, allowed));
        }
        let per = base.channels_per_combination[..n].to_vec();
        let used: usize = per.iter().sum();
        let diff = kernels::Parameters::from_parts(
            diff_fitted.n_timepoints,
            diff_fitted.n_channels,
            diff_fitted.dilations,
            diff_fitted.features_per_dilation,
            per,
            base.channel_indices[..used].to_vec(),
            diff_fitted.biases,
        )?;
        Ok(Parameters { base, diff })
    }

    /// Output features: four operators over both representations' features.
    pub fn n_features(&self) -> usize {
        N_POOLING * (self.base.n_features() + self.diff.n_features())
    }

    /// Features of every series in `series` (channel-major `C × T` each, back to back):
    /// `n × n_features`, row-major, in parallel over series.
    pub fn transform(&self, series: &[f32]) -> Result<Vec<f32>> {
        let (b, d) = (&self.base, &self.diff);
        let n = n_series(b, series)?;
        if b.biases.len() != b.n_features() || d.biases.len() != d.n_features() {
            return Err(ModelError::NotFitted);
        }
        let (cb, cd) = (combinations(b), combinations(d));
        let (len, width, split) = (
            b.n_channels * b.n_timepoints,
            self.n_features(),
            N_POOLING * b.n_features(),
        );
        let mut out = vec![0.0f32; n * width];
        out.par_chunks_mut(width.max(1))
            .zip(series.par_chunks(len))
            .for_each_init(
                || (Scratch::new(b), Scratch::with_short_look_back(d, 1)),
                |(sb, sd), (row, x)| {
                    let (rb, rd) = row.split_at_mut(split);
                    let nf = b.n_features();
                    for_each_output(b, &cb, x, sb, |z, first, bi| pool(z, first, bi, nf, rb));
                    let dx = difference(x, b.n_channels, b.n_timepoints);
                    let nf = d.n_features();
                    for_each_output(d, &cd, &dx, sd, |z, first, bi| pool(z, first, bi, nf, rd));
                },
            );
        Ok(out)
    }
}

/// The four operators of output `z` at each of `biases` (features `first..`), written to
/// `out[first + i + k · nf]` for operator `k` (aeon's loop, its arithmetic: counts and
/// index sums exact, the MPV sum of `float32` terms in `float64`).
fn pool(z: &[f32], first: usize, biases: &[f32], nf: usize, out: &mut [f32]) {
    let len = z.len();
    for (i, &b) in biases.iter().enumerate() {
        let (mut ppv, mut last, mut stretch, mut index_sum, mut sum) = (0usize, 0, 0, 0usize, 0f64);
        for (j, &v) in z.iter().enumerate() {
            if v > b {
                ppv += 1;
                index_sum += j;
                sum += (v + b) as f64;
            } else if v < b {
                stretch = stretch.max(j - last);
                last = j;
            }
        }
        stretch = stretch.max(len - 1 - last);
        let f = first + i;
        out[f] = (ppv as f64 / len as f64) as f32;
        out[f + nf] = stretch as f32;
        (out[f + 2 * nf], out[f + 3 * nf]) = if ppv > 0 {
            (
                (sum / ppv as f64) as f32,
                (index_sum as f64 / ppv as f64) as f32,
            )
        } else {
            (0.0, -1.0)
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pooling_operators_follow_aeon() {
        // z − b: + − + + − (b = 1): PPV 3/5, MPV mean of z + b over the positives, MIPV
        // mean of 0, 2, 3, LSPV: gaps of {0, 1, 4, 4} → 3.
        let z = [3.0f32, 0.0, 2.0, 4.0, -1.0];
        let mut out = [0.0f32; 4];
        pool(&z, 0, &[1.0], 1, &mut out);
        assert_eq!(out, [0.6, 3.0, (4.0 + 3.0 + 5.0) / 3.0, 5.0 / 3.0]);
        pool(&z, 0, &[10.0], 1, &mut out);
        assert_eq!(out, [0.0, 1.0, 0.0, -1.0]);
    }

    #[test]
    fn features_of_series_and_difference() {
        let mut rng = SplitMix64::new(2);
        let (n, c, t) = (5, 3, 30);
        let series: Vec<f32> = (0..n * c * t).map(|_| rng.next_f64() as f32).collect();
        let p = Parameters::fit(&series, t, c, 500, 32, &mut rng).unwrap();
        let f = p.transform(&series).unwrap();
        assert_eq!(p.base.n_features(), p.diff.n_features());
        assert_eq!(f.len(), n * p.n_features());
        assert_eq!(p.diff.n_timepoints, t - 1);
        assert_eq!(
            difference(&[1.0, 3.0, 2.0, 0.0, 1.0, 1.0], 2, 3),
            [2.0, -1.0, 1.0, 0.0]
        );
        assert!(Parameters::fit(&series[..c * 9], 9, c, 500, 32, &mut rng).is_err());
    }
}
