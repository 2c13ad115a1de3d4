//! Command-line interface of `terrabench`: the clap types. Their doc comments are the
//! user's `--help`, so each flag says what it does and when to use it.

use std::path::PathBuf;

use clap::builder::PossibleValue;
use clap::{Parser, Subcommand, ValueEnum};
use terrabench_dataset::importers::{detect, Importer, IMPORTERS};
use terrabench_dataset::windows::Balancing;
use terrabench_models::presets::{FeatureKind, Preset};

/// Examples shown after the subcommand list of `terrabench --help`, one command a line.
const EXAMPLES: &str = "\
Examples (the Vulpi data of paper 001; `terrabench demo` needs no data at all):
  terrabench convert ../shared/data/vulpi --format csv-runs --out out/vulpi --name vulpi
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

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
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
    /// entries, verify, render.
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

/// Arguments of `scenes`.
#[derive(Debug, clap::Args)]
pub struct ScenesArgs {
    /// Folder written by `terrabench synth --preset scenes`.
    pub scenes: PathBuf,
    /// Print the results as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `synth`.
#[derive(Debug, clap::Args)]
pub struct SynthArgs {
    /// Folder to create (bags + labels.csv). Refused if it exists, unless --force.
    #[arg(long)]
    pub out: PathBuf,
    /// `tiny` (3 classes, seconds; for tests), `default` (8 classes, the demo) or
    /// `scenes` (10 terrain mosaics with masks and IMU runs, for `terrabench scenes`).
    #[arg(long, default_value = "default")]
    pub preset: String,
    /// Seed: the same seed gives byte-identical bags.
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
    /// default preset: grow it to at least this many hours of driving (more runs of the
    /// same design, deterministic by seed), to measure scaling.
    #[arg(long, value_name = "H")]
    pub hours: Option<f64>,
    /// Replace an existing folder of synthetic recordings (only one `synth` wrote).
    #[arg(long)]
    pub force: bool,
    /// Print a JSON summary on stdout.
    #[arg(long)]
    pub json: bool,
}

/// `convert --format`: `auto` or one of the importers of
/// [`terrabench_dataset::importers::IMPORTERS`], so the values and their help are exactly
/// the importers that exist.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SourceFormat(pub Option<&'static Importer>);

impl ValueEnum for SourceFormat {
    fn value_variants<'a>() -> &'a [Self] {
        static ALL: std::sync::OnceLock<Vec<SourceFormat>> = std::sync::OnceLock::new();
        ALL.get_or_init(|| {
            std::iter::once(SourceFormat(None))
                .chain(IMPORTERS.iter().map(|i| SourceFormat(Some(i))))
                .collect()
        })
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(match self.0 {
            None => PossibleValue::new("auto").help(detect::auto_help()),
            Some(i) => PossibleValue::new(i.name).help(i.help),
        })
    }
}

/// Arguments of `convert`.
#[derive(Debug, clap::Args)]
pub struct ConvertArgs {
    /// Source folder with the recordings.
    pub src: PathBuf,
    /// Layout of the source: `auto` recognises the files of the formats it names by their
    /// first bytes; folders of CSV runs, images or spectra need their format named.
    #[arg(long, value_enum, default_value = "auto")]
    pub format: SourceFormat,
    /// Dataset folder to create. Refused if it exists, unless --force.
    #[arg(long)]
    pub out: PathBuf,
    /// Dataset name stored in the manifest [default: the source folder's name].
    #[arg(long)]
    pub name: Option<String>,
    /// Dataset version stored in the manifest; bump it when the source data changes.
    #[arg(long, default_value = "1.0.0")]
    pub dataset_version: String,
    /// Replace an existing dataset (only a terrabench dataset, never the source; the old
    /// one is removed once the new one is complete).
    #[arg(long)]
    pub force: bool,
    /// csv-runs: convert the complete runs and record runs that lack a partner file as
    /// skipped in the manifest, instead of failing; a class folder left without a complete
    /// run is skipped (with a warning) too.
    #[arg(long)]
    pub skip_incomplete: bool,
    /// csv-runs / image-folder: import only these class folders (comma-separated).
    #[arg(long, value_delimiter = ',', value_name = "CLASS,...")]
    pub classes: Option<Vec<String>>,
    /// csv-runs / image-folder: leave this class folder out (repeatable); recorded as
    /// skipped in the manifest.
    #[arg(long, value_name = "CLASS")]
    pub exclude_class: Vec<String>,
    /// ros1-bag: import the complete messages of a bag that is cut off (e.g. the robot lost
    /// power) instead of refusing it; what was lost is warned and kept in dataset.json.
    #[arg(long)]
    pub salvage: bool,
    /// mcap / ros1-bag / per-sample: labels CSV. bags: `bag,start_s,end_s,terrain` (bag = path relative to SRC,
    /// seconds from the bag's first stamp, interval [start_s, end_s)). Unlabelled time stays
    /// unlabelled.
    #[arg(long, conflicts_with = "label")]
    pub labels: Option<PathBuf>,
    /// mcap / ros1-bag: label every bag with this class over its whole duration.
    #[arg(long)]
    pub label: Option<String>,
    /// image-folder: cut every image into COLSxROWS tiles (e.g. 4x3, paper 004), stored as PNG.
    #[arg(long, value_name = "COLSxROWS")]
    pub tiles: Option<String>,
    /// per-sample: IMU sampling rate of the `_imu.npy` rows [default: 50 Hz, paper 004].
    #[arg(long)]
    pub imu_rate_hz: Option<f64>,
    /// envi-sli: metadata column holding the class [default: LEVEL_3].
    #[arg(long)]
    pub class_column: Option<String>,
    /// envi-sli: drop metadata rows where COLUMN equals VALUE (repeatable), e.g.
    /// `--exclude LEVEL_4=simulated`.
    #[arg(long, value_name = "COLUMN=VALUE")]
    pub exclude: Vec<String>,
    /// envi-sli: drop classes with fewer spectra than this (listed as skipped) [default: 0].
    #[arg(long)]
    pub min_per_class: Option<usize>,
    /// mcap / ros1-bag: TOML overrides: `time = "header"|"log"` and `[[topic]]` entries
    /// with `topic`, `sensor` (imu, wheel, odometry, spectrum, image, ignore) and `time`;
    /// ros1-bag also `fields = ["left.current", ...]`: the numeric fields a message of
    /// another type stores as sensor wheel (default: all its numeric scalars).
    #[arg(long)]
    pub topics: Option<PathBuf>,
    /// Print a JSON summary (recordings, shards, content hash, throughput) on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `inspect`.
#[derive(Debug, clap::Args)]
pub struct InspectArgs {
    /// Dataset folder (made by `convert`).
    pub dataset: PathBuf,
    /// Print the summary as JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Split protocols.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ProtocolArg {
    /// Paper 001: recordings cut into non-overlapping partitions of --partition-s seconds,
    /// stratified k-fold over partitions.
    Partition,
    /// Whole recordings as groups, stratified group k-fold: no run is ever on two sides.
    Grouped,
}

/// Arguments of `split`.
#[derive(Debug, clap::Args)]
pub struct SplitArgs {
    /// Dataset folder (made by `convert`).
    pub dataset: PathBuf,
    /// Split protocol.
    #[arg(long, value_enum, default_value = "partition")]
    pub protocol: ProtocolArg,
    /// Partition length in seconds (partition protocol).
    #[arg(long, default_value_t = 5.0)]
    pub partition_s: f64,
    /// Number of folds.
    #[arg(long, default_value_t = 5)]
    pub folds: usize,
    /// Seed of the split's random generator (SplitMix64; same seed, same file everywhere).
    #[arg(long, default_value_t = 21)]
    pub seed: u64,
    /// Fraction of each fold's training side, per class, set aside as whole partitions
    /// (or recordings) for validation.
    #[arg(long, default_value_t = 0.1)]
    pub validation_fraction: f64,
    /// Split file to write. Refused if it exists, unless --force.
    #[arg(long)]
    pub out: PathBuf,
    /// Replace an existing split file (only a terrabench split file, never an input).
    #[arg(long)]
    pub force: bool,
    /// Print a JSON summary (including partitions_per_class) on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// A task file (`*.toml`, docs/tasks.md), or a dataset folder (flag form: then
    /// --split and --model say what runs, as an ad-hoc task).
    #[arg(value_name = "TASK|DATASET")]
    pub dataset: PathBuf,
    /// Flag form: split file (made by `split` for this dataset).
    #[arg(long)]
    pub split: Option<PathBuf>,
    /// Flag form: model preset (listed below with what each is; `--help` shows the list).
    #[arg(long, value_name = "PRESET")]
    pub model: Option<PresetArg>,
    /// Run directory to write: per-window predictions (Parquet), results.json (schema
    /// v1, docs/results-format.md) and the per-fold units. Required with a task file.
    #[arg(long, value_name = "RUN_DIR")]
    pub out: Option<PathBuf>,
    /// Run only shard I of N of the run matrix (entries × folds); join the shards'
    /// RUN_DIRs with `terrabench merge`.
    #[arg(long, value_name = "I/N", value_parser = parse_shard)]
    pub shard: Option<(usize, usize)>,
    /// Replace an existing RUN_DIR (only a run directory terrabench wrote, never an input).
    #[arg(long)]
    pub force: bool,
    /// Continue a run killed halfway (or finished) in --out: units whose files verify
    /// (hash, same task, same code version) are kept, the rest run; --out is required.
    #[arg(long, conflicts_with = "force")]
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
    /// Window length MW in seconds [default: 1.7 (paper 001); for fmm-/hmm-paper000,
    /// W = 128 samples of the highest-rate sensor].
    #[arg(long)]
    pub window_s: Option<f64>,
    /// Base stride ST in seconds [default: 0.1; for fmm-/hmm-paper000, the window length,
    /// i.e. non-overlapping snapshots].
    #[arg(long)]
    pub stride_s: Option<f64>,
    /// Stride policy: `per-class` (paper 001: every class yields about as many windows)
    /// or `none`.
    #[arg(long, value_enum, default_value = "per-class")]
    pub balancing: BalancingArg,
    /// Windows timed one by one for the latency figures (features + classification,
    /// batch 1, single thread).
    #[arg(long, default_value_t = 500)]
    pub latency_windows: usize,
    /// fmm-/hmm-paper000 only: also fit and score the clustering on N seeded random
    /// orderings of the recordings (each recording's windows kept in time order), and
    /// report mean ± sd with each ordering's number of class changes. Use it to see how
    /// much of a figure is the file order (the sorted order has few class changes).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub orderings: usize,
    /// Seed of the --orderings permutations (ordering i is stream ["ordering", i] of it).
    #[arg(long, value_name = "S", default_value_t = 21)]
    pub ordering_seed: u64,
    /// Print results.json (both forms; the pooled accuracy of entry k is
    /// `.entries[k].scores.pooled.accuracy`, a fraction).
    #[arg(long)]
    pub json: bool,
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

/// Arguments of `audit`.
#[derive(Debug, clap::Args)]
pub struct AuditArgs {
    /// Task file.
    pub task: PathBuf,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// Shard run directories (`bench TASK --shard i/n --out DIR`), every shard once.
    #[arg(required = true)]
    pub runs: Vec<PathBuf>,
    /// Run directory to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Replace an existing run directory (only a terrabench run, never an input).
    #[arg(long)]
    pub force: bool,
}

/// Arguments of `slurm`.
#[derive(Debug, clap::Args)]
pub struct SlurmArgs {
    /// What to do.
    #[command(subcommand)]
    pub action: SlurmAction,
}

/// `slurm` actions. Scripts, shard runs, logs and the record of what was submitted live
/// in `RUN_DIR.slurm/`, a sibling of the run directory the merge job writes.
#[derive(Debug, Subcommand)]
pub enum SlurmAction {
    /// Write an array job (one task per shard: `bench TASK --shard $SLURM_ARRAY_TASK_ID/N`)
    /// and a merge job (`--dependency=afterok` on the array) into `OUT.slurm/`, and submit
    /// both with `sbatch`. The merge job writes the run to OUT.
    Submit(SlurmSubmitArgs),
    /// Per shard: done (its run directory is complete and parses), pending, running or
    /// failed (from the queue, `sacct` where accounting works, and the exit status each
    /// array task records), the merge job's state, and the command that resubmits only
    /// what failed.
    Status(SlurmStatusArgs),
    /// Resubmit the shards that failed (or were never submitted) with the same script,
    /// and a new merge job depending on them; a merge job left waiting on the failed
    /// shards is cancelled first.
    Resubmit(SlurmStatusArgs),
}

/// Arguments of `slurm submit`.
#[derive(Debug, clap::Args)]
pub struct SlurmSubmitArgs {
    /// The task file (`benchmarks/tasks/*.toml`). Its dataset and split must be reachable
    /// at the same paths from the compute nodes (a shared file system).
    pub task: PathBuf,
    /// Run directory the merge job writes; shards, scripts and logs go to `OUT.slurm/`.
    #[arg(long)]
    pub out: PathBuf,
    /// Number of shards = array tasks. Shard I runs the units u (entries × folds, in
    /// task-file order) with u mod N = I; at most the number of units.
    #[arg(long, default_value_t = 4)]
    pub shards: usize,
    /// Partition (`sbatch --partition`) [default: the cluster's default partition].
    #[arg(long)]
    pub partition: Option<String>,
    /// Time limit of each job (`sbatch --time`, e.g. `01:00:00` or `2-00:00:00`).
    #[arg(long, default_value = "01:00:00")]
    pub time: String,
    /// Cores per array task; the shard's thread pool (`RAYON_NUM_THREADS`) uses as many.
    #[arg(long, default_value_t = 2)]
    pub cpus_per_task: usize,
    /// Memory per array task (`sbatch --mem`, e.g. `4G`).
    #[arg(long, default_value = "4G")]
    pub mem: String,
    /// Account to charge (`sbatch --account`) [default: the user's default account].
    #[arg(long)]
    pub account: Option<String>,
    /// Extra `#SBATCH` option for both jobs, e.g. `--sbatch-arg=--qos=short`; repeatable.
    #[arg(long = "sbatch-arg", value_name = "ARG", allow_hyphen_values = true)]
    pub sbatch_args: Vec<String>,
    /// Write the scripts and the record without submitting (`slurm resubmit` submits them).
    #[arg(long)]
    pub dry_run: bool,
    /// Replace an earlier submission's scripts and shards in `OUT.slurm/` (refused while
    /// its jobs are still queued: `scancel` them first), and let the merge job replace an
    /// existing run directory OUT (only a terrabench run).
    #[arg(long)]
    pub force: bool,
}

/// Arguments of `slurm status` and `slurm resubmit`.
#[derive(Debug, clap::Args)]
pub struct SlurmStatusArgs {
    /// The run directory given to `slurm submit --out` (or its `.slurm` folder).
    pub run: PathBuf,
    /// Print a JSON report on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `leaderboard`.
#[derive(Debug, clap::Args)]
pub struct LeaderboardArgs {
    /// What to do.
    #[command(subcommand)]
    pub action: LeaderboardAction,
}

/// `leaderboard` actions.
#[derive(Debug, Subcommand)]
pub enum LeaderboardAction {
    /// Create a board bound to a task: its truth (dataset, split, windows) always comes
    /// from that task, never from a submission. Submitting needs a board made this way.
    Init(InitArgs),
    /// Re-score a run's prediction files against the board's task and add its entries:
    /// accepted only if the benchmark id matches, every test window is present exactly
    /// once with valid probabilities, and the claimed metrics equal the re-scored ones.
    /// Entries arrive as "re-scored"; the board is rendered afterwards.
    Submit(SubmitArgs),
    /// Re-run entries made by built-in presets from their recipes and check that the new
    /// prediction files are byte-identical: marks them "reproduced" (with the re-measured
    /// latency) or "not reproduced" (with the first differing window).
    Reproduce(ReproduceArgs),
    /// Check a board: its content hash, every stored prediction file's hash, every entry's
    /// scores re-computed against the task's truth, the paired comparisons.
    Verify(VerifyArgs),
    /// Write the board's README.md and index.html (SVG plots) again; refuses a board whose
    /// content does not match its hash.
    Render(RenderArgs),
}

/// Arguments of `leaderboard init`.
#[derive(Debug, clap::Args)]
pub struct InitArgs {
    /// Board folder to create.
    pub board: PathBuf,
    /// Task file the board is bound to.
    #[arg(long)]
    pub task: PathBuf,
    /// Replace an existing board (only a terrabench board) with an empty one.
    #[arg(long)]
    pub force: bool,
}

/// Arguments of `leaderboard submit`.
#[derive(Debug, clap::Args)]
pub struct SubmitArgs {
    /// Run directory (with results.json and predictions/).
    pub run: PathBuf,
    /// Board folder (made by `leaderboard init`). Updated in place: submit to a copy of a
    /// published board (leaderboards/) to try a run.
    #[arg(long)]
    pub board: PathBuf,
    /// Task file the truth is derived from [default: the board's]; must give the board's
    /// benchmark.
    #[arg(long)]
    pub task: Option<PathBuf>,
    /// Replace entries of the same names already on the board (recorded in its history).
    #[arg(long)]
    pub replace: bool,
}

/// Arguments of `leaderboard reproduce`.
#[derive(Debug, clap::Args)]
pub struct ReproduceArgs {
    /// Board folder.
    pub board: PathBuf,
    /// Entry to reproduce [default: every entry with a recipe].
    #[arg(long)]
    pub entry: Option<String>,
    /// Task file [default: the board's].
    #[arg(long)]
    pub task: Option<PathBuf>,
}

/// Arguments of `leaderboard verify`.
#[derive(Debug, clap::Args)]
pub struct VerifyArgs {
    /// Board folder.
    pub board: PathBuf,
    /// Task file [default: the board's].
    #[arg(long)]
    pub task: Option<PathBuf>,
}

/// Arguments of `leaderboard render`.
#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// Board folder.
    pub board: PathBuf,
}

/// Arguments of `export`.
#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    /// Task file.
    pub task: PathBuf,
    /// Folder to write: fold-<k>/{train,validation,test}.parquet and task.json. Refused if
    /// it exists, unless --force.
    #[arg(long)]
    pub out: PathBuf,
    /// `raw` (every sensor channel as a fixed-size list at its native rate) or a feature
    /// extractor's rows.
    #[arg(long, default_value = "raw")]
    pub features: FeaturesArg,
    /// Window length to export, for tasks with several [default: the task's only one].
    #[arg(long)]
    pub window_s: Option<f64>,
    /// Replace an existing export folder (only a terrabench export, never an input).
    #[arg(long)]
    pub force: bool,
    /// Print task.json and the export's size and time as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `score`.
#[derive(Debug, clap::Args)]
pub struct ScoreArgs {
    /// Task file the predictions were made for.
    pub task: PathBuf,
    /// Prediction file (.parquet or .csv): window_id, fold, then p_<class> columns or a
    /// `predicted` class name (docs/external.md).
    #[arg(long)]
    pub predictions: PathBuf,
    /// Run directory to write (results.json, the prediction file, run.json); submit it
    /// with `leaderboard submit`.
    #[arg(long, value_name = "RUN_DIR")]
    pub out: PathBuf,
    /// Entry name [default: the file's model metadata, else its file stem].
    #[arg(long)]
    pub name: Option<String>,
    /// Window length the predictions are for, in tasks with several.
    #[arg(long)]
    pub window_s: Option<f64>,
    /// Replace an existing RUN_DIR (only a terrabench run, never an input).
    #[arg(long)]
    pub force: bool,
    /// Print results.json.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `demo`.
#[derive(Debug, clap::Args)]
pub struct DemoArgs {
    /// Output folder: recordings, dataset, split, task, run and board.
    #[arg(long, default_value = "out/demo")]
    pub out: PathBuf,
    /// Synthetic preset (`default`: 8 classes, the demo; `tiny`: seconds, for tests).
    #[arg(long, default_value = "default")]
    pub preset: String,
    /// Neural presets: maximum epochs [default: the demo task's, chosen to finish in
    /// under 10 minutes on 2 cores].
    #[arg(long)]
    pub max_epochs: Option<usize>,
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

/// `export --features`: `raw` or one of the extractors of [`FeatureKind::computable`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FeaturesArg(pub Option<FeatureKind>);

impl ValueEnum for FeaturesArg {
    fn value_variants<'a>() -> &'a [Self] {
        static ALL: std::sync::OnceLock<Vec<FeaturesArg>> = std::sync::OnceLock::new();
        ALL.get_or_init(|| {
            std::iter::once(FeaturesArg(None))
                .chain(FeatureKind::computable().map(|k| FeaturesArg(Some(k))))
                .collect()
        })
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(match self.0 {
            None => PossibleValue::new("raw").help("every sensor channel at its native rate"),
            Some(k) => PossibleValue::new(k.name()),
        })
    }
}
