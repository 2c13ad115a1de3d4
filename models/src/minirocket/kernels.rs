//! MiniRocket's deterministic kernel set and its fitted parameters (Dempster, Schmidt &
//! Webb 2021, "MINIROCKET", KDD, §3.1–3.2): 84 kernels of length 9 with weights −1 and 2
//! (the 3-subsets of the 9 positions that carry the 2), dilations spread exponentially up
//! to `(T − 1) / 8` with features apportioned among them, and one random channel
//! combination per (dilation, kernel) for multivariate input. Every formula follows
//! aeon 1.6's `_minirocket.py` (`_fit_dilations`, `_quantiles`, `_static_fit`), so that a
//! set of parameters fitted by aeon runs unchanged here (`tests/testsuite/golden/minirocket.rs`).

use serde::{Deserialize, Serialize};

use crate::error::{ModelError, Result};
use crate::rng::SplitMix64;

/// Kernel length.
pub const KERNEL_LEN: usize = 9;

/// Number of kernels: the 3-subsets of 9 positions, C(9, 3) = 84.
pub const N_KERNELS: usize = 84;

/// The positions of weight 2 of each kernel (the others weigh −1), in lexicographic
/// order as `itertools.combinations(range(9), 3)` lists them.
pub const INDICES: [[usize; 3]; N_KERNELS] = {
    let mut out = [[0usize; 3]; N_KERNELS];
    let (mut a, mut k) = (0, 0);
    while a < KERNEL_LEN {
        let mut b = a + 1;
        while b < KERNEL_LEN {
            let mut c = b + 1;
            while c < KERNEL_LEN {
                out[k] = [a, b, c];
                k += 1;
                c += 1;
            }
            b += 1;
        }
        a += 1;
    }
    out
};

/// Dilations and features per dilation for series of `n_timepoints` samples and
/// `n_features` features (aeon's `_fit_dilations`): `min(n_features / 84,
/// max_dilations)` exponents spaced evenly in `[0, log2((T − 1) / 8)]`, truncated to
/// integers and de-duplicated; each distinct dilation gets features in proportion to how
/// often it occurred, the remainder handed out one by one from the smallest.
pub fn fit_dilations(
    n_timepoints: usize,
    n_features: usize,
    max_dilations: usize,
) -> Result<(Vec<usize>, Vec<usize>)> {
    let per_kernel = n_features / N_KERNELS;
    if n_timepoints < KERNEL_LEN {
        return Err(ModelError::input(format!(
            "MiniRocket needs series of at least {KERNEL_LEN} time points, got {n_timepoints}"
        )));
    }
    if per_kernel == 0 {
        let allowed = format!("≥ {N_KERNELS} (one per kernel)");
        return Err(ModelError::parameter(
            "MiniRocket",
            "n_features",
            n_features,
            allowed,
        ));
    }
    if max_dilations == 0 {
        return Err(ModelError::parameter(
            "MiniRocket",
            "max_dilations",
            0,
            "≥ 1",
        ));
    }
    let true_max = per_kernel.min(max_dilations);
    let multiplier = per_kernel as f64 / true_max as f64;
    let max_exponent = ((n_timepoints - 1) as f64 / (KERNEL_LEN - 1) as f64).log2();
    let (mut dilations, mut counts): (Vec<usize>, Vec<usize>) = (Vec::new(), Vec::new());
    for i in 0..true_max {
        let d = 2f64.powf(linspace(max_exponent, true_max, i)) as usize;
        match dilations.iter().position(|&x| x == d) {
            Some(p) => counts[p] += 1,
            None => {
                dilations.push(d);
                counts.push(1);
            }
        }
    }
    // logspace is non-decreasing, so first-seen order is np.unique's sorted order.
    let mut per_dilation: Vec<usize> = counts
        .iter()
        .map(|&c| (c as f64 * multiplier) as usize)
        .collect();
    let mut remainder = per_kernel - per_dilation.iter().sum::<usize>();
    let mut i = 0;
    while remainder > 0 {
        per_dilation[i] += 1;
        remainder -= 1;
        i = (i + 1) % per_dilation.len();
    }
    Ok((dilations, per_dilation))
}

/// Value `i` of `numpy.linspace(0, stop, num)` (NumPy's arithmetic: `i · step`, the last
/// value exactly `stop`).
fn linspace(stop: f64, num: usize, i: usize) -> f64 {
    if num < 2 {
        return 0.0;
    }
    let step = stop / (num - 1) as f64;
    if i == num - 1 {
        stop
    } else if step == 0.0 {
        i as f64 / (num - 1) as f64 * stop
    } else {
        i as f64 * step
    }
}

/// The low-discrepancy quantiles of the biases, `{i φ} mod 1` for `i = 1..=n` (φ the
/// golden ratio), as `float32` (aeon's `_quantiles`).
pub fn quantiles(n: usize) -> Vec<f32> {
    let phi = (5f64.sqrt() + 1.0) / 2.0;
    (1..=n).map(|i| ((i as f64 * phi) % 1.0) as f32).collect()
}

/// Everything a fitted MiniRocket transform needs, in aeon's layout: combination `j`
/// (dilation-major, kernel-minor) reads the channels
/// `channel_indices[start_j..start_j + channels_per_combination[j]]`, and the features
/// are dilation-major, kernel, then bias (`biases` in that order).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Parameters {
    /// Samples per channel of every series.
    pub n_timepoints: usize,
    /// Channels of every series.
    pub n_channels: usize,
    /// The dilations, ascending.
    pub dilations: Vec<usize>,
    /// Features (biases) per kernel at each dilation.
    pub features_per_dilation: Vec<usize>,
    /// Channels summed by each (dilation, kernel) combination.
    pub channels_per_combination: Vec<usize>,
    /// The channels of every combination, concatenated.
    pub channel_indices: Vec<usize>,
    /// One bias per feature (empty before the biases are fitted).
    pub biases: Vec<f32>,
}

impl Parameters {
    /// Parameters from their parts, e.g. those of a MiniRocket fitted by aeon (its
    /// `parameters` tuple: `n_channels_per_combination`, `channel_indices`, `dilations`,
    /// `n_features_per_dilation`, `biases`). Checks that the parts fit together: one
    /// combination per (dilation, kernel), channels in range, one bias per feature (or
    /// none, to be fitted with [`super::transform::fit_biases`]), dilations that fit in
    /// the series.
    pub fn from_parts(
        n_timepoints: usize,
        n_channels: usize,
        dilations: Vec<usize>,
        features_per_dilation: Vec<usize>,
        channels_per_combination: Vec<usize>,
        channel_indices: Vec<usize>,
        biases: Vec<f32>,
    ) -> Result<Parameters> {
        let bad = |parameter, value: &dyn std::fmt::Debug, allowed: String| {
            Err(ModelError::parameter(
                "MiniRocket",
                parameter,
                value,
                allowed,
            ))
        };
        let p = Parameters {
            n_timepoints,
            n_channels,
            dilations,
            features_per_dilation,
            channels_per_combination,
            channel_indices,
            biases,
        };
        if p.dilations.is_empty() || p.dilations.len() != p.features_per_dilation.len() {
            let allowed = format!(
                "a non-empty list as long as features_per_dilation ({})",
                p.features_per_dilation.len()
            );
            return bad("dilations", &p.dilations, allowed);
        }
        if p.dilations
            .iter()
            .any(|&d| d == 0 || 8 * d >= n_timepoints.max(1))
        {
            let allowed = format!("dilations d ≥ 1 with 8·d < {n_timepoints} samples");
            return bad("dilations", &p.dilations, allowed);
        }
        if p.channels_per_combination.len() != p.n_combinations() {
            let allowed = format!("one count per (dilation, kernel), {}", p.n_combinations());
            return bad(
                "channels_per_combination",
                &p.channels_per_combination,
                allowed,
            );
        }
        let total: usize = p.channels_per_combination.iter().sum();
        let in_range = p.channel_indices.iter().all(|&c| c < n_channels);
        if total != p.channel_indices.len() || !in_range || p.channels_per_combination.contains(&0)
        {
            let allowed = format!(
                "{total} indices below {n_channels}, as channels_per_combination (no zero count) lists"
            );
            return bad("channel_indices", &p.channel_indices, allowed);
        }
        if !p.biases.is_empty() && p.biases.len() != p.n_features() {
            let allowed = format!("none or one per feature ({})", p.n_features());
            return bad("biases", &p.biases.len(), allowed);
        }
        Ok(p)
    }

    /// Draws the unfitted parameters for series of `n_channels × n_timepoints`
    /// (aeon's `_static_fit` before the biases): the dilations of [`fit_dilations`], and
    /// for every (dilation, kernel) `⌊2^u⌋` channels, `u` uniform in
    /// `[0, log2(min(C, 9) + 1))`, drawn without replacement.
    pub fn draw(
        n_timepoints: usize,
        n_channels: usize,
        n_features: usize,
        max_dilations: usize,
        rng: &mut SplitMix64,
    ) -> Result<Parameters> {
        let (dilations, features_per_dilation) =
            fit_dilations(n_timepoints, n_features, max_dilations)?;
        if n_channels == 0 {
            return Err(ModelError::input("MiniRocket: series without channels"));
        }
        let max_exponent = ((n_channels.min(KERNEL_LEN) + 1) as f64).log2();
        let n_combinations = dilations.len() * N_KERNELS;
        let (mut per_combination, mut indices) = (Vec::new(), Vec::new());
        let mut pool: Vec<usize> = (0..n_channels).collect();
        for _ in 0..n_combinations {
            let k = (2f64.powf(rng.next_f64() * max_exponent) as usize).clamp(1, n_channels);
            // Partial Fisher-Yates: the first k of a shuffled pool.
            for i in 0..k {
                let j = i + rng.below(n_channels - i);
                pool.swap(i, j);
            }
            indices.extend_from_slice(&pool[..k]);
            per_combination.push(k);
        }
        Parameters::from_parts(
            n_timepoints,
            n_channels,
            dilations,
            features_per_dilation,
            per_combination,
            indices,
            Vec::new(),
        )
    }

    /// (dilation, kernel) combinations.
    pub fn n_combinations(&self) -> usize {
        self.dilations.len() * N_KERNELS
    }

    /// Output features: 84 × Σ features per dilation.
    pub fn n_features(&self) -> usize {
        N_KERNELS * self.features_per_dilation.iter().sum::<usize>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernel_indices_are_the_84_sorted_triples() {
        assert_eq!(INDICES[0], [0, 1, 2]);
        assert_eq!(INDICES[1], [0, 1, 3]);
        assert_eq!(INDICES[83], [6, 7, 8]);
        assert!(INDICES.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn dilations_for_the_vulpi_window() {
        // 85 samples (1.7 s at 50 Hz), 10,000 features: dilations 1..=10, 119 per kernel.
        let (d, f) = fit_dilations(85, 10_000, 32).unwrap();
        assert_eq!(d, (1..=10).collect::<Vec<_>>());
        assert_eq!(f.iter().sum::<usize>(), 119);
        let (d, f) = fit_dilations(9, 10_000, 32).unwrap();
        assert_eq!((d, f), (vec![1], vec![119]));
        assert!(fit_dilations(8, 10_000, 32).is_err());
    }

    #[test]
    fn drawn_combinations_are_distinct_channels_in_range() {
        let mut rng = SplitMix64::new(3);
        let p = Parameters::draw(40, 5, 1000, 32, &mut rng).unwrap();
        let mut start = 0;
        for &k in &p.channels_per_combination {
            assert!((1..=5).contains(&k));
            let mut c = p.channel_indices[start..start + k].to_vec();
            c.sort_unstable();
            c.dedup();
            assert_eq!(c.len(), k);
            start += k;
        }
        assert_eq!(p.n_features(), 84 * 11);
    }
}
