//! `terrabench export TASK --out DIR`: a task's windows for classifiers trained outside
//! the suite (`docs/external.md`). For every fold, `fold-<k>/{train,validation,test}.parquet`
//! with `window_id`, `recording`, `start_ns`, `end_ns`, `label` and then either the raw
//! samples (one fixed-size list column per sensor channel at its native rate) or the
//! feature rows of one extractor, plus `task.json` (benchmark id, classes, columns, rates).
//!
//! The windows are the runner's: the same cut, the same ids, the same folds, so a
//! prediction file keyed by these ids is scored exactly like a built-in model's.
//! Windows carry slightly different sample counts (≥ 90 % coverage); a raw column holds
//! the first `samples` of each window, `samples` being the fewest any window of the task
//! has for that sensor, stated in `task.json`.

use std::fs::File;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use arrow_array::{
    ArrayRef, FixedSizeListArray, Float32Array, Int64Array, RecordBatch, StringArray, UInt32Array,
};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::arrow_writer::compute_leaves;
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, ZstdLevel};
use parquet::file::properties::WriterProperties;
use serde::Serialize;
use terrabench_models::presets::FeatureKind;

use terrabench_core::output::{Output, OutputKind};

pub use super::columns::ColumnInfo;
use super::columns::{gather, Column, TaskWindows};
use super::{Prepared, Side};
use crate::task::Task;

/// Value of [`ExportFile::schema`].
pub const EXPORT_SCHEMA: &str = terrabench_core::output::OutputKind::Export.marker_tag().1;

/// Files and window counts of one fold.
#[derive(Debug, Serialize)]
pub struct FoldFiles {
    /// Fold index.
    pub fold: usize,
    /// `fold-<k>/train.parquet`, ... relative to the export folder, with row counts.
    pub train: (String, usize),
    /// Validation windows (whole partitions carved from the training side).
    pub validation: (String, usize),
    /// Test windows: predict these.
    pub test: (String, usize),
}

/// `task.json` of an export.
#[derive(Debug, Serialize)]
pub struct ExportFile {
    /// Always [`EXPORT_SCHEMA`].
    pub schema: String,
    /// 1.
    pub schema_version: u32,
    /// Benchmark id the prediction file must be for.
    pub benchmark_id: String,
    /// Task name.
    pub task: String,
    /// Dataset name, version and content hash.
    pub dataset: String,
    /// Dataset version.
    pub dataset_version: String,
    /// Dataset content hash.
    pub dataset_content_hash: String,
    /// Class names in order: the `p_<class>` columns of a prediction file.
    pub classes: Vec<String>,
    /// Window length (s).
    pub window_s: f64,
    /// `raw` or the feature extractor's name.
    pub features: String,
    /// Data columns after the five id columns.
    pub columns: Vec<ColumnInfo>,
    /// Per fold.
    pub folds: Vec<FoldFiles>,
    /// Sensors that are not exported raw (images: use `--features image-tile`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub skipped: Vec<String>,
}

/// What an export wrote.
#[derive(Debug, Serialize)]
pub struct ExportSummary {
    /// The `task.json` written.
    pub task: ExportFile,
    /// Bytes written (all Parquet files + task.json).
    pub bytes: u64,
    /// Wall-clock time of windows, columns and files (s).
    pub seconds: f64,
    /// Peak resident memory of the process so far (bytes; `None` off Linux).
    pub peak_rss_bytes: Option<u64>,
}

/// Exports the windows of `task` at window length index `window` into `out`: raw samples,
/// or the rows of the `features` extractor.
pub fn export(
    task: &Task,
    out: &Path,
    features: Option<FeatureKind>,
    window: usize,
    force: bool,
) -> Result<ExportSummary> {
    let started = Instant::now();
    let output = Output::begin(out, OutputKind::Export, &task.inputs(), force)?;
    // The exported folds are as leak-free as the runner's: TaskWindows audits them.
    let windows = TaskWindows::new(task, window, features)?;
    if windows.columns.is_empty() {
        bail!("nothing to export: the task's sensors have no raw channels (try --features)");
    }
    let stage = output.stage();
    let source = FoldSource {
        task,
        p: &windows.prepared,
        cols: &windows.columns,
    };
    let (folds, mut bytes) = source.write_folds(stage, FoldSource::write_rows)?;
    let m = &task.manifest;
    let file = ExportFile {
        schema: EXPORT_SCHEMA.into(),
        schema_version: 1,
        benchmark_id: task.benchmark.id.clone(),
        task: task.file.name.clone(),
        dataset: m.name.clone(),
        dataset_version: m.version.clone(),
        dataset_content_hash: m.content_hash.clone(),
        classes: m.classes.clone(),
        window_s: windows.window_s,
        features: features.map_or("raw", FeatureKind::name).to_string(),
        columns: windows.infos,
        folds,
        skipped: windows.skipped,
    };
    let mut json = serde_json::to_vec_pretty(&file)?;
    json.push(b'\n');
    bytes += json.len() as u64;
    std::fs::write(stage.join(OutputKind::Export.marker()), json)?;
    output.publish()?;
    Ok(ExportSummary {
        task: file,
        bytes,
        seconds: started.elapsed().as_secs_f64(),
        peak_rss_bytes: crate::provenance::peak_rss_bytes(),
    })
}

/// What the fold files of an export are cut from: the task, its prepared windows and the
/// data columns over all of them.
#[derive(Clone, Copy)]
struct FoldSource<'a> {
    task: &'a Task,
    p: &'a Prepared,
    cols: &'a [Column],
}

/// A fold-file writer: the file `path` of window `rows` → bytes written
/// ([`FoldSource::write_rows`], or the reference [`FoldSource::write_rows_batched`]).
type WriteRows<'a> = fn(&FoldSource<'a>, &Path, &[usize]) -> Result<u64>;

impl<'a> FoldSource<'a> {
    /// Writes every fold's train / validation / test files into `stage`, each with
    /// `write`; returns them and their total size.
    fn write_folds(&self, stage: &Path, write: WriteRows<'a>) -> Result<(Vec<FoldFiles>, u64)> {
        let mut folds = Vec::new();
        let mut bytes = 0u64;
        for (fi, fold) in self.task.split.folds.iter().enumerate() {
            let dir = format!("fold-{}", fold.index);
            std::fs::create_dir_all(stage.join(&dir))?;
            let mut files = Vec::new();
            for (side, name) in [
                (Side::Train, "train"),
                (Side::Validation, "validation"),
                (Side::Test, "test"),
            ] {
                let rows = self.p.rows(fi, side);
                let rel = format!("{dir}/{name}.parquet");
                bytes += write(self, &stage.join(&rel), &rows)?;
                files.push((rel, rows.len()));
            }
            let mut files = files.into_iter();
            folds.push(FoldFiles {
                fold: fold.index,
                train: files.next().expect("three sides"),
                validation: files.next().expect("three sides"),
                test: files.next().expect("three sides"),
            });
        }
        Ok((folds, bytes))
    }

    /// The schema of a fold file: the five id columns, then the data columns.
    fn schema(&self) -> Arc<Schema> {
        let mut fields = vec![
            Field::new("window_id", DataType::UInt32, false),
            Field::new("recording", DataType::Utf8, false),
            Field::new("start_ns", DataType::Int64, false),
            Field::new("end_ns", DataType::Int64, false),
            Field::new("label", DataType::Utf8, false),
        ];
        fields.extend(self.cols.iter().map(|c| c.field.clone()));
        Arc::new(Schema::new(fields))
    }

    /// Column `c` of the fold file holding window `rows`: one of the five id columns
    /// (`c < 5`), or the rows of data column `c - 5`.
    fn column(&self, rows: &[usize], c: usize) -> Result<ArrayRef> {
        let m = &self.task.manifest;
        let win = |i: usize| &self.p.windows[i];
        Ok(match c {
            0 => Arc::new(UInt32Array::from_iter_values(
                rows.iter().map(|&i| i as u32),
            )),
            1 => Arc::new(StringArray::from_iter_values(
                rows.iter()
                    .map(|&i| &m.recordings[win(i).recording as usize].id),
            )),
            2 => Arc::new(Int64Array::from_iter_values(
                rows.iter().map(|&i| win(i).start_ns),
            )),
            3 => Arc::new(Int64Array::from_iter_values(
                rows.iter().map(|&i| win(i).end_ns),
            )),
            4 => Arc::new(StringArray::from_iter_values(
                rows.iter().map(|&i| &m.classes[win(i).class as usize]),
            )),
            _ => {
                let c = &self.cols[c - 5];
                let values = gather(&[c], rows);
                let DataType::FixedSizeList(item, size) = c.field.data_type() else {
                    unreachable!("list_field makes fixed-size lists")
                };
                Arc::new(FixedSizeListArray::try_new(
                    item.clone(),
                    *size,
                    Arc::new(Float32Array::from(values)),
                    None,
                )?)
            }
        })
    }

    /// Writes the fold file `path` of window `rows`: one row group, encoded and written one
    /// column at a time, so only one column's copy of the rows and one encoded column
    /// chunk are in memory at once. The bytes are those of [`ArrowWriter::write`] given
    /// the whole batch and closed (it encodes each column of a batch in turn with the same
    /// column writers and appends the chunks in column order); files it would split into
    /// several row groups (over its row limit) or write without one (no rows) go through it.
    fn write_rows(&self, path: &Path, rows: &[usize]) -> Result<u64> {
        let schema = self.schema();
        let props = file_properties();
        let one_group = props.max_row_group_bytes().is_none()
            && props
                .max_row_group_row_count()
                .is_none_or(|n| rows.len() <= n);
        if rows.is_empty() || !one_group {
            return self.write_rows_batched(path, rows);
        }
        let file = File::create(path).with_context(|| format!("creating {}", path.display()))?;
        let writer = ArrowWriter::try_new(file, schema.clone(), Some(props))?;
        let (mut file_writer, factory) = writer.into_serialized_writer()?;
        let mut writers = factory.create_column_writers(0)?.into_iter();
        let mut group = file_writer.next_row_group()?;
        for (c, field) in schema.fields().iter().enumerate() {
            let array = self.column(rows, c)?;
            for leaf in compute_leaves(field, &array)? {
                let mut w = writers.next().expect("a column writer per leaf");
                w.write(&leaf)?;
                w.close()?.append_to_row_group(&mut group)?;
            }
        }
        group.close()?;
        file_writer.close()?;
        Ok(std::fs::metadata(path)?.len())
    }

    /// The fold file `path` of window `rows` from one batch of every column, written and
    /// closed by [`ArrowWriter`]: what [`FoldSource::write_rows`] writes column by column
    /// (and falls back to where it cannot), and the reference its test compares it with.
    fn write_rows_batched(&self, path: &Path, rows: &[usize]) -> Result<u64> {
        let schema = self.schema();
        let arrays = (0..schema.fields().len())
            .map(|c| self.column(rows, c))
            .collect::<Result<Vec<_>>>()?;
        let batch = RecordBatch::try_new(schema.clone(), arrays)?;
        let file = File::create(path).with_context(|| format!("creating {}", path.display()))?;
        let mut writer = ArrowWriter::try_new(file, schema, Some(file_properties()))?;
        writer.write(&batch)?;
        writer.close()?;
        Ok(std::fs::metadata(path)?.len())
    }
}

/// The writer settings of every fold file.
fn file_properties() -> WriterProperties {
    WriterProperties::builder()
        .set_compression(Compression::ZSTD(
            ZstdLevel::try_new(1).expect("valid level"),
        ))
        .set_created_by(format!("terrabench {}", env!("CARGO_PKG_VERSION")))
        .set_dictionary_enabled(false)
        .build()
}

#[cfg(test)]
mod tests {
    use super::super::columns::{raw_sensor, Raw, RawSensor};
    use super::*;
    use terrabench_dataset::Dataset;

    /// The raw columns as computed before export read recording by recording: every
    /// window cut from the whole dataset loaded in memory.
    fn raw_columns_in_memory(
        task: &Task,
        p: &Prepared,
    ) -> Result<(Vec<Column>, Vec<ColumnInfo>, Vec<String>)> {
        let (mut cols, mut infos, mut skipped) = (Vec::new(), Vec::new(), Vec::new());
        let ds = Dataset::open(&task.root)?;
        let set = p.plan.extract(&ds, &p.segments, &p.sensors)?;
        assert!(set.windows == p.windows);
        let n = set.len();
        for (si, &kind) in set.sensors.iter().enumerate() {
            let spec = task.manifest.sensor(kind).unwrap();
            let samples = (0..n).map(|i| set.samples(i, si).len()).min().unwrap_or(0);
            let raw = match raw_sensor(kind, spec, samples) {
                RawSensor::Skipped(note) => {
                    skipped.push(note);
                    continue;
                }
                RawSensor::Columns(raw) => raw,
            };
            for r in raw {
                let mut values = Vec::with_capacity(n * r.info.length);
                for i in 0..n {
                    let w = set.samples(i, si);
                    match r.source {
                        Raw::Channel(c) => values.extend_from_slice(&w.channel(c)[..samples]),
                        Raw::List(l) => {
                            for k in 0..samples {
                                values.extend_from_slice(w.list_row(l, k));
                            }
                        }
                    }
                }
                cols.push(Column::new(&r.info, values));
                infos.push(r.info);
            }
        }
        Ok((cols, infos, skipped))
    }

    #[test]
    fn raw_export_recording_by_recording_writes_the_in_memory_files() {
        let tmp = tempfile::tempdir().unwrap();
        let task = crate::testing::tiny_task(tmp.path(), 1.0, 0.5, "");
        let out = tmp.path().join("export");
        let summary = export(&task, &out, None, 0, false).unwrap();
        let p = Prepared::new(&task, 1.0).unwrap();
        let (cols, infos, skipped) = raw_columns_in_memory(&task, &p).unwrap();
        assert!(cols.len() > 3 && cols.iter().all(|c| c.length > 0));
        assert_eq!(
            serde_json::to_string(&summary.task.columns).unwrap(),
            serde_json::to_string(&infos).unwrap()
        );
        assert_eq!(summary.task.skipped, skipped);
        let reference = tmp.path().join("reference");
        std::fs::create_dir(&reference).unwrap();
        let source = FoldSource {
            task: &task,
            p: &p,
            cols: &cols,
        };
        let (folds, _) = source
            .write_folds(&reference, FoldSource::write_rows_batched)
            .unwrap();
        for f in &folds {
            for (rel, rows) in [&f.train, &f.validation, &f.test] {
                assert!(*rows > 0, "{rel}");
                assert!(
                    std::fs::read(out.join(rel)).unwrap()
                        == std::fs::read(reference.join(rel)).unwrap(),
                    "{rel} differs from the in-memory export's"
                );
            }
        }
    }
}
