//! `--format ros1-bag`: ROS 1 bags (format 2.0, <http://wiki.ros.org/Bags/Format/2.0>),
//! one `.bag` file or a folder of them (searched recursively). Chunks may be
//! uncompressed, bz2 or lz4; every message is decoded from its connection's message
//! definition (the `.msg` text the bag carries), so no layout is hard-coded.
//!
//! Topics map to sensors by type exactly as in the MCAP importer (`sensor_msgs/Imu` →
//! imu, `sensor_msgs/JointState` → wheel, `nav_msgs/Odometry` → odometry,
//! `sensor_msgs/Image` and `CompressedImage` → image, `terrabench_msgs/Spectrum` →
//! spectrum), and `--topics` maps the rest: `geometry_msgs/TwistStamped` → odometry, or
//! any message with numeric fields → wheel (e.g. motor currents; `fields` picks them).
//! Clock choice (header stamp or record time), labels and the import report are the
//! shared ones of `importers::bags`. A bag cut off (a robot that lost power) is refused
//! with the byte offset where it ends; with `salvage` its complete messages are imported
//! and what was lost is recorded in the manifest (`import.salvaged`).

mod chunks;
mod connection;
mod decode;
mod error;
mod extract;
mod index;
mod msgdef;
mod path;
mod reader;
mod record;
#[cfg(test)]
mod testbag;

use std::collections::BTreeMap;
use std::path::Path;

use super::bags::bag::MessageMeta;
use super::bags::{
    import_bags, import_bags_into, with_salvage, Bag, BagFormat, SalvageOptions, TopicsFile,
    BAG_FLAGS,
};
use super::bags::{map_bag, Failure};
use super::registry::{ImportOptions, Importer, Magic};
use super::Imported;
use crate::error::{Error, Result};
use crate::manifest::{Manifest, Salvaged};
use extract::{ExtractError, Extractor};
use msgdef::Schema;

pub use error::{
    ChunkError, CutOff, FieldError, Flaw, Flaws, IndexError, Place, RecordError, Ros1Error,
};
use terrabench_core::output::Output;
use terrabench_core::progress::Progress;

/// The ROS 1 importer (`--format ros1-bag`), streaming.
pub const IMPORTER: Importer = Importer {
    name: "ros1-bag",
    help: "ROS 1 bags (format 2.0; chunks uncompressed, bz2 or lz4): one `.bag` file or a \
           folder searched recursively. Messages are decoded from the definitions the bag \
           carries.",
    flags: &BAG_FLAGS,
    magic: Some(Magic {
        bytes: reader::MAGIC,
        extension: "bag",
        noun: "a ROS 1 bag",
        detail: "#ROSBAG V2.0",
        other_versions: Some((
            b"#ROSBAG V",
            "only format 2.0 is read; `rosbag fix` or `rosbag reindex` rewrites older bags",
        )),
    }),
    streams: true,
    import: |src, opts: &ImportOptions, output, progress| {
        import_ros1_into(src, &Ros1Options::from(opts), output, progress)
    },
};

/// Options of the ROS 1 importer.
pub type Ros1Options = SalvageOptions;

/// Imports one ROS 1 bag or a folder of them.
pub fn import_ros1(src: &Path, opts: &Ros1Options, progress: &dyn Progress) -> Result<Imported> {
    with_format(opts.salvage, |format| {
        import_bags(src, &opts.bag, format, progress)
    })
}

/// Imports one ROS 1 bag or a folder of them like [`import_ros1`], streaming: one bag at a
/// time is decoded and its rows written into `output`'s staging folder, which is
/// published at the end (memory follows the largest bag, not the archive); the files are
/// the same.
pub fn import_ros1_into(
    src: &Path,
    opts: &Ros1Options,
    output: Output,
    progress: &dyn Progress,
) -> Result<Manifest> {
    with_format(opts.salvage, |format| {
        import_bags_into(src, &opts.bag, format, output, progress)
    })
}

/// Runs `f` with the ROS 1 container format (salvaging truncated bags when `salvage`).
fn with_format<T>(salvage: bool, f: impl FnOnce(&BagFormat) -> T) -> T {
    with_salvage(&IMPORTER, decode_bag, salvage, f)
}

/// Per connection, decided on its first mapped message: its schema and extractor.
type Decoders = BTreeMap<u32, std::result::Result<(Schema, Extractor), ExtractError>>;

/// Reads the bag at `path` (`rel` relative to the source) with the topic overrides.
fn decode_bag(
    rel: &str,
    path: &Path,
    overrides: Option<&TopicsFile>,
    salvage: bool,
) -> Result<Bag> {
    let map = map_bag(path, &IMPORTER, "a ROS 1 bag")?;
    let mut bag = Bag::new(rel, &map);
    let mut decoders: Decoders = BTreeMap::new();
    let mut n = 0usize;
    let outcome = reader::read_bag(&map, salvage, |conn, message| {
        n += 1;
        let meta = MessageMeta {
            connection: message.conn,
            topic: &conn.topic,
            schema: &conn.msg_type,
            log_time_ns: message.time_ns,
        };
        bag.add_message(&meta, n, path, overrides, |sensor, samples| {
            let entry = decoders.entry(message.conn).or_insert_with(|| {
                let schema = msgdef::parse(&conn.msg_type, &conn.definition)?;
                let fields = overrides.and_then(|o| o.fields(&conn.topic));
                let extractor = Extractor::new(sensor, &conn.msg_type, &schema, fields)?;
                Ok((schema, extractor))
            });
            let (schema, extractor) = entry.as_ref().map_err(Clone::clone)?;
            let value = decode::decode_needed(schema, message.data, &extractor.need)?;
            extractor.push(&value, samples)
        })
    });
    let outcome = match outcome {
        Ok(o) => o,
        Err(Failure::Visit(e)) => return Err(e),
        Err(Failure::Container(source)) => {
            return Err(Error::Container {
                path: path.to_path_buf(),
                source: Box::new(source),
            })
        }
    };
    if let Some(d) = outcome.damage {
        let lost = match d.messages_lost {
            Some(k) => format!("{k} messages lost"),
            None => "an unknown number of messages lost (the bag's index is gone)".into(),
        };
        bag.salvaged = Some(Salvaged {
            path: rel.to_string(),
            offset: d.offset,
            bytes_lost: d.bytes_lost,
            messages_kept: outcome.messages,
            messages_lost: d.messages_lost,
            reason: format!(
                "{}; kept {} complete messages ({} of them from the cut chunk), {} bytes from byte {} on not read whole, {lost}",
                d.what, outcome.messages, d.messages_recovered, d.bytes_lost, d.offset
            ),
        });
    }
    bag.finish(path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::importers::bags::{BagOptions, Labels};
    use terrabench_core::NoProgress;

    fn opts(salvage: bool, topics: Option<std::path::PathBuf>) -> Ros1Options {
        Ros1Options {
            bag: BagOptions {
                name: "t".into(),
                version: "1".into(),
                topics,
                labels: Labels::None,
            },
            salvage,
        }
    }

    #[test]
    fn a_tiny_bag_imports_through_a_topics_mapping() {
        let dir = tempfile::tempdir().unwrap();
        let bag = dir.path().join("run.bag");
        std::fs::write(&bag, testbag::tiny_bag(2, 5)).unwrap();
        // `p/T` has no default sensor: nothing maps without --topics.
        let e = import_ros1(&bag, &opts(false, None), &NoProgress).unwrap_err();
        assert!(e.to_string().contains("no topic maps"), "{e}");
        let topics = dir.path().join("topics.toml");
        std::fs::write(
            &topics,
            "time = \"log\"\n[[topic]]\ntopic = \"/x\"\nsensor = \"wheel\"\n",
        )
        .unwrap();
        let imported = import_ros1(&bag, &opts(false, Some(topics)), &NoProgress).unwrap();
        let t = &imported.tables[0];
        assert_eq!(t.channel_names, ["v"]);
        assert_eq!(t.channels[0], (0..10).map(|k| k as f32).collect::<Vec<_>>());
        assert_eq!(imported.manifest.import.format, IMPORTER.name);
    }
}
