//! Paired comparison of two entries on the same test windows, with recordings (not
//! windows) as the independent units: a paired bootstrap over recordings of the accuracy
//! difference (95 % percentile interval) and the clustered McNemar test of Durkalski,
//! Palesch, Lipsitz & Rust (2003), "Analysis of clustered matched-pair data", Statistics in
//! Medicine 22(15):2417–2428.
//!
//! Windows of one recording are not independent trials: at the default 1.7-s windows and
//! 0.1-s stride, neighbouring windows share 79–94 % of their samples, so a test that
//! counts windows as independent trials overstates the evidence by orders of magnitude.
//! Durkalski et al.'s statistic keeps McNemar's numerator but estimates its variance from
//! the spread of the per-recording discordance, with no assumption on how windows of one
//! recording correlate. With `b_k` / `c_k` the windows of recording `k` that only `a` /
//! only `b` classifies correctly,
//!
//! ```text
//!         (Σ_k (b_k − c_k))²
//!   X² = ───────────────────,   p = P[χ²(1) ≥ X²] = erfc(√(X² / 2))   (two-sided)
//!          Σ_k (b_k − c_k)²
//! ```
//!
//! which is McNemar's `(b − c)² / (b + c)` when every recording holds one window. Each
//! window weighs the same here; some implementations divide each `b_k − c_k` by the
//! recording's window count first, which weighs recordings equally (the two agree when
//! recordings have equal sizes). Degenerate cases, defined rather than left to `0 / 0`:
//!
//! - no recording with `b_k ≠ c_k` (in particular no discordant window): `X² = 0`, `p = 1`;
//! - fewer than two recordings: `X² = 0`, `p = 1`. With one recording the statistic is 1
//!   whatever the counts (it cannot estimate a between-recording variance), so it carries
//!   no evidence; the bootstrap interval then collapses to the point difference too.
//!
//! Both look at the *same* windows, so they are far more sensitive than comparing two
//! independent intervals: the per-recording difficulty that widens each entry's own
//! interval cancels in the difference.

use serde::{Deserialize, Serialize};

use crate::bootstrap::{group_members, recording_bootstrap, Interval};

/// `a` against `b` on the same windows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// Entry name of the first (the better-ranked) entry.
    pub a: String,
    /// Entry name of the second.
    pub b: String,
    /// Window length (s) both were scored at.
    pub window_s: f64,
    /// Windows compared.
    pub windows: usize,
    /// Recordings the windows come from: the independent units of `difference_ci` and of
    /// `clustered_mcnemar`.
    pub recordings: usize,
    /// Pooled accuracy of `a`.
    pub accuracy_a: f64,
    /// Pooled accuracy of `b`.
    pub accuracy_b: f64,
    /// `accuracy_a - accuracy_b`.
    pub difference: f64,
    /// 95 % interval of the difference, paired bootstrap over recordings.
    pub difference_ci: Interval,
    /// Windows `a` classifies correctly and `b` does not.
    pub only_a_correct: usize,
    /// Windows `b` classifies correctly and `a` does not.
    pub only_b_correct: usize,
    /// The clustered McNemar test over recordings.
    pub clustered_mcnemar: ClusteredMcNemar,
}

/// Result of the clustered McNemar test (Durkalski et al. 2003; module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ClusteredMcNemar {
    /// `X² = (Σ_k (b_k − c_k))² / Σ_k (b_k − c_k)²`.
    pub statistic: f64,
    /// Two-sided p-value, `P[χ²(1) ≥ X²]`.
    pub p: f64,
}

/// Durkalski et al.'s clustered McNemar test (module docs) from the discordant window
/// counts `(b_k, c_k)` of each recording `k` (recordings without discordant windows
/// included: they count towards the two recordings the test needs). `X² = 0`, `p = 1`
/// when fewer than two recordings are given or no recording has `b_k ≠ c_k`. Equal to
/// `scipy.stats.chi2.sf(X2, 1)` with `X2` computed by numpy (`tests/testsuite/golden/metrics.rs`).
pub fn clustered_mcnemar(per_recording: &[(usize, usize)]) -> ClusteredMcNemar {
    let d = per_recording.iter().map(|&(b, c)| b as i128 - c as i128);
    let (sum, sum_sq) = d.fold((0i128, 0i128), |(s, q), d| (s + d, q + d * d));
    if per_recording.len() < 2 || sum_sq == 0 {
        return ClusteredMcNemar {
            statistic: 0.0,
            p: 1.0,
        };
    }
    let statistic = (sum * sum) as f64 / sum_sq as f64;
    ClusteredMcNemar {
        statistic,
        p: libm::erfc((statistic / 2.0).sqrt()),
    }
}

/// Compares entry `a` with entry `b` (names for the record) at window length `window_s`:
/// `truth` is the true class of each window, `dec_a` / `dec_b` the two entries' decisions
/// on the same windows (`None` = declined, counted wrong), `groups` the recording of each
/// window. The accuracy-difference interval is a paired bootstrap over recordings
/// ([`recording_bootstrap`], 95 %, `resamples` and `seed`): each resample scores both
/// entries on the same drawn recordings. The p-value is [`clustered_mcnemar`] over the
/// same recordings.
///
/// # Panics
/// When the four slices differ in length (a caller bug, not bad input).
#[allow(clippy::too_many_arguments)]
pub fn compare(
    a: &str,
    b: &str,
    window_s: f64,
    truth: &[u16],
    dec_a: &[Option<u16>],
    dec_b: &[Option<u16>],
    groups: &[u32],
    resamples: usize,
    seed: u64,
) -> Comparison {
    let n = truth.len();
    assert!(
        dec_a.len() == n && dec_b.len() == n && groups.len() == n,
        "compare: {n} truths, {} / {} decisions, {} groups",
        dec_a.len(),
        dec_b.len(),
        groups.len()
    );
    // +1 where only `a` is right, -1 where only `b` is, 0 where both or neither are.
    let diff: Vec<i8> = truth
        .iter()
        .zip(dec_a.iter().zip(dec_b))
        .map(|(&t, (&x, &y))| (x == Some(t)) as i8 - (y == Some(t)) as i8)
        .collect();
    let discordant = |idx: &[usize]| {
        let only_a = idx.iter().filter(|&&i| diff[i] > 0).count();
        (only_a, idx.iter().filter(|&&i| diff[i] < 0).count())
    };
    let all: Vec<usize> = (0..n).collect();
    let (only_a_correct, only_b_correct) = discordant(&all);
    let per_recording: Vec<(usize, usize)> = group_members(groups)
        .iter()
        .map(|m| discordant(m))
        .collect();
    let accuracy = |d: &[Option<u16>]| {
        let right = truth.iter().zip(d).filter(|(&t, &p)| p == Some(t)).count();
        if n == 0 {
            0.0
        } else {
            right as f64 / n as f64
        }
    };
    let (accuracy_a, accuracy_b) = (accuracy(dec_a), accuracy(dec_b));
    let difference_ci = recording_bootstrap(groups, resamples, seed, 0.95, |idx| {
        if idx.is_empty() {
            0.0
        } else {
            idx.iter().map(|&i| diff[i] as i64).sum::<i64>() as f64 / idx.len() as f64
        }
    });
    Comparison {
        a: a.to_string(),
        b: b.to_string(),
        window_s,
        windows: n,
        recordings: per_recording.len(),
        accuracy_a,
        accuracy_b,
        difference: accuracy_a - accuracy_b,
        difference_ci,
        only_a_correct,
        only_b_correct,
        clustered_mcnemar: clustered_mcnemar(&per_recording),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clustered_statistic_by_hand() {
        // d_k = 2, 1, -1, 0: Σ d = 2, Σ d² = 6, X² = 4 / 6.
        let t = clustered_mcnemar(&[(3, 1), (1, 0), (0, 1), (2, 2)]);
        assert!((t.statistic - 4.0 / 6.0).abs() < 1e-15);
        // python3 -c "from scipy.stats import chi2; print(repr(chi2.sf(4 / 6, 1)))"
        assert!((t.p - 0.4142161782425251).abs() < 1e-15, "{}", t.p);
        // One window per recording: McNemar's (b - c)² / (b + c) = 64 / 12.
        let mut ones = vec![(1, 0); 10];
        ones.extend([(0, 1); 2]);
        ones.extend([(0, 0); 5]);
        assert!((clustered_mcnemar(&ones).statistic - 64.0 / 12.0).abs() < 1e-12);
    }

    #[test]
    fn degenerate_cases_give_p_one() {
        let none = ClusteredMcNemar {
            statistic: 0.0,
            p: 1.0,
        };
        assert_eq!(clustered_mcnemar(&[]), none);
        assert_eq!(clustered_mcnemar(&[(0, 0), (0, 0), (0, 0)]), none);
        assert_eq!(
            clustered_mcnemar(&[(4, 4), (1, 1)]),
            none,
            "b_k = c_k everywhere"
        );
        assert_eq!(clustered_mcnemar(&[(40, 2)]), none, "one recording");
        // Two recordings are enough; huge counts neither overflow nor give NaN.
        assert_eq!(clustered_mcnemar(&[(40, 2), (0, 0)]).statistic, 1.0);
        let big = clustered_mcnemar(&[(usize::MAX / 4, 0), (usize::MAX / 4, 1)]);
        assert!(big.statistic.is_finite() && (0.0..=1.0).contains(&big.p));
    }

    #[test]
    fn compare_counts_and_difference() {
        // truth 0 1 0 1 0 1; a right on 0..5, b right on 0, 1, 5.
        let truth = [0u16, 1, 0, 1, 0, 1];
        let a = [Some(0), Some(1), Some(0), Some(1), Some(0), None];
        let b = [Some(0), Some(1), Some(1), Some(0), None, Some(1)];
        let groups = [0, 0, 1, 1, 2, 2];
        let c = compare("A", "B", 2.0, &truth, &a, &b, &groups, 200, 5);
        assert_eq!((c.only_a_correct, c.only_b_correct, c.windows), (3, 1, 6));
        assert_eq!(c.recordings, 3);
        assert!((c.accuracy_a - 5.0 / 6.0).abs() < 1e-12);
        assert!((c.accuracy_b - 0.5).abs() < 1e-12);
        assert!((c.difference - 1.0 / 3.0).abs() < 1e-12);
        assert!(c.difference_ci.lo <= c.difference_ci.hi);
        assert!(-1.0 <= c.difference_ci.lo && c.difference_ci.hi <= 1.0);
        // Per recording (b_k, c_k) = (0, 0), (2, 0), (1, 1): X² = 2² / 2² = 1.
        let want = clustered_mcnemar(&[(0, 0), (2, 0), (1, 1)]);
        assert_eq!(c.clustered_mcnemar, want);
        assert_eq!(want.statistic, 1.0);
        assert_eq!(c, compare("A", "B", 2.0, &truth, &a, &b, &groups, 200, 5));
    }

    #[test]
    fn identical_entries_have_zero_difference() {
        let truth = [0u16, 1, 2, 0];
        let d = [Some(0), Some(2), Some(2), None];
        let c = compare("A", "B", 1.0, &truth, &d, &d, &[0, 1, 2, 3], 100, 1);
        assert_eq!(c.difference, 0.0);
        assert_eq!(c.difference_ci, Interval { lo: 0.0, hi: 0.0 });
        assert_eq!(c.clustered_mcnemar.p, 1.0);
        assert_eq!(c.recordings, 4);
    }
}
