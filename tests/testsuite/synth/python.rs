//! `synth`'s bags read by an independent decoder: the tiny preset is generated into a
//! temporary folder and every bag is decoded with Python's `mcap` + `mcap-ros2-support`
//! (`tests/python/read_synth.py`); message counts, header stamps, log times and a few
//! decoded field values must match what the generator reports.

use terrabench_core::NoProgress;
use terrabench_dataset::synth::{generate, SynthPreset};
use terrabench_e2e::{python_has, run_python};

#[test]
fn python_mcap_ros2_decodes_every_synth_bag() {
    if !python_has(&["mcap", "mcap_ros2"]) {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("synth");
    let summary = generate(&out, SynthPreset::Tiny, 21, false, &NoProgress).unwrap();
    let json = run_python("read_synth.py", &[out.to_str().unwrap()]);
    let bags: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(bags.as_object().unwrap().len(), summary.runs.len());
    for run in &summary.runs {
        let py = &bags[&run.bag];
        assert!(py.is_object(), "{} not read by Python", run.bag);
        assert_eq!(
            py["log_equals_stamp"], true,
            "{}: log time != header stamp",
            run.bag
        );
        for (topic, &n) in &run.messages {
            assert_eq!(
                py["messages"][topic].as_u64(),
                Some(n),
                "{} {topic} count",
                run.bag
            );
            let (first, last) = run.stamps_ns[topic];
            assert_eq!(
                py["stamps_ns"][topic][0].as_i64(),
                Some(first),
                "{} {topic} first stamp",
                run.bag
            );
            assert_eq!(
                py["stamps_ns"][topic][1].as_i64(),
                Some(last),
                "{} {topic} last stamp",
                run.bag
            );
        }
        assert_eq!(
            py["messages"].as_object().unwrap().len(),
            run.messages.len()
        );
        for (key, &v) in &run.probe {
            let got = py["probe"][key]
                .as_f64()
                .unwrap_or_else(|| panic!("{}: Python lacks {key}", run.bag));
            assert!(
                (got - v).abs() <= 1e-12 * v.abs().max(1.0),
                "{} {key}: Python {got}, Rust {v}",
                run.bag
            );
        }
        assert_eq!(py["probe"]["png width"], 64);
        assert_eq!(py["probe"]["png height"], 64);
        assert_eq!(
            py["probe"]["wheel names"],
            serde_json::json!(["left_wheel", "right_wheel"])
        );
        assert_eq!(
            py["schemas"]["/spectrometer"],
            "terrabench_msgs/msg/Spectrum"
        );
        assert_eq!(py["schemas"]["/imu/data"], "sensor_msgs/msg/Imu");
    }
}
