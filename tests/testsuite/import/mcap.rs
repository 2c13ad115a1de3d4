//! `convert --format mcap`: the Vulpi runs as ROS 2 bags (written by the independent
//! `rosbags` library) give the same data as the CSV import; a real Husky bag; chunk
//! compression; and bad input (truncated file, malformed CDR, a flipped bit that fails a
//! chunk's or the summary's CRC, bad topics file, bad labels).

use std::collections::BTreeMap;
use std::path::Path;

use terrabench_dataset::ros2::{self, Header, Imu, JointState, RosMessage, Time, Vector3};
use terrabench_dataset::{Dataset, SensorKind};
use terrabench_e2e::{fetch_vulpi, terrabench, terrabench_ok, test_data};

/// `convert SRC --format mcap --out OUT`, then `extra`.
fn mcap_args<'a>(src: &'a Path, out: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    let (src, out) = (src.to_str().unwrap(), out.to_str().unwrap());
    let mut args = vec!["convert", src, "--format", "mcap", "--out", out];
    args.extend_from_slice(extra);
    args
}

fn convert_mcap(src: &Path, out: &Path, extra: &[&str]) {
    terrabench_ok(&mcap_args(src, out, extra));
}

/// Asserts that every recording of `a` holds the samples of `kind` of its bag in `b`
/// (`bag_id` of its id), bit for bit, `b`'s stamps `base_ns` later, at the same rate.
fn assert_same_samples(
    a: &Dataset,
    b: &Dataset,
    kind: SensorKind,
    bag_id: &dyn Fn(&str) -> String,
    base_ns: i64,
) {
    let (ta, tb) = (a.table(kind).unwrap(), b.table(kind).unwrap());
    assert_eq!(ta.len(), tb.len(), "{kind} sample count");
    assert_eq!(ta.channels.len(), tb.channels.len());
    for rec in &ta.recordings {
        let rows_b = tb
            .rows_of(&bag_id(&rec.id))
            .unwrap_or_else(|| panic!("no bag for {}", rec.id));
        assert_eq!(rec.rows.len(), rows_b.len(), "{} {kind}", rec.id);
        for (i, j) in rec.rows.clone().zip(rows_b) {
            let id = &rec.id;
            assert_eq!(ta.t_ns[i], tb.t_ns[j] - base_ns, "{id} {kind} row {i}");
            for c in 0..ta.channels.len() {
                let (x, y) = (ta.channels[c][i], tb.channels[c][j]);
                assert_eq!(x.to_bits(), y.to_bits(), "{id} {kind} channel {c}");
            }
        }
    }
    assert_eq!(
        a.manifest.sensor(kind).unwrap().nominal_rate_hz,
        b.manifest.sensor(kind).unwrap().nominal_rate_hz
    );
}

#[test]
fn vulpi_bags_equal_the_csv_import() {
    let tmp = tempfile::tempdir().unwrap();
    let Some(bags) = test_data("vulpi-mcap") else {
        return;
    };
    let (csv_out, mcap_out) = (tmp.path().join("csv"), tmp.path().join("mcap"));
    fetch_vulpi(&csv_out);
    let labels = bags.join("labels.csv");
    convert_mcap(&bags, &mcap_out, &["--labels", labels.to_str().unwrap()]);
    let (a, b) = (
        Dataset::open(&csv_out).unwrap(),
        Dataset::open(&mcap_out).unwrap(),
    );
    assert_eq!(a.manifest.classes, b.manifest.classes);
    assert_eq!(a.manifest.recordings.len(), 18);
    // CSV id CONCRETE/1 <-> bag concrete_1.
    let bag_id = |csv_id: &str| csv_id.to_lowercase().replace('/', "_");
    let base_ns = 1_600_000_000 * 1_000_000_000i64;
    for kind in [SensorKind::Imu, SensorKind::Wheel] {
        assert_same_samples(&a, &b, kind, &bag_id, base_ns);
    }
    for (ra, la) in a.manifest.recordings.iter().zip(&a.manifest.labels) {
        let lb = b
            .manifest
            .labels
            .iter()
            .find(|l| l.recording == bag_id(&ra.id))
            .unwrap();
        assert_eq!(la.class, lb.class);
    }
    // Same partitions (paper 001 Table 1).
    let split = tmp.path().join("split.json");
    let out = terrabench_ok(&[
        "split",
        mcap_out.to_str().unwrap(),
        "--out",
        split.to_str().unwrap(),
        "--json",
    ]);
    let summary: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(
        summary["partitions_per_class"],
        serde_json::json!({"CONCRETE": 24, "DIRT_ROAD": 16, "PLOUGHED": 60, "UNPLOUGHED": 56})
    );
    // The manifest records which clock each topic used.
    let topics = &b.manifest.import.topics;
    assert!(
        topics
            .iter()
            .all(|t| t.time_source == Some(terrabench_dataset::manifest::TimeSource::Header)),
        "{topics:?}"
    );
}

#[test]
fn husky_bag_has_imu_and_odometry_and_skips_fix() {
    let tmp = tempfile::tempdir().unwrap();
    let Some(bag) = test_data("bags/husky-robot-localization/test1.mcap") else {
        return;
    };
    let out = tmp.path().join("husky");
    let r = terrabench(&[
        "convert",
        bag.to_str().unwrap(),
        "--format",
        "mcap",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(
        r.stderr
            .contains("skipped topic /fix (sensor_msgs/msg/NavSatFix, 989 messages)"),
        "{}",
        r.stderr
    );
    let ds = Dataset::open(&out).unwrap();
    assert_eq!(ds.table(SensorKind::Imu).unwrap().len(), 11_865);
    assert_eq!(ds.table(SensorKind::Odometry).unwrap().len(), 3_952);
    let imu = ds.manifest.sensor(SensorKind::Imu).unwrap();
    assert!(
        (imu.nominal_rate_hz - 30.0).abs() < 0.5,
        "{}",
        imu.nominal_rate_hz
    );
    assert!(
        (ds.manifest
            .sensor(SensorKind::Odometry)
            .unwrap()
            .nominal_rate_hz
            - 10.0)
            .abs()
            < 0.5
    );
    assert_eq!(imu.channels.len(), 10, "valid orientation is kept");
    assert!(
        ds.manifest.labels.is_empty(),
        "no labels given: everything unlabelled"
    );
    let report: serde_json::Value = serde_json::from_str(&terrabench_ok(&[
        "inspect",
        out.to_str().unwrap(),
        "--json",
    ]))
    .unwrap();
    let odom = report["sensors"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["kind"] == "odometry")
        .unwrap();
    assert_eq!(odom["gaps"]["count"], 2);
}

/// What [`write_bag`] damages in IMU message `k` (0-based).
#[derive(Clone, Copy, PartialEq)]
enum Corrupt {
    /// Its CDR cut to 20 bytes.
    Truncate(usize),
    /// Its angular velocity x is NaN.
    Nan(usize),
    /// Its header stamp 1.6e9 s late (one flipped byte in a stamp's seconds).
    Jump(usize),
}

/// The CDR of IMU message `k`, stamped `t` (ns), damaged as `corrupt` says.
fn imu_message(k: usize, t: i64, corrupt: Option<Corrupt>) -> Vec<u8> {
    let stamp = match corrupt {
        Some(Corrupt::Jump(j)) if j == k => Time::from_ns(t + 1_600_000_000_000_000_000),
        _ => Time::from_ns(t),
    };
    let wx = match corrupt {
        Some(Corrupt::Nan(j)) if j == k => f64::NAN,
        _ => k as f64,
    };
    let imu = Imu {
        header: Header {
            stamp,
            frame_id: "imu".into(),
        },
        orientation_covariance: [-1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        angular_velocity: Vector3 {
            x: wx,
            y: 0.5,
            z: -0.5,
        },
        linear_acceleration: Vector3 {
            x: 0.1,
            y: 0.2,
            z: 9.8,
        },
        ..Default::default()
    };
    let mut data = ros2::encode(&imu);
    if corrupt == Some(Corrupt::Truncate(k)) {
        data.truncate(20);
    }
    data
}

/// Writes a small bag with an IMU and a wheel topic, chunked with `compression` (every
/// chunk, the data section and the summary with their CRC).
fn write_bag(path: &Path, compression: Option<mcap::Compression>, corrupt: Option<Corrupt>) {
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    // Small chunks, so a file has several (each with its CRC).
    let mut w = mcap::WriteOptions::new()
        .compression(compression)
        .chunk_size(Some(2048))
        .profile("ros2")
        .create(file)
        .unwrap();
    let imu_schema = w
        .add_schema(Imu::NAME, "ros2msg", Imu::schema().as_bytes())
        .unwrap();
    let wheel_schema = w
        .add_schema(JointState::NAME, "ros2msg", JointState::schema().as_bytes())
        .unwrap();
    let imu_ch = w
        .add_channel(imu_schema, "/imu", "cdr", &BTreeMap::new())
        .unwrap();
    let wheel_ch = w
        .add_channel(wheel_schema, "/wheels", "cdr", &BTreeMap::new())
        .unwrap();
    let base = 1_700_000_000_000_000_000i64;
    for k in 0..200usize {
        let t = base + k as i64 * 10_000_000;
        let header = Header {
            stamp: Time::from_ns(t),
            frame_id: "imu".into(),
        };
        let data = imu_message(k, t, corrupt);
        let header_msg = mcap::records::MessageHeader {
            channel_id: imu_ch,
            sequence: k as u32,
            log_time: t as u64,
            publish_time: t as u64,
        };
        w.write_to_known_channel(&header_msg, &data).unwrap();
        if k % 5 == 0 {
            let js = JointState {
                header,
                name: vec!["left".into(), "right".into()],
                velocity: vec![0.5, 0.6],
                effort: vec![2.0, 2.5],
                ..Default::default()
            };
            let header_msg = mcap::records::MessageHeader {
                channel_id: wheel_ch,
                sequence: k as u32,
                log_time: t as u64,
                publish_time: t as u64,
            };
            w.write_to_known_channel(&header_msg, &ros2::encode(&js))
                .unwrap();
        }
    }
    w.finish().unwrap();
}

#[test]
fn zstd_lz4_and_uncompressed_chunks_give_the_same_dataset() {
    let tmp = tempfile::tempdir().unwrap();
    let mut tables = Vec::new();
    for (name, c) in [
        ("none", None),
        ("zstd", Some(mcap::Compression::Zstd)),
        ("lz4", Some(mcap::Compression::Lz4)),
    ] {
        let dir = tmp.path().join(name);
        std::fs::create_dir(&dir).unwrap();
        write_bag(&dir.join("run.mcap"), c, None);
        let out = tmp.path().join(format!("{name}-ds"));
        convert_mcap(&dir, &out, &["--label", "GRASS"]);
        let ds = Dataset::open(&out).unwrap();
        assert_eq!(ds.manifest.classes, ["GRASS"]);
        let imu = ds.table(SensorKind::Imu).unwrap().clone();
        assert_eq!(imu.len(), 200);
        assert_eq!(imu.channels[0][199], 199.0);
        assert_eq!(
            ds.table(SensorKind::Wheel).unwrap().channel_names,
            [
                "left.velocity",
                "right.velocity",
                "left.effort",
                "right.effort"
            ]
        );
        tables.push((imu, ds.table(SensorKind::Wheel).unwrap().clone()));
    }
    assert!(tables.windows(2).all(|w| w[0] == w[1]));
}

fn fails(args: &[&str], out: &Path, expect: &[&str]) {
    let r = terrabench(args);
    assert_ne!(r.code, Some(0), "should fail: {args:?}");
    let err = r.stderr.trim_end();
    let last = err.lines().last().unwrap_or("");
    assert!(last.starts_with("error: "), "{err}");
    for e in expect {
        assert!(last.contains(e), "{last:?} lacks {e:?}");
    }
    assert!(!out.exists(), "output written despite the error");
}

/// `convert BAG --format mcap --out OUT` with `extra` fails with one line that holds
/// every `expect`, and writes nothing.
fn mcap_fails(bag: &Path, out: &Path, extra: &[&str], expect: &[&str]) {
    fails(&mcap_args(bag, out, extra), out, expect);
}

#[test]
fn corrupt_bags_are_clear_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    // A truncated copy of a real bag.
    if let Some(real) = test_data("vulpi-mcap/concrete_1/concrete_1.mcap") {
        let bytes = std::fs::read(real).unwrap();
        let cut = tmp.path().join("cut.mcap");
        std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
        mcap_fails(&cut, &out, &[], &["cut.mcap", "message"]);
    }
    // A message whose CDR is malformed.
    let bad = tmp.path().join("bad.mcap");
    let zstd = Some(mcap::Compression::Zstd);
    write_bag(&bad, zstd, Some(Corrupt::Truncate(17)));
    let expect = ["bad.mcap", "message", "on /imu", "malformed CDR"];
    mcap_fails(&bad, &out, &[], &expect);
    // A NaN value and a stamp flung 1.6e9 s away: refused with bag, topic and message.
    let nan = tmp.path().join("nan.mcap");
    write_bag(&nan, None, Some(Corrupt::Nan(33)));
    let expect = [
        "nan.mcap",
        "on /imu",
        "value NaN of channel wx is not finite",
    ];
    mcap_fails(&nan, &out, &[], &expect);
    let jump = tmp.path().join("jump.mcap");
    write_bag(&jump, None, Some(Corrupt::Jump(120)));
    let expect = [
        "jump.mcap",
        "/imu",
        "sample 121",
        "away from its neighbours",
    ];
    mcap_fails(&jump, &out, &[], &expect);
}

/// A folder with `good.mcap` (an undamaged [`write_bag`]), its path and an output path.
fn good_bag() -> (tempfile::TempDir, std::path::PathBuf, std::path::PathBuf) {
    let tmp = tempfile::tempdir().unwrap();
    let good = tmp.path().join("good.mcap");
    write_bag(&good, None, None);
    let out = tmp.path().join("out");
    (tmp, good, out)
}

#[test]
fn bad_topics_files_are_clear_errors() {
    let (tmp, good, out) = good_bag();
    // A topics file naming a topic the bag lacks, and an unknown sensor.
    let topics = tmp.path().join("topics.toml");
    let t = topics.to_str().unwrap();
    std::fs::write(
        &topics,
        "[[topic]]\ntopic = \"/camera\"\nsensor = \"image\"\n",
    )
    .unwrap();
    let expect = ["topics.toml", "topic /camera is not in any bag"];
    mcap_fails(&good, &out, &["--topics", t], &expect);
    std::fs::write(&topics, "[[topic]]\ntopic = \"/imu\"\nsensor = \"lidar\"\n").unwrap();
    let expect = ["topics.toml", "unknown sensor \"lidar\""];
    mcap_fails(&good, &out, &["--topics", t], &expect);
}

#[test]
fn bad_label_sidecars_are_clear_errors() {
    let (tmp, good, out) = good_bag();
    let labels = tmp.path().join("labels.csv");
    let l = labels.to_str().unwrap();
    let refused = |rows: &str, expect: &[&str]| {
        std::fs::write(&labels, format!("bag,start_s,end_s,terrain\n{rows}")).unwrap();
        mcap_fails(&good, &out, &["--labels", l], expect);
    };
    // Labels naming a missing bag, and end before start.
    let missing = [
        "labels.csv:2",
        "bag \"other.mcap\" is not among the converted bags",
    ];
    refused("other.mcap,0,1,GRASS\n", &missing);
    refused(
        "good.mcap,1.5,0.5,GRASS\n",
        &["labels.csv:2", "end_s 0.5 is before start_s 1.5"],
    );
    // Overlapping rows name the later line and the earlier one.
    refused(
        "good.mcap,0,1.0,GRASS\ngood.mcap,0.5,1.5,SAND\n",
        &["labels.csv:3", "overlaps the one on line 2"],
    );
}

#[test]
fn labels_past_a_bag_are_dropped_or_clipped_with_a_warning_and_the_clock_is_recorded() {
    let (tmp, good, out) = good_bag();
    let labels = tmp.path().join("labels.csv");
    let l = labels.to_str().unwrap();
    // A label wholly past the bag's end (2 s of samples) is dropped with a warning.
    std::fs::write(
        &labels,
        "bag,start_s,end_s,terrain\ngood.mcap,0,1.0,GRASS\ngood.mcap,5,6,SAND\n",
    )
    .unwrap();
    let r = terrabench(&mcap_args(&good, &out, &["--labels", l]));
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(
        r.stderr.contains("labels.csv:3") && r.stderr.contains("lies outside bag good.mcap"),
        "{}",
        r.stderr
    );
    let ds = Dataset::open(&out).unwrap();
    assert_eq!(ds.manifest.classes, ["GRASS"]);
    assert_eq!(ds.manifest.import.skipped.len(), 1);
    assert!(ds.manifest.import.clipped.is_empty());
    std::fs::remove_dir_all(&out).unwrap();
    // A label reaching past the bag's end is clipped with a warning naming its line and
    // what was kept; an empty interval is dropped with its own message, not "outside".
    std::fs::write(
        &labels,
        "bag,start_s,end_s,terrain\ngood.mcap,0,1.0,GRASS\ngood.mcap,1.5,9,SAND\ngood.mcap,1.2,1.2,MUD\n",
    )
    .unwrap();
    let r = terrabench(&mcap_args(&good, &out, &["--labels", l]));
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(
        r.stderr.contains("warning: clipped")
            && r.stderr.contains("labels.csv:3")
            && r.stderr.contains("reaches past bag good.mcap")
            && r.stderr.contains("kept as [1.5, "),
        "{}",
        r.stderr
    );
    assert!(
        r.stderr.contains("labels.csv:4") && r.stderr.contains("is empty (start_s = end_s)"),
        "{}",
        r.stderr
    );
    assert!(!r.stderr.contains("lies outside"), "{}", r.stderr);
    let ds = Dataset::open(&out).unwrap();
    assert_eq!(ds.manifest.classes, ["GRASS", "SAND"]);
    assert_eq!(ds.manifest.import.clipped.len(), 1);
    assert_eq!(ds.manifest.import.skipped.len(), 1);
    std::fs::remove_dir_all(&out).unwrap();
    // A good bag with labels converts, and the topic override to log time is recorded.
    std::fs::write(
        &labels,
        "bag,start_s,end_s,terrain\ngood.mcap,0.5,1.0,GRASS\n",
    )
    .unwrap();
    let topics = tmp.path().join("topics.toml");
    std::fs::write(&topics, "time = \"log\"\n").unwrap();
    convert_mcap(
        &good,
        &out,
        &["--labels", l, "--topics", topics.to_str().unwrap()],
    );
    let ds = Dataset::open(&out).unwrap();
    assert_eq!(ds.manifest.labels.len(), 1);
    let l = &ds.manifest.labels[0];
    assert_eq!(
        l.end_ns - l.start_ns,
        500_000_000,
        "half-open interval [0.5 s, 1.0 s)"
    );
    assert!(ds
        .manifest
        .import
        .topics
        .iter()
        .all(|t| t.time_source == Some(terrabench_dataset::manifest::TimeSource::Log)));
}

#[test]
fn a_flipped_bit_fails_its_chunk_s_crc_and_salvage_keeps_the_chunks_that_verify() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bags");
    std::fs::create_dir(&dir).unwrap();
    let bag = dir.join("run.mcap");
    write_bag(&bag, Some(mcap::Compression::Zstd), None);
    let good = std::fs::read(&bag).unwrap();
    let summary = mcap::Summary::read(&good).unwrap().unwrap();
    assert!(summary.chunk_indexes.len() > 2, "several chunks");
    let chunk = &summary.chunk_indexes[1];
    assert!(chunk.compression == "zstd");
    let mut bad = good.clone();
    let at = (chunk.chunk_start_offset + chunk.chunk_length - 8) as usize;
    bad[at] ^= 0x04;
    std::fs::write(&bag, &bad).unwrap();
    let out = tmp.path().join("out");
    let name = format!(
        "the chunk at byte {} fails its check",
        chunk.chunk_start_offset
    );
    mcap_fails(&dir, &out, &["--label", "GRASS"], &[&name, "--salvage"]);
    let r = terrabench(&mcap_args(&dir, &out, &["--label", "GRASS", "--salvage"]));
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let ds = Dataset::open(&out).unwrap();
    let kept = ds.table(SensorKind::Imu).unwrap().len();
    assert!(kept > 0 && kept < 200, "{kept} of 200 IMU messages kept");
    let salvaged = &ds.manifest.import.salvaged;
    assert_eq!(salvaged.len(), 1);
    assert_eq!(salvaged[0].offset, chunk.chunk_start_offset);
    assert!(salvaged[0].reason.contains(&name), "{}", salvaged[0].reason);
    // A bit flipped in the summary (after the data end) fails the summary's CRC.
    let mut bad = good.clone();
    let at = bad.len() - 8 - 30;
    bad[at] ^= 0x01;
    std::fs::write(&bag, &bad).unwrap();
    let out = tmp.path().join("out2");
    mcap_fails(
        &dir,
        &out,
        &["--label", "GRASS"],
        &["the summary (bytes", "fails its CRC"],
    );
}

#[test]
fn class_names_with_control_characters_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bags");
    std::fs::create_dir(&dir).unwrap();
    write_bag(&dir.join("run.mcap"), None, None);
    let out = tmp.path().join("out");
    for class in ["GRASS\ntouch x", "GR\u{1b}[2JASS", "GRASS\u{85}"] {
        mcap_fails(
            &dir,
            &out,
            &["--label", class],
            &["class name", "control character"],
        );
    }
}

#[test]
fn no_control_sequence_from_the_input_reaches_the_terminal() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bags");
    std::fs::create_dir(&dir).unwrap();
    write_bag(&dir.join("run.mcap"), None, None);
    // Printed paths (stdout) and error messages (stderr) carry ESC as its escape.
    let out = tmp.path().join("out\u{1b}[2J");
    let r = terrabench(&mcap_args(&dir, &out, &["--label", "GRASS"]));
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(r.stdout.contains("out\\u{1b}[2J"), "{}", r.stdout);
    let missing = tmp.path().join("gone\u{1b}]0;owned\u{7}");
    let r = terrabench(&mcap_args(
        &missing,
        &tmp.path().join("o2"),
        &["--label", "GRASS"],
    ));
    assert_ne!(r.code, Some(0));
    assert!(
        r.stderr.contains("gone\\u{1b}]0;owned\\u{7}"),
        "{}",
        r.stderr
    );
    for text in [&r.stdout, &r.stderr] {
        assert!(
            !text.contains('\u{1b}') && !text.contains('\u{7}'),
            "{text:?}"
        );
    }
}
