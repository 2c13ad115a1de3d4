//! ROS 1 message definitions as a bag's connection records carry them
//! (<http://wiki.ros.org/msg>, `message_definition` in
//! <http://wiki.ros.org/Bags/Format/2.0#Connection>): the main type's `.msg` text, then
//! each type it uses once, after a line of `=` and a `MSG: pkg/Type` line. Constants are
//! skipped (they take no bytes on the wire); `Header` means `std_msgs/Header`; an
//! unqualified type is looked up in the package of the type that uses it.

use std::collections::BTreeMap;

/// A built-in field type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Primitive {
    /// `bool` (1 byte).
    Bool,
    /// `int8`, also `byte` in ROS 1.
    Int8,
    /// `uint8`, also `char` in ROS 1.
    UInt8,
    /// `int16`.
    Int16,
    /// `uint16`.
    UInt16,
    /// `int32`.
    Int32,
    /// `uint32`.
    UInt32,
    /// `int64`.
    Int64,
    /// `uint64`.
    UInt64,
    /// `float32`.
    Float32,
    /// `float64`.
    Float64,
    /// `string`: u32 length, then the bytes.
    String,
    /// `time`: u32 seconds, u32 nanoseconds.
    Time,
    /// `duration`: i32 seconds, i32 nanoseconds.
    Duration,
}

impl Primitive {
    fn from_name(name: &str) -> Option<Primitive> {
        Some(match name {
            "bool" => Primitive::Bool,
            "int8" | "byte" => Primitive::Int8,
            "uint8" | "char" => Primitive::UInt8,
            "int16" => Primitive::Int16,
            "uint16" => Primitive::UInt16,
            "int32" => Primitive::Int32,
            "uint32" => Primitive::UInt32,
            "int64" => Primitive::Int64,
            "uint64" => Primitive::UInt64,
            "float32" => Primitive::Float32,
            "float64" => Primitive::Float64,
            "string" => Primitive::String,
            "time" => Primitive::Time,
            "duration" => Primitive::Duration,
            _ => return None,
        })
    }

    /// Bytes on the wire (for a string: at least its length prefix).
    pub(crate) fn size(self) -> usize {
        match self {
            Primitive::Bool | Primitive::Int8 | Primitive::UInt8 => 1,
            Primitive::Int16 | Primitive::UInt16 => 2,
            Primitive::Int32 | Primitive::UInt32 | Primitive::Float32 | Primitive::String => 4,
            Primitive::Int64
            | Primitive::UInt64
            | Primitive::Float64
            | Primitive::Time
            | Primitive::Duration => 8,
        }
    }
}

/// The type of a field: built in, or a message (index into [`Schema::msgs`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum FieldType {
    /// A built-in type.
    Primitive(Primitive),
    /// A message type.
    Message(usize),
}

/// Whether a field is one value or an array.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Arity {
    /// One value.
    One,
    /// `T[N]`: exactly N values, no length on the wire.
    Fixed(usize),
    /// `T[]`: a u32 count, then the values.
    Dynamic,
}

/// One field of a message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Field {
    /// Field name.
    pub name: String,
    /// Element type.
    pub ty: FieldType,
    /// One value or an array.
    pub arity: Arity,
}

/// One message type: its full name and fields in wire order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct MsgDef {
    /// `pkg/Type`.
    pub name: String,
    /// Fields in wire order.
    pub fields: Vec<Field>,
    /// Fewest bytes a message of this type takes on the wire.
    pub min_size: usize,
    /// Its size when every message of the type has the same (no strings, no `T[]`).
    pub fixed_size: Option<usize>,
}

/// A connection's definition, resolved: `msgs[0]` is the connection's type.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Schema {
    /// Every type used, the connection's type first.
    pub msgs: Vec<MsgDef>,
}

/// What is wrong with a connection's message definition: the type and line, or the type
/// that is missing.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DefinitionError {
    /// A separator line is the last line.
    #[error("definition of {top} ends after a separator")]
    EndsAfterSeparator {
        /// The connection's type.
        top: String,
    },
    /// A separator not followed by `MSG: pkg/Type`.
    #[error(
        "definition of {top}, line {line}: expected `MSG: pkg/Type` after the separator, \
         found {found:?}"
    )]
    NoTypeLine {
        /// The connection's type.
        top: String,
        /// 1-based line.
        line: usize,
        /// The line found.
        found: String,
    },
    /// One type defined twice.
    #[error("definition of {top}: type {ty} is given twice")]
    TypeTwice {
        /// The connection's type.
        top: String,
        /// The repeated type.
        ty: String,
    },
    /// A malformed field line.
    #[error("definition of {ty}, line {line}: {problem}")]
    Line {
        /// The type the line belongs to.
        ty: String,
        /// 1-based line.
        line: usize,
        /// What is wrong with it.
        problem: LineError,
    },
    /// A type used and not defined.
    #[error("type {ty} is used but not defined in the definition of {top}")]
    Undefined {
        /// The missing type.
        ty: String,
        /// The connection's type.
        top: String,
    },
    /// A field of a type not defined.
    #[error("type {base} of field {ty}.{field} is not defined in the definition of {top}")]
    UndefinedField {
        /// The field's type as written.
        base: String,
        /// The type holding the field.
        ty: String,
        /// The field.
        field: String,
        /// The connection's type.
        top: String,
    },
    /// A type that contains itself (no message of it could end).
    #[error("definition of {top}: type {ty} contains itself")]
    ContainsItself {
        /// The connection's type.
        top: String,
        /// The recursive type.
        ty: String,
    },
}

/// What is wrong with one line of a `.msg` text.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LineError {
    /// Not `type name`.
    #[error("expected `type name`, found {0:?}")]
    NotTypeName(String),
    /// A field name that is not an identifier.
    #[error("bad field name {0:?}")]
    BadName(String),
    /// An array type without its `]`.
    #[error("bad array type {0:?}")]
    BadArray(String),
    /// An array length that is not a number.
    #[error("bad array length in {0:?}")]
    BadLength(String),
    /// An empty type.
    #[error("bad type {0:?}")]
    BadType(String),
}

/// One field as written, before its type is resolved.
struct RawField {
    base: String,
    arity: Arity,
    name: String,
}

/// The fields of each type of a definition, by full name, as written.
type Sections = BTreeMap<String, Vec<RawField>>;

/// Parses the definition `text` of type `type_name` (`pkg/Type`, ROS 1 or ROS 2 style);
/// the error names the type and line that is wrong, or the type that is missing.
pub(crate) fn parse(type_name: &str, text: &str) -> Result<Schema, DefinitionError> {
    let top = ros1_name(type_name);
    let sections = sections(&top, text)?;
    let mut msgs = resolve(&top, &sections)?;
    compute_min_sizes(&mut msgs, &top)?;
    Ok(Schema { msgs })
}

/// The sections of a definition: the top type's fields, then each `MSG: pkg/Type`'s.
fn sections(top: &str, text: &str) -> Result<Sections, DefinitionError> {
    let mut sections = Sections::new();
    let mut order = vec![top.to_string()];
    let mut current = top.to_string();
    let mut fields = Vec::new();
    let mut lines = text.lines().enumerate().peekable();
    while let Some((i, line)) = lines.next() {
        let trimmed = line.trim();
        if trimmed.len() >= 3 && trimmed.bytes().all(|b| b == b'=') {
            sections.insert(current.clone(), std::mem::take(&mut fields));
            // The next non-empty line names the type that follows.
            let (j, header) = loop {
                match lines.next() {
                    Some((_, l)) if l.trim().is_empty() => continue,
                    Some((j, l)) => break (j, l.trim()),
                    None => return Err(DefinitionError::EndsAfterSeparator { top: top.into() }),
                }
            };
            let name = header.strip_prefix("MSG:").map(str::trim).ok_or_else(|| {
                DefinitionError::NoTypeLine {
                    top: top.into(),
                    line: j + 1,
                    found: header.into(),
                }
            })?;
            current = ros1_name(name);
            if sections.contains_key(&current) || order.contains(&current) {
                return Err(DefinitionError::TypeTwice {
                    top: top.into(),
                    ty: current,
                });
            }
            order.push(current.clone());
            continue;
        }
        let field = parse_line(line).map_err(|problem| DefinitionError::Line {
            ty: current.clone(),
            line: i + 1,
            problem,
        })?;
        fields.extend(field);
    }
    sections.insert(current, fields);
    Ok(sections)
}

/// The types reachable from `top`, in first-use order (`top` first), their fields'
/// types resolved; sizes still to be computed.
fn resolve(top: &str, sections: &Sections) -> Result<Vec<MsgDef>, DefinitionError> {
    let mut index: BTreeMap<String, usize> = BTreeMap::new();
    let mut queue = std::collections::VecDeque::from([top.to_string()]);
    index.insert(top.to_string(), 0);
    let mut msgs: Vec<MsgDef> = Vec::new();
    while let Some(name) = queue.pop_front() {
        let raw = sections
            .get(&name)
            .ok_or_else(|| DefinitionError::Undefined {
                ty: name.clone(),
                top: top.into(),
            })?;
        let pkg = name.split_once('/').map_or("", |(p, _)| p);
        let mut fields = Vec::with_capacity(raw.len());
        for f in raw {
            let ty = match Primitive::from_name(&f.base) {
                Some(p) => FieldType::Primitive(p),
                None => {
                    let full = resolve_name(&f.base, pkg, sections).ok_or_else(|| {
                        DefinitionError::UndefinedField {
                            base: f.base.clone(),
                            ty: name.clone(),
                            field: f.name.clone(),
                            top: top.into(),
                        }
                    })?;
                    let next = index.len();
                    let k = *index.entry(full.clone()).or_insert_with(|| {
                        queue.push_back(full);
                        next
                    });
                    FieldType::Message(k)
                }
            };
            fields.push(Field {
                name: f.name.clone(),
                ty,
                arity: f.arity,
            });
        }
        msgs.push(MsgDef {
            name,
            fields,
            min_size: 0,
            fixed_size: None,
        });
    }
    Ok(msgs)
}

/// `pkg/msg/Type` → `pkg/Type`.
fn ros1_name(name: &str) -> String {
    let name = name.trim();
    match name.split('/').collect::<Vec<_>>()[..] {
        [pkg, "msg", ty] => format!("{pkg}/{ty}"),
        _ => name.to_string(),
    }
}

/// The full name of type `base` used in package `pkg`, if the definition has it.
fn resolve_name(base: &str, pkg: &str, sections: &Sections) -> Option<String> {
    let candidates = if base == "Header" {
        vec!["std_msgs/Header".to_string()]
    } else if base.contains('/') {
        vec![ros1_name(base)]
    } else {
        vec![format!("{pkg}/{base}")]
    };
    for c in &candidates {
        if sections.contains_key(c) {
            return Some(c.clone());
        }
    }
    if base.contains('/') {
        return None;
    }
    // Some writers qualify dependencies with another package name: a unique match by
    // type name is accepted.
    let mut matches = sections
        .keys()
        .filter(|k| k.rsplit('/').next() == Some(base));
    match (matches.next(), matches.next()) {
        (Some(only), None) => Some(only.clone()),
        _ => None,
    }
}

/// One line of a `.msg` text: a field, or `None` for blank lines, comments and constants.
fn parse_line(line: &str) -> Result<Option<RawField>, LineError> {
    let hash = line.find('#');
    let eq = line.find('=');
    if let Some(e) = eq {
        if hash.is_none_or(|h| e < h) {
            return Ok(None); // a constant: `int32 X=1`, `string S=a # b`
        }
    }
    let code = hash.map_or(line, |h| &line[..h]).trim();
    if code.is_empty() {
        return Ok(None);
    }
    let mut tokens = code.split_whitespace();
    let (Some(ty), Some(name), None) = (tokens.next(), tokens.next(), tokens.next()) else {
        return Err(LineError::NotTypeName(code.into()));
    };
    if !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        || !name.starts_with(|c: char| c.is_ascii_alphabetic())
    {
        return Err(LineError::BadName(name.into()));
    }
    let (base, arity) = match ty.split_once('[') {
        None => (ty, Arity::One),
        Some((base, rest)) => {
            let inner = rest
                .strip_suffix(']')
                .ok_or_else(|| LineError::BadArray(ty.into()))?;
            if inner.is_empty() {
                (base, Arity::Dynamic)
            } else {
                let n = inner
                    .parse::<usize>()
                    .map_err(|_| LineError::BadLength(ty.into()))?;
                (base, Arity::Fixed(n))
            }
        }
    };
    if base.is_empty() {
        return Err(LineError::BadType(ty.into()));
    }
    Ok(Some(RawField {
        base: base.to_string(),
        arity,
        name: name.to_string(),
    }))
}

/// Fills each type's fewest wire bytes and, where every message of the type has the
/// same size, that size; a type that contains itself is an error.
fn compute_min_sizes(msgs: &mut [MsgDef], top: &str) -> Result<(), DefinitionError> {
    type Memo = [Option<(usize, bool)>];
    fn size(
        msgs: &[MsgDef],
        k: usize,
        memo: &mut Memo,
        depth: usize,
    ) -> Result<(usize, bool), usize> {
        // The error is the index of the type that contains itself.
        if let Some(s) = memo[k] {
            return Ok(s);
        }
        if depth > msgs.len() {
            return Err(k);
        }
        let (mut total, mut fixed) = (0usize, true);
        for f in &msgs[k].fields {
            let (one, one_fixed) = match f.ty {
                FieldType::Primitive(p) => (p.size(), p != Primitive::String),
                FieldType::Message(j) => size(msgs, j, memo, depth + 1)?,
            };
            let (bytes, is_fixed) = match f.arity {
                Arity::One => (one, one_fixed),
                Arity::Fixed(n) => (one.saturating_mul(n), one_fixed),
                Arity::Dynamic => (4, false),
            };
            total = total.saturating_add(bytes);
            fixed &= is_fixed;
        }
        memo[k] = Some((total, fixed));
        Ok((total, fixed))
    }
    let mut memo = vec![None; msgs.len()];
    for k in 0..msgs.len() {
        let (min, fixed) =
            size(msgs, k, &mut memo, 0).map_err(|j| DefinitionError::ContainsItself {
                top: top.into(),
                ty: msgs[j].name.clone(),
            })?;
        msgs[k].min_size = min;
        msgs[k].fixed_size = fixed.then_some(min);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWIST: &str = "# comment\nHeader header\nTwist twist\n\
        ================================================================================\n\
        MSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n\
        ================================================================================\n\
        MSG: geometry_msgs/Twist\nVector3  linear\nVector3  angular # rad/s\n\
        ================================================================================\n\
        MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n";

    #[test]
    fn resolves_header_and_package_relative_types() {
        let s = parse("geometry_msgs/TwistStamped", TWIST).unwrap();
        assert_eq!(s.msgs[0].name, "geometry_msgs/TwistStamped");
        let names: Vec<&str> = s.msgs.iter().map(|m| m.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "geometry_msgs/TwistStamped",
                "std_msgs/Header",
                "geometry_msgs/Twist",
                "geometry_msgs/Vector3"
            ]
        );
        let twist = &s.msgs[2];
        assert_eq!(twist.fields[1].name, "angular");
        assert_eq!(twist.fields[1].ty, FieldType::Message(3));
        assert_eq!(s.msgs[1].min_size, 4 + 8 + 4);
        assert_eq!(s.msgs[0].min_size, 16 + 48);
        assert_eq!(s.msgs[1].fixed_size, None, "a header has a string");
        assert_eq!(s.msgs[2].fixed_size, Some(48));
    }

    #[test]
    fn arrays_constants_and_aliases() {
        let text = "uint8 OK=0\nstring NAME=a # not a comment\nfloat64[9] cov\nstring[] names\nbyte b\nchar c\n";
        let s = parse("pkg/msg/T", text).unwrap();
        let f = &s.msgs[0].fields;
        assert_eq!(s.msgs[0].name, "pkg/T");
        assert_eq!(f.len(), 4);
        assert_eq!(f[0].arity, Arity::Fixed(9));
        assert_eq!(f[1].arity, Arity::Dynamic);
        assert_eq!(f[1].ty, FieldType::Primitive(Primitive::String));
        assert_eq!(f[2].ty, FieldType::Primitive(Primitive::Int8));
        assert_eq!(f[3].ty, FieldType::Primitive(Primitive::UInt8));
    }

    #[test]
    fn missing_types_and_bad_lines_are_named() {
        let e = parse("pkg/T", "Missing m\n").unwrap_err().to_string();
        assert!(e.contains("Missing") && e.contains("pkg/T.m"), "{e}");
        let e = parse("pkg/T", "float64 x y\n").unwrap_err().to_string();
        assert!(e.contains("line 1"), "{e}");
        let e = parse("pkg/T", "float64[x] v\n").unwrap_err().to_string();
        assert!(e.contains("array length"), "{e}");
        let e = parse("pkg/T", "float64 x\n=====\nnot a header\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("MSG:"), "{e}");
        let e = parse("pkg/T", "T inner\n").unwrap_err().to_string();
        assert!(e.contains("contains itself"), "{e}");
    }
}
