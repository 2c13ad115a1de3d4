//! The MCAP container (<https://mcap.dev/spec>) read in place: the magic, then records
//! (`u8 opcode, u64 length, body`), each parsed by the `mcap` crate's `parse_record` over
//! the mapped file, so schemas, channels and the messages of uncompressed chunks are
//! borrowed, never copied; a compressed chunk (zstd, lz4) is decompressed once, whole and
//! bounded by its declared size, and its records parsed from those bytes once they pass
//! the chunk's CRC (the crate's `ChunkReader` parses as it decompresses, so a damaged
//! chunk could make it allocate what a garbled record length claims). The checks are
//! those of the crate's `MessageStream`: schema and
//! channel records linked and a differing redefinition refused (`ChannelAccumulator`),
//! every message on a channel defined before it, records after the data end parsed but
//! not re-checked (the summary repeats schemas and channels), the magic at both ends.
//!
//! The CRC-32s the file records are checked (a zero CRC means "not recorded"): each
//! chunk's `uncompressed_crc` before any of its messages is visited, the data section's
//! (`DataEnd`: the bytes from the file's start to that record) and the summary's
//! (`Footer`: from the summary's start through the footer's offsets). With `salvage`, a
//! chunk that fails its CRC (or does not decompress) is skipped and the file's other
//! chunks kept; every flaw is returned, so the caller can record what was lost.

use std::borrow::Cow;

use mcap::read::{parse_record, ChannelAccumulator};
use mcap::records::{MessageHeader, Record};
use mcap::{Channel, McapError, MAGIC};

use crate::importers::bags::{inflate, Failure, MAX_CHUNK_BYTES};

/// Why an MCAP file cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum McapReadError {
    /// A record runs past the end of the file (or of its chunk).
    #[error("the record at byte {offset} needs {need} bytes, {left} are left")]
    Cut {
        /// Offset of the record (in the file, or in its chunk's records).
        offset: usize,
        /// Bytes its opcode, length and body take.
        need: u64,
        /// Bytes left from its offset.
        left: usize,
    },
    /// The file does not end with the magic.
    #[error("no MCAP magic at the end of the file")]
    NoEndMagic,
    /// An uncompressed chunk whose records do not fill its declared size.
    #[error("the chunk at byte {offset} holds {found} bytes, its header says {declared}")]
    ChunkSize {
        /// Offset of the chunk record.
        offset: usize,
        /// Its declared uncompressed size.
        declared: u64,
        /// Its bytes.
        found: usize,
    },
    /// A record the `mcap` crate refuses (malformed body, conflicting schema or
    /// channel, unknown compression).
    #[error("record at byte {offset}: {source}")]
    Record {
        /// Offset of the record.
        offset: usize,
        /// What is wrong.
        source: McapError,
    },
    /// A chunk whose records do not match its recorded CRC (or do not decompress).
    #[error("the chunk at byte {offset} fails its check: {why}")]
    Chunk {
        /// Offset of the chunk record.
        offset: usize,
        /// Its recorded and computed CRC, or the decompression error.
        why: String,
    },
    /// The data section or the summary does not match its recorded CRC.
    #[error(
        "the {section} (bytes {start} to {end}) fails its CRC: recorded {recorded:08x}, \
         computed {computed:08x}"
    )]
    SectionCrc {
        /// `data section` or `summary`.
        section: &'static str,
        /// First byte covered.
        start: usize,
        /// End (exclusive) of the bytes covered.
        end: usize,
        /// The CRC the file records.
        recorded: u32,
        /// The CRC of its bytes.
        computed: u32,
    },
    /// A message on a channel no record defined before it (the offset of the message, or
    /// of the chunk holding it).
    #[error("a message at byte {offset} is on channel {channel}, which no channel record defines before it")]
    UnknownChannel {
        /// Offset of the message record.
        offset: usize,
        /// Its channel id.
        channel: u16,
    },
}

/// What a message goes to: its channel, header and payload.
type Visit<'v, 'a, E> = dyn FnMut(&Channel<'a>, &MessageHeader, &[u8]) -> Result<(), E> + 'v;

/// The records of `buf` from `pos` to `end`, framed `u8 opcode, u64 length, body`: each
/// (offset, opcode, body), or where one is cut off.
fn records(
    buf: &[u8],
    pos: usize,
    end: usize,
) -> impl Iterator<Item = Result<(usize, u8, &[u8]), McapReadError>> {
    let mut pos = pos;
    std::iter::from_fn(move || {
        if pos >= end {
            return None;
        }
        let (at, left) = (pos, end - pos);
        let len = buf
            .get(at + 1..at + 9)
            .filter(|_| left >= 9)
            .map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")));
        let need = len.map_or(9, |l| l.saturating_add(9));
        if need > left as u64 {
            pos = end;
            return Some(Err(McapReadError::Cut {
                offset: at,
                need,
                left,
            }));
        }
        pos += need as usize;
        Some(Ok((at, buf[at], &buf[at + 9..pos])))
    })
}

/// The links between schemas, channels and messages, as records come.
struct Reader<'a, 'v, E> {
    channels: ChannelAccumulator<'a>,
    visit: &'v mut Visit<'v, 'a, E>,
    /// Skip chunks that fail their check (recorded in `flaws`) instead of failing.
    salvage: bool,
    /// What was skipped.
    flaws: Vec<McapReadError>,
}

impl<'a, E> Reader<'a, '_, E> {
    /// Handles one record at `offset` (of the record, or of the chunk holding it): schemas
    /// and channels are kept, messages visited, chunks walked; other records are skipped.
    fn record(
        &mut self,
        offset: usize,
        record: Record<'a>,
    ) -> Result<(), Failure<McapReadError, E>> {
        let bad = |source| Failure::Container(McapReadError::Record { offset, source });
        match record {
            Record::Schema { header, data } => {
                self.channels.add_schema(header, data).map_err(bad)?
            }
            Record::Channel(channel) => self.channels.add_channel(channel).map_err(bad)?,
            Record::Message { header, data } => {
                let channel = self
                    .channels
                    .get(header.channel_id)
                    .ok_or(Failure::Container(McapReadError::UnknownChannel {
                        offset,
                        channel: header.channel_id,
                    }))?;
                (self.visit)(&channel, &header, &data).map_err(Failure::Visit)?
            }
            Record::Chunk { header, data } => self.chunk(offset, header, data)?,
            _ => {}
        }
        Ok(())
    }

    /// Walks the records of the chunk at `offset` once they verify: in place when
    /// uncompressed, else decompressed once ([`decompress`]); the CRC is checked before
    /// any record is parsed. A chunk that fails is an
    /// error, or skipped with `salvage`.
    fn chunk(
        &mut self,
        offset: usize,
        header: mcap::records::ChunkHeader,
        data: Cow<'a, [u8]>,
    ) -> Result<(), Failure<McapReadError, E>> {
        let Cow::Borrowed(data) = data else {
            unreachable!("parse_record borrows a chunk's data from the file");
        };
        if !header.compression.is_empty() {
            let bytes = match decompress(&header, data) {
                Ok(bytes) => bytes,
                Err(why) => return self.flaw(McapReadError::Chunk { offset, why }),
            };
            if let Some(why) = crc_mismatch(header.uncompressed_crc, &bytes) {
                return self.flaw(McapReadError::Chunk { offset, why });
            }
            for framed in records(&bytes, 0, bytes.len()) {
                let (at, op, body) = framed.map_err(Failure::Container)?;
                let record = parse_record(op, body).map_err(|source| {
                    Failure::Container(McapReadError::Record { offset: at, source })
                })?;
                self.record(offset, record.into_owned())?;
            }
            return Ok(());
        }
        if data.len() as u64 != header.uncompressed_size {
            return Err(Failure::Container(McapReadError::ChunkSize {
                offset,
                declared: header.uncompressed_size,
                found: data.len(),
            }));
        }
        if let Some(why) = crc_mismatch(header.uncompressed_crc, data) {
            return self.flaw(McapReadError::Chunk { offset, why });
        }
        for framed in records(data, 0, data.len()) {
            let (at, op, body) = framed.map_err(Failure::Container)?;
            let record = parse_record(op, body).map_err(|source| {
                Failure::Container(McapReadError::Record { offset: at, source })
            })?;
            self.record(offset, record)?;
        }
        Ok(())
    }

    /// A chunk that fails its check: skipped and kept in `flaws` with `salvage`, else the
    /// error.
    fn flaw(&mut self, flaw: McapReadError) -> Result<(), Failure<McapReadError, E>> {
        match self.salvage {
            true => {
                self.flaws.push(flaw);
                Ok(())
            }
            false => Err(Failure::Container(flaw)),
        }
    }
}

/// A chunk's compressed `data` decompressed whole: at most its declared uncompressed size
/// (itself at most [`MAX_CHUNK_BYTES`]), and exactly that size, or why not. Nothing is
/// parsed before the bytes are checked, so a damaged chunk cannot make a record claim a
/// huge length.
fn decompress(header: &mcap::records::ChunkHeader, data: &[u8]) -> Result<Vec<u8>, String> {
    let size = header.uncompressed_size;
    if size > MAX_CHUNK_BYTES {
        return Err(format!(
            "it declares {size} bytes uncompressed (at most {MAX_CHUNK_BYTES})"
        ));
    }
    let bytes = match header.compression.as_str() {
        "zstd" => zstd::stream::read::Decoder::new(data)
            .map_err(|e| e.to_string())
            .and_then(|mut d| inflate(&mut d, size, false)),
        "lz4" => lz4::Decoder::new(data)
            .map_err(|e| e.to_string())
            .and_then(|mut d| inflate(&mut d, size, false)),
        other => return Err(format!("unknown compression {other:?}")),
    }
    .map_err(|e| format!("{} decompression failed: {e}", header.compression))?;
    match bytes.len() as u64 == size {
        true => Ok(bytes),
        false => Err(format!(
            "it holds {} bytes uncompressed, its header says {size}",
            bytes.len()
        )),
    }
}

/// Why `data` does not match the chunk CRC `recorded` (0: none recorded), if it does not.
fn crc_mismatch(recorded: u32, data: &[u8]) -> Option<String> {
    let computed = crc32fast::hash(data);
    (recorded != 0 && recorded != computed)
        .then(|| format!("CRC recorded {recorded:08x}, computed {computed:08x}"))
}

/// The CRC-32 of `buf[start..end]` against `recorded` (0: none recorded).
fn section_crc(
    buf: &[u8],
    section: &'static str,
    (start, end): (usize, usize),
    recorded: u32,
) -> Result<(), McapReadError> {
    let computed = crc32fast::hash(&buf[start.min(end)..end]);
    match recorded == 0 || recorded == computed {
        true => Ok(()),
        false => Err(McapReadError::SectionCrc {
            section,
            start,
            end,
            recorded,
            computed,
        }),
    }
}

/// Reads the MCAP file `buf` (which starts with the magic): every message, in file
/// order, goes to `visit` with its channel and header; the first error of the file or of
/// `visit` ends the read. With `salvage`, chunks and sections that fail their CRC are
/// skipped instead (messages of a chunk that fails are never visited) and returned.
pub(super) fn read_messages<'a, E>(
    buf: &'a [u8],
    salvage: bool,
    visit: &mut Visit<'_, 'a, E>,
) -> Result<Vec<McapReadError>, Failure<McapReadError, E>> {
    // A cut file does not end with the magic: its last record is then cut off, and the
    // messages before it are read first.
    let closed = buf.len() >= 2 * MAGIC.len() && buf.ends_with(MAGIC);
    let end = if closed {
        buf.len() - MAGIC.len()
    } else {
        buf.len()
    };
    let mut reader = Reader {
        channels: ChannelAccumulator::default(),
        visit,
        salvage,
        flaws: Vec::new(),
    };
    let mut past_data_end = false;
    for framed in records(buf, MAGIC.len(), end) {
        let (offset, op, body) = framed.map_err(Failure::Container)?;
        let record = parse_record(op, body)
            .map_err(|source| Failure::Container(McapReadError::Record { offset, source }))?;
        let checked = match record {
            Record::Footer(f) => {
                let start = usize::try_from(f.summary_start).unwrap_or(usize::MAX);
                let start = if f.summary_start == 0 { offset } else { start };
                // Opcode, length, summary start and summary offset start.
                section_crc(buf, "summary", (start, offset + 25), f.summary_crc)
            }
            // The summary repeats schemas and channels: parsed, not re-checked.
            _ if past_data_end => Ok(()),
            Record::DataEnd(d) => {
                past_data_end = true;
                section_crc(buf, "data section", (0, offset), d.data_section_crc)
            }
            record => {
                reader.record(offset, record)?;
                Ok(())
            }
        };
        if let Err(flaw) = checked {
            reader.flaw(flaw)?;
        }
    }
    match closed {
        true => Ok(reader.flaws),
        false => Err(Failure::Container(McapReadError::NoEndMagic)),
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::*;

    /// A file of `n` messages on two channels, chunked with `compression`.
    fn bag(compression: Option<mcap::Compression>, n: u32) -> Vec<u8> {
        let mut out = std::io::Cursor::new(Vec::new());
        let mut w = mcap::WriteOptions::new()
            .compression(compression)
            .chunk_size(Some(4096))
            .create(&mut out)
            .unwrap();
        let schema = w.add_schema("p/T", "ros2msg", b"float64 v").unwrap();
        let a = w
            .add_channel(schema, "/a", "cdr", &BTreeMap::new())
            .unwrap();
        let b = w.add_channel(0, "/b", "raw", &BTreeMap::new()).unwrap();
        for k in 0..n {
            let header = MessageHeader {
                channel_id: if k % 3 == 0 { b } else { a },
                sequence: k,
                log_time: u64::from(k) * 10,
                publish_time: u64::from(k) * 10,
            };
            w.write_to_known_channel(&header, &k.to_le_bytes().repeat(1 + k as usize % 5))
                .unwrap();
        }
        w.finish().unwrap();
        drop(w);
        out.into_inner()
    }

    /// Every message as (topic, log time, payload), read in place.
    fn in_place(buf: &[u8]) -> Result<Vec<(String, u64, Vec<u8>)>, String> {
        let mut got = Vec::new();
        let flaws = read_messages(buf, false, &mut |c, h, d| {
            got.push((c.topic.clone(), h.log_time, d.to_vec()));
            Ok::<(), String>(())
        })
        .map_err(|e| e.to_string())?;
        assert!(flaws.is_empty());
        Ok(got)
    }

    #[test]
    fn messages_in_place_equal_the_crates_message_stream() {
        for compression in [
            None,
            Some(mcap::Compression::Zstd),
            Some(mcap::Compression::Lz4),
        ] {
            let buf = bag(compression, 500);
            let want: Vec<_> = mcap::MessageStream::new(&buf)
                .unwrap()
                .map(|m| {
                    let m = m.unwrap();
                    (m.channel.topic.clone(), m.log_time, m.data.into_owned())
                })
                .collect();
            assert_eq!(want.len(), 500);
            assert_eq!(in_place(&buf).unwrap(), want, "{compression:?}");
        }
    }

    #[test]
    fn a_cut_file_gives_its_complete_messages_first_then_an_error() {
        let buf = bag(None, 500);
        // Cut in the summary (every message read), in a chunk, in the header.
        for (cut, all) in [
            (buf.len() - 1, true),
            (buf.len() / 2, false),
            (20, false),
            (9, false),
        ] {
            let mut seen = 0;
            let e = read_messages(&buf[..cut], false, &mut |_, _, _| {
                seen += 1;
                Ok::<(), ()>(())
            })
            .unwrap_err();
            assert!(matches!(e, Failure::Container(_)), "cut at {cut}: {e:?}");
            assert_eq!(seen == 500, all, "cut at {cut}: {seen} messages");
        }
        // A visitor's refusal comes back as its own.
        let e = read_messages(&buf, false, &mut |_, _, _| Err("no")).unwrap_err();
        assert!(matches!(e, Failure::Visit("no")), "{e:?}");
    }

    /// Offsets and ends of the chunk records of `buf`.
    fn chunks(buf: &[u8]) -> Vec<(usize, usize)> {
        records(buf, MAGIC.len(), buf.len() - MAGIC.len())
            .map(Result::unwrap)
            .filter(|r| r.1 == mcap::records::op::CHUNK)
            .map(|r| (r.0, r.0 + 9 + r.2.len()))
            .collect()
    }

    #[test]
    fn a_flipped_bit_fails_the_crc_of_its_chunk_or_section_and_salvage_keeps_the_rest() {
        for compression in [None, Some(mcap::Compression::Zstd)] {
            let buf = bag(compression, 2000);
            let all = in_place(&buf).unwrap();
            let starts = chunks(&buf);
            assert!(starts.len() > 2, "{compression:?}: several chunks");
            // A bit near the end of the second chunk's data.
            let mut bad = buf.clone();
            let at = starts[1].1 - 20;
            bad[at] ^= 0x10;
            let e = in_place(&bad).unwrap_err();
            let name = format!("the chunk at byte {} fails its check", starts[1].0);
            assert!(e.contains(&name), "{compression:?}: {e}");
            let mut kept = 0;
            let flaws = read_messages(&bad, true, &mut |_, _, _| {
                kept += 1;
                Ok::<(), ()>(())
            })
            .unwrap();
            let what: Vec<String> = flaws.iter().map(ToString::to_string).collect();
            assert!(what[0].contains(&name), "{what:?}");
            assert!(
                what.iter().any(|w| w.contains("the data section")),
                "{what:?}"
            );
            assert!(kept > 0 && kept < all.len(), "{kept} of {}", all.len());
        }
        // A bit in the summary (after the data end).
        let buf = bag(Some(mcap::Compression::Zstd), 200);
        let mut bad = buf.clone();
        let at = bad.len() - MAGIC.len() - 30;
        bad[at] ^= 1;
        let e = in_place(&bad).unwrap_err();
        assert!(e.contains("the summary (bytes"), "{e}");
    }
}
