//! Importers: each turns one source layout into a [`crate::Manifest`] (without shards)
//! plus one [`crate::SensorTable`] per sensor, validated in memory; nothing is written
//! until [`crate::write_dataset`] assembles the folder atomically.

pub(crate) mod assemble;
pub(crate) mod bags;
pub mod classes;
pub mod csv;
pub mod csv_runs;
pub mod detect;
pub mod image_folder;
pub mod mcap;
mod npy;
mod numeric_csv;
pub mod per_sample;
pub mod ros1;
pub mod spectral_libs;

use std::path::Path;

use crate::manifest::Manifest;
use crate::shards::SensorTable;

pub use bags::{BagOptions, Labels};
pub use csv_runs::{import_csv_runs, CsvRunsOptions};
pub use mcap::{import_mcap, import_mcap_into, McapOptions};
pub use ros1::{import_ros1, import_ros1_into, Ros1Options};

/// What an importer produces: a manifest still missing `shards` and `content_hash`
/// (filled in by [`crate::write_dataset`]), and the sensor tables.
#[derive(Debug, Clone)]
pub struct Imported {
    /// Manifest without shards or content hash.
    pub manifest: Manifest,
    /// One table per sensor, in the manifest's sensor order.
    pub tables: Vec<SensorTable>,
}

/// `path` relative to `root`, `/`-separated, for manifests that do not depend on where
/// the source folder lives.
pub(crate) fn relative_path(root: &Path, path: &Path) -> String {
    let rel = path.strip_prefix(root).unwrap_or(path);
    rel.components()
        .map(|c| c.as_os_str().to_string_lossy())
        .collect::<Vec<_>>()
        .join("/")
}
