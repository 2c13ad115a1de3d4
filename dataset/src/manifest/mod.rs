//! `dataset.json`: the manifest of a dataset folder (format v2, `docs/dataset-format.md`).
//!
//! The manifest names the classes, the sensors with their nominal rates, units and
//! channels, every recording with its time span and sources, the label intervals, and
//! every shard with its SHA-256. Its `content_hash` covers all of that, so a split file or
//! a result that quotes the hash pins the exact data it was computed on.

use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::time::{ns_to_seconds, period_ns};
use terrabench_core::hash::json_hash;

mod import;

pub use import::{FileChecksum, ImportInfo, Provenance, Salvaged, Skipped, TimeSource, TopicInfo};

/// Value of [`Manifest::format`].
pub const FORMAT_NAME: &str = terrabench_core::output::OutputKind::Dataset.marker_tag().1;
/// Version of the dataset format this crate writes and reads. Version 2 added the
/// per-recording row-group index of every shard ([`ShardInfo::index`]); version 1
/// datasets are refused with the command that converts them again.
pub const FORMAT_VERSION: u32 = 2;
/// File name of the manifest inside a dataset folder.
pub const MANIFEST_FILE: &str = "dataset.json";

/// Kinds of sensor a dataset stores, one shard table per kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SensorKind {
    /// Inertial measurement unit: angular rates and linear accelerations.
    Imu,
    /// Wheel encoders and motor drivers: wheel speeds and motor currents.
    Wheel,
    /// Wheel or visual odometry: forward speed and yaw rate.
    Odometry,
    /// Close-range spectrometer: one spectrum (fixed-size list) per sample.
    Spectrum,
    /// Camera: one encoded image per sample.
    Image,
}

impl SensorKind {
    /// Every kind, in storage order.
    pub const ALL: [SensorKind; 5] = [
        SensorKind::Imu,
        SensorKind::Wheel,
        SensorKind::Odometry,
        SensorKind::Spectrum,
        SensorKind::Image,
    ];

    /// The lower-case name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            SensorKind::Imu => "imu",
            SensorKind::Wheel => "wheel",
            SensorKind::Odometry => "odometry",
            SensorKind::Spectrum => "spectrum",
            SensorKind::Image => "image",
        }
    }

    /// Parses the lower-case name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }
}

impl fmt::Display for SensorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One float32 channel of a sensor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Channel {
    /// Column name in the shard (`wx`, `velL`, ...).
    pub name: String,
    /// Physical unit (`rad/s`, `m/s^2`, `m/s`, `A`).
    pub unit: String,
}

/// A sensor of the dataset: its kind, nominal rate and channels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SensorSpec {
    /// Which sensor this is.
    pub kind: SensorKind,
    /// Nominal sampling rate in Hz, inferred from the data at import.
    pub nominal_rate_hz: f64,
    /// Scalar float32 channels, in shard column order.
    pub channels: Vec<Channel>,
    /// Fixed-size float32 list columns after the channels (a spectrum's `values`, `dark`,
    /// `light`), each `width` long.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub lists: Vec<ListSpec>,
    /// Wavelength of each list element (nm), for spectra.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub wavelengths_nm: Vec<f32>,
    /// True when rows hold an encoded image (columns `data`, `width`, `height`, `format`).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub images: bool,
}

/// A fixed-size list column of a sensor.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ListSpec {
    /// Column name.
    pub name: String,
    /// Elements per row.
    pub width: usize,
    /// Unit of the elements.
    pub unit: String,
}

impl SensorSpec {
    /// A sensor with scalar channels only.
    pub fn scalar(kind: SensorKind, nominal_rate_hz: f64, channels: Vec<Channel>) -> Self {
        SensorSpec {
            kind,
            nominal_rate_hz,
            channels,
            lists: Vec::new(),
            wavelengths_nm: Vec::new(),
            images: false,
        }
    }

    /// Nominal sample period in nanoseconds.
    pub fn period_ns(&self) -> i64 {
        period_ns(self.nominal_rate_hz)
    }
}

/// Where a recording's samples of one sensor lie in time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct SensorSpan {
    /// Number of samples.
    pub samples: u64,
    /// Timestamp of the first sample (ns).
    pub first_ns: i64,
    /// Timestamp of the last sample (ns).
    pub last_ns: i64,
}

/// One continuous recording (a run, a bag).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Recording {
    /// Unique id, also the value of the shards' `recording` column. Recordings are
    /// listed, and shard rows sorted, in lexicographic order of this id.
    pub id: String,
    /// Source files, relative to the conversion's source folder.
    pub sources: Vec<SourceFile>,
    /// Start of the recording: the earliest first sample over its sensors (ns).
    pub start_ns: i64,
    /// End of the recording (exclusive): the latest last sample plus one nominal period.
    pub end_ns: i64,
    /// Per sensor, where its samples lie.
    pub sensors: BTreeMap<SensorKind, SensorSpan>,
}

impl Recording {
    /// Duration in seconds.
    pub fn duration_s(&self) -> f64 {
        ns_to_seconds(self.end_ns - self.start_ns)
    }
}

/// A source file of the conversion, for provenance.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SourceFile {
    /// Path relative to the source folder, `/`-separated.
    pub path: String,
    /// SHA-256 of the file's bytes.
    pub sha256: String,
}

/// A labelled time span `[start_ns, end_ns)` of one recording.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct LabelInterval {
    /// Recording id.
    pub recording: String,
    /// Start (inclusive, ns).
    pub start_ns: i64,
    /// End (exclusive, ns).
    pub end_ns: i64,
    /// Class name, one of [`Manifest::classes`].
    pub class: String,
}

/// A Parquet shard file of the dataset.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardInfo {
    /// Sensor whose samples it holds.
    pub sensor: SensorKind,
    /// Path relative to the dataset folder.
    pub path: String,
    /// Number of rows (samples).
    pub rows: u64,
    /// Size in bytes.
    pub bytes: u64,
    /// SHA-256 of the file.
    pub sha256: String,
    /// Where each recording's rows are, in recording order: every recording with samples
    /// of this sensor has its own row groups, so a reader fetches one recording by
    /// reading only those (format v2; absent from v1 manifests).
    #[serde(default)]
    pub index: Vec<ShardRecording>,
}

/// The rows of one recording in a shard (format v2): row groups `[start, end)` that hold
/// only this recording's rows, and those rows `[start, end)` counted from the start of
/// the file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardRecording {
    /// Recording id.
    pub recording: String,
    /// Row-group indices `[start, end)` in the Parquet file.
    pub row_groups: (u64, u64),
    /// Row numbers `[start, end)` in the Parquet file.
    pub rows: (u64, u64),
}

/// The manifest of a dataset folder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Always [`FORMAT_NAME`].
    pub format: String,
    /// Always [`FORMAT_VERSION`] for files this crate writes.
    pub format_version: u32,
    /// Dataset name.
    pub name: String,
    /// Dataset version chosen by whoever converted it.
    pub version: String,
    /// Class names; a class's index in this list is its label id.
    pub classes: Vec<String>,
    /// Sensors, in [`SensorKind`] order.
    pub sensors: Vec<SensorSpec>,
    /// Recordings, sorted by id.
    pub recordings: Vec<Recording>,
    /// Label intervals, sorted by (recording, start).
    pub labels: Vec<LabelInterval>,
    /// Shard files, in sensor order.
    pub shards: Vec<ShardInfo>,
    /// Provenance of the conversion.
    pub import: ImportInfo,
    /// Where the source files came from, for a dataset fetched from the catalogue
    /// (`terrabench fetch`). Outside the content hash: the same files converted by
    /// `convert` or fetched from any mirror give the same dataset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<Provenance>,
    /// SHA-256 over this manifest with `content_hash` empty and no `provenance` (see
    /// [`Manifest::compute_hash`]).
    pub content_hash: String,
}

impl Manifest {
    /// A manifest as an importer produces it: current format and version, no shards and
    /// no content hash yet (both filled in by [`crate::write_dataset`]).
    pub fn draft(
        name: String,
        version: String,
        classes: Vec<String>,
        sensors: Vec<SensorSpec>,
        recordings: Vec<Recording>,
        labels: Vec<LabelInterval>,
        import: ImportInfo,
    ) -> Self {
        Manifest {
            format: FORMAT_NAME.into(),
            format_version: FORMAT_VERSION,
            name,
            version,
            classes,
            sensors,
            recordings,
            labels,
            shards: Vec::new(),
            import,
            provenance: None,
            content_hash: String::new(),
        }
    }

    /// The hash over every field but `content_hash` itself and `provenance`: SHA-256 of
    /// the compact JSON serialization of the manifest with `content_hash` set to the
    /// empty string and no provenance. As the manifest lists every shard's SHA-256, this
    /// pins the data too.
    pub fn compute_hash(&self) -> String {
        let mut blank = self.clone();
        blank.content_hash.clear();
        blank.provenance = None;
        json_hash(&blank)
    }

    /// The spec of a sensor, if the dataset has it.
    pub fn sensor(&self, kind: SensorKind) -> Option<&SensorSpec> {
        self.sensors.iter().find(|s| s.kind == kind)
    }

    /// Index of a class name in [`Manifest::classes`].
    pub fn class_index(&self, name: &str) -> Option<usize> {
        self.classes.iter().position(|c| c == name)
    }

    /// Index of a recording id in [`Manifest::recordings`].
    pub fn recording_index(&self, id: &str) -> Option<usize> {
        self.recordings
            .binary_search_by(|r| r.id.as_str().cmp(id))
            .ok()
    }

    /// The sensor with the highest nominal rate: the clock of partitions and windows.
    pub fn clock_sensor(&self) -> Option<&SensorSpec> {
        self.sensors
            .iter()
            .max_by(|a, b| a.nominal_rate_hz.total_cmp(&b.nominal_rate_hz))
    }

    /// Reads and checks `DIR/dataset.json`: format, version, internal consistency and
    /// content hash. Shard checksums are verified by [`crate::Dataset::open`].
    pub fn read(dir: &Path) -> Result<Manifest> {
        let path = dir.join(MANIFEST_FILE);
        let bytes = std::fs::read(&path).map_err(|e| Error::io(&path, e))?;
        let not_manifest =
            |e: serde_json::Error| Error::invalid(&path, format!("not a dataset manifest: {e}"));
        // Format and version first, so a manifest of another version is named as such
        // rather than failing on the fields that differ.
        let header: Header = serde_json::from_slice(&bytes).map_err(not_manifest)?;
        if header.format != FORMAT_NAME {
            return Err(Error::invalid(
                &path,
                format!("format is {:?}, expected {FORMAT_NAME:?}", header.format),
            ));
        }
        if header.format_version != FORMAT_VERSION {
            return Err(Error::invalid(&path, version_refusal(dir, &header)));
        }
        let manifest: Manifest = serde_json::from_slice(&bytes).map_err(not_manifest)?;
        let expected = manifest.compute_hash();
        if manifest.content_hash != expected {
            return Err(Error::invalid(
                &path,
                format!(
                    "content hash mismatch: file says {}, content hashes to {expected} (edited by hand?)",
                    manifest.content_hash
                ),
            ));
        }
        manifest.validate().map_err(|m| Error::invalid(&path, m))?;
        Ok(manifest)
    }

    /// Structural checks every manifest must pass; returns what is wrong.
    pub fn validate(&self) -> std::result::Result<(), String> {
        self.validate_names()?;
        self.validate_index()?;
        if self.recordings.windows(2).any(|w| w[0].id >= w[1].id) {
            return Err("recordings are not sorted by unique id".into());
        }
        for spec in &self.sensors {
            if !(spec.nominal_rate_hz.is_finite() && spec.nominal_rate_hz > 0.0) {
                return Err(format!(
                    "sensor {} has rate {}",
                    spec.kind, spec.nominal_rate_hz
                ));
            }
        }
        for label in &self.labels {
            if self.recording_index(&label.recording).is_none() {
                return Err(format!(
                    "label names unknown recording {:?}",
                    label.recording
                ));
            }
            if self.class_index(&label.class).is_none() {
                return Err(format!("label names unknown class {:?}", label.class));
            }
            if label.end_ns <= label.start_ns {
                return Err(format!("empty label interval in {:?}", label.recording));
            }
        }
        Ok(())
    }
}

impl Manifest {
    /// Refuses a dataset name, version, class name or recording id holding a control
    /// character (C0, DEL, C1: a newline, an ESC sequence), which `inspect`, the tables
    /// and the boards would otherwise print raw to a terminal.
    pub(crate) fn validate_names(&self) -> std::result::Result<(), String> {
        let names = [
            ("dataset name", &self.name),
            ("dataset version", &self.version),
        ]
        .into_iter()
        .chain(self.classes.iter().map(|c| ("class name", c)))
        .chain(self.recordings.iter().map(|r| ("recording id", &r.id)));
        for (what, name) in names {
            if let Some(c) = name.chars().find(|c| c.is_control()) {
                return Err(format!("{what} {name:?} holds the control character {c:?}"));
            }
        }
        Ok(())
    }

    /// Checks every shard's row-group index against the recordings: each recording with
    /// samples of the shard's sensor has exactly one entry, in recording order, with as
    /// many rows as the manifest's sample count; rows and row groups follow each other
    /// from 0 with no gap and the rows add up to the shard's. Whether the row groups hold
    /// those rows is checked against the Parquet footer when the dataset is opened.
    fn validate_index(&self) -> std::result::Result<(), String> {
        for shard in &self.shards {
            let kind = shard.sensor;
            let with: Vec<(&str, u64)> = self
                .recordings
                .iter()
                .filter_map(|r| r.sensors.get(&kind).map(|s| (r.id.as_str(), s.samples)))
                .filter(|(_, n)| *n > 0)
                .collect();
            let (mut row, mut group) = (0u64, 0u64);
            let mut entries = shard.index.iter();
            for (id, samples) in &with {
                let Some(e) = entries.next() else {
                    return Err(format!(
                        "shard {}: recording {id:?} has {kind} samples, the shard's index \
                         does not list it",
                        shard.path
                    ));
                };
                if e.recording != *id {
                    return Err(format!(
                        "shard {}: {kind} rows of recording {:?}, which the manifest does not \
                         list with a {kind} sensor (or not at this place: index out of \
                         recording order)",
                        shard.path, e.recording
                    ));
                }
                if e.rows.1.checked_sub(e.rows.0) != Some(*samples) {
                    return Err(format!(
                        "shard {}: recording {id:?}: {} {kind} samples, the manifest says \
                         {samples}",
                        shard.path,
                        e.rows.1.saturating_sub(e.rows.0)
                    ));
                }
                if e.rows.0 != row || e.row_groups.0 != group || e.row_groups.1 <= e.row_groups.0 {
                    return Err(format!(
                        "shard {}: index entry of {id:?} (row groups {:?}, rows {:?}) does not \
                         follow the previous one (row group {group}, row {row})",
                        shard.path, e.row_groups, e.rows
                    ));
                }
                row = e.rows.1;
                group = e.row_groups.1;
            }
            if let Some(e) = entries.next() {
                return Err(format!(
                    "shard {}: {kind} rows of recording {:?}, which the manifest does not list \
                     with a {kind} sensor",
                    shard.path, e.recording
                ));
            }
            if row != shard.rows {
                return Err(format!(
                    "shard {}: the index covers {row} rows, the manifest says {}",
                    shard.path, shard.rows
                ));
            }
        }
        Ok(())
    }
}

/// The first two fields of a manifest, read before the rest.
#[derive(Deserialize)]
struct Header {
    format: String,
    format_version: u32,
}

/// Why a manifest of another format version is refused, with the command that converts
/// its sources again (the manifest says which importer made it).
fn version_refusal(dir: &Path, header: &Header) -> String {
    let v = header.format_version;
    if v < FORMAT_VERSION {
        format!(
            "dataset format v{v} is no longer read (this terrabench reads v{FORMAT_VERSION}, \
             which indexes every shard by recording): convert its sources again with \
             `terrabench convert SOURCE --out {} --force` (same --format and options as \
             before; docs/dataset-format.md, \"Migrating from v1\")",
            dir.display()
        )
    } else {
        format!(
            "dataset format v{v} is newer than this terrabench, which reads \
             v{FORMAT_VERSION}: use a newer terrabench"
        )
    }
}
