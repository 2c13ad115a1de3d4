//! `--format usgs-ascii`: a folder of USGS Spectral Library 7 ASCII reflectance files
//! (Kokaly et al. 2017, USGS Data Series 1035; chapter A files `splib07a_*_AREF.txt`, a
//! header line then one value per line) with the companion wavelength file (same layout,
//! µm). Missing channels (`-1.23e34`) are stored as 0.0 and flagged in the list `valid`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use super::{assemble, um_to_nm, Spectrum};
use crate::error::{Error, Result};
use crate::importers::registry::{write_imported, ImportOptions, Importer};
use crate::importers::Imported;
use crate::manifest::SourceFile;
use terrabench_core::hash::sha256_hex;

/// The USGS importer (`--format usgs-ascii`), in memory.
pub const USGS_IMPORTER: Importer = Importer {
    name: "usgs-ascii",
    help: "USGS Spectral Library 7 ASCII files (`splib07a_*_AREF.txt` + wavelength file).",
    flags: &[],
    magic: None,
    streams: false,
    import: |src, opts: &ImportOptions, output, _| {
        let imported = import_usgs_ascii(src, &UsgsOptions::new(&opts.name, &opts.version))?;
        write_imported(imported, output)
    },
};
/// A USGS value at or below this is the library's "missing" marker (`-1.23e34`).
pub const USGS_MISSING_BELOW: f64 = -1e30;
/// File-name prefix of USGS Spectral Library 7 (chapter A) files.
pub const USGS_PREFIX: &str = "splib07a_";
/// File-name suffix of the USGS reflectance spectra this importer reads.
pub const USGS_SUFFIX: &str = "_AREF.txt";
/// The USGS wavelength file of the ASD spectrometer (2151 channels, 0.35–2.5 µm).
pub const USGS_ASD_WAVELENGTHS: &str = "splib07a_Wavelengths_ASD_0.35-2.5_microns_2151_ch.txt";

/// Options of [`import_usgs_ascii`].
#[derive(Debug, Clone)]
pub struct UsgsOptions {
    /// Dataset name written to the manifest.
    pub name: String,
    /// Dataset version written to the manifest.
    pub version: String,
    /// Wavelength file (µm, one per line after a header line), relative to the source
    /// folder; [`USGS_ASD_WAVELENGTHS`] by default.
    pub wavelength_file: String,
    /// Class rule. Empty (the default): the class of a spectrum is the first `_`-separated
    /// token of its recording id (`Asphalt_Shingle_GDS366_Tan_ASDFRa_AREF` → `Asphalt`,
    /// `Melting_snow_mSnw03_ASDFRa_AREF` → `Melting`). Non-empty: a map from id prefix to
    /// class; the longest key that is a prefix of the id gives the class, and an id that
    /// no key matches is an error.
    pub classes: BTreeMap<String, String>,
}

impl UsgsOptions {
    /// Default options: the ASD wavelength file and the first-token class rule.
    pub fn new(name: impl Into<String>, version: impl Into<String>) -> Self {
        UsgsOptions {
            name: name.into(),
            version: version.into(),
            wavelength_file: USGS_ASD_WAVELENGTHS.into(),
            classes: BTreeMap::new(),
        }
    }
}

/// Imports a folder of USGS Spectral Library 7 ASCII reflectance files: every
/// `splib07a_*_AREF.txt` is one spectrum and one recording, id = file stem without the
/// `splib07a_` prefix, wavelengths from [`UsgsOptions::wavelength_file`] (µm, stored in
/// nm rounded to 1 pm). Missing values (≤ [`USGS_MISSING_BELOW`]) become 0.0 with
/// `valid` = 0.0.
///
/// Errors name the file: a missing wavelength file, a non-numeric or non-finite line
/// (`file:line`), a spectrum whose value count differs from the wavelength count, an id
/// no class rule matches, a folder without spectra.
pub fn import_usgs_ascii(src: &Path, opts: &UsgsOptions) -> Result<Imported> {
    let (wavelengths_nm, wl_source) = read_wavelengths(src, opts)?;
    let files = spectrum_files(src, opts)?;
    let width = wavelengths_nm.len();
    let spectra: Vec<Spectrum> = files
        .par_iter()
        .map(|(name, path)| read_spectrum(name, path, width, opts, &wl_source))
        .collect::<Result<_>>()?;
    Ok(assemble(
        USGS_IMPORTER.name,
        &opts.name,
        &opts.version,
        wavelengths_nm,
        spectra,
        Vec::new(),
    ))
}

/// The wavelength file: wavelengths in nm, and the file as a source of every spectrum.
fn read_wavelengths(src: &Path, opts: &UsgsOptions) -> Result<(Vec<f32>, SourceFile)> {
    let wl_path = src.join(&opts.wavelength_file);
    if !wl_path.is_file() {
        return Err(Error::invalid(
            &wl_path,
            "wavelength file is missing (the USGS spectra have no wavelengths of their own)",
        ));
    }
    let wl_bytes = std::fs::read(&wl_path).map_err(|e| Error::io(&wl_path, e))?;
    let wl_values = parse_usgs(&wl_path, &wl_bytes)?;
    let mut wavelengths_nm = Vec::with_capacity(wl_values.len());
    for (line, v) in wl_values {
        if v.is_none_or(|um| um <= 0.0) {
            return Err(Error::parse(
                &wl_path,
                line,
                "wavelength is missing or not positive",
            ));
        }
        wavelengths_nm.push(um_to_nm(v.unwrap_or_default()));
    }
    if wavelengths_nm.is_empty() {
        return Err(Error::invalid(&wl_path, "no wavelengths after the header"));
    }
    let wl_source = SourceFile {
        path: opts.wavelength_file.clone(),
        sha256: sha256_hex(&wl_bytes),
    };
    Ok((wavelengths_nm, wl_source))
}

/// The spectrum files of `src` as (file name, path), sorted by name; none is an error.
fn spectrum_files(src: &Path, opts: &UsgsOptions) -> Result<Vec<(String, PathBuf)>> {
    let read = std::fs::read_dir(src).map_err(|e| Error::io(src, e))?;
    let mut files: Vec<(String, PathBuf)> = Vec::new();
    for entry in read {
        let entry = entry.map_err(|e| Error::io(src, e))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.starts_with(USGS_PREFIX)
            && name.ends_with(USGS_SUFFIX)
            && name != opts.wavelength_file
        {
            files.push((name, entry.path()));
        }
    }
    files.sort();
    if files.is_empty() {
        return Err(Error::invalid(
            src,
            format!("no {USGS_PREFIX}*{USGS_SUFFIX} spectrum files found"),
        ));
    }
    Ok(files)
}

/// One spectrum file `name` (at `path`) with `width` values, its class by the options'
/// rule; its sources are the file and the wavelength file.
fn read_spectrum(
    name: &str,
    path: &Path,
    width: usize,
    opts: &UsgsOptions,
    wl_source: &SourceFile,
) -> Result<Spectrum> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let parsed = parse_usgs(path, &bytes)?;
    if parsed.len() != width {
        return Err(Error::invalid(
            path,
            format!(
                "{} values, the wavelength file {} has {width}",
                parsed.len(),
                opts.wavelength_file
            ),
        ));
    }
    let id = name
        .strip_prefix(USGS_PREFIX)
        .and_then(|s| s.strip_suffix(".txt"))
        .expect("filtered by prefix and suffix")
        .to_string();
    let class = usgs_class(&id, &opts.classes).ok_or_else(|| {
        Error::invalid(
            path,
            format!("no entry of the class map is a prefix of {id:?}"),
        )
    })?;
    let values = parsed
        .iter()
        .map(|(_, v)| v.unwrap_or(0.0) as f32)
        .collect();
    let valid = parsed
        .iter()
        .map(|(_, v)| if v.is_some() { 1.0 } else { 0.0 })
        .collect();
    Ok(Spectrum {
        id,
        class,
        values,
        valid: Some(valid),
        sources: vec![
            SourceFile {
                path: name.to_string(),
                sha256: sha256_hex(&bytes),
            },
            wl_source.clone(),
        ],
    })
}

/// The class of a USGS recording id under the rule of [`UsgsOptions::classes`].
fn usgs_class(id: &str, map: &BTreeMap<String, String>) -> Option<String> {
    if map.is_empty() {
        return Some(id.split('_').next().unwrap_or(id).to_string());
    }
    map.iter()
        .filter(|(prefix, _)| id.starts_with(prefix.as_str()))
        .max_by_key(|(prefix, _)| prefix.len())
        .map(|(_, class)| class.clone())
}

/// A USGS ASCII file: the header line, then one number per line (blank lines ignored).
/// Returns (1-based line, value) with `None` for the missing marker.
fn parse_usgs(path: &Path, bytes: &[u8]) -> Result<Vec<(usize, Option<f64>)>> {
    let text = std::str::from_utf8(bytes)
        .map_err(|e| Error::invalid(path, format!("not UTF-8 text: {e}")))?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        let field = line.trim();
        if field.is_empty() {
            continue;
        }
        let v: f64 = field
            .parse()
            .map_err(|_| Error::parse(path, i + 1, format!("'{field}' is not a number")))?;
        if !v.is_finite() {
            return Err(Error::parse(
                path,
                i + 1,
                format!("value '{field}' is not finite (NaN or infinity)"),
            ));
        }
        out.push((i + 1, (v > USGS_MISSING_BELOW).then_some(v)));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn usgs_class_rules() {
        let none = BTreeMap::new();
        assert_eq!(
            usgs_class("Melting_snow_mSnw03_ASDFRa_AREF", &none).unwrap(),
            "Melting"
        );
        let map = BTreeMap::from([
            ("Asphalt".to_string(), "asphalt".to_string()),
            ("Asphalt_Shingle".to_string(), "shingle".to_string()),
        ]);
        assert_eq!(
            usgs_class("Asphalt_Shingle_GDS366", &map).unwrap(),
            "shingle"
        );
        assert_eq!(usgs_class("Asphalt_GDS376", &map).unwrap(), "asphalt");
        assert!(usgs_class("Brick_GDS347", &map).is_none());
    }

    #[test]
    fn usgs_values_missing_and_bad_lines() {
        let p = Path::new("s.txt");
        let v = parse_usgs(p, b"header\n 5.4e-002\n-1.23e34\n\n0.1\n").unwrap();
        assert_eq!(v, vec![(2, Some(0.054)), (3, None), (5, Some(0.1))]);
        let e = parse_usgs(p, b"h\n0.1\nabc\n").unwrap_err().to_string();
        assert!(e.contains("s.txt:3: 'abc' is not a number"), "{e}");
        let e = parse_usgs(p, b"h\nNaN\n").unwrap_err().to_string();
        assert!(e.contains("s.txt:2:") && e.contains("not finite"), "{e}");
        assert_eq!(um_to_nm(0.349_999_99), 350.0);
    }
}
