//! Command-line interface of `terrabench`: the clap types, one module per family of
//! subcommands, and the arguments they share ([`shared`]). Their doc comments are the
//! user's `--help`, so each flag says what it does and when to use it. Which flags go
//! together is declared on the flags (`requires`, `conflicts_with`), so clap refuses a
//! wrong combination before anything runs ([`Cli::parse_args`] adds a tip to the refusals
//! of `bench`'s two forms).

use clap::{Parser, Subcommand};

mod bench;
mod catalogue;
mod convert;
mod dataset;
mod leaderboard;
mod runs;
pub mod shared;
mod slurm;
mod synthetic;

pub use bench::{BalancingArg, BenchArgs, PresetArg};
pub use catalogue::{DatasetsArgs, FetchArgs};
pub use convert::{ConvertArgs, SourceFormat};
pub use dataset::{InspectArgs, ProtocolArg, SplitArgs};
pub use leaderboard::{
    BaselineArgs, DocTablesArgs, InitArgs, KeygenArgs, LeaderboardAction, LeaderboardArgs,
    RenderArgs, ReproduceArgs, SubmitArgs, VerifyArgs,
};
pub use runs::{AuditArgs, ExportArgs, FeaturesArg, MergeArgs, ScoreArgs};
pub use shared::{BoardTask, Force, Json, WindowChoice};
pub use slurm::{SlurmAction, SlurmArgs, SlurmStatusArgs, SlurmSubmitArgs};
pub use synthetic::{DemoArgs, ScenesArgs, SynthArgs};

/// Examples shown after the subcommand list of `terrabench --help`, one command a line.
const EXAMPLES: &str = "\
Examples (the Vulpi data of paper 001; `terrabench demo` needs no data at all):
  terrabench datasets
  terrabench fetch vulpi --out out/vulpi
  terrabench inspect out/vulpi
  terrabench split out/vulpi --protocol partition --out out/vulpi-partition.json
  terrabench bench out/vulpi --split out/vulpi-partition.json --model svm-paper001
  terrabench bench benchmarks/tasks/vulpi-partition.toml --out out/runs/vulpi-partition";

/// terrabench: terrain-classification datasets and benchmarks for mobile robots.
///
/// Typical flow: `convert` robot recordings into a dataset folder, `inspect` it, `split`
/// it into fixed, leak-free folds that every benchmark uses, `bench` models on them and
/// `leaderboard submit` the run to a board that re-scores it.
#[derive(Debug, Parser)]
#[command(
    name = "terrabench",
    version,
    about,
    long_about,
    max_term_width = 100,
    after_help = EXAMPLES
)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
    /// Memory budget for the command (e.g. 512M, 2G; powers of 1024). Commands keep their
    /// peak resident memory within it by doing less at once (fewer bags decoded together,
    /// a smaller SVM kernel cache), never by computing anything differently, and stop
    /// before they start when what they must hold (a feature matrix, a bag being decoded)
    /// cannot fit. Recorded in results.json's timing. Unset: no limit.
    #[arg(
        long,
        global = true,
        env = "TERRABENCH_MAX_MEMORY",
        value_name = "SIZE",
        value_parser = terrabench_core::budget::parse_size
    )]
    pub max_memory: Option<u64>,
}

impl Cli {
    /// Parses `args` (the program name first), as `try_parse_from` does; a combination of
    /// `bench` flags that its rules refuse gets a tip naming the two forms of `bench`.
    pub fn parse_args<I, T>(args: I) -> Result<Cli, clap::Error>
    where
        I: IntoIterator<Item = T>,
        T: Into<std::ffi::OsString> + Clone,
    {
        Cli::try_parse_from(args).map_err(bench::with_forms_tip)
    }
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// List the catalogue: the public datasets `fetch` downloads by name, what each is,
    /// its size and licence, and whether it is in the cache.
    Datasets(DatasetsArgs),
    /// Download a catalogue dataset (resumable, parallel, every file's size and checksums
    /// verified) into the cache (TERRABENCH_HOME, default the XDG cache), convert it with
    /// the catalogue's options and record where it came from in dataset.json.
    Fetch(FetchArgs),
    /// Convert recordings (a source folder) into a dataset folder: dataset.json plus one
    /// Parquet shard per sensor at its native rate. The folder appears only when the whole
    /// conversion succeeded.
    Convert(ConvertArgs),
    /// Show what a dataset holds: classes, recordings, sensor rates and channels, samples,
    /// duration per class, and gaps in the data.
    Inspect(InspectArgs),
    /// Write a split file: for each fold, which segments are train, validation and test.
    /// Benchmarks read their folds from this file, never from code.
    Split(SplitArgs),
    /// Run one model preset over every fold of a split file: windows, features, fit,
    /// predict; prints pooled and per-fold accuracy, per-class precision / recall / F1,
    /// timings and per-window latency.
    Bench(BenchArgs),
    /// Check a task for leakage: test windows sharing raw samples with training or
    /// validation windows, non-training-only normalization, recordings on two sides of a
    /// grouped fold. `bench TASK` runs it first and refuses to score a failing task.
    Audit(AuditArgs),
    /// Export a task's windows (every fold's train / validation / test, raw samples or
    /// features, as Parquet, plus task.json) for classifiers trained outside terrabench.
    Export(ExportArgs),
    /// Score predictions made outside terrabench (Parquet or CSV keyed by window id)
    /// exactly as a built-in model's: writes a run directory `leaderboard submit` accepts.
    Score(ScoreArgs),
    /// Join the shard run directories of one task into one run and score it.
    Merge(MergeArgs),
    /// Run a task's shards as a Slurm array job and merge them in a dependent job:
    /// submit, follow (which shards are done, running, failed), resubmit what failed.
    Slurm(SlurmArgs),
    /// Verified leaderboards bound to a task: init, submit a run (re-scored), reproduce
    /// entries, verify, render; and the board tables of the docs (doc-tables).
    Leaderboard(LeaderboardArgs),
    /// The whole pipeline on synthetic data: synthesize the default recordings, convert,
    /// split, audit, benchmark every model, render the board, print where it is.
    Demo(DemoArgs),
    /// Generate physics-based synthetic multimodal recordings (IMU, wheels, odometry,
    /// spectra, macro images) as ROS 2 bags plus labels.csv: data for the whole pipeline
    /// with no download. Deterministic by seed.
    Synth(SynthArgs),
    /// Paper 002 on synthetic scenes (`synth --preset scenes`): colour clustering (SLIC,
    /// DBSCAN, unique renumbering) in J'a'b' and in L*a*b*, traversal costs from the IMU;
    /// scored by adjusted Rand index against the mask and Spearman correlation of the
    /// learned costs with the true ISO 8608 roughness.
    Scenes(ScenesArgs),
}

#[cfg(test)]
mod tests {
    use clap::error::ErrorKind;
    use clap::CommandFactory;

    use super::{Cli, Command};

    /// `terrabench ARGS`, parsed.
    fn parse(args: &str) -> Result<Cli, clap::Error> {
        Cli::parse_args(std::iter::once("terrabench").chain(args.split_whitespace()))
    }

    #[test]
    fn every_rule_names_flags_that_exist() {
        // clap checks ids named by `requires` / `conflicts_with` only here.
        Cli::command().debug_assert();
    }

    #[test]
    fn bench_flag_rules_are_refused_by_the_parser_with_the_forms_as_a_tip() {
        for (args, kind) in [
            ("bench t.toml --resume", ErrorKind::MissingRequiredArgument),
            (
                "bench t.toml --shard 0/2",
                ErrorKind::MissingRequiredArgument,
            ),
            ("bench ds --split s", ErrorKind::MissingRequiredArgument),
            ("bench ds --model cnn", ErrorKind::MissingRequiredArgument),
            (
                "bench t.toml --out o --resume --force",
                ErrorKind::ArgumentConflict,
            ),
            (
                "bench ds --split s --model fmm-paper000 --orderings 3 --out o",
                ErrorKind::ArgumentConflict,
            ),
            (
                "bench ds --split s --model fmm-paper000 --ordering-seed 3",
                ErrorKind::MissingRequiredArgument,
            ),
        ] {
            let err = parse(args).expect_err(args);
            assert_eq!(err.kind(), kind, "{args}");
            let text = err.render().to_string();
            assert!(text.contains("tip: bench has two forms"), "{args}: {text}");
        }
        // Other commands' errors get no tip about bench.
        let err = parse("split ds").expect_err("split needs --out");
        assert!(!err.render().to_string().contains("tip:"));
    }

    #[test]
    fn defaults_trigger_no_rule() {
        // --orderings and --ordering-seed have defaults; only given flags bring their rules.
        let cli = parse("bench t.toml --out o --resume").unwrap();
        let Command::Bench(b) = cli.command else {
            panic!("bench parsed as another command");
        };
        assert!(b.resume && !b.force.is_set() && b.orderings == 0);
        assert!(b.flag_form_flags().is_empty());
        let cli = parse("bench ds --split s --model hmm-paper000 --orderings 4").unwrap();
        let Command::Bench(b) = cli.command else {
            panic!("bench parsed as another command");
        };
        assert_eq!((b.orderings, b.ordering_seed), (4, 21));
        assert_eq!(b.flag_form_flags(), ["--split", "--model"]);
    }
}
