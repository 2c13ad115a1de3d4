//! The decoded bags as one import: per sensor, a table of every bag's samples (channel
//! layout identical across bags, rate agreed by all of them), then one recording per bag
//! with its labels clipped to its span.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use super::bag::merge_topics;
use super::bag::Bag;
use super::labels::{fit, BagLabels, Fit, LabelReport};
use super::samples::Samples;
use super::{BagOptions, Labels};
use crate::assembly::{add_images, add_lists, extend_interleaved, Assembly};
use crate::error::{Error, Result};
use crate::importers::Imported;
use crate::manifest::{Channel, ImportInfo, SensorKind, SensorSpec, SourceFile};
use crate::rates::nominal_rate_hz;
use crate::shards::SensorTable;

/// Turns decoded bags (sorted by id) into the manifest and tables.
pub(super) fn assemble(
    src: &Path,
    opts: &BagOptions,
    format: &str,
    mut bags: Vec<Bag>,
    labels: BagLabels,
) -> Result<Imported> {
    let kinds: BTreeSet<SensorKind> = bags
        .iter()
        .flat_map(|b| b.sensors.keys().copied())
        .collect();
    let mut sensors = Vec::new();
    let mut tables = Vec::new();
    for kind in kinds {
        let (spec, mut table, decoded) = sensor_layout(src, kind, &bags)?;
        fill_table(&mut table, kind, decoded, &mut bags);
        sensors.push(spec);
        tables.push(table);
    }
    let mut assembly = Assembly::new(sensors, tables);
    let mut report = LabelReport::default();
    for b in &bags {
        let span = assembly.add_recording(&b.id, vec![source_of(b)]);
        label_bag(&mut assembly, opts, &labels, b, span, &mut report);
    }
    Ok(finish(assembly, opts, format, &bags, report))
}

/// The source file entry of bag `b`.
pub(super) fn source_of(b: &Bag) -> SourceFile {
    SourceFile {
        path: b.rel.clone(),
        sha256: b.sha256.clone(),
    }
}

/// Adds the sidecar's labels of bag `b` (whose recording spans `span`), clipped to the
/// span; `report` notes every label dropped or clipped.
pub(super) fn label_bag(
    assembly: &mut Assembly,
    opts: &BagOptions,
    labels: &BagLabels,
    b: &Bag,
    span: (i64, i64),
    report: &mut LabelReport,
) {
    let file = match &opts.labels {
        Labels::Csv(path) => Some(path.as_path()),
        Labels::Whole(_) | Labels::None => None,
    };
    for l in labels.get(&b.rel).into_iter().flatten() {
        let fits = fit(b.base_ns, span, (l.start, l.end));
        match fits {
            Fit::Inside(lo, hi) | Fit::Clipped(lo, hi) => assembly.label(&b.id, lo, hi, &l.class),
            Fit::Empty | Fit::Outside => {}
        }
        report.note(file, &b.rel, b.base_ns, span, l, fits);
    }
}

/// The import of the assembled recordings and labels: classes from the labels, the
/// bags' topics, what was skipped and what was clipped.
pub(super) fn finish(
    assembly: Assembly,
    opts: &BagOptions,
    format: &str,
    bags: &[Bag],
    report: LabelReport,
) -> Imported {
    let classes = assembly.label_classes();
    let mut import = ImportInfo::new(format, report.skipped, merge_topics(bags));
    import.clipped = report.clipped;
    assembly.finish(&opts.name, &opts.version, classes, import)
}

/// The spec and empty table of sensor `kind` from the bags that have it, and how many
/// scalar values each of its samples was decoded with. The bags must agree on the
/// channels (and wavelengths) and on the rate; an Imu keeps its orientation only when
/// every message of every bag had one, a spectrum its references likewise.
fn sensor_layout(
    src: &Path,
    kind: SensorKind,
    bags: &[Bag],
) -> Result<(SensorSpec, SensorTable, usize)> {
    let with: Vec<&Bag> = bags
        .iter()
        .filter(|b| b.sensors.contains_key(&kind))
        .collect();
    let first = &with[0].sensors[&kind];
    for b in &with {
        check_channels(src, b, kind, first)?;
    }
    let rate_sources: Vec<(PathBuf, &[i64])> = with
        .iter()
        .map(|b| (src.join(&b.rel), b.sensors[&kind].t_ns.as_slice()))
        .collect();
    let refs_for_rate: Vec<(&Path, &[i64])> = rate_sources
        .iter()
        .map(|(p, t)| (p.as_path(), *t))
        .collect();
    let rate = nominal_rate_hz(&refs_for_rate, kind.name())?;
    let flags = LayoutFlags {
        orientation: with.iter().all(|b| b.sensors[&kind].orientation_valid),
        references: with.iter().all(|b| b.sensors[&kind].refs_present),
    };
    Ok(layout(kind, first, flags, rate))
}

/// Which optional values a sensor keeps: they are stored only when every message of every
/// bag had them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct LayoutFlags {
    /// Imu: the orientation (4 values after the 6 rates and accelerations).
    pub orientation: bool,
    /// Spectrum: the dark and light references.
    pub references: bool,
}

impl LayoutFlags {
    /// The flags still true once bag samples `s` of `kind` are seen too.
    pub(super) fn with(self, kind: SensorKind, s: &Samples) -> LayoutFlags {
        LayoutFlags {
            orientation: self.orientation && (kind != SensorKind::Imu || s.orientation_valid),
            references: self.references && (kind != SensorKind::Spectrum || s.refs_present),
        }
    }
}

/// Refuses bag `b` when its samples of `kind` have other channels, list width or
/// wavelengths than `first` (the first bag's with this sensor).
pub(super) fn check_channels(src: &Path, b: &Bag, kind: SensorKind, first: &Samples) -> Result<()> {
    let s = &b.sensors[&kind];
    if s.channels != first.channels
        || s.list_width != first.list_width
        || s.wavelengths != first.wavelengths
    {
        return Err(Error::invalid(
            src.join(&b.rel),
            format!(
                "sensor {kind} has channels {:?}, the first bag has {:?}",
                s.channels, first.channels
            ),
        ));
    }
    Ok(())
}

/// The spec (at `rate`) and empty table of sensor `kind` laid out after `first` (the
/// first bag's samples) and `flags`, and how many scalar values each sample was decoded
/// with.
pub(super) fn layout(
    kind: SensorKind,
    first: &Samples,
    flags: LayoutFlags,
    rate: f64,
) -> (SensorSpec, SensorTable, usize) {
    // Imu without orientation keeps 6 of its 10 decoded values.
    let stored = if kind == SensorKind::Imu && !flags.orientation {
        6
    } else {
        first.channels.len()
    };
    let names: Vec<String> = first.channels[..stored].to_vec();
    let channels = names
        .iter()
        .map(|n| Channel {
            name: n.clone(),
            unit: units(kind, n).into(),
        })
        .collect();
    let mut spec = SensorSpec::scalar(kind, rate, channels);
    let mut table = SensorTable::new(kind, names);
    if kind == SensorKind::Spectrum {
        let lists: &[(&str, &str)] = if flags.references {
            &[
                ("values", "counts"),
                ("dark", "counts"),
                ("light", "counts"),
            ]
        } else {
            &[("values", "counts")]
        };
        add_lists(&mut spec, &mut table, lists, first.list_width);
        spec.wavelengths_nm = first.wavelengths.clone();
    }
    if kind == SensorKind::Image {
        add_images(&mut spec, &mut table);
    }
    (spec, table, first.channels.len())
}

/// Moves every bag's samples of `kind` (`decoded` scalar values per sample) into the
/// table, freeing each bag's copy as soon as the table holds it.
fn fill_table(table: &mut SensorTable, kind: SensorKind, decoded: usize, bags: &mut [Bag]) {
    for b in bags.iter_mut() {
        let Some(s) = b.sensors.get_mut(&kind) else {
            continue;
        };
        append_samples(table, &b.id, s, decoded);
        *s = Samples::default();
    }
}

/// Appends the samples `s` of recording `id` (`decoded` scalar values per sample) to the
/// table as that recording's rows.
pub(super) fn append_samples(table: &mut SensorTable, id: &str, s: &Samples, decoded: usize) {
    table.append_rows(id, s.t_ns.iter().copied());
    extend_interleaved(&mut table.channels, &s.scalars, decoded);
    for (out, src_list) in table.lists.iter_mut().zip(&s.lists) {
        out.values.extend_from_slice(src_list);
    }
    if let Some(img) = table.images.as_mut() {
        img.append(&s.images);
    }
}

/// Unit of a channel as the bags give it.
fn units(kind: SensorKind, channel: &str) -> &'static str {
    match (kind, channel) {
        (SensorKind::Imu, "wx" | "wy" | "wz") => "rad/s",
        (SensorKind::Imu, "ax" | "ay" | "az") => "m/s^2",
        (SensorKind::Imu, _) => "1",
        (SensorKind::Wheel, c) if c.ends_with(".velocity") => {
            "joint velocity as published (m/s or rad/s)"
        }
        (SensorKind::Wheel, c) if c.ends_with(".effort") => "A",
        (SensorKind::Wheel, _) => "as published",
        (SensorKind::Odometry, "vx") => "m/s",
        (SensorKind::Odometry, _) => "rad/s",
        (SensorKind::Spectrum | SensorKind::Image, _) => "1",
    }
}
