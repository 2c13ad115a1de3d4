//! The index of a ROS 1 bag (<http://wiki.ros.org/Bags/Format/2.0>): the connection and
//! chunk info records from `index_pos` on, and the index data records after each chunk,
//! checked against the chunks they describe (message counts per connection) and the bag
//! header's counts.

use std::collections::BTreeMap;

use super::chunks::add_connection;
use super::connection::Connection;
use super::error::{bad_record, Flaw, IndexError, Ros1Error};
use super::record::{next_record, Next, Record, OP_CHUNK_INFO, OP_CONNECTION};

/// A chunk info record: the chunk's offset, its message count per connection, and the
/// record's own offset.
pub(super) type ChunkInfo = (u64, BTreeMap<u32, u32>, usize);

/// Message counts per connection of each chunk, by chunk offset.
pub(super) type ChunkCounts = BTreeMap<usize, BTreeMap<u32, u32>>;

/// The index section: its connections and chunk infos, and where it is cut off.
pub(super) struct Index {
    /// Connections by id.
    pub connections: BTreeMap<u32, Connection>,
    /// Chunk infos in file order.
    pub chunk_infos: Vec<ChunkInfo>,
    /// Where the section is cut off, and how.
    pub cut: Option<(usize, Flaw)>,
}

/// The index section from `data_end`: its connections and chunk infos, checked against
/// the bag header's counts, or where it is cut off (then the counts are not checked).
pub(super) fn read_index(
    bytes: &[u8],
    data_end: usize,
    conn_count: u32,
    chunk_count: u32,
) -> Result<Index, Ros1Error> {
    let mut index = Index {
        connections: BTreeMap::new(),
        chunk_infos: Vec::new(),
        cut: None,
    };
    if data_end == bytes.len() && (conn_count > 0 || chunk_count > 0) {
        let flaw = Flaw::IndexMissing {
            index_pos: data_end,
        };
        index.cut = Some((data_end, flaw));
        return Ok(index);
    }
    let mut pos = data_end;
    loop {
        match next_record(bytes, pos).map_err(bad_record)? {
            Next::End => break,
            Next::Cut { offset, what, .. } => {
                index.cut = Some((offset, Flaw::IndexCut { offset, cut: what }));
                break;
            }
            Next::Record(r) => {
                match r.op {
                    OP_CONNECTION => add_connection(&mut index.connections, &r, None)?,
                    OP_CHUNK_INFO => index.chunk_infos.push(chunk_info(&r)?),
                    op => {
                        return Err(Ros1Error::InIndex {
                            offset: r.offset,
                            op,
                        })
                    }
                }
                pos = r.end;
            }
        }
    }
    if index.cut.is_none() {
        if index.connections.len() != conn_count as usize {
            return Err(Ros1Error::Connections {
                declared: conn_count,
                found: index.connections.len(),
            });
        }
        if index.chunk_infos.len() != chunk_count as usize {
            return Err(Ros1Error::Chunks {
                declared: chunk_count,
                found: index.chunk_infos.len(),
            });
        }
    }
    Ok(index)
}

/// Refuses a record whose `ver` field is not 1.
fn version_one(r: &Record) -> Result<(), IndexError> {
    match r.fields.u32("ver")? {
        1 => Ok(()),
        ver => Err(IndexError::Version(ver)),
    }
}

/// Refuses a record whose data does not hold `count` entries of `entry` bytes.
fn entries(r: &Record, count: u32, what: &'static str, entry: u64) -> Result<(), IndexError> {
    let need = u64::from(count) * entry;
    if r.data.len() as u64 != need {
        return Err(IndexError::Length {
            count: u64::from(count),
            what,
            need,
            found: r.data.len(),
        });
    }
    Ok(())
}

/// An index data record must count, for its connection, the messages the chunk before
/// it holds.
pub(super) fn check_index(
    r: &Record,
    chunk: Option<&(usize, BTreeMap<u32, u32>)>,
) -> Result<(), Ros1Error> {
    let checked = || -> Result<(), IndexError> {
        version_one(r)?;
        let conn = r.fields.u32("conn")?;
        let count = r.fields.u32("count")?;
        entries(r, count, "entries", 12)?;
        let Some((chunk, counts)) = chunk else {
            return Err(IndexError::NoChunk);
        };
        let found = counts.get(&conn).copied().unwrap_or(0);
        if found != count {
            return Err(IndexError::Count {
                count,
                conn,
                chunk: *chunk,
                found,
            });
        }
        Ok(())
    };
    checked().map_err(|source| Ros1Error::IndexData {
        offset: r.offset,
        source,
    })
}

/// A chunk info record: chunk position, message count per connection, and its offset.
fn chunk_info(r: &Record) -> Result<ChunkInfo, Ros1Error> {
    let checked = || -> Result<u64, IndexError> {
        version_one(r)?;
        let pos = r.fields.u64("chunk_pos")?;
        let count = r.fields.u32("count")?;
        entries(r, count, "connections", 8)?;
        Ok(pos)
    };
    let pos = checked().map_err(|source| Ros1Error::ChunkInfo {
        offset: r.offset,
        source,
    })?;
    let counts = r
        .data
        .chunks_exact(8)
        .map(|e| {
            (
                u32::from_le_bytes(e[..4].try_into().expect("4 bytes")),
                u32::from_le_bytes(e[4..].try_into().expect("4 bytes")),
            )
        })
        .collect();
    Ok((pos, counts, r.offset))
}

/// Each chunk info must name a chunk and count its messages per connection right.
pub(super) fn check_chunk_infos(
    infos: &[ChunkInfo],
    chunks: &ChunkCounts,
) -> Result<(), Ros1Error> {
    for (pos, counts, at) in infos {
        let at = |source| Ros1Error::ChunkInfo {
            offset: *at,
            source,
        };
        let found = usize::try_from(*pos).ok().and_then(|p| chunks.get(&p));
        let Some(found) = found else {
            return Err(at(IndexError::NoChunkAt(*pos)));
        };
        if found != counts {
            return Err(at(IndexError::Counts {
                declared: counts.clone(),
                chunk: *pos,
                found: found.clone(),
            }));
        }
    }
    Ok(())
}
