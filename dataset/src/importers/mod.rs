//! Importers: each turns one source layout into a [`crate::Manifest`] (without shards)
//! plus one [`crate::SensorTable`] per sensor, validated in memory; nothing is written
//! until [`crate::write_dataset`] assembles the folder atomically.

pub mod csv_runs;
mod numeric_csv;

use crate::manifest::Manifest;
use crate::shards::SensorTable;

pub use csv_runs::{import_csv_runs, CsvRunsOptions};

/// What an importer produces: a manifest still missing `shards` and `content_hash`
/// (filled in by [`crate::write_dataset`]), and the sensor tables.
#[derive(Debug, Clone)]
pub struct Imported {
    /// Manifest without shards or content hash.
    pub manifest: Manifest,
    /// One table per sensor, in the manifest's sensor order.
    pub tables: Vec<SensorTable>,
}
