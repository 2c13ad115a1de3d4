//! `convert --format ros1-bag`: a real Husky bag (ROS 1, bz2 chunks) gives the same IMU
//! and odometry samples as its MCAP conversion by `rosbags`; bags written by the
//! independent `rosbags` writer (uncompressed, bz2, lz4) read back exactly; `--format
//! auto` and wrong-format errors; a truncated bag is refused with its offset and salvaged
//! with `--salvage`.

use std::path::Path;

use serde_json::Value;
use terrabench_dataset::manifest::TimeSource;
use terrabench_dataset::{Dataset, SensorKind, SensorTable};
use terrabench_e2e::{path_str, python_has, run_python_json, terrabench, test_data};

fn convert(src: &Path, out: &Path, extra: &[&str]) -> String {
    let (src, out) = (path_str(src), path_str(out));
    let mut args = vec!["convert", &src, "--out", &out];
    args.extend_from_slice(extra);
    let r = terrabench(&args);
    assert_eq!(r.code, Some(0), "terrabench {args:?} failed:\n{}", r.stderr);
    r.stderr
}

/// The last stderr line of a failing `convert`, after checking nothing was written.
fn convert_fails(src: &Path, out: &Path, extra: &[&str]) -> String {
    let (src_s, out_s) = (path_str(src), path_str(out));
    let mut args = vec!["convert", &src_s, "--out", &out_s];
    args.extend_from_slice(extra);
    let r = terrabench(&args);
    assert_ne!(r.code, Some(0), "should fail: {args:?}");
    assert!(!out.exists(), "output written despite the error");
    let last = r.stderr.trim_end().lines().last().unwrap_or("").to_string();
    assert!(last.starts_with("error: "), "{}", r.stderr);
    last
}

/// Asserts two tables hold the same rows: times equal, values bit for bit.
fn assert_same_rows(a: &SensorTable, b: &SensorTable, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: rows");
    assert_eq!(a.channel_names, b.channel_names, "{what}: channels");
    assert_eq!(a.t_ns, b.t_ns, "{what}: timestamps");
    for (c, name) in a.channel_names.iter().enumerate() {
        let bits = |t: &SensorTable| {
            t.channels[c]
                .iter()
                .map(|v| v.to_bits())
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(a), bits(b), "{what}: channel {name}");
    }
}

#[test]
fn husky_ros1_bag_equals_its_mcap_conversion() {
    let Some(dir) = test_data("bags/husky-robot-localization") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let (from_bag, from_mcap) = (tmp.path().join("bag"), tmp.path().join("mcap"));
    // --format auto (the default) recognises the ROS 1 bag by its magic bytes.
    let stderr = convert(&dir.join("test1.bag"), &from_bag, &[]);
    assert!(
        stderr.contains("skipped topic /fix (sensor_msgs/NavSatFix, 989 messages)"),
        "{stderr}"
    );
    convert(&dir.join("test1.mcap"), &from_mcap, &["--format", "mcap"]);
    let (a, b) = (
        Dataset::open(&from_bag).unwrap(),
        Dataset::open(&from_mcap).unwrap(),
    );
    assert_eq!(a.manifest.import.format, "ros1-bag");
    for (kind, rows) in [(SensorKind::Imu, 11_865), (SensorKind::Odometry, 3_952)] {
        let (ta, tb) = (a.table(kind).unwrap(), b.table(kind).unwrap());
        assert_eq!(ta.len(), rows, "{kind}");
        assert_same_rows(ta, tb, kind.name());
        assert_eq!(
            a.manifest.sensor(kind).unwrap(),
            b.manifest.sensor(kind).unwrap(),
            "{kind}: sensor spec"
        );
    }
    assert_eq!(a.manifest.recordings[0].id, b.manifest.recordings[0].id);
}

/// The bags `write_ros1_bags.py` wrote into `dir`, and what each message holds.
fn rosbags_bags(dir: &Path) -> Option<Value> {
    if !python_has(&["rosbags", "numpy"]) {
        return None;
    }
    Some(run_python_json(
        "write_ros1_bags.py",
        &serde_json::json!({"dir": path_str(dir), "seed": 16}),
    ))
}

/// Checks `table` holds the messages `expected` (from the Python writer) on the clock
/// `time`, every value as the f32 of what was written.
fn assert_rows_are(table: &SensorTable, expected: &Value, time: &str, what: &str) {
    let rows = expected.as_array().unwrap();
    assert_eq!(table.len(), rows.len(), "{what}: rows");
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(
            table.t_ns[i],
            row[time].as_i64().unwrap(),
            "{what} row {i}: {time}"
        );
        let values = row["values"].as_array().unwrap();
        assert_eq!(table.channel_names.len(), values.len(), "{what}: channels");
        for (c, v) in values.iter().enumerate() {
            let want = v.as_f64().unwrap() as f32;
            assert_eq!(
                table.channels[c][i].to_bits(),
                want.to_bits(),
                "{what} row {i} channel {}",
                table.channel_names[c]
            );
        }
    }
}

/// Converts the `rosbags`-written bag `name` (in `bags`, messages `want`) with the
/// default mapping (header stamps) and with `topics` (TwistStamped as odometry, record
/// clock, the Odometry topic ignored), checking every row.
fn rosbags_bag_reads_back(bags: &Path, name: &str, want: &Value, topics: &Path, tmp: &Path) {
    let bag = bags.join(name);
    // Default mapping, header stamps.
    let out = tmp.join(format!("{name}.default"));
    let stderr = convert(&bag, &out, &["--format", "ros1-bag"]);
    assert!(
        stderr.contains("skipped topic /cmd_vel_stamped"),
        "{stderr}"
    );
    let ds = Dataset::open(&out).unwrap();
    let table = |kind| ds.table(kind).unwrap();
    assert_rows_are(table(SensorKind::Imu), &want["/imu/data"], "stamp_ns", name);
    assert_rows_are(
        table(SensorKind::Odometry),
        &want["/odom"],
        "stamp_ns",
        name,
    );
    let wheel = table(SensorKind::Wheel);
    assert_eq!(
        wheel.channel_names,
        [
            "left_wheel.velocity",
            "right_wheel.velocity",
            "left_wheel.effort",
            "right_wheel.effort"
        ]
    );
    assert_rows_are(wheel, &want["/joint_states"], "stamp_ns", name);
    // TwistStamped as odometry on the record clock, the Odometry topic ignored.
    let out = tmp.join(format!("{name}.twist"));
    convert(
        &bag,
        &out,
        &["--topics", &path_str(topics), "--label", "grass"],
    );
    let ds = Dataset::open(&out).unwrap();
    let table = |kind| ds.table(kind).unwrap();
    let twist = &want["/cmd_vel_stamped"];
    assert_rows_are(table(SensorKind::Odometry), twist, "log_ns", name);
    assert_rows_are(table(SensorKind::Imu), &want["/imu/data"], "log_ns", name);
    let topics = &ds.manifest.import.topics;
    let twist = topics
        .iter()
        .find(|t| t.topic == "/cmd_vel_stamped")
        .unwrap();
    assert_eq!(twist.schema, "geometry_msgs/TwistStamped");
    assert_eq!(twist.time_source, Some(TimeSource::Log));
    assert_eq!(twist.messages, 80);
    assert_eq!(ds.manifest.labels.len(), 1);
}

#[test]
fn rosbags_written_bags_read_back_exactly() {
    let tmp = tempfile::tempdir().unwrap();
    let bags = tmp.path().join("bags");
    let Some(expected) = rosbags_bags(&bags) else {
        return;
    };
    let topics = tmp.path().join("topics.toml");
    std::fs::write(
        &topics,
        "time = \"log\"\n\
         [[topic]]\ntopic = \"/cmd_vel_stamped\"\nsensor = \"odometry\"\n\
         [[topic]]\ntopic = \"/odom\"\nsensor = \"ignore\"\n",
    )
    .unwrap();
    for name in ["none.bag", "bz2.bag", "lz4.bag"] {
        rosbags_bag_reads_back(&bags, name, &expected[name], &topics, tmp.path());
    }
    // A folder of all three: one recording per bag.
    let out = tmp.path().join("folder");
    convert(&bags, &out, &[]);
    let ds = Dataset::open(&out).unwrap();
    let ids: Vec<&str> = ds
        .manifest
        .recordings
        .iter()
        .map(|r| r.id.as_str())
        .collect();
    assert_eq!(ids, ["bz2", "lz4", "none"]);
}

#[test]
fn wrong_formats_are_named() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let Some(dir) = test_data("bags/husky-robot-localization") else {
        return;
    };
    let e = convert_fails(&dir.join("test1.bag"), &out, &["--format", "mcap"]);
    assert!(
        e.contains("test1.bag") && e.contains("ROS 1 bag") && e.contains("--format ros1-bag"),
        "{e}"
    );
    let e = convert_fails(&dir.join("test1.mcap"), &out, &["--format", "ros1-bag"]);
    assert!(
        e.contains("test1.mcap") && e.contains("MCAP") && e.contains("--format mcap"),
        "{e}"
    );
    // A folder holding only ROS 1 bags, given as mcap.
    let folder = tmp.path().join("bags");
    std::fs::create_dir(&folder).unwrap();
    std::fs::copy(dir.join("test1.bag"), folder.join("run.bag")).unwrap();
    let e = convert_fails(&folder, &out, &["--format", "mcap"]);
    assert!(
        e.contains("no .mcap files") && e.contains("--format ros1-bag"),
        "{e}"
    );
    let empty = tmp.path().join("empty.bag");
    std::fs::write(&empty, b"").unwrap();
    let e = convert_fails(&empty, &out, &[]);
    assert!(e.contains("empty"), "{e}");
    let e = convert_fails(&tmp.path().join("nothing"), &out, &[]);
    assert!(e.contains("nothing"), "{e}");
}

/// Cuts `bag` at `at` bytes into `dir/cut.bag`.
fn cut(bag: &Path, dir: &Path, at: usize) -> std::path::PathBuf {
    let bytes = std::fs::read(bag).unwrap();
    let path = dir.join("cut.bag");
    std::fs::write(&path, &bytes[..at]).unwrap();
    path
}

/// The offset of the chunk record that holds byte `at` of a bag (scanning its records).
fn chunk_holding(bag: &[u8], at: usize) -> usize {
    let mut pos = 13;
    loop {
        let hlen = u32::from_le_bytes(bag[pos..pos + 4].try_into().unwrap()) as usize;
        let dlen_at = pos + 4 + hlen;
        let dlen = u32::from_le_bytes(bag[dlen_at..dlen_at + 4].try_into().unwrap()) as usize;
        let end = dlen_at + 4 + dlen;
        if end > at {
            return pos;
        }
        pos = end;
    }
}

/// A bag cut in the middle of a chunk: refused naming the file and the chunk's offset;
/// with --salvage the complete messages are imported, the loss warned and recorded.
fn truncated_bag_is_refused_then_salvaged(bag: &Path, tmp: &Path, kind: SensorKind) {
    let bytes = std::fs::read(bag).unwrap();
    let full_out = tmp.join("full");
    convert(bag, &full_out, &["--format", "ros1-bag"]);
    let full = Dataset::open(&full_out).unwrap();
    let at = bytes.len() * 3 / 5;
    let chunk = chunk_holding(&bytes, at);
    let cut_bag = cut(bag, tmp, at);
    let out = tmp.join("out");
    let e = convert_fails(&cut_bag, &out, &[]);
    assert!(
        e.contains("cut.bag") && e.contains(&format!("byte {chunk}")) && e.contains("--salvage"),
        "{e}"
    );
    let stderr = convert(&cut_bag, &out, &["--salvage"]);
    assert!(stderr.contains("warning: salvaged cut.bag"), "{stderr}");
    let ds = Dataset::open(&out).unwrap();
    let s = &ds.manifest.import.salvaged;
    assert_eq!(s.len(), 1, "{s:?}");
    assert_eq!(s[0].offset, chunk as u64);
    assert_eq!(s[0].bytes_lost, (at - chunk) as u64);
    // What was kept is a prefix of the whole bag's samples.
    let (t, f) = (ds.table(kind).unwrap(), full.table(kind).unwrap());
    assert!(
        !t.is_empty() && t.len() < f.len(),
        "{} of {}",
        t.len(),
        f.len()
    );
    assert_eq!(t.t_ns, f.t_ns[..t.len()]);
    for c in 0..t.channels.len() {
        assert_eq!(t.channels[c], f.channels[c][..t.len()]);
    }
    std::fs::remove_dir_all(&full_out).unwrap();
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn truncated_bags_fail_with_the_offset_and_salvage_imports_the_rest() {
    let tmp = tempfile::tempdir().unwrap();
    if let Some(husky) = test_data("bags/husky-robot-localization/test1.bag") {
        truncated_bag_is_refused_then_salvaged(&husky, tmp.path(), SensorKind::Imu);
    }
    let bags = tmp.path().join("bags");
    if rosbags_bags(&bags).is_some() {
        for name in ["none.bag", "lz4.bag"] {
            let work = tmp.path().join(name);
            std::fs::create_dir(&work).unwrap();
            truncated_bag_is_refused_then_salvaged(&bags.join(name), &work, SensorKind::Imu);
        }
        // Uncompressed and lz4 chunks give up their complete messages even when cut.
        let bytes = std::fs::read(bags.join("none.bag")).unwrap();
        let at = bytes.len() / 2;
        let chunk = chunk_holding(&bytes, at);
        let work = tmp.path().join("mid");
        std::fs::create_dir(&work).unwrap();
        let out = work.join("out");
        convert(
            &cut(&bags.join("none.bag"), &work, at),
            &out,
            &["--salvage"],
        );
        let ds = Dataset::open(&out).unwrap();
        let reason = &ds.manifest.import.salvaged[0].reason;
        assert!(reason.contains(&format!("byte {chunk}")), "{reason}");
        assert!(
            !reason.contains("(0 of them from the cut chunk)"),
            "{reason}"
        );
    }
    // --salvage belongs to the bag formats.
    let elsewhere = tempfile::tempdir().unwrap();
    let r = terrabench(&[
        "convert",
        &path_str(tmp.path()),
        "--format",
        "csv-runs",
        "--salvage",
        "--out",
        &path_str(&elsewhere.path().join("x")),
    ]);
    assert!(
        r.stderr
            .contains("--salvage applies to --format mcap, ros1-bag"),
        "{}",
        r.stderr
    );
}
