//! What can be wrong with a ROS 1 bag's container (format 2.0,
//! <http://wiki.ros.org/Bags/Format/2.0>), typed, with where it is: the byte offset of the
//! record in the file (or in its chunk's data), the chunk's offset, the connection id.
//! Every message says what the record is, where, and what is wrong with it; the importer
//! names the file ([`crate::Error::Container`]).

use std::collections::BTreeMap;

use super::record::{op_name, BadRecord};
pub use super::record::{CutOff, FieldError};
use crate::importers::bags::MAX_CHUNK_BYTES;

/// One way a bag is damaged: what a salvage reports and a refusal names.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Flaw {
    /// A record of the index section is cut off.
    #[error("index record at byte {offset} is cut off: {cut}")]
    IndexCut {
        /// Offset of the record.
        offset: usize,
        /// How it is cut.
        cut: CutOff,
    },
    /// A record of the chunk section is cut off (`op` when its header is complete).
    #[error("{} record at byte {offset} is cut off: {cut}", op.map_or("record", op_name))]
    RecordCut {
        /// Its record type, when known.
        op: Option<u8>,
        /// Offset of the record.
        offset: usize,
        /// How it is cut.
        cut: CutOff,
    },
    /// The file ends where the bag header puts the index: the whole index section is
    /// gone, the chunks before it may be complete.
    #[error("the file ends at byte {index_pos}, where the bag header puts its index: the index section is gone")]
    IndexMissing {
        /// Where the header puts the index (the file's length).
        index_pos: usize,
    },
    /// The bag was never closed.
    #[error("the bag has no index (index_pos 0: it was never closed, e.g. the recorder stopped)")]
    NoIndex,
    /// The header points past the file.
    #[error("the bag header puts the index at byte {index_pos}, but the file has {len} bytes")]
    IndexPastEnd {
        /// Where the header puts the index.
        index_pos: u64,
        /// The file's length.
        len: u64,
    },
}

/// The flaws of a damaged bag, the latest found first, as one text (`; `-separated).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Flaws(pub Vec<Flaw>);

impl std::fmt::Display for Flaws {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for (i, flaw) in self.0.iter().enumerate() {
            if i > 0 {
                f.write_str("; ")?;
            }
            write!(f, "{flaw}")?;
        }
        Ok(())
    }
}

/// Where a record lies: at a byte of the file, or at a byte of the data of the chunk
/// record at `chunk`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Place {
    /// File offset.
    File(usize),
    /// Offset in the data of the chunk at file offset `chunk`.
    Chunk {
        /// File offset of the chunk record.
        chunk: usize,
        /// Offset in its uncompressed data.
        offset: usize,
    },
}

impl std::fmt::Display for Place {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Place::File(offset) => write!(f, "byte {offset}"),
            Place::Chunk { chunk, offset } => {
                write!(f, "chunk at byte {chunk}, byte {offset} of its data")
            }
        }
    }
}

/// What is wrong with a chunk record or its data.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ChunkError {
    /// A header field of the chunk record.
    #[error(transparent)]
    Field(#[from] FieldError),
    /// An implausible uncompressed size.
    #[error(
        "declares {size} bytes uncompressed, more than the {MAX_CHUNK_BYTES} a chunk may hold"
    )]
    TooLarge {
        /// The declared size.
        size: u64,
    },
    /// bz2 data that does not decompress.
    #[error("bz2: {0}")]
    Bz2(String),
    /// lz4 data that does not decompress.
    #[error("lz4: {0}")]
    Lz4(String),
    /// A compression the format does not define.
    #[error("unknown compression {0:?} (none, bz2 and lz4 are defined)")]
    UnknownCompression(String),
    /// Uncompressed data of another size than declared.
    #[error("declares {declared} bytes uncompressed, holds {found}")]
    Size {
        /// The declared size.
        declared: u64,
        /// The decompressed bytes.
        found: usize,
    },
    /// A record header in the chunk's data.
    #[error("record at byte {offset}: {source}")]
    Record {
        /// Offset in the chunk's data.
        offset: usize,
        /// What is wrong.
        source: FieldError,
    },
    /// A record of the chunk's data is cut off.
    #[error("the record at byte {offset} of its data is cut off: {cut}")]
    Cut {
        /// Offset in the chunk's data.
        offset: usize,
        /// How it is cut.
        cut: CutOff,
    },
    /// A record other than a connection or message in the chunk's data.
    #[error("unexpected {} record (op {op:#04x}) at byte {offset} of its data", op_name(*op))]
    Unexpected {
        /// Its record type.
        op: u8,
        /// Offset in the chunk's data.
        offset: usize,
    },
}

/// What is wrong with an index data or chunk info record.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum IndexError {
    /// A header field.
    #[error(transparent)]
    Field(#[from] FieldError),
    /// A version other than 1.
    #[error("version {0}, expected 1")]
    Version(u32),
    /// Data of another length than its count needs.
    #[error("{count} {what} need {need} bytes, it has {found}")]
    Length {
        /// The declared count.
        count: u64,
        /// What is counted (`entries`, `connections`).
        what: &'static str,
        /// The bytes those take.
        need: u64,
        /// The data's bytes.
        found: usize,
    },
    /// An index data record before any chunk.
    #[error("no chunk before it")]
    NoChunk,
    /// An index data record whose count is not the chunk's.
    #[error(
        "counts {count} messages of connection {conn}, the chunk at byte {chunk} holds {found}"
    )]
    Count {
        /// Its count.
        count: u32,
        /// The connection.
        conn: u32,
        /// The chunk before it.
        chunk: usize,
        /// The messages of the connection in that chunk.
        found: u32,
    },
    /// A chunk info naming no chunk.
    #[error("no chunk starts at byte {0}")]
    NoChunkAt(u64),
    /// A chunk info whose counts are not the chunk's.
    #[error(
        "counts {declared:?} messages per connection, the chunk at byte {chunk} holds {found:?}"
    )]
    Counts {
        /// Its counts per connection.
        declared: BTreeMap<u32, u32>,
        /// The chunk it names.
        chunk: u64,
        /// The chunk's counts.
        found: BTreeMap<u32, u32>,
    },
}

/// What is wrong with a connection or message data record.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RecordError {
    /// A field of its header or (connection) data.
    #[error(transparent)]
    Field(#[from] FieldError),
    /// A connection id defined twice, differently.
    #[error("connection {id} is defined twice, as {old_topic} ({old_type}) and {topic} ({ty})")]
    Redefined {
        /// The connection id.
        id: u32,
        /// The first definition's topic.
        old_topic: String,
        /// The first definition's type.
        old_type: String,
        /// The second definition's topic.
        topic: String,
        /// The second definition's type.
        ty: String,
    },
    /// A message of a connection no connection record defined before it.
    #[error("connection {0} is not defined by any connection record before it")]
    UnknownConnection(u32),
}

/// Why a ROS 1 bag cannot be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Ros1Error {
    /// No magic line.
    #[error("not a ROS 1 bag: it does not start with #ROSBAG V2.0")]
    NotABag,
    /// The first record is not the bag header.
    #[error("byte {offset}: expected the bag header record, found a {} record (op {op:#04x})", op_name(*op))]
    NotBagHeader {
        /// Its offset.
        offset: usize,
        /// Its record type.
        op: u8,
    },
    /// The bag header is cut off.
    #[error("the bag header at byte {offset} is cut off (file of {len} bytes)")]
    BagHeaderCut {
        /// Its offset.
        offset: usize,
        /// The file's length.
        len: usize,
    },
    /// A field of the bag header.
    #[error("bag header at byte {offset}: {source}")]
    BagHeader {
        /// Its offset.
        offset: usize,
        /// What is wrong.
        source: FieldError,
    },
    /// A record header of the file.
    #[error("record at byte {offset}: {source}")]
    Record {
        /// Its offset.
        offset: usize,
        /// What is wrong.
        source: FieldError,
    },
    /// A record that does not belong in the index section.
    #[error("byte {offset}: a {} record (op {op:#04x}) in the index section", op_name(*op))]
    InIndex {
        /// Its offset.
        offset: usize,
        /// Its record type.
        op: u8,
    },
    /// A record that does not belong among the chunks.
    #[error("byte {offset}: unexpected {} record (op {op:#04x}) among the chunks", op_name(*op))]
    AmongChunks {
        /// Its offset.
        offset: usize,
        /// Its record type.
        op: u8,
    },
    /// The index holds another number of connections than the bag header says.
    #[error("the bag header counts {declared} connections, the index holds {found}")]
    Connections {
        /// The header's count.
        declared: u32,
        /// The index's.
        found: usize,
    },
    /// The index holds another number of chunk infos than the bag header says.
    #[error("the bag header counts {declared} chunks, the index has {found} chunk infos")]
    Chunks {
        /// The header's count.
        declared: u32,
        /// The index's.
        found: usize,
    },
    /// A record cut off inside the file, before the index: corrupt, not truncated.
    #[error("{flaw} (before the index at byte {index_at})")]
    CutBeforeIndex {
        /// The cut record.
        flaw: Flaw,
        /// Where the index starts.
        index_at: usize,
    },
    /// A truncated or damaged bag, read without salvaging.
    #[error(
        "truncated or damaged at byte {offset}: {flaws}; {complete} chunks before it are \
         complete. Pass --salvage to import the complete messages"
    )]
    Truncated {
        /// Where the damage starts.
        offset: usize,
        /// What is wrong.
        flaws: Flaws,
        /// Complete chunks before it.
        complete: usize,
    },
    /// A chunk record or its data.
    #[error("chunk at byte {chunk}: {source}")]
    Chunk {
        /// The chunk's offset.
        chunk: usize,
        /// What is wrong.
        source: ChunkError,
    },
    /// A connection record.
    #[error("connection record at {at}: {source}")]
    Connection {
        /// Where it is.
        at: Place,
        /// What is wrong.
        source: Box<RecordError>,
    },
    /// A message data record.
    #[error("message record at {at}: {source}")]
    Message {
        /// Where it is.
        at: Place,
        /// What is wrong.
        source: Box<RecordError>,
    },
    /// An index data record.
    #[error("index data record at byte {offset}: {source}")]
    IndexData {
        /// Its offset.
        offset: usize,
        /// What is wrong.
        source: IndexError,
    },
    /// A chunk info record.
    #[error("chunk info record at byte {offset}: {source}")]
    ChunkInfo {
        /// Its offset.
        offset: usize,
        /// What is wrong.
        source: IndexError,
    },
}

/// A malformed record header of the file.
pub(super) fn bad_record(b: BadRecord) -> Ros1Error {
    Ros1Error::Record {
        offset: b.offset,
        source: b.source,
    }
}
