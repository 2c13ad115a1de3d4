//! `--format mcap`: ROS 2 bags in MCAP storage (CDR messages), one file or a folder of
//! them (searched recursively; a rosbag2 folder `name/name.mcap` becomes recording `name`).
//! Container: <https://mcap.dev/spec>; payloads: OMG CDR as ROS 2 writes it.
//!
//! Topics map to sensors by schema: `sensor_msgs/msg/Imu` → imu (angular velocity, linear
//! acceleration; orientation too when every message has one, i.e. `covariance[0] ≠ -1`),
//! `sensor_msgs/msg/JointState` → wheel (per joint: velocity, then effort as motor
//! current), `nav_msgs/msg/Odometry` → odometry (twist linear x, angular z),
//! `sensor_msgs/msg/CompressedImage` and `Image` → image (encoded bytes + size; raw images
//! are kept raw, format `raw/<encoding>`), `terrabench_msgs/msg/Spectrum` → spectrum
//! (values, and dark / light references when every message has them, wavelengths in the
//! sensor metadata); `geometry_msgs/msg/TwistStamped` → odometry when `--topics` says so.
//! A TOML file (`--topics`) overrides which topic is which sensor (or `ignore`) and whether
//! its samples take the header stamp (default) or the log time. Topics with other schemas
//! are reported once and skipped. Labels come from a sidecar CSV (`bag,start_s,end_s,
//! terrain`, seconds from the bag's first stamp, `[start_s, end_s)`) or one class for
//! every bag; unlabelled time stays unlabelled. Everything but the container and the CDR
//! decoding is shared with the ROS 1 importer (`importers::bags`). The container is read
//! in place (`container`): messages of uncompressed chunks are never copied, and their
//! payloads' fields are read in place too (`ros2::fields`). Every CRC the
//! file records (chunks, data section, summary) is checked; a mismatch is refused naming
//! the chunk or section and its byte offset, and `--salvage` imports the chunks that
//! verify instead (what was skipped is recorded in the manifest, `import.salvaged`).

mod container;

use std::path::Path;

use super::bags::bag::MessageMeta;
use super::bags::samples::{
    push_compressed_image, push_imu, push_joints, push_raw_image, push_spectrum, push_twist,
    Samples,
};
use super::bags::{
    import_bags, import_bags_into, map_bag, with_salvage, Bag, BagOptions, Failure, SalvageOptions,
    TopicsFile, BAG_FLAGS,
};
use super::registry::{ImportOptions, Importer, Magic};
use super::Imported;
use crate::error::{Error, Result};
use crate::manifest::{Manifest, Salvaged, SensorKind};
use crate::ros2::fields;
use crate::ros2::{
    CompressedImage, Image, Imu, JointState, Odometry, RosMessage, Spectrum, TwistStamped,
};
use terrabench_core::output::Output;
use terrabench_core::progress::Progress;

/// The MCAP importer (`--format mcap`), streaming.
pub const IMPORTER: Importer = Importer {
    name: "mcap",
    help: "ROS 2 bags in MCAP storage (CDR): one `.mcap` file or a folder searched recursively.",
    flags: &BAG_FLAGS,
    magic: Some(Magic {
        bytes: b"\x89MCAP0\r\n",
        extension: "mcap",
        noun: "an MCAP file",
        detail: "ROS 2 bag",
        other_versions: None,
    }),
    streams: true,
    import: |src, opts: &ImportOptions, output, progress| {
        import_mcap_into(src, &McapOptions::from(opts), output, progress)
    },
};

/// Options of the MCAP importer.
pub type McapOptions = SalvageOptions;

/// Imports one bag or a folder of bags.
pub fn import_mcap(src: &Path, opts: &McapOptions, progress: &dyn Progress) -> Result<Imported> {
    check_options(&opts.bag)?;
    with_salvage(&IMPORTER, decode_bag, opts.salvage, |format| {
        import_bags(src, &opts.bag, format, progress)
    })
}

/// Imports one bag or a folder of bags like [`import_mcap`], streaming: one bag at a time
/// is decoded and its rows written into `output`'s staging folder, which is published at
/// the end (memory follows the largest bag, not the archive); the files are the same.
pub fn import_mcap_into(
    src: &Path,
    opts: &McapOptions,
    output: Output,
    progress: &dyn Progress,
) -> Result<Manifest> {
    check_options(&opts.bag)?;
    with_salvage(&IMPORTER, decode_bag, opts.salvage, |format| {
        import_bags_into(src, &opts.bag, format, output, progress)
    })
}

/// Refuses `--topics` options that apply to ROS 1 bags only.
fn check_options(opts: &BagOptions) -> Result<()> {
    if let Some(path) = &opts.topics {
        if let Some(topic) = super::bags::read_topics(path)?.first_with_fields() {
            return Err(Error::invalid(
                path,
                format!("topic {topic}: `fields` applies to ROS 1 bags (--format ros1-bag) only"),
            ));
        }
    }
    Ok(())
}

/// Reads the bag at `path` (`rel` relative to the source) with the topic overrides;
/// with `salvage`, chunks that fail their CRC are skipped and recorded.
fn decode_bag(
    rel: &str,
    path: &Path,
    overrides: Option<&TopicsFile>,
    salvage: bool,
) -> Result<Bag> {
    let map = map_bag(path, &IMPORTER, "an MCAP file")?;
    let mut bag = Bag::new(rel, &map);
    let mut n = 0usize;
    let read = container::read_messages(&map, salvage, &mut |channel, header, data| {
        n += 1;
        let schema = channel.schema.as_ref().map_or("", |s| s.name.as_str());
        let meta = MessageMeta {
            connection: u32::from(channel.id),
            topic: &channel.topic,
            schema,
            log_time_ns: header.log_time as i64,
        };
        bag.add_message(&meta, n, path, overrides, |sensor, samples| {
            if channel.message_encoding != "cdr" {
                return Err(format!(
                    "encoding {:?}, expected cdr",
                    channel.message_encoding
                ));
            }
            decode_into(sensor, schema, data, samples).map(Some)
        })
    });
    let flaws = match read {
        Ok(flaws) => flaws,
        Err(Failure::Visit(e)) => return Err(e),
        Err(Failure::Container(e)) => {
            return Err(Error::invalid(
                path,
                format!(
                    "message {}: {e} (truncated or corrupt file?{})",
                    n + 1,
                    match e {
                        container::McapReadError::Chunk { .. }
                        | container::McapReadError::SectionCrc { .. } => {
                            " --salvage keeps the chunks that verify"
                        }
                        _ => "",
                    }
                ),
            ))
        }
    };
    bag.salvaged = salvaged(rel, &flaws, n as u64);
    bag.finish(path)
}

/// What a salvaged read skipped (`flaws`, in file order), for the manifest; `None` when
/// nothing was.
fn salvaged(rel: &str, flaws: &[container::McapReadError], kept: u64) -> Option<Salvaged> {
    let first = flaws.first()?;
    let offset = match first {
        container::McapReadError::Chunk { offset, .. } => *offset,
        container::McapReadError::SectionCrc { start, .. } => *start,
        _ => 0,
    };
    let what: Vec<String> = flaws.iter().map(ToString::to_string).collect();
    Some(Salvaged {
        path: rel.to_string(),
        offset: offset as u64,
        bytes_lost: 0,
        messages_kept: kept,
        messages_lost: None,
        reason: format!(
            "{}; kept {kept} messages of the chunks that verify",
            what.join("; ")
        ),
    })
}

/// Decodes one CDR message of `schema` into `samples`; returns its header stamp (ns).
fn decode_into(
    sensor: SensorKind,
    schema: &str,
    data: &[u8],
    s: &mut Samples,
) -> Result<i64, String> {
    match (sensor, schema) {
        (SensorKind::Imu, Imu::NAME) => {
            let m = fields::imu(data)?;
            let (w, a) = (m.angular_velocity, m.linear_acceleration);
            push_imu(s, w, a, m.orientation, m.orientation_known);
            Ok(m.stamp_ns)
        }
        (SensorKind::Wheel, JointState::NAME) => {
            let m = fields::joint_state(data)?;
            push_joints(s, &m.names, &m.velocity, &m.effort)?;
            Ok(m.stamp_ns)
        }
        (SensorKind::Odometry, Odometry::NAME) => {
            let m = fields::odometry(data)?;
            push_twist(s, m.vx, m.wz);
            Ok(m.stamp_ns)
        }
        (SensorKind::Odometry, TwistStamped::NAME) => {
            let m = fields::twist_stamped(data)?;
            push_twist(s, m.vx, m.wz);
            Ok(m.stamp_ns)
        }
        (SensorKind::Spectrum, Spectrum::NAME) => {
            let m = fields::spectrum(data)?;
            push_spectrum(s, &m.wavelengths_nm, &m.values, &m.dark, &m.light)?;
            Ok(m.stamp_ns)
        }
        (SensorKind::Image, CompressedImage::NAME) => {
            let m = fields::compressed_image(data)?;
            push_compressed_image(s, m.data, m.format)?;
            Ok(m.stamp_ns)
        }
        (SensorKind::Image, Image::NAME) => {
            let m = fields::image(data)?;
            push_raw_image(s, m.data, m.size, m.encoding)?;
            Ok(m.stamp_ns)
        }
        (sensor, schema) => Err(format!(
            "schema {schema} cannot be stored as sensor {sensor}"
        )),
    }
}
