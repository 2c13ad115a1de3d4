//! The records of a ROS 1 bag (format 2.0, <http://wiki.ros.org/Bags/Format/2.0>):
//! `u32 header_len, header, u32 data_len, data`, each header a list of `u32 len,
//! name=value` fields with `op` giving the record type. Every length is checked against
//! the bytes that are there before anything is sliced.

/// A record header field that is malformed or missing.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FieldError {
    /// The length of a field runs past the header.
    #[error("a header field length is cut off")]
    LengthCut,
    /// A field runs past the header.
    #[error("a header field of {len} bytes runs past the header")]
    PastHeader {
        /// Its declared length.
        len: usize,
    },
    /// A field without `=`.
    #[error("a header field has no `=`")]
    NoEquals,
    /// A field the record needs is not there.
    #[error("no `{0}` field")]
    Missing(&'static str),
    /// A field of the wrong width.
    #[error("field `{name}` has {found} bytes, expected {expected}")]
    Width {
        /// The field.
        name: &'static str,
        /// Its bytes.
        found: usize,
        /// The bytes its type takes.
        expected: usize,
    },
    /// A text field that is not UTF-8.
    #[error("field `{0}` is not UTF-8")]
    NotUtf8(&'static str),
}

/// How a record is cut off by the end of the bytes it lies in.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CutOff {
    /// Fewer bytes than a header length.
    #[error("only {left} bytes left, too few for a record")]
    TooShort {
        /// Bytes left.
        left: usize,
    },
    /// The header runs past the end.
    #[error("its header declares {declared} bytes, only {left} are left")]
    Header {
        /// Declared header bytes.
        declared: usize,
        /// Bytes left after the length.
        left: usize,
    },
    /// The data length is missing.
    #[error("its data length is cut off")]
    DataLength,
    /// The data runs past the end.
    #[error("it declares {declared} data bytes, only {left} are left")]
    Data {
        /// Declared data bytes.
        declared: usize,
        /// Bytes left after the length.
        left: usize,
    },
}

/// Message data record.
pub(super) const OP_MESSAGE: u8 = 0x02;
/// Bag header record.
pub(super) const OP_BAG_HEADER: u8 = 0x03;
/// Index data record.
pub(super) const OP_INDEX: u8 = 0x04;
/// Chunk record.
pub(super) const OP_CHUNK: u8 = 0x05;
/// Chunk info record.
pub(super) const OP_CHUNK_INFO: u8 = 0x06;
/// Connection record.
pub(super) const OP_CONNECTION: u8 = 0x07;

/// The record type `op` in words.
pub(super) fn op_name(op: u8) -> &'static str {
    match op {
        OP_MESSAGE => "message data",
        OP_BAG_HEADER => "bag header",
        OP_INDEX => "index data",
        OP_CHUNK => "chunk",
        OP_CHUNK_INFO => "chunk info",
        OP_CONNECTION => "connection",
        _ => "unknown",
    }
}

/// A record's header fields.
pub(super) struct Fields<'a>(Vec<(&'a [u8], &'a [u8])>);

impl<'a> Fields<'a> {
    /// The fields of `header`.
    pub(super) fn parse(header: &'a [u8]) -> Result<Fields<'a>, FieldError> {
        let mut out = Vec::new();
        let mut pos = 0;
        while pos < header.len() {
            let len = read_u32(header, pos).ok_or(FieldError::LengthCut)? as usize;
            let field = header
                .get(pos + 4..)
                .and_then(|rest| rest.get(..len))
                .ok_or(FieldError::PastHeader { len })?;
            let eq = field
                .iter()
                .position(|&b| b == b'=')
                .ok_or(FieldError::NoEquals)?;
            out.push((&field[..eq], &field[eq + 1..]));
            pos += 4 + len;
        }
        Ok(Fields(out))
    }

    /// The value of field `name`.
    pub(super) fn get(&self, name: &'static str) -> Result<&'a [u8], FieldError> {
        self.0
            .iter()
            .find(|(n, _)| *n == name.as_bytes())
            .map(|(_, v)| *v)
            .ok_or(FieldError::Missing(name))
    }

    /// Field `name` as `N` little-endian bytes.
    fn bytes<const N: usize>(&self, name: &'static str) -> Result<[u8; N], FieldError> {
        let v = self.get(name)?;
        v.try_into().map_err(|_| FieldError::Width {
            name,
            found: v.len(),
            expected: N,
        })
    }

    /// Field `name` as a little-endian `u32`.
    pub(super) fn u32(&self, name: &'static str) -> Result<u32, FieldError> {
        self.bytes(name).map(u32::from_le_bytes)
    }

    /// Field `name` as a little-endian `u64`.
    pub(super) fn u64(&self, name: &'static str) -> Result<u64, FieldError> {
        self.bytes(name).map(u64::from_le_bytes)
    }

    /// Field `name` as text.
    pub(super) fn string(&self, name: &'static str) -> Result<String, FieldError> {
        String::from_utf8(self.get(name)?.to_vec()).map_err(|_| FieldError::NotUtf8(name))
    }

    /// The record type.
    fn op(&self) -> Result<u8, FieldError> {
        self.bytes::<1>("op").map(|[op]| op)
    }
}

/// One record in a byte buffer.
pub(super) struct Record<'a> {
    /// Offset of the record in its buffer.
    pub offset: usize,
    /// Record type.
    pub op: u8,
    /// Header fields.
    pub fields: Fields<'a>,
    /// The data; for a cut record, the part that is there.
    pub data: &'a [u8],
    /// Offset just past the record.
    pub end: usize,
}

/// The outcome of reading one record.
pub(super) enum Next<'a> {
    /// A complete record.
    Record(Record<'a>),
    /// No bytes left.
    End,
    /// The record at `offset` is cut off; `partial` has its header when that is complete.
    Cut {
        /// Offset of the record.
        offset: usize,
        /// How it is cut.
        what: CutOff,
        /// The record as far as it goes, when its header is complete.
        partial: Option<Record<'a>>,
    },
}

/// A record whose header is malformed: its offset and what is wrong.
#[derive(Debug)]
pub(super) struct BadRecord {
    /// Offset of the record in its buffer.
    pub offset: usize,
    /// What is wrong with its header.
    pub source: FieldError,
}

/// The little-endian `u32` at `pos` of `buf`, if the bytes are there.
pub(super) fn read_u32(buf: &[u8], pos: usize) -> Option<u32> {
    buf.get(pos..pos.checked_add(4)?)
        .map(|b| u32::from_le_bytes(b.try_into().expect("4 bytes")))
}

/// The record at `pos` of `buf` (which ends at `buf.len()`); malformed header fields are
/// an error, lengths past the end a cut.
pub(super) fn next_record(buf: &[u8], pos: usize) -> Result<Next<'_>, BadRecord> {
    let left = buf.len() - pos;
    if left == 0 {
        return Ok(Next::End);
    }
    let cut = |what, partial| {
        Ok(Next::Cut {
            offset: pos,
            what,
            partial,
        })
    };
    let Some(hlen) = read_u32(buf, pos) else {
        return cut(CutOff::TooShort { left }, None);
    };
    let hlen = hlen as usize;
    if hlen > left - 4 {
        let left = left - 4;
        return cut(
            CutOff::Header {
                declared: hlen,
                left,
            },
            None,
        );
    }
    let bad = |source| BadRecord {
        offset: pos,
        source,
    };
    let header = &buf[pos + 4..pos + 4 + hlen];
    let fields = Fields::parse(header).map_err(bad)?;
    let op = fields.op().map_err(bad)?;
    let dpos = pos + 4 + hlen;
    let partial = |fields, data| Record {
        offset: pos,
        op,
        fields,
        data,
        end: buf.len(),
    };
    let Some(dlen) = read_u32(buf, dpos) else {
        return cut(CutOff::DataLength, Some(partial(fields, &[])));
    };
    let dlen = dlen as usize;
    let avail = buf.len() - dpos - 4;
    if dlen > avail {
        let what = CutOff::Data {
            declared: dlen,
            left: avail,
        };
        return cut(what, Some(partial(fields, &buf[dpos + 4..])));
    }
    Ok(Next::Record(Record {
        offset: pos,
        op,
        fields,
        data: &buf[dpos + 4..dpos + 4 + dlen],
        end: dpos + 4 + dlen,
    }))
}
