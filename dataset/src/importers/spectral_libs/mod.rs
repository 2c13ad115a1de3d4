//! Published reflectance-spectrum libraries as datasets:
//!
//! - `--format usgs-ascii` ([`import_usgs_ascii`]): a folder of USGS Spectral Library 7
//!   ASCII files (`splib07a_*_AREF.txt`, a header line then one value per line) with the
//!   companion wavelength file (same layout, µm).
//! - `--format envi-sli` ([`import_envi_sli`]): an ENVI spectral library (`spectra.sli` +
//!   `spectra.sli.hdr`, float32) with a metadata CSV holding one row per spectrum (the
//!   earthlib layout: `NAME, LEVEL_1..LEVEL_4, ..., SOURCE`).
//!
//! # Conventions
//!
//! Library spectra have no time. Each spectrum becomes one recording with a single
//! spectrum sample at `t_ns = 0`; the spectrum sensor's nominal rate is
//! [`SPECTRUM_RATE_HZ`] (1 Hz), so every recording spans `[0, 1 s)` and carries one label
//! over that span. Windows of up to 1 s therefore cut exactly one spectrum per recording,
//! and the grouped split protocol treats every spectrum as its own group.
//!
//! The sensor is [`SensorKind::Spectrum`] with no scalar channels and a list column
//! `values` (unit `reflectance`), stored at the library's **native** wavelengths
//! (`sensors[].wavelengths_nm`, converted to nm). Nothing is resampled at import: the two
//! libraries have different grids (2151 ASD channels at 1 nm, 180 bands at 10 nm) and
//! a common grid is the feature stage's business.
//!
//! Shards hold finite values only. USGS files mark missing channels with `-1.23e34`
//! (any value ≤ [`USGS_MISSING_BELOW`]); those are stored as `0.0` and flagged by a second
//! list column `valid` (1.0 = measured, 0.0 = missing), so every row keeps the full
//! wavelength grid. ENVI libraries have no missing-value convention: every value must be
//! finite, and only `values` is stored.
//!
//! The two formats share the last step (`assemble`): one recording per spectrum, one
//! label over its span; they differ only in how spectra are read (`usgs`, `envi`, with
//! the ENVI header in `envi_header`).

mod envi;
mod envi_header;
mod usgs;

use super::Imported;
use crate::assembly::{add_lists, Assembly};
use crate::manifest::{ImportInfo, SensorKind, SensorSpec, Skipped, SourceFile};
use crate::shards::SensorTable;

pub use envi::{import_envi_sli, EnviSliOptions, DEFAULT_CLASS_COLUMN, ENVI_IMPORTER};
pub use usgs::{
    import_usgs_ascii, UsgsOptions, USGS_ASD_WAVELENGTHS, USGS_IMPORTER, USGS_MISSING_BELOW,
    USGS_PREFIX, USGS_SUFFIX,
};

/// Nominal rate of the spectrum sensor of a library dataset: one spectrum per recording
/// at `t_ns = 0`, each recording spanning one period (1 s).
pub const SPECTRUM_RATE_HZ: f64 = 1.0;

/// One spectrum ready for the table.
struct Spectrum {
    id: String,
    class: String,
    values: Vec<f32>,
    /// 1.0 / 0.0 per channel, for libraries with missing values.
    valid: Option<Vec<f32>>,
    sources: Vec<SourceFile>,
}

/// µm to nm, rounded to 1 pm so `0.34999999` µm is stored as 350 nm.
fn um_to_nm(um: f64) -> f32 {
    ((um * 1e6).round() / 1e3) as f32
}

/// Builds the manifest and the spectrum table: one recording per spectrum (sorted by id),
/// one sample at t = 0, one label over `[0, 1 s)`, classes sorted by name.
fn assemble(
    format: &str,
    name: &str,
    version: &str,
    wavelengths_nm: Vec<f32>,
    mut spectra: Vec<Spectrum>,
    skipped: Vec<Skipped>,
) -> Imported {
    spectra.sort_by(|a, b| a.id.cmp(&b.id));
    let width = wavelengths_nm.len();
    let with_valid = spectra.iter().any(|s| s.valid.is_some());
    let mut lists = vec![("values", "reflectance")];
    if with_valid {
        lists.push(("valid", "1"));
    }
    let mut spec = SensorSpec::scalar(SensorKind::Spectrum, SPECTRUM_RATE_HZ, Vec::new());
    let mut table = SensorTable::new(SensorKind::Spectrum, Vec::new());
    add_lists(&mut spec, &mut table, &lists, width);
    spec.wavelengths_nm = wavelengths_nm;
    for list in table.lists.iter_mut() {
        list.values.reserve(width * spectra.len());
    }
    let mut assembly = Assembly::new(vec![spec], vec![table]);
    for s in spectra {
        let table = &mut assembly.tables[0];
        table.append_rows(&s.id, [0]);
        table.lists[0].values.extend_from_slice(&s.values);
        if with_valid {
            let valid = s.valid.unwrap_or_else(|| vec![1.0; width]);
            table.lists[1].values.extend_from_slice(&valid);
        }
        let (start, end) = assembly.add_recording(&s.id, s.sources);
        assembly.label(&s.id, start, end, &s.class);
    }
    let classes = assembly.label_classes();
    assembly.finish(
        name,
        version,
        classes,
        ImportInfo::new(format, skipped, Vec::new()),
    )
}
