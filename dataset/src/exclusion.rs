//! Recordings left out of a conversion by id (`convert --exclude-recording ID`, or an
//! `exclude` list in a catalogue entry): the way to drop a copy of another recording
//! that the duplicate detector ([`crate::duplicates`]) found.
//!
//! Any importer can be asked: the source is imported as usual into a scratch folder next
//! to the output, then copied recording by recording into the output without the excluded
//! ones, and the manifest records each exclusion and why
//! (`import.excluded_recordings`). Without exclusions the importer writes the output
//! itself, exactly as before. An id that names no recording of the import is refused,
//! naming it, and nothing is published.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::importers::{ImportOptions, Importer};
use crate::manifest::Manifest;
use crate::shards::{finish_all, ShardWriter};
use crate::store::{create_shards_dir, publish_dataset, shard_info, shard_path, Dataset};
use terrabench_core::output::{Output, OutputKind};
use terrabench_core::progress::Progress;

/// A recording left out of the dataset, and why.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExcludedRecording {
    /// The recording id (as the importer names it, e.g. `CONCRETE/3`).
    pub recording: String,
    /// Why it was left out (e.g. `a copy of the first 60 s of CONCRETE/2`).
    pub why: String,
}

/// Runs `importer` on `src` into `output`, leaving out the recordings of `excluded`
/// (module docs); the scratch folder is removed whatever happens.
pub fn import_excluding(
    importer: &Importer,
    src: &Path,
    opts: &ImportOptions,
    excluded: &[ExcludedRecording],
    output: Output,
    progress: &dyn Progress,
) -> Result<Manifest> {
    if excluded.is_empty() {
        return (importer.import)(src, opts, output, progress);
    }
    let parent = output
        .target()
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let scratch = tempfile::Builder::new()
        .prefix(".terrabench-exclude-")
        .tempdir_in(parent)
        .map_err(|e| Error::io(parent, e))?;
    let imported = scratch.path().join("imported");
    let first = Output::begin(&imported, OutputKind::Dataset, &[src], false)?;
    (importer.import)(src, opts, first, progress)?;
    copy_without(&imported, excluded, output)
}

/// Copies the dataset at `root` into `output` recording by recording, without the
/// recordings of `excluded`, which the manifest then lists.
fn copy_without(root: &Path, excluded: &[ExcludedRecording], output: Output) -> Result<Manifest> {
    let manifest = Dataset::open_manifest(root)?;
    check_known(&manifest, excluded, output.target())?;
    let dropped = |id: &str| excluded.iter().any(|e| e.recording == id);
    let keep = |r: usize| !dropped(&manifest.recordings[r].id);
    create_shards_dir(&output)?;
    // Per sensor (the manifest's order), its shard's writer, created with the first table.
    let mut writers: Vec<Option<ShardWriter>> = manifest.sensors.iter().map(|_| None).collect();
    Dataset::each_recording(root, &manifest, &keep, false, |part, _| {
        for table in &part?.tables {
            let Some(s) = manifest.sensors.iter().position(|s| s.kind == table.kind) else {
                continue;
            };
            let writer = match &mut writers[s] {
                Some(w) => w,
                slot => slot.insert(ShardWriter::create(
                    &output.stage().join(shard_path(table.kind)),
                    table,
                )?),
            };
            writer.append(table)?;
        }
        Ok::<(), Error>(())
    })?;
    let Some(writers) = writers.into_iter().collect::<Option<Vec<ShardWriter>>>() else {
        return Err(Error::Usage(format!(
            "excluding {} leaves a sensor of the conversion without recordings",
            names(excluded)
        )));
    };
    let mut out = manifest.clone();
    out.recordings.retain(|r| !dropped(&r.id));
    out.labels.retain(|l| !dropped(&l.recording));
    out.import.excluded_recordings = excluded.to_vec();
    out.shards = manifest
        .sensors
        .iter()
        .zip(finish_all(writers)?)
        .map(|(spec, written)| shard_info(shard_path(spec.kind), spec.kind, written))
        .collect();
    publish_dataset(output, out)
}

/// Refuses an exclusion naming no recording of `manifest` (or one named twice).
fn check_known(manifest: &Manifest, excluded: &[ExcludedRecording], target: &Path) -> Result<()> {
    for (i, e) in excluded.iter().enumerate() {
        if manifest.recording_index(&e.recording).is_none() {
            let ids: Vec<&str> = manifest.recordings.iter().map(|r| r.id.as_str()).collect();
            return Err(Error::Usage(format!(
                "--exclude-recording {:?}: no such recording in the conversion for {} \
                 (its recordings: {})",
                e.recording,
                target.display(),
                ids.join(", ")
            )));
        }
        if excluded[..i].iter().any(|x| x.recording == e.recording) {
            return Err(Error::Usage(format!(
                "--exclude-recording {:?} is given twice",
                e.recording
            )));
        }
    }
    Ok(())
}

/// `--exclude-recording ID[=WHY]`: the recording id, and why (a default saying it was
/// asked for on the command line when no reason follows `=`).
pub fn parse_exclusion(arg: &str) -> Result<ExcludedRecording> {
    let (recording, why) = match arg.split_once('=') {
        Some((id, why)) => (id, why.trim()),
        None => (arg, ""),
    };
    if recording.is_empty() {
        return Err(Error::Usage(format!(
            "--exclude-recording {arg:?}: expected a recording id, e.g. CONCRETE/3 or \
             CONCRETE/3='a copy of CONCRETE/2'"
        )));
    }
    let why = match why {
        "" => "excluded with --exclude-recording".to_string(),
        w => w.to_string(),
    };
    Ok(ExcludedRecording {
        recording: recording.to_string(),
        why,
    })
}

/// `A, B`.
fn names(excluded: &[ExcludedRecording]) -> String {
    let ids: Vec<&str> = excluded.iter().map(|e| e.recording.as_str()).collect();
    ids.join(", ")
}
