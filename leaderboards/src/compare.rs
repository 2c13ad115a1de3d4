//! Paired comparison of two entries on the same test windows: a paired bootstrap over
//! recordings of the accuracy difference (95 % percentile interval) and McNemar's exact
//! test on the windows one entry gets right and the other wrong.
//!
//! Both look at the *same* windows, so they are far more sensitive than comparing two
//! independent intervals: the per-recording difficulty that widens each entry's own
//! interval cancels in the difference.

use serde::{Deserialize, Serialize};

use crate::bootstrap::{recording_bootstrap, Interval};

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
    /// Two-sided exact McNemar p-value (binomial on the discordant windows).
    pub mcnemar_p: f64,
}

/// Two-sided exact McNemar test (McNemar 1947, exact form): under the null hypothesis each
/// of the `n = only_a + only_b` discordant windows favours either entry with probability
/// ½, so the p-value is `min(1, 2 P[X ≤ min(only_a, only_b)])`, `X ~ Binomial(n, ½)` —
/// the same as `scipy.stats.binomtest(only_a, n, 0.5).pvalue`. 1 when there is no
/// discordant window. Summed in log space, so large counts neither overflow nor lose
/// precision (p-values below ~1e-308 underflow to 0).
pub fn mcnemar_exact(only_a: usize, only_b: usize) -> f64 {
    let n = only_a + only_b;
    let k = only_a.min(only_b);
    if n == 0 || 2 * k >= n {
        return 1.0;
    }
    // ln P[X = k] = ln C(n, k) - n ln 2, C(n, k) as the product of (n - i) / (i + 1).
    let ln_pk: f64 = (0..k)
        .map(|i| ((n - i) as f64 / (i + 1) as f64).ln())
        .sum::<f64>()
        - n as f64 * std::f64::consts::LN_2;
    // P[X ≤ k] / P[X = k] = Σ_{j ≤ k} P[X = j] / P[X = k], terms shrinking as j falls
    // (k < n / 2): P[X = j - 1] / P[X = j] = j / (n - j + 1).
    let mut term = 1.0f64;
    let mut sum = 1.0f64;
    for j in (1..=k).rev() {
        term *= j as f64 / (n - j + 1) as f64;
        sum += term;
        if term < sum * 1e-17 {
            break;
        }
    }
    (std::f64::consts::LN_2 + ln_pk + sum.ln()).exp().min(1.0)
}

/// Compares entry `a` with entry `b` (names for the record) at window length `window_s`:
/// `truth` is the true class of each window, `dec_a` / `dec_b` the two entries' decisions
/// on the same windows (`None` = declined, counted wrong), `groups` the recording of each
/// window. The accuracy-difference interval is a paired bootstrap over recordings
/// ([`recording_bootstrap`], 95 %, `resamples` and `seed`): each resample scores both
/// entries on the same drawn recordings.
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
    let right = |d: &[Option<u16>]| -> Vec<bool> {
        truth.iter().zip(d).map(|(&t, &p)| p == Some(t)).collect()
    };
    let (ra, rb) = (right(dec_a), right(dec_b));
    let only_a_correct = ra.iter().zip(&rb).filter(|(&x, &y)| x && !y).count();
    let only_b_correct = ra.iter().zip(&rb).filter(|(&x, &y)| !x && y).count();
    let accuracy = |r: &[bool]| {
        if n == 0 {
            0.0
        } else {
            r.iter().filter(|&&x| x).count() as f64 / n as f64
        }
    };
    let (accuracy_a, accuracy_b) = (accuracy(&ra), accuracy(&rb));
    let diff: Vec<i8> = ra
        .iter()
        .zip(&rb)
        .map(|(&x, &y)| x as i8 - y as i8)
        .collect();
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
        accuracy_a,
        accuracy_b,
        difference: accuracy_a - accuracy_b,
        difference_ci,
        only_a_correct,
        only_b_correct,
        mcnemar_p: mcnemar_exact(only_a_correct, only_b_correct),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mcnemar_matches_scipy_binomtest() {
        // python3 -c "from scipy.stats import binomtest
        //   for a, b in CASES: print(a, b, repr(binomtest(a, a + b, 0.5).pvalue))"
        // (scipy 1.17)
        let cases: [(usize, usize, f64); 13] = [
            (0, 0, 1.0),
            (0, 1, 1.0),
            (1, 0, 1.0),
            (3, 10, 0.09228515625),
            (10, 3, 0.09228515625),
            (5, 5, 1.0),
            (0, 20, 1.9073486328125e-06),
            (7, 0, 0.015625),
            (25, 40, 0.08168153394154003),
            (120, 80, 0.005685155996750306),
            (1000, 1100, 0.03072070786424249),
            (30000, 30500, 0.042485574410371825),
            (400, 600, 2.728464156065947e-10),
        ];
        for (a, b, want) in cases {
            let got = mcnemar_exact(a, b);
            assert!(
                (got - want).abs() <= 1e-9 * want,
                "({a}, {b}): {got} vs scipy {want}"
            );
        }
        // scipy gives 0.0 here (underflow); no NaN or panic for extreme counts.
        let p = mcnemar_exact(2, 3000);
        assert!((0.0..1e-300).contains(&p));
        assert!(mcnemar_exact(5_000_000, 5_001_000).is_finite());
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
        assert!((c.accuracy_a - 5.0 / 6.0).abs() < 1e-12);
        assert!((c.accuracy_b - 0.5).abs() < 1e-12);
        assert!((c.difference - 1.0 / 3.0).abs() < 1e-12);
        assert!(c.difference_ci.lo <= c.difference_ci.hi);
        assert!(-1.0 <= c.difference_ci.lo && c.difference_ci.hi <= 1.0);
        assert_eq!(c.mcnemar_p, 0.625);
        assert_eq!(c, compare("A", "B", 2.0, &truth, &a, &b, &groups, 200, 5));
    }

    #[test]
    fn identical_entries_have_zero_difference() {
        let truth = [0u16, 1, 2, 0];
        let d = [Some(0), Some(2), Some(2), None];
        let c = compare("A", "B", 1.0, &truth, &d, &d, &[0, 1, 2, 3], 100, 1);
        assert_eq!(c.difference, 0.0);
        assert_eq!(c.difference_ci, Interval { lo: 0.0, hi: 0.0 });
        assert_eq!(c.mcnemar_p, 1.0);
    }
}
