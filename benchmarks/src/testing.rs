//! Test fixtures of the crate's unit tests: the synthetic `tiny` preset converted into a
//! dataset, split and opened as a task, all on disk.

use std::path::Path;

use terrabench_core::NoProgress;
use terrabench_dataset::importers::{import_mcap, BagOptions, Labels};
use terrabench_dataset::splits::{make_split, Protocol, SplitParams};
use terrabench_dataset::synth::{generate, SynthPreset};
use terrabench_dataset::write_dataset;

use crate::task::Task;

/// `tiny` (seed 3) in `dir/bags`, converted into `dir/ds`, split into 2 folds of 2 s
/// partitions (`dir/split.json`), and the task of windows of `window_s` at `stride_s`
/// with `models` (`[[models]]` tables) written to `dir/task.toml` and opened.
pub fn tiny_task(dir: &Path, window_s: f64, stride_s: f64, models: &str) -> Task {
    let bags = dir.join("bags");
    generate(&bags, SynthPreset::Tiny, 3, false, &NoProgress).unwrap();
    let opts = BagOptions {
        name: "ds".into(),
        version: "1.0.0".into(),
        topics: None,
        labels: Labels::Csv(bags.join("labels.csv")),
    };
    let imported = import_mcap(&bags, &opts.into(), &NoProgress).unwrap();
    let ds = dir.join("ds");
    let manifest = write_dataset(&ds, false, imported.manifest, &imported.tables).unwrap();
    let params = SplitParams {
        protocol: Protocol::Partition { partition_s: 2.0 },
        folds: 2,
        seed: 21,
        validation_fraction: 0.1,
    };
    make_split(&manifest, &params, &[])
        .unwrap()
        .write(&dir.join("split.json"))
        .unwrap();
    let task = dir.join("task.toml");
    std::fs::write(
        &task,
        format!(
            "name = \"tiny\"\n[dataset]\npath = \"ds\"\n[split]\npath = \"split.json\"\n\
             [windows]\nlength_s = [{window_s}]\nstride_s = {stride_s}\n{models}"
        ),
    )
    .unwrap();
    Task::open(&task).unwrap()
}
