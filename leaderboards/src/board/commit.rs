//! All-or-nothing board writes. A change stages its new prediction files under names no
//! stored file has (a replaced entry's new file never overwrites the old one), then
//! replaces `board.json` by one rename: before it the old board is whole, after it the
//! new one. Files the board no longer names (a replaced entry's old file, the staged files
//! of a write that failed or was killed, `.board.json.tmp-*`) are stale: the writer
//! removes them under the board's lock ([`tidy`]) and `verify` lists them
//! ([`stale_files`]).

use std::path::{Path, PathBuf};

use super::{Actor, BoardFile, BOARD_JSON, PREDICTIONS_DIR};
use crate::error::{Error, Result};
use crate::results::BenchmarkInfo;
use crate::signing::Keyring;
use crate::truth::Truth;

/// What a board is checked against: the benchmark and truths the caller derived from the
/// board's task, and the keys whose signatures count.
#[derive(Debug, Clone, Copy)]
pub struct Against<'a> {
    /// The benchmark the task gives.
    pub benchmark: &'a BenchmarkInfo,
    /// One truth per window length of the task.
    pub truths: &'a [Truth],
    /// The listed public keys.
    pub keys: &'a Keyring,
}

/// A point of a board write, reported to [`Writer`]'s observer (the CLI's kill points).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    /// One new prediction file is written (under a name the board does not use yet).
    FileWritten,
    /// Every new file is written; `board.json` is not replaced yet.
    Staged,
    /// `board.json` is replaced; stale files are not removed yet.
    Swapped,
}

/// Who writes a board, and an observer of each [`Step`] of the write.
pub struct Writer<'a> {
    /// Stamped on the history events.
    pub actor: Actor,
    on_step: Box<dyn FnMut(Step) + 'a>,
}

impl<'a> Writer<'a> {
    /// A writer stamping `actor`, observing nothing.
    pub fn new(actor: Actor) -> Writer<'a> {
        Writer {
            actor,
            on_step: Box::new(|_| {}),
        }
    }

    /// The same writer calling `f` at each step.
    pub fn observed(self, f: impl FnMut(Step) + 'a) -> Writer<'a> {
        Writer {
            on_step: Box::new(f),
            ..self
        }
    }

    fn step(&mut self, s: Step) {
        (self.on_step)(s)
    }
}

/// The path (relative to the board) for entry file stem `stem`'s new prediction file of
/// extension `ext` and hash `sha`: `predictions/STEM.EXT` unless a stored file of other
/// content has it, else `predictions/STEM~HASH12.EXT` (`~` is in no entry name). `None`
/// when a file of that content is already there (nothing to write).
pub(super) fn fresh_path(
    board_dir: &Path,
    stem: &str,
    ext: &str,
    sha: &str,
) -> Result<(String, bool)> {
    let short = sha.trim_start_matches("sha256:");
    let short = &short[..short.len().min(12)];
    for rel in [
        format!("{PREDICTIONS_DIR}/{stem}.{ext}"),
        format!("{PREDICTIONS_DIR}/{stem}~{short}.{ext}"),
    ] {
        let path = board_dir.join(&rel);
        if !path.exists() {
            return Ok((rel, true));
        }
        if super::read_hashed(&path)?.1 == sha {
            return Ok((rel, false));
        }
    }
    Err(Error::rejected(format!(
        "{}: no free name for a new prediction file of {stem:?}",
        board_dir.display()
    )))
}

/// Writes a new prediction file `rel` of the board (never one the board names).
pub(super) fn stage(board_dir: &Path, rel: &str, bytes: &[u8], writer: &mut Writer) -> Result<()> {
    let path = board_dir.join(rel);
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|source| Error::Io {
            path: dir.to_path_buf(),
            source,
        })?;
    }
    crate::write_atomic(&path, bytes)?;
    writer.step(Step::FileWritten);
    Ok(())
}

/// The commit: `board.json` replaced by one rename, then the files it no longer names
/// removed.
pub(super) fn swap(board_dir: &Path, board: &mut BoardFile, writer: &mut Writer) -> Result<()> {
    writer.step(Step::Staged);
    board.write(&board_dir.join(BOARD_JSON))?;
    writer.step(Step::Swapped);
    tidy(board_dir, board)?;
    Ok(())
}

/// Files of the board folder that `board` does not name and no board write keeps: any
/// file under `predictions/` that is no entry's, and the staging files of atomic writes
/// (`.NAME.tmp-PID`) beside `board.json`, `README.md` and `index.html`.
pub fn stale_files(board_dir: &Path, board: &BoardFile) -> Result<Vec<PathBuf>> {
    let mut stale = Vec::new();
    let list = |dir: &Path| -> Result<Vec<PathBuf>> {
        match std::fs::read_dir(dir) {
            Ok(l) => Ok(l.filter_map(|e| e.ok().map(|e| e.path())).collect()),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Vec::new()),
            Err(source) => Err(Error::Io {
                path: dir.to_path_buf(),
                source,
            }),
        }
    };
    for path in list(&board_dir.join(PREDICTIONS_DIR))? {
        let rel = path
            .strip_prefix(board_dir)
            .map(|r| r.to_string_lossy().replace('\\', "/"))
            .unwrap_or_default();
        if path.is_file() && !board.entries.iter().any(|e| e.predictions == rel) {
            stale.push(path);
        }
    }
    for path in list(board_dir)? {
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
        let tmp = name.is_some_and(|n| {
            ["board.json", "README.md", "index.html"]
                .iter()
                .any(|f| n.starts_with(&format!(".{f}.tmp-")))
        });
        if tmp && path.is_file() {
            stale.push(path);
        }
    }
    stale.sort();
    Ok(stale)
}

/// Removes the [`stale_files`] of the board (call under the board's lock, on a board
/// that verified); returns them.
pub(super) fn tidy(board_dir: &Path, board: &BoardFile) -> Result<Vec<PathBuf>> {
    let stale = stale_files(board_dir, board)?;
    for path in &stale {
        std::fs::remove_file(path).map_err(|source| Error::Io {
            path: path.clone(),
            source,
        })?;
    }
    Ok(stale)
}

/// Removes the files a failed write staged (best effort: what is left is stale, and the
/// next write removes it).
pub(super) fn unstage(board_dir: &Path, staged: &[String]) {
    for rel in staged {
        let _ = std::fs::remove_file(board_dir.join(rel));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::fixtures;

    #[test]
    fn new_files_never_overwrite_and_unnamed_files_are_stale() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::create_dir_all(d.join(PREDICTIONS_DIR)).unwrap();
        let (old, new) = (b"old".as_slice(), b"new".as_slice());
        std::fs::write(d.join("predictions/svm.parquet"), old).unwrap();
        let sha = |b: &[u8]| crate::sha256_hex(b);
        // The same content: nothing to write; other content: a name beside it.
        assert_eq!(
            fresh_path(d, "svm", "parquet", &sha(old)).unwrap(),
            ("predictions/svm.parquet".to_string(), false)
        );
        let (rel, write) = fresh_path(d, "svm", "parquet", &sha(new)).unwrap();
        assert!(write && rel.starts_with("predictions/svm~") && rel.ends_with(".parquet"));
        assert_eq!(
            fresh_path(d, "pnn", "csv", &sha(new)).unwrap().0,
            "predictions/pnn.csv"
        );
        // Every file no entry names is stale, and the staging files of atomic writes.
        let mut board = fixtures::single_window_no_latency();
        board.entries.truncate(1);
        board.entries[0].predictions = "predictions/svm.parquet".into();
        std::fs::write(d.join(&rel), new).unwrap();
        std::fs::write(d.join(".board.json.tmp-77"), "").unwrap();
        std::fs::write(d.join("notes.txt"), "").unwrap();
        let stale = stale_files(d, &board).unwrap();
        assert_eq!(stale, [d.join(".board.json.tmp-77"), d.join(&rel)]);
        assert_eq!(tidy(d, &board).unwrap(), stale);
        assert!(stale_files(d, &board).unwrap().is_empty());
        assert!(d.join("notes.txt").is_file() && d.join("predictions/svm.parquet").is_file());
    }
}
