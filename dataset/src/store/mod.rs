//! Dataset folders on disk: atomic writing and verified opening.
//!
//! A conversion assembles the whole folder (shards, then `dataset.json`) in a staging
//! sibling of the destination and renames it into place at the end ([`terrabench_core::output`]),
//! so an error at any point leaves nothing behind, and a reader never sees a
//! half-written dataset.
//!
//! Opening trusts nothing the manifest says about the shards (a manifest can be edited
//! and re-hashed): every shard's size and SHA-256 are checked, and its row groups against
//! the manifest's per-recording index ([`Dataset::open_manifest`]), and every loaded
//! table must agree with
//! the manifest ([`check_table`]): the same recordings, the same sample counts and spans,
//! and a sampling rate within [`crate::rates::RATE_TOLERANCE`] of the nominal one.

use std::path::{Path, PathBuf};

mod check;

use crate::error::{Error, Result};
use crate::manifest::{Manifest, SensorKind, SensorSpec, ShardInfo, MANIFEST_FILE};
use crate::shards::{
    finish_all, read_shard_row_groups, SensorTable, ShardLayout, ShardWriter, WrittenShard,
};
use check::{check_recordings, shard_of, verify_shards};
use terrabench_core::output::{write_staged_json, Output, OutputKind};

pub use check::check_table;

/// Folder inside a dataset holding the Parquet shards.
pub const SHARDS_DIR: &str = "shards";

/// A dataset loaded in memory: its manifest and one table per sensor.
#[derive(Debug, Clone)]
pub struct Dataset {
    /// Folder the dataset was read from.
    pub root: PathBuf,
    /// The verified manifest (of the whole dataset, also when only some recordings were
    /// loaded: [`Dataset::open_recordings`]).
    pub manifest: Manifest,
    /// Sensor tables, in the manifest's sensor order.
    pub tables: Vec<SensorTable>,
}

impl Dataset {
    /// Opens a dataset folder: reads the manifest, verifies every shard's size and
    /// SHA-256 against it ([`Dataset::open_manifest`]), loads the shards and checks each
    /// against the manifest ([`check_table`]).
    pub fn open(root: &Path) -> Result<Dataset> {
        let manifest = Dataset::open_manifest(root)?;
        load(root, manifest, None, false)
    }

    /// Reads and checks the manifest of the dataset at `root` without decoding any
    /// shard: format, version and content hash ([`Manifest::read`]), every shard's size
    /// and SHA-256 (read in bounded memory), and its row groups against the manifest's
    /// per-recording index (from the Parquet footer).
    pub fn open_manifest(root: &Path) -> Result<Manifest> {
        verify_shards(root)
    }

    /// [`Dataset::open_manifest`], then checks every recording's stamps against the
    /// manifest ([`check_table`]: sample counts, first and last stamps, sampling rate)
    /// one recording at a time, decoding only the `recording` and `t_ns` columns of its
    /// row groups: the checks of [`Dataset::open`] in memory bounded by the largest
    /// recording, for commands that need only the manifest (`split`).
    pub fn verify(root: &Path) -> Result<Manifest> {
        let manifest = Dataset::open_manifest(root)?;
        for rec in &manifest.recordings {
            let only = std::collections::BTreeSet::from([rec.id.as_str()]);
            for spec in &manifest.sensors {
                read_checked(root, &manifest, spec, Some(&only), true)?;
            }
        }
        Ok(manifest)
    }

    /// Opens the dataset at `root` like [`Dataset::open`] but loads only the recordings
    /// `ids`, reading only their row groups: the tables hold just those recordings (a
    /// sensor none of them has gives an empty table), checked against the manifest as
    /// [`Dataset::open`] checks all of them. The manifest stays the whole dataset's. An
    /// id the manifest does not list is a usage error.
    pub fn open_recordings(root: &Path, ids: &[&str]) -> Result<Dataset> {
        let manifest = Dataset::open_manifest(root)?;
        Dataset::load_recordings(root, manifest, ids)
    }

    /// [`Dataset::open_recordings`] with a `manifest` that [`Dataset::open_manifest`]
    /// returned for `root` earlier in this process (its shard checksums are not hashed
    /// again): for readers that load a dataset recording by recording. The tables are
    /// still checked against the manifest (rows, sample counts, spans, rates).
    pub fn load_recordings(root: &Path, manifest: Manifest, ids: &[&str]) -> Result<Dataset> {
        load_chosen(root, manifest, ids, false)
    }

    /// [`Dataset::load_recordings`] decoding only the `recording` and `t_ns` columns:
    /// tables with stamps and no values, enough to cut windows
    /// ([`crate::windows::WindowPlan::extract`]) but not to read them.
    pub fn load_stamps(root: &Path, manifest: Manifest, ids: &[&str]) -> Result<Dataset> {
        load_chosen(root, manifest, ids, true)
    }

    /// Calls `f(part, index in the manifest)` for each recording of `manifest` (what
    /// [`Dataset::open_manifest`] returned for `root`) for which `wanted(index)` holds, in
    /// manifest order, with `part` that recording loaded alone
    /// ([`Dataset::load_recordings`], or its stamps only with `stamps_only`:
    /// [`Dataset::load_stamps`]) or the error loading it, and drops it before the next:
    /// memory follows the largest recording, not the dataset. The one place that walks a
    /// dataset recording by recording (`Task::each_recording` of the benchmarks crate and
    /// [`crate::inspect::inspect`] go through it); `f` decides what a load error becomes.
    pub fn each_recording<E>(
        root: &Path,
        manifest: &Manifest,
        wanted: &dyn Fn(usize) -> bool,
        stamps_only: bool,
        mut f: impl FnMut(Result<&Dataset>, usize) -> std::result::Result<(), E>,
    ) -> std::result::Result<(), E> {
        let load = match stamps_only {
            true => Dataset::load_stamps,
            false => Dataset::load_recordings,
        };
        // One copy of the manifest travels through every recording's `Dataset` and back
        // (a copy per recording would make the pass quadratic in the recordings).
        let mut travelling = Some(manifest.clone());
        for (r, rec) in manifest.recordings.iter().enumerate() {
            if !wanted(r) {
                continue;
            }
            let copy = match travelling.take() {
                Some(m) => m,
                None => manifest.clone(),
            };
            match load(root, copy, &[&rec.id]) {
                Ok(part) => {
                    f(Ok(&part), r)?;
                    travelling = Some(part.manifest);
                }
                Err(e) => f(Err(e), r)?,
            }
        }
        Ok(())
    }

    /// The whole table of sensor `kind` of the dataset at `root`, whose `manifest`
    /// [`Dataset::open_manifest`] returned: every recording, checked against the manifest
    /// as [`Dataset::open`] checks it, without loading the other sensors. A sensor the
    /// dataset lacks is a usage error naming those it has.
    pub fn read_sensor(root: &Path, manifest: &Manifest, kind: SensorKind) -> Result<SensorTable> {
        let spec = manifest
            .sensor(kind)
            .ok_or_else(|| no_sensor(root, kind, manifest.sensors.iter().map(|s| s.kind)))?;
        read_checked(root, manifest, spec, None, false)
    }

    /// Index of a sensor's table, or a usage error naming the sensors the dataset has.
    pub fn table_index(&self, kind: SensorKind) -> Result<usize> {
        self.tables
            .iter()
            .position(|t| t.kind == kind)
            .ok_or_else(|| no_sensor(&self.root, kind, self.tables.iter().map(|t| t.kind)))
    }

    /// The table of a sensor.
    pub fn table(&self, kind: SensorKind) -> Result<&SensorTable> {
        Ok(&self.tables[self.table_index(kind)?])
    }
}

/// The usage error for a sensor `kind` the dataset at `root` lacks, naming those it has.
fn no_sensor(root: &Path, kind: SensorKind, have: impl Iterator<Item = SensorKind>) -> Error {
    let have: Vec<&str> = have.map(|k| k.name()).collect();
    Error::Usage(format!(
        "{}: dataset has no {kind} sensor (it has: {})",
        root.display(),
        have.join(", ")
    ))
}

/// Recording ids a load is restricted to (`None`: all of them).
pub(crate) type Only<'a> = Option<&'a std::collections::BTreeSet<&'a str>>;

/// The recordings `ids` of the verified `manifest` (their stamps only with
/// `stamps_only`); an id the manifest does not list is a usage error.
fn load_chosen(
    root: &Path,
    manifest: Manifest,
    ids: &[&str],
    stamps_only: bool,
) -> Result<Dataset> {
    let mut only = std::collections::BTreeSet::new();
    for id in ids {
        if manifest.recording_index(id).is_none() {
            return Err(Error::Usage(format!(
                "{}: dataset has no recording {id:?}",
                root.display()
            )));
        }
        only.insert(*id);
    }
    load(root, manifest, Some(&only), stamps_only)
}

/// Loads the tables of the verified `manifest` (all recordings, or those of `only`; their
/// stamps only with `stamps_only`).
fn load(root: &Path, manifest: Manifest, only: Only, stamps_only: bool) -> Result<Dataset> {
    let mut tables = Vec::with_capacity(manifest.sensors.len());
    for spec in &manifest.sensors {
        tables.push(read_checked(root, &manifest, spec, only, stamps_only)?);
    }
    Ok(Dataset {
        root: root.to_path_buf(),
        manifest,
        tables,
    })
}

/// Reads the table of `spec` (the row groups of the recordings of `only`, or all) and
/// checks it against the manifest ([`check_table`]); with `stamps_only`, only its
/// recordings and stamps.
fn read_checked(
    root: &Path,
    manifest: &Manifest,
    spec: &SensorSpec,
    only: Only,
    stamps_only: bool,
) -> Result<SensorTable> {
    let shard = shard_of(root, manifest, spec.kind)?;
    let path = root.join(&shard.path);
    let names: Vec<String> = spec.channels.iter().map(|c| c.name.clone()).collect();
    let lists: Vec<(String, usize)> = spec
        .lists
        .iter()
        .map(|l| (l.name.clone(), l.width))
        .collect();
    let layout = ShardLayout {
        kind: spec.kind,
        channels: &names,
        lists: &lists,
        images: spec.images,
        stamps_only,
    };
    let (groups, rows) = match only {
        None => (None, shard.rows),
        Some(ids) => {
            let chosen: Vec<_> = shard
                .index
                .iter()
                .filter(|e| ids.contains(e.recording.as_str()))
                .collect();
            let groups = chosen
                .iter()
                .flat_map(|e| e.row_groups.0 as usize..e.row_groups.1 as usize)
                .collect();
            (
                Some(groups),
                chosen.iter().map(|e| e.rows.1 - e.rows.0).sum(),
            )
        }
    };
    let table = read_shard_row_groups(&path, &layout, groups)?;
    if table.len() as u64 != rows {
        return Err(Error::invalid(
            &path,
            format!("{} rows, the manifest says {rows}", table.len()),
        ));
    }
    check_recordings(manifest, spec, &table, only)
        .map_err(|m| Error::invalid(&path, format!("{m} (dataset.json disagrees)")))?;
    Ok(table)
}

/// Writes a dataset folder atomically at `out` (a command with no input paths to protect;
/// `convert` begins its [`Output`] itself and calls [`write_dataset_into`]).
///
/// `manifest` comes complete but for `shards` and `content_hash`, which are filled in
/// here from the shard files as written. With `force`, an existing dataset at `out` is
/// replaced only once the new folder is complete.
pub fn write_dataset(
    out: &Path,
    force: bool,
    manifest: Manifest,
    tables: &[SensorTable],
) -> Result<Manifest> {
    let output = Output::begin(out, OutputKind::Dataset, &[], force)?;
    write_dataset_into(output, manifest, tables)
}

/// Writes the shards and `dataset.json` into `output`'s staging folder and publishes it.
pub fn write_dataset_into(
    output: Output,
    mut manifest: Manifest,
    tables: &[SensorTable],
) -> Result<Manifest> {
    create_shards_dir(&output)?;
    let mut writers = Vec::with_capacity(tables.len());
    for table in tables {
        let mut writer = ShardWriter::create(&output.stage().join(shard_path(table.kind)), table)?;
        writer.append(table)?;
        writers.push(writer);
    }
    manifest.shards = tables
        .iter()
        .zip(finish_all(writers)?)
        .map(|(table, written)| shard_info(shard_path(table.kind), table.kind, written))
        .collect();
    publish_dataset(output, manifest)
}

/// Creates the shards folder in `output`'s staging folder and returns its path, for
/// importers that write shards as they go ([`crate::shards::ShardWriter`] at
/// `stage/`[`shard_path`]).
pub fn create_shards_dir(output: &Output) -> Result<PathBuf> {
    let dir = output.stage().join(SHARDS_DIR);
    std::fs::create_dir(&dir).map_err(|e| Error::io(&dir, e))?;
    Ok(dir)
}

/// Completes a dataset whose shards are written in `output`'s staging folder and listed
/// in `manifest.shards` ([`shard_info`]): refuses a name or class with a control
/// character, naming it, fills in the content hash,
/// writes `dataset.json` and publishes the folder.
pub fn publish_dataset(output: Output, mut manifest: Manifest) -> Result<Manifest> {
    manifest
        .validate_names()
        .map_err(|m| Error::invalid(output.target(), m))?;
    manifest.content_hash = manifest.compute_hash();
    write_staged_json(&output.stage().join(MANIFEST_FILE), &manifest)?;
    output.publish()?;
    Ok(manifest)
}

/// Path of the shard of `kind`, relative to the dataset folder.
pub fn shard_path(kind: SensorKind) -> String {
    format!("{SHARDS_DIR}/{kind}.parquet")
}

/// The manifest's entry of a shard written at `rel` inside the dataset: its rows, index,
/// size and SHA-256 as the writer counted and hashed them.
pub fn shard_info(rel: String, kind: SensorKind, written: WrittenShard) -> ShardInfo {
    ShardInfo {
        sensor: kind,
        path: rel,
        rows: written.rows,
        bytes: written.bytes,
        sha256: written.sha256,
        index: written.index,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assembly::Assembly;
    use crate::manifest::{Channel, ImportInfo, FORMAT_VERSION};
    use crate::shards::{row_group_rows, ShardWriter, ROW_GROUP_ROWS};
    use terrabench_core::output::write_json_atomic;

    /// A two-sensor dataset: recording `a` long enough for two IMU row groups, `b` and
    /// `c` short, `c` without wheel samples.
    fn toy(dir: &Path) -> Manifest {
        let lens = [("a", ROW_GROUP_ROWS + 10, 4), ("b", 300, 30), ("c", 200, 0)];
        let mut imu = SensorTable::new(SensorKind::Imu, vec!["ax".into()]);
        let mut wheel = SensorTable::new(SensorKind::Wheel, vec!["v".into()]);
        for (id, n_imu, n_wheel) in lens {
            imu.append_rows(id, (0..n_imu as i64).map(|i| i * 10_000_000));
            imu.channels[0].extend((0..n_imu).map(|i| i as f32));
            wheel.append_rows(id, (0..n_wheel as i64).map(|i| i * 100_000_000));
            wheel.channels[0].extend((0..n_wheel).map(|i| -(i as f32)));
        }
        let ch = |n: &str| {
            vec![Channel {
                name: n.into(),
                unit: "1".into(),
            }]
        };
        let sensors = vec![
            SensorSpec::scalar(SensorKind::Imu, 100.0, ch("ax")),
            SensorSpec::scalar(SensorKind::Wheel, 10.0, ch("v")),
        ];
        let mut asm = Assembly::new(sensors, vec![imu, wheel]);
        for (id, _, _) in lens {
            asm.add_recording(id, Vec::new());
        }
        let imported = asm.finish(
            "toy",
            "1",
            Vec::new(),
            ImportInfo::new("toy", Vec::new(), Vec::new()),
        );
        write_dataset(dir, false, imported.manifest, &imported.tables).unwrap()
    }

    #[test]
    fn every_recording_has_its_own_row_groups_in_the_index() {
        let tmp = tempfile::tempdir().unwrap();
        let ds = tmp.path().join("ds");
        let m = toy(&ds);
        assert_eq!(m.format_version, FORMAT_VERSION);
        let imu = &m.shards[0];
        let got: Vec<_> = imu
            .index
            .iter()
            .map(|e| (e.recording.as_str(), e.row_groups, e.rows))
            .collect();
        let n = ROW_GROUP_ROWS as u64;
        assert_eq!(
            got,
            [
                ("a", (0, 2), (0, n + 10)),
                ("b", (2, 3), (n + 10, n + 310)),
                ("c", (3, 4), (n + 310, n + 510)),
            ]
        );
        let groups = row_group_rows(&ds.join(&imu.path)).unwrap();
        assert_eq!(groups, [n, 10, 300, 200]);
        // `c` has no wheel samples and no wheel index entry.
        assert_eq!(m.shards[1].index.len(), 2);
        assert_eq!(Dataset::open_manifest(&ds).unwrap(), m);
        assert_eq!(Dataset::verify(&ds).unwrap(), m);
    }

    #[test]
    fn chosen_recordings_load_alone_and_equal_the_full_tables_rows() {
        let tmp = tempfile::tempdir().unwrap();
        let ds = tmp.path().join("ds");
        toy(&ds);
        let full = Dataset::open(&ds).unwrap();
        let part = Dataset::open_recordings(&ds, &["c", "b"]).unwrap();
        assert_eq!(part.manifest, full.manifest);
        for (p, f) in part.tables.iter().zip(&full.tables) {
            let ids: Vec<&str> = p.recordings.iter().map(|r| r.id.as_str()).collect();
            let want: Vec<&str> = f
                .recordings
                .iter()
                .map(|r| r.id.as_str())
                .filter(|id| *id != "a")
                .collect();
            assert_eq!(ids, want);
            let lo = f.rows_of("b").unwrap().start;
            assert_eq!(p.t_ns, f.t_ns[lo..]);
            assert_eq!(p.channels[0], f.channels[0][lo..]);
        }
        // Only `c`: no wheel rows, an empty wheel table.
        let c = Dataset::open_recordings(&ds, &["c"]).unwrap();
        assert!(c.tables[1].is_empty());
        assert_eq!(c.tables[0].len(), 200);
        let err = Dataset::open_recordings(&ds, &["nope"]).unwrap_err();
        assert!(err.to_string().contains("no recording \"nope\""), "{err}");
    }

    #[test]
    fn a_content_scan_fed_recording_by_recording_equals_the_whole_datasets() {
        let tmp = tempfile::tempdir().unwrap();
        let ds = tmp.path().join("ds");
        let m = toy(&ds);
        let whole = crate::duplicates::scan(&Dataset::open(&ds).unwrap());
        // The recordings' IMU values are ramps from 0: they share blocks.
        assert!(!whole.pairs.is_empty());
        let mut scanner = crate::duplicates::Scanner::new(&m);
        for rec in &m.recordings {
            scanner.add(&Dataset::load_recordings(&ds, m.clone(), &[&rec.id]).unwrap());
        }
        assert_eq!(scanner.finish(), whole);
    }

    #[test]
    fn a_shard_written_recording_by_recording_is_byte_identical() {
        let tmp = tempfile::tempdir().unwrap();
        let ds = tmp.path().join("ds");
        toy(&ds);
        let full = Dataset::open(&ds).unwrap();
        for table in &full.tables {
            let path = tmp.path().join(format!("{}.parquet", table.kind));
            let mut w = ShardWriter::create(&path, table).unwrap();
            for rec in &table.recordings {
                let mut one = table.clone();
                one.recordings = vec![rec.clone()];
                w.append(&one).unwrap();
            }
            let written = w.finish().unwrap();
            let shard = &full.manifest.shards[full.table_index(table.kind).unwrap()];
            assert_eq!(written.index, shard.index);
            assert_eq!(
                std::fs::read(&path).unwrap(),
                std::fs::read(ds.join(&shard.path)).unwrap()
            );
        }
    }

    #[test]
    fn version_1_is_refused_with_the_command_that_converts_it() {
        let tmp = tempfile::tempdir().unwrap();
        let ds = tmp.path().join("ds");
        toy(&ds);
        let path = ds.join(MANIFEST_FILE);
        let mut doc: serde_json::Value =
            serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
        doc["format_version"] = 1.into();
        std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
        let err = Dataset::open_manifest(&ds).unwrap_err().to_string();
        assert!(err.contains("format v1"), "{err}");
        assert!(err.contains("terrabench convert SOURCE --out"), "{err}");
    }

    #[test]
    fn an_index_that_disagrees_with_the_row_groups_is_refused() {
        let tmp = tempfile::tempdir().unwrap();
        let ds = tmp.path().join("ds");
        let mut m = toy(&ds);
        // Move a row from `b` to `a` in the index and manifest alike: the manifest is
        // consistent, the footer is not.
        m.shards[0].index[0].rows.1 += 1;
        m.shards[0].index[1].rows.0 += 1;
        m.recordings[0]
            .sensors
            .get_mut(&SensorKind::Imu)
            .unwrap()
            .samples += 1;
        m.recordings[1]
            .sensors
            .get_mut(&SensorKind::Imu)
            .unwrap()
            .samples -= 1;
        m.content_hash = m.compute_hash();
        write_json_atomic(&ds.join(MANIFEST_FILE), &m).unwrap();
        let err = Dataset::open_manifest(&ds).unwrap_err().to_string();
        assert!(err.contains("imu.parquet") && err.contains("hold"), "{err}");
    }
}
