//! # terrabench-leaderboards
//!
//! Everything after a model has predicted: the prediction file format, the board figures
//! (each a [`metrics::Metric`] defined once: accuracy, macro-F1, ...) and the per-class
//! precision / recall / specificity / F1 and confusion matrices, 95 % confidence intervals
//! from a bootstrap over recordings, paired comparisons of two entries, entry names, the
//! versioned `results.json` schema, verified re-scoring of submissions and the rendered
//! boards (Markdown, static HTML with SVG plots).
//!
//! The crate knows nothing about datasets or models: the caller (the `terrabench` runner
//! or `leaderboard submit`) derives the [`truth::Truth`] of a benchmark from its dataset
//! and split file, and this crate scores predictions against it. The runner scores its own
//! models with the same [`evaluate::evaluate`] that a board uses to re-score a
//! submission, so a board's numbers and a run's numbers have one home.

pub mod agreement;
pub mod board;
pub mod bootstrap;
pub mod compare;
pub mod entry_name;
pub mod error;
pub mod evaluate;
pub mod metrics;
pub mod predictions;
pub mod render;
pub mod results;
pub mod scoring;
pub mod seeds;
pub mod signing;
pub mod truth;

pub use error::{Error, Result};
/// `sha256:` + hex SHA-256, the form every file of the suite stores.
pub use terrabench_core::hash::sha256_hex;

/// Writes `bytes` to `path` via a flushed sibling staging file and a rename, so readers
/// never see a half-written file (`terrabench_core::output`, the one home of output
/// writing).
pub fn write_atomic(path: &std::path::Path, bytes: &[u8]) -> Result<()> {
    Ok(terrabench_core::output::write_file_atomic(path, bytes)?)
}

/// Reads a versioned JSON document (`results.json`, `board.json`): checks its `schema`
/// tag and refuses a `schema_version` newer than `supported` by name, before parsing the
/// rest (a newer file may carry fields this build does not know).
pub(crate) fn read_versioned<T: serde::de::DeserializeOwned>(
    path: &std::path::Path,
    schema: &str,
    supported: u32,
) -> Result<T> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let head: serde_json::Value = serde_json::from_slice(&bytes)
        .map_err(|e| Error::format(path, format!("not JSON: {e}")))?;
    if head.get("schema").and_then(|s| s.as_str()) != Some(schema) {
        return Err(Error::format(
            path,
            format!("not a {schema} file (its schema is not {schema:?})"),
        ));
    }
    let found = head
        .get("schema_version")
        .and_then(|v| v.as_u64())
        .ok_or_else(|| Error::format(path, "schema_version missing"))?;
    if found > u64::from(supported) {
        return Err(Error::NewerSchema {
            path: path.to_path_buf(),
            found: u32::try_from(found).unwrap_or(u32::MAX),
            supported,
        });
    }
    serde_json::from_value(head).map_err(|e| Error::format(path, e.to_string()))
}

/// Writes `value` as pretty JSON with a trailing newline, atomically.
pub(crate) fn write_json<T: serde::Serialize>(path: &std::path::Path, value: &T) -> Result<()> {
    let mut bytes = serde_json::to_vec_pretty(value).expect("result documents serialize");
    bytes.push(b'\n');
    write_atomic(path, &bytes)
}
