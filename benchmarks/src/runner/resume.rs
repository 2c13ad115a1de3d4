//! Resumable runs (`bench TASK --out RUN_DIR --resume`): every unit file is written with
//! a `.sha256` sidecar as soon as its fold is done, so a run killed halfway leaves its
//! finished units in its staging folder; a resumed run ([`dataset::output::Output::resume`]
//! adopts that folder) keeps a unit only if it verifies and runs the rest. The finished
//! run is the same as an uninterrupted one (timing aside): units are deterministic and
//! `results.json` is computed from the unit files either way.
//!
//! A unit verifies when its sidecar holds the SHA-256 of its bytes (a file cut by the kill
//! or edited since fails), it parses, and it is the unit this run would write: same
//! benchmark id (dataset, split and task), entry, model, window length and fold, the same
//! test windows, and the same code version. Anything else is removed and run again.
//!
//! [`dataset::output::Output::resume`]: terrabench_core::output::Output::resume

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use terrabench_core::hash::sha256_hex;

use super::units::{unit_path, write_json_bytes, UnitFile};
use super::{Prepared, Side};
use crate::task::{EntrySpec, Task};

/// The code version units record and must match to be reused.
pub(crate) const CODE_VERSION: &str = env!("TERRABENCH_CODE_VERSION");

/// `unit`'s sidecar: `fold-<k>.json.sha256`.
fn sidecar(unit: &Path) -> PathBuf {
    let mut s = unit.as_os_str().to_owned();
    s.push(".sha256");
    PathBuf::from(s)
}

/// Writes `unit` into the staging folder `stage`, then its sidecar (so a unit without a
/// matching sidecar was never finished).
pub(crate) fn write_unit(stage: &Path, unit: &UnitFile) -> Result<()> {
    let path = unit_path(stage, &unit.entry, unit.fold);
    let bytes = write_json_bytes(&path, unit)?;
    let side = sidecar(&path);
    std::fs::write(&side, format!("{}\n", sha256_hex(&bytes)))
        .with_context(|| format!("writing {}", side.display()))?;
    crate::test_hooks::reached(crate::test_hooks::KillPoint::UnitWritten);
    Ok(())
}

/// The units `(entry, fold position)` of `units` whose files in `stage` verify (module
/// docs); the others' files are removed.
pub(crate) fn verified_units(
    task: &Task,
    prepared: &[(f64, Prepared)],
    entries: &[EntrySpec],
    units: &[(usize, usize)],
    stage: &Path,
) -> BTreeSet<(usize, usize)> {
    let mut done = BTreeSet::new();
    for &(e, f) in units {
        let spec = &entries[e];
        let fold = task.split.folds[f].index;
        let path = unit_path(stage, &spec.name, fold);
        if !path.exists() {
            continue;
        }
        let test_ids: Vec<u32> = prepared[spec.window]
            .1
            .rows(f, Side::Test)
            .iter()
            .map(|&r| r as u32)
            .collect();
        let ok = read_verified(&path).is_some_and(|u| {
            u.benchmark_id == task.benchmark.id
                && u.entry == spec.name
                && u.preset == spec.preset
                && u.window_s == spec.window_s
                && u.fold == fold
                && u.code_version == CODE_VERSION
                && u.test_ids == test_ids
        });
        if ok {
            done.insert((e, f));
        } else {
            let _ = std::fs::remove_file(&path);
            let _ = std::fs::remove_file(sidecar(&path));
        }
    }
    done
}

/// The unit at `path` if its sidecar matches its bytes and it parses.
fn read_verified(path: &Path) -> Option<UnitFile> {
    let bytes = std::fs::read(path).ok()?;
    let recorded = std::fs::read_to_string(sidecar(path)).ok()?;
    (recorded.trim() == sha256_hex(&bytes)).then_some(())?;
    serde_json::from_slice(&bytes).ok()
}
