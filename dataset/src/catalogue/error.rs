//! Errors of the catalogue and of `fetch`. Every variant names the file, URL or folder it
//! is about, and what to do where there is something to do.

use std::path::PathBuf;

/// Result alias for the catalogue.
pub type FetchResult<T> = std::result::Result<T, FetchError>;

/// What can go wrong reading the catalogue or fetching a dataset.
#[derive(Debug, thiserror::Error)]
pub enum FetchError {
    /// A catalogue entry is malformed (a bug in the committed catalogue).
    #[error("{file}: {message}")]
    Catalogue {
        /// The entry's file.
        file: String,
        /// What is wrong.
        message: String,
    },
    /// No entry has this name.
    #[error("no dataset {name:?} in the catalogue (known: {})", known.join(", "))]
    UnknownDataset {
        /// The name asked for.
        name: String,
        /// The names there are.
        known: Vec<String>,
    },
    /// The server answered with an error status (a 404: the file is not there).
    #[error("{url}: HTTP {status}{}", if *status == 404 { " (not found)" } else { "" })]
    Http {
        /// The URL requested.
        url: String,
        /// The HTTP status.
        status: u16,
    },
    /// The server sent nothing for longer than the stall timeout.
    #[error(
        "{url}: the server sent nothing for {timeout_s} s (stalled; set \
         TERRABENCH_FETCH_TIMEOUT_S to wait longer); run the fetch again to resume"
    )]
    Stalled {
        /// The URL requested.
        url: String,
        /// The stall timeout in seconds.
        timeout_s: u64,
    },
    /// The connection failed or broke before the whole file came.
    #[error("{url}: {message}; run the fetch again to resume")]
    Transport {
        /// The URL requested.
        url: String,
        /// What happened.
        message: String,
    },
    /// A downloaded file is not the one the catalogue pins; it was deleted.
    #[error("{path} (from {url}): {what} is {got}, the catalogue says {expected}; the bad copy was deleted")]
    Mismatch {
        /// The file's path in the source.
        path: String,
        /// Where it came from.
        url: String,
        /// `size`, `sha256` or `git blob id`.
        what: &'static str,
        /// What the catalogue pins.
        expected: String,
        /// What arrived.
        got: String,
    },
    /// The disk holding the cache or the output is full.
    #[error("{path}: no space left on the device (free some space, or set TERRABENCH_HOME to another disk)")]
    DiskFull {
        /// The file being written.
        path: PathBuf,
    },
    /// Reading or writing a local file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// Neither `TERRABENCH_HOME` nor a cache folder of the user could be found.
    #[error("no cache folder: set TERRABENCH_HOME (or XDG_CACHE_HOME or HOME)")]
    NoHome,
    /// Converting the fetched files failed, or the output could not be written.
    #[error(transparent)]
    Dataset(#[from] crate::Error),
}

impl FetchError {
    /// An I/O error on `path`: a full disk is named as such.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        let path = path.into();
        if source.kind() == std::io::ErrorKind::StorageFull || source.raw_os_error() == Some(28) {
            return FetchError::DiskFull { path };
        }
        FetchError::Io { path, source }
    }
}

impl From<terrabench_core::Error> for FetchError {
    fn from(e: terrabench_core::Error) -> Self {
        FetchError::Dataset(e.into())
    }
}
