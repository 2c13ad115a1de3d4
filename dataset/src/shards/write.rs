//! Writing shards: each recording's rows become row groups of their own, of at most
//! [`ROW_GROUP_ROWS`] rows, so a reader fetches one recording by reading only its row
//! groups. Row groups are encoded (and ZSTD-compressed) apart from the file, on any
//! thread ([`ShardEncoder`]), and appended to it in recording order ([`ShardWriter`]):
//! the bytes depend on the rows alone, never on how they were handed over or how many
//! threads encoded them, so the same data gives the same file whether it comes as one
//! table or one recording at a time.

use std::fs::File;
use std::io::BufWriter;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_schema::Schema;
use parquet::arrow::arrow_writer::{compute_leaves, ArrowColumnChunk, ArrowRowGroupWriterFactory};
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, ZstdLevel};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::ColumnPath;

use super::{for_each_ordered, RecordingRows, SensorTable, WrittenShard, ROW_GROUP_ROWS};
use crate::error::{Error, Result};
use crate::manifest::ShardRecording;
use terrabench_core::hash::HashingWriter;

/// Bytes buffered between the Parquet writer and the shard file.
const WRITE_BUFFER_BYTES: usize = 256 << 10;

/// How the row groups of one shard are encoded: its columns and the writer settings.
/// Shared by the threads that encode row groups at once ([`ShardWriter::encoder`]).
pub struct ShardEncoder {
    path: PathBuf,
    schema: Arc<Schema>,
    factory: ArrowRowGroupWriterFactory,
}

/// One row group, encoded: its row count and compressed column chunks.
struct EncodedGroup {
    rows: usize,
    chunks: Vec<ArrowColumnChunk>,
}

/// One recording's rows encoded as its row groups ([`ShardEncoder::encode`]), to be
/// appended by [`ShardWriter::write_encoded`].
pub struct EncodedRecording {
    id: String,
    groups: Vec<EncodedGroup>,
}

/// The row ranges of the row groups of `rows`: [`ROW_GROUP_ROWS`] each, the last shorter.
fn group_ranges(rows: Range<usize>) -> impl Iterator<Item = Range<usize>> {
    rows.clone()
        .step_by(ROW_GROUP_ROWS)
        .map(move |start| start..(start + ROW_GROUP_ROWS).min(rows.end))
}

impl ShardEncoder {
    /// Encodes rows `rows` of `table`, all of recording `id` and at most
    /// [`ROW_GROUP_ROWS`], as one row group.
    fn encode_group(
        &self,
        table: &SensorTable,
        id: &str,
        rows: Range<usize>,
    ) -> Result<EncodedGroup> {
        let columns = table.columns(id, rows.clone())?;
        let failed = |e| write_error(&self.path, e);
        // The row group's index only matters to encrypted files, which shards are not.
        let mut writers = self.factory.create_column_writers(0).map_err(failed)?;
        let mut leaf = 0;
        for (field, column) in self.schema.fields().iter().zip(&columns) {
            for part in compute_leaves(field, column).map_err(failed)? {
                writers[leaf].write(&part).map_err(failed)?;
                leaf += 1;
            }
        }
        let chunks = writers
            .into_iter()
            .map(|w| w.close())
            .collect::<std::result::Result<_, _>>()
            .map_err(failed)?;
        Ok(EncodedGroup {
            rows: rows.len(),
            chunks,
        })
    }

    /// Encodes the rows of recording `rec` of `table` (a table with the shard's columns)
    /// as its row groups. Safe to call from many threads at once.
    pub fn encode(&self, table: &SensorTable, rec: &RecordingRows) -> Result<EncodedRecording> {
        self.check_columns(table)?;
        let groups = group_ranges(rec.rows.clone())
            .map(|rows| self.encode_group(table, &rec.id, rows))
            .collect::<Result<_>>()?;
        Ok(EncodedRecording {
            id: rec.id.clone(),
            groups,
        })
    }

    /// Refuses a table whose columns are not the shard's: a caller's bug.
    fn check_columns(&self, table: &SensorTable) -> Result<()> {
        if table.schema() != self.schema {
            return Err(Error::Internal(format!(
                "{}: {} table with other columns than the shard's",
                self.path.display(),
                table.kind
            )));
        }
        Ok(())
    }
}

/// Writes a shard recording by recording, in recording id order ([`ShardWriter::append`],
/// or [`ShardEncoder::encode`] on other threads then [`ShardWriter::write_encoded`]),
/// hashing the bytes as they go to the file.
pub struct ShardWriter {
    encoder: Arc<ShardEncoder>,
    file: SerializedFileWriter<HashingWriter<BufWriter<File>>>,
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
                ZstdLevel::try_new(1).expect("1 is a valid zstd level"),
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
        // Large writes: the Parquet writer's own buffer is 8 KiB, one system call each.
        let file = BufWriter::with_capacity(WRITE_BUFFER_BYTES, file);
        // The Arrow writer sets the file up (the Arrow schema in its metadata); its row
        // groups are then written through the parts it is made of.
        let (file, factory) = ArrowWriter::try_new(
            HashingWriter::new(file),
            schema.clone(),
            Some(props.build()),
        )
        .and_then(ArrowWriter::into_serialized_writer)
        .map_err(|e| write_error(path, e))?;
        Ok(ShardWriter {
            encoder: Arc::new(ShardEncoder {
                path: path.to_path_buf(),
                schema,
                factory,
            }),
            file,
            index: Vec::new(),
            rows: 0,
        })
    }

    /// The encoder of this shard's row groups, for threads that encode recordings while
    /// earlier ones are written.
    pub fn encoder(&self) -> Arc<ShardEncoder> {
        Arc::clone(&self.encoder)
    }

    /// Appends every recording of `table` (same columns as the layout the writer was
    /// created with), each as its own row groups, encoded on rayon's threads. Recording
    /// ids must come in increasing order across calls.
    pub fn append(&mut self, table: &SensorTable) -> Result<()> {
        self.encoder.check_columns(table)?;
        let encoder = self.encoder();
        let groups: Vec<(&RecordingRows, Range<usize>)> = table
            .recordings
            .iter()
            .flat_map(|rec| group_ranges(rec.rows.clone()).map(move |rows| (rec, rows)))
            .collect();
        let window = 2 * rayon::current_num_threads();
        let mut current: Option<&str> = None;
        for_each_ordered(
            &groups,
            window,
            |(rec, rows)| (*rec, encoder.encode_group(table, &rec.id, rows.clone())),
            |(rec, group)| {
                if current != Some(rec.id.as_str()) {
                    self.begin_recording(&rec.id)?;
                    current = Some(&rec.id);
                }
                self.write_group(group?)
            },
        )
    }

    /// Appends one recording encoded by [`ShardEncoder::encode`]; it must come after the
    /// recordings written so far in id order.
    pub fn write_encoded(&mut self, rec: EncodedRecording) -> Result<()> {
        if rec.groups.is_empty() {
            return Ok(());
        }
        self.begin_recording(&rec.id)?;
        for group in rec.groups {
            self.write_group(group)?;
        }
        Ok(())
    }

    /// Starts the index entry of recording `id`, which must sort after the last one.
    fn begin_recording(&mut self, id: &str) -> Result<()> {
        if let Some(last) = self.index.last() {
            if last.recording.as_str() >= id {
                return Err(Error::Internal(format!(
                    "{}: recording {id:?} written after {:?}: recordings must come in id order",
                    self.encoder.path.display(),
                    last.recording
                )));
            }
        }
        let groups = self.file.flushed_row_groups().len() as u64;
        self.index.push(ShardRecording {
            recording: id.to_string(),
            row_groups: (groups, groups),
            rows: (self.rows, self.rows),
        });
        Ok(())
    }

    /// Writes one row group of the recording begun last.
    fn write_group(&mut self, group: EncodedGroup) -> Result<()> {
        let failed = |e| write_error(&self.encoder.path, e);
        let mut row_group = self.file.next_row_group().map_err(failed)?;
        for chunk in group.chunks {
            chunk.append_to_row_group(&mut row_group).map_err(failed)?;
        }
        row_group.close().map_err(failed)?;
        self.rows += group.rows as u64;
        let entry = self
            .index
            .last_mut()
            .expect("begin_recording comes before the recording's row groups");
        entry.row_groups.1 += 1;
        entry.rows.1 = self.rows;
        Ok(())
    }

    /// Writes the footer and returns what was written. The file is not synced to disk
    /// here: shards are written inside an output's staging folder, and publishing it
    /// flushes every file of the folder at once.
    pub fn finish(self) -> Result<WrittenShard> {
        let path = self.encoder.path.clone();
        let hashed = self.file.into_inner().map_err(|e| write_error(&path, e))?;
        let (file, bytes, sha256) = hashed.finish();
        file.into_inner()
            .map_err(|e| Error::io(&path, e.into_error()))?;
        Ok(WrittenShard {
            rows: self.rows,
            bytes,
            sha256,
            index: self.index,
        })
    }
}

/// Finishes every writer ([`ShardWriter::finish`]) at once, so their footers are encoded
/// and written side by side; the shards come back in `writers`' order, or the first
/// error in that order.
pub fn finish_all(writers: Vec<ShardWriter>) -> Result<Vec<WrittenShard>> {
    use rayon::prelude::*;
    let finished: Vec<Result<WrittenShard>> =
        writers.into_par_iter().map(ShardWriter::finish).collect();
    finished.into_iter().collect()
}

/// An error of the Parquet writer on `path`.
fn write_error(path: &Path, e: parquet::errors::ParquetError) -> Error {
    Error::WriteParquet {
        path: path.to_path_buf(),
        source: e,
    }
}

/// Writes `table` to `path` as Parquet, each recording in row groups of its own
/// ([`ShardWriter`]).
pub fn write_shard(path: &Path, table: &SensorTable) -> Result<WrittenShard> {
    let mut writer = ShardWriter::create(path, table)?;
    writer.append(table)?;
    writer.finish()
}
