//! Parquet shards: one Arrow table per sensor kind at its native rate.
//!
//! Columns: `recording` (Utf8), `t_ns` (Int64, nanoseconds), then one Float32 column per
//! scalar channel, then one `FixedSizeList<Float32>` column per list (a spectrum's
//! `values`, `dark`, `light`), then for images `data` (Binary, the encoded file),
//! `width`, `height` (UInt32) and `format` (Utf8). Rows are sorted by (recording, t_ns).
//! Files are ZSTD-compressed; writer settings are fixed so the same table gives the same
//! bytes.

use std::fs::File;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_array::{
    Array, ArrayRef, BinaryArray, FixedSizeListArray, Float32Array, Int64Array, RecordBatch,
    StringArray, UInt32Array,
};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::arrow_reader::{
    ArrowReaderMetadata, ArrowReaderOptions, ParquetRecordBatchReaderBuilder,
};
use parquet::arrow::{ArrowWriter, ProjectionMask};
use parquet::basic::{Compression, ZstdLevel};
use parquet::file::properties::WriterProperties;
use parquet::schema::types::ColumnPath;

use crate::error::{Error, Result};
use crate::manifest::{SensorKind, ShardRecording};
use terrabench_core::hash::HashingWriter;

/// Rows per Parquet row group at most (and per Arrow batch when writing and reading).
/// Fixed, never derived from a memory budget: row groups, and so the shard bytes, depend
/// on the data alone. A recording starts a new row group.
pub const ROW_GROUP_ROWS: usize = 64 * 1024;

/// The rows of one recording inside a [`SensorTable`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordingRows {
    /// Recording id.
    pub id: String,
    /// Row range in the table.
    pub rows: Range<usize>,
}

/// A fixed-size list column: `width` float32 values per row, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct ListColumn {
    /// Column name.
    pub name: String,
    /// Values per row.
    pub width: usize,
    /// `rows × width` values.
    pub values: Vec<f32>,
}

impl ListColumn {
    /// The list of row `r`.
    pub fn row(&self, r: usize) -> &[f32] {
        &self.values[r * self.width..(r + 1) * self.width]
    }
}

/// Encoded images, one per row.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ImageColumn {
    /// `rows + 1` offsets into `bytes`.
    pub offsets: Vec<usize>,
    /// The encoded files, concatenated.
    pub bytes: Vec<u8>,
    /// Width in pixels per row.
    pub width: Vec<u32>,
    /// Height in pixels per row.
    pub height: Vec<u32>,
    /// Encoding per row (`png`, `jpeg`).
    pub format: Vec<String>,
}

impl ImageColumn {
    /// An empty column, ready for [`ImageColumn::push`].
    pub fn new() -> Self {
        ImageColumn {
            offsets: vec![0],
            ..Default::default()
        }
    }

    /// Number of images.
    pub fn len(&self) -> usize {
        self.width.len()
    }

    /// True when the column holds no image.
    pub fn is_empty(&self) -> bool {
        self.width.is_empty()
    }

    /// The encoded file of row `r`.
    pub fn data(&self, r: usize) -> &[u8] {
        &self.bytes[self.offsets[r]..self.offsets[r + 1]]
    }

    /// Appends one image.
    pub fn push(&mut self, data: &[u8], width: u32, height: u32, format: &str) {
        if self.offsets.is_empty() {
            self.offsets.push(0);
        }
        self.bytes.extend_from_slice(data);
        self.offsets.push(self.bytes.len());
        self.width.push(width);
        self.height.push(height);
        self.format.push(format.to_string());
    }

    /// Appends row `r` of `other`.
    pub fn push_row(&mut self, other: &ImageColumn, r: usize) {
        self.push(
            other.data(r),
            other.width[r],
            other.height[r],
            &other.format[r],
        );
    }

    /// Appends every image of `other`, in its order.
    pub fn append(&mut self, other: &ImageColumn) {
        for r in 0..other.len() {
            self.push_row(other, r);
        }
    }
}

/// All samples of one sensor kind, column-major, in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorTable {
    /// Which sensor.
    pub kind: SensorKind,
    /// Scalar channel names, in column order.
    pub channel_names: Vec<String>,
    /// Recordings in row order (sorted by id), each with its contiguous rows.
    pub recordings: Vec<RecordingRows>,
    /// Timestamps (ns), one per row.
    pub t_ns: Vec<i64>,
    /// One vector per scalar channel, one value per row.
    pub channels: Vec<Vec<f32>>,
    /// Fixed-size list columns.
    pub lists: Vec<ListColumn>,
    /// Encoded images, for image sensors.
    pub images: Option<ImageColumn>,
}

impl SensorTable {
    /// An empty table with scalar channels only.
    pub fn new(kind: SensorKind, channel_names: Vec<String>) -> Self {
        let n = channel_names.len();
        SensorTable {
            kind,
            channel_names,
            recordings: Vec::new(),
            t_ns: Vec::new(),
            channels: vec![Vec::new(); n],
            lists: Vec::new(),
            images: None,
        }
    }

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
        for list in &self.lists {
            let item = Arc::new(Field::new("item", DataType::Float32, false));
            fields.push(Field::new(
                &list.name,
                DataType::FixedSizeList(item, list.width as i32),
                false,
            ));
        }
        if self.images.is_some() {
            fields.push(Field::new("data", DataType::Binary, false));
            fields.push(Field::new("width", DataType::UInt32, false));
            fields.push(Field::new("height", DataType::UInt32, false));
            fields.push(Field::new("format", DataType::Utf8, false));
        }
        Arc::new(Schema::new(fields))
    }

    /// Arrow columns of rows `start..end`.
    fn columns(
        &self,
        start: usize,
        end: usize,
    ) -> std::result::Result<Vec<ArrayRef>, arrow_schema::ArrowError> {
        let ids = StringArray::from_iter_values(self.recordings.iter().flat_map(|r| {
            let lo = r.rows.start.max(start);
            let hi = r.rows.end.min(end);
            std::iter::repeat_n(r.id.as_str(), hi.saturating_sub(lo))
        }));
        let mut columns: Vec<ArrayRef> = vec![
            Arc::new(ids),
            Arc::new(Int64Array::from(self.t_ns[start..end].to_vec())),
        ];
        for ch in &self.channels {
            columns.push(Arc::new(Float32Array::from(ch[start..end].to_vec())));
        }
        for list in &self.lists {
            let item = Arc::new(Field::new("item", DataType::Float32, false));
            let values =
                Float32Array::from(list.values[start * list.width..end * list.width].to_vec());
            columns.push(Arc::new(FixedSizeListArray::try_new(
                item,
                list.width as i32,
                Arc::new(values),
                None,
            )?));
        }
        if let Some(img) = &self.images {
            let data: BinaryArray = (start..end).map(|r| Some(img.data(r))).collect();
            columns.push(Arc::new(data));
            columns.push(Arc::new(UInt32Array::from(img.width[start..end].to_vec())));
            columns.push(Arc::new(UInt32Array::from(img.height[start..end].to_vec())));
            columns.push(Arc::new(StringArray::from_iter_values(
                img.format[start..end].iter(),
            )));
        }
        Ok(columns)
    }
}

/// A shard as written: its size and the index of its recordings (format v2).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WrittenShard {
    /// Rows written.
    pub rows: u64,
    /// Size of the file in bytes.
    pub bytes: u64,
    /// SHA-256 of the file's bytes, hashed as they were written.
    pub sha256: String,
    /// Where each recording's rows are, in recording order.
    pub index: Vec<ShardRecording>,
}

/// Writes a shard recording by recording: each recording's rows become row groups of
/// their own, of [`ROW_GROUP_ROWS`] rows (the last one shorter), so a reader fetches one
/// recording by reading only its row groups. Row groups depend on the rows alone, never
/// on how the rows were handed over, so the same data gives the same bytes whether it
/// comes as one table or one recording at a time.
pub struct ShardWriter {
    path: PathBuf,
    schema: Arc<Schema>,
    writer: ArrowWriter<HashingWriter<File>>,
    index: Vec<ShardRecording>,
    rows: u64,
}

impl ShardWriter {
    /// Creates the shard file at `path` for tables with the columns of `layout` (a table
    /// of the sensor, whose rows are not written).
    pub fn create(path: &Path, layout: &SensorTable) -> Result<ShardWriter> {
        let schema = layout.schema();
        let mut props = WriterProperties::builder()
            .set_compression(Compression::ZSTD(
                ZstdLevel::try_new(1).expect("valid level"),
            ))
            .set_max_row_group_row_count(Some(ROW_GROUP_ROWS))
            .set_created_by(format!("terrabench-dataset {}", env!("CARGO_PKG_VERSION")))
            // Dictionaries only pay off for the recording id (and image format); for
            // samples they are wasted work.
            .set_dictionary_enabled(false)
            .set_column_dictionary_enabled(ColumnPath::from("recording"), true);
        if layout.images.is_some() {
            // Encoded images are compressed already: zstd would spend time for nothing.
            props = props
                .set_column_dictionary_enabled(ColumnPath::from("format"), true)
                .set_column_compression(ColumnPath::from("data"), Compression::UNCOMPRESSED);
        }
        let file = File::create(path).map_err(|e| Error::io(path, e))?;
        let writer = ArrowWriter::try_new(
            HashingWriter::new(file),
            schema.clone(),
            Some(props.build()),
        )
        .map_err(|e| parquet_error(path, e))?;
        Ok(ShardWriter {
            path: path.to_path_buf(),
            schema,
            writer,
            index: Vec::new(),
            rows: 0,
        })
    }

    /// Appends every recording of `table` (same columns as the layout the writer was
    /// created with), each as its own row groups. Recording ids must come in increasing
    /// order across calls.
    pub fn append(&mut self, table: &SensorTable) -> Result<()> {
        if table.schema() != self.schema {
            return Err(Error::invalid(
                &self.path,
                format!("{} table with other columns than the shard's", table.kind),
            ));
        }
        for rec in &table.recordings {
            if rec.rows.is_empty() {
                continue;
            }
            if let Some(last) = self.index.last() {
                if last.recording.as_str() >= rec.id.as_str() {
                    return Err(Error::invalid(
                        &self.path,
                        format!(
                            "recording {:?} written after {:?}: recordings must come in id order",
                            rec.id, last.recording
                        ),
                    ));
                }
            }
            let first_group = self.writer.flushed_row_groups().len() as u64;
            let first_row = self.rows;
            let mut start = rec.rows.start;
            while start < rec.rows.end {
                let end = (start + ROW_GROUP_ROWS).min(rec.rows.end);
                let columns = table.columns(start, end).map_err(|e| {
                    Error::invalid(&self.path, format!("building Arrow columns: {e}"))
                })?;
                let batch = RecordBatch::try_new(self.schema.clone(), columns).map_err(|e| {
                    Error::invalid(&self.path, format!("building Arrow batch: {e}"))
                })?;
                self.writer
                    .write(&batch)
                    .map_err(|e| parquet_error(&self.path, e))?;
                // Close the row group here: it never holds rows of the next recording.
                self.writer
                    .flush()
                    .map_err(|e| parquet_error(&self.path, e))?;
                start = end;
            }
            self.rows += rec.rows.len() as u64;
            self.index.push(ShardRecording {
                recording: rec.id.clone(),
                row_groups: (first_group, self.writer.flushed_row_groups().len() as u64),
                rows: (first_row, self.rows),
            });
        }
        Ok(())
    }

    /// Writes the footer, syncs the file to disk and returns what was written.
    pub fn finish(self) -> Result<WrittenShard> {
        let path = self.path;
        let hashed = self
            .writer
            .into_inner()
            .map_err(|e| parquet_error(&path, e))?;
        let (file, bytes, sha256) = hashed.finish();
        file.sync_all().map_err(|e| Error::io(&path, e))?;
        Ok(WrittenShard {
            rows: self.rows,
            bytes,
            sha256,
            index: self.index,
        })
    }
}

/// An error of the Parquet writer on `path`.
fn parquet_error(path: &Path, e: parquet::errors::ParquetError) -> Error {
    Error::invalid(path, format!("writing Parquet: {e}"))
}

/// Writes `table` to `path` as Parquet, each recording in row groups of its own
/// ([`ShardWriter`]).
pub fn write_shard(path: &Path, table: &SensorTable) -> Result<WrittenShard> {
    let mut writer = ShardWriter::create(path, table)?;
    writer.append(table)?;
    writer.finish()
}

/// What a shard must contain, from the manifest.
#[derive(Debug, Clone, Copy)]
pub struct ShardLayout<'a> {
    /// Sensor kind.
    pub kind: SensorKind,
    /// Scalar channel names.
    pub channels: &'a [String],
    /// List columns: (name, width).
    pub lists: &'a [(String, usize)],
    /// Whether image columns follow.
    pub images: bool,
    /// Decode only `recording` and `t_ns` (what [`crate::store::check_table`] needs).
    pub stamps_only: bool,
}

fn downcast<'a, T: 'static>(
    batch: &'a RecordBatch,
    i: usize,
    path: &Path,
    what: &str,
) -> Result<&'a T> {
    batch.column(i).as_any().downcast_ref::<T>().ok_or_else(|| {
        Error::invalid(
            path,
            format!("column `{}` is not {what}", batch.schema().field(i).name()),
        )
    })
}

/// Reads a shard written by [`write_shard`], checking its columns against the manifest
/// and its row order.
pub fn read_shard(path: &Path, layout: &ShardLayout) -> Result<SensorTable> {
    read_shard_row_groups(path, layout, None)
}

/// Parsed footers of the shards read last, keyed by path, size and modification time.
///
/// A v2 footer describes every row group, one or more per recording, so parsing it costs
/// time linear in the recordings; a walk that reads a dataset recording by recording
/// would parse it once per recording, quadratic in all (inspecting the 1,656 recordings
/// of `synth --hours 80` took 47 s that way). The footer is the same bytes each time: it
/// is parsed once and shared. A file rewritten since (other size or time) is parsed again.
static FOOTERS: std::sync::Mutex<Vec<CachedFooter>> = std::sync::Mutex::new(Vec::new());

/// A parsed footer with what identifies its file: path, size, modification time.
type CachedFooter = (
    PathBuf,
    u64,
    Option<std::time::SystemTime>,
    ArrowReaderMetadata,
);

/// How many parsed footers [`FOOTERS`] keeps (a dataset has one shard per sensor).
const FOOTERS_KEPT: usize = 16;

/// The parsed footer of the Parquet file `file` at `path`, from [`FOOTERS`] when its size
/// and modification time are unchanged.
fn footer(path: &Path, file: &File) -> Result<ArrowReaderMetadata> {
    let meta = file.metadata().map_err(|e| Error::io(path, e))?;
    let (len, modified) = (meta.len(), meta.modified().ok());
    let mut cache = FOOTERS
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    if let Some((.., footer)) = cache
        .iter()
        .find(|(p, l, m, _)| p == path && *l == len && *m == modified)
    {
        return Ok(footer.clone());
    }
    let footer = ArrowReaderMetadata::load(file, ArrowReaderOptions::new())
        .map_err(|e| Error::invalid(path, format!("not a readable Parquet file: {e}")))?;
    cache.retain(|(p, ..)| p != path);
    if cache.len() >= FOOTERS_KEPT {
        cache.remove(0);
    }
    cache.push((path.to_path_buf(), len, modified, footer.clone()));
    Ok(footer)
}

/// A reader of the Parquet file at `path`, with its footer parsed once per process
/// ([`footer`]).
fn reader_builder(path: &Path) -> Result<ParquetRecordBatchReaderBuilder<File>> {
    let file = File::open(path).map_err(|e| Error::io(path, e))?;
    let footer = footer(path, &file)?;
    Ok(ParquetRecordBatchReaderBuilder::new_with_metadata(
        file, footer,
    ))
}

/// Number of rows of each row group of the Parquet file at `path`, from its footer (no
/// data is decoded).
pub fn row_group_rows(path: &Path) -> Result<Vec<u64>> {
    let builder = reader_builder(path)?;
    Ok(builder
        .metadata()
        .row_groups()
        .iter()
        .map(|g| g.num_rows().max(0) as u64)
        .collect())
}

/// Reads the row groups `row_groups` (all of them with `None`) of a shard written by
/// [`write_shard`], checking its columns against the manifest and its row order. With
/// `layout.stamps_only`, only the `recording` and `t_ns` columns are decoded: the table
/// has its recordings and stamps, and no channel values.
pub fn read_shard_row_groups(
    path: &Path,
    layout: &ShardLayout,
    row_groups: Option<Vec<usize>>,
) -> Result<SensorTable> {
    let bad = |m: String| Error::invalid(path, m);
    let mut builder = reader_builder(path)?.with_batch_size(ROW_GROUP_ROWS);
    if let Some(groups) = row_groups {
        let have = builder.metadata().num_row_groups();
        if let Some(g) = groups.iter().find(|&&g| g >= have) {
            return Err(bad(format!(
                "row group {g} does not exist (the file has {have}; dataset.json disagrees)"
            )));
        }
        builder = builder.with_row_groups(groups);
    }
    let mut table = SensorTable::new(layout.kind, layout.channels.to_vec());
    table.lists = layout
        .lists
        .iter()
        .map(|(name, width)| ListColumn {
            name: name.clone(),
            width: *width,
            values: Vec::new(),
        })
        .collect();
    if layout.images {
        table.images = Some(ImageColumn::new());
    }
    let mut expected: Vec<String> = table
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    // The file's columns are checked by name in the footer's schema, whatever is decoded.
    let file_columns: Vec<String> = builder
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    if file_columns != expected {
        return Err(bad(format!(
            "columns are {file_columns:?}, the manifest says {expected:?}"
        )));
    }
    if layout.stamps_only {
        let mask = ProjectionMask::roots(builder.parquet_schema(), [0, 1]);
        builder = builder.with_projection(mask);
        expected.truncate(2);
    }
    let reader = builder
        .build()
        .map_err(|e| bad(format!("not a readable Parquet file: {e}")))?;
    for batch in reader {
        let batch = batch.map_err(|e| bad(format!("reading Parquet: {e}")))?;
        let names: Vec<&String> = batch
            .schema_ref()
            .fields()
            .iter()
            .map(|f| f.name())
            .collect();
        if names
            .iter()
            .map(|n| n.as_str())
            .ne(expected.iter().map(String::as_str))
        {
            return Err(bad(format!(
                "columns are {names:?}, the manifest says {expected:?}"
            )));
        }
        if layout.stamps_only {
            append_stamps(&mut table, &batch, path)?;
        } else {
            append_batch(&mut table, &batch, path)?;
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

/// Appends the `recording` and `t_ns` columns of one record batch to `table`.
fn append_stamps(table: &mut SensorTable, batch: &RecordBatch, path: &Path) -> Result<()> {
    let ids: &StringArray = downcast(batch, 0, path, "Utf8")?;
    let t: &Int64Array = downcast(batch, 1, path, "Int64")?;
    append_recording_ids(table, ids, path)?;
    table.t_ns.extend_from_slice(t.values());
    Ok(())
}

/// Appends one record batch (columns already checked by name) to `table`.
fn append_batch(table: &mut SensorTable, batch: &RecordBatch, path: &Path) -> Result<()> {
    append_stamps(table, batch, path)?;
    let mut col = 2;
    for out in table.channels.iter_mut() {
        let values: &Float32Array = downcast(batch, col, path, "Float32")?;
        if values.null_count() > 0 {
            return Err(Error::invalid(
                path,
                format!(
                    "column `{}` has nulls",
                    batch.schema_ref().field(col).name()
                ),
            ));
        }
        out.extend_from_slice(values.values());
        col += 1;
    }
    for list in table.lists.iter_mut() {
        append_list(
            list,
            downcast(batch, col, path, "FixedSizeList<Float32>")?,
            path,
        )?;
        col += 1;
    }
    if let Some(img) = table.images.as_mut() {
        let data: &BinaryArray = downcast(batch, col, path, "Binary")?;
        let width: &UInt32Array = downcast(batch, col + 1, path, "UInt32")?;
        let height: &UInt32Array = downcast(batch, col + 2, path, "UInt32")?;
        let format: &StringArray = downcast(batch, col + 3, path, "Utf8")?;
        for r in 0..batch.num_rows() {
            img.push(
                data.value(r),
                width.value(r),
                height.value(r),
                format.value(r),
            );
        }
    }
    Ok(())
}

/// Extends the table's recording row ranges by the `recording` column of a batch whose
/// rows follow the table's; ids must not go back.
fn append_recording_ids(table: &mut SensorTable, ids: &StringArray, path: &Path) -> Result<()> {
    let offset = table.t_ns.len();
    for row in 0..ids.len() {
        let id = ids.value(row);
        match table.recordings.last_mut() {
            Some(last) if last.id == id => last.rows.end = offset + row + 1,
            Some(last) if last.id.as_str() > id => {
                return Err(Error::invalid(
                    path,
                    format!("rows not sorted by recording at row {}", offset + row),
                ))
            }
            _ => table.recordings.push(RecordingRows {
                id: id.to_string(),
                rows: offset + row..offset + row + 1,
            }),
        }
    }
    Ok(())
}

/// Appends a batch's fixed-size list column, which must have the manifest's width.
fn append_list(list: &mut ListColumn, arr: &FixedSizeListArray, path: &Path) -> Result<()> {
    let bad = |m: String| Error::invalid(path, m);
    if arr.value_length() as usize != list.width {
        return Err(bad(format!(
            "column `{}` has width {}, the manifest says {}",
            list.name,
            arr.value_length(),
            list.width
        )));
    }
    let values = arr
        .values()
        .as_any()
        .downcast_ref::<Float32Array>()
        .ok_or_else(|| bad(format!("column `{}` does not hold Float32", list.name)))?;
    let lo = arr.offset() * list.width;
    list.values
        .extend_from_slice(&values.values()[lo..lo + arr.len() * list.width]);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_and_images_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.parquet");
        let mut t = SensorTable::new(SensorKind::Spectrum, vec!["integration_ms".into()]);
        t.t_ns = vec![1, 2, 3];
        t.channels[0] = vec![10.0, 11.0, 12.0];
        t.recordings = vec![
            RecordingRows {
                id: "a".into(),
                rows: 0..2,
            },
            RecordingRows {
                id: "b".into(),
                rows: 2..3,
            },
        ];
        t.lists.push(ListColumn {
            name: "values".into(),
            width: 2,
            values: vec![0.1, 0.2, 0.3, 0.4, 0.5, 0.6],
        });
        let mut img = ImageColumn::default();
        for (i, d) in [b"abc".as_slice(), b"", b"xyzw"].iter().enumerate() {
            img.push(d, i as u32, 2 * i as u32, "png");
        }
        t.images = Some(img);
        write_shard(&path, &t).unwrap();
        let lists = vec![("values".to_string(), 2)];
        let layout = ShardLayout {
            kind: SensorKind::Spectrum,
            channels: &t.channel_names,
            lists: &lists,
            images: true,
            stamps_only: false,
        };
        assert_eq!(read_shard(&path, &layout).unwrap(), t);
    }

    /// The footer cache never serves a file rewritten since: a shard replaced at the same
    /// path is read as its new self, and the old footer is forgotten.
    #[test]
    fn a_rewritten_shard_is_read_with_its_new_footer() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("imu.parquet");
        let table = |n: usize| {
            let mut t = SensorTable::new(SensorKind::Imu, vec!["ax".into()]);
            t.t_ns = (0..n as i64).collect();
            t.channels[0] = (0..n).map(|i| i as f32).collect();
            t.recordings = vec![RecordingRows {
                id: "r".into(),
                rows: 0..n,
            }];
            t
        };
        let layout = ShardLayout {
            kind: SensorKind::Imu,
            channels: &["ax".to_string()],
            lists: &[],
            images: false,
            stamps_only: false,
        };
        write_shard(&path, &table(3)).unwrap();
        assert_eq!(read_shard(&path, &layout).unwrap(), table(3));
        assert_eq!(row_group_rows(&path).unwrap(), [3]);
        write_shard(&path, &table(70_000)).unwrap();
        assert_eq!(read_shard(&path, &layout).unwrap(), table(70_000));
        assert_eq!(row_group_rows(&path).unwrap(), [65_536, 4_464]);
        let cached = FOOTERS.lock().unwrap();
        assert_eq!(cached.iter().filter(|(p, ..)| p == &path).count(), 1);
    }
}
