//! A tiny ROS 1 bag built byte by byte for the reader's tests: one connection, chunks
//! of messages, index data and chunk info records, an index section.

use super::reader::MAGIC;
use super::record::{OP_BAG_HEADER, OP_CHUNK, OP_CHUNK_INFO, OP_CONNECTION, OP_INDEX, OP_MESSAGE};

/// A header from `name=value` fields.
fn header(fields: &[(&str, &[u8])]) -> Vec<u8> {
    let mut h = Vec::new();
    for (n, v) in fields {
        h.extend(((n.len() + 1 + v.len()) as u32).to_le_bytes());
        h.extend(n.as_bytes());
        h.push(b'=');
        h.extend(*v);
    }
    h
}

fn record(fields: &[(&str, &[u8])], data: &[u8]) -> Vec<u8> {
    let h = header(fields);
    let mut r = (h.len() as u32).to_le_bytes().to_vec();
    r.extend(h);
    r.extend((data.len() as u32).to_le_bytes());
    r.extend(data);
    r
}

/// The connection record of `/x` (type `p/T` = `float64 v`), id 0.
fn connection() -> Vec<u8> {
    let conn_data = header(&[
        ("topic", b"/x"),
        ("type", b"p/T"),
        ("md5sum", b"0"),
        ("message_definition", b"float64 v\n"),
    ]);
    record(
        &[
            ("op", &[OP_CONNECTION]),
            ("conn", &0u32.to_le_bytes()),
            ("topic", b"/x"),
        ],
        &conn_data,
    )
}

/// Chunk `c` (at file offset `pos`, compression none; the connection record first in
/// chunk 0) of `per_chunk` messages, its index data record, and its chunk info record.
fn chunk(c: usize, per_chunk: usize, pos: u64) -> (Vec<u8>, Vec<u8>) {
    let mut inner = if c == 0 { connection() } else { Vec::new() };
    let mut index = Vec::new();
    for i in 0..per_chunk {
        let k = (c * per_chunk + i) as u64;
        let time = k; // k s, 0 ns
        index.extend((k as u32).to_le_bytes());
        index.extend(0u32.to_le_bytes());
        index.extend((inner.len() as u32).to_le_bytes());
        inner.extend(record(
            &[
                ("op", &[OP_MESSAGE]),
                ("conn", &0u32.to_le_bytes()),
                ("time", &time.to_le_bytes()),
            ],
            &(k as f64).to_le_bytes(),
        ));
    }
    let mut body = record(
        &[
            ("op", &[OP_CHUNK]),
            ("compression", b"none"),
            ("size", &(inner.len() as u32).to_le_bytes()),
        ],
        &inner,
    );
    body.extend(record(
        &[
            ("op", &[OP_INDEX]),
            ("ver", &1u32.to_le_bytes()),
            ("conn", &0u32.to_le_bytes()),
            ("count", &(per_chunk as u32).to_le_bytes()),
        ],
        &index,
    ));
    let mut counts = 0u32.to_le_bytes().to_vec();
    counts.extend((per_chunk as u32).to_le_bytes());
    let info = record(
        &[
            ("op", &[OP_CHUNK_INFO]),
            ("ver", &1u32.to_le_bytes()),
            ("chunk_pos", &pos.to_le_bytes()),
            ("start_time", &0u64.to_le_bytes()),
            ("end_time", &0u64.to_le_bytes()),
            ("count", &1u32.to_le_bytes()),
        ],
        &counts,
    );
    (body, info)
}

/// A bag with one connection (`/x`, type `p/T` = `float64 v`) and `chunks` chunks
/// (compression none) of `per_chunk` messages each; message k holds `k as f64` at
/// time k seconds.
pub(super) fn tiny_bag(chunks: usize, per_chunk: usize) -> Vec<u8> {
    let mut body = Vec::new();
    let mut infos = Vec::new();
    let first = MAGIC.len() + 4096;
    for c in 0..chunks {
        let (records, info) = chunk(c, per_chunk, (first + body.len()) as u64);
        body.extend(records);
        infos.extend(info);
    }
    let index_pos = (first + body.len()) as u64;
    let mut bag = MAGIC.to_vec();
    let h = header(&[
        ("op", &[OP_BAG_HEADER]),
        ("index_pos", &index_pos.to_le_bytes()),
        ("conn_count", &1u32.to_le_bytes()),
        ("chunk_count", &(chunks as u32).to_le_bytes()),
    ]);
    bag.extend((h.len() as u32).to_le_bytes());
    bag.extend(&h);
    let pad = 4096 - 8 - h.len();
    bag.extend((pad as u32).to_le_bytes());
    bag.extend(vec![b' '; pad]);
    bag.extend(body);
    bag.extend(connection());
    bag.extend(infos);
    bag
}
