//! CSV text as every terrabench reader splits it: the header line, the non-blank lines
//! after it with their 1-based line numbers (the header is line 1), and the one field
//! splitter. Sensor and label files are split at every comma; metadata tables exported by
//! spreadsheets (the ENVI libraries' `spectra.csv`) and prediction files may double-quote
//! fields as in RFC 4180, with the restriction that a quoted field does not span lines.

use std::borrow::Cow;

/// How the fields of a line may be quoted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quoting {
    /// Every comma ends a field and a quote is an ordinary character, so a quoted number
    /// in a sensor file is reported as not a number rather than silently accepted.
    None,
    /// A field that starts with `"` is quoted: commas inside it are data and `""` stands
    /// for one quote.
    Double,
}

/// The first line of `text` and the lines after it, each with its 1-based line number.
/// Line endings `\n` and `\r\n` are both accepted. Blank lines at the end are dropped;
/// a blank line between data rows is `Err(line)`: a row lost in a damaged file must not
/// pass unnoticed (the reader names the file and line).
pub fn header_and_rows(
    text: &str,
) -> (
    Option<&str>,
    impl Iterator<Item = std::result::Result<(usize, &str), usize>>,
) {
    let mut lines = text.lines().enumerate();
    let header = lines.next().map(|(_, l)| l);
    let mut blank: Option<usize> = None;
    let mut held: Option<(usize, &str)> = None;
    let rows = std::iter::from_fn(move || {
        if let Some(row) = held.take() {
            return Some(Ok(row));
        }
        for (i, l) in lines.by_ref() {
            if l.trim().is_empty() {
                blank.get_or_insert(i + 1);
                continue;
            }
            if let Some(b) = blank.take() {
                held = Some((i + 1, l));
                return Some(Err(b));
            }
            return Some(Ok((i + 1, l)));
        }
        None
    });
    (header, rows)
}

/// Splits one line into its fields, replacing the content of `out`; a line with no quote
/// to undo gives fields borrowed from it. The error says what is wrong with the line (an
/// unterminated quoted field).
pub fn split_fields<'a>(
    line: &'a str,
    quoting: Quoting,
    out: &mut Vec<Cow<'a, str>>,
) -> std::result::Result<(), String> {
    out.clear();
    if quoting == Quoting::None || !line.contains('"') {
        let mut start = 0;
        for_each_comma(line.as_bytes(), |i| {
            out.push(Cow::Borrowed(&line[start..i]));
            start = i + 1;
        });
        out.push(Cow::Borrowed(&line[start..]));
        return Ok(());
    }
    let mut field = String::new();
    let mut chars = line.chars().peekable();
    let mut quoted = false;
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (true, '"') if chars.peek() == Some(&'"') => {
                field.push('"');
                chars.next();
            }
            (true, '"') => quoted = false,
            (true, c) => field.push(c),
            (false, '"') if field.is_empty() => quoted = true,
            (false, ',') => out.push(Cow::Owned(std::mem::take(&mut field))),
            (false, c) => field.push(c),
        }
    }
    if quoted {
        return Err("unterminated quoted field".into());
    }
    out.push(Cow::Owned(field));
    Ok(())
}

/// Calls `at` with the index of every comma of `bytes`, in order. Eight bytes are tested
/// at a time (SWAR: the comma bytes of a word are the zero bytes of the word XOR eight
/// commas, found exactly, with no carry between bytes): fields are short, and both a byte
/// loop and `str::split(',')` (a memchr and a memcmp per field) cost more in the numeric
/// importers' hottest loop.
fn for_each_comma(bytes: &[u8], mut at: impl FnMut(usize)) {
    const LOW7: u64 = u64::from_ne_bytes([0x7f; 8]);
    const COMMAS: u64 = u64::from_ne_bytes([b','; 8]);
    let mut words = bytes.chunks_exact(8);
    let mut base = 0;
    for word in &mut words {
        let x = u64::from_le_bytes(word.try_into().expect("8 bytes")) ^ COMMAS;
        // The high bit of each byte is set exactly where `x` has a zero byte.
        let mut zeros = !(((x & LOW7) + LOW7) | x | LOW7);
        while zeros != 0 {
            at(base + zeros.trailing_zeros() as usize / 8);
            zeros &= zeros - 1;
        }
        base += 8;
    }
    for (i, &b) in words.remainder().iter().enumerate() {
        if b == b',' {
            at(base + i);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commas_found_a_word_at_a_time_are_every_comma() {
        // Every byte value next to commas, at every offset in and across words.
        let mut state = 0x2545_f491_4f6c_dd1du64;
        for len in 0..80 {
            for _ in 0..50 {
                let line: Vec<u8> = (0..len)
                    .map(|_| {
                        state ^= state << 13;
                        state ^= state >> 7;
                        state ^= state << 17;
                        match state % 4 {
                            0 => b',',
                            _ => (state >> 8) as u8,
                        }
                    })
                    .collect();
                let mut found = Vec::new();
                for_each_comma(&line, |i| found.push(i));
                let want: Vec<usize> = (0..len).filter(|&i| line[i] == b',').collect();
                assert_eq!(found, want, "{line:?}");
            }
        }
    }

    fn split(line: &str, quoting: Quoting) -> std::result::Result<Vec<String>, String> {
        let mut out = Vec::new();
        split_fields(line, quoting, &mut out)?;
        Ok(out.into_iter().map(Cow::into_owned).collect())
    }

    #[test]
    fn csv_lines_split_with_quotes() {
        assert_eq!(
            split(r#"a,"b,c","d""e",,f"#, Quoting::Double).unwrap(),
            vec!["a", "b,c", "d\"e", "", "f"]
        );
        assert!(split(r#"a,"b"#, Quoting::Double).is_err());
    }

    #[test]
    fn unquoted_lines_keep_quotes_as_data() {
        assert_eq!(
            split(r#"1,"2",3"#, Quoting::None).unwrap(),
            vec!["1", "\"2\"", "3"]
        );
        assert_eq!(split("", Quoting::Double).unwrap(), vec![""]);
    }

    #[test]
    fn header_then_numbered_rows_and_blank_lines_between_them() {
        let (header, rows) = header_and_rows("h\r\n a\r\nb\n\n  \n");
        assert_eq!(header, Some("h"));
        assert_eq!(rows.collect::<Vec<_>>(), vec![Ok((2, " a")), Ok((3, "b"))]);
        let (_, rows) = header_and_rows("h\na\n\n  \nb\n");
        assert_eq!(
            rows.collect::<Vec<_>>(),
            vec![Ok((2, "a")), Err(3), Ok((5, "b"))]
        );
    }
}
