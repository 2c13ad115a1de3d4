//! Parquet shards: one Arrow table per sensor kind at its native rate.
//!
//! Columns: `recording` (Utf8), `t_ns` (Int64, nanoseconds), then one Float32 column per
//! scalar channel, then one `FixedSizeList<Float32>` column per list (a spectrum's
//! `values`, `dark`, `light`), then for images `data` (Binary, the encoded file),
//! `width`, `height` (UInt32) and `format` (Utf8). Rows are sorted by (recording, t_ns).
//! Files are ZSTD-compressed; writer settings are fixed so the same table gives the same
//! bytes.
//!
//! Writing ([`ShardWriter`], `write`) encodes row groups on rayon's threads and appends
//! them to the file in order (`pipeline`), so the bytes do not depend on how many threads
//! there are; reading (`read`) decodes the row groups of chosen recordings.

mod pipeline;
mod read;
mod to_arrow;
mod write;

use std::ops::Range;
use std::sync::Arc;

use arrow_array::{
    ArrayRef, BinaryArray, DictionaryArray, FixedSizeListArray, Float32Array, Int32Array,
    Int64Array, StringArray, UInt32Array,
};
use arrow_schema::{DataType, Field, Schema};

use crate::error::{Error, Result};
use crate::manifest::{SensorKind, ShardRecording};

pub(crate) use pipeline::for_each_ordered;
pub use read::{read_shard, read_shard_row_groups, row_group_rows};
pub use write::{finish_all, write_shard, EncodedRecording, ShardEncoder, ShardWriter};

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

    /// Appends the rows of recording `id`, at times `t_ns`, and returns them; their
    /// channel, list and image values are the caller's to append.
    pub fn append_rows(&mut self, id: &str, t_ns: impl IntoIterator<Item = i64>) -> Range<usize> {
        let start = self.t_ns.len();
        self.t_ns.extend(t_ns);
        let rows = start..self.t_ns.len();
        self.recordings.push(RecordingRows {
            id: id.to_string(),
            rows: rows.clone(),
        });
        rows
    }

    /// The Arrow schema of the table's shard: its columns in file order.
    pub(crate) fn schema(&self) -> Arc<Schema> {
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

    /// Arrow columns of rows `rows`, all of recording `id`. A list column whose values
    /// do not fill its rows is a broken table (a bug of whoever built it), an error.
    fn columns(&self, id: &str, rows: Range<usize>) -> Result<Vec<ArrayRef>> {
        let (start, end) = (rows.start, rows.end);
        // The `recording` column is Utf8 in the file; handed to the writer as a one-value
        // dictionary, its value is interned once instead of once per row (same bytes).
        let ids = DictionaryArray::new(
            Int32Array::from(vec![0; end - start]),
            Arc::new(StringArray::from_iter_values([id])),
        );
        let mut columns: Vec<ArrayRef> = vec![
            Arc::new(ids),
            Arc::new(Int64Array::from(self.t_ns[rows.clone()].to_vec())),
        ];
        for ch in &self.channels {
            columns.push(Arc::new(Float32Array::from(ch[rows.clone()].to_vec())));
        }
        for list in &self.lists {
            let item = Arc::new(Field::new("item", DataType::Float32, false));
            let values = list
                .values
                .get(start * list.width..end * list.width)
                .ok_or_else(|| {
                    Error::Internal(format!(
                        "{} table: list `{}` holds {} values, too few for {end} rows of {}",
                        self.kind,
                        list.name,
                        list.values.len(),
                        list.width
                    ))
                })?;
            let array = FixedSizeListArray::try_new(
                item,
                list.width as i32,
                Arc::new(Float32Array::from(values.to_vec())),
                None,
            )
            .map_err(|e| {
                Error::Internal(format!("{} table: list `{}`: {e}", self.kind, list.name))
            })?;
            columns.push(Arc::new(array));
        }
        if let Some(img) = &self.images {
            let data: BinaryArray = rows.clone().map(|r| Some(img.data(r))).collect();
            columns.push(Arc::new(data));
            columns.push(Arc::new(UInt32Array::from(
                img.width[rows.clone()].to_vec(),
            )));
            columns.push(Arc::new(UInt32Array::from(
                img.height[rows.clone()].to_vec(),
            )));
            columns.push(Arc::new(StringArray::from_iter_values(
                img.format[rows].iter(),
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

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A spectrum table of two recordings (three rows) with a channel, a list of width 2
    /// and images.
    pub(crate) fn sample_table() -> SensorTable {
        let mut t = SensorTable::new(SensorKind::Spectrum, vec!["integration_ms".into()]);
        t.append_rows("a", [1, 2]);
        t.append_rows("b", [3]);
        t.channels[0] = vec![10.0, 11.0, 12.0];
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
        t
    }

    #[test]
    fn lists_and_images_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.parquet");
        let t = sample_table();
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

    #[test]
    fn a_list_short_of_its_rows_is_an_error_not_a_panic() {
        let dir = tempfile::tempdir().unwrap();
        let mut t = SensorTable::new(SensorKind::Spectrum, Vec::new());
        t.append_rows("a", [1, 2]);
        t.lists.push(ListColumn {
            name: "values".into(),
            width: 2,
            values: vec![0.1, 0.2, 0.3],
        });
        let e = write_shard(&dir.path().join("s.parquet"), &t).unwrap_err();
        assert!(matches!(e, Error::Internal(_)), "{e}");
    }
}
