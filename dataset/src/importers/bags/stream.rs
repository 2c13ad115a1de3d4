//! Streaming conversion of bags: one bag (one recording) decoded at a time, in recording
//! id order, its rows appended to per-sensor shard writers in the output's staging folder
//! and then dropped, so peak memory follows the largest bag, not the archive. What spans
//! recordings is kept as a small summary per bag (each sensor's inferred rate and span,
//! the topics) and checked at the end exactly as the in-memory import checks it
//! ([`super::import_bags`]): the same channels in every bag, one nominal rate agreed by
//! all of them, labels clipped to each bag's span, every `--topics` topic used.
//!
//! The shard bytes equal the in-memory import's: [`ShardWriter`] gives each recording its
//! own row groups whatever the batches it is fed, and the column set is the one the whole
//! archive gives. That set depends on every bag (an Imu keeps its orientation, a spectrum
//! its references, only when every message of every bag had them), so the writers start
//! with the columns the bags seen so far allow; a later bag that lacks them starts the
//! conversion again with fewer columns (at most once per sensor with optional values).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::bag::{check_topics_used, Bag};
use super::labels::{BagLabels, LabelReport};
use super::samples::Samples;
use super::tables::{
    append_samples, check_channels, finish, label_bag, layout, source_of, LayoutFlags,
};
use super::{BagFormat, BagOptions, TopicsFile};
use crate::assembly::Assembly;
use crate::error::{Error, Result};
use crate::importers::at_once;
use crate::manifest::{Manifest, Salvaged, SensorKind, SensorSpan, SensorSpec};
use crate::rates::{consensus_rate_hz, inferred_rate_hz};
use crate::shards::{finish_all, for_each_ordered, SensorTable, ShardWriter};
use crate::store::{create_shards_dir, publish_dataset, shard_info, shard_path};
use terrabench_core::output::Output;
use terrabench_core::progress::Progress;

/// One sensor being written: its layout (from the first bag that has it) and its writer.
struct SensorStream {
    /// The first bag's samples, emptied of values: the channels every bag must have.
    first: Samples,
    /// Spec at rate 0 (the rate is agreed at the end).
    spec: SensorSpec,
    /// An empty table with the shard's columns.
    template: SensorTable,
    /// Scalar values per decoded sample.
    decoded: usize,
    /// Writer of `shards/<kind>.parquet` in the staging folder.
    writer: ShardWriter,
    /// Inferred rate and path of every bag with two samples or more.
    rates: Vec<(f64, PathBuf)>,
    /// Path of the first bag with this sensor.
    first_path: PathBuf,
}

/// Why a pass stopped before its end.
enum Stop {
    /// A bag lacks optional values the writers store: start again with the flags as
    /// they are now.
    Fewer,
    /// A real error.
    Failed(Error),
}

impl From<Error> for Stop {
    fn from(e: Error) -> Self {
        Stop::Failed(e)
    }
}

/// Imports the bags `bags` (relative path, path; the source's, already sorted by
/// recording id and unique) into `output`, one bag at a time (as many at once as rayon
/// has threads and the memory budget allows), and publishes the dataset.
#[allow(clippy::too_many_arguments)]
pub(super) fn stream_bags(
    src: &Path,
    opts: &BagOptions,
    format: &BagFormat,
    bags: &[(String, PathBuf)],
    overrides: Option<&(&PathBuf, TopicsFile)>,
    labels: &BagLabels,
    output: Output,
    progress: &dyn Progress,
) -> Result<Manifest> {
    let shards_dir = create_shards_dir(&output)?;
    let stage = output.stage().to_path_buf();
    let mut flags: BTreeMap<SensorKind, LayoutFlags> = BTreeMap::new();
    loop {
        match pass(src, format, bags, overrides, &stage, &mut flags, progress) {
            Ok((streams, done)) => {
                progress.finish();
                let (mut done, spans): (Vec<Bag>, Vec<_>) = done.into_iter().unzip();
                if let Some((path, file)) = overrides {
                    check_topics_used(file, path, &done)?;
                }
                let salvaged: Vec<Salvaged> =
                    done.iter_mut().filter_map(|b| b.salvaged.take()).collect();
                let mut manifest =
                    assemble(opts, format.importer.name, streams, &done, spans, labels)?;
                manifest.import.salvaged = salvaged;
                return publish_dataset(output, manifest);
            }
            Err(Stop::Fewer) => {
                progress.finish();
                // Start again: the staging folder's shards are rewritten from scratch.
                std::fs::remove_dir_all(&shards_dir).map_err(|e| Error::io(&shards_dir, e))?;
                std::fs::create_dir(&shards_dir).map_err(|e| Error::io(&shards_dir, e))?;
            }
            Err(Stop::Failed(e)) => return Err(e),
        }
    }
}

/// Resident memory of one bag being decoded, per byte of the bag file: its samples and
/// the decoder's buffers. Measured on the synthetic default's bags (5.4 MB the largest):
/// each bag decoded at once adds about 2 bytes per byte (`convert` peaks at 36.5 MB with
/// one thread, 47.0 MB with two); 3 leaves a margin for bags of other layouts.
const DECODED_BYTES_PER_BAG_BYTE: u64 = 3;

/// How many bags to hold at once: one per rayon thread decoding and the one being
/// written, fewer when the memory budget holds fewer of the largest bag
/// ([`crate::importers::at_once`]). The bytes written are the same whatever the count.
fn bags_at_once(bags: &[(String, PathBuf)]) -> Result<usize> {
    let sizes = || {
        bags.iter().map(|(_, path)| {
            let len = std::fs::metadata(path)
                .map_err(|e| Error::io(path, e))?
                .len();
            Ok((len, path.as_path()))
        })
    };
    at_once(
        rayon::current_num_threads() + 1,
        sizes,
        DECODED_BYTES_PER_BAG_BYTE,
        "decoding",
    )
}

/// A decoded bag with its samples dropped, and the span of each of its sensors.
type Done = (Bag, BTreeMap<SensorKind, SensorSpan>);

/// Every optional value kept: the layout of a sensor no bag has narrowed yet.
const ALL: LayoutFlags = LayoutFlags {
    orientation: true,
    references: true,
};

/// One pass over the bags with the optional values of `flags` (all kept for a sensor
/// not in it): every bag decoded on rayon's threads while the calling thread checks and
/// writes the bags before it ([`write_bag`]), in recording id order.
fn pass(
    src: &Path,
    format: &BagFormat,
    bags: &[(String, PathBuf)],
    overrides: Option<&(&PathBuf, TopicsFile)>,
    stage: &Path,
    flags: &mut BTreeMap<SensorKind, LayoutFlags>,
    progress: &dyn Progress,
) -> std::result::Result<(BTreeMap<SensorKind, SensorStream>, Vec<Done>), Stop> {
    let mut streams: BTreeMap<SensorKind, SensorStream> = BTreeMap::new();
    let mut done = Vec::with_capacity(bags.len());
    let at_once = bags_at_once(bags)?;
    progress.start(bags.len() as u64, "decoding bags");
    for_each_ordered(
        bags,
        at_once,
        |(rel, path)| {
            let bag = (format.decode)(rel, path, overrides.map(|o| &o.1));
            progress.inc(1);
            bag
        },
        |bag| {
            done.push(write_bag(src, bag?, stage, flags, &mut streams)?);
            Ok::<(), Stop>(())
        },
    )?;
    Ok((streams, done))
}

/// Checks one decoded bag against the bags before it and appends its rows to the
/// sensors' shards. A bag without optional values that no writer stores yet only
/// narrows `flags`; one without values a writer already stores narrows them and stops
/// the pass ([`Stop::Fewer`]) before any of its rows is written.
fn write_bag(
    src: &Path,
    mut bag: Bag,
    stage: &Path,
    flags: &mut BTreeMap<SensorKind, LayoutFlags>,
    streams: &mut BTreeMap<SensorKind, SensorStream>,
) -> std::result::Result<Done, Stop> {
    let path = src.join(&bag.rel);
    let mut again = false;
    for (kind, s) in &bag.sensors {
        let now = *flags.get(kind).unwrap_or(&ALL);
        if now.with(*kind, s) != now {
            flags.insert(*kind, now.with(*kind, s));
            again |= streams.contains_key(kind);
        }
    }
    if again {
        return Err(Stop::Fewer);
    }
    // Channels against the first bag's, before any row of this bag is written.
    for kind in bag.sensors.keys() {
        if let Some(stream) = streams.get(kind) {
            check_channels(src, &bag, *kind, &stream.first)?;
        }
    }
    let mut spans = BTreeMap::new();
    for (kind, s) in &bag.sensors {
        let stream = match streams.entry(*kind) {
            std::collections::btree_map::Entry::Occupied(e) => e.into_mut(),
            std::collections::btree_map::Entry::Vacant(e) => {
                let flags = *flags.get(kind).unwrap_or(&ALL);
                e.insert(SensorStream::new(*kind, s, flags, stage, &path)?)
            }
        };
        stream.append(&bag.id, s, &path)?;
        if let (Some(&first_ns), Some(&last_ns)) = (s.t_ns.first(), s.t_ns.last()) {
            let samples = s.t_ns.len() as u64;
            spans.insert(
                *kind,
                SensorSpan {
                    samples,
                    first_ns,
                    last_ns,
                },
            );
        }
    }
    // Only the summary stays.
    bag.sensors.clear();
    Ok((bag, spans))
}

impl SensorStream {
    /// The stream of sensor `kind`, laid out after its first bag's samples `s` (at
    /// `path`) and `flags`, writing `stage/`[`shard_path`].
    fn new(
        kind: SensorKind,
        s: &Samples,
        flags: LayoutFlags,
        stage: &Path,
        path: &Path,
    ) -> Result<SensorStream> {
        let (spec, template, decoded) = layout(kind, s, flags, 0.0);
        let writer = ShardWriter::create(&stage.join(shard_path(kind)), &template)?;
        Ok(SensorStream {
            first: Samples {
                channels: s.channels.clone(),
                list_width: s.list_width,
                wavelengths: s.wavelengths.clone(),
                ..Samples::default()
            },
            spec,
            template,
            decoded,
            writer,
            rates: Vec::new(),
            first_path: path.to_path_buf(),
        })
    }

    /// Writes the samples `s` of recording `id` (the bag at `path`) and keeps its rate.
    fn append(&mut self, id: &str, s: &Samples, path: &Path) -> Result<()> {
        let mut table = self.template.clone();
        append_samples(&mut table, id, s, self.decoded);
        self.writer.append(&table)?;
        if s.t_ns.len() >= 2 {
            self.rates
                .push((inferred_rate_hz(&s.t_ns), path.to_path_buf()));
        }
        Ok(())
    }
}

/// The manifest of the written shards and the bags' summaries: one nominal rate per
/// sensor agreed by every bag, one recording per bag with its labels.
fn assemble(
    opts: &BagOptions,
    format: &str,
    streams: BTreeMap<SensorKind, SensorStream>,
    bags: &[Bag],
    spans: Vec<BTreeMap<SensorKind, SensorSpan>>,
    labels: &BagLabels,
) -> Result<Manifest> {
    let mut sensors = Vec::with_capacity(streams.len());
    let mut writers = Vec::with_capacity(streams.len());
    for (kind, stream) in streams {
        let rates: Vec<(f64, &Path)> = stream
            .rates
            .iter()
            .map(|(r, p)| (*r, p.as_path()))
            .collect();
        let mut spec = stream.spec;
        spec.nominal_rate_hz = consensus_rate_hz(&rates, &stream.first_path, kind.name())?;
        sensors.push(spec);
        writers.push(stream.writer);
    }
    let shards = sensors
        .iter()
        .zip(finish_all(writers)?)
        .map(|(spec, written)| shard_info(shard_path(spec.kind), spec.kind, written))
        .collect();
    let mut assembly = Assembly::new(sensors, Vec::new());
    let mut report = LabelReport::default();
    for (b, spans) in bags.iter().zip(spans) {
        let span = assembly.add_recording_spans(&b.id, vec![source_of(b)], spans);
        label_bag(&mut assembly, opts, labels, b, span, &mut report);
    }
    let mut manifest = finish(assembly, opts, format, bags, report).manifest;
    manifest.shards = shards;
    Ok(manifest)
}
