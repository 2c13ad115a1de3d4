//! Arguments of `slurm submit | status | resubmit`.

use std::path::PathBuf;

use clap::Subcommand;

use super::shared::{prints, replaces, Force, Json};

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
    /// `--force`: start the submission over.
    #[command(flatten)]
    pub force: Force<replaces::SlurmRun>,
}

/// Arguments of `slurm status` and `slurm resubmit`.
#[derive(Debug, clap::Args)]
pub struct SlurmStatusArgs {
    /// The run directory given to `slurm submit --out` (or its `.slurm` folder).
    pub run: PathBuf,
    /// `--json`: the report as JSON.
    #[command(flatten)]
    pub json: Json<prints::SlurmReport>,
}
