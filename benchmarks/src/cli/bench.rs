//! `bench`'s arguments and the rules between them.
//!
//! `bench` has two forms, told apart by its first argument: a task file (`*.toml`: the
//! task says what runs; `--out` is required) or a dataset folder (the flag form: `--split`
//! and `--model` say what runs). The rules that hold in both forms are declared on the
//! flags: `--split` and `--model` need each other, `--shard` and `--resume` need `--out`,
//! `--resume` never goes with `--force`, `--orderings` needs `--model` and writes no run
//! (no `--out`, `--shard`, `--save-models`, `--resume`), `--ordering-seed` needs
//! `--orderings`. The rules that depend on a value (the first argument's form, the
//! preset) are checked by `commands::bench`.

use std::path::PathBuf;

use clap::builder::PossibleValue;
use clap::error::{ContextKind, ContextValue, ErrorKind};
use clap::ValueEnum;
use terrabench_dataset::windows::Balancing;
use terrabench_models::presets::Preset;

use super::shared::{prints, replaces, Force, Json};

/// The tip a refused combination of `bench` flags gets.
const FORMS_TIP: &str = "bench has two forms: `bench TASK.toml --out RUN_DIR [--shard I/N] \
                         [--resume]` and `bench DATASET --split SPLIT --model PRESET [--out \
                         RUN_DIR]`; --orderings is for fmm-/hmm-paper000 in the flag form, \
                         without --out";

/// Arguments of `bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// A task file (`*.toml`, docs/tasks.md), or a dataset folder (flag form: then
    /// --split and --model say what runs, as an ad-hoc task).
    #[arg(value_name = "TASK|DATASET")]
    pub dataset: PathBuf,
    /// Flag form: split file (made by `split` for this dataset).
    #[arg(long, requires = "model")]
    pub split: Option<PathBuf>,
    /// Flag form: model preset (listed below with what each is; `--help` shows the list).
    #[arg(long, value_name = "PRESET", requires = "split")]
    pub model: Option<PresetArg>,
    /// Run directory to write: per-window predictions (Parquet), results.json
    /// (docs/results-format.md) and the per-fold units. Required with a task file.
    #[arg(long, value_name = "RUN_DIR")]
    pub out: Option<PathBuf>,
    /// Run only shard I of N of the run matrix (entries × folds); join the shards'
    /// RUN_DIRs with `terrabench merge`. Needs --out.
    #[arg(long, value_name = "I/N", value_parser = parse_shard, requires = "out")]
    pub shard: Option<(usize, usize)>,
    /// `--force`: replace an existing run directory (and checkpoints folder).
    #[command(flatten)]
    pub force: Force<replaces::BenchRun>,
    /// Continue a run killed halfway (or finished) in --out: units whose files verify
    /// (hash, same task, same code version) are kept, the rest run; --out is required
    /// (not with --force).
    #[arg(long, requires = "out", conflicts_with = "force")]
    pub resume: bool,
    /// Neural presets: replace the preset's maximum number of epochs.
    #[arg(long)]
    pub max_epochs: Option<usize>,
    /// Neural presets and minirocket: replace the preset's seed (training; MiniRocket's draws).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Neural presets: replace the preset's initial learning rate.
    #[arg(long)]
    pub learning_rate: Option<f64>,
    /// Also write each fold's fitted model to DIR/<entry>/fold-<k>.json, with an index in
    /// DIR/checkpoints.json (neural models: burnpack weights inside; reload with
    /// `terrabench_models::load_model`).
    #[arg(long, value_name = "DIR")]
    pub save_models: Option<PathBuf>,
    /// Flag form: window length MW in seconds [default: 1.7 (paper 001); for
    /// fmm-/hmm-paper000, W = 128 samples of the highest-rate sensor].
    #[arg(long)]
    pub window_s: Option<f64>,
    /// Flag form: base stride ST in seconds [default: 0.1; for fmm-/hmm-paper000, the
    /// window length, i.e. non-overlapping snapshots].
    #[arg(long)]
    pub stride_s: Option<f64>,
    /// Flag form: stride policy, `per-class` (paper 001: every class yields about as many
    /// windows) or `none` [default: per-class].
    #[arg(long, value_enum)]
    pub balancing: Option<BalancingArg>,
    /// Windows timed one by one for the latency figures (features + classification,
    /// batch 1, single thread).
    #[arg(long, default_value_t = 500)]
    pub latency_windows: usize,
    /// fmm-/hmm-paper000 only: also fit and score the clustering on N seeded random
    /// orderings of the recordings (each recording's windows kept in time order), and
    /// report mean ± sd with each ordering's number of class changes. Use it to see how
    /// much of a figure is the file order (the sorted order has few class changes).
    #[arg(
        long,
        value_name = "N",
        default_value_t = 0,
        requires = "model",
        conflicts_with_all = ["out", "shard", "save_models", "resume"]
    )]
    pub orderings: usize,
    /// Seed of the --orderings permutations (ordering i is stream ["ordering", i] of it).
    #[arg(long, value_name = "S", default_value_t = 21, requires = "orderings")]
    pub ordering_seed: u64,
    /// `--json`: results.json.
    #[command(flatten)]
    pub json: Json<prints::BenchResults>,
}

impl BenchArgs {
    /// The flags that only the flag form takes, by name, that were given: a task file
    /// refuses them (its `[split]`, `[windows]` and `[[models]]` say what runs).
    pub fn flag_form_flags(&self) -> Vec<&'static str> {
        [
            ("--split", self.split.is_some()),
            ("--model", self.model.is_some()),
            ("--window-s", self.window_s.is_some()),
            ("--stride-s", self.stride_s.is_some()),
            ("--balancing", self.balancing.is_some()),
        ]
        .into_iter()
        .filter_map(|(name, given)| given.then_some(name))
        .collect()
    }
}

/// Adds the two forms of `bench` as a tip to a parse error of `bench`'s flag rules (a
/// conflict or a missing flag); other errors are returned as they are.
pub(super) fn with_forms_tip(mut err: clap::Error) -> clap::Error {
    let rule = matches!(
        err.kind(),
        ErrorKind::ArgumentConflict | ErrorKind::MissingRequiredArgument
    );
    let in_bench = matches!(
        err.get(ContextKind::Usage),
        Some(ContextValue::StyledStr(usage)) if usage.to_string().contains("terrabench bench ")
    );
    if rule && in_bench {
        err.insert(
            ContextKind::Suggested,
            ContextValue::StyledStrs(vec![FORMS_TIP.into()]),
        );
    }
    err
}

/// Parses `I/N` with `I < N`.
fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let (i, n) = s
        .split_once('/')
        .ok_or_else(|| format!("{s:?}: expected I/N, e.g. 0/2"))?;
    let i: usize = i
        .trim()
        .parse()
        .map_err(|_| format!("{s:?}: I is not a number"))?;
    let n: usize = n
        .trim()
        .parse()
        .map_err(|_| format!("{s:?}: N is not a number"))?;
    if n == 0 || i >= n {
        return Err(format!("{s:?}: need 0 <= I < N"));
    }
    Ok((i, n))
}

/// Stride policies on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BalancingArg {
    /// Per-class strides (paper 001).
    PerClass,
    /// One stride for all classes.
    None,
}

impl From<BalancingArg> for Balancing {
    fn from(arg: BalancingArg) -> Balancing {
        match arg {
            BalancingArg::PerClass => Balancing::PerClass,
            BalancingArg::None => Balancing::None,
        }
    }
}

/// A model preset on the command line: the values and their help come from
/// [`Preset::ALL`], so `--help` lists exactly the presets that exist.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PresetArg(pub Preset);

impl ValueEnum for PresetArg {
    fn value_variants<'a>() -> &'a [Self] {
        const ALL: [PresetArg; Preset::ALL.len()] = {
            let mut all = [PresetArg(Preset::ALL[0]); Preset::ALL.len()];
            let mut i = 0;
            while i < all.len() {
                all[i] = PresetArg(Preset::ALL[i]);
                i += 1;
            }
            all
        };
        &ALL
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(self.0.name()).help(self.0.description()))
    }
}
