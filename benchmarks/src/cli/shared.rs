//! Arguments several subcommands share, declared once and flattened into each
//! (`#[command(flatten)]`): `--force` ([`Force`]), `--json` ([`Json`]), the task a board
//! command reads ([`BoardTask`]) and the window length of a task with several
//! ([`WindowChoice`]). Where the help must say something of its own (what `--force`
//! replaces, what `--json` prints), a marker type names it: `Force<replaces::RunDir>`,
//! `Json<prints::Results>`.

use std::marker::PhantomData;
use std::path::PathBuf;

use crate::task::Task;

/// An output that `--force` may replace, named for `--force`'s help.
pub trait Replaces {
    /// The help of `--force` in a command that writes this output.
    const HELP: &'static str;
}

/// What `--json` prints instead of text, named for its help.
pub trait Prints {
    /// The help of `--json` in a command that prints this.
    const HELP: &'static str;
}

/// `--force`: replace an existing output of kind `K`. Only an output of the same kind that
/// terrabench wrote is ever replaced, never an input (`terrabench_core::output`).
#[derive(Debug, clap::Args)]
pub struct Force<K: Replaces> {
    #[arg(long = "force", help = K::HELP)]
    force: bool,
    #[arg(skip)]
    kind: PhantomData<K>,
}

impl<K: Replaces> Force<K> {
    /// Whether `--force` was given.
    pub fn is_set(&self) -> bool {
        self.force
    }
}

/// `--json`: print `R` as JSON on stdout instead of the text report.
#[derive(Debug, clap::Args)]
pub struct Json<R: Prints> {
    #[arg(long = "json", help = R::HELP)]
    json: bool,
    #[arg(skip)]
    report: PhantomData<R>,
}

impl<R: Prints> Json<R> {
    /// Whether `--json` was given.
    pub fn is_set(&self) -> bool {
        self.json
    }
}

/// Declares uninhabited marker types, each implementing `$trait` with its help line
/// (without a final period, as clap shows doc comments).
macro_rules! markers {
    ($trait:ident: $($(#[$doc:meta])* $name:ident => $help:expr;)+) => {
        $(
            $(#[$doc])*
            #[derive(Debug)]
            pub enum $name {}

            impl super::$trait for $name {
                const HELP: &'static str = $help;
            }
        )+
    };
}

/// The outputs `--force` replaces.
pub mod replaces {
    markers! { Replaces:
        /// A dataset folder (`convert`).
        Dataset => "Replace an existing dataset (only a terrabench dataset, never the source; \
                    the old one is removed once the new one is complete)";
        /// A fetched dataset (`fetch`).
        Fetched => "Replace an existing --out dataset (only a terrabench dataset), or convert the \
                    cached files again into the cache's dataset";
        /// A folder of synthetic recordings or scenes (`synth`).
        Recordings => "Replace an existing folder of synthetic recordings (only one `synth` wrote)";
        /// A split file (`split`).
        SplitFile => "Replace an existing split file (only a terrabench split file, never an input)";
        /// A run directory (`merge`, `score`).
        RunDir => "Replace an existing RUN_DIR (only a run directory terrabench wrote, never an \
                   input)";
        /// A run directory and the checkpoints folder of `--save-models` (`bench`).
        BenchRun => "Replace an existing RUN_DIR and --save-models DIR (only a run directory or \
                     checkpoints folder terrabench wrote, never an input)";
        /// An export folder (`export`).
        Export => "Replace an existing export folder (only a terrabench export, never an input)";
        /// A leaderboard folder (`leaderboard init`).
        Board => "Replace an existing board (only a terrabench board) with an empty one";
        /// An earlier Slurm submission and the run its merge job writes (`slurm submit`).
        SlurmRun => "Replace an earlier submission's scripts and shards in `OUT.slurm/` (refused \
                     while its jobs are still queued: `scancel` them first), and let the merge \
                     job replace an existing run directory OUT (only a terrabench run)";
    }
}

/// The reports `--json` prints.
pub mod prints {
    markers! { Prints:
        /// `convert`'s summary.
        ConvertSummary => "Print a JSON summary (recordings, shards, content hash, throughput) \
                           on stdout";
        /// The catalogue (`datasets`).
        Catalogue => "Print the catalogue as JSON (every entry, its size, whether it is cached)";
        /// `fetch`'s summary.
        FetchSummary => "Print a JSON summary (dataset folder, content hash, bytes transferred) on \
                         stdout";
        /// `inspect`'s summary of a dataset.
        InspectSummary => "Print the summary as JSON instead of text";
        /// `split`'s summary.
        SplitSummary => "Print a JSON summary (including partitions_per_class) on stdout";
        /// `synth`'s summary.
        SynthSummary => "Print a JSON summary on stdout";
        /// `results.json` of a run (`bench`).
        BenchResults => "Print results.json (both forms; the pooled accuracy of entry k is \
                         `.entries[k].scores.pooled.accuracy`, a fraction)";
        /// `results.json` of scored external predictions (`score`).
        ScoreResults => "Print results.json";
        /// The audit report (`audit`).
        AuditReport => "Print the report as JSON";
        /// `task.json` of an export and its size and time (`export`).
        ExportSummary => "Print task.json and the export's size and time as JSON";
        /// The state of a Slurm submission (`slurm status`, `slurm resubmit`).
        SlurmReport => "Print a JSON report on stdout";
        /// Every scene's figures (`scenes`).
        ScenesResults => "Print the results as JSON instead of a table";
    }
}

/// `--task` and `--keys` of the board commands that check a board against its task
/// (`submit`, `reproduce`, `verify`, `rescore`, `render`): another copy of the task file
/// the board is bound to, and the folder of the public keys whose signatures count.
#[derive(Debug, clap::Args)]
pub struct BoardTask {
    /// Task file the truth is derived from [default: the board's]; must give the board's
    /// benchmark.
    #[arg(long)]
    pub task: Option<PathBuf>,
    /// Folder of the maintainers' public keys (`*.pub`, minisign's format): a level above
    /// re-scored counts only with a reproduction signed by one of them [default: `keys`
    /// beside the board folder, as leaderboards/keys/ is for the published boards].
    #[arg(long, value_name = "DIR")]
    pub keys: Option<PathBuf>,
}

/// `--window-s` of the commands that take one window length of a task (`export`,
/// `score`).
#[derive(Debug, clap::Args)]
pub struct WindowChoice {
    /// Which of the task's window lengths (s), for tasks with several [default: the task's
    /// only one].
    #[arg(long)]
    pub window_s: Option<f64>,
}

impl WindowChoice {
    /// Index of the chosen window length among the task's; without `--window-s`, the only
    /// one (a task with several needs it).
    pub fn index(&self, task: &Task) -> anyhow::Result<usize> {
        let lengths = &task.file.windows.length_s;
        match self.window_s {
            None if lengths.len() == 1 => Ok(0),
            None => anyhow::bail!(
                "the task has several window lengths {lengths:?}: choose one with --window-s"
            ),
            Some(w) => lengths
                .iter()
                .position(|&l| (l - w).abs() < 1e-9)
                .ok_or_else(|| {
                    anyhow::anyhow!(
                        "--window-s {w} is not one of the task's window lengths {lengths:?}"
                    )
                }),
        }
    }
}
