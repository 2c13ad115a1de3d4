//! Field paths (`twist.linear.x`, `orientation_covariance[0]`) resolved once against a
//! connection's definition ([`Schema`]), then read from every decoded message
//! ([`Value`]): how the ROS 1 importer finds the fields a sensor needs without a
//! hard-coded layout.

use super::decode::{Need, Value};
use super::msgdef::{Arity, FieldType, Schema};

/// Why a field path does not name a field of a definition.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PathError {
    /// Not `name(.name)*` with optional `[index]`.
    #[error("bad field path {0:?}")]
    Malformed(String),
    /// A name the type does not have.
    #[error("{ty} has no field {field:?} (path {path:?})")]
    NoField {
        /// The type.
        ty: String,
        /// The name.
        field: String,
        /// The whole path.
        path: String,
    },
    /// An index on a field that is not an array.
    #[error("{ty}.{field} is not an array (path {path:?})")]
    NotArray {
        /// The type.
        ty: String,
        /// The field.
        field: String,
        /// The whole path.
        path: String,
    },
    /// An index past a fixed-size array.
    #[error("{ty}.{field} has {items} items (path {path:?})")]
    NoItem {
        /// The type.
        ty: String,
        /// The field.
        field: String,
        /// Its items.
        items: usize,
        /// The whole path.
        path: String,
    },
    /// A path going on past a field that is not a message.
    #[error("{ty}.{field} is not a message, so {path:?} cannot go on")]
    NotMessage {
        /// The type.
        ty: String,
        /// The field.
        field: String,
        /// The whole path.
        path: String,
    },
    /// An empty path.
    #[error("empty field path {0:?}")]
    Empty(String),
}

/// Why a decoded value is not what a sensor needs.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ValueError {
    /// A path step into something that is not a message.
    #[error("not a message")]
    NotMessage,
    /// An array shorter than the index.
    #[error("array has no item {0}")]
    NoItem(usize),
    /// A path without steps.
    #[error("empty path")]
    EmptyPath,
    /// Not a number.
    #[error("not a number")]
    NotNumber,
    /// Not a byte array.
    #[error("not a byte array")]
    NotBytes,
    /// A string that is not UTF-8.
    #[error("string is not UTF-8")]
    NotUtf8,
    /// Not a string.
    #[error("not a string")]
    NotString,
    /// Not an array of strings.
    #[error("not a string array")]
    NotStrings,
    /// An array holding something else than numbers.
    #[error("not a number array")]
    NotNumbers,
    /// Not an array.
    #[error("not an array")]
    NotArray,
    /// Not an unsigned integer.
    #[error("not an unsigned integer")]
    NotUnsigned,
    /// An integer too large for its column.
    #[error("too large")]
    TooLarge,
    /// A `header.stamp` that is not a `time`.
    #[error("header.stamp is not a time")]
    StampNotTime,
}

/// A field path resolved against a schema: field indices from the top message down, with
/// an item index where the path names one (`data[2]`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct FieldPath {
    /// Per level, the field index and the item index where the path names one.
    pub(super) steps: Vec<(usize, Option<usize>)>,
    /// The type of the value the path ends at.
    pub ty: FieldType,
    /// Whether it ends at an array (no item index given on an array field).
    pub arity: Arity,
}

impl FieldPath {
    /// Resolves the dotted `path` (`twist.linear.x`, `data[0]`) in `schema`'s top type.
    pub(crate) fn resolve(schema: &Schema, path: &str) -> Result<FieldPath, PathError> {
        let mut k = 0;
        let mut steps = Vec::new();
        let segments: Vec<&str> = path.split('.').collect();
        for (i, seg) in segments.iter().enumerate() {
            let (name, item) = match seg.split_once('[') {
                Some((n, rest)) => {
                    let idx = rest
                        .strip_suffix(']')
                        .and_then(|s| s.parse::<usize>().ok())
                        .ok_or_else(|| PathError::Malformed(path.into()))?;
                    (n, Some(idx))
                }
                None => (*seg, None),
            };
            let def = &schema.msgs[k];
            let (fi, f) = def
                .fields
                .iter()
                .enumerate()
                .find(|(_, f)| f.name == name)
                .ok_or_else(|| PathError::NoField {
                    ty: def.name.clone(),
                    field: name.into(),
                    path: path.into(),
                })?;
            if item.is_some() && f.arity == Arity::One {
                return Err(PathError::NotArray {
                    ty: def.name.clone(),
                    field: name.into(),
                    path: path.into(),
                });
            }
            if let Some(idx) = item {
                if let Arity::Fixed(n) = f.arity {
                    if idx >= n {
                        return Err(PathError::NoItem {
                            ty: def.name.clone(),
                            field: name.into(),
                            items: n,
                            path: path.into(),
                        });
                    }
                }
            }
            steps.push((fi, item));
            let arity = if item.is_some() { Arity::One } else { f.arity };
            if i + 1 == segments.len() {
                return Ok(FieldPath {
                    steps,
                    ty: f.ty,
                    arity,
                });
            }
            let (FieldType::Message(j), Arity::One) = (f.ty, arity) else {
                return Err(PathError::NotMessage {
                    ty: def.name.clone(),
                    field: name.into(),
                    path: path.into(),
                });
            };
            k = j;
        }
        Err(PathError::Empty(path.into()))
    }

    /// The value at this path in a message decoded by the same schema (an item of a
    /// `float64` array: see [`FieldPath::number`]).
    pub(crate) fn get<'v, 'a>(&self, value: &'v Value<'a>) -> Result<&'v Value<'a>, ValueError> {
        let mut v = value;
        for &(fi, item) in &self.steps {
            let Value::Msg(fields) = v else {
                return Err(ValueError::NotMessage);
            };
            v = &fields[fi];
            if let Some(idx) = item {
                let Value::Array(items) = v else {
                    return Err(ValueError::NoItem(idx));
                };
                v = items.get(idx).ok_or(ValueError::NoItem(idx))?;
            }
        }
        Ok(v)
    }

    /// The number at this path.
    pub(crate) fn number(&self, value: &Value) -> Result<f64, ValueError> {
        let (last, init) = self.steps.split_last().ok_or(ValueError::EmptyPath)?;
        if let (fi, Some(idx)) = *last {
            let mut v = value;
            for &(fj, _) in init {
                let Value::Msg(fields) = v else {
                    return Err(ValueError::NotMessage);
                };
                v = &fields[fj];
            }
            if let Value::Msg(fields) = v {
                if let Value::F64s(items) = &fields[fi] {
                    return items.get(idx).copied().ok_or(ValueError::NoItem(idx));
                }
            }
        }
        self.get(value)?.as_f64().ok_or(ValueError::NotNumber)
    }
}

/// What reading `paths` of `schema`'s top type needs: each path's last field whole,
/// the messages on the way field by field.
pub(crate) fn need_of(schema: &Schema, paths: &[&FieldPath]) -> Need {
    let top = Need::Fields(vec![Need::Skip; schema.msgs[0].fields.len()]);
    let mut root = top;
    for path in paths {
        let mut node = &mut root;
        let mut k = 0;
        for (i, &(fi, item)) in path.steps.iter().enumerate() {
            let Need::Fields(fields) = node else { break };
            let last = i + 1 == path.steps.len();
            if last || item.is_some() {
                fields[fi] = Need::All;
                break;
            }
            let FieldType::Message(j) = schema.msgs[k].fields[fi].ty else {
                fields[fi] = Need::All;
                break;
            };
            if fields[fi] == Need::Skip {
                fields[fi] = Need::Fields(vec![Need::Skip; schema.msgs[j].fields.len()]);
            }
            node = &mut fields[fi];
            k = j;
        }
    }
    root
}
