//! The MCAP container (<https://mcap.dev/spec>) read in place: the magic, then records
//! (`u8 opcode, u64 length, body`), each parsed by the `mcap` crate's `parse_record` over
//! the mapped file, so schemas, channels and the messages of uncompressed chunks are
//! borrowed, never copied; a compressed chunk (zstd, lz4) is decompressed once by the
//! crate's `ChunkReader`. The checks are those of the crate's `MessageStream`: schema and
//! channel records linked and a differing redefinition refused (`ChannelAccumulator`),
//! every message on a channel defined before it, records after the data end parsed but
//! not re-checked (the summary repeats schemas and channels), the magic at both ends.

use std::borrow::Cow;

use mcap::read::{parse_record, ChannelAccumulator, ChunkReader};
use mcap::records::{MessageHeader, Record};
use mcap::{Channel, McapError, MAGIC};

use crate::importers::bags::Failure;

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

    /// Walks the records of the chunk at `offset`: in place when uncompressed, else
    /// decompressed once.
    fn chunk(
        &mut self,
        offset: usize,
        header: mcap::records::ChunkHeader,
        data: Cow<'a, [u8]>,
    ) -> Result<(), Failure<McapReadError, E>> {
        let bad = |source| Failure::Container(McapReadError::Record { offset, source });
        let Cow::Borrowed(data) = data else {
            unreachable!("parse_record borrows a chunk's data from the file");
        };
        if !header.compression.is_empty() {
            for record in ChunkReader::new(header, data).map_err(bad)? {
                self.record(offset, record.map_err(bad)?)?;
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
        for framed in records(data, 0, data.len()) {
            let (at, op, body) = framed.map_err(Failure::Container)?;
            let record = parse_record(op, body).map_err(|source| {
                Failure::Container(McapReadError::Record { offset: at, source })
            })?;
            self.record(offset, record)?;
        }
        Ok(())
    }
}

/// Reads the MCAP file `buf` (which starts with the magic): every message, in file
/// order, goes to `visit` with its channel and header; the first error of the file or of
/// `visit` ends the read.
pub(super) fn read_messages<'a, E>(
    buf: &'a [u8],
    visit: &mut Visit<'_, 'a, E>,
) -> Result<(), Failure<McapReadError, E>> {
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
    };
    let mut past_data_end = false;
    for framed in records(buf, MAGIC.len(), end) {
        let (offset, op, body) = framed.map_err(Failure::Container)?;
        let record = parse_record(op, body)
            .map_err(|source| Failure::Container(McapReadError::Record { offset, source }))?;
        match record {
            // The summary repeats schemas and channels: parsed, not re-checked.
            _ if past_data_end => {}
            Record::DataEnd(_) => past_data_end = true,
            record => reader.record(offset, record)?,
        }
    }
    match closed {
        true => Ok(()),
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
        read_messages(buf, &mut |c, h, d| {
            got.push((c.topic.clone(), h.log_time, d.to_vec()));
            Ok::<(), String>(())
        })
        .map_err(|e| e.to_string())?;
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
            let e = read_messages(&buf[..cut], &mut |_, _, _| {
                seen += 1;
                Ok::<(), ()>(())
            })
            .unwrap_err();
            assert!(matches!(e, Failure::Container(_)), "cut at {cut}: {e:?}");
            assert_eq!(seen == 500, all, "cut at {cut}: {seen} messages");
        }
        // A visitor's refusal comes back as its own.
        let e = read_messages(&buf, &mut |_, _, _| Err("no")).unwrap_err();
        assert!(matches!(e, Failure::Visit("no")), "{e:?}");
    }
}
