//! The task file's format (TOML, `docs/tasks.md`): its sections, the models it runs and
//! the run matrix of entries they make, checked when the file is read.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use terrabench_dataset::windows::Balancing;
use terrabench_dataset::SensorKind;
use terrabench_leaderboards::entry_name::EntryName;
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
    pub(super) fn resolve(&self, base: &Path, what: &str) -> Result<PathBuf> {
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
