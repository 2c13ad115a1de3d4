//! Prediction files (Parquet; documented in `docs/results-format.md`): one row per test
//! window: `window_id` u32, `fold` u32, `recording` utf8, `start_ns` i64, `end_ns` i64,
//! `label` utf8 (true class, checked against the truth), `predicted` utf8 nullable (null =
//! the model declined), then one float column `p_<class>` per class (nullable as a whole:
//! a file may carry only labels). Key-value metadata `terrabench.benchmark_id`,
//! `terrabench.dataset_content_hash`, `terrabench.model`, `terrabench.window_s`,
//! `terrabench.classes` (JSON list) identify what the file is for. Rows are written sorted
//! by window id; readers accept any order.
//!
//! A file without a `predicted` column gives probabilities only; its decisions are their
//! argmax ([`PredictionSet::decisions_given`]). Readers are lenient about what other
//! tools write (signed or 64-bit integer ids, `float64` probabilities, large or
//! dictionary-encoded strings, optional columns left out); a CSV with the same columns is
//! accepted for hand-made submissions. Whether the rows are *right* (every window once,
//! probabilities a distribution) is [`crate::evaluate`]'s job, not the reader's.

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
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, ZstdLevel};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Metadata key of [`PredictionsMeta::benchmark_id`].
pub const META_BENCHMARK_ID: &str = "terrabench.benchmark_id";
/// Metadata key of [`PredictionsMeta::dataset_content_hash`].
pub const META_DATASET_CONTENT_HASH: &str = "terrabench.dataset_content_hash";
/// Metadata key of [`PredictionsMeta::model`].
pub const META_MODEL: &str = "terrabench.model";
/// Metadata key of [`PredictionsMeta::window_s`] (a JSON number).
pub const META_WINDOW_S: &str = "terrabench.window_s";
/// Metadata key of [`PredictionsMeta::classes`] (a JSON list of strings).
pub const META_CLASSES: &str = "terrabench.classes";

/// Prefix of the probability columns (`p_<class>`).
pub const PROBABILITY_PREFIX: &str = "p_";

/// Rows per Parquet row group when writing.
const ROW_GROUP_ROWS: usize = 64 * 1024;

/// What a prediction file says it is for (Parquet key-value metadata).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PredictionsMeta {
    /// Benchmark id the predictions were made for.
    pub benchmark_id: Option<String>,
    /// Content hash of the dataset the model saw.
    pub dataset_content_hash: Option<String>,
    /// Model name.
    pub model: Option<String>,
    /// Window length (s).
    pub window_s: Option<f64>,
    /// Class names, in the order of the probability columns.
    pub classes: Vec<String>,
}

/// One window's prediction.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// Window id (see [`crate::truth::TruthWindow::id`]).
    pub window_id: u32,
    /// Fold the prediction belongs to.
    pub fold: u32,
    /// Recording (informative; checked against the truth when present).
    pub recording: Option<String>,
    /// Window start (ns), when present.
    pub start_ns: Option<i64>,
    /// Window end (ns), when present.
    pub end_ns: Option<i64>,
    /// True class name as the producer saw it (checked against the truth when present).
    pub label: Option<String>,
    /// Decision: a class name, or `None` where the model declined (or gave only
    /// probabilities; then the decision is their argmax).
    pub predicted: Option<String>,
    /// Probability per class, in [`PredictionsMeta::classes`] order, when given.
    pub probabilities: Option<Vec<f32>>,
}

/// A whole prediction file.
#[derive(Debug, Clone, PartialEq)]
pub struct PredictionSet {
    /// Metadata.
    pub meta: PredictionsMeta,
    /// Rows.
    pub rows: Vec<Prediction>,
    /// True when the file has a `predicted` column: a null there is a declined window.
    /// False when it has none: each row's decision is the argmax of its probabilities.
    pub decisions_given: bool,
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Reads a prediction file, Parquet (`.parquet`) or CSV (`.csv`), by its extension.
pub fn read(path: &Path) -> Result<PredictionSet> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("parquet") => read_parquet(path),
        Some("csv") => read_csv(path),
        _ => Err(Error::format(
            path,
            "not a prediction file: the name must end in .parquet or .csv",
        )),
    }
}

/// Writes `set` to `path` as Parquet (ZSTD level 1), atomically, rows sorted by window
/// id. The `predicted` column is written when [`PredictionSet::decisions_given`], the
/// `p_<class>` columns when any row carries probabilities (rows without are null there).
/// Writer settings are fixed, so the same set gives the same bytes.
pub fn write_parquet(path: &Path, set: &PredictionSet) -> Result<()> {
    let classes = &set.meta.classes;
    let with_probs = set.rows.iter().any(|r| r.probabilities.is_some());
    if with_probs && classes.is_empty() {
        return Err(Error::format(
            path,
            "rows carry probabilities but the metadata names no classes",
        ));
    }
    let mut order: Vec<usize> = (0..set.rows.len()).collect();
    order.sort_by_key(|&i| set.rows[i].window_id);
    if with_probs {
        for &i in &order {
            let r = &set.rows[i];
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
    }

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
            classes
                .iter()
                .map(|c| Field::new(format!("{PROBABILITY_PREFIX}{c}"), DataType::Float32, true)),
        );
    }
    let schema = Arc::new(Schema::new(fields));

    let rows: Vec<&Prediction> = order.iter().map(|&i| &set.rows[i]).collect();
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
        for c in 0..classes.len() {
            columns.push(Arc::new(Float32Array::from_iter(
                rows.iter().map(|r| r.probabilities.as_ref().map(|p| p[c])),
            )));
        }
    }
    let batch = RecordBatch::try_new(schema.clone(), columns)
        .map_err(|e| Error::format(path, format!("building Arrow batch: {e}")))?;

    let mut kv = Vec::new();
    let meta = &set.meta;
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
        serde_json::to_string(classes).expect("strings serialize"),
    ));
    let props = WriterProperties::builder()
        .set_compression(Compression::ZSTD(
            ZstdLevel::try_new(1).expect("valid level"),
        ))
        .set_max_row_group_row_count(Some(ROW_GROUP_ROWS))
        .set_created_by(format!(
            "terrabench-leaderboards {}",
            env!("CARGO_PKG_VERSION")
        ))
        .set_key_value_metadata(Some(kv))
        .build();

    let parquet_err =
        |e: parquet::errors::ParquetError| Error::format(path, format!("writing Parquet: {e}"));
    let mut writer = ArrowWriter::try_new(Vec::new(), schema, Some(props)).map_err(parquet_err)?;
    writer.write(&batch).map_err(parquet_err)?;
    let bytes = writer.into_inner().map_err(parquet_err)?;
    crate::write_atomic(path, &bytes)
}

/// Integer column values as `i128` (any Arrow integer type), or `None` for another type.
fn integers(col: &dyn Array) -> Option<Vec<Option<i128>>> {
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
fn strings(col: &dyn Array) -> Option<Vec<Option<String>>> {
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

/// The columns of a prediction file, by role, whatever the source format.
#[derive(Default)]
struct Columns {
    window_id: Vec<Option<i128>>,
    fold: Vec<Option<i128>>,
    recording: Option<Vec<Option<String>>>,
    start_ns: Option<Vec<Option<i128>>>,
    end_ns: Option<Vec<Option<i128>>>,
    label: Option<Vec<Option<String>>>,
    predicted: Option<Vec<Option<String>>>,
    /// One per class, in class order.
    probabilities: Vec<Vec<Option<f64>>>,
}

/// Orders the `p_<class>` columns found (`found`: class name → column index) by
/// `classes`, or by the found order when `classes` is empty; returns the class names and
/// the column index of each.
fn probability_columns(
    path: &Path,
    classes: &[String],
    found: &[(String, usize)],
) -> Result<(Vec<String>, Vec<usize>)> {
    if classes.is_empty() {
        return Ok(found.iter().cloned().unzip());
    }
    if found.is_empty() {
        return Ok((classes.to_vec(), Vec::new()));
    }
    let by_name: BTreeMap<&str, usize> = found.iter().map(|(c, i)| (c.as_str(), *i)).collect();
    let mut idx = Vec::with_capacity(classes.len());
    for c in classes {
        let i = by_name.get(c.as_str()).ok_or_else(|| {
            Error::format(
                path,
                format!("class {c:?} of the metadata has no column {PROBABILITY_PREFIX}{c}"),
            )
        })?;
        idx.push(*i);
    }
    if let Some((c, _)) = found.iter().find(|(c, _)| !classes.contains(c)) {
        return Err(Error::format(
            path,
            format!(
                "column {PROBABILITY_PREFIX}{c} is not one of the metadata's classes {classes:?}"
            ),
        ));
    }
    Ok((classes.to_vec(), idx))
}

/// Builds the rows from role columns; `row_name` says how to name row `i` in messages
/// ("row 3" for Parquet, "line 5" for CSV).
fn assemble(
    path: &Path,
    meta: PredictionsMeta,
    cols: Columns,
    row_name: impl Fn(usize) -> String,
) -> Result<PredictionSet> {
    let n = cols.window_id.len();
    let bad = |i: usize, what: String| Error::format(path, format!("{}: {what}", row_name(i)));
    let u32_of = |i: usize, name: &str, v: Option<i128>| -> Result<u32> {
        let v = v.ok_or_else(|| bad(i, format!("{name} is null")))?;
        u32::try_from(v).map_err(|_| bad(i, format!("{name} {v} is not in 0..=4294967295")))
    };
    let i64_of = |i: usize, name: &str, v: Option<i128>| -> Result<Option<i64>> {
        v.map(|v| i64::try_from(v).map_err(|_| bad(i, format!("{name} {v} does not fit i64"))))
            .transpose()
    };
    let decisions_given = cols.predicted.is_some();
    let mut rows = Vec::with_capacity(n);
    for i in 0..n {
        let window_id = u32_of(i, "window_id", cols.window_id[i])?;
        let fold = u32_of(i, "fold", cols.fold[i])?;
        let start_ns = i64_of(i, "start_ns", cols.start_ns.as_ref().and_then(|c| c[i]))?;
        let end_ns = i64_of(i, "end_ns", cols.end_ns.as_ref().and_then(|c| c[i]))?;
        let probabilities = if cols.probabilities.is_empty() {
            None
        } else {
            let vals: Vec<Option<f64>> = cols.probabilities.iter().map(|c| c[i]).collect();
            match vals.iter().filter(|v| v.is_none()).count() {
                0 => Some(vals.iter().map(|v| v.unwrap_or(0.0) as f32).collect()),
                k if k == vals.len() => None,
                k => {
                    return Err(bad(
                        i,
                        format!(
                            "{k} of {} probabilities are null (give all or none)",
                            vals.len()
                        ),
                    ))
                }
            }
        };
        let s = |c: &Option<Vec<Option<String>>>| c.as_ref().and_then(|c| c[i].clone());
        rows.push(Prediction {
            window_id,
            fold,
            recording: s(&cols.recording),
            start_ns,
            end_ns,
            label: s(&cols.label),
            predicted: s(&cols.predicted),
            probabilities,
        });
    }
    Ok(PredictionSet {
        meta,
        rows,
        decisions_given,
    })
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
    let parquet_err = |e: parquet::errors::ParquetError| {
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
    let mut meta = PredictionsMeta {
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
    };
    let schema = builder.schema().clone();
    let index = |name: &str| schema.index_of(name).ok();
    let required =
        |name: &str| index(name).ok_or_else(|| Error::format(path, format!("no {name} column")));
    let (id_col, fold_col) = (required("window_id")?, required("fold")?);
    let found: Vec<(String, usize)> = schema
        .fields()
        .iter()
        .enumerate()
        .filter_map(|(i, f)| {
            f.name()
                .strip_prefix(PROBABILITY_PREFIX)
                .map(|c| (c.to_string(), i))
        })
        .collect();
    let (classes, prob_cols) = probability_columns(path, &meta.classes, &found)?;
    meta.classes = classes;

    let reader = builder.build().map_err(parquet_err)?;
    let mut cols = Columns {
        recording: index("recording").map(|_| Vec::new()),
        start_ns: index("start_ns").map(|_| Vec::new()),
        end_ns: index("end_ns").map(|_| Vec::new()),
        label: index("label").map(|_| Vec::new()),
        predicted: index("predicted").map(|_| Vec::new()),
        probabilities: vec![Vec::new(); prob_cols.len()],
        ..Columns::default()
    };
    let wrong_type = |name: &str, want: &str, got: &DataType| {
        Error::format(path, format!("column {name} is {got}, expected {want}"))
    };
    for batch in reader {
        let batch = batch.map_err(|e| {
            Error::format(path, format!("reading Parquet: {}", parquet_message(&e)))
        })?;
        let int_col = |i: usize, name: &str| {
            let c = batch.column(i);
            integers(c.as_ref()).ok_or_else(|| wrong_type(name, "an integer", c.data_type()))
        };
        let str_col = |name: &str| -> Result<Option<Vec<Option<String>>>> {
            index(name)
                .map(|i| {
                    let c = batch.column(i);
                    strings(c.as_ref()).ok_or_else(|| wrong_type(name, "utf8", c.data_type()))
                })
                .transpose()
        };
        cols.window_id.extend(int_col(id_col, "window_id")?);
        cols.fold.extend(int_col(fold_col, "fold")?);
        for (name, dst) in [
            ("start_ns", &mut cols.start_ns),
            ("end_ns", &mut cols.end_ns),
        ] {
            if let (Some(i), Some(dst)) = (index(name), dst.as_mut()) {
                dst.extend(int_col(i, name)?);
            }
        }
        for (name, dst) in [
            ("recording", &mut cols.recording),
            ("label", &mut cols.label),
            ("predicted", &mut cols.predicted),
        ] {
            if let (Some(v), Some(dst)) = (str_col(name)?, dst.as_mut()) {
                dst.extend(v);
            }
        }
        for (k, &i) in prob_cols.iter().enumerate() {
            let c = batch.column(i);
            let name = schema.field(i).name();
            cols.probabilities[k].extend(
                floats(c.as_ref())
                    .ok_or_else(|| wrong_type(name, "float32 or float64", c.data_type()))?,
            );
        }
    }
    assemble(path, meta, cols, |i| format!("row {i}"))
}

/// Splits one CSV line into fields: commas separate, double quotes enclose a field that
/// holds commas, `""` inside quotes is a quote.
fn csv_fields(line: &str) -> std::result::Result<Vec<String>, String> {
    let mut fields = Vec::new();
    let mut cur = String::new();
    let mut chars = line.chars().peekable();
    let mut quoted = false;
    while let Some(ch) = chars.next() {
        match (quoted, ch) {
            (true, '"') if chars.peek() == Some(&'"') => {
                chars.next();
                cur.push('"');
            }
            (true, '"') => quoted = false,
            (true, c) => cur.push(c),
            (false, '"') if cur.is_empty() => quoted = true,
            (false, ',') => fields.push(std::mem::take(&mut cur)),
            (false, c) => cur.push(c),
        }
    }
    if quoted {
        return Err("unterminated quoted field".into());
    }
    fields.push(cur);
    Ok(fields)
}

/// Reads a CSV prediction file: a header naming `window_id`, `fold`, optionally `label`,
/// `predicted`, `recording`, `start_ns`, `end_ns`, and `p_<class>` columns (the classes,
/// in column order); one row per window; an empty field is a null. A CSV carries no
/// metadata, so only the classes are known. Errors name the file and the 1-based line.
pub fn read_csv(path: &Path) -> Result<PredictionSet> {
    let text = std::fs::read_to_string(path).map_err(io_err(path))?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
        .filter(|(_, l)| !l.trim().is_empty());
    let (hline, header) = lines
        .next()
        .ok_or_else(|| Error::format(path, "empty file (no header)"))?;
    let header: Vec<String> = csv_fields(header)
        .map_err(|e| Error::format(path, format!("line {hline}: {e}")))?
        .into_iter()
        .map(|h| h.trim().to_string())
        .collect();
    let index = |name: &str| header.iter().position(|h| h == name);
    let required = |name: &str| {
        index(name).ok_or_else(|| {
            Error::format(
                path,
                format!("line {hline}: the header has no {name} column"),
            )
        })
    };
    let (id_col, fold_col) = (required("window_id")?, required("fold")?);
    let found: Vec<(String, usize)> = header
        .iter()
        .enumerate()
        .filter_map(|(i, h)| {
            h.strip_prefix(PROBABILITY_PREFIX)
                .map(|c| (c.to_string(), i))
        })
        .collect();
    let (classes, prob_cols) = probability_columns(path, &[], &found)?;
    let mut cols = Columns {
        recording: index("recording").map(|_| Vec::new()),
        start_ns: index("start_ns").map(|_| Vec::new()),
        end_ns: index("end_ns").map(|_| Vec::new()),
        label: index("label").map(|_| Vec::new()),
        predicted: index("predicted").map(|_| Vec::new()),
        probabilities: vec![Vec::new(); prob_cols.len()],
        ..Columns::default()
    };
    let mut line_of = Vec::new();
    for (ln, line) in lines {
        let bad = |what: String| Error::format(path, format!("line {ln}: {what}"));
        let fields = csv_fields(line).map_err(bad)?;
        if fields.len() != header.len() {
            return Err(bad(format!(
                "{} fields, the header has {}",
                fields.len(),
                header.len()
            )));
        }
        let field = |i: usize| Some(fields[i].trim()).filter(|f| !f.is_empty());
        let int = |i: usize| -> Result<Option<i128>> {
            field(i)
                .map(|f| {
                    f.parse::<i128>()
                        .map_err(|_| bad(format!("{} {f:?} is not an integer", header[i])))
                })
                .transpose()
        };
        cols.window_id.push(int(id_col)?);
        cols.fold.push(int(fold_col)?);
        for (name, dst) in [
            ("start_ns", &mut cols.start_ns),
            ("end_ns", &mut cols.end_ns),
        ] {
            if let (Some(i), Some(dst)) = (index(name), dst.as_mut()) {
                dst.push(int(i)?);
            }
        }
        for (name, dst) in [
            ("recording", &mut cols.recording),
            ("label", &mut cols.label),
            ("predicted", &mut cols.predicted),
        ] {
            if let (Some(i), Some(dst)) = (index(name), dst.as_mut()) {
                dst.push(field(i).map(str::to_string));
            }
        }
        for (k, &i) in prob_cols.iter().enumerate() {
            let v = field(i)
                .map(|f| {
                    f.parse::<f64>()
                        .map_err(|_| bad(format!("{} {f:?} is not a number", header[i])))
                })
                .transpose()?;
            cols.probabilities[k].push(v);
        }
        line_of.push(ln);
    }
    let meta = PredictionsMeta {
        classes,
        ..PredictionsMeta::default()
    };
    assemble(path, meta, cols, |i| format!("line {}", line_of[i]))
}

#[cfg(test)]
mod tests {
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
    fn csv_parses_with_quotes_nulls_and_classes_from_columns() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.csv");
        std::fs::write(
            &path,
            "window_id,fold,label,predicted,recording,p_a,p_b\n\
             1,0,a,b,\"run, 1\",0.2,0.8\n\
             \n\
             0,1,b,,r2,,\n",
        )
        .unwrap();
        let set = read(&path).unwrap();
        assert!(set.decisions_given);
        assert_eq!(set.meta.classes, vec!["a", "b"]);
        assert_eq!(set.rows.len(), 2);
        assert_eq!(set.rows[0].recording.as_deref(), Some("run, 1"));
        assert_eq!(set.rows[0].probabilities, Some(vec![0.2, 0.8]));
        assert_eq!(set.rows[0].predicted.as_deref(), Some("b"));
        assert_eq!(set.rows[1].predicted, None);
        assert_eq!(set.rows[1].probabilities, None);
        assert_eq!(set.rows[1].start_ns, None);
    }

    #[test]
    fn csv_bad_number_names_file_and_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.csv");
        std::fs::write(&path, "window_id,fold,p_a,p_b\n0,0,0.5,0.5\n1,0,0.5,half\n").unwrap();
        let e = read_csv(&path).unwrap_err().to_string();
        assert!(
            e.contains("p.csv") && e.contains("line 3") && e.contains("p_b"),
            "{e}"
        );

        std::fs::write(&path, "window_id,fold\n-1,0\n").unwrap();
        let e = read_csv(&path).unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("window_id -1"), "{e}");

        std::fs::write(&path, "window_id,p_a\n0,1\n").unwrap();
        let e = read_csv(&path).unwrap_err().to_string();
        assert!(e.contains("no fold column"), "{e}");

        std::fs::write(&path, "window_id,fold,p_a,p_b\n0,0,1,\n").unwrap();
        let e = read_csv(&path).unwrap_err().to_string();
        assert!(e.contains("1 of 2 probabilities are null"), "{e}");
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
        write(
            vec![
                Field::new("window_id", DataType::Int64, false),
                Field::new("fold", DataType::Int32, true),
                Field::new("p_x", DataType::Float64, true),
            ],
            vec![
                Arc::new(Int64Array::from(vec![0i64, 1])),
                Arc::new(arrow_array::Int32Array::from(vec![Some(0), None])),
                Arc::new(arrow_array::Float64Array::from(vec![1.0, 1.0])),
            ],
        );
        let e = read(&path).unwrap_err().to_string();
        assert!(e.contains("row 1: fold is null"), "{e}");
        write(
            vec![
                Field::new("window_id", DataType::Int64, false),
                Field::new("fold", DataType::Int32, true),
                Field::new("p_x", DataType::Float64, true),
            ],
            vec![
                Arc::new(Int64Array::from(vec![3i64])),
                Arc::new(arrow_array::Int32Array::from(vec![Some(1)])),
                Arc::new(arrow_array::Float64Array::from(vec![1.0])),
            ],
        );
        let set = read(&path).unwrap();
        assert!(!set.decisions_given);
        assert_eq!(set.meta.classes, vec!["x"]);
        assert_eq!((set.rows[0].window_id, set.rows[0].fold), (3, 1));
        assert_eq!(set.rows[0].probabilities, Some(vec![1.0]));
    }

    #[test]
    fn unknown_extension_is_a_clear_error() {
        let e = read(Path::new("preds.json")).unwrap_err().to_string();
        assert!(
            e.contains("preds.json") && e.contains(".parquet or .csv"),
            "{e}"
        );
    }
}
