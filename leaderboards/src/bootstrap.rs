//! 95 % confidence intervals by a bootstrap over recordings (cluster bootstrap): windows
//! of one recording are correlated (overlapping, same terrain patch, same run), so
//! resampling windows would understate the uncertainty; resampling whole recordings does
//! not. Percentile intervals; a seeded SplitMix64 generator makes them reproducible.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use terrabench_core::rng::SplitRng;

/// Bootstrap resamples used for every interval the suite reports.
pub const DEFAULT_RESAMPLES: usize = 1000;

/// Seed of the resampling generator for every interval the suite reports.
pub const DEFAULT_SEED: u64 = 0x7e44_a1b0;

/// A closed interval `[lo, hi]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

/// Uniform in `0..n` (`n > 0`) from the split files' SplitMix64 stream, by the
/// multiply-high reduction (no rejection step: the resamples stay what they were).
fn below(rng: &mut SplitRng, n: usize) -> usize {
    ((rng.next_u64() as u128 * n as u128) >> 64) as usize
}

/// Quantile `q` of sorted `v` by linear interpolation between closest ranks (numpy's
/// default `linear` method, Hyndman & Fan type 7): position `h = (n - 1) q`, value
/// `v[⌊h⌋] + (h - ⌊h⌋) (v[⌊h⌋ + 1] - v[⌊h⌋])`.
fn quantile(v: &[f64], q: f64) -> f64 {
    let h = (v.len() - 1) as f64 * q.clamp(0.0, 1.0);
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(v.len() - 1);
    v[lo] + (h - lo as f64) * (v[hi] - v[lo])
}

/// The items of each group, groups in ascending id order and each group's items in index
/// order: `groups[i]` is the group (recording) of item `i`. Its length is the number of
/// independent units the bootstrap resamples and the clustered test counts.
pub fn group_members(groups: &[u32]) -> Vec<Vec<usize>> {
    let mut members: BTreeMap<u32, Vec<usize>> = BTreeMap::new();
    for (i, &g) in groups.iter().enumerate() {
        members.entry(g).or_default().push(i);
    }
    members.into_values().collect()
}

/// Percentile interval of `stat` at coverage `level` (e.g. 0.95) by a cluster bootstrap:
/// `groups[i]` is the group (recording) of item `i`. Each of `resamples` resamples draws
/// as many groups as there are distinct groups, uniformly with replacement (SplitMix64
/// seeded by `seed`), and passes `stat` the item indices of the drawn groups: groups in
/// draw order, each group's items in index order (a group drawn twice appears twice).
/// The bounds are the `(1 - level) / 2` and `(1 + level) / 2` quantiles of the resampled
/// statistics, interpolated linearly between closest ranks (numpy's default).
///
/// With fewer than two groups, or no resamples, there is nothing to resample: the
/// interval collapses to `stat` of all items. The same inputs always give the same
/// interval.
pub fn recording_bootstrap(
    groups: &[u32],
    resamples: usize,
    seed: u64,
    level: f64,
    stat: impl Fn(&[usize]) -> f64,
) -> Interval {
    recording_bootstrap_each(groups, resamples, seed, level, |idx| vec![stat(idx)])[0]
}

/// [`recording_bootstrap`] of several statistics computed together on the same resamples:
/// `stat` returns one value per statistic (always as many), and interval `i` equals what
/// [`recording_bootstrap`] gives for statistic `i` alone.
pub fn recording_bootstrap_each(
    groups: &[u32],
    resamples: usize,
    seed: u64,
    level: f64,
    stat: impl Fn(&[usize]) -> Vec<f64>,
) -> Vec<Interval> {
    let members = group_members(groups);
    if members.len() < 2 || resamples == 0 {
        let all: Vec<usize> = (0..groups.len()).collect();
        return stat(&all)
            .into_iter()
            .map(|v| Interval { lo: v, hi: v })
            .collect();
    }
    let mut rng = SplitRng::new(seed);
    let mut idx = Vec::with_capacity(groups.len() * 2);
    let mut values: Vec<Vec<f64>> = Vec::new();
    for _ in 0..resamples {
        idx.clear();
        for _ in 0..members.len() {
            idx.extend_from_slice(&members[below(&mut rng, members.len())]);
        }
        let xs = stat(&idx);
        values.resize_with(xs.len(), || Vec::with_capacity(resamples));
        for (v, x) in values.iter_mut().zip(xs) {
            v.push(x);
        }
    }
    let tail = (1.0 - level.clamp(0.0, 1.0)) / 2.0;
    values
        .into_iter()
        .map(|mut v| {
            v.sort_by(f64::total_cmp);
            Interval {
                lo: quantile(&v, tail),
                hi: quantile(&v, 1.0 - tail),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mean_of<'a>(x: &'a [f64]) -> impl Fn(&[usize]) -> f64 + 'a {
        move |idx: &[usize]| idx.iter().map(|&i| x[i]).sum::<f64>() / idx.len().max(1) as f64
    }

    #[test]
    fn splitmix_matches_reference_stream() {
        // First outputs for seed 0 from the reference C implementation (Vigna).
        let mut r = SplitRng::new(0);
        assert_eq!(r.next_u64(), 0xe220_a839_7b1d_cdaf);
        assert_eq!(r.next_u64(), 0x6e78_9e6a_a1b9_65f4);
    }

    #[test]
    fn quantile_interpolates_like_numpy() {
        // numpy.quantile([1, 2, 3, 4], [0.025, 0.975]) = [1.075, 3.925]
        let v = [1.0, 2.0, 3.0, 4.0];
        assert!((quantile(&v, 0.025) - 1.075).abs() < 1e-12);
        assert!((quantile(&v, 0.975) - 3.925).abs() < 1e-12);
        assert_eq!(quantile(&[5.0], 0.3), 5.0);
    }

    #[test]
    fn deterministic_and_seed_dependent() {
        let groups: Vec<u32> = (0..200).map(|i| i / 10).collect();
        let x: Vec<f64> = (0..200).map(|i| ((i * 37) % 11) as f64).collect();
        let a = recording_bootstrap(&groups, 500, 1, 0.95, mean_of(&x));
        let b = recording_bootstrap(&groups, 500, 1, 0.95, mean_of(&x));
        let c = recording_bootstrap(&groups, 500, 2, 0.95, mean_of(&x));
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert!(a.lo < a.hi);
    }

    #[test]
    fn one_group_or_no_resamples_collapse_to_the_point_value() {
        let x = [1.0, 0.0, 1.0, 1.0];
        let i = recording_bootstrap(&[7, 7, 7, 7], 100, 3, 0.95, mean_of(&x));
        assert_eq!(i, Interval { lo: 0.75, hi: 0.75 });
        let i = recording_bootstrap(&[0, 1, 2, 3], 0, 3, 0.95, mean_of(&x));
        assert_eq!(i, Interval { lo: 0.75, hi: 0.75 });
        let i = recording_bootstrap(&[], 100, 3, 0.95, |idx| idx.len() as f64);
        assert_eq!(i, Interval { lo: 0.0, hi: 0.0 });
    }

    #[test]
    fn a_statistic_constant_per_group_resamples_whole_groups() {
        // Every group's items share one value: any resample mean lies in [min, max].
        let groups: Vec<u32> = (0..30).map(|i| i / 5).collect();
        let x: Vec<f64> = groups.iter().map(|&g| g as f64).collect();
        let i = recording_bootstrap(&groups, 200, 9, 0.95, |idx| {
            assert_eq!(idx.len(), 30, "six groups of five drawn");
            mean_of(&x)(idx)
        });
        assert!(0.0 <= i.lo && i.hi <= 5.0);
    }

    #[test]
    fn statistics_together_equal_statistics_alone() {
        let groups: Vec<u32> = (0..120).map(|i| i / 8).collect();
        let x: Vec<f64> = (0..120).map(|i| ((i * 13) % 7) as f64).collect();
        let max = |idx: &[usize]| idx.iter().map(|&i| x[i]).fold(f64::MIN, f64::max);
        let both =
            recording_bootstrap_each(&groups, 300, 5, 0.9, |idx| vec![mean_of(&x)(idx), max(idx)]);
        assert_eq!(
            both,
            [
                recording_bootstrap(&groups, 300, 5, 0.9, mean_of(&x)),
                recording_bootstrap(&groups, 300, 5, 0.9, max)
            ]
        );
    }

    #[test]
    fn coverage_is_roughly_nominal() {
        // Groups with independent N(0, 1)-ish means: the 95 % interval of the mean should
        // contain the true mean 0 in most of 100 experiments (cluster bootstrap with 20
        // groups under-covers slightly; demand at least 85 %).
        let mut rng = SplitRng::new(42);
        let mut u = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        let mut covered = 0;
        for trial in 0..100 {
            let groups: Vec<u32> = (0..200).map(|i| i / 10).collect();
            let offsets: Vec<f64> = (0..20).map(|_| (u() - 0.5) * 3.46).collect();
            let x: Vec<f64> = groups
                .iter()
                .map(|&g| offsets[g as usize] + (u() - 0.5))
                .collect();
            let i = recording_bootstrap(&groups, 400, trial, 0.95, mean_of(&x));
            covered += usize::from(i.lo <= 0.0 && 0.0 <= i.hi);
        }
        assert!(covered >= 85, "covered {covered} of 100");
    }
}
