//! Streaming bag conversion: `convert --format mcap` writes the same bytes as the
//! in-memory import, restarts with fewer columns when a later bag lacks optional values,
//! and still refuses bags that disagree with each other, while it streams.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use terrabench_core::NoProgress;
use terrabench_dataset::importers::{import_mcap, BagOptions, Labels};
use terrabench_dataset::ros2::{self, Header, Imu, JointState, RosMessage, Time, Vector3};
use terrabench_dataset::{write_dataset, Dataset, SensorKind};
use terrabench_e2e::path_str as s;
use terrabench_e2e::{dataset_files, synth, terrabench, terrabench_ok};

/// `convert SRC --format mcap --out OUT` (the streaming path) with `extra` flags, and the
/// in-memory import of the same source written by `write_dataset` into `mem`; asserts
/// both folders hold the same bytes.
fn same_as_in_memory(src: &Path, labels: Labels, extra: &[&str], out: &Path, mem: &Path) {
    let mut args = vec!["convert", src.to_str().unwrap(), "--format", "mcap"];
    args.extend_from_slice(extra);
    args.extend_from_slice(&["--name", "ds", "--out", out.to_str().unwrap()]);
    terrabench_ok(&args);
    let opts = BagOptions {
        name: "ds".into(),
        version: "1.0.0".into(),
        topics: None,
        labels,
    };
    let imported = import_mcap(src, &opts.into(), &NoProgress).unwrap();
    write_dataset(mem, false, imported.manifest, &imported.tables).unwrap();
    let (a, b) = (dataset_files(out), dataset_files(mem));
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "same files"
    );
    for (name, bytes) in &a {
        assert!(
            bytes == &b[name],
            "{name} differs from the in-memory import's"
        );
    }
}

#[test]
fn streamed_conversion_is_byte_identical_to_the_in_memory_import() {
    let tmp = tempfile::tempdir().unwrap();
    let bags = tmp.path().join("bags");
    synth(&bags, "tiny", 7);
    let labels = bags.join("labels.csv");
    same_as_in_memory(
        &bags,
        Labels::Csv(labels.clone()),
        &["--labels", &s(&labels)],
        &tmp.path().join("streamed"),
        &tmp.path().join("in-memory"),
    );
}

/// An MCAP file of ROS 2 messages (profile `ros2`, CDR encoding), one channel per topic.
struct McapFile {
    writer: mcap::Writer<BufWriter<File>>,
}

impl McapFile {
    fn create(path: &Path) -> McapFile {
        let file = BufWriter::new(File::create(path).unwrap());
        let writer = mcap::WriteOptions::new()
            .profile("ros2")
            .create(file)
            .unwrap();
        McapFile { writer }
    }

    /// A new channel `topic` of messages of type `M`; returns its id.
    fn channel<M: RosMessage>(&mut self, topic: &str) -> u16 {
        let schema = self
            .writer
            .add_schema(M::NAME, "ros2msg", M::schema().as_bytes())
            .unwrap();
        self.writer
            .add_channel(schema, topic, "cdr", &BTreeMap::new())
            .unwrap()
    }

    /// Writes the CDR message `cdr` on `channel` as message number `sequence`, logged and
    /// published at `t_ns`.
    fn write(&mut self, channel: u16, sequence: u32, t_ns: i64, cdr: &[u8]) {
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence,
            log_time: t_ns as u64,
            publish_time: t_ns as u64,
        };
        self.writer.write_to_known_channel(&header, cdr).unwrap();
    }

    fn finish(mut self) {
        self.writer.finish().unwrap();
    }
}

/// A 100 Hz IMU-only bag of 200 messages, with an orientation in every message or in
/// none (covariance[0] = -1 marks it missing).
fn imu_bag(path: &Path, orientation: bool) {
    bag(path, orientation, 10_000_000, None);
}

/// One IMU message at `t_ns` (angular velocity x = `k`), with or without orientation.
fn imu_message(k: u32, t_ns: i64, orientation: bool) -> Imu {
    let mut orientation_covariance = [0.0; 9];
    if !orientation {
        orientation_covariance[0] = -1.0;
    }
    Imu {
        header: Header {
            stamp: Time::from_ns(t_ns),
            frame_id: "imu".into(),
        },
        orientation_covariance,
        angular_velocity: vector3([k as f64, 0.5, -0.5]),
        linear_acceleration: vector3([0.1, 0.2, 9.8]),
        ..Default::default()
    }
}

fn vector3([x, y, z]: [f64; 3]) -> Vector3 {
    Vector3 { x, y, z }
}

/// An IMU bag of 200 messages every `period_ns`, with or without orientation, and with
/// `joints` a JointState topic of those joints on every fifth message.
fn bag(path: &Path, orientation: bool, period_ns: i64, joints: Option<&[&str]>) {
    let mut bag = McapFile::create(path);
    let imu = bag.channel::<Imu>("/imu");
    let wheels = bag.channel::<JointState>("/wheels");
    for k in 0..200u32 {
        let t = 1_700_000_000_000_000_000i64 + k as i64 * period_ns;
        bag.write(imu, k, t, &ros2::encode(&imu_message(k, t, orientation)));
        if let Some(joints) = joints.filter(|_| k % 5 == 0) {
            let js = JointState {
                header: Header {
                    stamp: Time::from_ns(t),
                    frame_id: "base".into(),
                },
                name: joints.iter().map(|j| j.to_string()).collect(),
                velocity: vec![0.5; joints.len()],
                effort: vec![2.0; joints.len()],
                ..Default::default()
            };
            bag.write(wheels, k, t, &ros2::encode(&js));
        }
    }
    bag.finish();
}

#[test]
fn a_bag_without_orientation_gives_the_in_memory_columns_in_either_order() {
    let tmp = tempfile::tempdir().unwrap();
    // `a` is written first. With an orientation in `a` only, the shard started with 10
    // columns must end with 6 (a second pass); with one in `b` only, it has 6 from the
    // start.
    for (name, a_has, b_has) in [("first", true, false), ("second", false, true)] {
        let bags = tmp.path().join(name);
        std::fs::create_dir(&bags).unwrap();
        imu_bag(&bags.join("a.mcap"), a_has);
        imu_bag(&bags.join("b.mcap"), b_has);
        let out = tmp.path().join(format!("{name}-streamed"));
        same_as_in_memory(
            &bags,
            Labels::Whole("grass".into()),
            &["--label", "grass"],
            &out,
            &tmp.path().join(format!("{name}-in-memory")),
        );
        let ds = Dataset::open(&out).unwrap();
        assert_eq!(ds.table(SensorKind::Imu).unwrap().channels.len(), 6);
    }
}

/// `convert BAGS --format mcap --label grass --out OUT` fails with `expect` in its
/// message and leaves no `OUT`.
fn refused(bags: &Path, out: &Path, expect: &str) {
    let r = terrabench(&[
        "convert",
        &s(bags),
        "--format",
        "mcap",
        "--label",
        "grass",
        "--out",
        &s(out),
    ]);
    assert_ne!(r.code, Some(0), "converted {}", bags.display());
    r.assert_stderr_contains(&[expect]);
    assert!(!out.exists(), "nothing published");
}

#[test]
fn checks_across_bags_still_refuse_while_streaming() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("never");
    // Other joints in the second bag: its wheel channels differ from the first bag's.
    let joints = tmp.path().join("joints");
    std::fs::create_dir(&joints).unwrap();
    bag(
        &joints.join("a.mcap"),
        true,
        10_000_000,
        Some(&["left", "right"]),
    );
    bag(&joints.join("b.mcap"), true, 10_000_000, Some(&["l", "r"]));
    refused(&joints, &out, "b.mcap: sensor wheel has channels");
    // A bag sampled at half the others' rate, found only after two bags were written.
    let rates = tmp.path().join("rates");
    std::fs::create_dir(&rates).unwrap();
    for name in ["a", "b", "c"] {
        imu_bag(&rates.join(format!("{name}.mcap")), true);
    }
    bag(&rates.join("d.mcap"), true, 20_000_000, None);
    refused(&rates, &out, "differs from the other imu files");
    // Two bags that give one recording id, refused before any is decoded.
    let twice = tmp.path().join("twice");
    std::fs::create_dir_all(twice.join("a")).unwrap();
    imu_bag(&twice.join("a.mcap"), true);
    imu_bag(&twice.join("a/a.mcap"), true);
    refused(&twice, &out, "two bags give the recording id \"a\"");
}
