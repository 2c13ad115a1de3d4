//! File system calls over a whole output folder, several at once: flushing a staging
//! folder before it is published and removing an old copy. Most of their time is spent
//! waiting on the file system, and side by side the waits overlap instead of adding up.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::error::{Error, Result};

/// Best-effort removal of the file or folder `path` (a folder with everything in it).
pub(super) fn remove_path(path: &Path) {
    let meta = std::fs::symlink_metadata(path);
    let _ = match meta {
        Ok(m) if m.is_dir() => {
            remove_tree(path);
            // Whatever the parallel pass left (an entry that appeared meanwhile).
            std::fs::remove_dir_all(path)
        }
        Ok(_) => std::fs::remove_file(path),
        Err(_) => Ok(()),
    };
}

/// Removes the folder `path`: its files (and links) several at once ([`AT_ONCE`]), then
/// its folders, the deepest first, those of one depth at once. Freeing a file's blocks
/// waits on the file system (about 4 ms an `unlink` on ext4 here, whatever the size);
/// side by side the waits overlap instead of adding up. Errors are left to the caller's
/// `remove_dir_all`.
fn remove_tree(path: &Path) {
    let mut files = Vec::new();
    let mut folders: Vec<(usize, PathBuf)> = Vec::new();
    let mut pending = vec![(0, path.to_path_buf())];
    while let Some((depth, dir)) = pending.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for entry in entries.flatten() {
            match entry.file_type() {
                Ok(t) if t.is_dir() => pending.push((depth + 1, entry.path())),
                _ => files.push(entry.path()),
            }
        }
        folders.push((depth, dir));
    }
    let _ = at_once(&files, |f| {
        std::fs::remove_file(f).map_err(|e| Error::io(f, e))
    });
    folders.sort_by_key(|f| std::cmp::Reverse(f.0));
    for level in folders.chunk_by(|a, b| a.0 == b.0) {
        let _ = at_once(level, |(_, d)| {
            std::fs::remove_dir(d).map_err(|e| Error::io(d, e))
        });
    }
}

/// `fsync` of every file and folder under `path` (or of the file `path`), several at once
/// ([`AT_ONCE`]): the file system then writes them back side by side and commits its
/// journal once for the lot, not once per file. Only the rename that publishes the output
/// needs them all done first; their order among themselves does not matter.
pub(super) fn sync_tree(path: &Path) -> Result<()> {
    let mut paths = Vec::new();
    tree_paths(path, &mut paths)?;
    at_once(&paths, |path| {
        File::open(path)
            .and_then(|f| f.sync_all())
            .map_err(|e| Error::io(path, e))
    })
}

/// Runs `f` on every item of `items`, up to [`AT_ONCE`] at a time on threads of their
/// own (file system calls that mostly wait); a thread stops at its first error, and the
/// first in thread order is returned.
fn at_once<T: Sync>(items: &[T], f: impl Fn(&T) -> Result<()> + Sync) -> Result<()> {
    let next = AtomicUsize::new(0);
    let some = || -> Result<()> {
        while let Some(item) = items.get(next.fetch_add(1, Ordering::Relaxed)) {
            f(item)?;
        }
        Ok(())
    };
    std::thread::scope(|scope| {
        let helpers: Vec<_> = (1..AT_ONCE.min(items.len()))
            .map(|_| scope.spawn(some))
            .collect();
        let own = some();
        helpers
            .into_iter()
            .map(|h| h.join().expect("a file system thread does not panic"))
            .fold(own, Result::and)
    })
}

/// Most file system calls [`at_once`] has in flight at once.
const AT_ONCE: usize = 8;

/// Every file and folder under `path` (or the file `path`), folders after their content;
/// other entries (symbolic links) are left out.
fn tree_paths(path: &Path, out: &mut Vec<PathBuf>) -> Result<()> {
    let meta = std::fs::symlink_metadata(path).map_err(|e| Error::io(path, e))?;
    if meta.is_dir() {
        for entry in std::fs::read_dir(path).map_err(|e| Error::io(path, e))? {
            let entry = entry.map_err(|e| Error::io(path, e))?;
            tree_paths(&entry.path(), out)?;
        }
    } else if !meta.is_file() {
        return Ok(());
    }
    out.push(path.to_path_buf());
    Ok(())
}
