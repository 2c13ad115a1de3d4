//! The Parquet form of a prediction file: the writer (fixed settings, so the same set
//! always gives the same bytes) and a reader lenient about the integer, float and string
//! types other tools write.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use arrow_array::cast::AsArray;
use arrow_array::types::{
    Float32Type, Float64Type, Int16Type, Int32Type, Int64Type, Int8Type, UInt16Type, UInt32Type,
    UInt64Type, UInt8Type,
};
use arrow_array::{
    Array, ArrayRef, Float32Array, Int64Array, RecordBatch, StringArray, UInt32Array,
};
use arrow_schema::{DataType, Field, Schema, SchemaRef};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, ZstdLevel};
use parquet::errors::ParquetError;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;

use super::{
    assemble, io_err, probability_columns, probability_names, Columns, Integers, Prediction,
    PredictionSet, PredictionsMeta, Strings, META_BENCHMARK_ID, META_CLASSES,
    META_DATASET_CONTENT_HASH, META_MODEL, META_WINDOW_S, PROBABILITY_PREFIX,
};
use crate::error::{Error, Result};

/// Rows per Parquet row group when writing.
const ROW_GROUP_ROWS: usize = 64 * 1024;

/// Writes `set` to `path` as Parquet (ZSTD level 1), atomically, rows sorted by window
/// id. The `predicted` column is written when [`PredictionSet::decisions_given`], the
/// `p_<class>` columns when any row carries probabilities (rows without are null there).
/// Writer settings are fixed, so the same set gives the same bytes.
pub fn write_parquet(path: &Path, set: &PredictionSet) -> Result<()> {
    let with_probs = set.rows.iter().any(|r| r.probabilities.is_some());
    let mut order: Vec<usize> = (0..set.rows.len()).collect();
    order.sort_by_key(|&i| set.rows[i].window_id);
    let rows: Vec<&Prediction> = order.iter().map(|&i| &set.rows[i]).collect();
    if with_probs {
        check_probabilities(path, &set.meta.classes, &rows)?;
    }
    let schema = write_schema(set, with_probs);
    let batch = RecordBatch::try_new(schema.clone(), write_columns(set, with_probs, &rows))
        .map_err(|e| Error::format(path, format!("building Arrow batch: {e}")))?;
    let props = writer_properties(key_values(path, &set.meta)?);
    let parquet_err = |e: ParquetError| Error::format(path, format!("writing Parquet: {e}"));
    let mut writer = ArrowWriter::try_new(Vec::new(), schema, Some(props)).map_err(parquet_err)?;
    writer.write(&batch).map_err(parquet_err)?;
    let bytes = writer.into_inner().map_err(parquet_err)?;
    crate::write_atomic(path, &bytes)
}

/// Refuses probabilities without class names, or a row (in `rows` order) whose
/// probabilities are not one per class.
fn check_probabilities(path: &Path, classes: &[String], rows: &[&Prediction]) -> Result<()> {
    if classes.is_empty() {
        return Err(Error::format(
            path,
            "rows carry probabilities but the metadata names no classes",
        ));
    }
    for r in rows {
        if let Some(p) = &r.probabilities {
            if p.len() != classes.len() {
                return Err(Error::format(
                    path,
                    format!(
                        "window {}: {} probabilities for {} classes",
                        r.window_id,
                        p.len(),
                        classes.len()
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The Arrow schema a set is written with.
fn write_schema(set: &PredictionSet, with_probs: bool) -> SchemaRef {
    let mut fields = vec![
        Field::new("window_id", DataType::UInt32, false),
        Field::new("fold", DataType::UInt32, false),
        Field::new("recording", DataType::Utf8, true),
        Field::new("start_ns", DataType::Int64, true),
        Field::new("end_ns", DataType::Int64, true),
        Field::new("label", DataType::Utf8, true),
    ];
    if set.decisions_given {
        fields.push(Field::new("predicted", DataType::Utf8, true));
    }
    if with_probs {
        fields.extend(
            set.meta
                .classes
                .iter()
                .map(|c| Field::new(format!("{PROBABILITY_PREFIX}{c}"), DataType::Float32, true)),
        );
    }
    Arc::new(Schema::new(fields))
}

/// The columns of [`write_schema`] for `rows` (already in window id order).
fn write_columns(set: &PredictionSet, with_probs: bool, rows: &[&Prediction]) -> Vec<ArrayRef> {
    let mut columns: Vec<ArrayRef> = vec![
        Arc::new(UInt32Array::from_iter_values(
            rows.iter().map(|r| r.window_id),
        )),
        Arc::new(UInt32Array::from_iter_values(rows.iter().map(|r| r.fold))),
        Arc::new(StringArray::from_iter(
            rows.iter().map(|r| r.recording.as_deref()),
        )),
        Arc::new(Int64Array::from_iter(rows.iter().map(|r| r.start_ns))),
        Arc::new(Int64Array::from_iter(rows.iter().map(|r| r.end_ns))),
        Arc::new(StringArray::from_iter(
            rows.iter().map(|r| r.label.as_deref()),
        )),
    ];
    if set.decisions_given {
        columns.push(Arc::new(StringArray::from_iter(
            rows.iter().map(|r| r.predicted.as_deref()),
        )));
    }
    if with_probs {
        for c in 0..set.meta.classes.len() {
            columns.push(Arc::new(Float32Array::from_iter(
                rows.iter().map(|r| r.probabilities.as_ref().map(|p| p[c])),
            )));
        }
    }
    columns
}

/// The key-value metadata of `meta` (absent fields left out; the classes always given).
fn key_values(path: &Path, meta: &PredictionsMeta) -> Result<Vec<KeyValue>> {
    let mut kv = Vec::new();
    if let Some(v) = &meta.benchmark_id {
        kv.push(KeyValue::new(META_BENCHMARK_ID.into(), v.clone()));
    }
    if let Some(v) = &meta.dataset_content_hash {
        kv.push(KeyValue::new(META_DATASET_CONTENT_HASH.into(), v.clone()));
    }
    if let Some(v) = &meta.model {
        kv.push(KeyValue::new(META_MODEL.into(), v.clone()));
    }
    if let Some(v) = meta.window_s {
        let text = serde_json::to_string(&v)
            .map_err(|e| Error::format(path, format!("window_s {v}: {e}")))?;
        kv.push(KeyValue::new(META_WINDOW_S.into(), text));
    }
    kv.push(KeyValue::new(
        META_CLASSES.into(),
        serde_json::to_string(&meta.classes).expect("strings serialize"),
    ));
    Ok(kv)
}

/// The fixed writer settings, with `kv` as the file's metadata.
fn writer_properties(kv: Vec<KeyValue>) -> WriterProperties {
    WriterProperties::builder()
        .set_compression(Compression::ZSTD(
            ZstdLevel::try_new(1).expect("valid level"),
        ))
        .set_max_row_group_row_count(Some(ROW_GROUP_ROWS))
        .set_created_by(format!(
            "terrabench-leaderboards {}",
            env!("CARGO_PKG_VERSION")
        ))
        .set_key_value_metadata(Some(kv))
        .build()
}

/// Integer column values as `i128` (any Arrow integer type), or `None` for another type.
fn integers(col: &dyn Array) -> Option<Integers> {
    macro_rules! conv {
        ($t:ty) => {
            col.as_primitive_opt::<$t>()
                .map(|a| a.iter().map(|v| v.map(i128::from)).collect())
        };
    }
    match col.data_type() {
        DataType::Int8 => conv!(Int8Type),
        DataType::Int16 => conv!(Int16Type),
        DataType::Int32 => conv!(Int32Type),
        DataType::Int64 => conv!(Int64Type),
        DataType::UInt8 => conv!(UInt8Type),
        DataType::UInt16 => conv!(UInt16Type),
        DataType::UInt32 => conv!(UInt32Type),
        DataType::UInt64 => conv!(UInt64Type),
        _ => None,
    }
}

/// Float column values as `f64` (`float32` or `float64`), or `None` for another type.
fn floats(col: &dyn Array) -> Option<Vec<Option<f64>>> {
    match col.data_type() {
        DataType::Float32 => col
            .as_primitive_opt::<Float32Type>()
            .map(|a| a.iter().map(|v| v.map(f64::from)).collect()),
        DataType::Float64 => col
            .as_primitive_opt::<Float64Type>()
            .map(|a| a.iter().collect()),
        _ => None,
    }
}

/// String column values (utf8, large utf8, utf8 view, or a dictionary of those), or
/// `None` for another type.
fn strings(col: &dyn Array) -> Option<Strings> {
    let own = |v: Option<&str>| v.map(str::to_string);
    match col.data_type() {
        DataType::Utf8 => Some(col.as_string::<i32>().iter().map(own).collect()),
        DataType::LargeUtf8 => Some(col.as_string::<i64>().iter().map(own).collect()),
        DataType::Utf8View => Some(col.as_string_view().iter().map(own).collect()),
        DataType::Dictionary(_, _) => {
            let dict = col.as_any_dictionary_opt()?;
            let values = strings(dict.values().as_ref())?;
            let keys = dict.normalized_keys();
            Some(
                (0..col.len())
                    .map(|i| {
                        if col.is_null(i) {
                            None
                        } else {
                            values.get(keys[i]).cloned().flatten()
                        }
                    })
                    .collect(),
            )
        }
        _ => None,
    }
}

/// `e` as a message, with a hint when the file uses a codec this build leaves out.
fn parquet_message(e: &dyn std::fmt::Display) -> String {
    let m = e.to_string();
    if m.contains("Disabled feature") {
        format!("{m} (this build reads ZSTD-compressed or uncompressed Parquet: write with compression='zstd')")
    } else {
        m
    }
}

/// Reads a Parquet prediction file (see the module doc for the columns and what types
/// are accepted). Classes come from the `terrabench.classes` metadata, else from the
/// `p_<class>` column names in column order.
pub fn read_parquet(path: &Path) -> Result<PredictionSet> {
    let file = std::fs::File::open(path).map_err(io_err(path))?;
    let parquet_err = |e: ParquetError| {
        Error::format(
            path,
            format!("not a readable Parquet file: {}", parquet_message(&e)),
        )
    };
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).map_err(parquet_err)?;
    let kv: BTreeMap<String, String> = builder
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .map(|kv| {
            kv.iter()
                .filter_map(|k| k.value.clone().map(|v| (k.key.clone(), v)))
                .collect()
        })
        .unwrap_or_default();
    let schema = builder.schema().clone();
    let reader = builder.build().map_err(parquet_err)?;
    let batches = reader.map(|b| {
        b.map_err(|e| Error::format(path, format!("reading Parquet: {}", parquet_message(&e))))
    });
    read_batches(path, schema, &kv, batches)
}

/// Reads a prediction table from Arrow record batches of `schema` with key-value metadata
/// `kv` (a Parquet file's, or the schema metadata of a table handed over through the
/// Arrow C stream interface): the columns and checks of [`read_parquet`]. `source` names
/// the table in errors.
pub fn read_batches(
    source: &Path,
    schema: SchemaRef,
    kv: &BTreeMap<String, String>,
    batches: impl IntoIterator<Item = Result<RecordBatch>>,
) -> Result<PredictionSet> {
    let mut meta = read_meta(source, kv)?;
    let layout = Layout::of(source, schema, &mut meta)?;
    let mut cols = Columns::new(|n| layout.index(n).is_some(), layout.probabilities.len());
    for batch in batches {
        layout.append(source, &batch?, &mut cols)?;
    }
    assemble(source, meta, cols, |i| format!("row {i}"))
}

/// The [`PredictionsMeta`] of a file's key-value metadata.
fn read_meta(path: &Path, kv: &BTreeMap<String, String>) -> Result<PredictionsMeta> {
    Ok(PredictionsMeta {
        benchmark_id: kv.get(META_BENCHMARK_ID).cloned(),
        dataset_content_hash: kv.get(META_DATASET_CONTENT_HASH).cloned(),
        model: kv.get(META_MODEL).cloned(),
        window_s: kv
            .get(META_WINDOW_S)
            .map(|v| {
                v.trim().parse::<f64>().map_err(|_| {
                    Error::format(
                        path,
                        format!("metadata {META_WINDOW_S} {v:?} is not a number"),
                    )
                })
            })
            .transpose()?,
        classes: kv
            .get(META_CLASSES)
            .map(|v| {
                serde_json::from_str::<Vec<String>>(v).map_err(|e| {
                    Error::format(
                        path,
                        format!("metadata {META_CLASSES} is not a JSON list of strings: {e}"),
                    )
                })
            })
            .transpose()?
            .unwrap_or_default(),
    })
}

/// Where a file's columns are: its schema and the column of each role.
struct Layout {
    /// The file's Arrow schema.
    schema: SchemaRef,
    /// Column of `window_id`.
    window_id: usize,
    /// Column of `fold`.
    fold: usize,
    /// Column of each class's probability, in class order.
    probabilities: Vec<usize>,
}

impl Layout {
    /// Finds the columns of `schema`; the required ones must be there. Sets
    /// `meta.classes` to the classes of the probability columns.
    fn of(path: &Path, schema: SchemaRef, meta: &mut PredictionsMeta) -> Result<Layout> {
        let required = |name: &str| {
            schema
                .index_of(name)
                .map_err(|_| Error::format(path, format!("no {name} column")))
        };
        let (window_id, fold) = (required("window_id")?, required("fold")?);
        let found = probability_names(schema.fields().iter().map(|f| f.name().as_str()));
        let (classes, probabilities) = probability_columns(path, &meta.classes, &found)?;
        meta.classes = classes;
        Ok(Layout {
            schema,
            window_id,
            fold,
            probabilities,
        })
    }

    /// Index of the column `name`, when the file has one.
    fn index(&self, name: &str) -> Option<usize> {
        self.schema.index_of(name).ok()
    }

    /// Appends the values of `batch` to `cols`, refusing a column of the wrong type.
    fn append(&self, path: &Path, batch: &RecordBatch, cols: &mut Columns) -> Result<()> {
        let wrong_type = |name: &str, want: &str, got: &DataType| {
            Error::format(path, format!("column {name} is {got}, expected {want}"))
        };
        let int_col = |i: usize, name: &str| {
            let c = batch.column(i);
            integers(c.as_ref()).ok_or_else(|| wrong_type(name, "an integer", c.data_type()))
        };
        cols.window_id.extend(int_col(self.window_id, "window_id")?);
        cols.fold.extend(int_col(self.fold, "fold")?);
        for (name, dst) in cols.optional_integers() {
            if let (Some(i), Some(dst)) = (self.index(name), dst) {
                dst.extend(int_col(i, name)?);
            }
        }
        for (name, dst) in cols.optional_strings() {
            if let (Some(i), Some(dst)) = (self.index(name), dst) {
                let c = batch.column(i);
                dst.extend(
                    strings(c.as_ref()).ok_or_else(|| wrong_type(name, "utf8", c.data_type()))?,
                );
            }
        }
        for (k, &i) in self.probabilities.iter().enumerate() {
            let c = batch.column(i);
            let name = self.schema.field(i).name();
            cols.probabilities[k].extend(
                floats(c.as_ref())
                    .ok_or_else(|| wrong_type(name, "float32 or float64", c.data_type()))?,
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::read;
    use super::*;

    fn sample() -> PredictionSet {
        let classes: Vec<String> = ["asphalt", "grass", "gravel"].map(String::from).to_vec();
        let rows = (0..7u32)
            .rev()
            .map(|i| Prediction {
                window_id: i,
                fold: i % 2,
                recording: Some(format!("rec{}", i / 3)),
                start_ns: Some(i as i64 * 1_000_000_000),
                end_ns: Some(i as i64 * 1_000_000_000 + 500_000_000),
                label: Some(classes[i as usize % 3].clone()),
                predicted: if i == 4 {
                    None
                } else {
                    Some(classes[(i as usize + 1) % 3].clone())
                },
                probabilities: if i == 5 {
                    None
                } else {
                    Some(vec![0.25, 0.5, 0.25])
                },
            })
            .collect();
        PredictionSet {
            meta: PredictionsMeta {
                benchmark_id: Some("sha256:abc".into()),
                dataset_content_hash: Some("sha256:def".into()),
                model: Some("svm-paper001".into()),
                window_s: Some(1.5),
                classes,
            },
            rows,
            decisions_given: true,
        }
    }

    fn sorted(mut s: PredictionSet) -> PredictionSet {
        s.rows.sort_by_key(|r| r.window_id);
        s
    }

    #[test]
    fn parquet_round_trip_sorts_rows() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.parquet");
        let set = sample();
        write_parquet(&path, &set).unwrap();
        let back = read(&path).unwrap();
        assert_eq!(back, sorted(set));
        assert!(!dir.path().join("p.partial").exists());
    }

    #[test]
    fn parquet_round_trip_without_decisions_or_probabilities() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.parquet");
        let mut set = sorted(sample());
        set.decisions_given = false;
        for r in &mut set.rows {
            r.predicted = None;
            r.recording = None;
            r.start_ns = None;
        }
        write_parquet(&path, &set).unwrap();
        assert_eq!(read_parquet(&path).unwrap(), set);

        for r in &mut set.rows {
            r.probabilities = None;
        }
        set.decisions_given = true;
        write_parquet(&path, &set).unwrap();
        assert_eq!(read_parquet(&path).unwrap(), set);
    }

    #[test]
    fn same_set_gives_same_bytes() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a.parquet"), dir.path().join("b.parquet"));
        write_parquet(&a, &sample()).unwrap();
        // Row order does not matter: rows are written sorted.
        write_parquet(&b, &sorted(sample())).unwrap();
        assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    }

    #[test]
    fn wrong_probability_count_is_refused_on_write() {
        let dir = tempfile::tempdir().unwrap();
        let mut set = sample();
        set.rows[2].probabilities = Some(vec![1.0]);
        let e = write_parquet(&dir.path().join("p.parquet"), &set).unwrap_err();
        assert!(
            e.to_string().contains("1 probabilities for 3 classes"),
            "{e}"
        );
    }

    #[test]
    fn bad_parquet_inputs_are_errors() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.parquet");
        std::fs::write(&path, b"not parquet").unwrap();
        let e = read(&path).unwrap_err().to_string();
        assert!(e.contains("p.parquet") && e.contains("Parquet"), "{e}");

        let write = |fields: Vec<Field>, cols: Vec<ArrayRef>| {
            let schema = Arc::new(Schema::new(fields));
            let batch = RecordBatch::try_new(schema.clone(), cols).unwrap();
            let mut w = ArrowWriter::try_new(Vec::new(), schema, None).unwrap();
            w.write(&batch).unwrap();
            std::fs::write(&path, w.into_inner().unwrap()).unwrap();
        };
        // Int64 ids, Int32 folds and Float64 probabilities of one class `x`.
        let write_other_types = |ids: Vec<i64>, folds: Vec<Option<i32>>, p_x: Vec<f64>| {
            write(
                vec![
                    Field::new("window_id", DataType::Int64, false),
                    Field::new("fold", DataType::Int32, true),
                    Field::new("p_x", DataType::Float64, true),
                ],
                vec![
                    Arc::new(Int64Array::from(ids)),
                    Arc::new(arrow_array::Int32Array::from(folds)),
                    Arc::new(arrow_array::Float64Array::from(p_x)),
                ],
            )
        };
        // No fold column.
        write(
            vec![Field::new("window_id", DataType::UInt32, false)],
            vec![Arc::new(UInt32Array::from(vec![0u32]))],
        );
        let e = read(&path).unwrap_err().to_string();
        assert!(e.contains("no fold column"), "{e}");
        // Window id of the wrong type.
        write(
            vec![
                Field::new("window_id", DataType::Utf8, false),
                Field::new("fold", DataType::UInt32, false),
            ],
            vec![
                Arc::new(StringArray::from(vec!["0"])),
                Arc::new(UInt32Array::from(vec![0u32])),
            ],
        );
        let e = read(&path).unwrap_err().to_string();
        assert!(e.contains("column window_id is Utf8"), "{e}");
        // A null fold; Int64 ids and Float64 probabilities are accepted.
        write_other_types(vec![0, 1], vec![Some(0), None], vec![1.0, 1.0]);
        let e = read(&path).unwrap_err().to_string();
        assert!(e.contains("row 1: fold is null"), "{e}");
        write_other_types(vec![3], vec![Some(1)], vec![1.0]);
        let set = read(&path).unwrap();
        assert!(!set.decisions_given);
        assert_eq!(set.meta.classes, vec!["x"]);
        assert_eq!((set.rows[0].window_id, set.rows[0].fold), (3, 1));
        assert_eq!(set.rows[0].probabilities, Some(vec![1.0]));
    }
}
