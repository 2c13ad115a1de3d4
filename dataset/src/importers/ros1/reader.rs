//! The ROS 1 bag container, format 2.0 (<http://wiki.ros.org/Bags/Format/2.0>): the
//! magic line `#ROSBAG V2.0\n`, then records (`record`). After the bag header record
//! (op 0x03: `index_pos`, `conn_count`, `chunk_count`) come chunk records (0x05:
//! `compression` none / bz2 / lz4 — LZ4 *frame* format —, `size` uncompressed, data
//! holding connection (0x07) and message data (0x02) records), each followed by index
//! data records (0x04: per connection, the count and (time, offset) of its messages in
//! that chunk); from `index_pos` on, the connection records and one chunk info record
//! (0x06: chunk position, message count per connection) per chunk.
//!
//! A chunk's declared uncompressed size is capped and enforced while decompressing. A
//! bag cut off (a robot that lost power: no index, or a chunk that ends early) is
//! reported with the byte offset of the first incomplete record; when salvaging, every
//! complete message before it is read, including those at the start of the cut chunk.
//! The index records are checked against the chunks they describe. Errors are typed
//! ([`Ros1Error`]) with the offsets they concern.

use std::borrow::Cow;
use std::collections::BTreeMap;

use super::chunks::{add_connection, decompress, message, unpack_batch, walk_chunk};
use super::connection::{Connection, Message, Visit};
use super::error::{bad_record, Flaw, Flaws, Ros1Error};
use super::index::{check_chunk_infos, check_index, read_index, ChunkCounts, Index};
use super::record::{
    next_record, Next, Record, OP_BAG_HEADER, OP_CHUNK, OP_CONNECTION, OP_INDEX, OP_MESSAGE,
};
use crate::importers::bags::Failure;

/// The magic line a ROS 1 bag of format 2.0 starts with.
pub(super) const MAGIC: &[u8] = b"#ROSBAG V2.0\n";

/// Where a bag is cut off, and what could still be read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) struct Damage {
    /// Byte offset of the first incomplete record.
    pub offset: u64,
    /// Bytes from `offset` to the end of the file.
    pub bytes_lost: u64,
    /// Complete messages read from the cut chunk itself.
    pub messages_recovered: u64,
    /// Messages known lost (when the bag's index survives), if known.
    pub messages_lost: Option<u64>,
    /// What is wrong.
    pub what: Flaws,
}

/// What reading a bag gave.
#[derive(Debug)]
pub(super) struct Outcome {
    /// Messages read.
    pub messages: u64,
    /// Where the bag is cut off (only `Some` when salvaging).
    pub damage: Option<Damage>,
}

/// The chunk section: its complete records, where it is cut off, and the cut chunk.
struct Scan<'a> {
    records: Vec<Record<'a>>,
    cut: Option<(usize, Flaw)>,
    partial: Option<Record<'a>>,
}

/// The bag header record after the magic line, with its `index_pos`, `conn_count` and
/// `chunk_count`.
fn bag_header(bytes: &[u8]) -> Result<(Record<'_>, u64, u32, u32), Ros1Error> {
    if !bytes.starts_with(MAGIC) {
        return Err(Ros1Error::NotABag);
    }
    let offset = MAGIC.len();
    let header = match next_record(bytes, offset).map_err(bad_record)? {
        Next::Record(r) if r.op == OP_BAG_HEADER => r,
        Next::Record(r) => return Err(Ros1Error::NotBagHeader { offset, op: r.op }),
        Next::End | Next::Cut { .. } => {
            return Err(Ros1Error::BagHeaderCut {
                offset,
                len: bytes.len(),
            })
        }
    };
    let bad = |source| Ros1Error::BagHeader { offset, source };
    let f = &header.fields;
    let index_pos = f.u64("index_pos").map_err(bad)?;
    let conn_count = f.u32("conn_count").map_err(bad)?;
    let chunk_count = f.u32("chunk_count").map_err(bad)?;
    Ok((header, index_pos, conn_count, chunk_count))
}

/// Where the chunk section ends, and what is wrong with the index's position if it is
/// not there (then the section runs to the end of the file).
fn chunk_section_end(len: usize, header_end: usize, index_pos: u64) -> (usize, Option<Flaw>) {
    if index_pos == 0 {
        (len, Some(Flaw::NoIndex))
    } else if index_pos > len as u64 || index_pos < header_end as u64 {
        let flaw = Flaw::IndexPastEnd {
            index_pos,
            len: len as u64,
        };
        (len, Some(flaw))
    } else {
        (index_pos as usize, None)
    }
}

/// The records of the chunk section `[from, data_end)`, headers only; where it is cut
/// off and the cut chunk, if it is. A cut before the index is corruption, an error.
fn scan_chunks(bytes: &[u8], from: usize, data_end: usize) -> Result<Scan<'_>, Ros1Error> {
    let mut records: Vec<Record> = Vec::new();
    let chunk_section = &bytes[..data_end];
    let mut pos = from;
    loop {
        match next_record(chunk_section, pos).map_err(bad_record)? {
            Next::End => {
                return Ok(Scan {
                    records,
                    cut: None,
                    partial: None,
                })
            }
            Next::Cut {
                offset,
                what,
                partial,
            } => {
                let op = partial.as_ref().map(|r| r.op);
                let flaw = Flaw::RecordCut {
                    op,
                    offset,
                    cut: what,
                };
                if data_end < bytes.len() {
                    // Inside the file, before the index: corrupt, not truncated.
                    return Err(Ros1Error::CutBeforeIndex {
                        flaw,
                        index_at: data_end,
                    });
                }
                return Ok(Scan {
                    records,
                    cut: Some((offset, flaw)),
                    partial: partial.filter(|r| r.op == OP_CHUNK),
                });
            }
            Next::Record(r) => {
                pos = r.end;
                records.push(r);
            }
        }
    }
}

/// Reads the complete `records` of the chunk section in order (chunks decompressed a
/// batch at a time in parallel), every message to `visit`; returns each chunk's message
/// count per connection, for the chunk infos' check.
fn read_chunks<E>(
    records: &[Record],
    connections: &mut BTreeMap<u32, Connection>,
    visit: &mut Visit<E>,
) -> Result<ChunkCounts, Failure<Ros1Error, E>> {
    let mut last_chunk: Option<(usize, BTreeMap<u32, u32>)> = None;
    let mut per_chunk = ChunkCounts::new();
    let mut unpacked: BTreeMap<usize, Cow<[u8]>> = BTreeMap::new();
    for (i, r) in records.iter().enumerate() {
        match r.op {
            OP_CHUNK => {
                if !unpacked.contains_key(&r.offset) {
                    unpack_batch(records, i, &mut unpacked)?;
                }
                let data = unpacked.remove(&r.offset).expect("decompressed above");
                let mut counts = BTreeMap::new();
                walk_chunk(r.offset, &data, false, connections, &mut counts, visit)?;
                if let Some((off, prev)) = last_chunk.replace((r.offset, counts)) {
                    per_chunk.insert(off, prev);
                }
            }
            OP_INDEX => check_index(r, last_chunk.as_ref())?,
            OP_CONNECTION => add_connection(connections, r, None)?,
            OP_MESSAGE => {
                let m = message(r, connections, None)?;
                visit(&connections[&m.conn], &m).map_err(Failure::Visit)?;
            }
            op => {
                return Err(Failure::Container(Ros1Error::AmongChunks {
                    offset: r.offset,
                    op,
                }))
            }
        }
    }
    if let Some((off, prev)) = last_chunk {
        per_chunk.insert(off, prev);
    }
    Ok(per_chunk)
}

/// Reads the bag `bytes`: every message in file order goes to `visit` with its
/// connection. A cut-off bag is an error naming the offset unless `salvage`; any other
/// damage is an error, as is the first error of `visit` ([`Failure::Visit`]).
pub(super) fn read_bag<E>(
    bytes: &[u8],
    salvage: bool,
    mut visit: impl FnMut(&Connection, &Message) -> Result<(), E>,
) -> Result<Outcome, Failure<Ros1Error, E>> {
    let (header, index_pos, conn_count, chunk_count) = bag_header(bytes)?;
    let (data_end, misplaced) = chunk_section_end(bytes.len(), header.end, index_pos);
    let mut index = match misplaced {
        None => read_index(bytes, data_end, conn_count, chunk_count)?,
        Some(_) => Index {
            connections: BTreeMap::new(),
            chunk_infos: Vec::new(),
            cut: None,
        },
    };
    let scan = scan_chunks(bytes, header.end, data_end)?;
    let cut = scan.cut.or(index.cut);
    // Damage confined to the index loses no message: every chunk before it was read.
    let in_index = matches!(
        cut,
        Some((_, Flaw::IndexCut { .. } | Flaw::IndexMissing { .. }))
    );
    // The latest flaw first: the cut, then a misplaced index.
    let flaws: Vec<Flaw> = cut.iter().map(|c| c.1.clone()).chain(misplaced).collect();
    let offset = cut.as_ref().map_or(bytes.len(), |c| c.0);
    if !flaws.is_empty() && !salvage {
        return Err(Failure::Container(Ros1Error::Truncated {
            offset,
            flaws: Flaws(flaws),
            complete: scan.records.iter().filter(|r| r.op == OP_CHUNK).count(),
        }));
    }
    let mut messages = 0u64;
    let per_chunk = read_chunks(&scan.records, &mut index.connections, &mut |c, m| {
        messages += 1;
        visit(c, m)
    })?;
    let recovered = match &scan.partial {
        Some(p) => read_partial(p, &mut index.connections, &mut visit)?,
        None => 0,
    };
    messages += recovered;
    if flaws.is_empty() {
        check_chunk_infos(&index.chunk_infos, &per_chunk)?;
        return Ok(Outcome {
            messages,
            damage: None,
        });
    }
    Ok(Outcome {
        messages,
        damage: Some(Damage {
            offset: offset as u64,
            bytes_lost: (bytes.len() - offset) as u64,
            messages_recovered: recovered,
            messages_lost: in_index.then_some(0),
            what: Flaws(flaws),
        }),
    })
}

/// The complete messages at the start of the cut chunk `p`, to `visit`; returns how
/// many. What does not decompress or parse is lost quietly: it is the cut part.
fn read_partial<E>(
    p: &Record,
    connections: &mut BTreeMap<u32, Connection>,
    visit: &mut impl FnMut(&Connection, &Message) -> Result<(), E>,
) -> Result<u64, Failure<Ros1Error, E>> {
    let Ok(data) = decompress(p, true) else {
        return Ok(0);
    };
    let mut recovered = 0u64;
    let mut counts = BTreeMap::new();
    let walked = walk_chunk(
        p.offset,
        &data,
        true,
        connections,
        &mut counts,
        &mut |c, m| {
            recovered += 1;
            visit(c, m)
        },
    );
    match walked {
        Err(Failure::Visit(e)) => Err(Failure::Visit(e)),
        Ok(()) | Err(Failure::Container(_)) => Ok(recovered),
    }
}

#[cfg(test)]
mod tests {
    use super::super::testbag::tiny_bag;
    use super::*;

    fn values(bag: &[u8], salvage: bool) -> Result<(Vec<f64>, Outcome), String> {
        let mut out = Vec::new();
        let outcome = read_bag(bag, salvage, |c, m| {
            assert_eq!(c.topic, "/x");
            assert_eq!(m.time_ns, out.len() as i64 * 1_000_000_000);
            out.push(f64::from_le_bytes(m.data.try_into().unwrap()));
            Ok::<(), String>(())
        })
        .map_err(|e| e.to_string())?;
        Ok((out, outcome))
    }

    #[test]
    fn reads_every_message_in_order() {
        let bag = tiny_bag(3, 4);
        let (v, outcome) = values(&bag, false).unwrap();
        assert_eq!(v, (0..12).map(|k| k as f64).collect::<Vec<_>>());
        assert_eq!(outcome.messages, 12);
        assert!(outcome.damage.is_none());
    }

    #[test]
    fn a_cut_bag_names_the_offset_and_salvage_keeps_complete_messages() {
        let bag = tiny_bag(3, 4);
        // Cut in the middle of the second chunk, after its first message.
        let second = {
            let (v, _) = values(&bag, false).unwrap();
            assert_eq!(v.len(), 12);
            // First chunk: header 4096+13, then chunk 0.
            let mut pos = MAGIC.len() + 4096;
            for _ in 0..2 {
                // chunk then index record
                let Next::Record(r) = next_record(&bag, pos).unwrap() else {
                    panic!()
                };
                pos = r.end;
            }
            pos
        };
        let cut = second + 4 + 60 + 4 + 60;
        let e = values(&bag[..cut], false).unwrap_err();
        assert!(
            e.contains(&format!("byte {second}")) && e.contains("--salvage"),
            "{e}"
        );
        let (v, outcome) = values(&bag[..cut], true).unwrap();
        let d = outcome.damage.unwrap();
        assert_eq!(d.offset, second as u64);
        assert_eq!(d.bytes_lost, (cut - second) as u64);
        assert!(d.messages_recovered >= 1, "{d:?}");
        assert_eq!(v.len(), 4 + d.messages_recovered as usize);
        assert_eq!(outcome.messages as usize, v.len());
    }

    /// The bag's `index_pos` from its header record.
    fn index_pos(bag: &[u8]) -> usize {
        let (_, pos, _, _) = bag_header(bag).unwrap();
        pos as usize
    }

    #[test]
    fn a_bag_whose_index_is_gone_salvages_every_message_of_its_complete_chunks() {
        let bag = tiny_bag(3, 4);
        let cut = index_pos(&bag);
        assert!(cut < bag.len());
        let e = values(&bag[..cut], false).unwrap_err();
        assert!(e.contains("--salvage"), "{e}");
        let (v, outcome) = values(&bag[..cut], true).unwrap();
        assert_eq!(v, (0..12).map(|k| k as f64).collect::<Vec<_>>());
        let d = outcome.damage.unwrap();
        assert_eq!((d.bytes_lost, d.messages_recovered), (0, 0), "{d:?}");
        // Its connection records, as written inside the chunks, are enough: a bag with
        // index_pos zeroed (never closed) reads the same.
        let mut open = bag[..cut].to_vec();
        let at = open.windows(10).position(|w| w == b"index_pos=").unwrap() + 10;
        open[at..at + 8].copy_from_slice(&0u64.to_le_bytes());
        let (w, _) = values(&open, true).unwrap();
        assert_eq!(w, v);
    }

    #[test]
    fn every_prefix_fails_or_salvages_without_panicking() {
        let bag = tiny_bag(2, 3);
        for cut in 0..bag.len() {
            let strict = values(&bag[..cut], false);
            assert!(strict.is_err(), "cut at {cut} accepted");
            if let Ok((v, o)) = values(&bag[..cut], true) {
                assert_eq!(v.len() as u64, o.messages);
            }
        }
    }

    #[test]
    fn any_flipped_byte_is_read_or_refused_without_panicking() {
        let bag = tiny_bag(2, 3);
        for at in (0..bag.len()).filter(|&i| !(13 + 200..13 + 4096).contains(&i)) {
            for v in [0x00, 0xff, bag[at] ^ 0x01] {
                let mut b = bag.clone();
                b[at] = v;
                let _ = read_bag(&b, false, |_, _| Ok::<(), ()>(()));
                let _ = read_bag(&b, true, |_, _| Ok::<(), ()>(()));
            }
        }
    }

    #[test]
    fn a_chunk_info_that_miscounts_is_an_error() {
        let mut bag = tiny_bag(2, 3);
        // The last chunk info's count of connection 0 (its data's last 4 bytes).
        let n = bag.len();
        bag[n - 4] = 7;
        let e = values(&bag, false).unwrap_err();
        assert!(e.contains("chunk info record at byte"), "{e}");
    }

    #[test]
    fn corrupt_lengths_and_counts_are_errors() {
        let mut bag = tiny_bag(2, 3);
        // The chunk's declared uncompressed size, made too large to be plausible.
        let pos = bag.windows(5).position(|w| w == b"size=").unwrap() + 5;
        bag[pos..pos + 4].copy_from_slice(&u32::MAX.to_le_bytes());
        let e = values(&bag, true).unwrap_err();
        assert!(e.contains("uncompressed"), "{e}");
        let mut bag = tiny_bag(2, 3);
        // The first index data record's count (a field of 10 bytes: `count=` + u32).
        let pos = bag
            .windows(10)
            .position(|w| w == b"\x0a\0\0\0count=")
            .unwrap()
            + 10;
        bag[pos] = 9;
        let e = values(&bag, false).unwrap_err();
        assert!(
            e.contains("index data record at byte") && e.contains("9 entries"),
            "{e}"
        );
    }

    #[test]
    fn errors_are_typed_with_their_offsets() {
        use super::super::error::IndexError;
        let read = |b: &[u8], salvage| read_bag(b, salvage, |_, _| Ok::<(), ()>(()));
        // The last chunk info miscounts connection 0.
        let mut bag = tiny_bag(2, 3);
        let n = bag.len();
        bag[n - 4] = 7;
        match read(&bag, false) {
            Err(Failure::Container(Ros1Error::ChunkInfo {
                source:
                    IndexError::Counts {
                        declared, found, ..
                    },
                ..
            })) => assert_eq!((declared[&0], found[&0]), (7, 3)),
            other => panic!("{other:?}"),
        }
        // Cut just after the magic and a part of the bag header.
        match read(&tiny_bag(1, 1)[..MAGIC.len() + 6], true) {
            Err(Failure::Container(Ros1Error::BagHeaderCut { offset, len })) => {
                assert_eq!((offset, len), (MAGIC.len(), MAGIC.len() + 6))
            }
            other => panic!("{other:?}"),
        }
        // A visitor's error comes back as the visitor's.
        let bag = tiny_bag(1, 2);
        let e = read_bag(&bag, false, |_, _| Err("no")).unwrap_err();
        assert!(matches!(e, Failure::Visit("no")), "{e:?}");
    }
}
