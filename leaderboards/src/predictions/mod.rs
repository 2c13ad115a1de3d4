//! Prediction files (Parquet; documented in `docs/results-format.md`): one row per test
//! window: `window_id` u32, `fold` u32, `recording` utf8, `start_ns` i64, `end_ns` i64,
//! `label` utf8 (true class, checked against the truth), `predicted` utf8 nullable (null =
//! the model declined), then one float column `p_<class>` per class (nullable as a whole:
//! a file may carry only labels). Key-value metadata `terrabench.benchmark_id`,
//! `terrabench.dataset_content_hash`, `terrabench.model`, `terrabench.window_s`,
//! `terrabench.classes` (JSON list) identify what the file is for. Rows are written sorted
//! by window id; readers accept any order.
//!
//! A file without a `predicted` column gives probabilities only; its decisions are their
//! argmax ([`PredictionSet::decisions_given`]). Readers are lenient about what other
//! tools write (signed or 64-bit integer ids, `float64` probabilities, large or
//! dictionary-encoded strings, optional columns left out); a CSV with the same columns is
//! accepted for hand-made submissions. Whether the rows are *right* (every window once,
//! probabilities a distribution) is [`crate::evaluate`]'s job, not the reader's.
//!
//! This module holds the types and what both readers share (columns by role, the
//! probability columns, turning columns into rows); `parquet.rs` and `csv.rs` hold the
//! two formats.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

mod csv;
mod parquet;

pub use self::csv::read_csv;
pub use self::parquet::{read_batches, read_parquet, write_parquet};

/// Metadata key of [`PredictionsMeta::benchmark_id`].
pub const META_BENCHMARK_ID: &str = "terrabench.benchmark_id";
/// Metadata key of [`PredictionsMeta::dataset_content_hash`].
pub const META_DATASET_CONTENT_HASH: &str = "terrabench.dataset_content_hash";
/// Metadata key of [`PredictionsMeta::model`].
pub const META_MODEL: &str = "terrabench.model";
/// Metadata key of [`PredictionsMeta::window_s`] (a JSON number).
pub const META_WINDOW_S: &str = "terrabench.window_s";
/// Metadata key of [`PredictionsMeta::classes`] (a JSON list of strings).
pub const META_CLASSES: &str = "terrabench.classes";

/// Prefix of the probability columns (`p_<class>`).
pub const PROBABILITY_PREFIX: &str = "p_";

/// What a prediction file says it is for (Parquet key-value metadata).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PredictionsMeta {
    /// Benchmark id the predictions were made for.
    pub benchmark_id: Option<String>,
    /// Content hash of the dataset the model saw.
    pub dataset_content_hash: Option<String>,
    /// Model name.
    pub model: Option<String>,
    /// Window length (s).
    pub window_s: Option<f64>,
    /// Class names, in the order of the probability columns.
    pub classes: Vec<String>,
}

/// One window's prediction.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// Window id (see [`crate::truth::TruthWindow::id`]).
    pub window_id: u32,
    /// Fold the prediction belongs to.
    pub fold: u32,
    /// Recording (informative; checked against the truth when present).
    pub recording: Option<String>,
    /// Window start (ns), when present.
    pub start_ns: Option<i64>,
    /// Window end (ns), when present.
    pub end_ns: Option<i64>,
    /// True class name as the producer saw it (checked against the truth when present).
    pub label: Option<String>,
    /// Decision: a class name, or `None` where the model declined (or gave only
    /// probabilities; then the decision is their argmax).
    pub predicted: Option<String>,
    /// Probability per class, in [`PredictionsMeta::classes`] order, when given.
    pub probabilities: Option<Vec<f32>>,
}

/// A whole prediction file.
#[derive(Debug, Clone, PartialEq)]
pub struct PredictionSet {
    /// Metadata.
    pub meta: PredictionsMeta,
    /// Rows.
    pub rows: Vec<Prediction>,
    /// True when the file has a `predicted` column: a null there is a declined window.
    /// False when it has none: each row's decision is the argmax of its probabilities.
    pub decisions_given: bool,
}

/// Maps an I/O error on `path` to [`Error::Io`].
fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The first window where two prediction sets of the same benchmark differ (its id,
/// fold, recording and span, and both decisions with their top probability), then how
/// many windows differ, how many of them in their decision, and the largest difference
/// of any probability; or `None` when every row is equal: what a failed reproduction
/// reports. (Equal decisions with probabilities apart in their last bits is the same model
/// computed with another rounding, e.g. another CPU's vector kernels; a forged or
/// different model differs in its decisions.)
pub fn first_difference(a: &PredictionSet, b: &PredictionSet) -> Option<String> {
    differences(a, b).map(|d| d.text)
}

/// How two prediction files of one benchmark differ ([`differences`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Differences {
    /// In words, as [`first_difference`] gives it.
    pub text: String,
    /// Whether every window has the same decision (and both files the same windows).
    pub decisions_equal: bool,
    /// The largest difference of any probability of any window (0 when no row gives
    /// probabilities in both).
    pub max_probability: f32,
}

/// How `a` and `b` differ, or `None` when every row is equal ([`first_difference`]).
pub fn differences(a: &PredictionSet, b: &PredictionSet) -> Option<Differences> {
    let describe = |p: &Prediction| {
        let top = p
            .probabilities
            .as_ref()
            .and_then(|v| v.iter().copied().reduce(f32::max))
            .map_or(String::new(), |v| format!(" (p = {v:.4})"));
        format!("{}{top}", p.predicted.as_deref().unwrap_or("declined"))
    };
    if a.rows.len() != b.rows.len() {
        return Some(Differences {
            text: format!(
                "{} windows in one, {} in the other",
                a.rows.len(),
                b.rows.len()
            ),
            decisions_equal: false,
            max_probability: 0.0,
        });
    }
    let (mut rows, mut decisions, mut max_dp) = (0usize, 0usize, 0f32);
    let mut first = None;
    for (x, y) in a.rows.iter().zip(&b.rows) {
        if x == y {
            continue;
        }
        rows += 1;
        decisions += usize::from(x.predicted != y.predicted || x.window_id != y.window_id);
        if let (Some(p), Some(q)) = (&x.probabilities, &y.probabilities) {
            max_dp = p
                .iter()
                .zip(q)
                .fold(max_dp, |m, (u, v)| m.max((u - v).abs()));
        }
        first.get_or_insert_with(|| {
            format!(
                "window {} (fold {}, {} [{}, {}) ns): {} in one, {} in the other",
                x.window_id,
                x.fold,
                x.recording.as_deref().unwrap_or("?"),
                x.start_ns.unwrap_or(0),
                x.end_ns.unwrap_or(0),
                describe(x),
                describe(y)
            )
        });
    }
    first.map(|first| Differences {
        text: format!(
            "{first}; {rows} of {} windows differ, {decisions} in their decision, \
             probabilities by at most {max_dp:.1e}",
            a.rows.len()
        ),
        decisions_equal: decisions == 0,
        max_probability: max_dp,
    })
}

/// Reads a prediction file, Parquet (`.parquet`) or CSV (`.csv`), by its extension.
pub fn read(path: &Path) -> Result<PredictionSet> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("parquet") => read_parquet(path),
        Some("csv") => read_csv(path),
        _ => Err(Error::format(
            path,
            "not a prediction file: the name must end in .parquet or .csv",
        )),
    }
}

/// Integer values of one column, `None` where null.
type Integers = Vec<Option<i128>>;
/// String values of one column, `None` where null.
type Strings = Vec<Option<String>>;

/// The columns of a prediction file, by role, whatever the source format.
#[derive(Default)]
struct Columns {
    window_id: Integers,
    fold: Integers,
    recording: Option<Strings>,
    start_ns: Option<Integers>,
    end_ns: Option<Integers>,
    label: Option<Strings>,
    predicted: Option<Strings>,
    /// One per class, in class order.
    probabilities: Vec<Vec<Option<f64>>>,
}

impl Columns {
    /// Empty columns for a file whose optional columns are those `present` says it has,
    /// with `probabilities` probability columns.
    fn new(present: impl Fn(&str) -> bool, probabilities: usize) -> Columns {
        Columns {
            recording: present("recording").then(Vec::new),
            start_ns: present("start_ns").then(Vec::new),
            end_ns: present("end_ns").then(Vec::new),
            label: present("label").then(Vec::new),
            predicted: present("predicted").then(Vec::new),
            probabilities: vec![Vec::new(); probabilities],
            ..Columns::default()
        }
    }

    /// The optional integer columns by name, in the order the readers fill them.
    fn optional_integers(&mut self) -> [(&'static str, Option<&mut Integers>); 2] {
        [
            ("start_ns", self.start_ns.as_mut()),
            ("end_ns", self.end_ns.as_mut()),
        ]
    }

    /// The optional string columns by name, in the order the readers fill them.
    fn optional_strings(&mut self) -> [(&'static str, Option<&mut Strings>); 3] {
        [
            ("recording", self.recording.as_mut()),
            ("label", self.label.as_mut()),
            ("predicted", self.predicted.as_mut()),
        ]
    }
}

/// The `p_<class>` columns among `names` (column names in order): class name and column
/// index of each.
fn probability_names<'a>(names: impl Iterator<Item = &'a str>) -> Vec<(String, usize)> {
    names
        .enumerate()
        .filter_map(|(i, n)| {
            n.strip_prefix(PROBABILITY_PREFIX)
                .map(|c| (c.to_string(), i))
        })
        .collect()
}

/// Orders the `p_<class>` columns found (`found`: class name → column index) by
/// `classes`, or by the found order when `classes` is empty; returns the class names and
/// the column index of each.
fn probability_columns(
    path: &Path,
    classes: &[String],
    found: &[(String, usize)],
) -> Result<(Vec<String>, Vec<usize>)> {
    if classes.is_empty() {
        return Ok(found.iter().cloned().unzip());
    }
    if found.is_empty() {
        return Ok((classes.to_vec(), Vec::new()));
    }
    let by_name: BTreeMap<&str, usize> = found.iter().map(|(c, i)| (c.as_str(), *i)).collect();
    let mut idx = Vec::with_capacity(classes.len());
    for c in classes {
        let i = by_name.get(c.as_str()).ok_or_else(|| {
            Error::format(
                path,
                format!("class {c:?} of the metadata has no column {PROBABILITY_PREFIX}{c}"),
            )
        })?;
        idx.push(*i);
    }
    if let Some((c, _)) = found.iter().find(|(c, _)| !classes.contains(c)) {
        return Err(Error::format(
            path,
            format!(
                "column {PROBABILITY_PREFIX}{c} is not one of the metadata's classes {classes:?}"
            ),
        ));
    }
    Ok((classes.to_vec(), idx))
}

/// Row `i`'s probabilities from the probability columns: all given, or none (`None`);
/// `Err` with the message when only some are null.
fn row_probabilities(
    columns: &[Vec<Option<f64>>],
    i: usize,
) -> std::result::Result<Option<Vec<f32>>, String> {
    if columns.is_empty() {
        return Ok(None);
    }
    let vals: Vec<Option<f64>> = columns.iter().map(|c| c[i]).collect();
    match vals.iter().filter(|v| v.is_none()).count() {
        0 => Ok(Some(vals.iter().map(|v| v.unwrap_or(0.0) as f32).collect())),
        k if k == vals.len() => Ok(None),
        k => Err(format!(
            "{k} of {} probabilities are null (give all or none)",
            vals.len()
        )),
    }
}

/// Builds the rows from role columns; `row_name` says how to name row `i` in messages
/// ("row 3" for Parquet, "line 5" for CSV).
fn assemble(
    path: &Path,
    meta: PredictionsMeta,
    cols: Columns,
    row_name: impl Fn(usize) -> String,
) -> Result<PredictionSet> {
    let n = cols.window_id.len();
    let bad = |i: usize, what: String| Error::format(path, format!("{}: {what}", row_name(i)));
    let u32_of = |i: usize, name: &str, v: Option<i128>| -> Result<u32> {
        let v = v.ok_or_else(|| bad(i, format!("{name} is null")))?;
        u32::try_from(v).map_err(|_| bad(i, format!("{name} {v} is not in 0..=4294967295")))
    };
    let i64_of = |i: usize, name: &str, v: Option<i128>| -> Result<Option<i64>> {
        v.map(|v| i64::try_from(v).map_err(|_| bad(i, format!("{name} {v} does not fit i64"))))
            .transpose()
    };
    let decisions_given = cols.predicted.is_some();
    let mut rows = Vec::with_capacity(n);
    for i in 0..n {
        let window_id = u32_of(i, "window_id", cols.window_id[i])?;
        let fold = u32_of(i, "fold", cols.fold[i])?;
        let start_ns = i64_of(i, "start_ns", cols.start_ns.as_ref().and_then(|c| c[i]))?;
        let end_ns = i64_of(i, "end_ns", cols.end_ns.as_ref().and_then(|c| c[i]))?;
        let probabilities = row_probabilities(&cols.probabilities, i).map_err(|e| bad(i, e))?;
        let s = |c: &Option<Strings>| c.as_ref().and_then(|c| c[i].clone());
        rows.push(Prediction {
            window_id,
            fold,
            recording: s(&cols.recording),
            start_ns,
            end_ns,
            label: s(&cols.label),
            predicted: s(&cols.predicted),
            probabilities,
        });
    }
    Ok(PredictionSet {
        meta,
        rows,
        decisions_given,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set(rows: &[(&str, [f32; 2])]) -> PredictionSet {
        PredictionSet {
            meta: PredictionsMeta {
                classes: vec!["A".into(), "B".into()],
                ..PredictionsMeta::default()
            },
            rows: rows
                .iter()
                .enumerate()
                .map(|(i, (c, p))| Prediction {
                    window_id: i as u32,
                    fold: 0,
                    recording: Some("r".into()),
                    start_ns: Some(0),
                    end_ns: Some(1),
                    label: None,
                    predicted: Some(c.to_string()),
                    probabilities: Some(p.to_vec()),
                })
                .collect(),
            decisions_given: true,
        }
    }

    #[test]
    fn a_difference_says_how_many_windows_and_decisions_differ() {
        let a = set(&[("A", [0.9, 0.1]), ("A", [0.8, 0.2]), ("B", [0.4, 0.6])]);
        assert_eq!(first_difference(&a, &a), None);
        // Window 1: the same decision, probabilities 0.25e-6 apart; window 2: another decision.
        let b = set(&[
            ("A", [0.9, 0.1]),
            ("A", [0.80000025, 0.19999975]),
            ("A", [0.6, 0.4]),
        ]);
        let d = first_difference(&a, &b).unwrap();
        assert!(
            d.starts_with("window 1 (fold 0, r [0, 1) ns): A (p = 0.8000) in one"),
            "{d}"
        );
        assert!(
            d.ends_with(
                "2 of 3 windows differ, 1 in their decision, probabilities by at most 2.0e-1"
            ),
            "{d}"
        );
        let c = set(&[("A", [0.9, 0.1])]);
        assert_eq!(
            first_difference(&a, &c).unwrap(),
            "3 windows in one, 1 in the other"
        );
    }

    #[test]
    fn unknown_extension_is_a_clear_error() {
        let e = read(Path::new("preds.json")).unwrap_err().to_string();
        assert!(
            e.contains("preds.json") && e.contains(".parquet or .csv"),
            "{e}"
        );
    }
}
