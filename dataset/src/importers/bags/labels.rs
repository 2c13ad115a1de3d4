//! Labels of bags: the sidecar CSV `bag,start_s,end_s,terrain` (seconds from the bag's
//! first mapped stamp, half-open `[start_s, end_s)`) or one class for every bag, and
//! their clipping to a recording's span.

use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

use super::Labels;
use crate::error::{Error, Result};
use crate::importers::csv::read_sidecar_csv;
use crate::manifest::Skipped;
use crate::time::{ns_to_seconds, parse_seconds_to_ns};

/// One label of a bag: half-open `[start, end)` in ns from the bag start, its class, and
/// the sidecar line it came from (0 for a whole-bag label).
#[derive(Debug, Clone)]
pub(super) struct BagLabel {
    pub start: i64,
    pub end: i64,
    pub class: String,
    pub line: usize,
}

/// Labels per bag (relative path), sorted by start.
pub(super) type BagLabels = BTreeMap<String, Vec<BagLabel>>;

/// The labels of the bags `(relative path, path)`; a CSV line naming another bag, with
/// times that are not numbers, ending before it starts, with an empty terrain, or
/// overlapping another line's interval of the same bag is an error naming the line. A
/// whole-bag label ends at `i64::MAX`.
pub(super) fn read_labels(labels: &Labels, bags: &[(String, PathBuf)]) -> Result<BagLabels> {
    let mut out: BagLabels = BTreeMap::new();
    match labels {
        Labels::None => {}
        Labels::Whole(class) => {
            for (rel, _) in bags {
                out.entry(rel.clone()).or_default().push(BagLabel {
                    start: 0,
                    end: i64::MAX,
                    class: class.clone(),
                    line: 0,
                });
            }
        }
        Labels::Csv(path) => {
            let known: BTreeSet<&str> = bags.iter().map(|b| b.0.as_str()).collect();
            for (n, f) in read_sidecar_csv(path, &["bag", "start_s", "end_s", "terrain"])? {
                if !known.contains(f[0].as_str()) {
                    return Err(Error::parse(
                        path,
                        n,
                        format!("bag {:?} is not among the converted bags", f[0]),
                    ));
                }
                let secs = |s: &str, what: &str| {
                    parse_seconds_to_ns(s).ok_or_else(|| {
                        Error::parse(path, n, format!("{what} {s:?} is not a number"))
                    })
                };
                let (start, end) = (secs(&f[1], "start_s")?, secs(&f[2], "end_s")?);
                if end < start {
                    return Err(Error::parse(
                        path,
                        n,
                        format!("end_s {} is before start_s {}", f[2], f[1]),
                    ));
                }
                if f[3].is_empty() {
                    return Err(Error::parse(path, n, "empty terrain"));
                }
                let [bag, _, _, terrain]: [String; 4] = f.try_into().expect("4 fields checked");
                out.entry(bag).or_default().push(BagLabel {
                    start,
                    end,
                    class: terrain,
                    line: n,
                });
            }
            for (bag, rows) in out.iter_mut() {
                rows.sort_by_key(|l| (l.start, l.line));
                if let Some(w) = rows.windows(2).find(|w| w[1].start < w[0].end) {
                    return Err(Error::parse(
                        path,
                        w[1].line.max(w[0].line),
                        format!(
                            "the interval of bag {bag:?} overlaps the one on line {}",
                            w[1].line.min(w[0].line)
                        ),
                    ));
                }
            }
        }
    }
    Ok(out)
}

/// How label `[start, end)` (ns from the bag start) meets a recording's span.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Fit {
    /// Wholly inside: kept as it is (absolute ns).
    Inside(i64, i64),
    /// Reaching past the span on one side or both: kept in part (absolute ns).
    Clipped(i64, i64),
    /// `start = end`: nothing to keep.
    Empty,
    /// No overlap with the span.
    Outside,
}

/// How label `[start, end)` (ns from the bag start `base_ns`, `end = i64::MAX` for "to
/// the end", which is never a clip) fits the recording span `[span_start, span_end)`.
pub(super) fn fit(
    base_ns: i64,
    (span_start, span_end): (i64, i64),
    (start, end): (i64, i64),
) -> Fit {
    if start == end {
        return Fit::Empty;
    }
    let (abs_start, abs_end) = (
        base_ns.saturating_add(start),
        if end == i64::MAX {
            span_end
        } else {
            base_ns.saturating_add(end)
        },
    );
    let (lo, hi) = (abs_start.max(span_start), abs_end.min(span_end));
    if hi <= lo {
        Fit::Outside
    } else if end == i64::MAX || (lo, hi) == (abs_start, abs_end) {
        Fit::Inside(lo, hi)
    } else {
        Fit::Clipped(lo, hi)
    }
}

/// What labelling the bags left out or cut, for the manifest: labels dropped (wholly
/// outside their bag, or empty) go to `import.skipped`, labels kept in part to
/// `import.clipped`; the CLI prints both as warnings.
#[derive(Debug, Default)]
pub(super) struct LabelReport {
    /// Labels left out, with why.
    pub skipped: Vec<Skipped>,
    /// Labels kept in part, with what was cut.
    pub clipped: Vec<Skipped>,
}

impl LabelReport {
    /// Files label `l` of bag `rel` under the way it fits the bag's span (`base_ns` its
    /// first stamp; `labels_file` the sidecar, when the labels came from one).
    pub fn note(
        &mut self,
        labels_file: Option<&std::path::Path>,
        rel: &str,
        base_ns: i64,
        span: (i64, i64),
        l: &BagLabel,
        fit: Fit,
    ) {
        // The texts are built for a label that is noted only (most fit inside).
        let label = || {
            let (start, end) = (ns_to_seconds(l.start), ns_to_seconds(l.end));
            format!("label {:?} [{start}, {end}) s", l.class)
        };
        let samples = || {
            format!(
                "its samples span [0, {}) s",
                ns_to_seconds(span.1 - base_ns)
            )
        };
        let (list, reason) = match fit {
            Fit::Inside(..) => return,
            Fit::Empty => (
                &mut self.skipped,
                format!(
                    "{} of bag {rel} is empty (start_s = end_s): dropped",
                    label()
                ),
            ),
            Fit::Outside => (
                &mut self.skipped,
                format!(
                    "{} lies outside bag {rel} ({}): dropped",
                    label(),
                    samples()
                ),
            ),
            Fit::Clipped(lo, hi) => (
                &mut self.clipped,
                format!(
                    "{} reaches past bag {rel} ({}): kept as [{}, {}) s",
                    label(),
                    samples(),
                    ns_to_seconds(lo - base_ns),
                    ns_to_seconds(hi - base_ns)
                ),
            ),
        };
        let path = match labels_file {
            Some(file) => format!("{}:{}", file.display(), l.line),
            None => rel.to_string(),
        };
        list.push(Skipped { path, reason });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const S: i64 = 1_000_000_000;

    #[test]
    fn fit_tells_inside_clipped_empty_and_outside_apart() {
        // A bag starting at 100 s whose samples span [100 s, 102 s).
        let (base, span) = (100 * S, (100 * S, 102 * S));
        assert_eq!(fit(base, span, (0, S)), Fit::Inside(100 * S, 101 * S));
        assert_eq!(fit(base, span, (S, 5 * S)), Fit::Clipped(101 * S, 102 * S));
        assert_eq!(fit(base, span, (-S, S)), Fit::Clipped(100 * S, 101 * S));
        assert_eq!(fit(base, span, (S, S)), Fit::Empty);
        assert_eq!(fit(base, span, (3 * S, 4 * S)), Fit::Outside);
        // Half-open: a label starting where the samples end holds none of them.
        assert_eq!(fit(base, span, (2 * S, 3 * S)), Fit::Outside);
        // "To the end" is the whole span, never a clip.
        assert_eq!(
            fit(base, span, (0, i64::MAX)),
            Fit::Inside(100 * S, 102 * S)
        );
    }

    #[test]
    fn the_report_files_drops_and_clips_apart() {
        let (base, span) = (0, (0, 2 * S));
        let label = |start, end| BagLabel {
            start,
            end,
            class: "GRASS".into(),
            line: 7,
        };
        let mut report = LabelReport::default();
        let file = std::path::Path::new("labels.csv");
        for (start, end) in [(0, S), (S, 3 * S), (S, S), (5 * S, 6 * S)] {
            let l = label(start, end);
            report.note(
                Some(file),
                "a.mcap",
                base,
                span,
                &l,
                fit(base, span, (start, end)),
            );
        }
        assert_eq!(report.clipped.len(), 1);
        assert!(report.clipped[0].reason.contains("kept as [1, 2) s"));
        assert_eq!(report.clipped[0].path, "labels.csv:7");
        assert_eq!(report.skipped.len(), 2);
        assert!(report.skipped[0].reason.contains("is empty"));
        assert!(report.skipped[1].reason.contains("lies outside bag a.mcap"));
    }
}
