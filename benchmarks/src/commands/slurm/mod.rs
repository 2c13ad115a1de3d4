//! `terrabench slurm submit|status|resubmit`: a task's shards as a Slurm array job and
//! their merge as a job depending on it (`docs/scale.md`).
//!
//! Files of a run `RUN_DIR`, all in the sibling folder `RUN_DIR.slurm/` ([`script::Layout`]):
//! `array.sh` and `merge.sh` (the job scripts), `submission.json` ([`Submission`]: task, N,
//! every `sbatch` made), `shards/<i>/` (shard `i`'s run directory), `status/shard-<i>`
//! (the exit status array task `i` recorded) and `logs/` (Slurm's output files). The merge
//! job writes `RUN_DIR` itself, which must not hold its inputs.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};

use crate::cli::{SlurmAction, SlurmArgs};

pub mod queue;
pub mod script;
pub mod status;
pub mod submit;

/// The `schema` of `submission.json`.
pub const SUBMISSION_SCHEMA: &str = "terrabench-slurm-submission";

/// The most shards (array tasks) one submission may have: `submit` refuses more, and
/// `status` refuses a record claiming more before it allocates anything per shard.
pub const MAX_SHARDS: usize = 100_000;

/// `RUN_DIR.slurm/submission.json`: what `slurm submit` prepared and every `sbatch` made
/// since, so `slurm status` knows which job ran which shard.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Submission {
    /// Always [`SUBMISSION_SCHEMA`].
    pub schema: String,
    /// Absolute path of the task file.
    pub task_path: PathBuf,
    /// Benchmark id of the task.
    pub benchmark_id: String,
    /// The run directory the merge job writes.
    pub run_dir: PathBuf,
    /// Number of shards (array indices `0..shards`).
    pub shards: usize,
    /// Units of the run matrix (entries × folds).
    pub units: usize,
    /// The `terrabench` binary the jobs run.
    pub terrabench: PathBuf,
    /// Resources of each job.
    pub resources: script::Resources,
    /// The submissions, oldest first (none after `--dry-run`).
    pub jobs: Vec<Submitted>,
}

/// One `slurm submit` or `slurm resubmit`: an array job over some indices (possibly none,
/// when only the merge was resubmitted) and its merge job.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Submitted {
    /// Array job id, `None` when no shard was submitted.
    pub array_job: Option<String>,
    /// Array indices submitted.
    pub indices: Vec<usize>,
    /// Merge job id.
    pub merge_job: String,
    /// Seconds since the Unix epoch.
    pub submitted_at: u64,
}

impl Submission {
    /// Reads `RUN_DIR.slurm/submission.json` of `layout`.
    pub fn read(layout: &script::Layout) -> Result<Submission> {
        let path = layout.record();
        let bytes = std::fs::read(&path).with_context(|| {
            format!(
                "reading {}: no Slurm submission for run {} (`terrabench slurm submit` writes it)",
                path.display(),
                layout.run_dir.display()
            )
        })?;
        let s: Submission = serde_json::from_slice(&bytes)
            .with_context(|| format!("{}: not a valid submission record", path.display()))?;
        if s.schema != SUBMISSION_SCHEMA {
            bail!(
                "{}: schema {:?}, expected {SUBMISSION_SCHEMA:?}",
                path.display(),
                s.schema
            );
        }
        if s.shards == 0 || s.shards > s.units || s.shards > MAX_SHARDS {
            bail!(
                "{}: {} shards over {} units: a submission has 1 to min(units, {MAX_SHARDS}) \
                 shards; the record was edited or is damaged",
                path.display(),
                s.shards,
                s.units
            );
        }
        if let Some(i) = s
            .jobs
            .iter()
            .flat_map(|j| &j.indices)
            .find(|&&i| i >= s.shards)
        {
            bail!(
                "{}: job index {i} is not one of its {} shards",
                path.display(),
                s.shards
            );
        }
        Ok(s)
    }

    /// Writes it to `RUN_DIR.slurm/submission.json` (atomically).
    pub fn write(&self, layout: &script::Layout) -> Result<()> {
        let mut bytes = serde_json::to_vec_pretty(self)?;
        bytes.push(b'\n');
        terrabench_core::output::write_file_atomic(&layout.record(), &bytes)
            .with_context(|| format!("writing {}", layout.record().display()))
    }

    /// The latest array job that ran index `i`.
    pub fn job_of(&self, i: usize) -> Option<&str> {
        self.jobs
            .iter()
            .rev()
            .find(|j| j.indices.contains(&i))
            .and_then(|j| j.array_job.as_deref())
    }
}

/// Seconds since the Unix epoch.
pub(crate) fn now() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs())
}

/// Runs `program args` and returns its trimmed stdout; an error names the command, its
/// exit status and stderr.
pub(crate) fn run_tool(program: &str, args: &[String]) -> Result<String> {
    let shown = std::iter::once(program.to_string())
        .chain(args.iter().map(|a| script::quote(a)))
        .collect::<Vec<_>>()
        .join(" ");
    let out = Command::new(program).args(args).output().with_context(|| {
        format!("cannot run `{shown}`: is Slurm installed (`{program}` on PATH)?")
    })?;
    if !out.status.success() {
        bail!(
            "`{shown}` failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    Ok(String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// `sbatch --parsable ARGS SCRIPT`, returning the job id (`--parsable` prints
/// `id[;cluster]`).
pub(crate) fn sbatch(args: &[String], script: &Path) -> Result<String> {
    let mut all = vec!["--parsable".to_string()];
    all.extend(args.iter().cloned());
    all.push(script.to_string_lossy().into_owned());
    let out = run_tool("sbatch", &all)?;
    let id = out
        .lines()
        .last()
        .unwrap_or("")
        .split(';')
        .next()
        .unwrap_or("");
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        bail!(
            "sbatch {}: unexpected output {out:?}, expected a job id",
            script.display()
        );
    }
    Ok(id.to_string())
}

/// Runs one `slurm` action.
pub fn run(args: &SlurmArgs, out: &mut dyn Write) -> Result<()> {
    match &args.action {
        SlurmAction::Submit(a) => submit::run(a, out),
        SlurmAction::Status(a) => status::run(a, out),
        SlurmAction::Resubmit(a) => status::resubmit(a, out),
    }
}
