//! The data columns of a task's windows at one window length: the raw samples of each
//! sensor channel at its native rate, or the rows of one feature extractor, over every
//! window of the task (window id = row). `terrabench export` writes them fold by fold
//! into Parquet; the Python package hands the same values out as NumPy arrays
//! ([`TaskWindows::gather`]), so both give the same numbers bit for bit.
//!
//! Windows carry slightly different sample counts (≥ 90 % coverage); a raw column holds
//! the first `samples` of each window, `samples` being the fewest any window of the task
//! has for that sensor.

use std::sync::Arc;

use anyhow::{anyhow, Context, Result};
use arrow_schema::{DataType, Field};
use serde::Serialize;
use terrabench_dataset::manifest::SensorSpec;
use terrabench_dataset::{Dataset, SensorKind};
use terrabench_models::presets::FeatureKind;

use super::audit::{audit_scanned, SampleHashing};
use super::{features_and_recordings, Prepared, Side};
use crate::task::Task;

/// Data columns, their `task.json` entries, and the notes on sensors left out.
type Columns = (Vec<Column>, Vec<ColumnInfo>, Vec<String>);

/// One data column of the export.
#[derive(Debug, Serialize)]
pub struct ColumnInfo {
    /// Column name: `<sensor>.<channel>` (raw) or `features`.
    pub name: String,
    /// Sensor (raw columns).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensor: Option<String>,
    /// Nominal rate (Hz) of the sensor (raw columns).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate_hz: Option<f64>,
    /// Unit of the values.
    pub unit: String,
    /// Values per row: samples × width (raw) or the feature count.
    pub length: usize,
    /// Samples per window (raw columns).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub samples: Option<usize>,
    /// Values per sample (1 for scalar channels; bands for spectra).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub width: Option<usize>,
    /// Row shape of each feature block (feature columns), e.g. `[[7, 11, 10]]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub blocks: Option<Vec<Vec<usize>>>,
}

/// A data column over every window of the task, before selection by fold and side.
pub struct Column {
    /// Its Arrow field: a fixed-size list of `length` float32 values.
    pub field: Field,
    /// Values per window.
    pub length: usize,
    /// `windows × length` values, window id = row.
    pub values: Vec<f32>,
}

impl Column {
    /// The column `info` describes, holding `values` (`info.length` per window).
    pub(crate) fn new(info: &ColumnInfo, values: Vec<f32>) -> Column {
        Column {
            field: list_field(&info.name, info.length),
            length: info.length,
            values,
        }
    }
}

/// Where a raw column's values come from in a sensor window.
#[derive(Clone, Copy)]
pub(crate) enum Raw {
    /// A scalar channel.
    Channel(usize),
    /// A list (spectrum) of `width` values per sample.
    List(usize),
}

/// One raw column of a sensor: where its values come from in a sensor window, values
/// per sample, and its entry in `task.json`.
pub(crate) struct RawColumn {
    pub(crate) source: Raw,
    pub(crate) width: usize,
    pub(crate) info: ColumnInfo,
}

/// How a sensor is exported raw.
pub(crate) enum RawSensor {
    /// Its columns in export order: each channel (one value per sample), then each list
    /// (`width` values per sample).
    Columns(Vec<RawColumn>),
    /// Not exported raw (images), with the note `task.json` lists under `skipped`.
    Skipped(String),
}

/// The raw columns of sensor `kind` (`spec`), `samples` samples per window.
pub(crate) fn raw_sensor(kind: SensorKind, spec: &SensorSpec, samples: usize) -> RawSensor {
    if spec.images {
        return RawSensor::Skipped(format!(
            "{kind}: images are not exported raw (use --features image-tile)"
        ));
    }
    let channels = spec
        .channels
        .iter()
        .enumerate()
        .map(|(c, ch)| (Raw::Channel(c), &ch.name, &ch.unit, 1));
    let lists = spec
        .lists
        .iter()
        .enumerate()
        .map(|(l, list)| (Raw::List(l), &list.name, &list.unit, list.width));
    let columns = channels
        .chain(lists)
        .map(|(source, name, unit, width)| RawColumn {
            source,
            width,
            info: ColumnInfo {
                name: format!("{kind}.{name}"),
                sensor: Some(kind.to_string()),
                rate_hz: Some(spec.nominal_rate_hz),
                unit: unit.clone(),
                length: samples * width,
                samples: Some(samples),
                width: Some(width),
                blocks: None,
            },
        });
    RawSensor::Columns(columns.collect())
}

/// The raw columns of every window of `p`, filled recording by recording
/// ([`Prepared::each_window_and_recording`]: one recording's samples in memory at a
/// time, each recording also hashed into `scan`), each
/// window's values straight into its rows (window id = row): the same columns as over the
/// whole dataset's window set. A column holds `n × samples × width` values, `samples`
/// being the fewest any window has of its sensor ([`Prepared::min_samples`], known from
/// the cut).
fn raw_columns(task: &Task, p: &Prepared, scan: &mut SampleHashing) -> Result<Columns> {
    let (mut cols, mut infos, mut skipped) = (Vec::new(), Vec::new(), Vec::new());
    // Per column: its sensor's index in the window sets, where its values come from and
    // how many per sample.
    let mut sources_of: Vec<(usize, Raw, usize)> = Vec::new();
    let n = p.len();
    let mut planned = Vec::new();
    for (si, &kind) in p.sensors.iter().enumerate() {
        let spec = task
            .manifest
            .sensor(kind)
            .expect("the task checked its sensors");
        match raw_sensor(kind, spec, p.min_samples[si]) {
            RawSensor::Skipped(note) => skipped.push(note),
            RawSensor::Columns(raw) => planned.extend(raw.into_iter().map(|r| (si, r))),
        }
    }
    // Checked against `--max-memory` before anything is allocated.
    let values: usize = planned.iter().map(|(_, r)| n * r.info.length).sum();
    let what = format!("the raw columns of {n} windows ({values} values)");
    terrabench_core::budget::check(&what, values as u64 * 4)?;
    for (si, r) in planned {
        cols.push(Column::new(&r.info, vec![0.0; n * r.info.length]));
        sources_of.push((si, r.source, r.width));
        infos.push(r.info);
    }
    let mut hash = |part: &Dataset| scan.add(part);
    p.each_window_and_recording(task, Some(&mut hash), |set, i, id| {
        for (col, &(si, source, width)) in cols.iter_mut().zip(&sources_of) {
            let w = set.samples(i, si);
            let row = &mut col.values[id * col.length..(id + 1) * col.length];
            let samples = p.min_samples[si];
            match source {
                Raw::Channel(c) => row.copy_from_slice(&w.channel(c)[..samples]),
                Raw::List(l) => {
                    for k in 0..samples {
                        row[k * width..(k + 1) * width].copy_from_slice(w.list_row(l, k));
                    }
                }
            }
        }
        Ok(())
    })?;
    Ok((cols, infos, skipped))
}

/// A non-null fixed-size list field of `length` float32 values.
fn list_field(name: &str, length: usize) -> Field {
    Field::new(
        name,
        DataType::FixedSizeList(
            Arc::new(Field::new("item", DataType::Float32, false)),
            length as i32,
        ),
        false,
    )
}

/// The one `features` column of extractor `kind` (the recordings read also fill `scan`).
fn feature_columns(
    task: &Task,
    p: &Prepared,
    kind: FeatureKind,
    scan: &mut SampleHashing,
) -> Result<Columns> {
    let mut hash = |part: &Dataset| scan.add(part);
    let (f, x) = features_and_recordings(task, p, kind, Some(&mut hash))
        .with_context(|| format!("computing {kind} features"))?;
    let length = x.cols();
    let info = ColumnInfo {
        name: "features".into(),
        sensor: None,
        rate_hz: None,
        unit: kind.name().to_string(),
        length,
        samples: None,
        width: None,
        blocks: Some(f.blocks().to_vec()),
    };
    let col = Column::new(&info, x.as_slice().to_vec());
    Ok((vec![col], vec![info], Vec::new()))
}

/// A task's windows at one window length, audited as the runner audits them, with their
/// data columns: what `export` writes and the Python package serves.
pub struct TaskWindows {
    /// The window length (s).
    pub window_s: f64,
    /// The windows, their folds and sides.
    pub prepared: Prepared,
    /// `None` for raw samples, else the extractor of the `features` column.
    pub features: Option<FeatureKind>,
    /// The data columns over every window.
    pub columns: Vec<Column>,
    /// Their `task.json` entries, in the same order.
    pub infos: Vec<ColumnInfo>,
    /// Sensors not exported raw (images), with why.
    pub skipped: Vec<String>,
}

impl TaskWindows {
    /// Cuts the windows of window length index `window` of `task` (from the stamps),
    /// reads every recording once for both the raw columns (`features` `None`) or the
    /// rows of extractor `features` and the audit's content scan, then audits the windows
    /// (an [`super::audit::AuditRefusal`] when they leak: nothing is returned, so the
    /// folds handed out are as leak-free as the runner's).
    pub fn new(task: &Task, window: usize, features: Option<FeatureKind>) -> Result<TaskWindows> {
        let window_s = *task
            .file
            .windows
            .length_s
            .get(window)
            .ok_or_else(|| anyhow!("the task has no window length #{window}"))?;
        let prepared = Prepared::new(task, window_s)?;
        let mut scan = SampleHashing::new(task);
        let (columns, infos, skipped) = match features {
            None => raw_columns(task, &prepared, &mut scan)?,
            Some(kind) => feature_columns(task, &prepared, kind, &mut scan)?,
        };
        let mut prepared = vec![(window_s, prepared)];
        audit_scanned(task, &prepared, scan)?;
        let (_, prepared) = prepared.pop().expect("one window length");
        Ok(TaskWindows {
            window_s,
            prepared,
            features,
            columns,
            infos,
            skipped,
        })
    }

    /// The values of `columns` (indices into [`TaskWindows::columns`]) for window `rows`
    /// ([`gather`]).
    pub fn gather(&self, columns: &[usize], rows: &[usize]) -> Vec<f32> {
        let chosen: Vec<&Column> = columns.iter().map(|&c| &self.columns[c]).collect();
        gather(&chosen, rows)
    }

    /// Window rows on `side` of the fold at position `fold` of the split.
    pub fn rows(&self, fold: usize, side: Side) -> Vec<usize> {
        self.prepared.rows(fold, side)
    }
}

/// The values of `columns` for window `rows`, one window after the other, each window's
/// columns in the order given: one contiguous `rows × Σ length` block (a fold file's
/// column, or a NumPy array of the Python package).
pub fn gather(columns: &[&Column], rows: &[usize]) -> Vec<f32> {
    let width: usize = columns.iter().map(|c| c.length).sum();
    let mut values = Vec::with_capacity(rows.len() * width);
    for &i in rows {
        for col in columns {
            values.extend_from_slice(&col.values[i * col.length..(i + 1) * col.length]);
        }
    }
    values
}
