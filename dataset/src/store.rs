//! Dataset folders on disk: atomic writing and verified opening.
//!
//! A conversion assembles the whole folder (shards, then `dataset.json`) in a temporary
//! sibling of the destination and renames it into place at the end, so an error at any
//! point leaves nothing behind, and a reader never sees a half-written dataset.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::hash::sha256_hex;
use crate::manifest::{Manifest, SensorKind, ShardInfo, MANIFEST_FILE};
use crate::shards::{read_shard, write_shard, SensorTable, ShardLayout};

/// Folder inside a dataset holding the Parquet shards.
pub const SHARDS_DIR: &str = "shards";

/// A dataset loaded in memory: its manifest and one table per sensor.
#[derive(Debug, Clone)]
pub struct Dataset {
    /// Folder the dataset was read from.
    pub root: PathBuf,
    /// The verified manifest.
    pub manifest: Manifest,
    /// Sensor tables, in the manifest's sensor order.
    pub tables: Vec<SensorTable>,
}

impl Dataset {
    /// Opens a dataset folder: reads the manifest, verifies every shard's size and
    /// SHA-256 against it, and loads the shards.
    pub fn open(root: &Path) -> Result<Dataset> {
        if !root.is_dir() {
            return Err(Error::invalid(
                root,
                "not a dataset folder (no such directory)",
            ));
        }
        let manifest = Manifest::read(root)?;
        let mut tables = Vec::with_capacity(manifest.sensors.len());
        for spec in &manifest.sensors {
            let shard = manifest
                .shards
                .iter()
                .find(|s| s.sensor == spec.kind)
                .ok_or_else(|| {
                    Error::invalid(
                        root.join(MANIFEST_FILE),
                        format!("no shard for sensor {}", spec.kind),
                    )
                })?;
            let path = root.join(&shard.path);
            let bytes = std::fs::read(&path).map_err(|e| Error::io(&path, e))?;
            let digest = sha256_hex(&bytes);
            if digest != shard.sha256 {
                return Err(Error::invalid(
                    &path,
                    format!(
                        "checksum mismatch: manifest says {}, file is {digest}",
                        shard.sha256
                    ),
                ));
            }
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
            };
            let table = read_shard(&path, &layout)?;
            if table.len() as u64 != shard.rows {
                return Err(Error::invalid(
                    &path,
                    format!("{} rows, the manifest says {}", table.len(), shard.rows),
                ));
            }
            tables.push(table);
        }
        Ok(Dataset {
            root: root.to_path_buf(),
            manifest,
            tables,
        })
    }

    /// Index of a sensor's table, or a usage error naming the sensors the dataset has.
    pub fn table_index(&self, kind: SensorKind) -> Result<usize> {
        self.tables
            .iter()
            .position(|t| t.kind == kind)
            .ok_or_else(|| {
                let have: Vec<&str> = self.tables.iter().map(|t| t.kind.name()).collect();
                Error::Usage(format!(
                    "{}: dataset has no {kind} sensor (it has: {})",
                    self.root.display(),
                    have.join(", ")
                ))
            })
    }

    /// The table of a sensor.
    pub fn table(&self, kind: SensorKind) -> Result<&SensorTable> {
        Ok(&self.tables[self.table_index(kind)?])
    }
}

/// Refuses an existing output unless `force` is set; call before doing any work.
pub fn check_output(out: &Path, force: bool) -> Result<()> {
    if out.exists() && !force {
        return Err(Error::OutputExists {
            path: out.to_path_buf(),
        });
    }
    Ok(())
}

/// Writes a dataset folder atomically at `out`.
///
/// `manifest` comes complete but for `shards` and `content_hash`, which are filled in
/// here from the shard files as written. With `force`, an existing `out` is replaced
/// only once the new folder is complete.
pub fn write_dataset(
    out: &Path,
    force: bool,
    mut manifest: Manifest,
    tables: &[SensorTable],
) -> Result<Manifest> {
    let staging = Staging::new(out, force)?;
    let tmp = staging.path();
    let shards_dir = tmp.join(SHARDS_DIR);
    std::fs::create_dir(&shards_dir).map_err(|e| Error::io(&shards_dir, e))?;

    manifest.shards.clear();
    for table in tables {
        let rel = format!("{SHARDS_DIR}/{}.parquet", table.kind);
        let path = tmp.join(&rel);
        let bytes = write_shard(&path, table)?;
        let content = std::fs::read(&path).map_err(|e| Error::io(&path, e))?;
        manifest.shards.push(ShardInfo {
            sensor: table.kind,
            path: rel,
            rows: table.len() as u64,
            bytes,
            sha256: sha256_hex(&content),
        });
    }
    manifest.content_hash = manifest.compute_hash();
    let manifest_path = tmp.join(MANIFEST_FILE);
    write_json_file(&manifest_path, &manifest)?;

    staging.publish(out)?;
    Ok(manifest)
}

/// A temporary sibling folder in which an output folder is assembled, then renamed into
/// place by [`Staging::publish`]: a failure at any point (the `Staging` is dropped)
/// removes it, so no half-written output ever exists. One home for the atomic-folder
/// logic of every writer (datasets, synthetic bags).
pub struct Staging {
    tmp: tempfile::TempDir,
    parent: PathBuf,
    name: String,
}

impl Staging {
    /// Refuses an existing `out` unless `force`, and creates `.NAME.tmp-XXXX` next to it.
    pub fn new(out: &Path, force: bool) -> Result<Staging> {
        check_output(out, force)?;
        let parent = match out.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if !parent.is_dir() {
            return Err(Error::invalid(
                &parent,
                "parent folder of the output does not exist",
            ));
        }
        let name = out
            .file_name()
            .ok_or_else(|| Error::invalid(out, "output path has no folder name"))?
            .to_string_lossy()
            .into_owned();
        let tmp = tempfile::Builder::new()
            .prefix(&format!(".{name}.tmp-"))
            .tempdir_in(&parent)
            .map_err(|e| Error::io(&parent, e))?;
        Ok(Staging { tmp, parent, name })
    }

    /// The folder to write into.
    pub fn path(&self) -> &Path {
        self.tmp.path()
    }

    /// Renames the finished folder to `out`. An existing `out` is moved aside first and
    /// deleted only once the new folder is in place (restored if the rename fails).
    pub fn publish(self, out: &Path) -> Result<()> {
        // Temporary folders are created private; outputs are ordinary shared folders.
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(self.tmp.path(), std::fs::Permissions::from_mode(0o755))
                .map_err(|e| Error::io(self.tmp.path(), e))?;
        }
        let tmp_path = self.tmp.keep();
        let mut trash = None;
        if out.exists() {
            let aside = self
                .parent
                .join(format!(".{}.old-{}", self.name, std::process::id()));
            std::fs::rename(out, &aside).map_err(|e| {
                let _ = std::fs::remove_dir_all(&tmp_path);
                Error::io(out, e)
            })?;
            trash = Some(aside);
        }
        if let Err(e) = std::fs::rename(&tmp_path, out) {
            let _ = std::fs::remove_dir_all(&tmp_path);
            if let Some(aside) = &trash {
                let _ = std::fs::rename(aside, out);
            }
            return Err(Error::io(out, e));
        }
        if let Some(aside) = trash {
            let removed = if aside.is_dir() {
                std::fs::remove_dir_all(&aside)
            } else {
                std::fs::remove_file(&aside)
            };
            removed.map_err(|e| Error::io(&aside, e))?;
        }
        Ok(())
    }
}

/// Writes `value` as pretty JSON with a trailing newline, via a temporary file renamed
/// into place, so the file is either the old one or the complete new one.
pub fn write_json_file<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    let mut text = serde_json::to_string_pretty(value).expect("serializable");
    text.push('\n');
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let mut builder = tempfile::Builder::new();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o644));
    }
    let mut tmp = builder
        .tempfile_in(&parent)
        .map_err(|e| Error::io(&parent, e))?;
    std::io::Write::write_all(&mut tmp, text.as_bytes()).map_err(|e| Error::io(path, e))?;
    tmp.as_file().sync_all().map_err(|e| Error::io(path, e))?;
    tmp.persist(path).map_err(|e| Error::io(path, e.error))?;
    Ok(())
}
