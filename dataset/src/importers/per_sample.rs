//! `--format per-sample`: one folder of per-sample files sharing a numeric index, as in
//! paper 004's data records:
//!
//! * `NNNNNNN_img.jpg` (or `.jpeg`, `.png`): a terrain image, stored encoded, unchanged;
//! * `NNNNNNN_spec.npy`: a spectrum, a 1-D float array `[W]`, stored as the list column
//!   `values` of the `spectrum` sensor (`W` from the first file; every file must match);
//! * `NNNNNNN_imu.npy`: an IMU block, a 2-D float array `[T, C]` (time by channel), stored
//!   as `C` scalar channels of the `imu` sensor at the declared
//!   [`PerSampleOptions::imu_rate_hz`], sample `k` at `t_ns = k / rate` (every file must
//!   have the same `C`).
//!
//! Each index becomes one recording, its id the index as written in the file names
//! (`0000042`); its image and spectrum are one sample each at `t_ns = 0`, and the IMU
//! block starts at `t_ns = 0` too. The image and spectrum sensors have no rate to infer
//! from a single sample: their nominal rate is 1 Hz by convention. A recording spans
//! `[0, max(1 s, T / rate))`.
//!
//! A modality is part of the dataset when any index has its file; then every index must
//! have it (a missing file is an error naming it). `.npy` arrays must be `float32` or
//! `float64` (stored as float32), in C or Fortran order, with finite values. Indexes are
//! runs of ASCII digits (7 in paper 004) and are matched numerically: `42` and `0000042`
//! are the same index, and two file names giving the same number is an error. Other
//! files in the folder are ignored.
//!
//! Labels come from a CSV with the header `index,label` (default `SRC/labels.csv`), one
//! line per index; the label holds over the whole recording. An index naming no files,
//! an index listed twice or an empty label is an error naming the line; indexes the CSV
//! leaves out stay unlabelled.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use super::csv::read_sidecar_csv;
use super::image_folder::decode_image;
use super::registry::{write_imported, ImportFlag, ImportOptions, Importer};
use super::Imported;
use crate::assembly::{add_images, add_lists, extend_interleaved, Assembly};
use crate::error::{Error, Result};
use crate::manifest::{Channel, ImportInfo, SensorKind, SensorSpec, SourceFile};
use crate::shards::SensorTable;
use crate::time::seconds_to_ns;
use terrabench_core::hash::sha256_hex;
use terrabench_core::progress::Progress;

pub use super::npy::{read_npy_f32, write_npy_f32};

/// The per-sample importer (`--format per-sample`), in memory.
pub const IMPORTER: Importer = Importer {
    name: "per-sample",
    help: "Paper 004's per-sample layout: `NNNNNNN_img.jpg`, `_spec.npy`, `_imu.npy` + labels.csv.",
    flags: &[ImportFlag::Labels, ImportFlag::ImuRateHz],
    magic: None,
    streams: false,
    import: |src, opts: &ImportOptions, output, progress| {
        let opts = PerSampleOptions {
            name: opts.name.clone(),
            version: opts.version.clone(),
            labels: opts.labels.clone(),
            imu_rate_hz: opts.imu_rate_hz.unwrap_or(PAPER_004_IMU_RATE_HZ),
            imu_channels: None,
        };
        write_imported(import_per_sample(src, &opts, progress)?, output)
    },
};

/// Name of the label file looked for in the source folder when none is given.
pub const DEFAULT_LABELS: &str = "labels.csv";

/// Header of the label CSV.
pub const LABEL_HEADER: [&str; 2] = ["index", "label"];

/// Nominal rate of the one-sample sensors (image, spectrum), by convention.
pub const SINGLE_SAMPLE_RATE_HZ: f64 = 1.0;

/// IMU rate of paper 004's platform (50 Hz), a sensible default for
/// [`PerSampleOptions::imu_rate_hz`].
pub const PAPER_004_IMU_RATE_HZ: f64 = 50.0;

/// Options of the per-sample importer.
#[derive(Debug, Clone)]
pub struct PerSampleOptions {
    /// Dataset name.
    pub name: String,
    /// Dataset version.
    pub version: String,
    /// Label CSV (`index,label`); `None` reads `SRC/labels.csv`.
    pub labels: Option<PathBuf>,
    /// Sampling rate of the rows of the `_imu.npy` arrays (Hz): the files do not say.
    pub imu_rate_hz: f64,
    /// Names of the IMU channels (the columns of `_imu.npy`); `None` names them `ch0`,
    /// `ch1`, ... Must match the number of columns.
    pub imu_channels: Option<Vec<String>>,
}

/// The per-sample modalities, in sensor storage order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Modality {
    Imu,
    Spectrum,
    Image,
}

impl Modality {
    const ALL: [Modality; 3] = [Modality::Imu, Modality::Spectrum, Modality::Image];

    fn suffix(self) -> &'static str {
        match self {
            Modality::Imu => "imu",
            Modality::Spectrum => "spec",
            Modality::Image => "img",
        }
    }

    fn extensions(self) -> &'static [&'static str] {
        match self {
            Modality::Image => &["jpg", "jpeg", "png"],
            _ => &["npy"],
        }
    }
}

/// The files of one index.
#[derive(Debug, Default)]
struct Sample {
    /// Index as written in the file names: the recording id.
    id: String,
    files: BTreeMap<Modality, (String, PathBuf)>,
}

/// Decoded content of one index.
#[derive(Debug, Default)]
struct Decoded {
    sources: Vec<SourceFile>,
    image: Option<(Vec<u8>, u32, u32, &'static str)>,
    spectrum: Option<Vec<f32>>,
    /// `(rows T, channels C, values row-major)`.
    imu: Option<(usize, usize, Vec<f32>)>,
}

/// Splits `NNNNNNN_<suffix>.<ext>` into (index digits, modality).
fn parse_name(name: &str) -> Option<(&str, Modality)> {
    let (stem, ext) = name.rsplit_once('.')?;
    let (index, suffix) = stem.split_once('_')?;
    if index.is_empty() || !index.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    let ext = ext.to_ascii_lowercase();
    let m = Modality::ALL.into_iter().find(|m| m.suffix() == suffix)?;
    m.extensions().contains(&ext.as_str()).then_some((index, m))
}

/// Per-sample files of `src`, keyed by numeric index.
fn discover(src: &Path) -> Result<BTreeMap<u64, Sample>> {
    if !src.is_dir() {
        return Err(Error::invalid(src, "not a folder of per-sample files"));
    }
    let mut samples: BTreeMap<u64, Sample> = BTreeMap::new();
    for entry in std::fs::read_dir(src).map_err(|e| Error::io(src, e))? {
        let path = entry.map_err(|e| Error::io(src, e))?.path();
        if !path.is_file() {
            continue;
        }
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let Some((digits, modality)) = parse_name(&name) else {
            continue;
        };
        let index: u64 = digits
            .parse()
            .map_err(|_| Error::invalid(&path, format!("index {digits} is too large")))?;
        let sample = samples.entry(index).or_insert_with(|| Sample {
            id: digits.to_string(),
            ..Default::default()
        });
        if sample.id != digits {
            return Err(Error::invalid(
                &path,
                format!(
                    "index {digits} is the same number as index {} of other files",
                    sample.id
                ),
            ));
        }
        if let Some((other, _)) = sample.files.get(&modality) {
            return Err(Error::invalid(
                &path,
                format!(
                    "second {} file for index {digits} (also {other})",
                    modality.suffix()
                ),
            ));
        }
        sample.files.insert(modality, (name, path));
    }
    if samples.is_empty() {
        return Err(Error::invalid(
            src,
            "no per-sample files found (NNNNNNN_img.jpg, NNNNNNN_spec.npy, NNNNNNN_imu.npy)",
        ));
    }
    let present: BTreeSet<Modality> = samples
        .values()
        .flat_map(|s| s.files.keys().copied())
        .collect();
    for s in samples.values() {
        for m in &present {
            if !s.files.contains_key(m) {
                let (example, _) = samples
                    .values()
                    .find_map(|o| o.files.get(m))
                    .expect("present somewhere");
                let ext = example.rsplit('.').next().unwrap_or("npy");
                return Err(Error::invalid(
                    src.join(format!("{}_{}.{ext}", s.id, m.suffix())),
                    format!(
                        "missing: index {} has no {} file, other indexes do ({example})",
                        s.id,
                        m.suffix()
                    ),
                ));
            }
        }
    }
    Ok(samples)
}

/// Label per numeric index from the `index,label` CSV.
fn read_labels(path: &Path, samples: &BTreeMap<u64, Sample>) -> Result<BTreeMap<u64, String>> {
    let mut out = BTreeMap::new();
    for (n, f) in read_sidecar_csv(path, &LABEL_HEADER)? {
        let index: u64 = f[0]
            .parse()
            .ok()
            .filter(|_| f[0].bytes().all(|b| b.is_ascii_digit()))
            .ok_or_else(|| Error::parse(path, n, format!("index {:?} is not a number", f[0])))?;
        if !samples.contains_key(&index) {
            return Err(Error::parse(
                path,
                n,
                format!("index {} has no files in the source folder", f[0]),
            ));
        }
        if f[1].is_empty() {
            return Err(Error::parse(path, n, "empty label"));
        }
        if out.insert(index, f[1].to_string()).is_some() {
            return Err(Error::parse(
                path,
                n,
                format!("index {} is labelled twice", f[0]),
            ));
        }
    }
    Ok(out)
}

/// Reads and checks the files of one index.
fn decode_sample(s: &Sample) -> Result<Decoded> {
    let mut d = Decoded::default();
    for (m, (name, path)) in &s.files {
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        d.sources.push(SourceFile {
            path: name.clone(),
            sha256: sha256_hex(&bytes),
        });
        match m {
            Modality::Image => {
                let (img, format) = decode_image(path, &bytes)?;
                d.image = Some((bytes, img.width(), img.height(), format));
            }
            Modality::Spectrum => {
                let (shape, values) = read_npy_f32(path)?;
                if shape.len() != 1 || shape[0] == 0 {
                    return Err(Error::invalid(
                        path,
                        format!(
                            "spectrum of shape {shape:?}: expected a non-empty 1-D array [bands]"
                        ),
                    ));
                }
                d.spectrum = Some(values);
            }
            Modality::Imu => {
                let (shape, values) = read_npy_f32(path)?;
                if shape.len() != 2 || shape[0] == 0 || shape[1] == 0 {
                    return Err(Error::invalid(
                        path,
                        format!("IMU block of shape {shape:?}: expected a non-empty 2-D array [time, channels]"),
                    ));
                }
                d.imu = Some((shape[0] as usize, shape[1] as usize, values));
            }
        }
    }
    d.sources.sort_by(|a, b| a.path.cmp(&b.path));
    Ok(d)
}

/// Imports a folder of per-sample files.
pub fn import_per_sample(
    src: &Path,
    opts: &PerSampleOptions,
    progress: &dyn Progress,
) -> Result<Imported> {
    if !(opts.imu_rate_hz.is_finite() && opts.imu_rate_hz > 0.0) {
        return Err(Error::Usage(format!(
            "IMU rate {} Hz: must be a positive number",
            opts.imu_rate_hz
        )));
    }
    let samples = discover(src)?;
    let labels_path = opts
        .labels
        .clone()
        .unwrap_or_else(|| src.join(DEFAULT_LABELS));
    let labels = read_labels(&labels_path, &samples)?;
    let list: Vec<(&u64, &Sample)> = samples.iter().collect();
    progress.start(list.len() as u64, "reading samples");
    let decoded: Vec<Result<Decoded>> = list
        .par_iter()
        .map(|(_, s)| {
            let d = decode_sample(s);
            progress.inc(1);
            d
        })
        .collect();
    progress.finish();
    let decoded: Vec<Decoded> = decoded.into_iter().collect::<Result<_>>()?;
    // Recordings sorted by id (the index as written), which is the shard row order.
    let mut rows: Vec<(u64, &Sample, Decoded)> = list
        .into_iter()
        .zip(decoded)
        .map(|((i, s), d)| (*i, s, d))
        .collect();
    rows.sort_by(|a, b| a.1.id.cmp(&b.1.id));
    assemble(opts, rows, &labels)
}

/// Builds one sensor per modality present (IMU, spectrum, image), then one recording per
/// index (sorted by id) labelled over its whole span when the CSV names it.
fn assemble(
    opts: &PerSampleOptions,
    rows: Vec<(u64, &Sample, Decoded)>,
    labels: &BTreeMap<u64, String>,
) -> Result<Imported> {
    let mut sensors = Vec::new();
    let mut tables = Vec::new();
    let first = &rows[0].2;
    if first.imu.is_some() {
        let (spec, table) = imu_sensor(opts, &rows)?;
        sensors.push(spec);
        tables.push(table);
    }
    if first.spectrum.is_some() {
        let (spec, table) = spectrum_sensor(&rows)?;
        sensors.push(spec);
        tables.push(table);
    }
    if first.image.is_some() {
        let (spec, table) = image_sensor(&rows);
        sensors.push(spec);
        tables.push(table);
    }
    let mut assembly = Assembly::new(sensors, tables);
    for (index, s, d) in rows {
        let (start, end) = assembly.add_recording(&s.id, d.sources);
        if let Some(class) = labels.get(&index) {
            assembly.label(&s.id, start, end, class);
        }
    }
    let classes = assembly.label_classes();
    Ok(assembly.finish(
        &opts.name,
        &opts.version,
        classes,
        ImportInfo::new(IMPORTER.name, Vec::new(), Vec::new()),
    ))
}

/// Path of an index's file of modality `m`.
fn path_of(s: &Sample, m: Modality) -> PathBuf {
    s.files[&m].1.clone()
}

/// The IMU sensor: `C` channels (named by [`PerSampleOptions::imu_channels`] or
/// `ch0..`), row `k` of every block at `k / rate`; every block must have the first's `C`.
fn imu_sensor(
    opts: &PerSampleOptions,
    rows: &[(u64, &Sample, Decoded)],
) -> Result<(SensorSpec, SensorTable)> {
    let first = rows[0].1;
    let (_, c0, _) = rows[0].2.imu.as_ref().expect("IMU present");
    let c0 = *c0;
    let names: Vec<String> = match &opts.imu_channels {
        Some(names) if names.len() == c0 => names.clone(),
        Some(names) => {
            return Err(Error::invalid(
                path_of(first, Modality::Imu),
                format!("{c0} IMU channels, but {} channel names given", names.len()),
            ))
        }
        None => (0..c0).map(|c| format!("ch{c}")).collect(),
    };
    let mut table = SensorTable::new(SensorKind::Imu, names.clone());
    for (_, s, d) in rows {
        let (t, c, values) = d.imu.as_ref().expect("every index has the modality");
        if *c != c0 {
            return Err(Error::invalid(
                path_of(s, Modality::Imu),
                format!(
                    "{c} IMU channels, the first file ({}) has {c0}",
                    first.files[&Modality::Imu].0
                ),
            ));
        }
        let times = (0..*t).map(|k| seconds_to_ns(k as f64 / opts.imu_rate_hz));
        table.append_rows(&s.id, times);
        extend_interleaved(&mut table.channels, values, c0);
    }
    let channels = names
        .into_iter()
        .map(|name| Channel {
            name,
            unit: "as stored".into(),
        })
        .collect();
    let spec = SensorSpec::scalar(SensorKind::Imu, opts.imu_rate_hz, channels);
    Ok((spec, table))
}

/// The spectrum sensor: one sample at `t = 0` per index, list `values` as wide as the
/// first file's spectrum, which every other file must match.
fn spectrum_sensor(rows: &[(u64, &Sample, Decoded)]) -> Result<(SensorSpec, SensorTable)> {
    let first = rows[0].1;
    let width = rows[0].2.spectrum.as_ref().expect("spectrum present").len();
    let mut spec = SensorSpec::scalar(SensorKind::Spectrum, SINGLE_SAMPLE_RATE_HZ, Vec::new());
    let mut table = SensorTable::new(SensorKind::Spectrum, Vec::new());
    add_lists(&mut spec, &mut table, &[("values", "as stored")], width);
    for (_, s, d) in rows {
        let v = d.spectrum.as_ref().expect("every index has the modality");
        if v.len() != width {
            return Err(Error::invalid(
                path_of(s, Modality::Spectrum),
                format!(
                    "{} spectral bands, the first file ({}) has {width}",
                    v.len(),
                    first.files[&Modality::Spectrum].0
                ),
            ));
        }
        table.append_rows(&s.id, [0]);
        table.lists[0].values.extend_from_slice(v);
    }
    Ok((spec, table))
}

/// The image sensor: each index's file as one sample at `t = 0`, bytes unchanged.
fn image_sensor(rows: &[(u64, &Sample, Decoded)]) -> (SensorSpec, SensorTable) {
    let mut spec = SensorSpec::scalar(SensorKind::Image, SINGLE_SAMPLE_RATE_HZ, Vec::new());
    let mut table = SensorTable::new(SensorKind::Image, Vec::new());
    add_images(&mut spec, &mut table);
    for (_, s, d) in rows {
        let (bytes, w, h, format) = d.image.as_ref().expect("every index has the modality");
        table.append_rows(&s.id, [0]);
        let column = table.images.as_mut().expect("an image table");
        column.push(bytes, *w, *h, format);
    }
    (spec, table)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names() {
        assert_eq!(
            parse_name("0000042_img.JPG"),
            Some(("0000042", Modality::Image))
        );
        assert_eq!(
            parse_name("0000042_spec.npy"),
            Some(("0000042", Modality::Spectrum))
        );
        assert_eq!(
            parse_name("0000042_imu.npy"),
            Some(("0000042", Modality::Imu))
        );
        assert_eq!(parse_name("0000042_imu.jpg"), None);
        assert_eq!(parse_name("x000042_imu.npy"), None);
        assert_eq!(parse_name("labels.csv"), None);
    }
}
