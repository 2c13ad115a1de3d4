//! Writes one run as an MCAP file the way `ros2 bag record` does: one `ros2msg` schema per
//! message type, one `cdr` channel per topic, messages in time order with log time =
//! publish time = header stamp, zstd-compressed chunks.

use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::Path;

use crate::ros2::{encode, CompressedImage, Imu, JointState, Odometry, RosMessage, Spectrum};
use crate::{Error, Result};

/// IMU topic.
pub const TOPIC_IMU: &str = "/imu/data";
/// Wheel joint-state topic.
pub const TOPIC_WHEELS: &str = "/wheels";
/// Wheel odometry topic.
pub const TOPIC_ODOM: &str = "/odom";
/// Spectrometer topic.
pub const TOPIC_SPECTRUM: &str = "/spectrometer";
/// Macro camera topic.
pub const TOPIC_IMAGE: &str = "/camera/macro/compressed";

/// All messages of one run, each with its stamp (ns).
#[derive(Debug, Clone, Default)]
pub struct RunMessages {
    /// `/imu/data`.
    pub imu: Vec<(i64, Imu)>,
    /// `/wheels`.
    pub wheels: Vec<(i64, JointState)>,
    /// `/odom`.
    pub odom: Vec<(i64, Odometry)>,
    /// `/spectrometer`.
    pub spectra: Vec<(i64, Spectrum)>,
    /// `/camera/macro/compressed`.
    pub images: Vec<(i64, CompressedImage)>,
}

impl RunMessages {
    /// Message count per topic.
    pub fn counts(&self) -> BTreeMap<String, u64> {
        [
            (TOPIC_IMU, self.imu.len()),
            (TOPIC_WHEELS, self.wheels.len()),
            (TOPIC_ODOM, self.odom.len()),
            (TOPIC_SPECTRUM, self.spectra.len()),
            (TOPIC_IMAGE, self.images.len()),
        ]
        .into_iter()
        .map(|(t, n)| (t.to_string(), n as u64))
        .collect()
    }
}

fn mcap_err(path: &Path, e: mcap::McapError) -> Error {
    Error::invalid(path, format!("writing MCAP: {e}"))
}

/// Writes `msgs` to `path`; returns the file size in bytes.
pub fn write_mcap(path: &Path, msgs: &RunMessages) -> Result<u64> {
    let file = std::fs::File::create(path).map_err(|e| Error::io(path, e))?;
    // Single-threaded zstd: its output is then independent of the machine's core count.
    let opts = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .compression_threads(0)
        .profile("ros2")
        .library("terrabench-synth");
    let mut w = opts
        .create(BufWriter::new(file))
        .map_err(|e| mcap_err(path, e))?;
    let meta = BTreeMap::new();
    let mut channel = |name: &str, schema: String, topic: &str| -> Result<u16> {
        let sid = w
            .add_schema(name, "ros2msg", schema.as_bytes())
            .map_err(|e| mcap_err(path, e))?;
        w.add_channel(sid, topic, "cdr", &meta)
            .map_err(|e| mcap_err(path, e))
    };
    let ids = [
        channel(Imu::NAME, Imu::schema(), TOPIC_IMU)?,
        channel(JointState::NAME, JointState::schema(), TOPIC_WHEELS)?,
        channel(Odometry::NAME, Odometry::schema(), TOPIC_ODOM)?,
        channel(Spectrum::NAME, Spectrum::schema(), TOPIC_SPECTRUM)?,
        channel(
            CompressedImage::NAME,
            CompressedImage::schema(),
            TOPIC_IMAGE,
        )?,
    ];
    let stamps: [Vec<i64>; 5] = [
        msgs.imu.iter().map(|m| m.0).collect(),
        msgs.wheels.iter().map(|m| m.0).collect(),
        msgs.odom.iter().map(|m| m.0).collect(),
        msgs.spectra.iter().map(|m| m.0).collect(),
        msgs.images.iter().map(|m| m.0).collect(),
    ];
    let mut order: Vec<(i64, usize, usize)> = stamps
        .iter()
        .enumerate()
        .flat_map(|(t, s)| s.iter().enumerate().map(move |(i, &ns)| (ns, t, i)))
        .collect();
    order.sort_unstable();
    let mut seq = [0u32; 5];
    for (ns, t, i) in order {
        let data = match t {
            0 => encode(&msgs.imu[i].1),
            1 => encode(&msgs.wheels[i].1),
            2 => encode(&msgs.odom[i].1),
            3 => encode(&msgs.spectra[i].1),
            _ => encode(&msgs.images[i].1),
        };
        seq[t] += 1;
        let header = mcap::records::MessageHeader {
            channel_id: ids[t],
            sequence: seq[t],
            log_time: ns as u64,
            publish_time: ns as u64,
        };
        w.write_to_known_channel(&header, &data)
            .map_err(|e| mcap_err(path, e))?;
    }
    w.finish().map_err(|e| mcap_err(path, e))?;
    drop(w);
    Ok(std::fs::metadata(path)
        .map_err(|e| Error::io(path, e))?
        .len())
}
