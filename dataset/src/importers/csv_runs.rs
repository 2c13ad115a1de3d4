//! `--format csv-runs`: the run-folder layout of paper 001 (Vulpi et al. 2021) and its
//! successors (BorealTC): `SRC/<CLASS>/imu_<run>.csv` (time, wx, wy, wz, ax, ay, az) and
//! `SRC/<CLASS>/pro_<run>.csv` (time, velL, velR, curL, curR), columns in any order.
//!
//! Each run becomes one recording `<CLASS>/<run>`, labelled with its folder's class over
//! its whole duration. Rates are inferred per file (median sample interval) and checked
//! against the other files of the same sensor.
//!
//! Runs are streamed: a few at a time are read, hashed, parsed and encoded as row groups
//! on rayon's threads while the calling thread appends earlier ones to the shards, in
//! recording id order ([`crate::shards::for_each_ordered`]); only a summary of each run
//! (spans, rates, sources) is kept for the manifest, so memory follows the largest run,
//! not the source folder, and the bytes are those of converting all runs at once.

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::classes::ClassSelection;
use super::numeric_csv::{parse_numeric_csv, NumericColumns};
use super::registry::{ImportFlag, ImportOptions, Importer};
use super::relative_path;
use crate::assembly::Assembly;
use crate::error::{Error, Result};
use crate::manifest::{
    Channel, ImportInfo, Manifest, SensorKind, SensorSpan, SensorSpec, Skipped, SourceFile,
};
use crate::rates::{consensus_rate_hz, inferred_rate_hz};
use crate::shards::{
    finish_all, for_each_ordered, EncodedRecording, SensorTable, ShardEncoder, ShardWriter,
};
use crate::store::{create_shards_dir, publish_dataset, shard_info, shard_path};
use terrabench_core::hash::sha256_hex;
use terrabench_core::output::Output;
use terrabench_core::progress::Progress;

/// The CSV-runs importer (`--format csv-runs`), streaming.
pub const IMPORTER: Importer = Importer {
    name: "csv-runs",
    help: "Run folders `SRC/<CLASS>/imu_<run>.csv` + `pro_<run>.csv` (paper 001, BorealTC).",
    flags: &[
        ImportFlag::SkipIncomplete,
        ImportFlag::Classes,
        ImportFlag::ExcludeClass,
    ],
    magic: None,
    streams: true,
    import: |src, opts: &ImportOptions, output, progress| {
        let opts = CsvRunsOptions {
            name: opts.name.clone(),
            version: opts.version.clone(),
            skip_incomplete: opts.skip_incomplete,
            classes: opts.classes.clone(),
        };
        import_csv_runs(src, &opts, output, progress)
    },
};

/// Resident bytes per CSV byte of a run being converted: its text, the parsed columns,
/// their Arrow copies and the encoded row groups.
const BYTES_PER_CSV_BYTE: u64 = 2;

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

impl FileLayout {
    /// An empty table of this file's sensor and channels.
    fn table(&self) -> SensorTable {
        let names = self.channels.iter().map(|c| c.0.to_string()).collect();
        SensorTable::new(self.kind, names)
    }
}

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
    files: [PathBuf; 2],
}

impl Run {
    fn id(&self) -> String {
        format!("{}/{}", self.class, self.name)
    }
}

/// What the manifest needs of a run once its rows are written: its source files, and
/// per sensor (in [`LAYOUTS`] order) the span and inferred rate of its samples.
struct RunSummary {
    sources: Vec<SourceFile>,
    spans: BTreeMap<SensorKind, SensorSpan>,
    rates: [f64; 2],
}

/// Imports a CSV-runs source folder into `output`'s staging folder, validating every
/// file, and publishes the dataset; returns its manifest.
pub fn import_csv_runs(
    src: &Path,
    opts: &CsvRunsOptions,
    output: Output,
    progress: &dyn Progress,
) -> Result<Manifest> {
    let (runs, mut skipped) = discover(src, opts)?;
    let classes: Vec<String> = {
        let mut c: Vec<String> = runs.iter().map(|r| r.class.clone()).collect();
        c.dedup();
        c
    };
    let window = runs_at_once(&runs)?;
    let shards_dir = create_shards_dir(&output)?;
    let mut writers = Vec::with_capacity(LAYOUTS.len());
    for layout in &LAYOUTS {
        let path = shards_dir.join(format!("{}.parquet", layout.kind));
        writers.push(ShardWriter::create(&path, &layout.table())?);
    }
    let encoders: Vec<Arc<ShardEncoder>> = writers.iter().map(ShardWriter::encoder).collect();
    let mut summaries = Vec::with_capacity(runs.len());
    progress.start(2 * runs.len() as u64, "parsing CSV files");
    for_each_ordered(
        &runs,
        window,
        |run| read_run(src, run, &encoders, progress),
        |read| {
            let (summary, encoded) = read?;
            for (writer, rec) in writers.iter_mut().zip(encoded) {
                writer.write_encoded(rec)?;
            }
            summaries.push(summary);
            Ok::<(), Error>(())
        },
    )?;
    progress.finish();
    let sensors = sensor_specs(&runs, &summaries)?;
    let shards = LAYOUTS
        .iter()
        .zip(finish_all(writers)?)
        .map(|(layout, written)| shard_info(shard_path(layout.kind), layout.kind, written))
        .collect();
    let mut assembly = Assembly::new(sensors, Vec::new());
    for (run, summary) in runs.iter().zip(summaries) {
        let id = run.id();
        let (start, end) = assembly.add_recording_spans(&id, summary.sources, summary.spans);
        assembly.label(&id, start, end, &run.class);
    }
    skipped.sort_by(|a, b| a.path.cmp(&b.path));
    let import = ImportInfo::new(IMPORTER.name, skipped, Vec::new());
    let mut manifest = assembly
        .finish(&opts.name, &opts.version, classes, import)
        .manifest;
    manifest.shards = shards;
    publish_dataset(output, manifest)
}

/// How many runs to hold at once: two per thread, fewer when the memory budget holds
/// fewer of the largest run ([`super::at_once`]). The bytes written are the same
/// whatever the count.
fn runs_at_once(runs: &[Run]) -> Result<usize> {
    let sizes = || {
        runs.iter().map(|run| {
            let mut len = 0;
            for path in &run.files {
                len += std::fs::metadata(path)
                    .map_err(|e| Error::io(path, e))?
                    .len();
            }
            Ok((len, run.files[0].as_path()))
        })
    };
    let wanted = 2 * rayon::current_num_threads();
    super::at_once(wanted, sizes, BYTES_PER_CSV_BYTE, "converting the run of")
}

/// Reads, hashes and parses both files of `run` and encodes each as the run's row groups
/// of its sensor's shard (`encoders`, in [`LAYOUTS`] order).
fn read_run(
    src: &Path,
    run: &Run,
    encoders: &[Arc<ShardEncoder>],
    progress: &dyn Progress,
) -> Result<(RunSummary, Vec<EncodedRecording>)> {
    let id = run.id();
    let mut summary = RunSummary {
        sources: Vec::with_capacity(LAYOUTS.len()),
        spans: BTreeMap::new(),
        rates: [0.0; 2],
    };
    let mut encoded = Vec::with_capacity(LAYOUTS.len());
    for (l, (layout, path)) in LAYOUTS.iter().zip(&run.files).enumerate() {
        let (cols, sha256) = parse_file(layout, path)?;
        progress.inc(1);
        summary.sources.push(SourceFile {
            path: relative_path(src, path),
            sha256,
        });
        summary.rates[l] = inferred_rate_hz(&cols.t_ns);
        summary.spans.insert(
            layout.kind,
            SensorSpan {
                samples: cols.t_ns.len() as u64,
                first_ns: cols.t_ns[0],
                last_ns: cols.t_ns[cols.t_ns.len() - 1],
            },
        );
        let mut table = layout.table();
        table.append_rows(&id, cols.t_ns);
        table.channels = cols.channels;
        encoded.push(encoders[l].encode(&table, &table.recordings[0])?);
    }
    Ok((summary, encoded))
}

thread_local! {
    /// The bytes of the file a thread parses, kept between files so their pages are
    /// reused rather than faulted in anew.
    static FILE_BYTES: RefCell<Vec<u8>> = const { RefCell::new(Vec::new()) };
}

/// Files larger than this do not keep their buffer for the next file.
const KEPT_BUFFER_BYTES: usize = 64 << 20;

/// Reads and parses the file of `layout` at `path`, with its SHA-256; a file of one
/// sample is an error (no rate to infer).
fn parse_file(layout: &FileLayout, path: &Path) -> Result<(NumericColumns, String)> {
    FILE_BYTES.with_borrow_mut(|bytes| {
        bytes.clear();
        std::fs::File::open(path)
            .and_then(|mut f| f.read_to_end(bytes))
            .map_err(|e| Error::io(path, e))?;
        let names: Vec<&str> = layout.channels.iter().map(|c| c.0).collect();
        let parsed = parse_numeric_csv(path, bytes, "time", &names).and_then(|cols| {
            if cols.t_ns.len() < 2 {
                return Err(Error::invalid(
                    path,
                    "only one sample: cannot infer a sampling rate",
                ));
            }
            Ok((cols, sha256_hex(bytes)))
        });
        if bytes.capacity() > KEPT_BUFFER_BYTES {
            *bytes = Vec::new();
        }
        parsed
    })
}

/// The sensors of the layouts: channels with units, and a nominal rate per sensor that
/// every one of its files must agree with.
fn sensor_specs(runs: &[Run], summaries: &[RunSummary]) -> Result<Vec<SensorSpec>> {
    let mut sensors = Vec::with_capacity(LAYOUTS.len());
    for (l, layout) in LAYOUTS.iter().enumerate() {
        let rates: Vec<(f64, &Path)> = summaries
            .iter()
            .zip(runs)
            .map(|(s, run)| (s.rates[l], run.files[l].as_path()))
            .collect();
        let nominal = consensus_rate_hz(&rates, &runs[0].files[l], layout.prefix)?;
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
        let found = class_runs(src, &class, &dir, opts.skip_incomplete, &mut skipped)?;
        if found.is_empty() && opts.skip_incomplete {
            skipped.push(Skipped {
                path: format!("{class}/"),
                reason: "no complete run (--skip-incomplete): class skipped".into(),
            });
        } else if found.is_empty() {
            return Err(Error::invalid(
                &dir,
                "class folder has no complete runs (expected imu_<run>.csv and pro_<run>.csv; \
                 --exclude-class leaves it out)",
            ));
        }
        runs.extend(found);
    }
    if runs.is_empty() {
        return Err(Error::invalid(src, "no complete run in any class folder"));
    }
    runs.sort_by_key(Run::id);
    Ok((runs, skipped))
}

/// The complete runs of class folder `dir`; other files, and with `skip_incomplete` runs
/// missing a partner file, go to `skipped` (without it, such a run is an error).
fn class_runs(
    src: &Path,
    class: &str,
    dir: &Path,
    skip_incomplete: bool,
    skipped: &mut Vec<Skipped>,
) -> Result<Vec<Run>> {
    let mut by_run: BTreeMap<String, [Option<PathBuf>; 2]> = BTreeMap::new();
    for (name, path) in sorted_entries(dir)? {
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
    let mut runs = Vec::new();
    for (name, files) in by_run {
        match files {
            [Some(imu), Some(pro)] => runs.push(Run {
                class: class.to_string(),
                name,
                files: [imu, pro],
            }),
            [present, missing] => {
                let (present, missing) = match (present, missing) {
                    (Some(p), _) => (p, 1),
                    (None, p) => (p.expect("a run has at least one file"), 0),
                };
                let partner = format!("{}_{name}.csv", LAYOUTS[missing].prefix);
                if !skip_incomplete {
                    return Err(Error::invalid(
                        &present,
                        format!("run {name:?} has no partner file {partner} (use --skip-incomplete to convert the rest)"),
                    ));
                }
                skipped.push(Skipped {
                    path: relative_path(src, &present),
                    reason: format!("incomplete run: no partner file {partner}"),
                });
            }
        }
    }
    Ok(runs)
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
