//! The CSV form of a prediction file, for hand-made submissions: the Parquet file's
//! columns under a header line, no metadata.

use std::path::Path;

use super::{
    assemble, io_err, probability_columns, probability_names, Columns, PredictionSet,
    PredictionsMeta,
};
use crate::error::{Error, Result};
use terrabench_core::csv::{split_fields, Quoting};

/// Splits one CSV line into fields: commas separate, double quotes enclose a field that
/// holds commas, `""` inside quotes is a quote (the dataset importers' splitter).
fn csv_fields(line: &str) -> std::result::Result<Vec<String>, String> {
    let mut fields = Vec::new();
    split_fields(line, Quoting::Double, &mut fields)?;
    Ok(fields.into_iter().map(|f| f.into_owned()).collect())
}

/// `field` (non-empty, when present) of column `column` parsed as `T`; `what` names `T`
/// in the message.
fn parse_field<T: std::str::FromStr>(
    field: Option<&str>,
    column: &str,
    what: &str,
) -> std::result::Result<Option<T>, String> {
    field
        .map(|f| {
            f.parse::<T>()
                .map_err(|_| format!("{column} {f:?} is not {what}"))
        })
        .transpose()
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
    let header = Header::parse(path, hline, header)?;
    let mut cols = Columns::new(|n| header.index(n).is_some(), header.probabilities.len());
    let mut line_of = Vec::new();
    for (ln, line) in lines {
        header.append(path, ln, line, &mut cols)?;
        line_of.push(ln);
    }
    let meta = PredictionsMeta {
        classes: header.classes,
        ..PredictionsMeta::default()
    };
    assemble(path, meta, cols, |i| format!("line {}", line_of[i]))
}

/// The header line of a CSV file: its column names and the column of each role.
struct Header {
    /// Column names, trimmed.
    names: Vec<String>,
    /// Column of `window_id`.
    window_id: usize,
    /// Column of `fold`.
    fold: usize,
    /// Class names of the probability columns, in column order.
    classes: Vec<String>,
    /// Column of each class's probability.
    probabilities: Vec<usize>,
}

impl Header {
    /// Parses the header at line `hline`; `window_id` and `fold` must be there.
    fn parse(path: &Path, hline: usize, line: &str) -> Result<Header> {
        let names: Vec<String> = csv_fields(line)
            .map_err(|e| Error::format(path, format!("line {hline}: {e}")))?
            .into_iter()
            .map(|h| h.trim().to_string())
            .collect();
        let required = |name: &str| {
            names.iter().position(|h| h == name).ok_or_else(|| {
                Error::format(
                    path,
                    format!("line {hline}: the header has no {name} column"),
                )
            })
        };
        let (window_id, fold) = (required("window_id")?, required("fold")?);
        let found = probability_names(names.iter().map(String::as_str));
        let (classes, probabilities) = probability_columns(path, &[], &found)?;
        Ok(Header {
            names,
            window_id,
            fold,
            classes,
            probabilities,
        })
    }

    /// Index of the column `name`, when the header has one.
    fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|h| h == name)
    }

    /// Appends the fields of data line `ln` to `cols`, refusing a wrong field count or a
    /// field that does not parse.
    fn append(&self, path: &Path, ln: usize, line: &str, cols: &mut Columns) -> Result<()> {
        let bad = |what: String| Error::format(path, format!("line {ln}: {what}"));
        let fields = csv_fields(line).map_err(bad)?;
        if fields.len() != self.names.len() {
            return Err(bad(format!(
                "{} fields, the header has {}",
                fields.len(),
                self.names.len()
            )));
        }
        let field = |i: usize| Some(fields[i].trim()).filter(|f| !f.is_empty());
        let int =
            |i: usize| parse_field::<i128>(field(i), &self.names[i], "an integer").map_err(bad);
        let number =
            |i: usize| parse_field::<f64>(field(i), &self.names[i], "a number").map_err(bad);
        cols.window_id.push(int(self.window_id)?);
        cols.fold.push(int(self.fold)?);
        for (name, dst) in cols.optional_integers() {
            if let (Some(i), Some(dst)) = (self.index(name), dst) {
                dst.push(int(i)?);
            }
        }
        for (name, dst) in cols.optional_strings() {
            if let (Some(i), Some(dst)) = (self.index(name), dst) {
                dst.push(field(i).map(str::to_string));
            }
        }
        for (k, &i) in self.probabilities.iter().enumerate() {
            cols.probabilities[k].push(number(i)?);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::read;
    use super::*;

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
}
