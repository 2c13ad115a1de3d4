//! What the CLI writes to a terminal never carries a terminal control sequence from its
//! input: a class, file or topic name holding ESC (`\x1b[2J` clears the screen) or
//! another control character is printed as its escape (`\u{1b}[2J`). Tabs and line
//! breaks the CLI writes itself pass through. `--json` output is escaped by JSON already.

use std::borrow::Cow;
use std::io::{self, Write};

/// Whether `c` is a control character the CLI's own text never holds: every C0 and C1
/// control except tab and line feed.
fn escaped(c: char) -> bool {
    c.is_control() && c != '\n' && c != '\t'
}

/// `text` with every control character but tab and line feed written as `\u{..}`.
pub fn printable(text: &str) -> Cow<'_, str> {
    if !text.chars().any(escaped) {
        return Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len() + 8);
    for c in text.chars() {
        if escaped(c) {
            out.extend(c.escape_unicode());
        } else {
            out.push(c);
        }
    }
    Cow::Owned(out)
}

/// A writer that passes text through [`printable`]. Bytes that are not UTF-8 pass
/// through as they are, but for the C0 controls and DEL; a UTF-8 sequence split across
/// two writes is held until it is whole.
pub struct Printable<W: Write> {
    inner: W,
    /// The start of a multi-byte UTF-8 sequence that the last write ended in.
    pending: Vec<u8>,
}

impl<W: Write> Printable<W> {
    /// Wraps `inner`.
    pub fn new(inner: W) -> Self {
        Printable {
            inner,
            pending: Vec::new(),
        }
    }

    fn write_text(&mut self, bytes: &[u8]) -> io::Result<()> {
        let mut rest = bytes;
        while !rest.is_empty() {
            match std::str::from_utf8(rest) {
                Ok(text) => return self.inner.write_all(printable(text).as_bytes()),
                Err(e) => {
                    let (good, bad) = rest.split_at(e.valid_up_to());
                    let text = std::str::from_utf8(good).expect("checked as UTF-8");
                    self.inner.write_all(printable(text).as_bytes())?;
                    match e.error_len() {
                        // Cut off at the end: held for the next write.
                        None => {
                            self.pending.extend_from_slice(bad);
                            return Ok(());
                        }
                        Some(n) => {
                            let (invalid, after) = bad.split_at(n);
                            self.write_raw(invalid)?;
                            rest = after;
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// Bytes that are not UTF-8: as they are, but for the C0 controls and DEL.
    fn write_raw(&mut self, bytes: &[u8]) -> io::Result<()> {
        for &b in bytes {
            if b < 0x20 || b == 0x7f {
                write!(self.inner, "\\u{{{b:x}}}")?;
            } else {
                self.inner.write_all(&[b])?;
            }
        }
        Ok(())
    }
}

impl<W: Write> Write for Printable<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if self.pending.is_empty() {
            self.write_text(buf)?;
        } else {
            let mut joined = std::mem::take(&mut self.pending);
            joined.extend_from_slice(buf);
            self.write_text(&joined)?;
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        if !self.pending.is_empty() {
            let pending = std::mem::take(&mut self.pending);
            self.write_raw(&pending)?;
        }
        self.inner.flush()
    }
}

impl<W: Write> Drop for Printable<W> {
    fn drop(&mut self) {
        let _ = self.flush();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn through(parts: &[&[u8]]) -> Vec<u8> {
        let mut out = Vec::new();
        {
            let mut w = Printable::new(&mut out);
            for p in parts {
                w.write_all(p).unwrap();
            }
        }
        out
    }

    #[test]
    fn control_characters_are_escaped_and_layout_kept() {
        assert_eq!(printable("plain\tline\n"), "plain\tline\n");
        assert_eq!(printable("GRASS\u{1b}[2J"), "GRASS\\u{1b}[2J");
        assert_eq!(printable("a\rb\u{9b}c\u{7f}"), "a\\u{d}b\\u{9b}c\\u{7f}");
        assert_eq!(printable("é ünïcode"), "é ünïcode");
    }

    #[test]
    fn the_writer_escapes_across_split_writes_and_bad_bytes() {
        // U+009B (CSI as one character) split between two writes.
        assert_eq!(through(&[b"x\xc2", b"\x9by\n"]), b"x\\u{9b}y\n");
        assert_eq!(through(&[b"caf\xc3", b"\xa9"]), "café".as_bytes());
        // Not UTF-8: kept as bytes, the C0 controls escaped.
        assert_eq!(through(&[b"\xff\x1b[2J"]), b"\xff\\u{1b}[2J");
        // A sequence still cut off at the end is written out on drop.
        assert_eq!(through(&[b"ab\xe2\x82"]), b"ab\xe2\x82");
    }
}
