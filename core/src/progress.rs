//! Progress reporting for long operations, without tying the library to a terminal.
//! The CLI implements [`Progress`] with progress bars; tests and libraries pass
//! [`NoProgress`].

/// Receives progress of a long operation. Implementations must be cheap and thread-safe:
/// importers call [`Progress::inc`] from worker threads.
pub trait Progress: Sync {
    /// A stage with `total` units of work begins.
    fn start(&self, _total: u64, _stage: &str) {}
    /// `n` more units are done.
    fn inc(&self, _n: u64) {}
    /// The stage is over.
    fn finish(&self) {}
}

/// Reports nothing.
pub struct NoProgress;

impl Progress for NoProgress {}
