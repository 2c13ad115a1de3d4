//! `terrabench slurm status RUN_DIR` and `terrabench slurm resubmit RUN_DIR`: the state of
//! every shard and of the merge, from the files the jobs wrote first (a complete shard is
//! done whatever the queue says) and the queue second, so it works on clusters without
//! accounting (`sacct`) and after Slurm has forgotten the jobs.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use serde::Serialize;

use super::queue::{self, JobState, States};
use super::script::{array_list, quote, Layout};
use super::submit::{print_submitted, submit_jobs};
use super::Submission;
use crate::cli::SlurmStatusArgs;
use crate::runner::units::{parse_unit_key, read_json, read_run, unit_path, UnitFile};

/// State of one shard or of the merge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum State {
    /// Its output is complete and parses.
    Done,
    /// Queued, not started (the merge: waiting for the shards).
    Pending,
    /// Started.
    Running,
    /// Ended without a complete output, or can never run (a merge whose shards failed).
    Failed,
    /// Never submitted (after `submit --dry-run`).
    Unsubmitted,
}

impl State {
    fn word(self) -> &'static str {
        match self {
            State::Done => "done",
            State::Pending => "pending",
            State::Running => "running",
            State::Failed => "failed",
            State::Unsubmitted => "unsubmitted",
        }
    }
}

/// One shard's state.
#[derive(Debug, Clone, Serialize)]
pub struct ShardStatus {
    /// Array index = shard number.
    pub index: usize,
    /// Its state.
    pub state: State,
    /// The array task that ran it last, `A_I`.
    pub job: Option<String>,
    /// Why, in words: units held, queue state, exit code, the log's last line.
    pub detail: String,
}

/// What `slurm resubmit` does next.
#[derive(Debug, Clone, Serialize)]
pub struct Plan {
    /// Jobs to cancel first (a merge job that waits on failed shards).
    pub cancel: Vec<String>,
    /// Array indices to submit again.
    pub indices: Vec<usize>,
    /// Array tasks of earlier submissions still queued: the new merge waits for them too.
    pub after: Vec<String>,
    /// The same as shell commands.
    pub command: String,
}

/// `slurm status` as data (`--json`).
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// The run directory the merge writes.
    pub run_dir: PathBuf,
    /// `RUN_DIR.slurm/`.
    pub slurm_dir: PathBuf,
    /// Benchmark id.
    pub benchmark_id: String,
    /// Units of the run matrix.
    pub units: usize,
    /// Every shard.
    pub shards: Vec<ShardStatus>,
    /// The merge job's state.
    pub merge: ShardStatus,
    /// What `slurm resubmit` would do, `None` when nothing has failed.
    pub resubmit: Option<Plan>,
}

/// Reads the record and the job states of the run at `run`.
pub fn report(run: &Path) -> Result<Report> {
    let layout = Layout::new(run)?;
    let rec = Submission::read(&layout)?;
    let mut ids: Vec<String> = Vec::new();
    for j in &rec.jobs {
        ids.extend(j.array_job.iter().cloned());
        ids.push(j.merge_job.clone());
    }
    let states = queue::states(&ids);
    let shards: Vec<ShardStatus> = (0..rec.shards)
        .map(|i| shard_status(&layout, &rec, &states, i))
        .collect();
    let merge = merge_status(&layout, &rec, &states);
    let resubmit = plan(&layout, &shards, &merge);
    Ok(Report {
        run_dir: layout.run_dir.clone(),
        slurm_dir: layout.root.clone(),
        benchmark_id: rec.benchmark_id.clone(),
        units: rec.units,
        shards,
        merge,
        resubmit,
    })
}

/// Units of shard `i` of `n` over `units` units (`u mod n = i`).
fn units_of(units: usize, i: usize, n: usize) -> usize {
    units / n + usize::from(i < units % n)
}

/// `Ok(units)` when shard `i`'s run directory is complete: its `run.json` parses, is shard
/// `i/N` of this task, and every unit file it lists parses.
fn shard_complete(layout: &Layout, rec: &Submission, i: usize) -> Result<usize> {
    let dir = layout.shard_dir(i);
    let run = read_run(&dir)?;
    if run.benchmark_id != rec.benchmark_id {
        bail!(
            "{}/run.json: benchmark {}, not {}",
            dir.display(),
            run.benchmark_id,
            rec.benchmark_id
        );
    }
    if run.shard != Some([i, rec.shards]) {
        bail!(
            "{}/run.json: shard {:?}, not [{i}, {}]",
            dir.display(),
            run.shard,
            rec.shards
        );
    }
    let want = units_of(rec.units, i, rec.shards);
    if run.units.len() != want {
        bail!(
            "{}/run.json: {} units, shard {i} of {} has {want}",
            dir.display(),
            run.units.len(),
            rec.shards
        );
    }
    for key in &run.units {
        let (entry, fold) = parse_unit_key(key)?;
        let _: UnitFile = read_json(&unit_path(&dir, entry, fold))?;
    }
    Ok(want)
}

/// The last non-empty line of `log`, if any.
fn last_line(log: &Path) -> Option<String> {
    let text = std::fs::read_to_string(log).ok()?;
    let line = text.lines().rev().find(|l| !l.trim().is_empty())?;
    Some(line.trim().chars().take(300).collect())
}

/// "log PATH: LAST LINE".
fn log_note(log: &Path) -> String {
    match last_line(log) {
        Some(l) => format!("log {}: {l}", log.display()),
        None => format!("log {}", log.display()),
    }
}

fn describe(s: &JobState) -> String {
    match &s.reason {
        Some(r) => format!("{} ({r})", s.state),
        None => s.state.clone(),
    }
}

fn shard_status(layout: &Layout, rec: &Submission, states: &States, i: usize) -> ShardStatus {
    let array = rec.job_of(i);
    let job = array.map(|a| format!("{a}_{i}"));
    let st = |state, detail: String| ShardStatus {
        index: i,
        state,
        job: job.clone(),
        detail,
    };
    let incomplete = match shard_complete(layout, rec, i) {
        Ok(n) => return st(State::Done, crate::commands::count(n, "unit")),
        Err(e) => format!("{e:#}"),
    };
    let Some(job_id) = &job else {
        return st(State::Unsubmitted, "never submitted".into());
    };
    let log = log_note(&layout.shard_log(i));
    if let Some(q) = states.get(job_id) {
        if q.is_pending() {
            return st(State::Pending, describe(q));
        }
        if q.is_running() {
            return st(State::Running, describe(q));
        }
        let detail = if q.state == "COMPLETED" {
            format!("COMPLETED but the shard is incomplete: {incomplete}")
        } else {
            format!("{}; {log}", describe(q))
        };
        return st(State::Failed, detail);
    }
    // Slurm no longer knows the job (no accounting, or past MinJobAge): the status file.
    let status = std::fs::read_to_string(layout.status_file(i)).unwrap_or_default();
    let words: Vec<&str> = status.split_whitespace().collect();
    let detail = match words.as_slice() {
        ["exit", "0", ..] => format!("exited 0 but the shard is incomplete: {incomplete}"),
        ["exit", code, ..] => format!("exit code {code}; {log}"),
        ["running", ..] => format!(
            "started, left no result and is no longer queued (killed: time limit, memory, \
             node failure?); {log}"
        ),
        _ => "not queued and never started (cancelled?)".to_string(),
    };
    st(State::Failed, detail)
}

fn merge_status(layout: &Layout, rec: &Submission, states: &States) -> ShardStatus {
    let job = rec.jobs.last().map(|j| j.merge_job.clone());
    let st = |state, detail: String| ShardStatus {
        index: rec.shards,
        state,
        job: job.clone(),
        detail,
    };
    let done = read_run(&layout.run_dir)
        .ok()
        .filter(|r| r.shard.is_none() && r.benchmark_id == rec.benchmark_id)
        .is_some()
        && layout.run_dir.join("results.json").is_file();
    if done {
        return st(
            State::Done,
            format!("{}", layout.run_dir.join("results.json").display()),
        );
    }
    let Some(id) = &job else {
        return st(State::Unsubmitted, "never submitted".into());
    };
    match states.get(id) {
        Some(q) if q.never_runs() => st(
            State::Failed,
            format!("{}: waits on failed shards and never runs", describe(q)),
        ),
        Some(q) if q.is_pending() => st(State::Pending, describe(q)),
        Some(q) if q.is_running() => st(State::Running, describe(q)),
        Some(q) => st(
            State::Failed,
            format!("{}; {}", describe(q), log_note(&layout.merge_log())),
        ),
        None if layout.merge_log().exists() => st(
            State::Failed,
            format!("ended without a run; {}", log_note(&layout.merge_log())),
        ),
        None => st(
            State::Failed,
            "not queued and never ran (cancelled, or its shards failed)".into(),
        ),
    }
}

fn plan(layout: &Layout, shards: &[ShardStatus], merge: &ShardStatus) -> Option<Plan> {
    let redo: Vec<usize> = shards
        .iter()
        .filter(|s| matches!(s.state, State::Failed | State::Unsubmitted))
        .map(|s| s.index)
        .collect();
    let merge_again = merge.state == State::Failed || merge.state == State::Unsubmitted;
    if redo.is_empty() && !merge_again {
        return None;
    }
    let after: Vec<String> = shards
        .iter()
        .filter(|s| matches!(s.state, State::Pending | State::Running))
        .filter_map(|s| s.job.clone())
        .collect();
    // A merge job still queued waits on the failed shards: replaced by the new one.
    let cancel: Vec<String> = match (&merge.job, merge.state) {
        (Some(id), State::Pending | State::Failed) if !redo.is_empty() || merge_again => {
            vec![id.clone()]
        }
        _ => Vec::new(),
    };
    let mut cmd = String::new();
    if !cancel.is_empty() {
        cmd.push_str(&format!("scancel {}; ", cancel.join(" ")));
    }
    let mut deps: Vec<String> = Vec::new();
    if !redo.is_empty() {
        cmd.push_str(&format!(
            "A=$(sbatch --parsable --array={} {}) && ",
            array_list(&redo),
            quote(&layout.array_script().to_string_lossy())
        ));
        deps.push("$A".into());
    }
    deps.extend(after.iter().cloned());
    cmd.push_str("sbatch --parsable ");
    if !deps.is_empty() {
        cmd.push_str(&format!("--dependency=afterok:{} ", deps.join(":")));
    }
    cmd.push_str(&quote(&layout.merge_script().to_string_lossy()));
    Some(Plan {
        cancel,
        indices: redo,
        after,
        command: cmd,
    })
}

/// Runs `slurm status`.
pub fn run(args: &SlurmStatusArgs, out: &mut dyn Write) -> Result<()> {
    let r = report(&args.run)?;
    if args.json.is_set() {
        return crate::commands::print_json(out, &r);
    }
    writeln!(
        out,
        "run {} ({}: {} in {}); Slurm files in {}",
        r.run_dir.display(),
        r.benchmark_id,
        crate::commands::count(r.units, "unit"),
        crate::commands::count(r.shards.len(), "shard"),
        r.slurm_dir.display()
    )?;
    for s in r.shards.iter().chain([&r.merge]) {
        let name = if s.index == r.shards.len() {
            "merge   ".to_string()
        } else {
            format!("shard {:<2}", s.index)
        };
        let job = s
            .job
            .as_deref()
            .map_or(String::new(), |j| format!("job {j}: "));
        writeln!(out, "{name} {:<11} {job}{}", s.state.word(), s.detail)?;
    }
    let failed: Vec<usize> = r
        .shards
        .iter()
        .filter(|s| s.state == State::Failed)
        .map(|s| s.index)
        .collect();
    match &r.resubmit {
        None if r.merge.state == State::Done => writeln!(
            out,
            "complete: {}",
            r.run_dir.join("results.json").display()
        )?,
        None => writeln!(out, "in progress: nothing has failed")?,
        Some(p) => {
            if failed.is_empty() {
                writeln!(out, "to submit what is left:")?;
            } else {
                writeln!(
                    out,
                    "failed shards {}: resubmit only them and the merge with",
                    array_list(&failed)
                )?;
            }
            writeln!(out, "  terrabench slurm resubmit {}", r.run_dir.display())?;
            writeln!(out, "which runs")?;
            writeln!(out, "  {}", p.command)?;
        }
    }
    Ok(())
}

/// Runs `slurm resubmit`: the plan of [`report`], recorded in `submission.json`.
pub fn resubmit(args: &SlurmStatusArgs, out: &mut dyn Write) -> Result<()> {
    let layout = Layout::new(&args.run)?;
    let r = report(&args.run)?;
    let Some(p) = r.resubmit else {
        writeln!(
            out,
            "nothing to resubmit: {}",
            if r.merge.state == State::Done {
                "the run is complete"
            } else {
                "no shard has failed and the merge is queued"
            }
        )?;
        return Ok(());
    };
    for id in &p.cancel {
        // Gone already is fine: the aim is that it does not run.
        let _ = super::run_tool("scancel", std::slice::from_ref(id));
    }
    let job = submit_jobs(&layout, &p.indices, &p.after)?;
    let mut rec = Submission::read(&layout)?;
    rec.jobs.push(job.clone());
    rec.write(&layout)?;
    if args.json.is_set() {
        return crate::commands::print_json(out, &job);
    }
    print_submitted(out, &layout, &job)
}
