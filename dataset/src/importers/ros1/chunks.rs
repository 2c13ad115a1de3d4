//! The chunks of a ROS 1 bag (<http://wiki.ros.org/Bags/Format/2.0#Chunk>): decompressed
//! (none, bz2, or the LZ4 frame format; the declared size capped and enforced), a batch
//! at a time in parallel, and walked record by record: connection records (checked when
//! repeated) and message data records, each located in the file or in its chunk's data.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::io::Read;

use rayon::prelude::*;

use super::connection::{Connection, Message, Visit};
use super::error::{ChunkError, FieldError, Place, RecordError, Ros1Error};
use super::record::{next_record, Fields, Next, Record, OP_CHUNK, OP_CONNECTION, OP_MESSAGE};
use crate::importers::bags::Failure;
use crate::importers::bags::{inflate, MAX_CHUNK_BYTES};

/// Chunks decompressed in parallel at a time, at most.
const BATCH: usize = 16;
/// Uncompressed bytes a batch may declare (one chunk at least): bounds the memory held
/// by decompressed chunks whatever their headers claim.
const BATCH_BYTES: u64 = 256 << 20;

/// Decompresses the chunks of `records` from `i` on, a batch at a time in parallel, into
/// `unpacked` (by chunk offset).
pub(super) fn unpack_batch<'a>(
    records: &[Record<'a>],
    i: usize,
    unpacked: &mut BTreeMap<usize, Cow<'a, [u8]>>,
) -> Result<(), Ros1Error> {
    let mut declared = 0u64;
    let batch: Vec<&Record> = records[i..]
        .iter()
        .filter(|r| r.op == OP_CHUNK)
        .take(BATCH)
        .take_while(|r| {
            let first = declared == 0;
            declared += r.fields.u32("size").map_or(0, u64::from).max(1);
            first || declared <= BATCH_BYTES
        })
        .collect();
    let out: Vec<Result<Cow<[u8]>, Ros1Error>> =
        batch.par_iter().map(|r| decompress(r, false)).collect();
    for (r, d) in batch.iter().zip(out) {
        unpacked.insert(r.offset, d?);
    }
    Ok(())
}

/// The uncompressed data of a chunk record; `partial` for a cut chunk (keeps what
/// decompresses). The declared size is capped and enforced.
pub(super) fn decompress<'a>(r: &Record<'a>, partial: bool) -> Result<Cow<'a, [u8]>, Ros1Error> {
    let at = |source| Ros1Error::Chunk {
        chunk: r.offset,
        source,
    };
    let compression = r.fields.get("compression").map_err(|e| at(e.into()))?;
    let size = u64::from(r.fields.u32("size").map_err(|e| at(e.into()))?);
    if size > MAX_CHUNK_BYTES {
        return Err(at(ChunkError::TooLarge { size }));
    }
    let inflate = |reader: &mut dyn Read| inflate(reader, size, partial);
    let data: Cow<[u8]> = match compression {
        b"none" => Cow::Borrowed(r.data),
        b"bz2" => Cow::Owned(
            inflate(&mut bzip2::read::BzDecoder::new(r.data))
                .map_err(|e| at(ChunkError::Bz2(e)))?,
        ),
        b"lz4" => {
            let decoded = match lz4::Decoder::new(r.data) {
                Ok(mut d) => inflate(&mut d),
                Err(_) if partial => Ok(Vec::new()),
                Err(e) => Err(e.to_string()),
            };
            Cow::Owned(decoded.map_err(|e| at(ChunkError::Lz4(e)))?)
        }
        other => {
            let name = String::from_utf8_lossy(other).into_owned();
            return Err(at(ChunkError::UnknownCompression(name)));
        }
    };
    if !partial && data.len() as u64 != size {
        return Err(at(ChunkError::Size {
            declared: size,
            found: data.len(),
        }));
    }
    Ok(data)
}

/// Walks the records of one chunk's data (chunk record at `chunk`): connections are
/// added, messages counted per connection in `counts` and passed to `visit`. In a
/// `partial` chunk the walk stops quietly at the first cut record.
pub(super) fn walk_chunk<E>(
    chunk: usize,
    data: &[u8],
    partial: bool,
    connections: &mut BTreeMap<u32, Connection>,
    counts: &mut BTreeMap<u32, u32>,
    visit: &mut Visit<E>,
) -> Result<(), Failure<Ros1Error, E>> {
    let at = |source| Failure::Container(Ros1Error::Chunk { chunk, source });
    let mut pos = 0;
    loop {
        let next = next_record(data, pos).map_err(|b| {
            at(ChunkError::Record {
                offset: b.offset,
                source: b.source,
            })
        })?;
        let r = match next {
            Next::End => return Ok(()),
            Next::Cut { .. } if partial => return Ok(()),
            Next::Cut { offset, what, .. } => {
                return Err(at(ChunkError::Cut { offset, cut: what }))
            }
            Next::Record(r) => r,
        };
        match r.op {
            OP_CONNECTION => add_connection(connections, &r, Some(chunk))?,
            OP_MESSAGE => {
                let m = message(&r, connections, Some(chunk))?;
                *counts.entry(m.conn).or_default() += 1;
                visit(&connections[&m.conn], &m).map_err(Failure::Visit)?;
            }
            op => {
                return Err(at(ChunkError::Unexpected {
                    op,
                    offset: r.offset,
                }))
            }
        }
        pos = r.end;
    }
}

/// Where record `r` is: in the file, or in the data of the chunk at `chunk`.
fn place(r: &Record, chunk: Option<usize>) -> Place {
    match chunk {
        None => Place::File(r.offset),
        Some(chunk) => Place::Chunk {
            chunk,
            offset: r.offset,
        },
    }
}

/// Adds (or checks again) a connection record (in the data of the chunk at `chunk`, if
/// any).
pub(super) fn add_connection(
    connections: &mut BTreeMap<u32, Connection>,
    r: &Record,
    chunk: Option<usize>,
) -> Result<(), Ros1Error> {
    let at = |source: RecordError| Ros1Error::Connection {
        at: place(r, chunk),
        source: Box::new(source),
    };
    let field = |e: FieldError| at(e.into());
    let id = r.fields.u32("conn").map_err(field)?;
    let topic = r.fields.string("topic").map_err(field)?;
    let data = Fields::parse(r.data).map_err(field)?;
    let c = Connection {
        topic,
        msg_type: data.string("type").map_err(field)?,
        definition: data.string("message_definition").map_err(field)?,
    };
    match connections.get(&id) {
        Some(old) if *old != c => Err(at(RecordError::Redefined {
            id,
            old_topic: old.topic.clone(),
            old_type: old.msg_type.clone(),
            topic: c.topic,
            ty: c.msg_type,
        })),
        Some(_) => Ok(()),
        None => {
            connections.insert(id, c);
            Ok(())
        }
    }
}

/// A message data record (in the data of the chunk at `chunk`, if any).
pub(super) fn message<'a>(
    r: &Record<'a>,
    connections: &BTreeMap<u32, Connection>,
    chunk: Option<usize>,
) -> Result<Message<'a>, Ros1Error> {
    let at = |source: RecordError| Ros1Error::Message {
        at: place(r, chunk),
        source: Box::new(source),
    };
    let conn = r.fields.u32("conn").map_err(|e| at(e.into()))?;
    if !connections.contains_key(&conn) {
        return Err(at(RecordError::UnknownConnection(conn)));
    }
    let time = r.fields.u64("time").map_err(|e| at(e.into()))?;
    Ok(Message {
        conn,
        time_ns: time_ns(time),
        data: r.data,
    })
}

/// A `time` header field (u32 seconds, then u32 nanoseconds) in ns.
fn time_ns(field: u64) -> i64 {
    let (sec, nsec) = (field & 0xffff_ffff, field >> 32);
    (sec * 1_000_000_000 + nsec) as i64
}
