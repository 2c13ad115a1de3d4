//! `--format envi-sli`: an ENVI spectral library (`spectra.sli` + `spectra.sli.hdr`,
//! float32 little-endian) with a metadata CSV holding one row per spectrum, in library
//! order (the earthlib layout: `NAME, LEVEL_1..LEVEL_4, ..., SOURCE`).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use super::envi_header::LibraryHeader;
use super::{assemble, Spectrum};
use crate::error::{Error, Result};
use crate::importers::csv::{parse_table, CsvTable};
use crate::importers::registry::{write_imported, ImportFlag, ImportOptions, Importer};
use crate::importers::Imported;
use crate::manifest::{Skipped, SourceFile};
use terrabench_core::hash::sha256_hex;

/// The ENVI importer (`--format envi-sli`), in memory.
pub const ENVI_IMPORTER: Importer = Importer {
    name: "envi-sli",
    help: "ENVI spectral library (`spectra.sli` + `.hdr`) with a metadata CSV (`spectra.csv`).",
    flags: &[
        ImportFlag::ClassColumn,
        ImportFlag::Exclude,
        ImportFlag::MinPerClass,
    ],
    magic: None,
    streams: false,
    import: |src, opts: &ImportOptions, output, _| {
        let column = opts.class_column.as_deref().unwrap_or(DEFAULT_CLASS_COLUMN);
        let mut envi = EnviSliOptions::new(&opts.name, &opts.version, column);
        envi.exclude.clone_from(&opts.exclude);
        envi.min_per_class = opts.min_per_class.unwrap_or(0);
        write_imported(import_envi_sli(src, &envi)?, output)
    },
};

/// The metadata column holding the class when none is named: earthlib's `LEVEL_3`.
pub const DEFAULT_CLASS_COLUMN: &str = "LEVEL_3";

/// Options of [`import_envi_sli`].
#[derive(Debug, Clone)]
pub struct EnviSliOptions {
    /// Dataset name written to the manifest.
    pub name: String,
    /// Dataset version written to the manifest.
    pub version: String,
    /// Library file relative to the source folder (`spectra.sli`); its header is the same
    /// path plus `.hdr` (or with `.sli` replaced by `.hdr`).
    pub library_file: String,
    /// Metadata CSV relative to the source folder (`spectra.csv`): a header row, then one
    /// row per spectrum in library order.
    pub metadata_file: String,
    /// Metadata column giving each spectrum's class (`LEVEL_3`).
    pub class_column: String,
    /// Metadata column whose value names the spectrum in its recording id (`NAME`).
    pub name_column: String,
    /// Rows to leave out: `(column, value)` pairs; a row matching any pair is excluded
    /// (e.g. `("LEVEL_4", "simulated")`).
    pub exclude: Vec<(String, String)>,
    /// Classes with fewer spectra than this (after `exclude`) are left out; 0 keeps all.
    pub min_per_class: usize,
}

impl EnviSliOptions {
    /// Options for the earthlib layout: `spectra.sli`, `spectra.csv`, names in `NAME`,
    /// classes from `class_column`, nothing excluded.
    pub fn new(
        name: impl Into<String>,
        version: impl Into<String>,
        class_column: impl Into<String>,
    ) -> Self {
        EnviSliOptions {
            name: name.into(),
            version: version.into(),
            library_file: "spectra.sli".into(),
            metadata_file: "spectra.csv".into(),
            class_column: class_column.into(),
            name_column: "NAME".into(),
            exclude: Vec::new(),
            min_per_class: 0,
        }
    }
}

/// Imports an ENVI spectral library with its metadata CSV: spectrum `i` of the library is
/// metadata row `i`; it becomes recording `<i>_<name>` (`i` zero-padded to the width of
/// the spectrum count, so ids are unique and sort in library order) labelled with its
/// `class_column` value. Rows matching an `exclude` pair and classes below
/// `min_per_class` are left out and listed (one entry per filter or class) in the
/// manifest's `import.skipped`.
///
/// The header must give `samples` (bands per spectrum), `lines` (spectra), `data type = 4`
/// (float32), `byte order = 0` (little-endian), `wavelength = {...}` with `samples`
/// entries and `wavelength units` (micrometers or nanometers); `bands` must be 1 and
/// `header offset` defaults to 0. `spectra names`, when present, must have `lines`
/// entries but are not compared with the metadata names (earthlib 1.1.0 differs in one).
///
/// Errors name the file: missing or malformed header keys (`hdr:line`), a library whose
/// size is not `header offset + samples × lines × 4` bytes, a non-finite value, a
/// metadata row count different from `lines`, unknown class / name / exclude columns, a
/// row with the wrong number of fields or an empty class (`csv:line`).
pub fn import_envi_sli(src: &Path, opts: &EnviSliOptions) -> Result<Imported> {
    let sli_path = src.join(&opts.library_file);
    let hdr_path = header_path(src, opts, &sli_path)?;
    let hdr_bytes = std::fs::read(&hdr_path).map_err(|e| Error::io(&hdr_path, e))?;
    let header = LibraryHeader::parse(&hdr_path, &hdr_bytes)?;
    let sli_bytes = read_library(&sli_path, &hdr_path, &header)?;

    let csv_path = src.join(&opts.metadata_file);
    let csv_bytes = std::fs::read(&csv_path).map_err(|e| Error::io(&csv_path, e))?;
    let table = parse_table(&csv_path, &csv_bytes)?;
    let columns = Columns::find(&csv_path, &table, opts)?;
    if table.rows.len() != header.lines {
        return Err(Error::invalid(
            &csv_path,
            format!(
                "{} metadata rows, the library {} has lines = {} spectra",
                table.rows.len(),
                opts.library_file,
                header.lines
            ),
        ));
    }
    let sources = vec![
        SourceFile {
            path: opts.library_file.clone(),
            sha256: sha256_hex(&sli_bytes),
        },
        SourceFile {
            path: opts.metadata_file.clone(),
            sha256: sha256_hex(&csv_bytes),
        },
    ];
    let Selection { kept, skipped } = select_rows(&csv_path, &table, &columns, opts)?;
    let data = &sli_bytes[header.offset..];
    let digits = (header.lines - 1).to_string().len();
    let mut spectra = Vec::with_capacity(kept.len());
    for (i, class) in kept {
        let name = &table.rows[i].1[columns.name];
        let values = library_spectrum(&sli_path, data, header.samples, i, name)?;
        spectra.push(Spectrum {
            id: format!("{i:0digits$}_{name}"),
            class: class.to_string(),
            values,
            valid: None,
            sources: sources.clone(),
        });
    }
    if spectra.is_empty() {
        return Err(Error::invalid(
            &csv_path,
            "no spectra left after the exclude filters and the class minimum",
        ));
    }
    Ok(assemble(
        ENVI_IMPORTER.name,
        &opts.name,
        &opts.version,
        header.wavelengths_nm,
        spectra,
        skipped,
    ))
}

/// The header next to the library: `<library>.hdr`, else the library path with its
/// extension replaced by `.hdr`.
fn header_path(src: &Path, opts: &EnviSliOptions, sli_path: &Path) -> Result<PathBuf> {
    let appended = src.join(format!("{}.hdr", opts.library_file));
    if appended.is_file() {
        return Ok(appended);
    }
    let replaced = sli_path.with_extension("hdr");
    if replaced.is_file() {
        return Ok(replaced);
    }
    Err(Error::invalid(
        &appended,
        "ENVI header is missing (expected next to the library)",
    ))
}

/// The library file's bytes, which must be exactly as many as the header says.
fn read_library(sli_path: &Path, hdr_path: &Path, header: &LibraryHeader) -> Result<Vec<u8>> {
    let LibraryHeader {
        samples,
        lines,
        offset,
        ..
    } = *header;
    let sli_bytes = std::fs::read(sli_path).map_err(|e| Error::io(sli_path, e))?;
    let expected = samples
        .checked_mul(lines)
        .and_then(|n| n.checked_mul(4))
        .and_then(|n| n.checked_add(offset))
        .ok_or_else(|| Error::invalid(hdr_path, "samples × lines overflows"))?;
    if sli_bytes.len() != expected {
        return Err(Error::invalid(
            sli_path,
            format!(
                "{} bytes, the header says {offset} + samples {samples} × lines {lines} × 4 = {expected}",
                sli_bytes.len()
            ),
        ));
    }
    Ok(sli_bytes)
}

/// Spectrum `i` (`samples` float32 values) of the library data; every value must be
/// finite.
fn library_spectrum(
    sli_path: &Path,
    data: &[u8],
    samples: usize,
    i: usize,
    name: &str,
) -> Result<Vec<f32>> {
    let bytes = &data[i * samples * 4..(i + 1) * samples * 4];
    let values: Vec<f32> = bytes
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    if let Some(band) = values.iter().position(|v| !v.is_finite()) {
        return Err(Error::invalid(
            sli_path,
            format!(
                "spectrum {i} ({name}), band {band}: value {} is not finite",
                values[band]
            ),
        ));
    }
    Ok(values)
}

/// The metadata columns the import reads, by index.
struct Columns<'a> {
    class: usize,
    name: usize,
    /// `(column, value)` of every exclude filter.
    excludes: Vec<(usize, &'a str)>,
}

impl<'a> Columns<'a> {
    /// Finds the class, name and exclude columns of the options; an unknown one is an
    /// error listing the columns there are.
    fn find(csv_path: &Path, table: &CsvTable, opts: &'a EnviSliOptions) -> Result<Self> {
        let column = |name: &str, what: &str| {
            table.header.iter().position(|h| h == name).ok_or_else(|| {
                Error::invalid(
                    csv_path,
                    format!(
                        "unknown {what} column {name:?} (columns: {})",
                        table.header.join(", ")
                    ),
                )
            })
        };
        let class = column(&opts.class_column, "class")?;
        let name = column(&opts.name_column, "name")?;
        let excludes = opts
            .exclude
            .iter()
            .map(|(c, v)| Ok((column(c, "exclude")?, v.as_str())))
            .collect::<Result<_>>()?;
        Ok(Columns {
            class,
            name,
            excludes,
        })
    }
}

/// The metadata rows an import keeps, and what it leaves out.
struct Selection<'t> {
    /// (row index, class) in library order.
    kept: Vec<(usize, &'t str)>,
    /// One entry per exclude filter that matched and per class below the minimum.
    skipped: Vec<Skipped>,
}

/// Selects the metadata rows to import: not excluded, in a class with at least the
/// minimum of spectra. An empty class in a row not excluded is an error naming its line.
fn select_rows<'t>(
    csv_path: &Path,
    table: &'t CsvTable,
    columns: &Columns,
    opts: &EnviSliOptions,
) -> Result<Selection<'t>> {
    let mut excluded = vec![0usize; columns.excludes.len()];
    let mut kept: Vec<(usize, &str)> = Vec::new();
    for (i, (line, row)) in table.rows.iter().enumerate() {
        if let Some(e) = columns.excludes.iter().position(|&(c, v)| row[c] == v) {
            excluded[e] += 1;
            continue;
        }
        let class = row[columns.class].as_str();
        if class.is_empty() {
            return Err(Error::parse(
                csv_path,
                *line,
                format!("empty {} (class column)", opts.class_column),
            ));
        }
        kept.push((i, class));
    }
    let mut per_class: BTreeMap<&str, usize> = BTreeMap::new();
    for &(_, class) in &kept {
        *per_class.entry(class).or_default() += 1;
    }
    let mut skipped: Vec<Skipped> = excluded
        .iter()
        .zip(&opts.exclude)
        .filter(|(&n, _)| n > 0)
        .map(|(n, (c, v))| Skipped {
            path: opts.metadata_file.clone(),
            reason: format!("{n} rows with {c} = {v} excluded"),
        })
        .collect();
    let small: BTreeSet<&str> = per_class
        .iter()
        .filter(|(_, &n)| n < opts.min_per_class)
        .map(|(c, _)| *c)
        .collect();
    for class in &small {
        skipped.push(Skipped {
            path: opts.metadata_file.clone(),
            reason: format!(
                "class {class}: {} spectra, fewer than the minimum {}",
                per_class[class], opts.min_per_class
            ),
        });
    }
    kept.retain(|(_, class)| !small.contains(class));
    Ok(Selection { kept, skipped })
}
