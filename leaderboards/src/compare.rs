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
//!
//! **Models over their seeds** ([`compare_models`]). A model trained with several seeds is
//! compared by all of them, never by its best one: window `i`'s correctness is averaged
//! over the model's `S` seeds, `x_i = (1/S) Σ_s 1[decision_s(i) = truth_i]`, and the
//! per-recording discordance becomes `D_k = Σ_{i ∈ k} (x_i^a − x_i^b)` (with one seed on
//! each side, `D_k = b_k − c_k`). The test is the same clustered statistic on these sums,
//!
//! ```text
//!   X² = (Σ_k D_k)² / Σ_k D_k²,   p = P[χ²(1) ≥ X²]
//! ```
//!
//! Durkalski et al.'s argument needs only that the recordings' `D_k` are independent with
//! mean 0 under the null (equal expected accuracy): `Σ_k D_k / √(Σ_k D_k²)` is then
//! asymptotically standard normal by the central limit theorem over recordings, whatever
//! the values `D_k` take, so the averaged, non-integer sums keep the test's meaning. It is
//! chosen over a sign-flip permutation test over recordings because it reduces exactly to
//! the clustered McNemar test the boards reported before for a model of one seed (tested),
//! is a closed form (no resampling, no permutation seed) and keeps recordings as the
//! units. Seeds are not units: they share the recordings, so they sharpen each `x_i`
//! without adding independent evidence. The accuracy of a model is the mean of `x_i`,
//! which is the mean of its seeds' pooled accuracies (what the seed table ranks by), the
//! interval the paired bootstrap over recordings of `mean(x^a − x^b)`, and "only `a`
//! correct" is `Σ_i x_i^a (1 − x_i^b)`: the windows only `a` gets right, averaged over
//! every pairing of an `a` seed with a `b` seed.
//!
//! **Several comparisons** ([`holm`]). A board shows many comparisons; their p-values are
//! adjusted together by Holm's step-down procedure (Holm 1979, "A simple sequentially
//! rejective multiple test procedure", Scand. J. Statist. 6:65–70), which controls the
//! family-wise error rate under any dependence between the tests. With the `m` p-values
//! sorted, `p_(1) ≤ … ≤ p_(m)`,
//!
//! ```text
//!   p̃_(i) = max_{j ≤ i} min(1, (m − j + 1) p_(j))
//! ```
//!
//! and rejecting where `p̃ ≤ α` is Holm's procedure at level `α`.

use serde::{Deserialize, Serialize};

use crate::bootstrap::{group_members, recording_bootstrap, Interval};

/// A window count that may be an average over seed pairings: written as an integer when
/// it is one, as boards wrote counts before seeds were averaged, so their content hashes
/// do not move.
fn count<S: serde::Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
    if x.fract() == 0.0 && x.abs() < 2f64.powi(53) {
        s.serialize_i64(*x as i64)
    } else {
        s.serialize_f64(*x)
    }
}

/// `a` against `b` on the same windows: two models, each over its seeds
/// ([`compare_models`]; module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// The first model (the board's reference): its name without the seed suffix.
    pub a: String,
    /// The second model.
    pub b: String,
    /// The entries (one per seed) that make up `a`; empty on a board written before models
    /// were compared over their seeds (there `a` is one entry).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub entries_a: Vec<String>,
    /// The entries that make up `b`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub entries_b: Vec<String>,
    /// Window length (s) both were scored at.
    pub window_s: f64,
    /// Windows compared.
    pub windows: usize,
    /// Recordings the windows come from: the independent units of `difference_ci` and of
    /// `clustered_mcnemar`.
    pub recordings: usize,
    /// Pooled accuracy of `a`, the mean over its seeds.
    pub accuracy_a: f64,
    /// Pooled accuracy of `b`, the mean over its seeds.
    pub accuracy_b: f64,
    /// `accuracy_a - accuracy_b`.
    pub difference: f64,
    /// 95 % interval of the difference, paired bootstrap over recordings.
    pub difference_ci: Interval,
    /// Windows `a` classifies correctly and `b` does not, averaged over every pairing of
    /// an `a` seed with a `b` seed (a count with one seed each).
    #[serde(serialize_with = "count")]
    pub only_a_correct: f64,
    /// Windows `b` classifies correctly and `a` does not, averaged likewise.
    #[serde(serialize_with = "count")]
    pub only_b_correct: f64,
    /// The clustered test over recordings (on seed-averaged discordance); its `p` is the
    /// raw p-value.
    pub clustered_mcnemar: ClusteredMcNemar,
    /// `clustered_mcnemar.p` adjusted by Holm's procedure over every comparison the board
    /// shows ([`holm`]); absent on a board written before the adjustment.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub p_holm: Option<f64>,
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
    clustered_from_sums(sum as f64, sum_sq as f64)
}

/// The clustered test on real-valued per-recording discordances `D_k` (module docs,
/// "Models over their seeds"): [`clustered_mcnemar`] when every `D_k` is `b_k − c_k`.
pub fn clustered_test(per_recording: &[f64]) -> ClusteredMcNemar {
    let sum: f64 = per_recording.iter().sum();
    let sum_sq: f64 = per_recording.iter().map(|d| d * d).sum();
    if per_recording.len() < 2 || sum_sq == 0.0 {
        return ClusteredMcNemar {
            statistic: 0.0,
            p: 1.0,
        };
    }
    clustered_from_sums(sum, sum_sq)
}

/// `X² = sum² / sum_sq` and its two-sided χ²(1) p-value.
fn clustered_from_sums(sum: f64, sum_sq: f64) -> ClusteredMcNemar {
    let statistic = sum * sum / sum_sq;
    ClusteredMcNemar {
        statistic,
        p: libm::erfc((statistic / 2.0).sqrt()),
    }
}

/// Holm's step-down adjustment of `p` (module docs): each p-value's adjusted value, in
/// the order given. Ties get the same adjusted value; every value lies in `[p_i, 1]`.
pub fn holm(p: &[f64]) -> Vec<f64> {
    let m = p.len();
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&i, &j| p[i].total_cmp(&p[j]).then(i.cmp(&j)));
    let mut adjusted = vec![0.0; m];
    let mut running = 0.0f64;
    for (rank, &i) in order.iter().enumerate() {
        running = running.max(((m - rank) as f64 * p[i]).min(1.0));
        adjusted[i] = running;
    }
    adjusted
}

/// One side of a comparison: a model's name, its entries (one per seed) and each seed's
/// decisions on the compared windows (`None` = declined, counted wrong).
#[derive(Debug, Clone, Copy)]
pub struct Side<'a> {
    /// The model's name.
    pub name: &'a str,
    /// Its entries' names, in seed order.
    pub entries: &'a [String],
    /// Each seed's decisions, one per window.
    pub seeds: &'a [&'a [Option<u16>]],
}

impl Side<'_> {
    /// Window `i`'s correctness averaged over the seeds, for every window.
    fn right(&self, truth: &[u16]) -> Vec<f64> {
        let s = self.seeds.len().max(1) as f64;
        (0..truth.len())
            .map(|i| {
                let right = self.seeds.iter().filter(|d| d[i] == Some(truth[i])).count();
                right as f64 / s
            })
            .collect()
    }
}

/// Compares model `a` with model `b` over their seeds at window length `window_s`
/// (module docs, "Models over their seeds"): `truth` is the true class of each window,
/// `groups` its recording. The interval is a paired bootstrap over recordings
/// ([`recording_bootstrap`], 95 %, `resamples` and `seed`): each resample scores both
/// models on the same drawn recordings. The p-value is [`clustered_test`] over the same
/// recordings (raw: [`holm`] adjusts a board's comparisons together). With one seed on
/// each side every figure is the single-entry comparison's ([`compare`]).
///
/// # Panics
/// When a side has no seed, or a seed's decisions or `groups` differ in length from
/// `truth` (a caller bug, not bad input).
pub fn compare_models(
    a: Side,
    b: Side,
    window_s: f64,
    truth: &[u16],
    groups: &[u32],
    resamples: usize,
    seed: u64,
) -> Comparison {
    let n = truth.len();
    for side in [&a, &b] {
        assert!(
            !side.seeds.is_empty() && side.seeds.iter().all(|d| d.len() == n),
            "compare: {} has {} seeds, {n} truths",
            side.name,
            side.seeds.len()
        );
    }
    assert_eq!(
        groups.len(),
        n,
        "compare: {n} truths, {} groups",
        groups.len()
    );
    let (xa, xb) = (a.right(truth), b.right(truth));
    let diff: Vec<f64> = xa.iter().zip(&xb).map(|(x, y)| x - y).collect();
    let only = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(x, y)| x * (1.0 - y)).sum::<f64>();
    let per_recording: Vec<f64> = group_members(groups)
        .iter()
        .map(|m| m.iter().map(|&i| diff[i]).sum())
        .collect();
    let mean = |v: &[f64]| {
        if n == 0 {
            0.0
        } else {
            v.iter().sum::<f64>() / n as f64
        }
    };
    let (accuracy_a, accuracy_b) = (mean(&xa), mean(&xb));
    let difference_ci = recording_bootstrap(groups, resamples, seed, 0.95, |idx| {
        if idx.is_empty() {
            0.0
        } else {
            idx.iter().map(|&i| diff[i]).sum::<f64>() / idx.len() as f64
        }
    });
    Comparison {
        a: a.name.to_string(),
        b: b.name.to_string(),
        entries_a: a.entries.to_vec(),
        entries_b: b.entries.to_vec(),
        window_s,
        windows: n,
        recordings: per_recording.len(),
        accuracy_a,
        accuracy_b,
        difference: accuracy_a - accuracy_b,
        difference_ci,
        only_a_correct: only(&xa, &xb),
        only_b_correct: only(&xb, &xa),
        clustered_mcnemar: clustered_test(&per_recording),
        p_holm: None,
    }
}

/// Compares entry `a` with entry `b` (names for the record): [`compare_models`] of two
/// models of one seed each, `dec_a` / `dec_b` their decisions on the same windows.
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
    let (ea, eb) = ([a.to_string()], [b.to_string()]);
    let (sa, sb) = ([dec_a], [dec_b]);
    compare_models(
        Side {
            name: a,
            entries: &ea,
            seeds: &sa,
        },
        Side {
            name: b,
            entries: &eb,
            seeds: &sb,
        },
        window_s,
        truth,
        groups,
        resamples,
        seed,
    )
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
        assert_eq!(
            (c.only_a_correct, c.only_b_correct, c.windows),
            (3.0, 1.0, 6)
        );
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
    fn holm_on_a_textbook_example() {
        // p = 0.01, 0.04, 0.03, 0.005 (m = 4), sorted 0.005, 0.01, 0.03, 0.04: multiplied
        // by 4, 3, 2, 1 gives 0.02, 0.03, 0.06, 0.04, and the running maximum makes the
        // last 0.06 (R's p.adjust(c(0.01, 0.04, 0.03, 0.005), "holm") = 0.03 0.06 0.06 0.02).
        let adj = holm(&[0.01, 0.04, 0.03, 0.005]);
        let want = [0.03, 0.06, 0.06, 0.02];
        for (got, want) in adj.iter().zip(want) {
            assert!((got - want).abs() < 1e-15, "{adj:?}");
        }
        // Capped at 1, ties share their value, one test is left alone, none is nothing.
        assert_eq!(holm(&[0.5, 0.9]), [1.0, 1.0]);
        assert_eq!(holm(&[0.02, 0.02, 0.5]), [0.06, 0.06, 0.5]);
        assert_eq!(holm(&[0.2]), [0.2]);
        assert!(holm(&[]).is_empty());
    }

    #[test]
    fn one_seed_each_reduces_to_the_single_entry_comparison() {
        let truth = [0u16, 1, 0, 1, 0, 1, 2, 2];
        let a = [
            Some(0),
            Some(1),
            Some(0),
            Some(1),
            Some(0),
            None,
            Some(2),
            Some(0),
        ];
        let b = [
            Some(0),
            Some(1),
            Some(1),
            Some(0),
            None,
            Some(1),
            Some(2),
            Some(2),
        ];
        let groups = [0, 0, 1, 1, 2, 2, 3, 3];
        let c = compare("A", "B", 2.0, &truth, &a, &b, &groups, 300, 9);
        // The clustered test on integer discordances is Durkalski's on the counts.
        let counts = [(0, 0), (2, 0), (1, 1), (0, 1)];
        assert_eq!(c.clustered_mcnemar, clustered_mcnemar(&counts));
        assert_eq!(
            clustered_test(&[0.0, 2.0, 0.0, -1.0]),
            clustered_mcnemar(&counts)
        );
        assert_eq!((c.only_a_correct, c.only_b_correct), (3.0, 2.0));
        assert!((c.accuracy_a - 6.0 / 8.0).abs() < 1e-15);
        assert_eq!(
            (c.entries_a.as_slice(), c.entries_b.as_slice()),
            (&["A".to_string()][..], &["B".to_string()][..])
        );
    }

    #[test]
    fn seeds_are_averaged_per_window_and_summed_per_recording() {
        // a: two seeds; b: one. Window correctness x^a = 1, 0.5, 0, 1; x^b = 1, 0, 1, 0.
        let truth = [0u16, 0, 1, 1];
        let (a1, a2) = (
            [Some(0), Some(0), Some(0), Some(1)],
            [Some(0), Some(1), Some(0), Some(1)],
        );
        let b1 = [Some(0), Some(1), Some(1), Some(0)];
        let groups = [0, 0, 1, 1];
        let names = (["a-s1".to_string(), "a-s2".to_string()], ["b".to_string()]);
        let sa: [&[Option<u16>]; 2] = [&a1, &a2];
        let sb: [&[Option<u16>]; 1] = [&b1];
        let side_a = Side {
            name: "a",
            entries: &names.0,
            seeds: &sa,
        };
        let side_b = Side {
            name: "b",
            entries: &names.1,
            seeds: &sb,
        };
        let c = compare_models(side_a, side_b, 1.0, &truth, &groups, 200, 3);
        // Accuracy = mean of the seeds' pooled accuracies: (0.75 + 0.5) / 2 = 0.625.
        assert!((c.accuracy_a - 0.625).abs() < 1e-15);
        assert!((c.accuracy_b - 0.5).abs() < 1e-15);
        // Only a: Σ x^a (1 − x^b) = 0 + 0.5 + 0 + 1; only b: 0 + 0 + 1 + 0.
        assert_eq!((c.only_a_correct, c.only_b_correct), (1.5, 1.0));
        // D = (0 + 0.5, −1 + 1) = (0.5, 0): X² = 0.25 / 0.25 = 1.
        assert_eq!(c.clustered_mcnemar, clustered_test(&[0.5, 0.0]));
        assert_eq!(c.clustered_mcnemar.statistic, 1.0);
        assert!((c.difference - 0.125).abs() < 1e-15);
        assert_eq!(c.p_holm, None);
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
