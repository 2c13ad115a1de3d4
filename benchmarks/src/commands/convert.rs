//! `terrabench convert`: source recordings → dataset folder (format v2), atomically. The
//! importer comes from `--format` (or its detection, `auto`) out of the registry
//! ([`terrabench_dataset::importers::IMPORTERS`]); flags it does not take are refused by
//! the registry's one check; the streaming importers (bags, CSV runs) write a few
//! recordings at a time, the others build their tables in memory and write them at the
//! end.

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use anyhow::Result;
use serde::Serialize;
use terrabench_core::output::{Output, OutputKind};
use terrabench_dataset::exclusion;
use terrabench_dataset::importers::classes::ClassSelection;
use terrabench_dataset::importers::detect::detect;
use terrabench_dataset::importers::image_folder::Tiling;
use terrabench_dataset::importers::{check_flags, ImportOptions};
use terrabench_dataset::manifest::{ShardInfo, Skipped};

use crate::cli::ConvertArgs;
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
    terrabench_core::budget::reuse_freed_buffers();
    // Claim the output (lock; refuse an existing one, or one that is or holds an input)
    // before reading anything.
    let mut inputs: Vec<&Path> = vec![&args.src];
    inputs.extend(args.labels.as_deref());
    inputs.extend(args.topics.as_deref());
    let output = Output::begin(&args.out, OutputKind::Dataset, &inputs, args.force.is_set())?;
    let importer = match args.format.0 {
        Some(importer) => importer,
        None => detect(&args.src)?,
    };
    let opts = import_options(args)?;
    check_flags(importer, &opts)?;
    if !importer.streams && terrabench_core::budget::max_memory().is_some() {
        // The in-memory importers hold their input's values at once.
        terrabench_core::budget::check(
            &format!(
                "converting {} (this format is imported in memory)",
                args.src.display()
            ),
            tree_bytes(&args.src).saturating_mul(IN_MEMORY_BYTES_PER_INPUT_BYTE),
        )?;
    }
    let excluded = args
        .exclude_recording
        .iter()
        .map(|e| exclusion::parse_exclusion(e))
        .collect::<terrabench_dataset::Result<Vec<_>>>()?;
    let manifest = exclusion::import_excluding(
        importer,
        &args.src,
        &opts,
        &excluded,
        output,
        &Bars::default(),
    )?;
    warn_skipped(&manifest);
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
    // One write for the whole summary, not one per line (the shard index is long).
    let mut out = std::io::BufWriter::new(out);
    if args.json.is_set() {
        super::print_json(&mut out, &summary)?;
    } else {
        print_text(&mut out, &summary)?;
    }
    Ok(out.flush()?)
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

/// The importer's options from the command line: every flag as given (the registry
/// refuses those the importer does not take), `--tiles` and `--exclude` parsed.
fn import_options(args: &ConvertArgs) -> Result<ImportOptions> {
    let mut exclude = Vec::with_capacity(args.exclude.len());
    for e in &args.exclude {
        let (col, value) = e
            .split_once('=')
            .ok_or_else(|| anyhow::anyhow!("--exclude {e:?}: expected COLUMN=VALUE"))?;
        exclude.push((col.to_string(), value.to_string()));
    }
    Ok(ImportOptions {
        name: dataset_name(args),
        version: args.dataset_version.clone(),
        skip_incomplete: args.skip_incomplete,
        classes: ClassSelection {
            only: args.classes.clone(),
            exclude: args.exclude_class.clone(),
        },
        salvage: args.salvage,
        labels: args.labels.clone(),
        label: args.label.clone(),
        topics: args.topics.clone(),
        tiles: tiling(args)?,
        imu_rate_hz: args.imu_rate_hz,
        class_column: args.class_column.clone(),
        exclude,
        min_per_class: args.min_per_class,
    })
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
    use crate::printable::printable;
    for t in manifest.import.topics.iter().filter(|t| t.sensor.is_none()) {
        eprintln!(
            "warning: skipped topic {} ({}, {} messages): no sensor mapping",
            printable(&t.topic),
            printable(&t.schema),
            t.messages
        );
    }
    let import = &manifest.import;
    for (what, notes) in [("skipped", &import.skipped), ("clipped", &import.clipped)] {
        for s in notes {
            let (path, reason) = (printable(&s.path), printable(&s.reason));
            eprintln!("warning: {what} {path}: {reason}");
        }
    }
    for s in &import.salvaged {
        let (path, reason) = (printable(&s.path), printable(&s.reason));
        eprintln!("warning: salvaged {path}: {reason}");
    }
    for e in &manifest.import.excluded_recordings {
        eprintln!("note: excluded recording {}: {}", e.recording, e.why);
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
/// (those that do not stream): decoded values plus the tables built from them.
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
