//! Reading shards: the footer (parsed once per process and file), then the row groups of
//! the chosen recordings, checked against what the manifest says the shard holds.

use std::fs::File;
use std::path::{Path, PathBuf};

use arrow_array::{
    Array, BinaryArray, FixedSizeListArray, Float32Array, Int64Array, RecordBatch, StringArray,
    UInt32Array,
};
use arrow_schema::Schema;
use parquet::arrow::arrow_reader::{
    ArrowReaderMetadata, ArrowReaderOptions, ParquetRecordBatchReaderBuilder,
};
use parquet::arrow::ProjectionMask;

use super::{ImageColumn, ListColumn, RecordingRows, SensorTable, ShardLayout, ROW_GROUP_ROWS};
use crate::error::{Error, Result};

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

/// Reads a shard written by [`super::write_shard`], checking its columns against the manifest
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
/// [`super::write_shard`], checking its columns against the manifest and its row order.
/// With `layout.stamps_only`, only the `recording` and `t_ns` columns are decoded: the
/// table has its recordings and stamps, and no channel values.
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
    let mut table = empty_table(layout);
    let mut expected = column_names(&table.schema());
    // The file's columns are checked by name in the footer's schema, whatever is decoded.
    let file_columns = column_names(builder.schema());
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
        let names = column_names(batch.schema_ref());
        if names != expected {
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
    check_increasing(&table).map_err(bad)?;
    Ok(table)
}

/// An empty table with the columns `layout` names.
fn empty_table(layout: &ShardLayout) -> SensorTable {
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
    table
}

/// The column names of `schema`, in order.
fn column_names(schema: &Schema) -> Vec<String> {
    schema.fields().iter().map(|f| f.name().clone()).collect()
}

/// Refuses a recording whose times do not increase strictly.
fn check_increasing(table: &SensorTable) -> std::result::Result<(), String> {
    for rec in &table.recordings {
        if table.t_ns[rec.rows.clone()]
            .windows(2)
            .any(|w| w[0] >= w[1])
        {
            return Err(format!(
                "times of recording {:?} are not increasing",
                rec.id
            ));
        }
    }
    Ok(())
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
    use super::super::write_shard;
    use super::*;
    use crate::manifest::SensorKind;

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
