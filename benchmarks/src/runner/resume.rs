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
//! test windows, the same code version, and the same recipe: the entry's training
//! overrides (`max_epochs`, `seed`, `learning_rate`) and the model's configuration hash.
//! Anything else is removed and run again, and stderr names the unit and what differs.
//!
//! [`dataset::output::Output::resume`]: terrabench_core::output::Output::resume

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use terrabench_core::hash::sha256_hex;

use super::units::{config_hash, unit_key, unit_path, write_json_bytes, UnitFile, UnitOverrides};
use super::{ModelSource, Prepared, Side};
use crate::featurize::Featurizer;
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
/// docs); the others' files are removed, and each is named on stderr with what differs.
pub(crate) fn verified_units(
    task: &Task,
    prepared: &[(f64, Prepared)],
    entries: &[EntrySpec],
    units: &[(usize, usize)],
    stage: &Path,
    sources: &dyn for<'e> Fn(&'e EntrySpec) -> Result<ModelSource<'e>>,
) -> Result<BTreeSet<(usize, usize)>> {
    let mut done = BTreeSet::new();
    let mut configs: BTreeMap<usize, Option<String>> = BTreeMap::new();
    for &(e, f) in units {
        let spec = &entries[e];
        let fold = task.split.folds[f].index;
        let path = unit_path(stage, &spec.name, fold);
        if !path.exists() {
            continue;
        }
        let p = &prepared[spec.window].1;
        let test_ids: Vec<u32> = p.rows(f, Side::Test).iter().map(|&r| r as u32).collect();
        let why = match read_verified(&path) {
            None => Some("its file does not match its checksum or does not parse".into()),
            Some(u) => {
                let config = match configs.get(&e) {
                    Some(c) => c.clone(),
                    None => {
                        let c = expected_config(task, p, spec, sources)?;
                        configs.insert(e, c.clone());
                        c
                    }
                };
                mismatch(task, spec, fold, &test_ids, config.as_deref(), &u)
            }
        };
        match why {
            None => {
                done.insert((e, f));
            }
            Some(why) => {
                eprintln!(
                    "unit {}: {why}; running it again",
                    unit_key(&spec.name, fold)
                );
                let _ = std::fs::remove_file(&path);
                let _ = std::fs::remove_file(sidecar(&path));
            }
        }
    }
    Ok(done)
}

/// The configuration hash the entry's model has before it is fitted (the configuration
/// is fixed when the model is made, so it is the one a fitted unit records).
fn expected_config(
    task: &Task,
    p: &Prepared,
    spec: &EntrySpec,
    sources: &dyn for<'e> Fn(&'e EntrySpec) -> Result<ModelSource<'e>>,
) -> Result<Option<String>> {
    let source = sources(spec)?;
    let f = Featurizer::for_manifest(
        source.features,
        &task.manifest,
        &p.sensors,
        p.plan.length_ns,
    )?;
    let model = (source.make)(f.blocks()).with_context(|| format!("entry {}", spec.name))?;
    Ok(config_hash(model.as_ref()))
}

/// What makes the unit `u` not the one this run would write, in words; `None` if it is.
fn mismatch(
    task: &Task,
    spec: &EntrySpec,
    fold: usize,
    test_ids: &[u32],
    config: Option<&str>,
    u: &UnitFile,
) -> Option<String> {
    let wanted = UnitOverrides::from(&spec.overrides);
    if u.benchmark_id != task.benchmark.id {
        Some(format!("benchmark {} is not the task's", u.benchmark_id))
    } else if u.entry != spec.name || u.preset != spec.preset || u.fold != fold {
        Some("it is another entry's or fold's".into())
    } else if u.window_s != spec.window_s || u.test_ids != test_ids {
        Some("its test windows are not the task's".into())
    } else if u.code_version != CODE_VERSION {
        Some(format!(
            "fitted by code version {:?}, not {CODE_VERSION:?}",
            u.code_version
        ))
    } else if u.overrides != Some(wanted) {
        let had = u.overrides.map_or("not recorded".into(), |o| o.to_string());
        Some(format!(
            "recipe changed: fitted with {had}, the task has {wanted}"
        ))
    } else if u.config_sha256.as_deref() != config {
        Some(format!(
            "recipe changed: model configuration {} is not the task's {}",
            u.config_sha256.as_deref().unwrap_or("unrecorded"),
            config.unwrap_or("none")
        ))
    } else {
        None
    }
}

/// The unit at `path` if its sidecar matches its bytes and it parses.
fn read_verified(path: &Path) -> Option<UnitFile> {
    let bytes = std::fs::read(path).ok()?;
    let recorded = std::fs::read_to_string(sidecar(path)).ok()?;
    (recorded.trim() == sha256_hex(&bytes)).then_some(())?;
    serde_json::from_slice(&bytes).ok()
}
