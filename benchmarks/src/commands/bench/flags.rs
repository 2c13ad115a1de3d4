//! The flag form's ad-hoc task: `bench DATASET --split SPLIT --model PRESET` is the task
//! of that one preset on that dataset and split, with the window defaults of
//! [`crate::task::default_window`] and every sensor of the dataset.

use std::path::Path;

use anyhow::{Context, Result};
use terrabench_dataset::Manifest;
use terrabench_models::presets::Preset;

use crate::cli::{BalancingArg, BenchArgs};
use crate::task::{
    default_window, DatasetSection, ModelSpec, NativeInterval, SplitSection, Task, TaskFile,
    TrainingOnly, WindowsSection,
};

/// The task the flags describe, opened (dataset and split checked against each other).
pub(super) fn ad_hoc_task(args: &BenchArgs, split: &Path, preset: Preset) -> Result<Task> {
    let abs = |p: &Path| {
        std::fs::canonicalize(p).with_context(|| format!("{} does not exist", p.display()))
    };
    let dataset = abs(&args.dataset)?;
    let clock_hz = Manifest::read(&dataset)?
        .clock_sensor()
        .map_or(1.0, |s| s.nominal_rate_hz);
    let (window_s, stride_s) = default_window(preset, clock_hz, args.window_s, args.stride_s);
    let file = TaskFile {
        name: format!("{preset} on {}", args.dataset.display()),
        description: "ad-hoc task from `terrabench bench` flags".into(),
        dataset: DatasetSection::Path {
            path: dataset,
            make: None,
        },
        split: SplitSection {
            path: abs(split)?,
            make: None,
        },
        windows: WindowsSection {
            length_s: vec![window_s],
            stride_s,
            balancing: args.balancing.unwrap_or(BalancingArg::PerClass).into(),
            sensors: Vec::new(),
            alignment: NativeInterval,
            normalization: TrainingOnly,
        },
        models: vec![ModelSpec {
            preset: preset.into(),
            name: None,
            max_epochs: None,
            learning_rate: None,
            seeds: Vec::new(),
        }],
    };
    Task::from_file(file, None, Path::new("."))
}
