//! The board figures: each one a [`Metric`] defined once (id, name, definition, citation,
//! direction, display format) and computed from one per-class count summary ([`Counts`]:
//! per class the windows decided right, the windows it holds and the windows decided as it,
//! plus the windows scored). A scored set's counts are taken once, and every metric is
//! computed from them: pooled and per fold ([`crate::scoring::score`]), and on each
//! resample of the recording bootstrap ([`bootstrap_intervals`]: every interval-bearing
//! metric's interval from the same resamples).
//!
//! Results and boards store the figures keyed by metric id ([`Figures`]), so a metric
//! added here does not invalidate a file written before it (`docs/results-format.md`,
//! "Figures and schema").
//!
//! A new metric is one file in this folder with its `METRIC` (module docs citing the paper
//! and equation it implements) and its line in [`ALL`] (with the `mod` line above it).

mod accuracy;
mod balanced_accuracy;
mod figures;
mod macro_f1;

use std::cmp::Ordering;

pub use figures::{Figure, Figures};

use crate::bootstrap::{recording_bootstrap_each, Interval};

/// Every board figure, in the order results and boards show them.
pub static ALL: &[&Metric] = &[
    &accuracy::METRIC,
    &macro_f1::METRIC,
    &balanced_accuracy::METRIC,
];

/// Pooled accuracy: the figure boards rank by, the one the paired comparisons, the fold
/// dispersion and the plots are about.
pub static ACCURACY: &Metric = &accuracy::METRIC;

/// Macro-F1, the mean per-class F1.
pub static MACRO_F1: &Metric = &macro_f1::METRIC;

/// Which way a metric improves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// A larger value is better (accuracy, F1).
    HigherIsBetter,
    /// A smaller value is better (an error rate).
    LowerIsBetter,
}

/// How a figure is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// As a percentage with two decimals (`0.8447` → `84.47`, the unit `%` in the header).
    Percent,
    /// As a fraction with three decimals (`0.845`).
    Fraction,
}

/// One board figure, defined once.
#[derive(Debug)]
pub struct Metric {
    /// Key of the figure in `results.json` and `board.json` (`accuracy`).
    pub id: &'static str,
    /// Name as tables and text show it (`macro-F1`).
    pub name: &'static str,
    /// What it is, in one sentence (the boards' legend).
    pub definition: &'static str,
    /// Where it is defined (paper and section or equation).
    pub citation: &'static str,
    /// Which way it improves.
    pub direction: Direction,
    /// How it is shown.
    pub format: Format,
    /// Whether it gets a 95 % interval from the recording bootstrap.
    pub interval: bool,
    /// Whether every `results.json` and `board.json` stores it (the figures of schema
    /// version 1): a file without it is refused. A metric added later is not required: a
    /// file written before it lacks it, which is no error.
    pub required: bool,
    /// Its value on a scored set.
    pub compute: fn(&Counts) -> f64,
}

/// Metrics are the same when their ids are (ids are unique in [`ALL`]).
impl PartialEq for Metric {
    fn eq(&self, other: &Metric) -> bool {
        self.id == other.id
    }
}

impl Eq for Metric {}

impl Metric {
    /// The metric's value on the scored set `counts`.
    pub fn value(&self, counts: &Counts) -> f64 {
        (self.compute)(counts)
    }

    /// Order of two values of this metric, the better one first (`Less` when `a` is
    /// better), so sorting by it ranks best first.
    pub fn rank(&self, a: f64, b: f64) -> Ordering {
        match self.direction {
            Direction::HigherIsBetter => b.total_cmp(&a),
            Direction::LowerIsBetter => a.total_cmp(&b),
        }
    }
}

/// The metric of id `id`, if this build knows it.
pub fn find(id: &str) -> Option<&'static Metric> {
    ALL.iter().copied().find(|m| m.id == id)
}

/// The classes macro-F1 averages over.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LabelSet {
    /// The classes the scored windows hold, truly or as a decision (pooled and per fold).
    Present,
    /// A fixed set, `true` for each class in it: the classes of the benchmark's test
    /// truth, the same in every bootstrap resample (a class no drawn window holds scores
    /// F1 = 0, as scikit-learn's `labels=` with `zero_division=0`).
    Fixed(Vec<bool>),
}

/// The per-class counts of a scored set, from which every metric is computed. A declined
/// window counts in its true class's support and in no class's predictions.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Counts {
    /// Per class, windows of the class decided as it (true positives).
    pub tp: Vec<usize>,
    /// Per class, windows whose true class it is.
    pub support: Vec<usize>,
    /// Per class, windows decided as it.
    pub predicted: Vec<usize>,
    /// Windows scored, declined ones included.
    pub windows: usize,
    /// The classes macro-F1 averages over.
    pub labels: LabelSet,
}

impl Counts {
    /// Counts of the `(truth, decision)` pairs over `classes` classes (`None`: declined).
    pub fn of(classes: usize, pairs: impl IntoIterator<Item = (u16, Option<u16>)>) -> Counts {
        let mut c = Counts {
            tp: vec![0; classes],
            support: vec![0; classes],
            predicted: vec![0; classes],
            windows: 0,
            labels: LabelSet::Present,
        };
        for (t, p) in pairs {
            let t = t as usize;
            c.windows += 1;
            c.support[t] += 1;
            if let Some(p) = p {
                c.predicted[p as usize] += 1;
                c.tp[t] += usize::from(p as usize == t);
            }
        }
        c
    }

    /// Counts of a confusion matrix `confusion[true][decided]` whose last column counts
    /// declined windows.
    pub fn from_confusion(confusion: &[Vec<usize>]) -> Counts {
        let k = confusion.len();
        Counts {
            tp: (0..k).map(|c| confusion[c][c]).collect(),
            support: confusion.iter().map(|row| row.iter().sum()).collect(),
            predicted: (0..k)
                .map(|c| confusion.iter().map(|row| row[c]).sum())
                .collect(),
            windows: confusion.iter().flatten().sum(),
            labels: LabelSet::Present,
        }
    }

    /// The same counts with macro-F1 over `labels`.
    pub fn over(self, labels: LabelSet) -> Counts {
        Counts { labels, ..self }
    }

    /// Whether macro-F1 averages over class `c`: the class is in the fixed set, or (with
    /// [`LabelSet::Present`]) some scored window holds it, truly or as a decision.
    pub fn in_label_set(&self, c: usize) -> bool {
        match &self.labels {
            LabelSet::Present => self.support[c] + self.predicted[c] > 0,
            LabelSet::Fixed(set) => set.get(c).copied().unwrap_or(false),
        }
    }

    /// Windows decided right.
    pub fn correct(&self) -> usize {
        self.tp.iter().sum()
    }

    /// Windows declined (scored, decided as no class).
    pub fn declined(&self) -> usize {
        self.windows - self.predicted.iter().sum::<usize>()
    }

    /// Precision of class `c`: TP / (TP + FP), 0 when nothing was decided as it.
    pub fn precision(&self, c: usize) -> f64 {
        ratio(self.tp[c], self.predicted[c])
    }

    /// Recall (sensitivity) of class `c`: TP / (TP + FN), 0 when it has no window.
    pub fn recall(&self, c: usize) -> f64 {
        ratio(self.tp[c], self.support[c])
    }

    /// F1 of class `c`, the harmonic mean of its precision and recall; 0 when both are 0.
    pub fn f1(&self, c: usize) -> f64 {
        let (p, r) = (self.precision(c), self.recall(c));
        if p + r == 0.0 {
            0.0
        } else {
            2.0 * p * r / (p + r)
        }
    }

    /// The mean of `f` over the classes `keep` holds for, in class order; 0 when it holds
    /// for none (the per-class averages: macro-F1, balanced accuracy).
    pub fn mean_over(&self, keep: impl Fn(usize) -> bool, f: impl Fn(usize) -> f64) -> f64 {
        let (sum, n) = (0..self.support.len())
            .filter(|&c| keep(c))
            .fold((0.0, 0usize), |(sum, n), c| (sum + f(c), n + 1));
        if n == 0 {
            0.0
        } else {
            sum / n as f64
        }
    }

    /// Specificity of class `c`: TN / (TN + FP) over the windows of other classes.
    pub fn specificity(&self, c: usize) -> f64 {
        let negatives = self.windows - self.support[c];
        let fp = self.predicted[c] - self.tp[c];
        ratio(negatives - fp, negatives)
    }
}

/// `a / b`, 0 when `b` is 0 (the zero-division rule of every ratio here, as
/// scikit-learn's `zero_division=0`).
pub(crate) fn ratio(a: usize, b: usize) -> f64 {
    if b == 0 {
        0.0
    } else {
        a as f64 / b as f64
    }
}

/// The interval of every interval-bearing metric at coverage `level` from one recording
/// bootstrap ([`recording_bootstrap_each`]: `groups`, `resamples`, `seed`): each resample's
/// [`Counts`] are taken once by `counts` (given the resample's window indices) and every
/// metric is computed from them, so all intervals come from the same resamples. The
/// caller fixes macro-F1's classes in `counts` ([`Counts::over`] a [`LabelSet::Fixed`]),
/// so every resample averages over the same classes.
pub fn bootstrap_intervals(
    groups: &[u32],
    resamples: usize,
    seed: u64,
    level: f64,
    counts: impl Fn(&[usize]) -> Counts,
) -> Figures<Interval> {
    let with: Vec<&'static Metric> = ALL.iter().copied().filter(|m| m.interval).collect();
    let bounds = recording_bootstrap_each(groups, resamples, seed, level, |idx| {
        let c = counts(idx);
        with.iter().map(|m| m.value(&c)).collect()
    });
    Figures::from_pairs(with.into_iter().zip(bounds))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_are_unique_and_found() {
        for (i, m) in ALL.iter().enumerate() {
            assert!(ALL[..i].iter().all(|o| o.id != m.id), "{} twice", m.id);
            assert_eq!(find(m.id).map(|f| f.id), Some(m.id));
        }
        assert!(find("no such figure").is_none());
        assert!(ACCURACY.required && MACRO_F1.required);
    }

    #[test]
    fn counts_of_pairs_equal_counts_of_their_confusion() {
        // truth a a a b b c; decided a b (declined) b b a.
        let pairs = [
            (0, Some(0)),
            (0, Some(1)),
            (0, None),
            (1, Some(1)),
            (1, Some(1)),
            (2, Some(0)),
        ];
        let c = Counts::of(3, pairs);
        let confusion = vec![vec![1, 1, 0, 1], vec![0, 2, 0, 0], vec![1, 0, 0, 0]];
        assert_eq!(c, Counts::from_confusion(&confusion));
        assert_eq!((c.correct(), c.declined(), c.windows), (3, 1, 6));
        assert_eq!((c.precision(0), c.recall(0)), (0.5, 1.0 / 3.0));
        assert_eq!((c.precision(2), c.recall(2), c.f1(2)), (0.0, 0.0, 0.0));
        assert_eq!(c.specificity(1), 0.75);
    }

    #[test]
    fn rank_puts_the_better_value_first() {
        assert_eq!(ACCURACY.rank(0.9, 0.8), Ordering::Less);
        let error = Metric {
            direction: Direction::LowerIsBetter,
            ..accuracy::METRIC
        };
        assert_eq!(error.rank(0.9, 0.8), Ordering::Greater);
    }
}
