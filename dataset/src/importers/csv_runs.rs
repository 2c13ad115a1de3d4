//! `--format csv-runs`: the run-folder layout of paper 001 (Vulpi et al. 2021) and its
//! successors (BorealTC): `SRC/<CLASS>/imu_<run>.csv` (time, wx, wy, wz, ax, ay, az) and
//! `SRC/<CLASS>/pro_<run>.csv` (time, velL, velR, curL, curR), columns in any order.
//!
//! Each run becomes one recording `<CLASS>/<run>`, labelled with its folder's class over
//! its whole duration. Rates are inferred per file (median sample interval) and checked
//! against the other files of the same sensor.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use super::assemble::{append_rows, Assembly};
use super::classes::ClassSelection;
use super::numeric_csv::{parse_numeric_csv, NumericColumns};
use super::{relative_path, Imported};
use crate::error::{Error, Result};
use crate::manifest::{Channel, ImportInfo, SensorKind, SensorSpec, Skipped, SourceFile};
use crate::rates::nominal_rate_hz;
use crate::shards::SensorTable;
use terrabench_core::hash::sha256_hex;
use terrabench_core::progress::Progress;

/// Name of this importer in manifests and on the command line.
pub const FORMAT: &str = "csv-runs";

/// How a sensor's files are named and what columns they must have.
struct FileLayout {
    prefix: &'static str,
    kind: SensorKind,
    channels: &'static [(&'static str, &'static str)],
}

/// The two files of a run, in [`SensorKind`] order.
const LAYOUTS: [FileLayout; 2] = [
    FileLayout {
        prefix: "imu",
        kind: SensorKind::Imu,
        channels: &[
            ("wx", "rad/s"),
            ("wy", "rad/s"),
            ("wz", "rad/s"),
            ("ax", "m/s^2"),
            ("ay", "m/s^2"),
            ("az", "m/s^2"),
        ],
    },
    FileLayout {
        prefix: "pro",
        kind: SensorKind::Wheel,
        channels: &[
            ("velL", "m/s"),
            ("velR", "m/s"),
            ("curL", "A"),
            ("curR", "A"),
        ],
    },
];

/// Options of the CSV-runs importer.
#[derive(Debug, Clone)]
pub struct CsvRunsOptions {
    /// Dataset name written to the manifest.
    pub name: String,
    /// Dataset version written to the manifest.
    pub version: String,
    /// Convert the complete runs and record runs missing a partner file as skipped,
    /// instead of failing; a class folder left without a complete run is skipped too.
    pub skip_incomplete: bool,
    /// Which class folders to read.
    pub classes: ClassSelection,
}

/// One run found in the source tree: its class, name and one file per layout.
struct Run {
    class: String,
    name: String,
    files: [Option<PathBuf>; 2],
}

impl Run {
    fn id(&self) -> String {
        format!("{}/{}", self.class, self.name)
    }
}

/// Imports a CSV-runs source folder into memory, validating every file.
pub fn import_csv_runs(
    src: &Path,
    opts: &CsvRunsOptions,
    progress: &dyn Progress,
) -> Result<Imported> {
    let (runs, mut skipped) = discover(src, opts)?;
    let classes: Vec<String> = {
        let mut c: Vec<String> = runs.iter().map(|r| r.class.clone()).collect();
        c.dedup();
        c
    };
    let jobs: Vec<(usize, &Path)> = runs
        .iter()
        .flat_map(|run| {
            run.files
                .iter()
                .enumerate()
                .map(|(l, f)| (l, f.as_deref().expect("complete runs only")))
        })
        .collect();
    let parsed = parse_files(&jobs, progress)?;
    let sensors = sensor_specs(&jobs, &parsed)?;

    // Tables, recordings and labels, in recording-id order (runs are sorted by id).
    let tables: Vec<SensorTable> = LAYOUTS
        .iter()
        .map(|layout| {
            SensorTable::new(
                layout.kind,
                layout.channels.iter().map(|c| c.0.to_string()).collect(),
            )
        })
        .collect();
    let mut assembly = Assembly::new(sensors, tables);
    let mut parsed = parsed.into_iter();
    for run in &runs {
        let id = run.id();
        let mut sources = Vec::new();
        for (table, file) in assembly.tables.iter_mut().zip(&run.files) {
            let (cols, sha256) = parsed.next().expect("one parse per file");
            append_rows(table, &id, cols.t_ns);
            for (out, ch) in table.channels.iter_mut().zip(cols.channels) {
                out.extend_from_slice(&ch);
            }
            let file = file.as_deref().expect("complete run");
            sources.push(SourceFile {
                path: relative_path(src, file),
                sha256,
            });
        }
        let (start, end) = assembly.add_recording(&id, sources);
        assembly.label(&id, start, end, &run.class);
    }
    skipped.sort_by(|a, b| a.path.cmp(&b.path));
    Ok(assembly.finish(
        &opts.name,
        &opts.version,
        classes,
        ImportInfo::new(FORMAT, skipped, Vec::new()),
    ))
}

/// Parses every file (layout index, path) in parallel, each with its SHA-256; the first
/// failure in job order is the error.
fn parse_files(
    jobs: &[(usize, &Path)],
    progress: &dyn Progress,
) -> Result<Vec<(NumericColumns, String)>> {
    progress.start(jobs.len() as u64, "parsing CSV files");
    let parsed: Vec<Result<(NumericColumns, String)>> = jobs
        .par_iter()
        .map(|&(l, path)| {
            let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
            let names: Vec<&str> = LAYOUTS[l].channels.iter().map(|c| c.0).collect();
            let cols = parse_numeric_csv(path, &bytes, "time", &names)?;
            if cols.t_ns.len() < 2 {
                return Err(Error::invalid(
                    path,
                    "only one sample: cannot infer a sampling rate",
                ));
            }
            progress.inc(1);
            Ok((cols, sha256_hex(&bytes)))
        })
        .collect();
    progress.finish();
    parsed.into_iter().collect()
}

/// The sensors of the layouts: channels with units, and a nominal rate per sensor that
/// every one of its files must agree with.
fn sensor_specs(
    jobs: &[(usize, &Path)],
    parsed: &[(NumericColumns, String)],
) -> Result<Vec<SensorSpec>> {
    let mut sensors = Vec::with_capacity(LAYOUTS.len());
    for (l, layout) in LAYOUTS.iter().enumerate() {
        let rates: Vec<(&Path, &[i64])> = jobs
            .iter()
            .zip(parsed)
            .filter(|((jl, _), _)| *jl == l)
            .map(|((_, path), (cols, _))| (*path, cols.t_ns.as_slice()))
            .collect();
        let nominal = nominal_rate_hz(&rates, layout.prefix)?;
        sensors.push(SensorSpec::scalar(
            layout.kind,
            nominal,
            layout
                .channels
                .iter()
                .map(|&(name, unit)| Channel {
                    name: name.into(),
                    unit: unit.into(),
                })
                .collect(),
        ));
    }
    Ok(sensors)
}

/// Finds the selected class folders and their runs, sorted by recording id. Runs missing
/// a partner file are an error, or skipped with `skip_incomplete` (and so is a class
/// folder left without a complete run).
fn discover(src: &Path, opts: &CsvRunsOptions) -> Result<(Vec<Run>, Vec<Skipped>)> {
    let skip_incomplete = opts.skip_incomplete;
    let class_dirs: Vec<(String, PathBuf)> = sorted_entries(src)?
        .into_iter()
        .filter(|(name, path)| !name.starts_with('.') && path.is_dir())
        .collect();
    if class_dirs.is_empty() {
        return Err(Error::invalid(
            src,
            "no class folders found (expected SRC/<CLASS>/imu_<run>.csv and pro_<run>.csv)",
        ));
    }
    let mut runs = Vec::new();
    let mut skipped = Vec::new();
    for (class, dir) in opts.classes.select(src, class_dirs, &mut skipped)? {
        let mut by_run: BTreeMap<String, [Option<PathBuf>; 2]> = BTreeMap::new();
        for (name, path) in sorted_entries(&dir)? {
            let Some(stem) = name.strip_suffix(".csv") else {
                continue;
            };
            let layout = LAYOUTS.iter().position(|l| {
                stem.strip_prefix(l.prefix)
                    .is_some_and(|r| r.starts_with('_'))
            });
            match layout {
                Some(l) => {
                    let run = stem[LAYOUTS[l].prefix.len() + 1..].to_string();
                    by_run.entry(run).or_default()[l] = Some(path);
                }
                None => skipped.push(Skipped {
                    path: relative_path(src, &path),
                    reason: "not an imu_<run>.csv or pro_<run>.csv file".into(),
                }),
            }
        }
        let mut complete = 0;
        for (name, files) in by_run {
            if let Some(missing) = files.iter().position(Option::is_none) {
                let present = files
                    .iter()
                    .flatten()
                    .next()
                    .expect("a run has at least one file");
                let partner = format!("{}_{name}.csv", LAYOUTS[missing].prefix);
                if !skip_incomplete {
                    return Err(Error::invalid(
                        present,
                        format!("run {name:?} has no partner file {partner} (use --skip-incomplete to convert the rest)"),
                    ));
                }
                skipped.push(Skipped {
                    path: relative_path(src, present),
                    reason: format!("incomplete run: no partner file {partner}"),
                });
                continue;
            }
            complete += 1;
            runs.push(Run {
                class: class.clone(),
                name,
                files,
            });
        }
        if complete == 0 && skip_incomplete {
            skipped.push(Skipped {
                path: format!("{class}/"),
                reason: "no complete run (--skip-incomplete): class skipped".into(),
            });
        } else if complete == 0 {
            return Err(Error::invalid(
                &dir,
                "class folder has no complete runs (expected imu_<run>.csv and pro_<run>.csv; \
                 --exclude-class leaves it out)",
            ));
        }
    }
    if runs.is_empty() {
        return Err(Error::invalid(src, "no complete run in any class folder"));
    }
    runs.sort_by_key(Run::id);
    Ok((runs, skipped))
}

/// Entries of a folder as (file name, path), sorted by name.
fn sorted_entries(dir: &Path) -> Result<Vec<(String, PathBuf)>> {
    let read = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    let mut out = Vec::new();
    for entry in read {
        let entry = entry.map_err(|e| Error::io(dir, e))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        out.push((name, entry.path()));
    }
    out.sort();
    Ok(out)
}
