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

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use terrabench_core::hash::{json_hash, sha256_hex};
use terrabench_dataset::splits::SplitFile;
use terrabench_dataset::windows::Balancing;
use terrabench_dataset::{Dataset, Manifest, SensorKind};
use terrabench_leaderboards::entry_name::EntryName;
use terrabench_leaderboards::results::BenchmarkInfo;
use terrabench_models::presets::{Overrides, Preset};

/// Paper 001's best moving window MW (s): the window length of `bench`'s flag form unless
/// `--window-s` says otherwise.
pub const DEFAULT_WINDOW_S: f64 = 1.7;

/// Paper 001's stride ST (s): the flag form's base stride.
pub const DEFAULT_STRIDE_S: f64 = 0.1;

/// Paper 000's snapshot width W, in samples of the dataset's clock sensor.
pub const PAPER000_W_SAMPLES: f64 = 128.0;

/// Window length and base stride (s) for `preset` when the command line leaves them out
/// (`window_s`, `stride_s` as given): paper 001's MW and ST, or, for paper 000's
/// clustering presets, W samples of the clock (`clock_hz`) without overlap (with heavily
/// overlapping windows an HMM's dwell times no longer mean terrain dwell times).
pub fn default_window(
    preset: Preset,
    clock_hz: f64,
    window_s: Option<f64>,
    stride_s: Option<f64>,
) -> (f64, f64) {
    if preset.is_unsupervised() {
        let w = window_s.unwrap_or(PAPER000_W_SAMPLES / clock_hz);
        (w, stride_s.unwrap_or(w))
    } else {
        (
            window_s.unwrap_or(DEFAULT_WINDOW_S),
            stride_s.unwrap_or(DEFAULT_STRIDE_S),
        )
    }
}

/// Declares a `[windows]` policy that has one accepted word: a unit type serialized as
/// that word (what the task hash covers, so benchmark ids do not depend on whether a file
/// spells it out) whose deserializer refuses any other value, naming the key and, for a
/// known leaky value, why.
macro_rules! only_policy {
    ($(#[$doc:meta])* $t:ident, $key:literal = $word:literal, $($bad:literal => $why:literal),*) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
        pub struct $t;

        impl Serialize for $t {
            fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.serialize_str($word)
            }
        }

        impl<'de> Deserialize<'de> for $t {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let word = String::deserialize(d)?;
                if word == $word {
                    return Ok($t);
                }
                let why = match word.as_str() {
                    $($bad => $why,)*
                    _ => "is not a policy",
                };
                Err(serde::de::Error::custom(format!(
                    "[windows] {} = {word:?} {why}: only {:?} is accepted",
                    $key, $word
                )))
            }
        }
    };
}

only_policy!(
    /// `alignment`: how each sensor's samples are assigned to a window. One policy exists,
    /// `"native-interval"`: every sample with `start ≤ t < end` of each sensor, at its
    /// native rate (no resampling; models that need one clock declare their own policy,
    /// e.g. the LSTM's decimation to the wheel clock).
    NativeInterval, "alignment" = "native-interval",
);

only_policy!(
    /// `normalization`: where normalization statistics come from. One policy exists,
    /// `"training-only"`: each model fits them on its fold's training rows (the runner
    /// checks the rows handed to `fit`); `"global"`, statistics over every window, is
    /// refused when the file is read.
    TrainingOnly, "normalization" = "training-only",
    "global" => "uses statistics of test windows (it leaks)"
);

/// `[dataset]`: a dataset folder (`path`, with the command that `make`s it), or a
/// dataset of the catalogue by name (`catalogue = "vulpi"`), found in the cache or fetched
/// (`terrabench fetch NAME`). Exactly one of `path` and `catalogue` is given.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawDatasetSection", into = "RawDatasetSection")]
pub enum DatasetSection {
    /// A dataset folder.
    Path {
        /// Dataset folder, relative to the task file.
        path: PathBuf,
        /// Command that makes the dataset, shown when it is absent.
        make: Option<String>,
    },
    /// A catalogue dataset.
    Catalogue {
        /// Its catalogue name.
        name: String,
    },
}

/// `[dataset]` as written.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDatasetSection {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    path: Option<PathBuf>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    catalogue: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    make: Option<String>,
}

impl TryFrom<RawDatasetSection> for DatasetSection {
    type Error = String;

    fn try_from(raw: RawDatasetSection) -> std::result::Result<Self, String> {
        match (raw.path, raw.catalogue, raw.make) {
            (Some(path), None, make) => Ok(DatasetSection::Path { path, make }),
            (None, Some(name), None) => Ok(DatasetSection::Catalogue { name }),
            (None, Some(_), Some(_)) => Err(
                "`make` goes with `path`: a catalogue dataset is made by `terrabench fetch`".into(),
            ),
            (Some(_), Some(_), _) => Err("give either `path` or `catalogue`, not both".into()),
            (None, None, _) => Err(
                "give `path` (a dataset folder) or `catalogue` (a dataset name, \
                                   `terrabench datasets` lists them)"
                    .into(),
            ),
        }
    }
}

impl From<DatasetSection> for RawDatasetSection {
    fn from(d: DatasetSection) -> Self {
        match d {
            DatasetSection::Path { path, make } => RawDatasetSection {
                path: Some(path),
                catalogue: None,
                make,
            },
            DatasetSection::Catalogue { name } => RawDatasetSection {
                path: None,
                catalogue: Some(name),
                make: None,
            },
        }
    }
}

impl DatasetSection {
    /// The dataset folder: `path` resolved against `base`, or the catalogue dataset in
    /// the cache (fetched first when it is not there, saying so on stderr).
    fn resolve(&self, base: &Path, what: &str) -> Result<PathBuf> {
        match self {
            DatasetSection::Path { path, make } => {
                let dir = base.join(path);
                if !dir.join("dataset.json").exists() {
                    let hint = make
                        .as_ref()
                        .map_or(String::new(), |m| format!("; make it with `{m}`"));
                    bail!("{what}: dataset {} is missing{hint}", dir.display());
                }
                Ok(dir)
            }
            DatasetSection::Catalogue { name } => crate::catalogue::resolve(name)
                .with_context(|| format!("{what}: catalogue dataset {name}")),
        }
    }
}

/// `[split]`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SplitSection {
    /// Split file, relative to the task file.
    pub path: PathBuf,
    /// Command that makes the split file, shown when it is absent.
    #[serde(default)]
    pub make: Option<String>,
}

/// `[windows]`: the benchmark-defining part (hashed into the benchmark id).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindowsSection {
    /// Window lengths MW (s); one entry per model and length.
    pub length_s: Vec<f64>,
    /// Base stride ST (s).
    pub stride_s: f64,
    /// Stride policy.
    #[serde(default = "default_balancing")]
    pub balancing: Balancing,
    /// Sensors every window must carry (at ≥ 90 % of their nominal samples) and models
    /// may read; default: every sensor of the dataset.
    #[serde(default)]
    pub sensors: Vec<SensorKind>,
    /// Sample-to-window policy (the one there is).
    #[serde(default)]
    pub alignment: NativeInterval,
    /// Normalization policy (the one accepted).
    #[serde(default)]
    pub normalization: TrainingOnly,
}

fn default_balancing() -> Balancing {
    Balancing::PerClass
}

/// The model of a `[[models]]` entry: a preset, or, in programmatic runs only
/// ([`crate::runner::ModelSource::custom`]), a model of one's own known by its name. A task
/// file must name presets ([`TaskFile::read`] refuses anything else); a run directory's
/// recorded task may name its custom model.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(into = "String", from = "String")]
pub enum ModelRef {
    /// A preset of the suite.
    Preset(Preset),
    /// A model of one's own.
    Custom(String),
}

impl ModelRef {
    /// The name results and boards show.
    pub fn name(&self) -> &str {
        match self {
            ModelRef::Preset(p) => p.name(),
            ModelRef::Custom(n) => n,
        }
    }

    /// The preset, when it is one.
    pub fn preset(&self) -> Option<Preset> {
        match self {
            ModelRef::Preset(p) => Some(*p),
            ModelRef::Custom(_) => None,
        }
    }

    /// The preset, or the unknown-preset error listing the valid names.
    pub fn require_preset(&self) -> Result<Preset> {
        match self {
            ModelRef::Preset(p) => Ok(*p),
            ModelRef::Custom(n) => Ok(n.parse::<Preset>()?),
        }
    }
}

impl From<Preset> for ModelRef {
    fn from(p: Preset) -> ModelRef {
        ModelRef::Preset(p)
    }
}

impl From<String> for ModelRef {
    fn from(s: String) -> ModelRef {
        s.parse().map_or(ModelRef::Custom(s), ModelRef::Preset)
    }
}

impl From<ModelRef> for String {
    fn from(m: ModelRef) -> String {
        m.name().to_string()
    }
}

impl std::fmt::Display for ModelRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One `[[models]]` entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSpec {
    /// Model preset (`terrabench bench --help` lists them).
    pub preset: ModelRef,
    /// Entry name [default: the preset].
    #[serde(default)]
    pub name: Option<String>,
    /// Neural presets: maximum epochs instead of the preset's.
    #[serde(default)]
    pub max_epochs: Option<usize>,
    /// Neural presets: initial learning rate instead of the preset's.
    #[serde(default)]
    pub learning_rate: Option<f64>,
    /// Neural presets: training seeds, one entry each [default: the preset's seed].
    #[serde(default)]
    pub seeds: Vec<u64>,
}

/// A parsed task file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskFile {
    /// Task name (board title).
    pub name: String,
    /// One-line description.
    #[serde(default)]
    pub description: String,
    /// The dataset.
    pub dataset: DatasetSection,
    /// The split file.
    pub split: SplitSection,
    /// Windows and policies.
    pub windows: WindowsSection,
    /// What runs.
    #[serde(default)]
    pub models: Vec<ModelSpec>,
}

/// One (model, seed, window length) of a task: an entry of its results.
#[derive(Debug, Clone, PartialEq)]
pub struct EntrySpec {
    /// Unique entry name.
    pub name: String,
    /// The model.
    pub preset: ModelRef,
    /// Index into [`TaskFile::windows`]`.length_s`.
    pub window: usize,
    /// Window length (s).
    pub window_s: f64,
    /// Training overrides.
    pub overrides: Overrides,
}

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

impl TaskFile {
    /// Reads and parses `path`.
    pub fn read(path: &Path) -> Result<TaskFile> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("reading task file {}", path.display()))?;
        let file: TaskFile =
            toml::from_str(&text).with_context(|| format!("task file {}", path.display()))?;
        file.check()
            .with_context(|| format!("task file {}", path.display()))?;
        for m in &file.models {
            m.preset
                .require_preset()
                .with_context(|| format!("task file {}: [[models]] preset", path.display()))?;
        }
        Ok(file)
    }

    /// Checks the window parameters and the entry names (unique, usable as file names).
    pub fn check(&self) -> Result<()> {
        let w = &self.windows;
        if w.length_s.is_empty() {
            bail!("[windows] length_s is empty");
        }
        for &l in &w.length_s {
            if !(l.is_finite() && l > 0.0) {
                bail!("[windows] length_s has {l}: window lengths must be positive");
            }
        }
        if !(w.stride_s.is_finite() && w.stride_s > 0.0) {
            bail!("[windows] stride_s is {}: it must be positive", w.stride_s);
        }
        let names: Vec<String> = self.entries().into_iter().map(|e| e.name).collect();
        for (i, n) in names.iter().enumerate() {
            EntryName::check("[[models]] entry name", n)?;
            if names[..i].contains(n) {
                bail!("[[models]] entry name {n:?} appears twice: give one a `name`");
            }
        }
        Ok(())
    }

    /// Every entry of the run matrix: models × seeds × window lengths, in file order.
    pub fn entries(&self) -> Vec<EntrySpec> {
        let multi_window = self.windows.length_s.len() > 1;
        let mut out = Vec::new();
        for m in &self.models {
            let base = m
                .name
                .clone()
                .unwrap_or_else(|| m.preset.name().to_string());
            let seeds: Vec<Option<u64>> = if m.seeds.is_empty() {
                vec![None]
            } else {
                m.seeds.iter().map(|&s| Some(s)).collect()
            };
            for seed in &seeds {
                for (wi, &w) in self.windows.length_s.iter().enumerate() {
                    let name = EntryName {
                        base: base.clone(),
                        seed: seed.filter(|_| seeds.len() > 1),
                        window_s: multi_window.then_some(w),
                    };
                    out.push(EntrySpec {
                        name: name.to_string(),
                        preset: m.preset.clone(),
                        window: wi,
                        window_s: w,
                        overrides: Overrides {
                            max_epochs: m.max_epochs,
                            seed: *seed,
                            learning_rate: m.learning_rate,
                        },
                    });
                }
            }
        }
        out
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    fn windows(extra: &str) -> Result<WindowsSection, toml::de::Error> {
        toml::from_str(&format!("length_s = [1.7]\nstride_s = 0.1\n{extra}"))
    }

    #[test]
    fn policies_are_hashed_as_their_one_word_whether_written_or_not() {
        let spelled = windows("alignment = \"native-interval\"\nnormalization = \"training-only\"");
        let spelled = spelled.unwrap();
        assert_eq!(spelled, windows("").unwrap());
        let json = serde_json::to_string(&spelled).unwrap();
        assert!(
            json.ends_with(r#""alignment":"native-interval","normalization":"training-only"}"#),
            "{json}"
        );
        assert_eq!(
            serde_json::from_str::<WindowsSection>(&json).unwrap(),
            spelled
        );
    }

    #[test]
    fn other_policies_are_refused_naming_the_key() {
        let e = windows("normalization = \"global\"")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("normalization = \"global\"")
                && e.contains("test windows")
                && e.contains("\"training-only\""),
            "{e}"
        );
        let e = windows("alignment = \"resampled\"")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("alignment = \"resampled\"") && e.contains("\"native-interval\""),
            "{e}"
        );
    }
}
