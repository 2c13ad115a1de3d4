//! What makes a split file valid, checked rather than assumed: a file may be edited and
//! re-hashed by hand, so neither its order nor its disjointness is taken on trust.
//!
//! [`verify`] checks the file on its own: folds numbered 0, 1, … as its parameters say;
//! in each fold, no empty segment, no segment twice, and train, validation and test
//! pairwise disjoint (no shared instant of any recording), found by a merge walk over
//! sorted copies of the lists, so lists may come in any order; every listed segment in
//! exactly one test fold; excluded segments in no list; for `grouped`, no recording on
//! two sides of a fold. The checks against the dataset are in `coverage.rs`; both report
//! a [`SplitError`] that names the fold, the lists and the segment.

use std::collections::{BTreeSet, HashMap};

use super::{Protocol, Segment, SplitFile};
use crate::manifest::SensorKind;

/// Why a split file is refused. Segments are named in their display form
/// (`RECORDING [start, end) ns (CLASS)`).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SplitError {
    /// The file lists another number of folds than its parameters say.
    #[error("the file lists {listed} folds, its parameters say {expected}")]
    FoldCount {
        /// Folds in the file.
        listed: usize,
        /// `params.folds`.
        expected: usize,
    },
    /// Folds are not numbered 0, 1, … in file order.
    #[error("fold at position {position} has index {index}: folds are numbered 0, 1, … in order")]
    FoldIndex {
        /// Position in the file.
        position: usize,
        /// The index it claims.
        index: usize,
    },
    /// A segment whose end is not after its start.
    #[error("fold {fold}: {list} segment {segment} is empty (its end is not after its start)")]
    Empty {
        /// Fold index.
        fold: usize,
        /// List name.
        list: &'static str,
        /// The segment.
        segment: String,
    },
    /// The same segment twice in one list.
    #[error("fold {fold}: segment {segment} is listed twice in {list}")]
    Repeated {
        /// Fold index.
        fold: usize,
        /// List name.
        list: &'static str,
        /// The segment.
        segment: String,
    },
    /// The same segment in two lists of one fold.
    #[error("fold {fold}: segment {segment} is in both {first} and {second}")]
    Shared {
        /// Fold index.
        fold: usize,
        /// First list.
        first: &'static str,
        /// Second list.
        second: &'static str,
        /// The segment.
        segment: String,
    },
    /// Two lists of one fold share an instant of a recording.
    #[error("fold {fold}: {first} segment {a} and {second} segment {b} overlap")]
    Overlap {
        /// Fold index.
        fold: usize,
        /// First list.
        first: &'static str,
        /// Its segment.
        a: String,
        /// Second list.
        second: &'static str,
        /// Its segment.
        b: String,
    },
    /// Grouped protocol: a recording on two sides of a fold.
    #[error(
        "fold {fold}: recording {recording} is in both {first} and {second} (grouped protocol)"
    )]
    Recording {
        /// Fold index.
        fold: usize,
        /// Recording id.
        recording: String,
        /// First list.
        first: &'static str,
        /// Second list.
        second: &'static str,
    },
    /// A listed segment not tested in exactly one fold.
    #[error("segment {segment} is in {count} test folds, expected exactly one")]
    TestCount {
        /// The segment.
        segment: String,
        /// Test folds listing it.
        count: usize,
    },
    /// An excluded segment that a fold lists anyway (or overlaps).
    #[error("excluded segment {segment} overlaps fold {fold} {list} segment {listed}")]
    Excluded {
        /// The excluded segment.
        segment: String,
        /// Fold index.
        fold: usize,
        /// List name.
        list: &'static str,
        /// The listed segment.
        listed: String,
    },
    /// The split's clock sensor is not the dataset's.
    #[error("the split cuts on the {split} clock, the dataset's clock sensor is {dataset}")]
    Clock {
        /// The split's clock sensor.
        split: SensorKind,
        /// The dataset's.
        dataset: SensorKind,
    },
    /// The split's class list is not the dataset's.
    #[error("the split lists classes {split:?}, the dataset has {dataset:?}")]
    Classes {
        /// The split's.
        split: Vec<String>,
        /// The dataset's.
        dataset: Vec<String>,
    },
    /// The split's own parameters do not fit the dataset.
    #[error("the split's parameters do not fit the dataset: {0}")]
    Parameters(String),
    /// A segment of a recording the dataset does not have.
    #[error("{at} segment {segment} names a recording the dataset does not have")]
    UnknownRecording {
        /// Where it is listed.
        at: Listed,
        /// The segment.
        segment: String,
    },
    /// A segment that lies in no label interval of the dataset.
    #[error("{at} segment {segment} lies in no labelled span of the dataset")]
    Unlabelled {
        /// Where it is listed.
        at: Listed,
        /// The segment.
        segment: String,
    },
    /// A segment whose class is not the dataset's label there.
    #[error(
        "{at} segment {segment} is labelled {class} in the split, {dataset_class} in the dataset"
    )]
    Relabelled {
        /// Where it is listed.
        at: Listed,
        /// The segment.
        segment: String,
        /// Its class in the split.
        class: String,
        /// The dataset's label over it.
        dataset_class: String,
    },
    /// A listed segment the protocol does not cut from the dataset.
    #[error(
        "{at} segment {segment} is not a segment the {protocol} protocol cuts from the dataset"
    )]
    NotProtocol {
        /// Where it is listed.
        at: Listed,
        /// The segment.
        segment: String,
        /// Protocol name.
        protocol: &'static str,
    },
    /// A segment of the protocol in none of a fold's lists, and not excluded.
    #[error(
        "fold {fold}: segment {segment} of the {protocol} protocol is in none of train, \
         validation and test (an unlisted segment is not training data: list it, or name it \
         in `excluded`)"
    )]
    Missing {
        /// Fold index.
        fold: usize,
        /// The segment.
        segment: String,
        /// Protocol name.
        protocol: &'static str,
    },
    /// A segment of the protocol listed more than once by a fold (excluded counting once).
    #[error("fold {fold}: segment {segment} appears {times} times in its lists and `excluded`, expected once")]
    Relisted {
        /// Fold index.
        fold: usize,
        /// The segment.
        segment: String,
        /// Appearances.
        times: usize,
    },
}

impl SplitError {
    /// True when the rule broken keeps one side of a fold from seeing another's data
    /// (the same instant, or under the grouped protocol the same recording, on two sides
    /// of a fold): a leak, which the audit refuses too, rather than a malformed file.
    pub fn is_leak(&self) -> bool {
        match self {
            SplitError::Shared { .. }
            | SplitError::Overlap { .. }
            | SplitError::Recording { .. } => true,
            SplitError::FoldCount { .. }
            | SplitError::FoldIndex { .. }
            | SplitError::Empty { .. }
            | SplitError::Repeated { .. }
            | SplitError::TestCount { .. }
            | SplitError::Excluded { .. }
            | SplitError::Clock { .. }
            | SplitError::Classes { .. }
            | SplitError::Parameters(_)
            | SplitError::UnknownRecording { .. }
            | SplitError::Unlabelled { .. }
            | SplitError::Relabelled { .. }
            | SplitError::NotProtocol { .. }
            | SplitError::Missing { .. }
            | SplitError::Relisted { .. } => false,
        }
    }
}

/// Where a segment is listed: a list of a fold, or the file's `excluded` list.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Listed {
    /// Fold index; `None` for the excluded list.
    pub fold: Option<usize>,
    /// List name (`train`, `validation`, `test`, `excluded`).
    pub list: &'static str,
}

impl std::fmt::Display for Listed {
    /// `fold 3: test`, or `excluded`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.fold {
            Some(i) => write!(f, "fold {i}: {}", self.list),
            None => f.write_str(self.list),
        }
    }
}

/// A fold's three lists with their names.
pub(super) fn lists(fold: &super::Fold) -> [(&'static str, &[Segment]); 3] {
    [
        ("train", &fold.train),
        ("validation", &fold.validation),
        ("test", &fold.test),
    ]
}

/// A sorted copy of a list (references).
fn sorted(list: &[Segment]) -> Vec<&Segment> {
    let mut v: Vec<&Segment> = list.iter().collect();
    v.sort_unstable();
    v
}

/// See [`SplitFile::verify`].
pub(super) fn verify(split: &SplitFile) -> Result<(), SplitError> {
    if split.folds.len() != split.params.folds {
        return Err(SplitError::FoldCount {
            listed: split.folds.len(),
            expected: split.params.folds,
        });
    }
    let mut tested: HashMap<&Segment, usize> = HashMap::new();
    for (position, fold) in split.folds.iter().enumerate() {
        if fold.index != position {
            return Err(SplitError::FoldIndex {
                position,
                index: fold.index,
            });
        }
        let sorted_lists = lists(fold).map(|(name, list)| (name, sorted(list)));
        for (name, list) in &sorted_lists {
            check_list(fold.index, name, list)?;
        }
        for (a, first) in sorted_lists.iter().enumerate() {
            for second in &sorted_lists[a + 1..] {
                check_disjoint(fold.index, first, second)?;
                if split.params.protocol == Protocol::Grouped {
                    check_recordings(fold.index, first, second)?;
                }
            }
        }
        for seg in &fold.test {
            *tested.entry(seg).or_default() += 1;
        }
    }
    for fold in &split.folds {
        for (_, list) in lists(fold) {
            if let Some(seg) = list.iter().find(|s| tested.get(s) != Some(&1)) {
                return Err(SplitError::TestCount {
                    segment: seg.to_string(),
                    count: tested.get(seg).copied().unwrap_or(0),
                });
            }
        }
    }
    check_excluded(split)
}

/// No empty segment and no segment twice in one sorted list.
fn check_list(fold: usize, list: &'static str, sorted: &[&Segment]) -> Result<(), SplitError> {
    if let Some(s) = sorted.iter().find(|s| s.end_ns <= s.start_ns) {
        return Err(SplitError::Empty {
            fold,
            list,
            segment: s.to_string(),
        });
    }
    if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
        return Err(SplitError::Repeated {
            fold,
            list,
            segment: w[0].to_string(),
        });
    }
    Ok(())
}

/// Two sorted lists of one fold share no instant.
fn check_disjoint(
    fold: usize,
    (first, a): &(&'static str, Vec<&Segment>),
    (second, b): &(&'static str, Vec<&Segment>),
) -> Result<(), SplitError> {
    match first_overlap(a, b) {
        None => Ok(()),
        Some((x, y)) if x == y => Err(SplitError::Shared {
            fold,
            first,
            second,
            segment: x.to_string(),
        }),
        Some((x, y)) => Err(SplitError::Overlap {
            fold,
            first,
            a: x.to_string(),
            second,
            b: y.to_string(),
        }),
    }
}

/// Grouped protocol: two lists of one fold share no recording.
fn check_recordings(
    fold: usize,
    (first, a): &(&'static str, Vec<&Segment>),
    (second, b): &(&'static str, Vec<&Segment>),
) -> Result<(), SplitError> {
    let in_a: BTreeSet<&str> = a.iter().map(|s| s.recording.as_str()).collect();
    match b.iter().find(|s| in_a.contains(s.recording.as_str())) {
        Some(s) => Err(SplitError::Recording {
            fold,
            recording: s.recording.clone(),
            first,
            second,
        }),
        None => Ok(()),
    }
}

/// Excluded segments: none empty or twice, none overlapping a listed segment.
fn check_excluded(split: &SplitFile) -> Result<(), SplitError> {
    if split.excluded.is_empty() {
        return Ok(());
    }
    let excluded = sorted(&split.excluded);
    for fold in &split.folds {
        check_list(fold.index, "excluded", &excluded)?;
        for (list, segments) in lists(fold) {
            if let Some((x, y)) = first_overlap(&excluded, &sorted(segments)) {
                return Err(SplitError::Excluded {
                    segment: x.to_string(),
                    fold: fold.index,
                    list,
                    listed: y.to_string(),
                });
            }
        }
    }
    Ok(())
}

/// First pair of overlapping segments between two lists sorted by (recording, start): a
/// merge walk that always advances the segment ending first, which finds an overlap
/// whenever there is one (lists of non-empty segments, overlapping among themselves or
/// not).
fn first_overlap<'a>(a: &[&'a Segment], b: &[&'a Segment]) -> Option<(&'a Segment, &'a Segment)> {
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        if a[i].overlaps(b[j]) {
            return Some((a[i], b[j]));
        }
        if (&a[i].recording, a[i].end_ns) <= (&b[j].recording, b[j].end_ns) {
            i += 1;
        } else {
            j += 1;
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seg(r: &str, s: i64, e: i64) -> Segment {
        Segment {
            recording: r.into(),
            start_ns: s,
            end_ns: e,
            class: "C".into(),
        }
    }

    #[test]
    fn overlap_walk_finds_overlaps_in_sorted_copies_of_any_order() {
        let a = [seg("r", 0, 100), seg("r", 10, 20), seg("s", 0, 5)];
        let b = [seg("s", 4, 9), seg("r", 30, 40)];
        let (sa, sb) = (sorted(&a), sorted(&b));
        assert_eq!(first_overlap(&sa, &sb), Some((&a[0], &b[1])));
        let c = [seg("r", 100, 200), seg("s", 5, 6)];
        assert_eq!(
            first_overlap(&sa, &sorted(&c)),
            None,
            "touching is not overlapping"
        );
        let d = [seg("q", 0, 1000), seg("s", 4, 5)];
        assert_eq!(first_overlap(&sa, &sorted(&d)), Some((&a[2], &d[1])));
    }

    #[test]
    fn lists_refuse_empty_and_repeated_segments() {
        let e = [seg("r", 5, 5)];
        assert!(matches!(
            check_list(1, "train", &sorted(&e)),
            Err(SplitError::Empty { fold: 1, .. })
        ));
        let twice = [seg("r", 0, 5), seg("r", 9, 10), seg("r", 0, 5)];
        let err = check_list(2, "test", &sorted(&twice)).unwrap_err();
        assert_eq!(
            err.to_string(),
            "fold 2: segment r [0, 5) ns (C) is listed twice in test"
        );
        assert!(
            !err.is_leak(),
            "a repeated segment is malformed, not a leak"
        );
    }

    #[test]
    fn sides_sharing_an_instant_are_a_leak() {
        let fitted = seg("r", 0, 60);
        let train = ("train", vec![&fitted]);
        let (same, later) = (seg("r", 0, 60), seg("r", 50, 100));
        for (test, shared) in [(&same, true), (&later, false)] {
            let err = check_disjoint(0, &train, &("test", vec![test])).unwrap_err();
            assert!(err.is_leak(), "{err}");
            assert_eq!(matches!(err, SplitError::Shared { .. }), shared, "{err}");
        }
        let apart = seg("r", 60, 100);
        assert!(check_disjoint(0, &train, &("test", vec![&apart])).is_ok());
    }
}
