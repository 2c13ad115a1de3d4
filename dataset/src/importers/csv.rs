//! CSV files as the importers read them: whole tables with a header and small sidecar
//! files (labels), split by the one field splitter of [`terrabench_core::csv`], with
//! errors that name the file and line.

use std::borrow::Cow;
use std::path::Path;

use terrabench_core::csv::{header_and_rows, split_fields, Quoting};

use crate::error::{Error, Result};

/// The error for a blank line between data rows of `path`.
pub(crate) fn blank_line(path: &Path, line: usize) -> Error {
    Error::parse(
        path,
        line,
        "blank line between data rows (a damaged file? remove it if it is meant)",
    )
}

/// A text CSV: header and rows with their 1-based line numbers.
pub(crate) struct CsvTable {
    /// Column names, trimmed.
    pub header: Vec<String>,
    /// Data rows as (line, fields), fields untrimmed.
    pub rows: Vec<(usize, Vec<String>)>,
}

/// Parses a CSV file with a header row and [`Quoting::Double`] fields. Blank lines at
/// the end are ignored, between rows they are an error ([`header_and_rows`]); every row
/// must have as many fields as the header.
pub(crate) fn parse_table(path: &Path, bytes: &[u8]) -> Result<CsvTable> {
    let text = std::str::from_utf8(bytes)
        .map_err(|e| Error::invalid(path, format!("not UTF-8 text: {e}")))?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let (first, rows) = header_and_rows(text);
    let mut lines = first
        .map(|l| Ok((1, l)))
        .into_iter()
        .chain(rows)
        .map(|r| r.map_err(|l| blank_line(path, l)));
    let owned = |line: usize, text: &str| -> Result<Vec<String>> {
        let mut fields = Vec::new();
        split_fields(text, Quoting::Double, &mut fields)
            .map_err(|m| Error::parse(path, line, m))?;
        Ok(fields.into_iter().map(Cow::into_owned).collect())
    };
    let (line, text) = lines
        .next()
        .ok_or_else(|| Error::invalid(path, "empty file: no header row"))??;
    if text.trim().is_empty() {
        return Err(Error::parse(path, line, "blank header line"));
    }
    let header: Vec<String> = owned(line, text)?
        .into_iter()
        .map(|f| f.trim().to_string())
        .collect();
    let mut table = CsvTable {
        header,
        rows: Vec::new(),
    };
    for row in lines {
        let (line, text) = row?;
        let fields = owned(line, text)?;
        if fields.len() != table.header.len() {
            return Err(Error::parse(
                path,
                line,
                format!(
                    "{} fields, the header has {}",
                    fields.len(),
                    table.header.len()
                ),
            ));
        }
        table.rows.push((line, fields));
    }
    Ok(table)
}

/// Reads a small sidecar CSV (labels): the header (its fields may be double-quoted) must
/// be exactly `header`; returns the data rows as (1-based line, trimmed fields). A wrong
/// header or field count, or a blank line between rows, is an error naming the file and
/// line.
pub(crate) fn read_sidecar_csv(path: &Path, header: &[&str]) -> Result<Vec<(usize, Vec<String>)>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let split = |line: usize, text: &str, quoting: Quoting| -> Result<Vec<String>> {
        let mut fields = Vec::new();
        split_fields(text, quoting, &mut fields).map_err(|m| Error::parse(path, line, m))?;
        Ok(fields.iter().map(|f| f.trim().to_string()).collect())
    };
    let (first, rows) = header_and_rows(&text);
    let found = match first {
        Some(l) => split(1, l.trim_start_matches('\u{feff}'), Quoting::Double)?,
        None => Vec::new(),
    };
    if found != header {
        return Err(Error::parse(
            path,
            1,
            format!("header must be {}, found {found:?}", header.join(",")),
        ));
    }
    let mut out = Vec::new();
    for row in rows {
        let (line, text) = row.map_err(|l| blank_line(path, l))?;
        let fields = split(line, text, Quoting::None)?;
        if fields.len() != header.len() {
            return Err(Error::parse(
                path,
                line,
                format!("expected {} fields, found {}", header.len(), fields.len()),
            ));
        }
        out.push((line, fields));
    }
    Ok(out)
}
