//! What every robot-bag importer shares, whatever the container: finding the bags under a
//! source, the `--topics` mapping (which topic is which sensor, on which clock), the
//! labels sidecar, the per-sensor samples each message is decoded into, and their
//! assembly into sensor tables, recordings and the import report. The container readers
//! (`importers::mcap` for ROS 2 / MCAP, `importers::ros1` for ROS 1 bags) only turn their
//! files into messages and each message into samples.
//!
//! The import reads in four steps: `topics` (the `--topics` file and which topic becomes
//! which sensor), `labels` (the sidecar CSV or one class), `bag` and `samples` (each bag
//! decoded in parallel, message by message, into per-sensor samples), `tables` (the
//! samples of all bags as sensor tables, recordings and labels).

pub(crate) mod bag;
mod labels;
pub(crate) mod samples;
mod stream;
mod tables;
pub(crate) mod topics;

use std::path::{Path, PathBuf};

use rayon::prelude::*;

use super::detect::{find_files, sniff};
use super::registry::{ImportFlag, ImportOptions, Importer};
use super::{Imported, IMPORTERS};
use crate::error::{Error, Result};
use crate::manifest::{Manifest, Salvaged};
pub(crate) use bag::Bag;
use labels::read_labels;
use terrabench_core::output::Output;
use terrabench_core::progress::Progress;
pub(crate) use topics::{read_topics, TopicsFile};

/// Why reading a bag's container stopped: the container is unreadable (`C`, its reader's
/// typed error), or the visitor its messages went to refused one (`E`).
#[derive(Debug)]
pub(crate) enum Failure<C, E> {
    /// The container is unreadable.
    Container(C),
    /// The visitor refused a message.
    Visit(E),
}

impl<C, E> From<C> for Failure<C, E> {
    fn from(e: C) -> Self {
        Failure::Container(e)
    }
}

impl<C: std::fmt::Display, E: std::fmt::Display> std::fmt::Display for Failure<C, E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::Container(e) => write!(f, "{e}"),
            Failure::Visit(e) => write!(f, "{e}"),
        }
    }
}

/// Where labels come from.
#[derive(Debug, Clone)]
pub enum Labels {
    /// A sidecar CSV `bag,start_s,end_s,terrain`.
    Csv(PathBuf),
    /// One class for the whole of every bag.
    Whole(String),
    /// No labels: every span unlabelled.
    None,
}

/// The flags every bag importer takes: labels (a CSV or one class), `--topics` and
/// `--salvage` (keep what verifies of a damaged file).
pub(crate) const BAG_FLAGS: [ImportFlag; 4] = [
    ImportFlag::Labels,
    ImportFlag::Label,
    ImportFlag::Topics,
    ImportFlag::Salvage,
];

/// Options shared by the bag importers (`mcap`, `ros1-bag`).
#[derive(Debug, Clone)]
pub struct BagOptions {
    /// Dataset name.
    pub name: String,
    /// Dataset version.
    pub version: String,
    /// Topic overrides (`--topics topics.toml`).
    pub topics: Option<PathBuf>,
    /// Labels.
    pub labels: Labels,
}

impl From<&ImportOptions> for BagOptions {
    /// The bag options of a `convert` request: a labels CSV, else one class, else none.
    fn from(opts: &ImportOptions) -> BagOptions {
        let labels = match (&opts.labels, &opts.label) {
            (Some(path), _) => Labels::Csv(path.clone()),
            (None, Some(class)) => Labels::Whole(class.clone()),
            (None, None) => Labels::None,
        };
        BagOptions {
            name: opts.name.clone(),
            version: opts.version.clone(),
            topics: opts.topics.clone(),
            labels,
        }
    }
}

/// Reads one bag file: (path relative to the source, path, `--topics` overrides) → bag.
pub(crate) type DecodeBag = dyn Fn(&str, &Path, Option<&TopicsFile>) -> Result<Bag> + Sync;

/// One container format: its importer (name, and the extension of its files in its
/// magic), and how one file becomes a [`Bag`].
pub(crate) struct BagFormat<'a> {
    /// The importer (`mcap`, `ros1-bag`).
    pub importer: &'static Importer,
    /// Reads one file.
    pub decode: &'a DecodeBag,
}

/// Options of an importer of bags that may be damaged (`mcap`, `ros1-bag`).
#[derive(Debug, Clone)]
pub struct SalvageOptions {
    /// Options every bag importer shares.
    pub bag: BagOptions,
    /// Import what verifies of a damaged bag (a cut ROS 1 bag's complete messages, an
    /// MCAP file's chunks that pass their CRC; warned and recorded in the manifest)
    /// instead of refusing it.
    pub salvage: bool,
}

impl From<&ImportOptions> for SalvageOptions {
    fn from(opts: &ImportOptions) -> SalvageOptions {
        SalvageOptions {
            bag: BagOptions::from(opts),
            salvage: opts.salvage,
        }
    }
}

impl From<BagOptions> for SalvageOptions {
    /// Strict options: a damaged bag is refused.
    fn from(bag: BagOptions) -> SalvageOptions {
        SalvageOptions {
            bag,
            salvage: false,
        }
    }
}

/// Largest uncompressed chunk a bag importer accepts (rosbag writes 768 KiB chunks by
/// default, MCAP writers a few MiB).
pub(crate) const MAX_CHUNK_BYTES: u64 = 1 << 30;

/// The bytes `reader` decompresses, at most `size + 1` (so a chunk that holds more than it
/// declares is caught by its caller's size check) and never allocated beyond 16 MiB ahead
/// of what is read; with `partial`, what decompressed before an error.
pub(crate) fn inflate(
    reader: &mut dyn std::io::Read,
    size: u64,
    partial: bool,
) -> std::result::Result<Vec<u8>, String> {
    use std::io::Read;
    let mut out = Vec::with_capacity(size.min(16 << 20) as usize);
    match reader.take(size + 1).read_to_end(&mut out) {
        Ok(_) => Ok(out),
        Err(_) if partial => Ok(out),
        Err(e) => Err(e.to_string()),
    }
}

/// A bag importer's reader of one file, told whether to salvage a damaged one.
pub(crate) type SalvagingDecode = fn(&str, &Path, Option<&TopicsFile>, bool) -> Result<Bag>;

/// Runs `f` with the container format of `importer`, whose files `decode` reads,
/// salvaging damaged files when `salvage` (`--salvage`).
pub(crate) fn with_salvage<T>(
    importer: &'static Importer,
    decode: SalvagingDecode,
    salvage: bool,
    f: impl FnOnce(&BagFormat) -> T,
) -> T {
    let decode = move |rel: &str, path: &Path, overrides: Option<&TopicsFile>| {
        decode(rel, path, overrides, salvage)
    };
    f(&BagFormat {
        importer,
        decode: &decode,
    })
}

impl BagFormat<'_> {
    /// The extension of the format's files, without the dot.
    fn extension(&self) -> &'static str {
        self.importer.magic.as_ref().map_or("", |m| m.extension)
    }
}

/// Imports one bag or a folder of bags (searched recursively) of `format`.
pub(crate) fn import_bags(
    src: &Path,
    opts: &BagOptions,
    format: &BagFormat,
    progress: &dyn Progress,
) -> Result<Imported> {
    let Plan {
        bags,
        overrides,
        labels,
    } = plan(src, opts, format)?;
    progress.start(bags.len() as u64, "decoding bags");
    let decoded: Vec<Result<Bag>> = bags
        .par_iter()
        .map(|(rel, path)| {
            let bag = (format.decode)(rel, path, overrides.as_ref().map(|o| &o.1));
            progress.inc(1);
            bag
        })
        .collect();
    progress.finish();
    let mut decoded: Vec<Bag> = decoded.into_iter().collect::<Result<_>>()?;
    if let Some((path, file)) = &overrides {
        bag::check_topics_used(file, path, &decoded)?;
    }
    let salvaged: Vec<Salvaged> = decoded
        .iter_mut()
        .filter_map(|b| b.salvaged.take())
        .collect();
    let mut imported = tables::assemble(src, opts, format.importer.name, decoded, labels)?;
    imported.manifest.import.salvaged = salvaged;
    Ok(imported)
}

/// Imports like [`import_bags`], but streams: one bag (one recording) is decoded at a
/// time, in recording id order, and its rows are written to the shards in `output`'s
/// staging folder before the next is read (`stream`); the dataset is then published.
/// Peak memory follows the largest bag (times the decoding threads), not the archive,
/// and the files are byte-identical to [`import_bags`] + [`crate::write_dataset_into`].
pub(crate) fn import_bags_into(
    src: &Path,
    opts: &BagOptions,
    format: &BagFormat,
    output: Output,
    progress: &dyn Progress,
) -> Result<Manifest> {
    let Plan {
        bags,
        overrides,
        labels,
    } = plan(src, opts, format)?;
    stream::stream_bags(
        src,
        opts,
        format,
        &bags,
        overrides.as_ref(),
        &labels,
        output,
        progress,
    )
}

/// What an import reads before decoding any bag: the bags sorted by recording id, the
/// `--topics` overrides (with their file), and the labels.
struct Plan<'o> {
    bags: Vec<(String, PathBuf)>,
    overrides: Option<(&'o PathBuf, TopicsFile)>,
    labels: labels::BagLabels,
}

/// Finds the bags of `format` under `src`, reads the `--topics` file and the labels, and
/// sorts the bags by recording id (refusing two with the same id).
fn plan<'o>(src: &Path, opts: &'o BagOptions, format: &BagFormat) -> Result<Plan<'o>> {
    let mut bags = discover(src, format.extension())?;
    let overrides = match &opts.topics {
        Some(path) => Some((path, read_topics(path)?)),
        None => None,
    };
    let labels = read_labels(&opts.labels, &bags)?;
    sort_by_recording(src, &mut bags)?;
    Ok(Plan {
        bags,
        overrides,
        labels,
    })
}

/// Sorts the bags (relative path, path) by recording id, refusing two bags with the same
/// id: each bag is one recording, its id from its path ([`recording_id`]), so the order
/// and the duplicates are known before anything is decoded.
fn sort_by_recording(src: &Path, bags: &mut [(String, PathBuf)]) -> Result<()> {
    bags.sort_by_cached_key(|(rel, _)| recording_id(rel));
    for w in bags.windows(2) {
        let id = recording_id(&w[0].0);
        if id == recording_id(&w[1].0) {
            return Err(Error::invalid(
                src,
                format!("two bags give the recording id {id:?}"),
            ));
        }
    }
    Ok(())
}

/// Files `*.<extension>` under `src` as (path relative to `src`, or the file name, and
/// full path), sorted. A folder without any is an error that names the bag files of the
/// other format when it holds some.
fn discover(src: &Path, extension: &str) -> Result<Vec<(String, PathBuf)>> {
    let meta = std::fs::metadata(src).map_err(|e| Error::io(src, e))?;
    if meta.is_file() {
        let name = src
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        return Ok(vec![(name, src.to_path_buf())]);
    }
    let found = find_files(src, &[extension])?;
    if found.is_empty() {
        let detected: Vec<&str> = IMPORTERS
            .iter()
            .filter_map(|i| i.magic.as_ref().map(|m| m.extension))
            .collect();
        let others = find_files(src, &detected)?;
        let hint = match others.first() {
            Some((rel, path)) => match sniff(path) {
                Ok(kind) => format!(" ({rel} {}: {})", kind.describe(), kind.hint()),
                Err(_) => String::new(),
            },
            None => String::new(),
        };
        return Err(Error::invalid(
            src,
            format!("no .{extension} files found{hint}"),
        ));
    }
    Ok(found)
}

/// The bag file at `path` mapped into memory, refused (naming what it is instead) unless
/// its first bytes are `importer`'s magic; `what` names the format in that refusal
/// ("an MCAP file").
pub(crate) fn map_bag(path: &Path, importer: &Importer, what: &str) -> Result<memmap2::Mmap> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    // SAFETY: the file is opened read-only and not modified while mapped; a concurrent
    // writer could only make us read garbage, which the container readers reject.
    let map = unsafe { memmap2::Mmap::map(&file) }.map_err(|e| Error::io(path, e))?;
    let kind = super::detect::kind_of(&map[..map.len().min(16)]);
    if !kind.is(importer.name) {
        return Err(Error::invalid(
            path,
            format!("not {what}: the file {} ({})", kind.describe(), kind.hint()),
        ));
    }
    // Every page is read (hashed, then decoded): mapped in one call rather than faulted
    // in 64 KiB at a time. Only a hint; a kernel without it (before 5.14) faults as usual.
    #[cfg(target_os = "linux")]
    let _ = map.advise(memmap2::Advice::PopulateRead);
    Ok(map)
}

/// Recording id of a bag: its relative path without the extension; `name/name` →
/// `name` (a rosbag2 folder).
pub(crate) fn recording_id(rel: &str) -> String {
    let stem = rel
        .rsplit_once('.')
        .filter(|(_, ext)| !ext.contains('/'))
        .map_or(rel, |(stem, _)| stem);
    match stem.rsplit_once('/') {
        Some((dir, file)) if dir.rsplit('/').next() == Some(file) => dir.to_string(),
        _ => stem.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::recording_id;

    #[test]
    fn recording_ids_drop_the_extension_and_a_repeated_folder() {
        assert_eq!(recording_id("run_1.mcap"), "run_1");
        assert_eq!(recording_id("grass/run_1.bag"), "grass/run_1");
        assert_eq!(recording_id("run_1/run_1.mcap"), "run_1");
        assert_eq!(recording_id("a.b/run"), "a.b/run");
    }
}
