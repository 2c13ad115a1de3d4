//! # terrabench-leaderboards
//!
//! Everything after a model has predicted: the prediction file format, scoring (accuracy,
//! macro-F1, per-class precision / recall / specificity / F1, confusion matrices), 95 %
//! confidence intervals from a bootstrap over recordings, paired comparisons of two
//! entries, the versioned `results.json` schema, verified re-scoring of submissions and
//! the rendered boards (Markdown, static HTML with SVG plots).
//!
//! The crate knows nothing about datasets or models: the caller (the `terrabench` runner
//! or `leaderboard submit`) derives the [`truth::Truth`] of a benchmark from its dataset
//! and split file, and this crate scores predictions against it. The runner scores its own
//! models with the same [`evaluate::evaluate`] that a board uses to re-score a
//! submission, so a board's numbers and a run's numbers have one home.

pub mod board;
pub mod bootstrap;
pub mod compare;
pub mod error;
pub mod evaluate;
pub mod predictions;
pub mod render;
pub mod results;
pub mod scoring;
pub mod truth;

pub use error::{Error, Result};
/// `sha256:` + hex SHA-256, the form every file of the suite stores.
pub use terrabench_dataset::hash::sha256_hex;

/// Writes `bytes` to `path` via a sibling temporary file and a rename, so readers never
/// see a half-written file.
pub fn write_atomic(path: &std::path::Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension("partial");
    std::fs::write(&tmp, bytes)
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })
}
