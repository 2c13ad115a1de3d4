//! Golden tests of the scorer and the paired comparison against independent Python
//! computations (`tests/python/ref_metrics.py`):
//!
//! - `terrabench_leaderboards::scoring::score` (paper 001 §IV: accuracy, per-class
//!   precision / recall / specificity / F1, macro-F1, balanced accuracy, confusion matrix)
//!   against scikit-learn on seeded random decisions: 5 classes, some windows declined, a
//!   class never predicted, one case with a class absent from the truth but predicted;
//!   every figure within 1e-12, counts exactly;
//! - macro-F1 and balanced accuracy pooled, per fold (`evaluate::scores`) and on a
//!   bootstrap resample (`metrics::Counts` of the resample) against scikit-learn's
//!   `f1_score` over the classes present and `balanced_accuracy_score`, on recordings of
//!   unequal sizes with folds that miss a class (predicted there or not) and declined
//!   windows, within 1e-9; and macro-F1 on a resample that misses a class over the fixed
//!   label set of the bootstrap (the classes of the whole truth) against
//!   `f1_score(..., labels=L, average="macro", zero_division=0)`;
//! - the clustered McNemar test over recordings (`compare::compare`) against numpy +
//!   `scipy.stats.chi2`: statistic and p-value within 1e-9, counts exactly, on unequal
//!   recordings, recordings without discordant windows, declined windows and the
//!   degenerate cases.
//!
//! `tests/python/ref_metrics.py` explains how a declined window is given to scikit-learn.

use serde_json::{json, Value};
use terrabench_core::rng::SplitRng;
use terrabench_e2e::{python_has, run_python_json};
use terrabench_leaderboards::compare::compare;
use terrabench_leaderboards::evaluate::scores;
use terrabench_leaderboards::metrics::{find, Counts, LabelSet, Metric, MACRO_F1};
use terrabench_leaderboards::scoring::{score, Metrics};
use terrabench_leaderboards::truth::{Truth, TruthWindow};

/// `n` windows of `k` classes (class `absent`, if any, never true); decisions right
/// about 60 % of the time, declined about 10 %, never the class `k - 1`.
fn case(seed: u64, n: usize, k: u16, absent: Option<u16>) -> (Vec<u16>, Vec<Option<u16>>) {
    let mut rng = SplitRng::new(seed);
    let truth: Vec<u16> = (0..n)
        .map(|_| loop {
            let t = rng.below(k as u64) as u16;
            if Some(t) != absent {
                break t;
            }
        })
        .collect();
    let pred = truth
        .iter()
        .map(|&t| match rng.below(10) {
            0 => None,
            1..=6 if t != k - 1 => Some(t),
            _ => Some(rng.below(k as u64 - 1) as u16),
        })
        .collect();
    (truth, pred)
}

/// The balanced accuracy metric.
fn balanced() -> &'static Metric {
    find("balanced_accuracy").expect("registered")
}

/// What `tests/python/ref_metrics.py` computes for `payload`.
fn reference(payload: Value) -> Value {
    run_python_json("ref_metrics.py", &payload)
}

fn close(what: &str, got: f64, want: &Value) {
    let want = want
        .as_f64()
        .unwrap_or_else(|| panic!("{what}: {want} is not a number"));
    assert!(
        (got - want).abs() <= 1e-12,
        "{what}: terrabench {got}, scikit-learn {want}"
    );
}

fn check(i: usize, m: &Metrics, r: &Value) {
    close(&format!("case {i} accuracy"), m.accuracy(), &r["accuracy"]);
    let f1 = m.figure(MACRO_F1).unwrap();
    close(&format!("case {i} macro-F1"), f1, &r["macro_f1"]);
    let ba = m.figure(balanced()).unwrap();
    close(
        &format!("case {i} balanced accuracy"),
        ba,
        &r["balanced_accuracy"],
    );
    for (c, cm) in m.per_class.iter().enumerate() {
        let at = |name: &str| format!("case {i} class {c} {name}");
        close(&at("precision"), cm.precision, &r["precision"][c]);
        close(&at("recall"), cm.recall, &r["recall"][c]);
        close(&at("f1"), cm.f1, &r["f1"][c]);
        close(&at("specificity"), cm.specificity, &r["specificity"][c]);
        assert_eq!(
            Some(cm.support as u64),
            r["support"][c].as_u64(),
            "{}",
            at("support")
        );
    }
    let confusion: Vec<Vec<usize>> = serde_json::from_value(r["confusion"].clone()).unwrap();
    assert_eq!(m.confusion, confusion, "case {i} confusion matrix");
}

#[test]
fn metrics_match_scikit_learn() {
    if !python_has(&["numpy", "sklearn"]) {
        return;
    }
    let k = 5u16;
    let classes: Vec<String> = (0..k).map(|c| format!("class-{c}")).collect();
    let cases = [
        case(1, 40, k, None),
        case(2, 257, k, None),
        case(3, 1000, k, None),
        case(4, 300, k, Some(2)),
        case(5, 7, k, None),
    ];
    let reference = reference(json!({
        "cases": cases.iter().map(|(t, p)| json!({"k": k, "truth": t, "pred": p})).collect::<Vec<_>>(),
    }));
    for (i, (truth, pred)) in cases.iter().enumerate() {
        let m = score(&classes, truth, pred);
        // The cases exercise what they should: declines, a never-predicted class.
        assert!(
            m.declined > 0 || truth.len() < 10,
            "case {i} has no declined window"
        );
        assert_eq!(m.per_class[k as usize - 1].precision, 0.0);
        assert_eq!(m.declined, pred.iter().filter(|p| p.is_none()).count());
        let only_predicted = (0..k as usize)
            .any(|c| m.per_class[c].support == 0 && m.confusion.iter().any(|row| row[c] > 0));
        assert_eq!(only_predicted, i == 3, "case {i}: a class only predicted");
        check(i, &m, &reference["cases"][i]);
    }
}

/// Windows cut from `recordings` recordings of unequal sizes (5–64 windows), one class per
/// recording as in Vulpi's runs (recording `r` holds class `r % k`) and recording `r` on
/// the test side of fold `r % folds`: with 10 recordings of 4 classes in 3 folds, fold 1
/// has no window of class 2 and fold 2 none of class 3.
struct Recorded {
    truth: Vec<u16>,
    fold: Vec<u32>,
    groups: Vec<u32>,
    /// Per recording, its share of right decisions in percent (a recording's difficulty,
    /// shared by the models deciding on it).
    skill: Vec<u64>,
    k: u16,
    folds: u32,
}

fn recorded(seed: u64, k: u16, recordings: u32, folds: u32) -> Recorded {
    let mut rng = SplitRng::new(seed);
    let mut w = Recorded {
        truth: Vec::new(),
        fold: Vec::new(),
        groups: Vec::new(),
        skill: Vec::new(),
        k,
        folds,
    };
    for r in 0..recordings {
        let size = 5 + rng.below(60) as usize;
        w.truth
            .extend(std::iter::repeat_n((r % k as u32) as u16, size));
        w.fold.extend(std::iter::repeat_n(r % folds, size));
        w.groups.extend(std::iter::repeat_n(r, size));
        w.skill.push(45 + rng.below(50));
    }
    w
}

impl Recorded {
    /// Decisions of one model: right at the recording's skill, declined 1 in 10, else a
    /// wrong class; with `unseen`, never a class that has no window in the fold (as a
    /// model that had no training window of it).
    fn decide(&self, seed: u64, unseen: bool) -> Vec<Option<u16>> {
        let mut rng = SplitRng::new(seed);
        let in_fold =
            |f: u32, c: u16| (0..self.truth.len()).any(|i| self.fold[i] == f && self.truth[i] == c);
        (0..self.truth.len())
            .map(|i| {
                let (t, f) = (self.truth[i], self.fold[i]);
                if rng.below(10) == 0 {
                    return None;
                }
                if rng.below(100) < self.skill[self.groups[i] as usize] {
                    return Some(t);
                }
                let wrong: Vec<u16> = (0..self.k)
                    .filter(|&c| c != t && (!unseen || in_fold(f, c)))
                    .collect();
                Some(wrong[rng.below(wrong.len() as u64) as usize])
            })
            .collect()
    }

    /// The truth of these windows, for `evaluate::scores`.
    fn truth(&self) -> Truth {
        Truth {
            benchmark_id: "sha256:golden".into(),
            dataset_content_hash: "sha256:golden".into(),
            classes: (0..self.k).map(|c| format!("class-{c}")).collect(),
            folds: self.folds as usize,
            window_s: 1.7,
            windows: (0..self.truth.len())
                .map(|i| TruthWindow {
                    id: i as u32,
                    fold: self.fold[i],
                    recording: format!("rec-{:02}", self.groups[i]),
                    start_ns: i as i64 * 100_000_000,
                    end_ns: i as i64 * 100_000_000 + 1_700_000_000,
                    label: self.truth[i],
                })
                .collect(),
        }
    }

    /// A bootstrap resample: as many recordings as there are, drawn with replacement,
    /// each contributing all its windows.
    fn resample(&self, seed: u64) -> Vec<usize> {
        let mut rng = SplitRng::new(seed);
        let n = self.skill.len() as u64;
        (0..n)
            .flat_map(|_| {
                let r = rng.below(n) as u32;
                (0..self.truth.len()).filter(move |&i| self.groups[i] == r)
            })
            .collect()
    }
}

/// Largest `|got - want|` over pairs, panicking past `tol`.
fn max_diff(what: &str, pairs: &[(f64, f64)], tol: f64) -> f64 {
    let mut worst = 0.0f64;
    for (i, &(got, want)) in pairs.iter().enumerate() {
        let d = (got - want).abs();
        assert!(d <= tol, "{what} {i}: terrabench {got}, Python {want}");
        worst = worst.max(d);
    }
    println!("{what}: {} values, max |difference| {worst:e}", pairs.len());
    worst
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{v} is not a number"))
}

/// The first resample of `w` (seeds from 40) that misses a class of the truth (one class
/// per recording, so some do): where the label set matters.
fn missing_a_class(w: &Recorded) -> Vec<usize> {
    (40..1040)
        .map(|seed| w.resample(seed))
        .find(|s| (0..w.k).any(|c| s.iter().all(|&j| w.truth[j] != c)))
        .expect("a resample that misses a class")
}

#[test]
fn macro_f1_and_balanced_accuracy_pooled_per_fold_and_resampled_match_scikit_learn() {
    if !python_has(&["numpy", "sklearn"]) {
        return;
    }
    // (windows, decisions): folds missing a class that is never predicted there; the
    // same with the class predicted; more classes and recordings.
    let a = recorded(11, 4, 10, 3);
    let b = recorded(12, 4, 10, 3);
    let c = recorded(13, 5, 17, 4);
    let cases = [
        (&a, a.decide(1, true)),
        (&b, b.decide(2, false)),
        (&c, c.decide(3, true)),
    ];
    let subsets: Vec<Vec<usize>> = cases.iter().map(|(w, _)| missing_a_class(w)).collect();
    let payload: Vec<Value> = cases
        .iter()
        .zip(&subsets)
        .map(|((w, d), subset)| {
            json!({"k": w.k, "truth": w.truth, "pred": d, "fold": w.fold, "subset": subset})
        })
        .collect();
    let reference = reference(json!({"cases": [], "folded": payload}));
    let (mut pairs, mut absent, mut absent_but_predicted) = (Vec::new(), 0, 0);
    let (mut balanced_pairs, ba) = (Vec::new(), balanced());
    let mut fixed_pairs = Vec::new();
    for (i, (w, d)) in cases.iter().enumerate() {
        let r = &reference["folded"][i];
        let s = scores(&w.truth(), d);
        assert_eq!(s.ci.units, w.skill.len(), "case {i}: recordings resampled");
        let subset = &subsets[i];
        let counts = Counts::of(w.k as usize, subset.iter().map(|&i| (w.truth[i], d[i])));
        for (metric, r, pairs) in [
            (MACRO_F1, r, &mut pairs),
            (ba, &r["balanced"], &mut balanced_pairs),
        ] {
            pairs.push((s.pooled.figure(metric).unwrap(), num(&r["pooled"])));
            for (f, m) in s.folds.iter().enumerate() {
                pairs.push((m.figure(metric).unwrap(), num(&r["folds"][f])));
            }
            pairs.push((metric.value(&counts), num(&r["subset"])));
        }
        let mut fixed = vec![false; w.k as usize];
        w.truth.iter().for_each(|&t| fixed[t as usize] = true);
        let over = counts.clone().over(LabelSet::Fixed(fixed));
        fixed_pairs.push((MACRO_F1.value(&over), num(&r["fixed"])));
        for m in &s.folds {
            for c in 0..w.k as usize {
                let predicted: usize = m.confusion.iter().map(|row| row[c]).sum();
                absent += usize::from(m.per_class[c].support + predicted == 0);
                absent_but_predicted += usize::from(m.per_class[c].support == 0 && predicted > 0);
            }
        }
        assert!(d.contains(&None), "case {i} has declined windows");
    }
    assert!(
        absent > 0 && absent_but_predicted > 0,
        "{absent} / {absent_but_predicted}"
    );
    max_diff("macro-F1 pooled / per fold / resample", &pairs, 1e-9);
    max_diff(
        "balanced accuracy pooled / per fold / resample",
        &balanced_pairs,
        1e-9,
    );
    max_diff(
        "macro-F1 of a resample over the fixed label set",
        &fixed_pairs,
        1e-9,
    );
}

/// Two entries' decisions on the same windows, grouped into recordings.
struct Paired<'a> {
    truth: &'a [u16],
    a: &'a [Option<u16>],
    b: &'a [Option<u16>],
    groups: &'a [u32],
}

impl Paired<'_> {
    fn json(&self) -> Value {
        json!({"truth": self.truth, "a": self.a, "b": self.b, "groups": self.groups})
    }
}

#[test]
fn clustered_mcnemar_matches_numpy_and_scipy() {
    if !python_has(&["numpy", "scipy"]) {
        return;
    }
    let w = recorded(21, 4, 18, 5);
    let (a, b) = (w.decide(5, false), w.decide(6, false));
    // b equals a on every even recording: those have no discordant window.
    let half: Vec<Option<u16>> = (0..a.len())
        .map(|i| {
            if w.groups[i].is_multiple_of(2) {
                a[i]
            } else {
                b[i]
            }
        })
        .collect();
    let big = recorded(22, 4, 40, 5);
    let (big_a, big_b) = (big.decide(7, true), big.decide(8, false));
    let one_rec = vec![0u32; w.truth.len()];
    let singletons: Vec<u32> = (0..w.truth.len() as u32).collect();
    // b_k = c_k in both recordings (discordant windows, no net difference): p = 1.
    let even = (vec![0u16; 6], vec![0u32, 0, 0, 0, 1, 1]);
    let ea = [Some(0), None, Some(0), None, Some(0), Some(1)];
    let eb = [Some(1), Some(0), Some(0), None, None, Some(0)];
    let on = |truth, a, b, groups| Paired {
        truth,
        a,
        b,
        groups,
    };
    let cases = [
        on(&w.truth, &a, &b, &w.groups),
        on(&w.truth, &a, &half, &w.groups),
        on(&w.truth, &a, &a, &w.groups),
        on(&big.truth, &big_a, &big_b, &big.groups),
        on(&w.truth, &a, &b, &one_rec),
        on(&w.truth, &a, &b, &singletons),
        on(&even.0, &ea, &eb, &even.1),
    ];
    let payload: Vec<Value> = cases.iter().map(Paired::json).collect();
    let reference = reference(json!({"cases": [], "paired": payload}));
    let (mut stats, mut ps) = (Vec::new(), Vec::new());
    for (i, p) in cases.iter().enumerate() {
        let r = &reference["paired"][i];
        let c = compare("a", "b", 1.7, p.truth, p.a, p.b, p.groups, 10, 1);
        let counts = [c.recordings as f64, c.only_a_correct, c.only_b_correct];
        let want = ["recordings", "only_a", "only_b"].map(|k| r[k].as_u64().unwrap() as f64);
        assert_eq!(counts, want, "case {i}: recordings, only a, only b correct");
        let test = c.clustered_mcnemar;
        stats.push((test.statistic, num(&r["statistic"])));
        ps.push((test.p, num(&r["p"])));
    }
    // The cases exercise what they should: a real difference, the degenerate p = 1 ones.
    assert!(ps[0].1 < 1.0 && ps[3].1 < 1.0);
    assert_eq!([ps[2].1, ps[4].1, ps[6].1], [1.0; 3]);
    max_diff("clustered McNemar statistic", &stats, 1e-9);
    max_diff("clustered McNemar p-value", &ps, 1e-9);
}
