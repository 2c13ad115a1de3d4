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

use crate::error::{Error, Result};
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

/// Largest relative difference allowed between one source's inferred rate and the median
/// rate of all sources of the same sensor.
pub const RATE_TOLERANCE: f64 = 0.02;

/// Sampling rate from the median interval between consecutive timestamps (≥ 2 samples).
pub fn inferred_rate_hz(t_ns: &[i64]) -> f64 {
    let dts: Vec<f64> = t_ns.windows(2).map(|w| (w[1] - w[0]) as f64).collect();
    1e9 / median(dts)
}

/// The nominal rate of a sensor from its sources (path, timestamps): the median of their
/// inferred rates, rounded to 1 mHz. A source whose rate differs from it by more than
/// [`RATE_TOLERANCE`] is an error naming it; `what` names the sensor in the message.
pub fn nominal_rate_hz(sources: &[(&Path, &[i64])], what: &str) -> Result<f64> {
    let rates: Vec<(f64, &Path)> = sources
        .iter()
        .filter(|(_, t)| t.len() >= 2)
        .map(|(p, t)| (inferred_rate_hz(t), *p))
        .collect();
    let first = sources.first().map_or(Path::new("."), |s| s.0);
    consensus_rate_hz(&rates, first, what)
}

/// [`nominal_rate_hz`] from each source's inferred rate (sources with two samples or
/// more), for importers that keep only a summary of each file; `first` is the first
/// source's path, named when no source has two samples.
pub(crate) fn consensus_rate_hz(rates: &[(f64, &Path)], first: &Path, what: &str) -> Result<f64> {
    if rates.is_empty() {
        let path = first;
        return Err(Error::invalid(
            path,
            format!("{what}: fewer than two samples, cannot infer a rate"),
        ));
    }
    let consensus = median(rates.iter().map(|r| r.0).collect());
    for &(rate, path) in rates {
        if ((rate - consensus) / consensus).abs() > RATE_TOLERANCE {
            return Err(Error::invalid(
                path,
                format!("inferred rate {rate:.3} Hz differs from the other {what} files ({consensus:.3} Hz)"),
            ));
        }
    }
    Ok((consensus * 1000.0).round() / 1000.0)
}

fn median(mut values: Vec<f64>) -> f64 {
    let mid = values.len() / 2;
    let (_, m, _) = values.select_nth_unstable_by(mid, f64::total_cmp);
    *m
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
