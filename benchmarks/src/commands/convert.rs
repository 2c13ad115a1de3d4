//! `terrabench convert`: source recordings → dataset folder (format v2), atomically. Bags
//! (`--format mcap`, `ros1-bag`) are streamed into the shards one recording at a time;
//! the other importers build their tables in memory and write them at the end.

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use anyhow::Result;
use serde::Serialize;
use terrabench_core::output::{Output, OutputKind};
use terrabench_dataset::importers::classes::ClassSelection;
use terrabench_dataset::importers::detect::{detect_bag_format, FileKind};
use terrabench_dataset::importers::{
    import_csv_runs, import_mcap_into, import_ros1_into, BagOptions, CsvRunsOptions, Labels,
    Ros1Options,
};
use terrabench_dataset::manifest::{Manifest, ShardInfo, Skipped};
use terrabench_dataset::write_dataset_into;

use terrabench_dataset::importers::image_folder::{
    import_image_folder, ImageFolderOptions, Layout, Tiling,
};
use terrabench_dataset::importers::per_sample::{
    import_per_sample, PerSampleOptions, PAPER_004_IMU_RATE_HZ,
};
use terrabench_dataset::importers::spectral_libs::{
    import_envi_sli, import_usgs_ascii, EnviSliOptions, UsgsOptions,
};

use crate::cli::{ConvertArgs, SourceFormat};
use crate::progress::Bars;

/// What `convert --json` prints.
#[derive(Debug, Serialize)]
struct Summary<'a> {
    out: String,
    name: &'a str,
    version: &'a str,
    content_hash: &'a str,
    classes: &'a [String],
    recordings: usize,
    shards: &'a [ShardInfo],
    skipped: &'a [Skipped],
    input_bytes: u64,
    elapsed_s: f64,
    throughput_mb_per_s: f64,
    /// Peak resident set size of the conversion (`VmHWM`; absent off Linux).
    #[serde(skip_serializing_if = "Option::is_none")]
    peak_rss_bytes: Option<u64>,
    /// The memory budget it ran under (`--max-memory`), if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    max_memory_bytes: Option<u64>,
}

/// Runs `convert`.
pub fn run(args: &ConvertArgs, out: &mut dyn Write) -> Result<()> {
    let started = Instant::now();
    // Claim the output (lock; refuse an existing one, or one that is or holds an input)
    // before reading anything.
    let mut inputs: Vec<&Path> = vec![&args.src];
    inputs.extend(args.labels.as_deref());
    inputs.extend(args.topics.as_deref());
    let output = Output::begin(&args.out, OutputKind::Dataset, &inputs, args.force.is_set())?;
    let format = resolve_format(args)?;
    let bag = matches!(format, SourceFormat::Mcap | SourceFormat::Ros1Bag);
    let bag_only = args.label.is_some() || args.topics.is_some();
    let takes_labels = bag || format == SourceFormat::PerSample;
    if (bag_only && !bag) || (args.labels.is_some() && !takes_labels) {
        anyhow::bail!(
            "--label and --topics apply to bags (--format mcap, ros1-bag) only, --labels to bags and per-sample"
        );
    }
    let by_folder = matches!(format, SourceFormat::CsvRuns | SourceFormat::ImageFolder);
    if (args.classes.is_some() || !args.exclude_class.is_empty()) && !by_folder {
        anyhow::bail!(
            "--classes and --exclude-class select class folders: --format csv-runs and \
             image-folder only"
        );
    }
    if args.salvage && format != SourceFormat::Ros1Bag {
        anyhow::bail!("--salvage applies to --format ros1-bag only");
    }
    if !bag && terrabench_core::budget::max_memory().is_some() {
        // Only the bag importers stream; the others hold their input's values at once.
        terrabench_core::budget::check(
            &format!(
                "converting {} (this format is imported in memory)",
                args.src.display()
            ),
            tree_bytes(&args.src).saturating_mul(IN_MEMORY_BYTES_PER_INPUT_BYTE),
        )?;
    }
    let manifest = import(args, format, &dataset_name(args), &Bars::default(), output)?;
    if bag {
        // The in-memory importers warn before writing (`import`).
        warn_skipped(&manifest);
    }
    let input_bytes = source_bytes(&args.src, &manifest);
    let elapsed_s = started.elapsed().as_secs_f64();
    let summary = Summary {
        out: args.out.display().to_string(),
        name: &manifest.name,
        version: &manifest.version,
        content_hash: &manifest.content_hash,
        classes: &manifest.classes,
        recordings: manifest.recordings.len(),
        shards: &manifest.shards,
        skipped: &manifest.import.skipped,
        input_bytes,
        elapsed_s,
        throughput_mb_per_s: input_bytes as f64 / 1e6 / elapsed_s,
        peak_rss_bytes: crate::provenance::peak_rss_bytes(),
        max_memory_bytes: terrabench_core::budget::max_memory(),
    };
    if args.json.is_set() {
        return super::print_json(out, &summary);
    }
    print_text(out, &summary)
}

/// `--name`, else the source folder's name.
fn dataset_name(args: &ConvertArgs) -> String {
    match &args.name {
        Some(n) => n.clone(),
        None => args
            .src
            .canonicalize()
            .ok()
            .and_then(|p| p.file_stem().map(|n| n.to_string_lossy().into_owned()))
            .unwrap_or_else(|| "dataset".into()),
    }
}

/// `--format`, with `auto` resolved by the magic bytes of the bag files.
fn resolve_format(args: &ConvertArgs) -> Result<SourceFormat> {
    if args.format != SourceFormat::Auto {
        return Ok(args.format);
    }
    Ok(match detect_bag_format(&args.src)? {
        Some(FileKind::Ros1Bag) => SourceFormat::Ros1Bag,
        Some(FileKind::Mcap) => SourceFormat::Mcap,
        _ => anyhow::bail!(
            "{}: holds no ROS 1 bag or MCAP file, so its format cannot be detected; pass --format \
             (csv-runs, usgs-ascii, envi-sli, image-folder, per-sample)",
            args.src.display()
        ),
    })
}

/// The shared options of the bag importers.
fn bag_options(args: &ConvertArgs, name: String, version: String) -> BagOptions {
    let labels = match (&args.labels, &args.label) {
        (Some(path), _) => Labels::Csv(path.clone()),
        (None, Some(class)) => Labels::Whole(class.clone()),
        (None, None) => Labels::None,
    };
    BagOptions {
        name,
        version,
        topics: args.topics.clone(),
        labels,
    }
}

/// Reads the source with the importer of `format` (`--format`, resolved) and writes the
/// dataset into `output`: bags streamed recording by recording, the other formats
/// imported in memory first.
fn import(
    args: &ConvertArgs,
    format: SourceFormat,
    name: &str,
    progress: &Bars,
    output: Output,
) -> Result<Manifest> {
    let (name, version) = (name.to_string(), args.dataset_version.clone());
    let classes = ClassSelection {
        only: args.classes.clone(),
        exclude: args.exclude_class.clone(),
    };
    let imported = match format {
        SourceFormat::Auto => unreachable!("resolved by resolve_format"),
        SourceFormat::CsvRuns => {
            let opts = CsvRunsOptions {
                name,
                version,
                skip_incomplete: args.skip_incomplete,
                classes,
            };
            import_csv_runs(&args.src, &opts, progress)?
        }
        SourceFormat::Mcap => {
            let opts = bag_options(args, name, version);
            return Ok(import_mcap_into(&args.src, &opts, output, progress)?);
        }
        SourceFormat::Ros1Bag => {
            let opts = Ros1Options {
                bag: bag_options(args, name, version),
                salvage: args.salvage,
            };
            return Ok(import_ros1_into(&args.src, &opts, output, progress)?);
        }
        SourceFormat::UsgsAscii => import_usgs_ascii(&args.src, &UsgsOptions::new(name, version))?,
        SourceFormat::EnviSli => import_envi_sli(&args.src, &envi_options(args, name)?)?,
        SourceFormat::ImageFolder => {
            let opts = ImageFolderOptions {
                name,
                version,
                tiles: tiling(args)?,
                layout: Layout::Auto,
                classes,
            };
            import_image_folder(&args.src, &opts, progress)?
        }
        SourceFormat::PerSample => {
            let opts = PerSampleOptions {
                name,
                version,
                labels: args.labels.clone(),
                imu_rate_hz: args.imu_rate_hz.unwrap_or(PAPER_004_IMU_RATE_HZ),
                imu_channels: None,
            };
            import_per_sample(&args.src, &opts, progress)?
        }
    };
    warn_skipped(&imported.manifest);
    Ok(write_dataset_into(
        output,
        imported.manifest,
        &imported.tables,
    )?)
}

fn envi_options(args: &ConvertArgs, name: String) -> Result<EnviSliOptions> {
    let mut opts = EnviSliOptions::new(
        name,
        args.dataset_version.clone(),
        args.class_column.clone(),
    );
    opts.min_per_class = args.min_per_class;
    for e in &args.exclude {
        let (col, value) = e
            .split_once('=')
            .ok_or_else(|| anyhow::anyhow!("--exclude {e:?}: expected COLUMN=VALUE"))?;
        opts.exclude.push((col.to_string(), value.to_string()));
    }
    Ok(opts)
}

/// `--tiles COLSxROWS`.
fn tiling(args: &ConvertArgs) -> Result<Option<Tiling>> {
    let Some(t) = &args.tiles else {
        return Ok(None);
    };
    let (cols, rows) = t
        .split_once('x')
        .and_then(|(c, r)| Some((c.parse().ok()?, r.parse().ok()?)))
        .filter(|&(c, r): &(u32, u32)| c > 0 && r > 0)
        .ok_or_else(|| anyhow::anyhow!("--tiles {t:?}: expected COLSxROWS, e.g. 4x3"))?;
    Ok(Some(Tiling::Grid { cols, rows }))
}

fn warn_skipped(manifest: &terrabench_dataset::Manifest) {
    for t in manifest.import.topics.iter().filter(|t| t.sensor.is_none()) {
        eprintln!(
            "warning: skipped topic {} ({}, {} messages): no sensor mapping",
            t.topic, t.schema, t.messages
        );
    }
    for s in &manifest.import.skipped {
        eprintln!("warning: skipped {}: {}", s.path, s.reason);
    }
    for s in &manifest.import.salvaged {
        eprintln!("warning: salvaged {}: {}", s.path, s.reason);
    }
}

fn print_text(out: &mut dyn Write, summary: &Summary) -> Result<()> {
    writeln!(
        out,
        "converted {} of {} ({}) into {}",
        super::count(summary.recordings, "recording"),
        super::count(summary.classes.len(), "class"),
        summary.classes.join(", "),
        summary.out
    )?;
    for shard in summary.shards {
        writeln!(
            out,
            "  {:<24} {:>9} rows {:>10} bytes",
            shard.path, shard.rows, shard.bytes
        )?;
    }
    if !summary.skipped.is_empty() {
        writeln!(
            out,
            "  skipped {} (listed in dataset.json)",
            super::count(summary.skipped.len(), "file")
        )?;
    }
    writeln!(
        out,
        "  content hash {}\n  {:.1} MB read in {:.3} s ({:.1} MB/s)",
        summary.content_hash,
        summary.input_bytes as f64 / 1e6,
        summary.elapsed_s,
        summary.throughput_mb_per_s
    )?;
    if let Some(rss) = summary.peak_rss_bytes {
        let budget = summary.max_memory_bytes.map_or(String::new(), |b| {
            format!(" (budget {:.1} MB)", b as f64 / 1e6)
        });
        writeln!(out, "  peak RSS {:.1} MB{budget}", rss as f64 / 1e6)?;
    }
    Ok(())
}

/// Total size of the converted source files, each file counted once (a spectral
/// library is the source of every one of its spectra).
fn source_bytes(src: &std::path::Path, manifest: &terrabench_dataset::Manifest) -> u64 {
    if src.is_file() {
        return std::fs::metadata(src).map_or(0, |m| m.len());
    }
    let paths = manifest.recordings.iter().flat_map(|r| &r.sources);
    distinct_bytes(src, paths.map(|f| f.path.as_str()))
}

/// Resident bytes per input byte budgeted for the importers that hold their whole input
/// (every format but the bags): decoded values plus the tables built from them.
const IN_MEMORY_BYTES_PER_INPUT_BYTE: u64 = 3;

/// Bytes of the file `path`, or of every file under the folder `path` (links not
/// followed; unreadable entries count 0: the importer reports them).
fn tree_bytes(path: &std::path::Path) -> u64 {
    let Ok(meta) = std::fs::symlink_metadata(path) else {
        return 0;
    };
    if !meta.is_dir() {
        return meta.len();
    }
    std::fs::read_dir(path).map_or(0, |entries| {
        entries
            .filter_map(|e| e.ok())
            .map(|e| tree_bytes(&e.path()))
            .sum()
    })
}

/// Summed sizes of the distinct files `paths` (relative to `src`); missing files count 0.
fn distinct_bytes<'p>(src: &std::path::Path, paths: impl Iterator<Item = &'p str>) -> u64 {
    let distinct: std::collections::BTreeSet<&str> = paths.collect();
    distinct
        .into_iter()
        .filter_map(|p| std::fs::metadata(src.join(p)).ok())
        .map(|m| m.len())
        .sum()
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_source_shared_by_many_recordings_is_counted_once() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("library.sli"), [0u8; 100]).unwrap();
        std::fs::write(dir.path().join("other.csv"), [0u8; 7]).unwrap();
        let paths = [
            "library.sli",
            "library.sli",
            "other.csv",
            "library.sli",
            "gone",
        ];
        assert_eq!(super::distinct_bytes(dir.path(), paths.into_iter()), 107);
    }
}
