//! Parquet shards: one Arrow table per sensor kind at its native rate.
//!
//! Columns: `recording` (Utf8), `t_ns` (Int64, nanoseconds), then one Float32 column per
//! channel, named as in the manifest. Rows are sorted by (recording, t_ns). Files are
//! ZSTD-compressed; writer settings are fixed so the same table gives the same bytes.

use std::fs::File;
use std::ops::Range;
use std::path::Path;
use std::sync::Arc;

use arrow_array::{Array, ArrayRef, Float32Array, Int64Array, RecordBatch, StringArray};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, ZstdLevel};
use parquet::file::properties::WriterProperties;
use parquet::schema::types::ColumnPath;

use crate::error::{Error, Result};
use crate::manifest::SensorKind;

/// Rows per Parquet row group (and per Arrow batch when writing).
const ROW_GROUP_ROWS: usize = 256 * 1024;

/// The rows of one recording inside a [`SensorTable`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordingRows {
    /// Recording id.
    pub id: String,
    /// Row range in the table.
    pub rows: Range<usize>,
}

/// All samples of one sensor kind, column-major, in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorTable {
    /// Which sensor.
    pub kind: SensorKind,
    /// Channel names, in column order.
    pub channel_names: Vec<String>,
    /// Recordings in row order (sorted by id), each with its contiguous rows.
    pub recordings: Vec<RecordingRows>,
    /// Timestamps (ns), one per row.
    pub t_ns: Vec<i64>,
    /// One vector per channel, one value per row.
    pub channels: Vec<Vec<f32>>,
}

impl SensorTable {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.t_ns.len()
    }

    /// True when the table has no rows.
    pub fn is_empty(&self) -> bool {
        self.t_ns.is_empty()
    }

    /// Rows of a recording, by id.
    pub fn rows_of(&self, id: &str) -> Option<Range<usize>> {
        self.recordings
            .binary_search_by(|r| r.id.as_str().cmp(id))
            .ok()
            .map(|i| self.recordings[i].rows.clone())
    }

    fn schema(&self) -> Arc<Schema> {
        let mut fields = vec![
            Field::new("recording", DataType::Utf8, false),
            Field::new("t_ns", DataType::Int64, false),
        ];
        fields.extend(
            self.channel_names
                .iter()
                .map(|n| Field::new(n, DataType::Float32, false)),
        );
        Arc::new(Schema::new(fields))
    }
}

/// Writes `table` to `path` as Parquet; returns the number of bytes written.
pub fn write_shard(path: &Path, table: &SensorTable) -> Result<u64> {
    let schema = table.schema();
    let props = WriterProperties::builder()
        .set_compression(Compression::ZSTD(
            ZstdLevel::try_new(1).expect("valid level"),
        ))
        .set_max_row_group_row_count(Some(ROW_GROUP_ROWS))
        .set_created_by(format!("terrabench-dataset {}", env!("CARGO_PKG_VERSION")))
        // Dictionaries only pay off for the recording id; for samples they are wasted work.
        .set_dictionary_enabled(false)
        .set_column_dictionary_enabled(ColumnPath::from("recording"), true)
        .build();
    let file = File::create(path).map_err(|e| Error::io(path, e))?;
    let parquet_err =
        |e: parquet::errors::ParquetError| Error::invalid(path, format!("writing Parquet: {e}"));
    let mut writer =
        ArrowWriter::try_new(file, schema.clone(), Some(props)).map_err(parquet_err)?;
    // Recording id per row, built once per batch from the recording ranges.
    let mut start = 0;
    while start < table.len() || (start == 0 && table.is_empty()) {
        let end = (start + ROW_GROUP_ROWS).min(table.len());
        let ids = StringArray::from_iter_values(table.recordings.iter().flat_map(|r| {
            let lo = r.rows.start.max(start);
            let hi = r.rows.end.min(end);
            std::iter::repeat_n(r.id.as_str(), hi.saturating_sub(lo))
        }));
        let mut columns: Vec<ArrayRef> = vec![
            Arc::new(ids),
            Arc::new(Int64Array::from(table.t_ns[start..end].to_vec())),
        ];
        for ch in &table.channels {
            columns.push(Arc::new(Float32Array::from(ch[start..end].to_vec())));
        }
        let batch = RecordBatch::try_new(schema.clone(), columns)
            .map_err(|e| Error::invalid(path, format!("building Arrow batch: {e}")))?;
        writer.write(&batch).map_err(parquet_err)?;
        if end == table.len() {
            break;
        }
        start = end;
    }
    let file = writer.into_inner().map_err(parquet_err)?;
    file.sync_all().map_err(|e| Error::io(path, e))?;
    let bytes = file.metadata().map_err(|e| Error::io(path, e))?.len();
    Ok(bytes)
}

/// Reads a shard written by [`write_shard`], checking its columns against the manifest's
/// channel names and its row order.
pub fn read_shard(path: &Path, kind: SensorKind, channel_names: &[String]) -> Result<SensorTable> {
    let file = File::open(path).map_err(|e| Error::io(path, e))?;
    let bad = |m: String| Error::invalid(path, m);
    let reader = ParquetRecordBatchReaderBuilder::try_new(file)
        .map_err(|e| bad(format!("not a readable Parquet file: {e}")))?
        .with_batch_size(ROW_GROUP_ROWS)
        .build()
        .map_err(|e| bad(format!("not a readable Parquet file: {e}")))?;
    let mut table = SensorTable {
        kind,
        channel_names: channel_names.to_vec(),
        recordings: Vec::new(),
        t_ns: Vec::new(),
        channels: vec![Vec::new(); channel_names.len()],
    };
    for batch in reader {
        let batch = batch.map_err(|e| bad(format!("reading Parquet: {e}")))?;
        let schema = batch.schema();
        let names: Vec<&str> = schema.fields().iter().map(|f| f.name().as_str()).collect();
        let expected: Vec<&str> = ["recording", "t_ns"]
            .into_iter()
            .chain(channel_names.iter().map(String::as_str))
            .collect();
        if names != expected {
            return Err(bad(format!(
                "columns are {names:?}, the manifest says {expected:?}"
            )));
        }
        let column = |i: usize| batch.column(i).as_ref();
        let ids = column(0)
            .as_any()
            .downcast_ref::<StringArray>()
            .ok_or_else(|| bad("column `recording` is not Utf8".into()))?;
        let t = column(1)
            .as_any()
            .downcast_ref::<Int64Array>()
            .ok_or_else(|| bad("column `t_ns` is not Int64".into()))?;
        let offset = table.t_ns.len();
        for row in 0..batch.num_rows() {
            let id = ids.value(row);
            match table.recordings.last_mut() {
                Some(last) if last.id == id => last.rows.end = offset + row + 1,
                Some(last) if last.id.as_str() > id => {
                    return Err(bad(format!(
                        "rows not sorted by recording at row {}",
                        offset + row
                    )))
                }
                _ => table.recordings.push(RecordingRows {
                    id: id.to_string(),
                    rows: offset + row..offset + row + 1,
                }),
            }
        }
        table.t_ns.extend_from_slice(t.values());
        for (c, out) in table.channels.iter_mut().enumerate() {
            let values = column(c + 2)
                .as_any()
                .downcast_ref::<Float32Array>()
                .ok_or_else(|| bad(format!("column `{}` is not Float32", channel_names[c])))?;
            if values.null_count() > 0 {
                return Err(bad(format!("column `{}` has nulls", channel_names[c])));
            }
            out.extend_from_slice(values.values());
        }
    }
    for rec in &table.recordings {
        if table.t_ns[rec.rows.clone()]
            .windows(2)
            .any(|w| w[0] >= w[1])
        {
            return Err(bad(format!(
                "times of recording {:?} are not increasing",
                rec.id
            )));
        }
    }
    Ok(table)
}
