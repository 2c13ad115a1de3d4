//! The manifest's record of how a dataset was made: the importer and its version, what it
//! left out, clipped, salvaged or excluded, the bag topics it read, and, for a fetched
//! dataset, where its files came from.

use serde::{Deserialize, Serialize};

use super::SensorKind;

/// A source file the importer left out, and why (`--skip-incomplete`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Skipped {
    /// Path relative to the source folder.
    pub path: String,
    /// Why it was left out.
    pub reason: String,
}

/// How the dataset was produced.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ImportInfo {
    /// Importer name (`csv-runs`).
    pub format: String,
    /// terrabench version that wrote the dataset.
    pub tool_version: String,
    /// Source files left out of the conversion.
    pub skipped: Vec<Skipped>,
    /// For bag formats: every topic seen, what it was mapped to and which clock was used.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub topics: Vec<TopicInfo>,
    /// Damaged bags imported with `--salvage`: what was kept and what was lost.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub salvaged: Vec<Salvaged>,
    /// Labels kept only in part, because they reached past their recording's samples:
    /// where each came from and what was cut.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub clipped: Vec<Skipped>,
    /// Recordings left out by id, and why ([`crate::exclusion`]); absent when none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub excluded_recordings: Vec<crate::exclusion::ExcludedRecording>,
}

/// A truncated bag imported with `--salvage`: its complete messages were kept.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Salvaged {
    /// Path relative to the source folder.
    pub path: String,
    /// Byte offset where the damage starts (the first record that is cut off).
    pub offset: u64,
    /// Bytes from `offset` to the end of the file that held no complete message.
    pub bytes_lost: u64,
    /// Complete messages kept.
    pub messages_kept: u64,
    /// Messages known to be lost (counted by the bag's own index, where it survives).
    pub messages_lost: Option<u64>,
    /// What happened, in words.
    pub reason: String,
}

/// Which timestamp of a bag message becomes the sample time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TimeSource {
    /// The message's `header.stamp` (acquisition time).
    Header,
    /// The bag's log time (reception time).
    Log,
}

/// A topic of the converted bags.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct TopicInfo {
    /// Topic name.
    pub topic: String,
    /// Schema name (`sensor_msgs/msg/Imu`).
    pub schema: String,
    /// Sensor it was stored as; `None` when skipped.
    pub sensor: Option<SensorKind>,
    /// Clock used for its samples; `None` when skipped.
    pub time_source: Option<TimeSource>,
    /// Messages over all bags.
    pub messages: u64,
}

/// Where a fetched dataset's files came from: the catalogue entry, its source and
/// commit, and every file with the checksums it was verified by.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Provenance {
    /// The catalogue entry's name.
    pub catalogue: String,
    /// The source: a repository URL, or a base URL.
    pub source: String,
    /// The repository's pinned commit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub commit: Option<String>,
    /// What was converted, relative to the source's root.
    pub root: String,
    /// Where the files were read from (the source, or a mirror).
    pub fetched_from: String,
    /// Every file, as verified.
    pub files: Vec<FileChecksum>,
}

/// One verified source file of a fetched dataset.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FileChecksum {
    /// Path relative to the source's root.
    pub path: String,
    /// Bytes.
    pub size: u64,
    /// SHA-256 of the content.
    pub sha256: String,
    /// Git blob id, for a file of a repository.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub git_blob: Option<String>,
}

impl ImportInfo {
    /// Provenance of an import by `format` with this terrabench version.
    pub fn new(format: impl Into<String>, skipped: Vec<Skipped>, topics: Vec<TopicInfo>) -> Self {
        ImportInfo {
            format: format.into(),
            tool_version: env!("CARGO_PKG_VERSION").into(),
            skipped,
            topics,
            salvaged: Vec::new(),
            clipped: Vec::new(),
            excluded_recordings: Vec::new(),
        }
    }
}
