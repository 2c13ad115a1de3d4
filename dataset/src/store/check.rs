//! What opening a dataset checks: every shard's size and SHA-256 and its row groups
//! against the manifest before anything is decoded ([`verify_shards`]), and every loaded
//! table against the manifest's recordings, sample counts, spans and rates
//! ([`check_table`]).

use std::path::Path;

use super::Only;
use crate::error::{Error, Result};
use crate::manifest::{Manifest, SensorKind, SensorSpec, ShardInfo, MANIFEST_FILE};
use crate::rates::{inferred_rate_hz, RATE_TOLERANCE};
use crate::shards::{row_group_rows, SensorTable};
use terrabench_core::hash::sha256_file;

/// The manifest's shard entry of sensor `kind`.
pub(super) fn shard_of<'m>(
    root: &Path,
    manifest: &'m Manifest,
    kind: SensorKind,
) -> Result<&'m ShardInfo> {
    manifest
        .shards
        .iter()
        .find(|s| s.sensor == kind)
        .ok_or_else(|| {
            Error::invalid(
                root.join(MANIFEST_FILE),
                format!("no shard for sensor {kind}"),
            )
        })
}

/// Reads the manifest of the dataset at `root` and checks every shard's size and SHA-256
/// against it (streamed: memory does not grow with the shard), then its row groups
/// against the manifest's index (Parquet footer), before anything is decoded.
pub(super) fn verify_shards(root: &Path) -> Result<Manifest> {
    if !root.is_dir() {
        return Err(Error::invalid(
            root,
            "not a dataset folder (no such directory)",
        ));
    }
    let manifest = Manifest::read(root)?;
    for spec in &manifest.sensors {
        let shard = shard_of(root, &manifest, spec.kind)?;
        let path = root.join(&shard.path);
        let (len, digest) = sha256_file(&path).map_err(|e| Error::io(&path, e))?;
        if len != shard.bytes {
            return Err(Error::invalid(
                &path,
                format!("{len} bytes, the manifest says {}", shard.bytes),
            ));
        }
        if digest != shard.sha256 {
            return Err(Error::invalid(
                &path,
                format!(
                    "checksum mismatch: manifest says {}, file is {digest}",
                    shard.sha256
                ),
            ));
        }
        check_row_groups(&path, shard)?;
    }
    Ok(manifest)
}

/// Checks the shard's index against its Parquet footer: the row groups of each entry
/// hold exactly its rows, and the index covers every row group.
fn check_row_groups(path: &Path, shard: &ShardInfo) -> Result<()> {
    let groups = row_group_rows(path)?;
    let covered = shard.index.last().map_or(0, |e| e.row_groups.1);
    if covered != groups.len() as u64 {
        return Err(Error::invalid(
            path,
            format!(
                "{} row groups, the index of dataset.json covers {covered}",
                groups.len()
            ),
        ));
    }
    for e in &shard.index {
        let held: u64 = groups[e.row_groups.0 as usize..e.row_groups.1 as usize]
            .iter()
            .sum();
        if held != e.rows.1 - e.rows.0 {
            return Err(Error::invalid(
                path,
                format!(
                    "row groups {:?} of recording {:?} hold {held} rows, dataset.json says {}",
                    e.row_groups,
                    e.recording,
                    e.rows.1 - e.rows.0
                ),
            ));
        }
    }
    Ok(())
}

/// Checks that the table of `spec` agrees with the manifest: its recordings are exactly
/// the manifest's recordings that have this sensor, each with the sample count and first
/// and last stamps the manifest gives, and every recording with two samples or more is
/// sampled within [`RATE_TOLERANCE`] (plus the nominal rate's 1 mHz rounding) of the
/// nominal rate (median interval, as the importers infer it). The message says what
/// differs.
pub fn check_table(
    manifest: &Manifest,
    spec: &SensorSpec,
    table: &SensorTable,
) -> std::result::Result<(), String> {
    check_recordings(manifest, spec, table, None)
}

/// [`check_table`] for a table loaded with only the recordings of `only` (all with
/// `None`): the manifest's other recordings are not expected in it.
pub(super) fn check_recordings(
    manifest: &Manifest,
    spec: &SensorSpec,
    table: &SensorTable,
    only: Only,
) -> std::result::Result<(), String> {
    let kind = spec.kind;
    let mut spans: std::collections::BTreeMap<&str, &crate::manifest::SensorSpan> = manifest
        .recordings
        .iter()
        .filter_map(|r| r.sensors.get(&kind).map(|span| (r.id.as_str(), span)))
        .filter(|(_, span)| span.samples > 0)
        .filter(|(id, _)| only.is_none_or(|ids| ids.contains(id)))
        .collect();
    for rec in &table.recordings {
        let Some(span) = spans.remove(rec.id.as_str()) else {
            return Err(format!(
                "{kind} rows of recording {:?}, which the manifest does not list with a {kind} \
                 sensor",
                rec.id
            ));
        };
        let t = &table.t_ns[rec.rows.clone()];
        if t.len() as u64 != span.samples {
            return Err(format!(
                "recording {:?}: {} {kind} samples, the manifest says {}",
                rec.id,
                t.len(),
                span.samples
            ));
        }
        if (t.first(), t.last()) != (Some(&span.first_ns), Some(&span.last_ns)) {
            return Err(format!(
                "recording {:?}: {kind} samples span [{}, {}] ns, the manifest says [{}, {}]",
                rec.id,
                t.first().unwrap_or(&0),
                t.last().unwrap_or(&0),
                span.first_ns,
                span.last_ns
            ));
        }
        if t.len() >= 2 {
            let rate = inferred_rate_hz(t);
            let slack = RATE_TOLERANCE + 1e-3 / spec.nominal_rate_hz;
            if ((rate - spec.nominal_rate_hz) / spec.nominal_rate_hz).abs() > slack {
                return Err(format!(
                    "recording {:?}: {kind} sampled at {rate:.3} Hz, the manifest's nominal rate \
                     is {} Hz",
                    rec.id, spec.nominal_rate_hz
                ));
            }
        }
    }
    if let Some((id, _)) = spans.into_iter().next() {
        return Err(format!(
            "recording {id:?} has {kind} samples in the manifest and none in the shard"
        ));
    }
    Ok(())
}
