//! The cache of fetched datasets: `TERRABENCH_HOME` (default `$XDG_CACHE_HOME/terrabench`,
//! else `~/.cache/terrabench`).
//!
//! - `files/<key>`: downloaded files, content-addressed (`sha256-<hex>`, or
//!   `git-<blob id>` for a file the catalogue pins by blob id only). A download is
//!   written to `files/<key>.part`, verified, then renamed: a file under its key is
//!   always complete and verified; a `.part` is only ever resumed, never used.
//! - `datasets/<name>-<version>/`: converted datasets, written through the staged
//!   [`terrabench_core::output::Output`].
//! - `locks/`: one lock per dataset, held for a whole fetch, so two fetches of one
//!   dataset run one after the other and the second finds the first's work.
//! - `tmp/`: source trees (links into `files/`) and imports being assembled.

use std::path::{Path, PathBuf};

use super::error::{FetchError, FetchResult};
use super::{Entry, File};
use terrabench_core::output::TargetLock;

/// A cache folder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Home {
    root: PathBuf,
}

impl Home {
    /// The cache at `root`.
    pub fn at(root: impl Into<PathBuf>) -> Home {
        Home { root: root.into() }
    }

    /// `TERRABENCH_HOME`, else `$XDG_CACHE_HOME/terrabench`, else `$HOME/.cache/terrabench`.
    pub fn from_env() -> FetchResult<Home> {
        let var = |k: &str| {
            std::env::var_os(k)
                .filter(|v| !v.is_empty())
                .map(PathBuf::from)
        };
        if let Some(home) = var("TERRABENCH_HOME") {
            return Ok(Home::at(home));
        }
        if let Some(xdg) = var("XDG_CACHE_HOME") {
            return Ok(Home::at(xdg.join("terrabench")));
        }
        var("HOME")
            .map(|h| Home::at(h.join(".cache").join("terrabench")))
            .ok_or(FetchError::NoHome)
    }

    /// The cache folder.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Where a verified copy of `file` is kept.
    pub fn file_path(&self, file: &File) -> PathBuf {
        let key = match (&file.sha256, &file.git_blob) {
            (Some(sha), _) => format!("sha256-{sha}"),
            (None, Some(blob)) => format!("git-{blob}"),
            (None, None) => unreachable!("a catalogue file has a checksum (Entry::check)"),
        };
        self.root.join("files").join(key)
    }

    /// Where an unfinished download of `file` is kept.
    pub fn part_path(&self, file: &File) -> PathBuf {
        let mut p = self.file_path(file).into_os_string();
        p.push(".part");
        PathBuf::from(p)
    }

    /// The converted dataset of `entry` in the cache.
    pub fn dataset_dir(&self, entry: &Entry) -> PathBuf {
        self.root.join("datasets").join(entry.slug())
    }

    /// A fresh scratch folder (removed when dropped).
    pub fn scratch(&self) -> FetchResult<tempfile::TempDir> {
        let tmp = self.root.join("tmp");
        std::fs::create_dir_all(&tmp).map_err(|e| FetchError::io(&tmp, e))?;
        tempfile::Builder::new()
            .prefix("fetch-")
            .tempdir_in(&tmp)
            .map_err(|e| FetchError::io(&tmp, e))
    }

    /// Takes the lock of `entry`'s fetch, waiting while another process holds it.
    pub fn lock(&self, entry: &Entry) -> FetchResult<TargetLock> {
        let dir = self.root.join("locks");
        std::fs::create_dir_all(&dir).map_err(|e| FetchError::io(&dir, e))?;
        Ok(TargetLock::acquire(&dir.join(entry.slug()))?)
    }

    /// Takes the lock of one cached file (two datasets may share a file).
    pub fn lock_file(&self, file: &File) -> FetchResult<TargetLock> {
        let path = self.file_path(file);
        let dir = path.parent().expect("files/ is the parent");
        std::fs::create_dir_all(dir).map_err(|e| FetchError::io(dir, e))?;
        Ok(TargetLock::acquire(&path)?)
    }
}
