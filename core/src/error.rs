//! Errors of the core crate. Every variant that concerns a path names it, so one line on
//! stderr says where to look and what is wrong; the crates above map each variant onto
//! their own error type.

use std::path::PathBuf;

/// Result alias for the core crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// What writing an output, hashing a file or keeping the memory budget can refuse.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The operating system refused to read or write a path.
    #[error("{path}: {source}")]
    Io {
        /// File or folder concerned.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// A path cannot be used as asked (an output over an input, a foreign folder, ...).
    #[error("{path}: {message}")]
    Invalid {
        /// File or folder concerned.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The output exists and replacing it was not asked for.
    #[error("{path}: output already exists (pass --force to replace it)")]
    OutputExists {
        /// The existing output path.
        path: PathBuf,
    },
    /// Another process holds the lock of an output being written.
    #[error(
        "{path}: another terrabench process is writing it (lock {lock}); wait for it to \
         finish or choose another output"
    )]
    Locked {
        /// The output path.
        path: PathBuf,
        /// The lock file.
        lock: PathBuf,
    },
    /// A name or value given by the user cannot be used (a name that is not a file name).
    #[error("{0}")]
    Usage(String),
    /// More memory is needed than the budget set by `--max-memory` leaves
    /// ([`crate::budget`]).
    #[error("memory budget exceeded: {0}")]
    MemoryBudget(String),
}

impl Error {
    /// Wraps an I/O error with the path it concerns.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }

    /// A content error about `path`.
    pub fn invalid(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        Error::Invalid {
            path: path.into(),
            message: message.into(),
        }
    }
}
