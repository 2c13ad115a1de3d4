//! Task files (TOML, `docs/tasks.md`): what a benchmark is (dataset, split file, sensors,
//! window lengths, stride, balancing, alignment and normalization policies) and what runs
//! on it (model presets, epochs, seeds).
//!
//! The **benchmark id** is `sha256(dataset content hash, split hash, task hash)`, where the
//! task hash covers the benchmark-defining part only: windows, sensors and policies. Paths,
//! the task's name and its model list are left out on purpose, so the same benchmark keeps
//! its id when files move, and entries from different task files (a new model, an external
//! classifier) land on the same board when, and only when, they were scored on the same
//! windows of the same data.

mod file;

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use serde::Serialize;
use terrabench_core::hash::{json_hash, sha256_hex};
use terrabench_dataset::splits::SplitFile;
use terrabench_dataset::windows::Balancing;
use terrabench_dataset::{Dataset, Manifest, SensorKind};
use terrabench_leaderboards::results::BenchmarkInfo;

pub use file::{
    default_window, DatasetSection, EntrySpec, ModelRef, ModelSpec, NativeInterval, SplitSection,
    TaskFile, TrainingOnly, WindowsSection, DEFAULT_STRIDE_S, DEFAULT_WINDOW_S, PAPER000_W_SAMPLES,
};

/// A task with its dataset and split opened and checked against each other. The
/// dataset is verified up front ([`Dataset::verify`]: shard sizes and checksums, row-group
/// index, every recording's stamps against the manifest, one recording at a time); its
/// samples are read recording by recording when needed
/// ([`Task::each_recording`]), so no command holds the whole dataset through a task.
pub struct Task {
    /// The task file as parsed.
    pub file: TaskFile,
    /// Absolute path of the task file (`None` for an ad-hoc task from `bench` flags).
    pub path: Option<PathBuf>,
    /// The dataset folder.
    pub root: PathBuf,
    /// The dataset's verified manifest.
    pub manifest: Manifest,
    /// The split.
    pub split: SplitFile,
    /// Where the split file was read from.
    pub split_path: PathBuf,
    /// Sensors of the windows, resolved (the task's list or all of the dataset's).
    pub sensors: Vec<SensorKind>,
    /// What the benchmark is, with its id.
    pub benchmark: BenchmarkInfo,
}

/// The hashed, benchmark-defining part of a task.
#[derive(Serialize)]
struct Defining<'a> {
    windows: &'a WindowsSection,
    sensors: &'a [SensorKind],
}

impl Task {
    /// The files this task reads (task file, dataset folder, split file): what no output
    /// of a command running it may replace, contain or sit inside.
    pub fn inputs(&self) -> Vec<&Path> {
        let mut inputs: Vec<&Path> = vec![&self.root, &self.split_path];
        inputs.extend(self.path.as_deref());
        inputs
    }

    /// Runs `f(recording, index in the manifest)` on each recording the task's dataset
    /// lists (manifest order) for which `wanted(index)` holds, loaded alone
    /// ([`Dataset::each_recording`]: only its row groups, checked against the manifest)
    /// and dropped before the next: memory follows the largest recording, not the
    /// dataset. With `stamps_only`, only its stamps are decoded ([`Dataset::load_stamps`]).
    pub fn each_recording(
        &self,
        wanted: &dyn Fn(usize) -> bool,
        stamps_only: bool,
        mut f: impl FnMut(&Dataset, usize) -> Result<()>,
    ) -> Result<()> {
        Dataset::each_recording(
            &self.root,
            &self.manifest,
            wanted,
            stamps_only,
            |part, r| {
                let part = part.with_context(|| {
                    format!(
                        "loading recording {:?} of dataset {}",
                        self.manifest.recordings[r].id,
                        self.root.display()
                    )
                })?;
                f(part, r)
            },
        )
    }

    /// Reads the task file at `path` and opens its dataset and split.
    pub fn open(path: &Path) -> Result<Task> {
        let file = TaskFile::read(path)?;
        let abs = std::fs::canonicalize(path)
            .with_context(|| format!("resolving task file {}", path.display()))?;
        let base = abs.parent().unwrap_or(Path::new(".")).to_path_buf();
        Task::from_file(file, Some(abs), &base)
    }

    /// Opens the dataset and split of `file`, resolving relative paths against `base`.
    pub fn from_file(file: TaskFile, path: Option<PathBuf>, base: &Path) -> Result<Task> {
        let what = path.as_ref().map_or("ad-hoc task".to_string(), |p| {
            format!("task {}", p.display())
        });
        file.check().with_context(|| what.clone())?;
        let split_path = base.join(&file.split.path);
        if !split_path.exists() {
            let hint = file
                .split
                .make
                .as_ref()
                .map_or(String::new(), |m| format!("; make it with `{m}`"));
            bail!(
                "{what}: split file {} is missing{hint}",
                split_path.display()
            );
        }
        let ds_path = file.dataset.resolve(base, &what)?;
        // Checked as `Dataset::open` checks it (every recording's stamps against the
        // manifest), one recording at a time, before the split is compared with it.
        let manifest = Dataset::verify(&ds_path).with_context(|| what.clone())?;
        let split = SplitFile::read(&split_path).with_context(|| what.clone())?;
        split
            .check_dataset(&manifest, &split_path)
            .with_context(|| what.clone())?;
        let sensors = resolve_sensors(&file, &manifest).with_context(|| what.clone())?;
        let benchmark = benchmark_info(&file, &manifest, &split, &sensors);
        Ok(Task {
            file,
            path,
            root: ds_path,
            manifest,
            split,
            split_path,
            sensors,
            benchmark,
        })
    }
}

/// The task's sensor list, or every sensor of the dataset; each checked to exist.
fn resolve_sensors(file: &TaskFile, manifest: &Manifest) -> Result<Vec<SensorKind>> {
    if file.windows.sensors.is_empty() {
        return Ok(manifest.sensors.iter().map(|s| s.kind).collect());
    }
    for &k in &file.windows.sensors {
        if manifest.sensor(k).is_none() {
            bail!(
                "[windows] sensors names {k}, which dataset {} does not have",
                manifest.name
            );
        }
    }
    Ok(file.windows.sensors.clone())
}

/// What the benchmark is, with its id: `sha256(dataset content hash, split hash, task
/// hash)`.
fn benchmark_info(
    file: &TaskFile,
    m: &Manifest,
    split: &SplitFile,
    sensors: &[SensorKind],
) -> BenchmarkInfo {
    let task_hash = json_hash(&Defining {
        windows: &file.windows,
        sensors,
    });
    let id =
        sha256_hex(format!("{}\n{}\n{}\n", m.content_hash, split.split_hash, task_hash).as_bytes());
    BenchmarkInfo {
        id,
        task: file.name.clone(),
        task_hash,
        dataset: m.name.clone(),
        dataset_version: m.version.clone(),
        dataset_content_hash: m.content_hash.clone(),
        split_hash: split.split_hash.clone(),
        protocol: split.params.protocol.name().to_string(),
        folds: split.folds.len(),
        classes: m.classes.clone(),
        window_s: file.windows.length_s.clone(),
        stride_s: file.windows.stride_s,
        balancing: match file.windows.balancing {
            Balancing::PerClass => "per-class",
            Balancing::None => "none",
        }
        .to_string(),
        adjacency: split.adjacency(),
    }
}
