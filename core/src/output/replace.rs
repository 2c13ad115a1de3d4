//! Replacing an existing folder output without ever losing both copies: the old copy is
//! renamed to a backup before the new one takes its name and removed only after, and the
//! next writer of a target whose writer was killed in between restores the backup.

use std::path::{Path, PathBuf};

use super::{remove_path, siblings_with_prefix, sync_parent, target_name};
use crate::error::{Error, Result};

/// A step of [`super::Output::publish`] replacing an existing folder, where a test-only hook
/// ([`set_replace_hook`]) may stop the process as a crash would.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReplaceStep {
    /// The old folder has been renamed to its backup (`.NAME.old-PID`); the new one is
    /// not in place yet.
    OldSetAside,
    /// The new folder is in place; the backup is not removed yet.
    NewInPlace,
}

/// The hook called at each [`ReplaceStep`], if a binary set one.
static REPLACE_HOOK: std::sync::OnceLock<fn(ReplaceStep)> = std::sync::OnceLock::new();

/// Sets the function called at each [`ReplaceStep`] (once per process; later calls are
/// ignored). Only test builds set one, to kill the process between the renames and check
/// that the next writer recovers.
pub fn set_replace_hook(hook: fn(ReplaceStep)) {
    let _ = REPLACE_HOOK.set(hook);
}

fn replace_step(step: ReplaceStep) {
    if let Some(hook) = REPLACE_HOOK.get() {
        hook(step);
    }
}

/// Moves `stage` onto `target` and flushes the parent folder, so the new folder is on
/// disk under its name when this returns; an existing target is renamed to its backup
/// first (`.NAME.old-PID`, which no writer takes for a staging copy) and removed only once
/// the new folder is in place, so at every point one complete copy exists under a known
/// name: a writer killed between the renames leaves the backup, which the next writer of
/// the target restores ([`recover`]). The backup's removal is not flushed in turn: lost
/// in a crash, it leaves a backup beside a complete target, which the next writer
/// removes ([`recover`]); one `fsync` of the parent per replacement, not two.
pub(super) fn replace_folder(stage: &Path, target: &Path) -> Result<()> {
    let (parent, name) = target_name(target)?;
    let aside = backup_path(&parent, &name);
    let had_old = target.exists() || target.is_symlink();
    if had_old {
        std::fs::rename(target, &aside).map_err(|e| Error::io(target, e))?;
        replace_step(ReplaceStep::OldSetAside);
    }
    if let Err(e) = std::fs::rename(stage, target) {
        if had_old {
            let _ = std::fs::rename(&aside, target);
        }
        return Err(Error::io(target, e));
    }
    sync_parent(target);
    if had_old {
        replace_step(ReplaceStep::NewInPlace);
        remove_path(&aside);
    }
    Ok(())
}

/// The backup an existing `parent/name` is renamed to while this process replaces it.
fn backup_path(parent: &Path, name: &str) -> PathBuf {
    parent.join(format!(".{name}.old-{}", std::process::id()))
}

/// Backups (`.NAME.old-PID`) that writers killed while replacing `parent/name` left.
fn backups(parent: &Path, name: &str) -> Vec<PathBuf> {
    siblings_with_prefix(parent, &format!(".{name}.old-"))
}

/// Mends what a writer killed during [`replace_folder`] left, under the target's lock:
/// with the target missing, the newest backup (a complete old copy: it was renamed whole)
/// is renamed back onto it; then every other backup is removed (the new copy was in
/// place, or a newer backup was restored).
pub(super) fn recover(parent: &Path, name: &str, target: &Path) -> Result<()> {
    let mut left = backups(parent, name);
    if left.is_empty() {
        return Ok(());
    }
    left.sort_by_key(|p| std::fs::symlink_metadata(p).and_then(|m| m.modified()).ok());
    if !(target.exists() || target.is_symlink()) {
        let newest = left.pop().expect("not empty");
        std::fs::rename(&newest, target).map_err(|e| Error::io(&newest, e))?;
        sync_parent(target);
    }
    for stale in left {
        remove_path(&stale);
    }
    Ok(())
}
