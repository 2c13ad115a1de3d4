//! Decoded ROS 1 messages → sensor samples: for each mapped connection, the fields its
//! sensor needs are looked up by name in the connection's definition once (`Imu`:
//! `angular_velocity.x`, ...; `Odometry`: `twist.twist.linear.x`, ...), then read from
//! every message. Known types: `sensor_msgs/Imu`, `sensor_msgs/JointState`,
//! `nav_msgs/Odometry`, `geometry_msgs/TwistStamped`, `sensor_msgs/Image`,
//! `sensor_msgs/CompressedImage`, `terrabench_msgs/Spectrum`; any other type mapped to
//! `wheel` (motor currents, wheel speeds) stores the numeric fields `--topics` lists in
//! `fields`, or else every numeric scalar field outside `header`.

use super::decode::{DecodeError, Need, Value};
use super::msgdef::{Arity, DefinitionError, FieldType, Primitive, Schema};
use super::path::{FieldPath, PathError, ValueError};
use crate::importers::bags::samples::{
    push_compressed_image, push_imu, push_joints, push_named, push_raw_image, push_spectrum,
    push_twist, Samples,
};
use crate::importers::bags::topics::ros2_name;
use crate::manifest::SensorKind;

/// Why a connection's messages cannot become samples of its sensor, or one message
/// cannot.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExtractError {
    /// The connection's definition does not parse.
    #[error("message definition: {0}")]
    Definition(#[from] DefinitionError),
    /// The definition lacks a field the sensor reads.
    #[error(transparent)]
    Path(#[from] PathError),
    /// A `--topics` field that is not a number.
    #[error("field {0:?} is not a numeric scalar")]
    NotNumeric(String),
    /// `--topics` `fields` on another sensor than wheel.
    #[error("`fields` in --topics applies to sensor wheel only, not {0}")]
    FieldsNotWheel(SensorKind),
    /// A type mapped to wheel without numbers.
    #[error("{0} has no numeric fields to store as sensor wheel")]
    NoNumbers(String),
    /// A type that cannot be the sensor it is mapped to.
    #[error("type {ty} cannot be stored as sensor {sensor}")]
    WrongSensor {
        /// The message type.
        ty: String,
        /// The sensor.
        sensor: SensorKind,
    },
    /// The message does not decode.
    #[error(transparent)]
    Decode(#[from] DecodeError),
    /// A decoded value is not what the sensor needs.
    #[error(transparent)]
    Value(#[from] ValueError),
    /// A named wheel field's value is not a number.
    #[error("{field}: {source}")]
    Named {
        /// The field.
        field: String,
        /// What is wrong.
        source: ValueError,
    },
    /// The samples refuse the values (the shared bag checks: joints, images, spectra).
    #[error("{0}")]
    Samples(String),
}

/// How one connection's messages become samples.
pub(super) struct Extractor {
    /// `header.stamp`, when the type has a header.
    stamp: Option<FieldPath>,
    kind: Kind,
    /// The fields to decode (all others are stepped over).
    pub need: Need,
}

// One extractor per connection: the size of the largest variant does not matter.
#[allow(clippy::large_enum_variant)]
enum Kind {
    Imu {
        w: [FieldPath; 3],
        a: [FieldPath; 3],
        q: [FieldPath; 4],
        q_cov: FieldPath,
    },
    Joints {
        name: FieldPath,
        velocity: FieldPath,
        effort: FieldPath,
    },
    Twist {
        vx: FieldPath,
        wz: FieldPath,
    },
    Compressed {
        format: FieldPath,
        data: FieldPath,
    },
    Raw {
        size: [FieldPath; 3],
        encoding: FieldPath,
        data: FieldPath,
    },
    Spectrum {
        lists: [FieldPath; 4],
    },
    Named(Vec<(String, FieldPath)>),
}

/// The kind of extraction of the types every sensor knows by name (`ros2` is the
/// message type in ROS 2 spelling), with their fields resolved by `p`; `None` for other
/// types.
fn known_kind(
    sensor: SensorKind,
    ros2: &str,
    p: &dyn Fn(&str) -> Result<FieldPath, PathError>,
) -> Option<Result<Kind, PathError>> {
    let xyz = |base: &str| -> Result<[FieldPath; 3], PathError> {
        Ok([
            p(&format!("{base}.x"))?,
            p(&format!("{base}.y"))?,
            p(&format!("{base}.z"))?,
        ])
    };
    let kind = || -> Result<Option<Kind>, PathError> {
        Ok(Some(match (sensor, ros2) {
            (SensorKind::Imu, "sensor_msgs/msg/Imu") => Kind::Imu {
                w: xyz("angular_velocity")?,
                a: xyz("linear_acceleration")?,
                q: [
                    p("orientation.x")?,
                    p("orientation.y")?,
                    p("orientation.z")?,
                    p("orientation.w")?,
                ],
                q_cov: p("orientation_covariance[0]")?,
            },
            (SensorKind::Wheel, "sensor_msgs/msg/JointState") => Kind::Joints {
                name: p("name")?,
                velocity: p("velocity")?,
                effort: p("effort")?,
            },
            (SensorKind::Odometry, "nav_msgs/msg/Odometry") => Kind::Twist {
                vx: p("twist.twist.linear.x")?,
                wz: p("twist.twist.angular.z")?,
            },
            (SensorKind::Odometry, "geometry_msgs/msg/TwistStamped") => Kind::Twist {
                vx: p("twist.linear.x")?,
                wz: p("twist.angular.z")?,
            },
            (SensorKind::Image, "sensor_msgs/msg/CompressedImage") => Kind::Compressed {
                format: p("format")?,
                data: p("data")?,
            },
            (SensorKind::Image, "sensor_msgs/msg/Image") => Kind::Raw {
                size: [p("width")?, p("height")?, p("step")?],
                encoding: p("encoding")?,
                data: p("data")?,
            },
            (SensorKind::Spectrum, "terrabench_msgs/msg/Spectrum") => Kind::Spectrum {
                lists: [p("wavelengths_nm")?, p("values")?, p("dark")?, p("light")?],
            },
            _ => return Ok(None),
        }))
    };
    kind().transpose()
}

impl Extractor {
    /// The extractor for messages of `msg_type` (definition `schema`) stored as `sensor`;
    /// `fields` are the `--topics` fields of the topic. The error says which field the
    /// definition lacks or why the type cannot be that sensor.
    pub(super) fn new(
        sensor: SensorKind,
        msg_type: &str,
        schema: &Schema,
        fields: Option<&[String]>,
    ) -> Result<Extractor, ExtractError> {
        let p = |path: &str| FieldPath::resolve(schema, path);
        let stamp = p("header.stamp")
            .ok()
            .filter(|f| f.ty == FieldType::Primitive(Primitive::Time) && f.arity == Arity::One);
        let kind = match (sensor, fields) {
            (SensorKind::Wheel, Some(fields)) => Kind::Named(
                fields
                    .iter()
                    .map(|f| Ok((f.clone(), numeric(schema, f)?)))
                    .collect::<Result<_, ExtractError>>()?,
            ),
            (_, Some(_)) => return Err(ExtractError::FieldsNotWheel(sensor)),
            (_, None) => match known_kind(sensor, ros2_name(msg_type).as_ref(), &p) {
                Some(kind) => kind?,
                None if sensor == SensorKind::Wheel => {
                    let named = numeric_leaves(schema);
                    if named.is_empty() {
                        return Err(ExtractError::NoNumbers(msg_type.into()));
                    }
                    Kind::Named(named)
                }
                None => {
                    return Err(ExtractError::WrongSensor {
                        ty: msg_type.into(),
                        sensor,
                    })
                }
            },
        };
        let need = super::path::need_of(schema, &paths(&kind, stamp.as_ref()));
        Ok(Extractor { stamp, kind, need })
    }

    /// Pushes one decoded message into `s`; returns its header stamp (ns), if it has one.
    pub(super) fn push(&self, v: &Value, s: &mut Samples) -> Result<Option<i64>, ExtractError> {
        let num = |p: &FieldPath| p.number(v);
        let nums =
            |ps: &[FieldPath]| -> Result<Vec<f64>, ValueError> { ps.iter().map(num).collect() };
        let samples = ExtractError::Samples;
        match &self.kind {
            Kind::Imu { w, a, q, q_cov } => {
                let (w, a, q) = (nums(w)?, nums(a)?, nums(q)?);
                push_imu(
                    s,
                    [w[0], w[1], w[2]],
                    [a[0], a[1], a[2]],
                    [q[0], q[1], q[2], q[3]],
                    num(q_cov)? != -1.0,
                );
            }
            Kind::Joints {
                name,
                velocity,
                effort,
            } => {
                let names = strings(name.get(v)?)?;
                let (vel, eff) = (floats(velocity.get(v)?)?, floats(effort.get(v)?)?);
                push_joints(s, &names, &vel, &eff).map_err(samples)?;
            }
            Kind::Twist { vx, wz } => push_twist(s, num(vx)?, num(wz)?),
            Kind::Compressed { format, data } => {
                let (data, format) = (bytes(data.get(v)?)?, string(format.get(v)?)?);
                push_compressed_image(s, data, format).map_err(samples)?
            }
            Kind::Raw {
                size,
                encoding,
                data,
            } => {
                let u32_of = |p: &FieldPath| -> Result<u32, ValueError> {
                    let Value::UInt(n) = p.get(v)? else {
                        return Err(ValueError::NotUnsigned);
                    };
                    u32::try_from(*n).map_err(|_| ValueError::TooLarge)
                };
                let dims = (u32_of(&size[0])?, u32_of(&size[1])?, u32_of(&size[2])?);
                let (data, encoding) = (bytes(data.get(v)?)?, string(encoding.get(v)?)?);
                push_raw_image(s, data, dims, encoding).map_err(samples)?;
            }
            Kind::Spectrum { lists } => {
                let l: Vec<Vec<f32>> = lists
                    .iter()
                    .map(|p| Ok(floats(p.get(v)?)?.iter().map(|&x| x as f32).collect()))
                    .collect::<Result<_, ValueError>>()?;
                push_spectrum(s, &l[0], &l[1], &l[2], &l[3]).map_err(samples)?;
            }
            Kind::Named(fields) => {
                let values: Vec<(String, f64)> = fields
                    .iter()
                    .map(|(n, p)| {
                        let value = num(p).map_err(|source| ExtractError::Named {
                            field: n.clone(),
                            source,
                        })?;
                        Ok((n.clone(), value))
                    })
                    .collect::<Result<_, ExtractError>>()?;
                push_named(s, &values).map_err(samples)?;
            }
        }
        let Some(stamp) = &self.stamp else {
            return Ok(None);
        };
        let Value::Time(sec, nsec) = stamp.get(v)? else {
            return Err(ValueError::StampNotTime.into());
        };
        Ok(Some(i64::from(*sec) * 1_000_000_000 + i64::from(*nsec)))
    }
}

/// Every field path an extractor reads.
fn paths<'k>(kind: &'k Kind, stamp: Option<&'k FieldPath>) -> Vec<&'k FieldPath> {
    let mut out: Vec<&FieldPath> = stamp.into_iter().collect();
    match kind {
        Kind::Imu { w, a, q, q_cov } => {
            out.extend(w.iter().chain(a).chain(q));
            out.push(q_cov);
        }
        Kind::Joints {
            name,
            velocity,
            effort,
        } => out.extend([name, velocity, effort]),
        Kind::Twist { vx, wz } => out.extend([vx, wz]),
        Kind::Compressed { format, data } => out.extend([format, data]),
        Kind::Raw {
            size,
            encoding,
            data,
        } => {
            out.extend(size);
            out.extend([encoding, data]);
        }
        Kind::Spectrum { lists } => out.extend(lists),
        Kind::Named(fields) => out.extend(fields.iter().map(|(_, p)| p)),
    }
    out
}

/// A numeric scalar field named by `path` (`--topics` `fields`).
fn numeric(schema: &Schema, path: &str) -> Result<FieldPath, ExtractError> {
    let f = FieldPath::resolve(schema, path)?;
    let numeric = matches!((f.ty, f.arity), (FieldType::Primitive(p), Arity::One) if is_number(p));
    numeric
        .then_some(f)
        .ok_or_else(|| ExtractError::NotNumeric(path.into()))
}

fn is_number(p: Primitive) -> bool {
    !matches!(
        p,
        Primitive::Bool | Primitive::String | Primitive::Time | Primitive::Duration
    )
}

/// Every numeric scalar field of the top type (nested messages included, arrays and
/// `header` left out), as (dotted path, resolved path).
fn numeric_leaves(schema: &Schema) -> Vec<(String, FieldPath)> {
    fn walk(schema: &Schema, k: usize, prefix: &str, out: &mut Vec<String>, depth: usize) {
        for f in &schema.msgs[k].fields {
            let path = format!("{prefix}{}", f.name);
            match (f.ty, f.arity) {
                (_, Arity::Fixed(_) | Arity::Dynamic) => {}
                (FieldType::Primitive(p), Arity::One) => {
                    if is_number(p) {
                        out.push(path)
                    }
                }
                (FieldType::Message(j), Arity::One) => {
                    if depth < 16 && !(depth == 0 && f.name == "header") {
                        walk(schema, j, &format!("{path}."), out, depth + 1)
                    }
                }
            }
        }
    }
    let mut paths = Vec::new();
    walk(schema, 0, "", &mut paths, 0);
    paths
        .into_iter()
        .filter_map(|p| FieldPath::resolve(schema, &p).ok().map(|f| (p, f)))
        .collect()
}

fn bytes<'v>(v: &'v Value) -> Result<&'v [u8], ValueError> {
    let Value::Bytes(b) = v else {
        return Err(ValueError::NotBytes);
    };
    Ok(b)
}

fn string<'v>(v: &'v Value) -> Result<&'v str, ValueError> {
    let Value::Str(b) = v else {
        return Err(ValueError::NotString);
    };
    std::str::from_utf8(b).map_err(|_| ValueError::NotUtf8)
}

fn strings<'v>(v: &'v Value) -> Result<Vec<&'v str>, ValueError> {
    let Value::Array(items) = v else {
        return Err(ValueError::NotStrings);
    };
    items.iter().map(string).collect()
}

/// A numeric array's values (borrowed when they are `float64`).
fn floats<'v>(v: &'v Value) -> Result<std::borrow::Cow<'v, [f64]>, ValueError> {
    if let Value::F64s(items) = v {
        return Ok(items.as_slice().into());
    }
    let Value::Array(items) = v else {
        return Err(ValueError::NotArray);
    };
    items
        .iter()
        .map(|x| x.as_f64().ok_or(ValueError::NotNumbers))
        .collect::<Result<Vec<f64>, ValueError>>()
        .map(Into::into)
}

#[cfg(test)]
mod tests {
    use super::super::decode::decode;
    use super::super::msgdef::parse;
    use super::*;

    #[test]
    fn twist_stamped_gives_vx_and_wz_and_the_stamp() {
        let schema = parse(
            "geometry_msgs/TwistStamped",
            "Header header\nTwist twist\n===\nMSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n\
             ===\nMSG: geometry_msgs/Twist\nVector3 linear\nVector3 angular\n\
             ===\nMSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n",
        )
        .unwrap();
        let mut data = Vec::new();
        data.extend(1u32.to_le_bytes());
        data.extend(5u32.to_le_bytes());
        data.extend(7u32.to_le_bytes());
        data.extend(0u32.to_le_bytes());
        for v in [0.25f64, 0.0, 0.0, 0.0, 0.0, -1.5] {
            data.extend(v.to_le_bytes());
        }
        let ex = Extractor::new(
            SensorKind::Odometry,
            "geometry_msgs/TwistStamped",
            &schema,
            None,
        )
        .unwrap();
        let mut s = Samples::initial();
        let stamp = ex.push(&decode(&schema, &data).unwrap(), &mut s).unwrap();
        assert_eq!(stamp, Some(5_000_000_007));
        assert_eq!(s.channels, ["vx", "wz"]);
        assert_eq!(s.scalars, [0.25, -1.5]);
    }

    #[test]
    fn other_types_on_wheel_store_numeric_fields() {
        let schema = parse(
            "husky_msgs/Currents",
            "float64 left_current\nfloat32 right_current\nstring note\nuint8[] raw\n",
        )
        .unwrap();
        let ex = Extractor::new(SensorKind::Wheel, "husky_msgs/Currents", &schema, None).unwrap();
        let mut data = Vec::new();
        data.extend(1.5f64.to_le_bytes());
        data.extend(2.5f32.to_le_bytes());
        data.extend(0u32.to_le_bytes());
        data.extend(0u32.to_le_bytes());
        let mut s = Samples::initial();
        assert_eq!(
            ex.push(&decode(&schema, &data).unwrap(), &mut s).unwrap(),
            None
        );
        assert_eq!(s.channels, ["left_current", "right_current"]);
        assert_eq!(s.scalars, [1.5, 2.5]);
        let only = ["right_current".to_string()];
        let ex = Extractor::new(
            SensorKind::Wheel,
            "husky_msgs/Currents",
            &schema,
            Some(&only),
        )
        .unwrap();
        let mut s = Samples::initial();
        ex.push(&decode(&schema, &data).unwrap(), &mut s).unwrap();
        assert_eq!(s.scalars, [2.5]);
        let bad = ["note".to_string()];
        assert!(Extractor::new(
            SensorKind::Wheel,
            "husky_msgs/Currents",
            &schema,
            Some(&bad)
        )
        .is_err());
        assert!(Extractor::new(SensorKind::Imu, "husky_msgs/Currents", &schema, None).is_err());
    }
}
