//! Importers: each turns one source layout into a dataset folder, written through a
//! staged output that appears only when the whole conversion succeeded. Every importer
//! is an [`Importer`] (name, detection, flags, one import function) registered in
//! [`IMPORTERS`]: `convert` and its `--format` values come from that table
//! ([`registry`] says why every importer has that one shape).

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
pub mod registry;
pub mod ros1;
pub mod spectral_libs;
mod tiling;

use std::path::Path;

pub use crate::assembly::Imported;
pub use bags::{BagOptions, Labels, SalvageOptions};
pub use csv_runs::{import_csv_runs, CsvRunsOptions};
pub use mcap::{import_mcap, import_mcap_into, McapOptions};
pub use registry::{check_flags, importer, ImportFlag, ImportOptions, Importer};
pub use ros1::{import_ros1, import_ros1_into, Ros1Options};

/// Every importer, in `convert --help` order: a new one is its module, its `mod` line
/// above and one line here.
pub static IMPORTERS: &[Importer] = &[
    csv_runs::IMPORTER,
    mcap::IMPORTER,
    ros1::IMPORTER,
    spectral_libs::USGS_IMPORTER,
    spectral_libs::ENVI_IMPORTER,
    image_folder::IMPORTER,
    per_sample::IMPORTER,
];

/// How many source items (bags, runs) to hold at once: `wanted`, or fewer when the
/// memory budget ([`terrabench_core::budget`]) holds fewer of the largest of `sizes`
/// (bytes of its files and a path naming it) at `bytes_per_byte` resident bytes per byte;
/// refused, naming it (`doing` it), when even that one does not fit. Sizes are only
/// looked up under a budget.
pub(crate) fn at_once<'p, I>(
    wanted: usize,
    sizes: impl Fn() -> I,
    bytes_per_byte: u64,
    doing: &str,
) -> crate::Result<usize>
where
    I: Iterator<Item = crate::Result<(u64, &'p Path)>>,
{
    let wanted = wanted.max(1);
    if terrabench_core::budget::max_memory().is_none() {
        return Ok(wanted);
    }
    let mut largest: Option<(u64, &Path)> = None;
    for size in sizes() {
        let (len, path) = size?;
        if largest.is_none_or(|(l, _)| len > l) {
            largest = Some((len, path));
        }
    }
    let Some((len, path)) = largest else {
        return Ok(1);
    };
    let need = len.saturating_mul(bytes_per_byte);
    terrabench_core::budget::check(&format!("{doing} {}", path.display()), need)?;
    Ok(terrabench_core::budget::at_once(wanted, need))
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
