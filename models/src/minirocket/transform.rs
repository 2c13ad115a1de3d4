//! The MiniRocket transform (Dempster, Schmidt & Webb 2021, KDD, §3.1–3.3): the dilated
//! convolution of every kernel with the series, summed over its channel combination, and
//! the proportion of positive values (PPV) of that output minus each bias, Eq. (1):
//! `PPV(Z) = (1/n) Σ [z_i > 0]`. The convolution uses the paper's §3.3 trick, written as
//! aeon 1.6 writes it (`_static_transform_multi`, `_fit_biases`) so that `float32`
//! sums come out in the same order: `C_α = −Σ_k x(t + (k − 4)d)` once per dilation, and
//! `C = C_α + 3x(t + (a − 4)d) + 3x(t + (b − 4)d) + 3x(t + (c − 4)d)` per kernel (weights
//! −1 everywhere, plus 3 at the kernel's three positions: −1 and 2), zero-padded at both
//! ends. Every second (dilation, kernel) pair takes its PPV over the output without the
//! `4d` padded samples at each end; biases are quantiles of the output for one random
//! training series per pair.

use rayon::prelude::*;

use super::kernels::{quantiles, Parameters, INDICES, KERNEL_LEN, N_KERNELS};
use crate::error::{ModelError, Result};
use crate::rng::SplitMix64;

/// Per-thread buffers of one series' convolutions at one dilation.
pub(crate) struct Scratch {
    /// `C_α` per channel, `C × T`.
    alpha: Vec<f32>,
    /// `3x` shifted by `(k − 4)d` per position `k` and channel, `9 × C × T`.
    gamma: Vec<f32>,
    /// One kernel's output summed over its channels, `T`.
    out: Vec<f32>,
    /// Every channel, `0..C`.
    all: Vec<usize>,
    /// Samples the four look-back positions fall short by (0; 1 in aeon's MultiRocket
    /// transform of the first difference, which sizes them by the series' length).
    short: usize,
}

impl Scratch {
    /// Buffers for series of the parameters' shape.
    pub(crate) fn new(p: &Parameters) -> Scratch {
        let ct = p.n_channels * p.n_timepoints;
        Scratch {
            alpha: vec![0.0; ct],
            gamma: vec![0.0; KERNEL_LEN * ct],
            out: vec![0.0; p.n_timepoints],
            all: (0..p.n_channels).collect(),
            short: 0,
        }
    }

    /// Buffers whose look-back positions fall `short` samples short (see the field).
    pub(crate) fn with_short_look_back(p: &Parameters, short: usize) -> Scratch {
        Scratch {
            short,
            ..Scratch::new(p)
        }
    }

    /// Fills `alpha` and `gamma` for `channels` of `x` (channel-major `C × T`) at
    /// `dilation`, in aeon's order of accumulation.
    fn convolve(&mut self, x: &[f32], t: usize, channels: &[usize], dilation: usize) {
        let n_ch = self.alpha.len() / t;
        for &c in channels {
            let xc = &x[c * t..(c + 1) * t];
            let alpha = &mut self.alpha[c * t..(c + 1) * t];
            for (a, &v) in alpha.iter_mut().zip(xc) {
                *a = -v;
            }
            // Positions 0..4 look back (4 − k)d samples, 5..9 ahead (k − 4)d.
            for k in 0..KERNEL_LEN {
                let g = &mut self.gamma[(k * n_ch + c) * t..(k * n_ch + c + 1) * t];
                g.iter_mut().for_each(|v| *v = 0.0);
                if k < 4 {
                    let s = (4 - k) * dilation - self.short;
                    for i in s..t {
                        alpha[i] += -xc[i - s];
                        g[i] = 3.0 * xc[i - s];
                    }
                } else if k == 4 {
                    for (gi, &v) in g.iter_mut().zip(xc) {
                        *gi = 3.0 * v;
                    }
                }
            }
            for k in 5..KERNEL_LEN {
                let s = (k - 4) * dilation;
                let g = &mut self.gamma[(k * n_ch + c) * t..(k * n_ch + c + 1) * t];
                for i in 0..t.saturating_sub(s) {
                    alpha[i] += -xc[i + s];
                    g[i] = 3.0 * xc[i + s];
                }
            }
        }
    }

    /// Output of kernel `kernel` summed over `channels` into `self.out`.
    fn kernel_output(&mut self, t: usize, channels: &[usize], kernel: usize) {
        let n_ch = self.alpha.len() / t;
        let [a, b, c] = INDICES[kernel];
        let row = |k: usize, ch: usize| (k * n_ch + ch) * t;
        for (j, &ch) in channels.iter().enumerate() {
            let al = &self.alpha[ch * t..(ch + 1) * t];
            let (ga, gb, gc) = (
                &self.gamma[row(a, ch)..row(a, ch) + t],
                &self.gamma[row(b, ch)..row(b, ch) + t],
                &self.gamma[row(c, ch)..row(c, ch) + t],
            );
            for i in 0..t {
                let v = al[i] + ga[i] + gb[i] + gc[i];
                self.out[i] = if j == 0 { v } else { self.out[i] + v };
            }
        }
    }
}

/// A combination: (dilation index, kernel, channels, first feature).
pub(crate) type Combo<'a> = (usize, usize, &'a [usize], usize);

/// Every combination, in the parameters' order.
pub(crate) fn combinations(p: &Parameters) -> Vec<Combo<'_>> {
    let mut v = Vec::with_capacity(p.n_combinations());
    let (mut start, mut feature) = (0, 0);
    for (j, &nf) in p.features_per_dilation.iter().enumerate() {
        for kernel in 0..N_KERNELS {
            let k = p.channels_per_combination[j * N_KERNELS + kernel];
            v.push((j, kernel, &p.channel_indices[start..start + k], feature));
            start += k;
            feature += nf;
        }
    }
    v
}

/// The samples a combination's PPV is taken over: all of them, or (every second
/// combination, aeon's `_padding1`) all but `4d` at each end.
fn ppv_range(j: usize, kernel: usize, dilation: usize, t: usize) -> std::ops::Range<usize> {
    if (j % 2 + kernel).is_multiple_of(2) {
        0..t
    } else {
        let pad = (KERNEL_LEN - 1) * dilation / 2;
        pad..t - pad
    }
}

/// Visits the output of every combination for one series `x` (channel-major `C × T`):
/// `pool(z, first, biases)` with `z` the output over the combination's pooling range
/// ([`ppv_range`]) and `biases` its features' biases (those from `first` on). One home of
/// the convolution for MiniRocket's PPV and MultiRocket's four pooling operators.
pub(crate) fn for_each_output(
    p: &Parameters,
    combos: &[Combo],
    x: &[f32],
    s: &mut Scratch,
    mut pool: impl FnMut(&[f32], usize, &[f32]),
) {
    let t = p.n_timepoints;
    let all = std::mem::take(&mut s.all);
    for (j, &dilation) in p.dilations.iter().enumerate() {
        s.convolve(x, t, &all, dilation);
        let nf = p.features_per_dilation[j];
        for &(_, kernel, channels, first) in &combos[j * N_KERNELS..(j + 1) * N_KERNELS] {
            s.kernel_output(t, channels, kernel);
            let z = &s.out[ppv_range(j, kernel, dilation, t)];
            pool(z, first, &p.biases[first..first + nf]);
        }
    }
    s.all = all;
}

/// PPV features of one series `x` (channel-major `C × T`) into `out` (length
/// [`Parameters::n_features`]).
fn transform_one(p: &Parameters, combos: &[Combo], x: &[f32], s: &mut Scratch, out: &mut [f32]) {
    for_each_output(p, combos, x, s, |z, first, biases| {
        let len = z.len() as f64;
        for (f, &b) in out[first..first + biases.len()].iter_mut().zip(biases) {
            let count = z.iter().filter(|&&v| v > b).count();
            *f = (count as f64 / len) as f32;
        }
    });
}

/// Checks that `series` holds whole series of the parameters' shape; returns their count.
pub(crate) fn n_series(p: &Parameters, series: &[f32]) -> Result<usize> {
    let len = p.n_channels * p.n_timepoints;
    if len == 0 || !series.len().is_multiple_of(len) {
        return Err(ModelError::FeatureLength {
            expected: len,
            got: series.len(),
        });
    }
    Ok(series.len() / len)
}

/// PPV features of every series in `series` (channel-major `C × T` each, back to
/// back): `n × n_features`, row-major, in parallel over series. The parameters' biases
/// must be fitted.
pub fn transform(p: &Parameters, series: &[f32]) -> Result<Vec<f32>> {
    let n = n_series(p, series)?;
    let nf = p.n_features();
    if p.biases.len() != nf {
        return Err(ModelError::NotFitted);
    }
    let combos = combinations(p);
    let len = p.n_channels * p.n_timepoints;
    let mut out = vec![0.0f32; n * nf];
    out.par_chunks_mut(nf.max(1))
        .zip(series.par_chunks(len))
        .for_each_init(
            || Scratch::new(p),
            |s, (row, x)| transform_one(p, &combos, x, s, row),
        );
    Ok(out)
}

/// Fits the biases of `p` (aeon's `_fit_biases`): for every combination, the output of
/// one series drawn at random from `series` (`rng`), at the low-discrepancy
/// [`quantiles`] of that combination's features.
pub fn fit_biases(p: &mut Parameters, series: &[f32], rng: &mut SplitMix64) -> Result<()> {
    let n = n_series(p, series)?;
    if n == 0 {
        return Err(ModelError::EmptyTrainingSet);
    }
    let draws: Vec<usize> = (0..p.n_combinations()).map(|_| rng.below(n)).collect();
    fit_biases_from(p, series, &draws)
}

/// [`fit_biases`] with the series of each combination given (`examples[j]` for
/// combination `j`): the deterministic part, checked against aeon on one series.
pub fn fit_biases_from(p: &mut Parameters, series: &[f32], examples: &[usize]) -> Result<()> {
    let n = n_series(p, series)?;
    if examples.len() != p.n_combinations() || examples.iter().any(|&e| e >= n) {
        let allowed = format!(
            "one index below {n} (the series given) per combination, {} in all",
            p.n_combinations()
        );
        return Err(ModelError::parameter(
            "MiniRocket",
            "examples",
            examples,
            allowed,
        ));
    }
    let (t, len, nf) = (
        p.n_timepoints,
        p.n_channels * p.n_timepoints,
        p.n_features(),
    );
    let q = quantiles(nf);
    let mut biases = vec![0.0f32; nf];
    let mut s = Scratch::new(p);
    let mut sorted = Vec::with_capacity(t);
    for (i, &(j, kernel, channels, first)) in combinations(p).iter().enumerate() {
        let x = &series[examples[i] * len..(examples[i] + 1) * len];
        s.convolve(x, t, channels, p.dilations[j]);
        s.kernel_output(t, channels, kernel);
        sorted.clear();
        sorted.extend(s.out.iter().map(|&v| v as f64));
        sorted.sort_by(f64::total_cmp);
        let k = p.features_per_dilation[j];
        for (b, &qi) in biases[first..first + k]
            .iter_mut()
            .zip(&q[first..first + k])
        {
            *b = quantile(&sorted, qi) as f32;
        }
    }
    p.biases = biases;
    Ok(())
}

/// Linear-interpolation quantile of ascending `sorted` at `q` in `[0, 1)`, in numba's
/// arithmetic (`np.quantile` under `njit`: rank `1 + (n − 1) q`, `float64`).
fn quantile(sorted: &[f64], q: f32) -> f64 {
    let n = sorted.len();
    if n == 1 {
        return sorted[0];
    }
    let rank = 1.0 + (n - 1) as f64 * ((q as f64 * 100.0) / 100.0);
    let f = rank.floor();
    let m = rank - f;
    let lo = (f as usize).saturating_sub(1).min(n - 1);
    let hi = (lo + 1).min(n - 1);
    sorted[lo] * (1.0 - m) + sorted[hi] * m
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The convolution of one channel computed by its definition (zero padding).
    fn direct(x: &[f32], dilation: usize, kernel: usize) -> Vec<f32> {
        let t = x.len() as isize;
        (0..t)
            .map(|i| {
                (0..9)
                    .map(|k| {
                        let w = if INDICES[kernel].contains(&k) {
                            2.0
                        } else {
                            -1.0
                        };
                        let at = i + (k as isize - 4) * dilation as isize;
                        if (0..t).contains(&at) {
                            w * x[at as usize]
                        } else {
                            0.0
                        }
                    })
                    .sum()
            })
            .collect()
    }

    #[test]
    fn convolution_is_the_dilated_kernel_with_weights_minus_one_and_two() {
        let x: Vec<f32> = (0..30).map(|i| ((i * 7) % 11) as f32 - 5.0).collect();
        let mut rng = SplitMix64::new(1);
        let p = Parameters::draw(30, 1, 84, 32, &mut rng).unwrap();
        let mut s = Scratch::new(&p);
        for dilation in [1, 2, 3] {
            s.convolve(&x, 30, &[0], dilation);
            for kernel in [0, 17, 83] {
                s.kernel_output(30, &[0], kernel);
                assert_eq!(
                    s.out,
                    direct(&x, dilation, kernel),
                    "d {dilation} k {kernel}"
                );
            }
        }
    }

    #[test]
    fn features_are_proportions_and_biases_are_quantiles() {
        let mut rng = SplitMix64::new(5);
        let series: Vec<f32> = (0..4 * 2 * 20).map(|_| rng.next_f64() as f32).collect();
        let mut p = Parameters::draw(20, 2, 168, 32, &mut rng).unwrap();
        assert!(transform(&p, &series).is_err(), "biases not fitted");
        fit_biases(&mut p, &series, &mut rng).unwrap();
        let f = transform(&p, &series).unwrap();
        assert_eq!(f.len(), 4 * p.n_features());
        assert!(f.iter().all(|v| (0.0..=1.0).contains(v)));
        assert!(transform(&p, &series[1..]).is_err());
        assert_eq!(quantile(&[1.0, 2.0, 3.0], 0.25), 1.5);
    }
}
