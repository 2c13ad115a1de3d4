//! The advisory lock of an output target: `.NAME.lock` beside it, held with `flock` for as
//! long as the writer runs and removed when it is done. The kernel releases it when the
//! process dies, so a killed writer never blocks the next one.

use std::fs::File;
use std::path::{Path, PathBuf};

use super::split_target;
use crate::error::{Error, Result};

/// The advisory lock on one output target: the file `.NAME.lock` beside it, locked for as
/// long as this value lives, and removed when it is dropped.
#[derive(Debug)]
pub struct TargetLock {
    path: PathBuf,
    file: File,
}

impl TargetLock {
    /// Takes the lock of `target`, failing at once if another process holds it.
    pub fn try_acquire(target: &Path) -> Result<TargetLock> {
        Self::take(target, false)
    }

    /// Takes the lock of `target`, waiting while another process holds it (updates that
    /// merge into an existing output, such as a board submission, queue up instead of
    /// failing).
    pub fn acquire(target: &Path) -> Result<TargetLock> {
        Self::take(target, true)
    }

    fn take(target: &Path, wait: bool) -> Result<TargetLock> {
        let (parent, name) = split_target(target)?;
        let path = parent.join(format!(".{name}.lock"));
        // The lock file may be removed by the previous holder between our open and our
        // lock: then we hold a lock on a file nobody else sees, so try again.
        for _ in 0..100 {
            let file = std::fs::OpenOptions::new()
                .create(true)
                .truncate(false)
                .write(true)
                .open(&path)
                .map_err(|e| Error::io(&path, e))?;
            if wait {
                file.lock().map_err(|e| Error::io(&path, e))?;
            } else {
                match file.try_lock() {
                    Ok(()) => {}
                    Err(std::fs::TryLockError::WouldBlock) => {
                        return Err(Error::Locked {
                            path: target.to_path_buf(),
                            lock: path,
                        })
                    }
                    Err(std::fs::TryLockError::Error(e)) => return Err(Error::io(&path, e)),
                }
            }
            if same_file(&file, &path) {
                return Ok(TargetLock { path, file });
            }
        }
        Err(Error::invalid(
            &path,
            "could not take the lock (it keeps changing)",
        ))
    }
}

impl Drop for TargetLock {
    fn drop(&mut self) {
        // Removed while still locked, so a waiter re-checks and creates a fresh one.
        let _ = std::fs::remove_file(&self.path);
        let _ = self.file.unlock();
    }
}

#[cfg(unix)]
fn same_file(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), std::fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_file: &File, path: &Path) -> bool {
    path.exists()
}
