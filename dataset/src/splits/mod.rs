//! Fixed split files: per fold, which segments (recording, start, end) are train,
//! validation and test. Two protocols:
//!
//! - [`partition`]: paper 001 (Vulpi et al. 2021, §III and Fig. 2): every labelled span
//!   is cut into non-overlapping partitions of `partition_s` seconds on the clock of the
//!   highest-rate sensor (incomplete tail dropped); stratified k-fold over partitions.
//! - [`grouped`]: whole recordings as groups, stratified group k-fold, so no run is ever
//!   on both sides; classes with fewer recordings than folds are reported.
//!
//! In both, each fold's validation set is carved from its training side as whole
//! partitions (or recordings), never from overlapping windows. Recordings that share raw
//! samples ([`crate::duplicates`]) are kept on one side of every fold ([`shared`]). Randomness comes from
//! [`terrabench_core::rng::SplitRng`], a documented generator, so files are identical everywhere.

mod check;
mod coverage;
pub mod grouped;
pub mod partition;
pub mod shared;
pub mod sides;

pub use check::{Listed, SplitError};
pub use shared::{Crossing, SharedGroup};
pub use sides::{FoldSides, Side, SideSet, SpanIndex};

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::duplicates::SharedPair;
use crate::error::{Error, Result};
use crate::manifest::{Manifest, SensorKind};
use crate::time::NS_PER_S;
use terrabench_core::hash::json_hash;
use terrabench_core::output::write_json_atomic;

/// Value of [`SplitFile::format`] (what [`terrabench_core::output`] recognises a split file by).
pub const SPLIT_FORMAT: &str = terrabench_core::output::SPLIT_FORMAT_TAG;
/// Version of the split file format.
pub const SPLIT_FORMAT_VERSION: u32 = 1;

/// A split protocol and its own parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Protocol {
    /// Paper 001's partitions of `partition_s` seconds, stratified k-fold over them.
    Partition {
        /// Partition length in seconds.
        partition_s: f64,
    },
    /// Whole recordings as groups, stratified group k-fold.
    Grouped,
}

impl Protocol {
    /// Short name (`partition`, `grouped`).
    pub fn name(&self) -> &'static str {
        match self {
            Protocol::Partition { .. } => "partition",
            Protocol::Grouped => "grouped",
        }
    }
}

/// Parameters of a split.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SplitParams {
    /// The protocol.
    pub protocol: Protocol,
    /// Number of folds k (≥ 2).
    pub folds: usize,
    /// Seed of [`terrabench_core::rng::SplitRng`].
    pub seed: u64,
    /// Fraction of each fold's training side (per class) moved to validation.
    pub validation_fraction: f64,
}

/// A labelled time span `[start_ns, end_ns)` of one recording.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct Segment {
    /// Recording id.
    pub recording: String,
    /// Start (inclusive, ns).
    pub start_ns: i64,
    /// End (exclusive, ns).
    pub end_ns: i64,
    /// Class of the whole segment.
    pub class: String,
}

impl std::fmt::Display for Segment {
    /// `RECORDING [start, end) ns (CLASS)`: how errors name a segment.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} [{}, {}) ns ({})",
            self.recording, self.start_ns, self.end_ns, self.class
        )
    }
}

impl Segment {
    /// True when the two segments share any instant.
    pub fn overlaps(&self, other: &Segment) -> bool {
        self.recording == other.recording
            && self.start_ns < other.end_ns
            && other.start_ns < self.end_ns
    }

    /// Length in nanoseconds.
    pub fn len_ns(&self) -> i64 {
        self.end_ns - self.start_ns
    }
}

/// One fold: disjoint train, validation and test segments.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fold {
    /// 0-based fold index.
    pub index: usize,
    /// Training segments (any order).
    pub train: Vec<Segment>,
    /// Validation segments (whole partitions or recordings from the training side).
    pub validation: Vec<Segment>,
    /// Test segments.
    pub test: Vec<Segment>,
}

/// A class with fewer groups (recordings or partitions) than folds: some folds test it
/// without having seen it in training, or never test it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Underpopulated {
    /// Class name.
    pub class: String,
    /// Groups the class has (recordings for `grouped`, partitions for `partition`).
    pub groups: usize,
    /// Number of folds.
    pub folds: usize,
}

/// The dataset a split was made for.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct DatasetRef {
    /// Dataset name.
    pub name: String,
    /// Dataset version.
    pub version: String,
    /// The manifest's content hash.
    pub content_hash: String,
}

/// A split file (`SPLIT.json`), see `docs/dataset-format.md`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SplitFile {
    /// Always [`SPLIT_FORMAT`].
    pub format: String,
    /// Always [`SPLIT_FORMAT_VERSION`].
    pub format_version: u32,
    /// The dataset this split belongs to.
    pub dataset: DatasetRef,
    /// Protocol and parameters.
    pub params: SplitParams,
    /// The sensor whose clock defines partitions (highest nominal rate).
    pub clock_sensor: SensorKind,
    /// Class names, as in the dataset.
    pub classes: Vec<String>,
    /// Number of segments per class; every segment is in exactly one test fold.
    /// For `partition` these are the partitions of paper 001 Table 1.
    pub segments_per_class: BTreeMap<String, usize>,
    /// Number of recordings with labelled data per class.
    pub recordings_per_class: BTreeMap<String, usize>,
    /// Classes with fewer groups than folds.
    pub underpopulated_classes: Vec<Underpopulated>,
    /// The folds.
    pub folds: Vec<Fold>,
    /// Segments of the protocol deliberately left out of every fold (never windowed).
    /// Absent from the file when empty, so files without exclusions keep their hash.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub excluded: Vec<Segment>,
    /// Recordings that share raw samples, kept on one side of every fold ([`shared`]).
    /// Absent from the file when empty, so files of datasets without copies keep their
    /// hash.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub shared_content: Vec<SharedGroup>,
    /// SHA-256 over this file with `split_hash` empty.
    pub split_hash: String,
}

/// Makes a split of the dataset described by `manifest`, keeping the recordings of
/// `shared` (the pairs [`crate::duplicates::scan`] finds in it; empty when there are
/// none) on one side of every fold.
pub fn make_split(
    manifest: &Manifest,
    params: &SplitParams,
    shared: &[SharedPair],
) -> Result<SplitFile> {
    if params.folds < 2 {
        return Err(Error::Usage(format!(
            "--folds must be at least 2, got {}",
            params.folds
        )));
    }
    if !(0.0..1.0).contains(&params.validation_fraction) {
        return Err(Error::Usage(format!(
            "validation fraction must be in [0, 1), got {}",
            params.validation_fraction
        )));
    }
    let clock = manifest
        .clock_sensor()
        .ok_or_else(|| Error::Usage(format!("dataset {} has no sensors", manifest.name)))?;
    let (segments, assignment, folds_val, underpopulated) = match &params.protocol {
        Protocol::Partition { partition_s } => {
            let pw_ns = check_partitions(manifest, clock, *partition_s, params.folds)?;
            partition::assign(manifest, clock.kind, pw_ns, params, shared)?
        }
        Protocol::Grouped => {
            check_groups(manifest, params.folds, shared)?;
            grouped::assign(manifest, clock.kind, params, shared)?
        }
    };
    let folds = fold_lists(&segments, &assignment, &folds_val);
    let mut segments_per_class: BTreeMap<String, usize> = BTreeMap::new();
    let mut recs: BTreeMap<String, std::collections::BTreeSet<&str>> = BTreeMap::new();
    for seg in &segments {
        *segments_per_class.entry(seg.class.clone()).or_default() += 1;
        recs.entry(seg.class.clone())
            .or_default()
            .insert(&seg.recording);
    }
    let mut split = SplitFile {
        format: SPLIT_FORMAT.into(),
        format_version: SPLIT_FORMAT_VERSION,
        dataset: DatasetRef {
            name: manifest.name.clone(),
            version: manifest.version.clone(),
            content_hash: manifest.content_hash.clone(),
        },
        params: params.clone(),
        clock_sensor: clock.kind,
        classes: manifest.classes.clone(),
        segments_per_class,
        recordings_per_class: recs.into_iter().map(|(c, r)| (c, r.len())).collect(),
        underpopulated_classes: underpopulated,
        folds,
        excluded: Vec::new(),
        shared_content: shared::shared_groups(manifest, shared),
        split_hash: String::new(),
    };
    split.split_hash = split.compute_hash();
    split
        .verify()
        .map_err(|e| Error::Usage(format!("internal error, split violates: {e}")))?;
    Ok(split)
}

/// The folds' lists: segment i is tested in fold `test_fold[i]`, in another fold's
/// validation list where its mask is set, in its training list otherwise.
fn fold_lists(segments: &[Segment], test_fold: &[usize], validation: &[Vec<bool>]) -> Vec<Fold> {
    let mut folds = Vec::with_capacity(validation.len());
    for (f, mask) in validation.iter().enumerate() {
        let mut fold = Fold {
            index: f,
            train: Vec::new(),
            validation: Vec::new(),
            test: Vec::new(),
        };
        for (i, seg) in segments.iter().enumerate() {
            let list = if test_fold[i] == f {
                &mut fold.test
            } else if mask[i] {
                &mut fold.validation
            } else {
                &mut fold.train
            };
            list.push(seg.clone());
        }
        folds.push(fold);
    }
    folds
}

/// Segments, the test fold of each, and per fold a validation mask over segments, plus
/// the underpopulated classes: what a protocol decides.
/// Most segments a split may cut (partitions or labelled spans): far more than any
/// recording campaign needs, and few enough that the split file stays readable.
pub const MAX_SEGMENTS: u64 = 1_000_000;

/// Most segment entries a split file may hold over all folds (folds × segments).
pub const MAX_SPLIT_ENTRIES: u64 = 20_000_000;

/// Checks the partition protocol's parameters against the dataset before anything is
/// cut: a partition at least one clock period long, a bounded number of partitions, and
/// no more folds than the rarest class has partitions (a fold would never test it).
/// Returns the partition length in ns.
fn check_partitions(
    manifest: &Manifest,
    clock: &crate::manifest::SensorSpec,
    partition_s: f64,
    folds: usize,
) -> Result<i64> {
    let period_ns = clock.period_ns().max(1);
    if !(partition_s.is_finite() && partition_s > 0.0) {
        return Err(Error::Usage(format!(
            "--partition-s must be positive, got {partition_s}"
        )));
    }
    let pw_ns = (partition_s * NS_PER_S as f64).round().min(i64::MAX as f64) as i64;
    if pw_ns < period_ns {
        return Err(Error::Usage(format!(
            "--partition-s {partition_s} is shorter than one sample period of the {} sensor \
             ({} s): a partition must hold at least one sample",
            clock.kind,
            period_ns as f64 / NS_PER_S as f64
        )));
    }
    let counts = partition::count_per_class(manifest, clock.kind, pw_ns);
    let total: u64 = counts.iter().sum();
    if total == 0 {
        return Err(Error::Usage(format!(
            "no partition of {partition_s} s fits in a labelled span of dataset {}: use shorter \
             partitions",
            manifest.name
        )));
    }
    check_size(total, folds, &format!("--partition-s {partition_s}"))?;
    let rarest = manifest
        .classes
        .iter()
        .zip(&counts)
        .filter(|(_, &n)| n > 0)
        .min_by_key(|(_, &n)| n);
    if let Some((class, &n)) = rarest {
        if folds as u64 > n {
            return Err(Error::Usage(format!(
                "--folds {folds} is more than the {n} partitions of the rarest class {class}: \
                 some folds would never test it (use at most {n} folds, or shorter partitions)"
            )));
        }
    }
    Ok(pw_ns)
}

/// Checks the grouped protocol's parameters: no more folds than labelled recordings (a
/// fold would test nothing).
fn check_groups(manifest: &Manifest, folds: usize, shared: &[SharedPair]) -> Result<()> {
    let recordings: std::collections::BTreeSet<&str> = manifest
        .labels
        .iter()
        .map(|l| l.recording.as_str())
        .collect();
    let groups = grouped::count_groups(manifest, shared);
    if folds > groups {
        let merged = match groups < recordings.len() {
            true => format!(
                " ({groups} groups once the recordings that share raw samples are kept together)"
            ),
            false => String::new(),
        };
        return Err(Error::Usage(format!(
            "--folds {folds} is more than the {} labelled recordings{merged} of dataset {}: \
             some folds would test nothing (the grouped protocol keeps each recording whole)",
            recordings.len(),
            manifest.name
        )));
    }
    check_size(manifest.labels.len() as u64, folds, "the labelled spans")
}

/// Refuses splits whose segment lists would be absurdly large.
fn check_size(segments: u64, folds: usize, what: &str) -> Result<()> {
    if segments > MAX_SEGMENTS {
        return Err(Error::Usage(format!(
            "{what} would cut {segments} segments (more than {MAX_SEGMENTS}): use longer partitions"
        )));
    }
    let entries = segments.saturating_mul(folds as u64);
    if entries > MAX_SPLIT_ENTRIES {
        return Err(Error::Usage(format!(
            "{folds} folds of {segments} segments would list {entries} segments in the split \
             file (more than {MAX_SPLIT_ENTRIES}): use fewer folds or longer partitions"
        )));
    }
    Ok(())
}

pub(crate) type Assignment = (
    Vec<Segment>,
    Vec<usize>,
    Vec<Vec<bool>>,
    Vec<Underpopulated>,
);

impl SplitFile {
    /// Every segment of the split once, in fold order (each segment is in exactly one test
    /// fold): what windows are cut from before folds pick their sides.
    pub fn segments(&self) -> Vec<Segment> {
        self.folds
            .iter()
            .flat_map(|f| f.test.iter().cloned())
            .collect()
    }

    /// SHA-256 of the compact JSON of this file with `split_hash` empty.
    pub fn compute_hash(&self) -> String {
        let mut blank = self.clone();
        blank.split_hash.clear();
        json_hash(&blank)
    }

    /// Checks that the file is well-formed on its own ([`check`]): folds numbered in
    /// order; in each fold train, validation and test pairwise disjoint (no shared
    /// instant, whatever order the lists come in) and no segment twice; every listed
    /// segment tested in exactly one fold; excluded segments in no list; for `grouped`,
    /// no recording on two sides of a fold.
    pub fn verify(&self) -> std::result::Result<(), SplitError> {
        check::verify(self)
    }

    /// Fails unless this split was made for the dataset with `manifest`.
    pub fn check_dataset(&self, manifest: &Manifest, split_path: &Path) -> Result<()> {
        if self.dataset.content_hash != manifest.content_hash {
            return Err(Error::invalid(
                split_path,
                format!(
                    "split was made for dataset {} {} ({}), not for {} {} ({})",
                    self.dataset.name,
                    self.dataset.version,
                    self.dataset.content_hash,
                    manifest.name,
                    manifest.version,
                    manifest.content_hash
                ),
            ));
        }
        Ok(())
    }

    /// Reads a split file, checking its format, version, hash and invariants.
    pub fn read(path: &Path) -> Result<SplitFile> {
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        let split: SplitFile = serde_json::from_slice(&bytes)
            .map_err(|e| Error::invalid(path, format!("not a split file: {e}")))?;
        if split.format != SPLIT_FORMAT || split.format_version != SPLIT_FORMAT_VERSION {
            return Err(Error::invalid(
                path,
                format!(
                    "format {:?} version {} is not {SPLIT_FORMAT:?} version {SPLIT_FORMAT_VERSION}",
                    split.format, split.format_version
                ),
            ));
        }
        let expected = split.compute_hash();
        if split.split_hash != expected {
            return Err(Error::invalid(
                path,
                format!(
                    "split hash mismatch: file says {}, content hashes to {expected}",
                    split.split_hash
                ),
            ));
        }
        split.verify().map_err(|error| Error::Split {
            path: path.into(),
            error: Box::new(error),
        })?;
        Ok(split)
    }

    /// Writes the split file atomically (pretty JSON).
    pub fn write(&self, path: &Path) -> Result<()> {
        Ok(write_json_atomic(path, self)?)
    }
}

/// Where the clock sensor covers a recording: `[first, last + period)`.
pub(crate) fn clock_span(
    manifest: &Manifest,
    clock: SensorKind,
    recording: &str,
) -> Option<(i64, i64)> {
    let rec = &manifest.recordings[manifest.recording_index(recording)?];
    let span = rec.sensors.get(&clock)?;
    let period = manifest.sensor(clock)?.period_ns();
    Some((span.first_ns, span.last_ns + period))
}

/// Picks validation members from one class's training candidates: shuffles `candidates`
/// with `rng` and takes them in order while `taken(weight) < fraction × total weight`,
/// at least one when there are two or more, never all. Returns the chosen indices.
pub(crate) fn pick_validation(
    mut candidates: Vec<(usize, i64)>,
    fraction: f64,
    rng: &mut terrabench_core::rng::SplitRng,
) -> Vec<usize> {
    if fraction <= 0.0 || candidates.len() < 2 {
        return Vec::new();
    }
    rng.shuffle(&mut candidates);
    let total: i64 = candidates.iter().map(|c| c.1).sum();
    let target = fraction * total as f64;
    let mut taken = 0i64;
    let mut out = Vec::new();
    for &(idx, weight) in &candidates[..candidates.len() - 1] {
        if !out.is_empty() && taken as f64 + weight as f64 / 2.0 > target {
            break;
        }
        out.push(idx);
        taken += weight;
    }
    out
}
