//! One home for writing outputs: datasets, synthetic recordings, split files, run
//! directories, exports, leaderboards and model checkpoints are all written the same way.
//!
//! - **Staged**: the output is assembled in a hidden sibling (`.NAME.tmp-PID`), every file
//!   and folder in it is flushed to disk (`fsync`, several at once), and it is renamed
//!   onto the target at the end. A failure at any point removes the staging copy; readers
//!   never see half an output.
//! - **Locked**: an advisory lock (`.NAME.lock` beside the target) is held from the first
//!   check to the rename, so a second writer to the same target fails at once with a
//!   message instead of silently losing one of the two results. Staging copies left by a
//!   killed writer are removed by the next one, which holds the lock.
//! - **Never destructive**: an existing target is replaced only with `force`, and only
//!   when it is an output of the same kind that terrabench wrote (its marker file,
//!   [`OutputKind::marker`], parses as a JSON object carrying the kind's tag,
//!   [`OutputKind::marker_tag`]: a file of that name alone is not enough); a target equal
//!   to, inside, or containing any input of the command is refused, `force` or not.
//! - **Never both copies lost**: a replaced target is renamed to a backup
//!   (`.NAME.old-PID`) before the new copy takes its name and removed only after; the next
//!   writer of a target killed in between restores the backup if the target is missing.
//!
//! Names that become paths (entry names, `--name`) go through [`check_name`], so they
//! cannot leave their folder.

mod lock;
mod replace;
mod tree;

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

pub use lock::TargetLock;
use replace::{recover, replace_folder};
pub use replace::{set_replace_hook, ReplaceStep};
use tree::{remove_path, sync_tree};

use crate::error::{Error, Result};

/// The `format` field of a split file (the dataset crate's `splits::SPLIT_FORMAT` is this
/// constant): defined here so this module, which every writer uses, depends on no writer.
pub const SPLIT_FORMAT_TAG: &str = "terrabench-split";

/// What an output is; decides its marker and how it is described in messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputKind {
    /// A dataset folder (`convert`), marked by `dataset.json`.
    Dataset,
    /// A folder of synthetic bags (`synth`), marked by `synth.json`.
    Recordings,
    /// A folder of synthetic terrain scenes (`synth --preset scenes`), marked by
    /// `scenes.json`.
    Scenes,
    /// A split file (`split`): one JSON file of format `terrabench-split`.
    Split,
    /// A run directory (`bench`, `merge`, `score`), marked by `run.json`.
    Run,
    /// An export of a task's windows (`export`), marked by `task.json`.
    Export,
    /// A leaderboard folder, marked by `board.json`.
    Board,
    /// Fitted models of a run (`bench --save-models`), marked by `checkpoints.json`.
    Checkpoints,
}

impl OutputKind {
    /// The file whose presence says "terrabench wrote this" (for a split file, the file
    /// itself, recognised by its format tag).
    pub fn marker(self) -> &'static str {
        match self {
            OutputKind::Dataset => "dataset.json",
            OutputKind::Recordings => "synth.json",
            OutputKind::Scenes => "scenes.json",
            OutputKind::Split => "",
            OutputKind::Run => "run.json",
            OutputKind::Export => "task.json",
            OutputKind::Board => "board.json",
            OutputKind::Checkpoints => "checkpoints.json",
        }
    }

    /// Words for messages: "a dataset", "a split file", ...
    pub fn noun(self) -> &'static str {
        match self {
            OutputKind::Dataset => "a dataset",
            OutputKind::Recordings => "a folder of synthetic recordings",
            OutputKind::Scenes => "a folder of synthetic scenes",
            OutputKind::Split => "a split file",
            OutputKind::Run => "a run directory",
            OutputKind::Export => "an export",
            OutputKind::Board => "a leaderboard",
            OutputKind::Checkpoints => "a folder of model checkpoints",
        }
    }

    /// The field and value that the marker (a split file: the file itself) holds as a
    /// JSON object, telling terrabench's output of this kind from a file that only has
    /// the marker's name. Every writer writes its marker with this field.
    pub const fn marker_tag(self) -> (&'static str, &'static str) {
        match self {
            OutputKind::Dataset => ("format", "terrabench-dataset"),
            OutputKind::Recordings => ("generator", "terrabench synth"),
            OutputKind::Scenes => ("generator", "terrabench synth --preset scenes"),
            OutputKind::Split => ("format", SPLIT_FORMAT_TAG),
            OutputKind::Run => ("schema", "terrabench-run"),
            OutputKind::Export => ("schema", "terrabench-export"),
            OutputKind::Board => ("schema", "terrabench-board"),
            OutputKind::Checkpoints => ("schema", "terrabench-checkpoints"),
        }
    }

    fn is_file(self) -> bool {
        self == OutputKind::Split
    }

    /// Why the existing `path` is not an output of this kind, if it is not one: an empty
    /// folder, or one whose marker parses as a JSON object carrying [`Self::marker_tag`]
    /// (a split file: the file itself), is one; a marker's name alone is not enough.
    fn not_mine(self, path: &Path) -> Option<String> {
        let marker = match self.is_file() {
            true if !path.is_file() => return Some("it is a folder, not a file".into()),
            true => path.to_path_buf(),
            false if !path.is_dir() => return Some("it is a file, not a folder".into()),
            false => {
                let empty = std::fs::read_dir(path).is_ok_and(|mut d| d.next().is_none());
                if empty {
                    return None;
                }
                path.join(self.marker())
            }
        };
        if !marker.is_file() {
            return Some(format!(
                "it is not {} (no {} in it)",
                self.noun(),
                self.marker()
            ));
        }
        let (field, value) = self.marker_tag();
        let tagged = File::open(&marker)
            .ok()
            .and_then(|f| serde_json::from_reader(std::io::BufReader::new(f)).ok())
            .is_some_and(|v: serde_json::Value| {
                v.get(field).and_then(|f| f.as_str()) == Some(value)
            });
        let shown = match self.is_file() {
            true => "the file".to_string(),
            false => self.marker().to_string(),
        };
        (!tagged).then(|| {
            format!(
                "it is not {} ({shown} is not terrabench's: no JSON object with \"{field}\": \"{value}\")",
                self.noun()
            )
        })
    }
}

/// An output being written: locked, checked, and staged beside its target until
/// [`Output::publish`]. Dropped unpublished (an error anywhere), its staging copy is
/// removed and the target is untouched.
#[derive(Debug)]
pub struct Output {
    target: PathBuf,
    stage: PathBuf,
    kind: OutputKind,
    published: bool,
    _lock: TargetLock,
}

impl Output {
    /// Starts writing `target`, an output of `kind`, for a command that reads `inputs`.
    ///
    /// Missing parent folders of the target are created. Refused, before anything is
    /// written: a target without a file or folder name; a target equal to, inside, or
    /// containing an input;
    /// a target another process is writing; an existing target without `force`; and,
    /// with `force`, an existing target that is not an output of this kind. Staging
    /// copies of earlier, killed writers to the same target are removed.
    pub fn begin(target: &Path, kind: OutputKind, inputs: &[&Path], force: bool) -> Result<Output> {
        let (parent, name, lock) = claim(target, inputs)?;
        if target.exists() || target.is_symlink() {
            if !force {
                return Err(Error::OutputExists {
                    path: target.to_path_buf(),
                });
            }
            if let Some(why) = kind.not_mine(target) {
                return Err(Error::invalid(
                    target,
                    format!(
                        "refusing to replace it: {why}; --force replaces only {} that \
                         terrabench wrote",
                        kind.noun()
                    ),
                ));
            }
        }
        remove_stale(&parent, &name);
        let stage = stage_path(&parent, &name);
        if !kind.is_file() {
            std::fs::create_dir(&stage).map_err(|e| Error::io(&stage, e))?;
        }
        Ok(Output::staged(target, stage, kind, lock))
    }

    /// Like [`Output::begin`] for a folder output that continues an earlier writer's work
    /// (`bench --resume`): an existing target of this kind may be replaced (as with
    /// `force`), and the new staging folder starts with what the earlier writer left: the
    /// newest staging copy of a killed writer (moved, not copied), else a copy of the
    /// existing target, else nothing. The caller checks every file it reuses.
    pub fn resume(target: &Path, kind: OutputKind, inputs: &[&Path]) -> Result<Output> {
        let (parent, name, lock) = claim(target, inputs)?;
        if target.exists() || target.is_symlink() {
            if let Some(why) = kind.not_mine(target) {
                return Err(Error::invalid(
                    target,
                    format!("refusing to resume into it: {why}"),
                ));
            }
        }
        let stage = stage_path(&parent, &name);
        let stale = stale_stages(&parent, &name);
        let newest = stale
            .iter()
            .filter(|p| p.is_dir())
            .max_by_key(|p| std::fs::metadata(p).and_then(|m| m.modified()).ok())
            .cloned();
        for other in stale.iter().filter(|p| Some(*p) != newest.as_ref()) {
            remove_path(other);
        }
        match newest {
            Some(old) => std::fs::rename(&old, &stage).map_err(|e| Error::io(&old, e))?,
            None if target.is_dir() => copy_tree(target, &stage)?,
            None => std::fs::create_dir(&stage).map_err(|e| Error::io(&stage, e))?,
        }
        Ok(Output::staged(target, stage, kind, lock))
    }

    fn staged(target: &Path, stage: PathBuf, kind: OutputKind, lock: TargetLock) -> Output {
        Output {
            target: target.to_path_buf(),
            stage,
            kind,
            published: false,
            _lock: lock,
        }
    }

    /// Where to write: the staging folder (folder outputs) or the staging file path (a
    /// split file), renamed onto the target by [`Output::publish`].
    pub fn stage(&self) -> &Path {
        &self.stage
    }

    /// The final path.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Flushes everything staged to disk and renames it onto the target, replacing an
    /// existing one (moved aside first, removed once the new one is in place, restored if
    /// the rename fails).
    pub fn publish(mut self) -> Result<()> {
        if !self.stage.exists() {
            return Err(Error::invalid(
                &self.stage,
                format!("nothing was written for {}", self.target.display()),
            ));
        }
        sync_tree(&self.stage)?;
        if self.kind.is_file() {
            std::fs::rename(&self.stage, &self.target).map_err(|e| Error::io(&self.target, e))?;
            sync_parent(&self.target);
        } else {
            // Flushes the parent itself, before removing the old copy.
            replace_folder(&self.stage, &self.target)?;
        }
        self.published = true;
        Ok(())
    }
}

impl Drop for Output {
    fn drop(&mut self) {
        if !self.published {
            remove_path(&self.stage);
        }
    }
}

/// Writes `bytes` to `path` through a staging file beside it (flushed, then renamed), so
/// the file is either the old one or the complete new one. For files inside an output
/// that is updated in place under its [`TargetLock`] (a board), or inside a staging
/// folder.
pub fn write_file_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let (parent, name) = split_target(path)?;
    let tmp = parent.join(format!(".{name}.tmp-{}", std::process::id()));
    let written = File::create(&tmp)
        .and_then(|mut f| {
            f.write_all(bytes)?;
            f.sync_all()
        })
        .and_then(|_| std::fs::rename(&tmp, path));
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(path, e));
    }
    Ok(())
}

/// Writes `value` as pretty JSON with a trailing newline, atomically
/// ([`write_file_atomic`]).
pub fn write_json_atomic<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    write_file_atomic(path, &json_bytes(value))
}

/// Writes `value` as [`write_json_atomic`] does, to a file inside a staging folder
/// ([`Output::stage`]): no staging file and `fsync` of its own, because the folder is
/// private until [`Output::publish`], which flushes every file in it.
pub fn write_staged_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    std::fs::write(path, json_bytes(value)).map_err(|e| Error::io(path, e))
}

/// `value` as pretty JSON with a trailing newline.
fn json_bytes<T: serde::Serialize>(value: &T) -> Vec<u8> {
    let mut bytes = serde_json::to_vec_pretty(value).expect("serializable");
    bytes.push(b'\n');
    bytes
}

/// Checks that `name` can be used as one file or folder name inside an output: letters,
/// digits and `._-+@=`, not empty, not starting with a dot, at most 200 bytes. `what`
/// names the thing in the message (`--name`, `entry name`).
pub fn check_name(what: &str, name: &str) -> Result<()> {
    let ok = |c: char| c.is_ascii_alphanumeric() || "._-+@=".contains(c);
    let why = if name.is_empty() {
        Some("it is empty".to_string())
    } else if name.starts_with('.') {
        Some("it starts with a dot".to_string())
    } else if name.len() > 200 {
        Some(format!("it is {} bytes long (at most 200)", name.len()))
    } else {
        name.chars()
            .find(|&c| !ok(c))
            .map(|c| format!("it contains {c:?}"))
    };
    match why {
        None => Ok(()),
        Some(why) => Err(Error::Usage(format!(
            "{what} {name:?} cannot be a file name: {why} (use letters, digits and ._-+@=)"
        ))),
    }
}

/// The parent folder (which must exist) and the file name of an output path.
fn split_target(target: &Path) -> Result<(PathBuf, String)> {
    let (parent, name) = target_name(target)?;
    if !parent.is_dir() {
        return Err(Error::invalid(
            target,
            format!("its folder {} does not exist", parent.display()),
        ));
    }
    Ok((parent, name))
}

/// The parent folder (`.` for a bare name) and the file name of an output path.
fn target_name(target: &Path) -> Result<(PathBuf, String)> {
    let name = match target.file_name() {
        Some(n) if !matches!(n.to_str(), Some(".") | Some("..")) => {
            n.to_string_lossy().into_owned()
        }
        _ => {
            return Err(Error::invalid(
                target,
                "output path has no file or folder name",
            ))
        }
    };
    let parent = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    Ok((parent, name))
}

/// Refuses a target equal to, inside, or containing one of `inputs` (compared as real,
/// absolute paths; inputs that do not exist are left to the command to report). Part of
/// [`Output::begin`]; also for outputs updated in place.
pub fn refuse_inputs(target: &Path, inputs: &[&Path]) -> Result<()> {
    let resolved = resolve(target)?;
    for input in inputs {
        let Ok(real) = std::fs::canonicalize(input) else {
            continue;
        };
        let relation = if resolved == real {
            "is"
        } else if resolved.starts_with(&real) {
            "is inside"
        } else if real.starts_with(&resolved) {
            "contains"
        } else {
            continue;
        };
        return Err(Error::invalid(
            target,
            format!(
                "refusing to write here: the output {relation} the input {} of this command",
                input.display()
            ),
        ));
    }
    Ok(())
}

/// `path` as a real, absolute path: its deepest existing ancestor canonicalized, the rest
/// (folders still to be created) appended.
pub fn resolve(path: &Path) -> Result<PathBuf> {
    let mut rest = Vec::new();
    let mut at = path.to_path_buf();
    loop {
        match std::fs::canonicalize(&at) {
            Ok(real) => {
                return Ok(rest
                    .iter()
                    .rev()
                    .fold(real, |p, c: &std::ffi::OsString| p.join(c)))
            }
            Err(e) => match (at.file_name(), at.parent()) {
                (Some(name), Some(parent)) => {
                    rest.push(name.to_os_string());
                    at = if parent.as_os_str().is_empty() {
                        PathBuf::from(".")
                    } else {
                        parent.to_path_buf()
                    };
                }
                _ => return Err(Error::io(path, e)),
            },
        }
    }
}

/// What every writer of `target` does first: checks its name and that it is none of the
/// `inputs`, creates its parent folders, takes its lock and mends what a writer killed
/// while replacing it left ([`recover`]); returns (parent, name, lock).
fn claim(target: &Path, inputs: &[&Path]) -> Result<(PathBuf, String, TargetLock)> {
    let (parent, name) = target_name(target)?;
    refuse_inputs(target, inputs)?;
    std::fs::create_dir_all(&parent).map_err(|e| Error::io(&parent, e))?;
    let lock = TargetLock::try_acquire(target)?;
    recover(&parent, &name, target)?;
    Ok((parent, name, lock))
}

/// This process's staging copy of `parent/name`: `.NAME.tmp-PID`.
fn stage_path(parent: &Path, name: &str) -> PathBuf {
    parent.join(format!(".{name}.tmp-{}", std::process::id()))
}

/// Staging copies (`.NAME.tmp-PID`) that earlier writers of `parent/name` left behind;
/// only called under the target's lock, so none of them is being written.
fn stale_stages(parent: &Path, name: &str) -> Vec<PathBuf> {
    siblings_with_prefix(parent, &format!(".{name}.tmp-"))
}

/// Entries of `parent` named `PREFIX` + a non-empty rest without a dot.
fn siblings_with_prefix(parent: &Path, prefix: &str) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(parent) else {
        return Vec::new();
    };
    entries
        .flatten()
        .filter(|entry| {
            let file = entry.file_name();
            let file = file.to_string_lossy();
            file.strip_prefix(prefix)
                .is_some_and(|rest| !rest.is_empty() && !rest.contains('.'))
        })
        .map(|entry| entry.path())
        .collect()
}

/// Removes staging copies (`.NAME.tmp-…`, no further dot) that killed writers left next
/// to `parent/name`. Called with the target's lock held, so none belongs to a live
/// writer.
fn remove_stale(parent: &Path, name: &str) {
    for stale in stale_stages(parent, name) {
        remove_path(&stale);
    }
}

/// Copies the folder `from` (files and folders, no links followed) to the new `to`.
fn copy_tree(from: &Path, to: &Path) -> Result<()> {
    std::fs::create_dir(to).map_err(|e| Error::io(to, e))?;
    for entry in std::fs::read_dir(from).map_err(|e| Error::io(from, e))? {
        let entry = entry.map_err(|e| Error::io(from, e))?;
        let (src, dst) = (entry.path(), to.join(entry.file_name()));
        let meta = std::fs::symlink_metadata(&src).map_err(|e| Error::io(&src, e))?;
        if meta.is_dir() {
            copy_tree(&src, &dst)?;
        } else if meta.is_file() {
            std::fs::copy(&src, &dst).map_err(|e| Error::io(&src, e))?;
        }
    }
    Ok(())
}

/// Best-effort `fsync` of the folder holding `path`, so the rename itself is durable.
fn sync_parent(path: &Path) {
    if let Some(parent) = path.parent() {
        let parent = if parent.as_os_str().is_empty() {
            Path::new(".")
        } else {
            parent
        };
        if let Ok(dir) = File::open(parent) {
            let _ = dir.sync_all();
        }
    }
}

#[cfg(test)]
mod tests;
