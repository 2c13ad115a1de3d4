//! Errors of the dataset crate. Every variant names the file it is about, so a user
//! reading one line on stderr knows where to look and what is wrong.

use std::path::PathBuf;

/// Result alias for the dataset crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong while importing, reading, splitting or windowing.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// What the core crate refuses: a path the OS cannot read or write, content that is
    /// unusable, an output that exists or is locked, the memory budget. Constructed through
    /// [`Error::io`] and [`Error::invalid`] so the wording has one home.
    #[error(transparent)]
    Core(#[from] terrabench_core::Error),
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
    /// A split file that reads but breaks a split's rules (`SplitFile::verify`): the
    /// file, and the rule, a `SplitError` of the splits module (boxed as a container's
    /// error is, so this module depends on no split code: `downcast_ref` it to tell a leak
    /// between a fold's sides from a malformed file).
    #[error("{path}: {error}")]
    Split {
        /// The split file.
        path: PathBuf,
        /// The rule it breaks.
        error: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A request does not fit the dataset or split (unknown sensor, bad parameter, ...).
    #[error("{0}")]
    Usage(String),
    /// A container file (a ROS 1 bag, ...) whose structure is unreadable: which file, and
    /// the container reader's own typed error (for a ROS 1 bag an
    /// `importers::ros1::Ros1Error`, with its byte offsets), so this module depends on no
    /// reader.
    #[error("{path}: {source}")]
    Container {
        /// The container file.
        path: PathBuf,
        /// What is wrong, as the reader's error type says it.
        source: Box<dyn std::error::Error + Send + Sync>,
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
        Error::Core(terrabench_core::Error::io(path, source))
    }

    /// A content error about `path`: the file or folder is well-formed but unusable.
    pub fn invalid(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        Error::Core(terrabench_core::Error::invalid(path, message))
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
