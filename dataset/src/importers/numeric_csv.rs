//! A strict reader for numeric CSV files with a header: a time column in seconds plus
//! float channels found by name, in any column order. Every defect is reported with the
//! file and the 1-based line (the header is line 1).

use std::borrow::Cow;
use std::path::Path;

use terrabench_core::csv::{header_and_rows, split_fields, Quoting};

use super::csv::blank_line;
use crate::error::{Error, Result};
use crate::time::{ns_to_seconds, parse_seconds_to_ns};

/// The columns of one parsed file: timestamps (ns, strictly increasing) and channels.
#[derive(Debug, Clone)]
pub(crate) struct NumericColumns {
    pub t_ns: Vec<i64>,
    pub channels: Vec<Vec<f32>>,
}

/// Parses `bytes` (the content of `path`): finds `time_column` and `channels` by name
/// in the header (whose names may be double-quoted) and reads every data row. Extra
/// columns are ignored, as are blank lines at the end; a blank line between rows is an
/// error naming it.
pub(crate) fn parse_numeric_csv(
    path: &Path,
    bytes: &[u8],
    time_column: &str,
    channels: &[&str],
) -> Result<NumericColumns> {
    let text = decode_text(path, bytes)?;
    let (header, rows) = header_and_rows(text);
    let header = header.expect("non-empty text has a line");
    let mut header_fields = Vec::new();
    split_fields(header, Quoting::Double, &mut header_fields)
        .map_err(|m| Error::parse(path, 1, m))?;
    let names: Vec<&str> = header_fields.iter().map(|f| f.trim()).collect();
    let find = |wanted: &str| find_column(path, &names, wanted);
    let time_idx = find(time_column)?;
    let channel_idx: Vec<usize> = channels.iter().map(|c| find(c)).collect::<Result<_>>()?;

    let estimate = bytes.len() / (header.len().max(8) + 1);
    let mut t_ns = Vec::with_capacity(estimate);
    let mut columns: Vec<Vec<f32>> = channels
        .iter()
        .map(|_| Vec::with_capacity(estimate))
        .collect();
    let mut fields: Vec<Cow<str>> = Vec::with_capacity(names.len());
    let mut prev: Option<(usize, i64)> = None;
    for row in rows {
        let (line_no, line) = row.map_err(|l| blank_line(path, l))?;
        split_fields(line, Quoting::None, &mut fields)
            .map_err(|m| Error::parse(path, line_no, m))?;
        if fields.len() != names.len() {
            return Err(Error::parse(
                path,
                line_no,
                format!(
                    "expected {} fields as in the header, found {}",
                    names.len(),
                    fields.len()
                ),
            ));
        }
        let t = parse_time(path, line_no, time_column, trim(&fields[time_idx]), prev)?;
        prev = Some((line_no, t));
        t_ns.push(t);
        for ((&idx, name), out) in channel_idx.iter().zip(channels).zip(columns.iter_mut()) {
            out.push(parse_value(path, line_no, name, trim(&fields[idx]))?);
        }
    }
    if t_ns.is_empty() {
        return Err(Error::invalid(path, "no data rows after the header"));
    }
    Ok(NumericColumns {
        t_ns,
        channels: columns,
    })
}

/// `field` without surrounding whitespace ([`str::trim`]), at the cost of two byte
/// checks for the usual field that has none.
fn trim(field: &str) -> &str {
    let b = field.as_bytes();
    match (b.first(), b.last()) {
        (Some(first), Some(last)) if first.is_ascii_graphic() && last.is_ascii_graphic() => field,
        _ => field.trim(),
    }
}

/// The file as UTF-8 text without a byte-order mark; not UTF-8 (with the line of the
/// first bad byte) and blank files are errors.
fn decode_text<'a>(path: &Path, bytes: &'a [u8]) -> Result<&'a str> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let line = 1 + bytes[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        Error::parse(path, line, "not UTF-8 text")
    })?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    if text.trim().is_empty() {
        return Err(Error::invalid(path, "empty file"));
    }
    Ok(text)
}

/// Index of the one header column named `wanted`; missing or repeated is an error at
/// line 1.
fn find_column(path: &Path, names: &[&str], wanted: &str) -> Result<usize> {
    let mut hits = names.iter().enumerate().filter(|(_, n)| **n == wanted);
    match (hits.next(), hits.next()) {
        (Some((i, _)), None) => Ok(i),
        (Some(_), Some(_)) => Err(Error::parse(
            path,
            1,
            format!("column '{wanted}' appears twice"),
        )),
        _ => Err(Error::parse(
            path,
            1,
            format!(
                "missing required column '{wanted}' (header has: {})",
                names.join(", ")
            ),
        )),
    }
}

/// The time of one row (ns), which must come strictly after the previous row's time
/// `prev` (its line and time).
fn parse_time(
    path: &Path,
    line_no: usize,
    time_column: &str,
    text: &str,
    prev: Option<(usize, i64)>,
) -> Result<i64> {
    let t = parse_seconds_to_ns(text).ok_or_else(|| {
        Error::parse(
            path,
            line_no,
            format!("column '{time_column}': '{text}' is not a finite number"),
        )
    })?;
    if let Some((prev_line, prev_t)) = prev {
        if t == prev_t {
            return Err(Error::parse(
                path,
                line_no,
                format!("duplicated time {text} s (same as line {prev_line})"),
            ));
        }
        if t < prev_t {
            return Err(Error::parse(
                path,
                line_no,
                format!(
                    "non-monotonic time: {text} s comes after {} s (line {prev_line})",
                    ns_to_seconds(prev_t)
                ),
            ));
        }
    }
    Ok(t)
}

/// One finite channel value of column `name`.
fn parse_value(path: &Path, line_no: usize, name: &str, field: &str) -> Result<f32> {
    let value: f32 = field.parse().map_err(|_| {
        Error::parse(
            path,
            line_no,
            format!("column '{name}': '{field}' is not a number"),
        )
    })?;
    if !value.is_finite() {
        return Err(Error::parse(
            path,
            line_no,
            format!("column '{name}': value '{field}' is not finite (NaN or infinity)"),
        ));
    }
    Ok(value)
}
#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<NumericColumns> {
        parse_numeric_csv(Path::new("f.csv"), text.as_bytes(), "time", &["a", "b"])
    }

    #[test]
    fn finds_columns_by_name_in_any_order() {
        let c = parse("b,time,a\r\n2.5,0.0,1\n3.5,0.1,2\n\n").unwrap();
        assert_eq!(c.t_ns, vec![0, 100_000_000]);
        assert_eq!(c.channels, vec![vec![1.0, 2.0], vec![2.5, 3.5]]);
    }

    #[test]
    fn errors_name_file_and_line() {
        let msg = |t: &str| parse(t).unwrap_err().to_string();
        assert_eq!(msg(""), "f.csv: empty file");
        assert!(msg("time,a\n0,1\n").starts_with("f.csv:1: missing required column 'b'"));
        assert!(msg("time,a,b\n0,1,2\n0,1,2\n").starts_with("f.csv:3: duplicated time"));
        assert!(msg("time,a,b\n1,1,2\n0.5,1,2\n").starts_with("f.csv:3: non-monotonic time"));
        assert!(msg("time,a,b\n0,x,2\n").starts_with("f.csv:2: column 'a': 'x' is not a number"));
        assert!(
            msg("time,a,b\n0,1,NaN\n").contains("f.csv:2: column 'b': value 'NaN' is not finite")
        );
        assert!(msg("time,a,b\n0,1\n").starts_with("f.csv:2: expected 3 fields"));
        assert_eq!(msg("time,a,b\n"), "f.csv: no data rows after the header");
        assert!(msg("time,a,a,b\n").contains("column 'a' appears twice"));
    }
}
