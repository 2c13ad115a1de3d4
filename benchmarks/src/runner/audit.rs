//! `terrabench audit TASK`: the leakage checks a task must pass before anything is scored
//! (overlapping windows on two sides, statistics from test data, a recording on two sides
//! of a grouped fold). Nothing in the files is taken on
//! trust: a split file can be edited and re-hashed, so it is checked on its own and
//! against the dataset.
//!
//! 1. The split file is intact (its own hash) and valid on its own
//!    ([`SplitFile::verify`]): lists in any order, train / validation / test pairwise
//!    disjoint in every fold, no segment twice in a fold, each segment tested once.
//! 2. The split matches the dataset ([`SplitFile::check_against`]): every segment carries
//!    the dataset's label over it, and every fold lists each segment the protocol cuts
//!    from the manifest with the split's own parameters exactly once, unless the file
//!    excludes it.
//! 3. No two recordings share raw samples ([`terrabench_dataset::duplicates`]) where one
//!    copy is tested and the other fitted on (train or validation) in some fold; pairs
//!    that share content on one side only are reported.
//! 4. No test window shares a raw sample with a training or validation window, and no
//!    validation window with a training window, at every window length and fold (checked
//!    on the windows themselves: two windows can share a sample only if their half-open
//!    time spans in the same recording intersect).
//! 5. Normalization statistics are training-only: the task's policy (the only one a task
//!    file can name, [`crate::task::TrainingOnly`]), and the rows the runner hands to
//!    `fit` in every fold, rechecked against the split file ([`super::fit_rows`]; the
//!    runner repeats the check before every fit).
//! 6. Under the grouped protocol, no recording is on two sides of a fold.
//!
//! Reported, not refused: the partition protocol's adjacency ([`SplitFile::adjacency`]).

use std::collections::HashMap;
use std::fmt;
use std::time::{Duration, Instant};

use anyhow::{anyhow, bail, Context, Result};
use serde::Serialize;
use terrabench_dataset::duplicates::{self, SharedPair};
use terrabench_dataset::splits::{FoldSides, Protocol, SpanIndex, SplitError};
use terrabench_dataset::{Dataset, SensorKind};

use super::fit_rows::check_fit_rows;
use super::{Prepared, Side};
use crate::task::Task;

/// What the audit checked, per window length.
#[derive(Debug, Serialize)]
pub struct AuditWindow {
    /// Window length (s).
    pub window_s: f64,
    /// Windows cut.
    pub windows: usize,
    /// Per fold: (train, validation, test) windows.
    pub folds: Vec<(usize, usize, usize)>,
}

/// Two recordings that share raw samples, never on a fitted and a tested side of one
/// fold at once: reported, not refused.
pub type SharedContent = duplicates::SharedRecordings;

/// A passed audit.
#[derive(Debug, Serialize)]
pub struct AuditReport {
    /// Benchmark id.
    pub benchmark_id: String,
    /// Checks that passed, in words.
    pub checks: Vec<String>,
    /// Per window length.
    pub windows: Vec<AuditWindow>,
    /// Partition protocol: fraction of test partitions touching a training partition of
    /// the same recording in their fold ([`SplitFile::adjacency`]); `None` for grouped.
    pub adjacency: Option<f64>,
    /// Recordings that share raw samples without crossing a fold's sides.
    pub shared_content: Vec<SharedContent>,
}

/// `imu, wheel`.
fn sensor_names(sensors: &[SensorKind]) -> String {
    let names: Vec<&str> = sensors.iter().map(|s| s.name()).collect();
    names.join(", ")
}

/// Why [`audit`] refused a task: the first violation found, with the message the CLI
/// prints (this type adds nothing to it). Callers that sort errors by kind (the Python
/// package raises `AuditError` for these) find it with `anyhow::Error::downcast_ref`.
#[derive(Debug)]
pub struct AuditRefusal(pub anyhow::Error);

impl fmt::Display for AuditRefusal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&self.0, f)
    }
}

impl std::error::Error for AuditRefusal {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.0.source()
    }
}

/// True when `e` refuses a task because its data would leak between the sides of a fold:
/// the audit refused it ([`AuditRefusal`]), or its split file was refused on reading for
/// a leak (two sides sharing an instant, or under the grouped protocol a recording:
/// [`SplitError::is_leak`]) rather than for being malformed. The one rule by which the
/// Python package raises `AuditError` rather than `Error`.
pub fn is_leak(e: &anyhow::Error) -> bool {
    e.chain().any(|cause| {
        cause.is::<AuditRefusal>()
            || matches!(
                cause.downcast_ref::<terrabench_dataset::Error>(),
                Some(terrabench_dataset::Error::Split { error, .. })
                    if error.downcast_ref::<SplitError>().is_some_and(SplitError::is_leak)
            )
    })
}

/// Runs every check on `prepared` (one per window length of `task`); errors name the
/// first violation found, as an [`AuditRefusal`].
pub fn audit(task: &Task, prepared: &[(f64, Prepared)]) -> Result<AuditReport> {
    checks(task, prepared, None).map_err(|e| AuditRefusal(e).into())
}

/// [`audit`] with the content scan (check 3) done by a pass that read every recording
/// anyway ([`SampleHashing::add`]), so the dataset is read once for both.
pub fn audit_scanned(
    task: &Task,
    prepared: &[(f64, Prepared)],
    scan: SampleHashing,
) -> Result<AuditReport> {
    checks(task, prepared, Some(scan)).map_err(|e| AuditRefusal(e).into())
}

/// The raw samples of a task's recordings hashed for check 3 ([`duplicates::Scanner`]),
/// recording by recording, by the audit itself or by a pass that reads them for their
/// windows' values ([`super::columns::TaskWindows`]); it times its own hashing.
pub struct SampleHashing {
    scanner: duplicates::Scanner,
    recordings: usize,
    spent: Duration,
}

impl SampleHashing {
    /// An empty scan of `task`'s dataset.
    pub fn new(task: &Task) -> SampleHashing {
        SampleHashing {
            scanner: duplicates::Scanner::new(&task.manifest),
            recordings: 0,
            spent: Duration::ZERO,
        }
    }

    /// Hashes one recording, loaded whole (every sensor, every sample).
    pub fn add(&mut self, part: &Dataset) {
        let started = Instant::now();
        self.scanner.add(part);
        self.recordings += 1;
        self.spent += started.elapsed();
    }
}

/// The checks of [`audit`], on `scan` if given (else scanning here).
fn checks(
    task: &Task,
    prepared: &[(f64, Prepared)],
    scan: Option<SampleHashing>,
) -> Result<AuditReport> {
    let what = task
        .path
        .as_ref()
        .map_or("ad-hoc task".into(), |p| format!("task {}", p.display()));
    let split = &task.split;
    split
        .verify()
        .map_err(|e| anyhow!("audit of {what}: split file is not intact: {e}"))?;
    let cut = split
        .check_against(&task.manifest)
        .map_err(|e| anyhow!("audit of {what}: the split does not match the dataset: {e}"))?;
    let (shared_content, content_check) =
        check_content(task, scan).with_context(|| format!("audit of {what}"))?;
    let grouped = matches!(split.params.protocol, Protocol::Grouped);
    let windows = prepared
        .iter()
        .map(|(window_s, p)| {
            let at = format!("audit of {what}: MW {window_s} s");
            audit_windows(task, *window_s, p, &at)
        })
        .collect::<Result<Vec<_>>>()?;
    let mut checks = vec![
        "split file intact and valid: in every fold train, validation and test share no \
         instant (lists compared as sorted copies), no segment twice, each tested once"
            .to_string(),
        format!(
            "split matches the dataset: every segment carries the dataset's label, and every \
             fold lists each of the {cut} segments the {} protocol cuts exactly once ({} \
             excluded)",
            split.params.protocol.name(),
            split.excluded.len()
        ),
        content_check,
        "no test window shares a raw sample with a training or validation window".to_string(),
        "no validation window shares a raw sample with a training window".to_string(),
        "normalization is training-only: the task's policy, and in every fold the rows handed \
         to fit are exactly the fold's train rows (plus validation for models fitted on it) \
         with no test row, rechecked against the split file here and before every fit"
            .to_string(),
    ];
    if grouped {
        checks.push("grouped protocol: every recording is on one side of each fold".into());
    }
    Ok(AuditReport {
        benchmark_id: task.benchmark.id.clone(),
        checks,
        windows,
        adjacency: split.adjacency(),
        shared_content,
    })
}

/// The window checks of one window length, fold by fold (`at` names the task and length).
fn audit_windows(task: &Task, window_s: f64, p: &Prepared, at: &str) -> Result<AuditWindow> {
    let grouped = matches!(task.split.params.protocol, Protocol::Grouped);
    let mut folds = Vec::new();
    for (fi, fold) in task.split.folds.iter().enumerate() {
        let rows = |s: Side| p.rows(fi, s);
        let (tr, va, te) = (rows(Side::Train), rows(Side::Validation), rows(Side::Test));
        let at = format!("{at}, fold {}", fold.index);
        check_overlaps(task, p, &at, [&tr, &va, &te])?;
        if grouped {
            check_grouped(task, p, &at, [&tr, &va, &te])?;
        }
        for uses_validation in [false, true] {
            check_fit_rows(p, fold, &p.fold_rows(fi, uses_validation), uses_validation)
                .with_context(|| format!("{at}: normalization"))?;
        }
        folds.push((tr.len(), va.len(), te.len()));
    }
    Ok(AuditWindow {
        window_s,
        windows: p.len(),
        folds,
    })
}

/// Refuses a pair of recordings sharing raw samples (`scan`, or hashed here recording by
/// recording: [`duplicates::scan_stored`]) where one copy is tested and the other fitted
/// on in some fold. Returns the other sharing pairs and the check's line for the report.
fn check_content(task: &Task, scan: Option<SampleHashing>) -> Result<(Vec<SharedContent>, String)> {
    let m = &task.manifest;
    let started = Instant::now();
    let (scan, spent) = match scan {
        Some(scanned) => {
            if scanned.recordings != m.recordings.len() {
                bail!(
                    "internal error (a bug in terrabench, please report it): the content scan \
                     hashed {} of the {} recordings",
                    scanned.recordings,
                    m.recordings.len()
                );
            }
            (scanned.scanner.finish(), scanned.spent)
        }
        None => {
            let scan = duplicates::scan_stored(&task.root, m).with_context(|| {
                format!("hashing the raw samples of dataset {}", task.root.display())
            })?;
            (scan, Duration::ZERO)
        }
    };
    let sides = FoldSides::new(&task.split);
    let id = |r: u32| m.recordings[r as usize].id.clone();
    let mut shared = Vec::new();
    for pair in &scan.pairs {
        if let Some(c) = pair.crossing(m, &sides) {
            let b = &c.block;
            bail!(
                "recordings {} and {} share raw samples ({}): in fold {} the {} block \
                 [{}, {}) ns of {} is on {} and its copy [{}, {}) ns of {} on {}. Make the \
                 split again with `terrabench split`, which keeps recordings that share \
                 samples on one side of every fold, or drop the copy from the dataset with \
                 `terrabench convert --exclude-recording ID`",
                id(pair.a),
                id(pair.b),
                pair_size(pair),
                task.split.folds[c.fold].index,
                b.sensor,
                b.a.start_ns,
                b.a.end_ns,
                id(pair.a),
                c.a_sides,
                b.b.start_ns,
                b.b.end_ns,
                id(pair.b),
                c.b_sides
            );
        }
        shared.push(SharedContent::new(m, pair));
    }
    let line = format!(
        "no two recordings share raw samples across a fold's fitted and test sides ({} \
         samples of {} sensors hashed, {} blocks compared, in {:.0} ms; {} pairs share \
         content on one side only)",
        scan.samples,
        m.sensors.len(),
        scan.blocks,
        (spent + started.elapsed()).as_secs_f64() * 1e3,
        shared.len()
    );
    Ok((shared, line))
}

/// `120 blocks, 9600 samples of imu, wheel`.
fn pair_size(pair: &SharedPair) -> String {
    format!(
        "{} blocks, {} samples of {}",
        pair.blocks.len(),
        pair.samples(),
        sensor_names(&pair.sensors())
    )
}

/// No test window shares a sample with a training or validation window, and no
/// validation window with a training window (`sides`: train, validation, test rows).
fn check_overlaps(task: &Task, p: &Prepared, at: &str, sides: [&[usize]; 3]) -> Result<()> {
    let [tr, va, te] = sides;
    let spans = |rows: &[usize]| {
        SpanIndex::new(rows.iter().map(|&i| {
            let w = &p.windows[i];
            (w.recording, w.start_ns, w.end_ns, ())
        }))
    };
    let (train, validation) = (spans(tr), spans(va));
    let recordings = &task.manifest.recordings;
    for (checked, against, names) in [
        (
            te,
            [&train, &validation],
            ["test", "training", "validation"],
        ),
        (va, [&train, &train], ["validation", "training", "training"]),
    ] {
        for &i in checked {
            let w = &p.windows[i];
            for (side, name) in against.iter().zip(&names[1..]) {
                let first = side.overlapping(&w.recording, w.start_ns, w.end_ns).next();
                if let Some(&(s, e, ())) = first {
                    bail!(
                        "{at}: {} window [{}, {}) ns of recording {} shares samples with \
                         {name} window [{s}, {e}) ns",
                        names[0],
                        w.start_ns,
                        w.end_ns,
                        recordings[w.recording as usize].id
                    );
                }
            }
        }
    }
    Ok(())
}

/// Grouped protocol: every recording is on one side of the fold.
fn check_grouped(task: &Task, p: &Prepared, at: &str, sides: [&[usize]; 3]) -> Result<()> {
    let recordings = &task.manifest.recordings;
    let mut side_of: HashMap<u32, Side> = HashMap::new();
    for (list, side) in sides
        .iter()
        .zip([Side::Train, Side::Validation, Side::Test])
    {
        for &i in *list {
            let r = p.windows[i].recording;
            if let Some(&other) = side_of.get(&r) {
                if other != side {
                    bail!(
                        "{at}: grouped protocol: recording {} is on the {other:?} and the \
                         {side:?} side",
                        recordings[r as usize].id
                    );
                }
            }
            side_of.insert(r, side);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn leaks_are_the_audits_refusals_and_the_split_readers_leaks() {
        let split = |error| {
            anyhow::Error::from(terrabench_dataset::Error::Split {
                path: "split.json".into(),
                error: Box::new(error),
            })
            .context("task t.toml")
        };
        let overlap = split(SplitError::Overlap {
            fold: 0,
            first: "train",
            a: "r [0, 9) ns (C)".into(),
            second: "test",
            b: "r [5, 9) ns (C)".into(),
        });
        assert!(is_leak(&overlap));
        assert_eq!(
            format!("{overlap:#}"),
            "task t.toml: split.json: fold 0: train segment r [0, 9) ns (C) and test segment \
             r [5, 9) ns (C) overlap"
        );
        let malformed = split(SplitError::FoldIndex {
            position: 1,
            index: 2,
        });
        assert!(!is_leak(&malformed));
        let refused = anyhow::Error::from(AuditRefusal(anyhow!("windows share samples")));
        assert!(is_leak(&refused.context("exporting")));
        assert!(!is_leak(&anyhow!("split file is missing")));
    }
}
