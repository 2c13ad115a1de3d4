//! Errors of the dataset crate. Every variant names the file it is about, so a user
//! reading one line on stderr knows where to look and what is wrong.

use std::path::PathBuf;

/// Result alias for the dataset crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong while importing, reading, splitting or windowing.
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
    /// A text input is malformed at a given line (1-based, the header is line 1).
    #[error("{path}:{line}: {message}")]
    Parse {
        /// File concerned.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong on that line.
        message: String,
    },
    /// A file or folder is well-formed but its content is unusable.
    #[error("{path}: {message}")]
    Invalid {
        /// File or folder concerned.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The output folder exists and replacing it was not asked for.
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
    /// A request does not fit the dataset or split (unknown sensor, bad parameter, ...).
    #[error("{0}")]
    Usage(String),
    /// A run would need more memory than the budget set by `--max-memory` leaves
    /// ([`terrabench_core::budget`]).
    #[error("memory budget exceeded: {0}")]
    MemoryBudget(String),
    /// A ROS 1 bag whose container is unreadable: where and what.
    #[error("{path}: {source}")]
    Ros1 {
        /// The bag.
        path: PathBuf,
        /// What is wrong, with its byte offsets.
        source: Box<crate::importers::ros1::Ros1Error>,
    },
    /// The Parquet writer failed on a shard (the disk full, the file gone): not the
    /// input's fault.
    #[error("{path}: writing Parquet: {source}")]
    WriteParquet {
        /// The shard being written.
        path: PathBuf,
        /// The writer's error.
        source: parquet::errors::ParquetError,
    },
    /// A broken invariant of terrabench itself (a caller handing a writer rows it cannot
    /// hold), never bad input: a bug to report.
    #[error("internal error (a bug in terrabench, please report it): {0}")]
    Internal(String),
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

    /// A parse error about `path` at 1-based `line`.
    pub fn parse(path: impl Into<PathBuf>, line: usize, message: impl Into<String>) -> Self {
        Error::Parse {
            path: path.into(),
            line,
            message: message.into(),
        }
    }
}

/// The core crate's errors are the dataset's own, variant for variant.
impl From<terrabench_core::Error> for Error {
    fn from(e: terrabench_core::Error) -> Self {
        use terrabench_core::Error as Core;
        match e {
            Core::Io { path, source } => Error::Io { path, source },
            Core::Invalid { path, message } => Error::Invalid { path, message },
            Core::OutputExists { path } => Error::OutputExists { path },
            Core::Locked { path, lock } => Error::Locked { path, lock },
            Core::Usage(message) => Error::Usage(message),
            Core::MemoryBudget(message) => Error::MemoryBudget(message),
        }
    }
}
