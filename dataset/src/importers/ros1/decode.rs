//! ROS 1 serialization (<http://wiki.ros.org/roscpp/Overview/MessagesSerializationAndAdaptingTypes>,
//! <http://wiki.ros.org/msg>): fields in definition order, little-endian, no padding;
//! strings and `T[]` arrays are a u32 length then the items, `T[N]` arrays only the
//! items, `time` / `duration` two 32-bit words. Decoded by a connection's [`Schema`], so
//! any message type whose definition the bag carries can be read; a length that runs
//! past the message, or bytes left over, is an error (the definition does not fit).

use super::msgdef::{Arity, FieldType, Primitive, Schema};

/// Why a message does not decode by its connection's definition.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    /// The message ends before a value.
    #[error("message ends at byte {len} but {need} more bytes are needed at byte {at}")]
    Short {
        /// The message's length.
        len: usize,
        /// Bytes the value needs.
        need: usize,
        /// Where the value starts.
        at: usize,
    },
    /// An array count larger than the bytes left can hold.
    #[error("array of {n} items at byte {at} does not fit in the {left} bytes left")]
    ArrayTooLong {
        /// The count.
        n: usize,
        /// Where the count is.
        at: usize,
        /// Bytes left after it.
        left: usize,
    },
    /// A fixed-size array whose byte size overflows.
    #[error("{n} items of {size} bytes overflow")]
    Overflow {
        /// Items.
        n: usize,
        /// Bytes per item.
        size: usize,
    },
    /// A `float64` array whose byte size overflows.
    #[error("array too large")]
    ArrayTooLarge,
    /// Bytes left after the last field.
    #[error(
        "{left} bytes left over after {used} of {len} bytes: the connection's definition does \
         not fit the message"
    )]
    LeftOver {
        /// Bytes not used.
        left: usize,
        /// Bytes used.
        used: usize,
        /// The message's length.
        len: usize,
    },
    /// A field that does not decode, named `Type.field`.
    #[error("{ty}.{field}: {source}")]
    Field {
        /// The type holding the field.
        ty: String,
        /// The field.
        field: String,
        /// What is wrong with it.
        source: Box<DecodeError>,
    },
}

/// A decoded value; strings and byte arrays borrow the message bytes.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Value<'a> {
    /// `bool`.
    Bool(bool),
    /// Signed integers.
    Int(i64),
    /// Unsigned integers.
    UInt(u64),
    /// `float32`.
    F32(f32),
    /// `float64`.
    F64(f64),
    /// `string` (bytes as sent; ROS does not promise UTF-8).
    Str(&'a [u8]),
    /// `time`: seconds, nanoseconds.
    Time(u32, u32),
    /// `duration`: seconds, nanoseconds.
    Duration(i32, i32),
    /// `uint8[]`, `uint8[N]` (and `char`): raw bytes.
    Bytes(&'a [u8]),
    /// `float64[]`, `float64[N]`.
    F64s(Vec<f64>),
    /// Any other array.
    Array(Vec<Value<'a>>),
    /// A message: its fields in definition order.
    Msg(Vec<Value<'a>>),
    /// A field that was stepped over (not asked for by a [`Need`]).
    Skipped,
}

impl Value<'_> {
    /// The value as a number, if it is one.
    pub(crate) fn as_f64(&self) -> Option<f64> {
        Some(match *self {
            Value::F64(v) => v,
            Value::F32(v) => f64::from(v),
            Value::Int(v) => v as f64,
            Value::UInt(v) => v as f64,
            Value::Bool(_)
            | Value::Str(_)
            | Value::Time(..)
            | Value::Duration(..)
            | Value::Bytes(_)
            | Value::F64s(_)
            | Value::Array(_)
            | Value::Msg(_)
            | Value::Skipped => return None,
        })
    }
}

/// Which fields of a message to decode: the rest is stepped over (lengths still checked)
/// and left as [`Value::Skipped`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum Need {
    /// Step over it.
    Skip,
    /// Decode it whole.
    All,
    /// A message: per field, what to do.
    Fields(Vec<Need>),
}

/// Decodes `data` as one message of `schema`'s top type; every byte must be used.
#[cfg(test)]
pub(crate) fn decode<'a>(schema: &Schema, data: &'a [u8]) -> Result<Value<'a>, DecodeError> {
    decode_needed(schema, data, &Need::All)
}

/// Decodes the fields `need` asks for of one message of `schema`'s top type, stepping
/// over the others; every byte must be used either way.
pub(crate) fn decode_needed<'a>(
    schema: &Schema,
    data: &'a [u8],
    need: &Need,
) -> Result<Value<'a>, DecodeError> {
    let mut r = Reader { data, pos: 0 };
    let v = r.message(schema, 0, need)?;
    if r.pos != data.len() {
        return Err(DecodeError::LeftOver {
            left: data.len() - r.pos,
            used: r.pos,
            len: data.len(),
        });
    }
    Ok(v)
}

struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], DecodeError> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.data.len());
        let Some(end) = end else {
            return Err(DecodeError::Short {
                len: self.data.len(),
                need: n,
                at: self.pos,
            });
        };
        let s = &self.data[self.pos..end];
        self.pos = end;
        Ok(s)
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], DecodeError> {
        Ok(self.take(N)?.try_into().expect("N bytes taken"))
    }

    fn u32(&mut self) -> Result<u32, DecodeError> {
        Ok(u32::from_le_bytes(self.array()?))
    }

    /// A `T[]` count, checked against the bytes left (each item takes `min_size`).
    fn count(&mut self, min_size: usize) -> Result<usize, DecodeError> {
        let at = self.pos;
        let n = self.u32()? as usize;
        let left = self.data.len() - self.pos;
        if n.saturating_mul(min_size.max(1)) > left && !(min_size == 0 && n <= left) {
            return Err(DecodeError::ArrayTooLong { n, at, left });
        }
        Ok(n)
    }

    fn message(
        &mut self,
        schema: &Schema,
        k: usize,
        need: &Need,
    ) -> Result<Value<'a>, DecodeError> {
        let def = &schema.msgs[k];
        let mut fields = Vec::with_capacity(def.fields.len());
        for (fi, f) in def.fields.iter().enumerate() {
            let field_need = match need {
                Need::Fields(n) => &n[fi],
                other => other,
            };
            let v = match (field_need, f.ty, f.arity) {
                (Need::Skip, ty, arity) => self.skip(schema, ty, arity).map(|()| Value::Skipped),
                (Need::Fields(_), FieldType::Message(j), Arity::One) => {
                    self.message(schema, j, field_need)
                }
                (_, ty, arity) => self.field(schema, ty, arity),
            };
            fields.push(v.map_err(|e| DecodeError::Field {
                ty: def.name.clone(),
                field: f.name.clone(),
                source: Box::new(e),
            })?);
        }
        Ok(Value::Msg(fields))
    }

    /// Steps over one field.
    fn skip(&mut self, schema: &Schema, ty: FieldType, arity: Arity) -> Result<(), DecodeError> {
        let fixed = match ty {
            FieldType::Primitive(Primitive::String) => None,
            FieldType::Primitive(p) => Some(p.size()),
            FieldType::Message(k) => schema.msgs[k].fixed_size,
        };
        let n = match arity {
            Arity::One => 1,
            Arity::Fixed(n) => n,
            Arity::Dynamic => self.count(element_size(schema, ty))?,
        };
        match fixed {
            Some(size) => {
                let bytes = size
                    .checked_mul(n)
                    .ok_or(DecodeError::Overflow { n, size })?;
                self.take(bytes).map(|_| ())
            }
            None => {
                for _ in 0..n {
                    match ty {
                        FieldType::Message(k) => {
                            self.message(schema, k, &Need::Skip)?;
                        }
                        FieldType::Primitive(_) => {
                            let len = self.count(1)?;
                            self.take(len)?;
                        }
                    }
                }
                Ok(())
            }
        }
    }

    /// Decodes one field whole.
    fn field(
        &mut self,
        schema: &Schema,
        ty: FieldType,
        arity: Arity,
    ) -> Result<Value<'a>, DecodeError> {
        match (ty, arity) {
            (ty, Arity::One) => self.one(schema, ty),
            (FieldType::Primitive(Primitive::UInt8), Arity::Fixed(n)) => {
                self.take(n).map(Value::Bytes)
            }
            (FieldType::Primitive(Primitive::UInt8), Arity::Dynamic) => {
                let n = self.count(1)?;
                self.take(n).map(Value::Bytes)
            }
            (FieldType::Primitive(Primitive::Float64), arity) => {
                let n = match arity {
                    Arity::Fixed(n) => n,
                    // `One` took the first arm.
                    Arity::One | Arity::Dynamic => self.count(8)?,
                };
                let bytes = self.take(n.checked_mul(8).ok_or(DecodeError::ArrayTooLarge)?)?;
                Ok(Value::F64s(
                    bytes
                        .chunks_exact(8)
                        .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
                        .collect(),
                ))
            }
            (ty, arity) => {
                let n = match arity {
                    Arity::Fixed(n) => n,
                    // `One` took the first arm.
                    Arity::One | Arity::Dynamic => self.count(element_size(schema, ty))?,
                };
                (0..n)
                    .map(|_| self.one(schema, ty))
                    .collect::<Result<Vec<_>, _>>()
                    .map(Value::Array)
            }
        }
    }

    fn one(&mut self, schema: &Schema, ty: FieldType) -> Result<Value<'a>, DecodeError> {
        let p = match ty {
            FieldType::Message(k) => return self.message(schema, k, &Need::All),
            FieldType::Primitive(p) => p,
        };
        Ok(match p {
            Primitive::Bool => Value::Bool(self.array::<1>()?[0] != 0),
            Primitive::Int8 => Value::Int(i64::from(i8::from_le_bytes(self.array()?))),
            Primitive::UInt8 => Value::UInt(u64::from(self.array::<1>()?[0])),
            Primitive::Int16 => Value::Int(i64::from(i16::from_le_bytes(self.array()?))),
            Primitive::UInt16 => Value::UInt(u64::from(u16::from_le_bytes(self.array()?))),
            Primitive::Int32 => Value::Int(i64::from(i32::from_le_bytes(self.array()?))),
            Primitive::UInt32 => Value::UInt(u64::from(self.u32()?)),
            Primitive::Int64 => Value::Int(i64::from_le_bytes(self.array()?)),
            Primitive::UInt64 => Value::UInt(u64::from_le_bytes(self.array()?)),
            Primitive::Float32 => Value::F32(f32::from_le_bytes(self.array()?)),
            Primitive::Float64 => Value::F64(f64::from_le_bytes(self.array()?)),
            Primitive::String => {
                let n = self.count(1)?;
                Value::Str(self.take(n)?)
            }
            Primitive::Time => Value::Time(self.u32()?, self.u32()?),
            Primitive::Duration => Value::Duration(
                i32::from_le_bytes(self.array()?),
                i32::from_le_bytes(self.array()?),
            ),
        })
    }
}

/// Fewest bytes one item of `ty` takes.
fn element_size(schema: &Schema, ty: FieldType) -> usize {
    match ty {
        FieldType::Primitive(p) => p.size(),
        FieldType::Message(k) => schema.msgs[k].min_size,
    }
}

#[cfg(test)]
mod tests {
    use super::super::msgdef::parse;
    use super::super::path::{need_of, FieldPath};
    use super::*;

    fn le(parts: &[&[u8]]) -> Vec<u8> {
        parts.concat()
    }

    #[test]
    fn decodes_header_strings_and_arrays() {
        let schema = parse(
            "sensor_msgs/JointState",
            "Header header\nstring[] name\nfloat64[] velocity\nuint8[] raw\nfloat32[2] pair\n\
             ===\nMSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n",
        )
        .unwrap();
        let data = le(&[
            &7u32.to_le_bytes(),
            &10u32.to_le_bytes(),
            &20u32.to_le_bytes(),
            &2u32.to_le_bytes(),
            b"ab",
            &1u32.to_le_bytes(),
            &1u32.to_le_bytes(),
            b"w",
            &1u32.to_le_bytes(),
            &0.5f64.to_le_bytes(),
            &3u32.to_le_bytes(),
            &[1, 2, 3],
            &1.5f32.to_le_bytes(),
            &(-2.0f32).to_le_bytes(),
        ]);
        let v = decode(&schema, &data).unwrap();
        let get = |p: &str| {
            FieldPath::resolve(&schema, p)
                .unwrap()
                .get(&v)
                .unwrap()
                .clone()
        };
        assert_eq!(get("header.seq"), Value::UInt(7));
        assert_eq!(get("header.stamp"), Value::Time(10, 20));
        assert_eq!(get("header.frame_id"), Value::Str(b"ab"));
        assert_eq!(get("name"), Value::Array(vec![Value::Str(b"w")]));
        assert_eq!(get("velocity"), Value::F64s(vec![0.5]));
        let v0 = FieldPath::resolve(&schema, "velocity[0]").unwrap();
        assert_eq!(v0.number(&v), Ok(0.5));
        assert_eq!(get("raw"), Value::Bytes(&[1, 2, 3]));
        assert_eq!(get("pair[1]").as_f64(), Some(-2.0));
        assert!(FieldPath::resolve(&schema, "header.nope").is_err());
        assert!(FieldPath::resolve(&schema, "pair[2]").is_err());
        assert!(FieldPath::resolve(&schema, "name.x").is_err());
    }

    #[test]
    fn only_the_needed_fields_are_decoded() {
        let schema = parse(
            "p/T",
            "string name\nfloat64[4] cov\nInner a\nInner b\nuint8[] raw\n===\nMSG: p/Inner\nfloat64 x\nstring[] tags\n",
        )
        .unwrap();
        let mut data = Vec::new();
        data.extend(3u32.to_le_bytes());
        data.extend(b"abc");
        for v in [1.0f64, 2.0, 3.0, 4.0] {
            data.extend(v.to_le_bytes());
        }
        for x in [5.0f64, 6.0] {
            data.extend(x.to_le_bytes());
            data.extend(1u32.to_le_bytes());
            data.extend(1u32.to_le_bytes());
            data.extend(b"t");
        }
        data.extend(2u32.to_le_bytes());
        data.extend([9, 9]);
        let bx = FieldPath::resolve(&schema, "b.x").unwrap();
        let cov = FieldPath::resolve(&schema, "cov[1]").unwrap();
        let need = need_of(&schema, &[&bx, &cov]);
        let v = decode_needed(&schema, &data, &need).unwrap();
        assert_eq!(bx.get(&v).unwrap(), &Value::F64(6.0));
        assert_eq!(cov.number(&v), Ok(2.0));
        let Value::Msg(fields) = &v else { panic!() };
        assert_eq!(fields[0], Value::Skipped);
        assert_eq!(fields[2], Value::Skipped);
        assert_eq!(fields[4], Value::Skipped);
        assert_eq!(v, {
            let full = decode(&schema, &data).unwrap();
            let Value::Msg(mut f) = full else { panic!() };
            f[0] = Value::Skipped;
            f[2] = Value::Skipped;
            f[4] = Value::Skipped;
            let Value::Msg(b) = &mut f[3] else { panic!() };
            b[1] = Value::Skipped;
            Value::Msg(f)
        });
        // Skipping still checks every length.
        assert!(decode_needed(&schema, &data[..data.len() - 1], &need).is_err());
        let mut longer = data.clone();
        longer.push(0);
        assert!(decode_needed(&schema, &longer, &need).is_err());
    }

    #[test]
    fn short_long_and_huge_inputs_are_errors() {
        let schema = parse("p/T", "float64[] v\n").unwrap();
        let mut data = 2u32.to_le_bytes().to_vec();
        data.extend(1.0f64.to_le_bytes());
        let e = decode(&schema, &data).unwrap_err().to_string();
        assert!(e.contains("does not fit"), "{e}");
        data.extend(2.0f64.to_le_bytes());
        assert!(decode(&schema, &data).is_ok());
        data.push(0);
        let e = decode(&schema, &data).unwrap_err().to_string();
        assert!(e.contains("left over"), "{e}");
        // A count of 4 billion items is refused before anything is allocated.
        let e = decode(&schema, &u32::MAX.to_le_bytes())
            .unwrap_err()
            .to_string();
        assert!(e.contains("does not fit"), "{e}");
    }
}
