//! Errors of result handling. Every message names the file (or entry) and what is wrong.

use std::path::PathBuf;

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, Error>;

/// What can go wrong reading, verifying, scoring or rendering results.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A file exists but is not what it should be (bad JSON, wrong Parquet schema, ...).
    #[error("{path}: {message}")]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A results or board file written by a newer terrabench.
    #[error("{path}: schema version {found} is newer than this terrabench reads ({supported}); upgrade terrabench")]
    NewerSchema {
        /// The file.
        path: PathBuf,
        /// Version in the file.
        found: u32,
        /// Newest version this build reads.
        supported: u32,
    },
    /// Predictions that fail verification against the benchmark's truth: a window missing
    /// or duplicated, an unknown window id, a wrong fold, probabilities that are not a
    /// distribution, another benchmark or dataset version, edited metrics. `what` names the
    /// file and row or entry.
    #[error("rejected: {what}")]
    Rejected {
        /// The file and row (or entry) and what is wrong with it.
        what: String,
    },
    /// Writing an output failed (its lock, staging or rename), with the core crate's
    /// message naming the path.
    #[error(transparent)]
    Output(#[from] terrabench_core::Error),
}

impl Error {
    /// A [`Error::Rejected`] with `what`.
    pub fn rejected(what: impl Into<String>) -> Error {
        Error::Rejected { what: what.into() }
    }

    /// A [`Error::Format`] for `path`.
    pub fn format(path: impl Into<PathBuf>, message: impl Into<String>) -> Error {
        Error::Format {
            path: path.into(),
            message: message.into(),
        }
    }
}
