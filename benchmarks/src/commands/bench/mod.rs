//! `terrabench bench`: one engine for both forms.
//!
//! - `bench TASK.toml --out RUN_DIR [--shard i/n]`: the task's models over every fold;
//! - `bench DATASET --split SPLIT --model PRESET [--out RUN_DIR]`: the flag form, an ad-hoc
//!   task of one preset ([`flags`]) run by the same runner, audited the same way, and
//!   reported from the same `results.json` ([`report`]). Without `--out` the run
//!   directory is a temporary one, removed after printing.
//!
//! Paper 000's clustering presets in the flag form run that paper's own no-fold protocol
//! instead ([`unsupervised`]), in the recording orders of [`orderings`].

mod flags;
mod orderings;
mod report;
mod unsupervised;

use std::io::Write;
use std::path::Path;

use anyhow::{bail, Context, Result};

pub(crate) use report::print_results;

use crate::cli::BenchArgs;
use crate::runner::run::{run as run_matrix, RunOptions};
use crate::task::{Task, TaskFile};

/// Runs `bench`: a task file, or the flag form.
///
/// Which form runs depends on the value of the first argument (a `.toml` file or a
/// dataset folder), and some rules on the preset's value; clap's rules see only which
/// flags are given, so these two kinds are checked here and every other is declared on
/// the flags (`cli::BenchArgs`).
pub fn run(args: &BenchArgs, out: &mut dyn Write) -> Result<()> {
    if is_task_file(&args.dataset) {
        return run_task_file(args, out);
    }
    // clap makes --split and --model need each other; whether they are needed at all
    // depends on the form.
    let (Some(split), Some(model)) = (args.split.as_deref(), args.model) else {
        bail!(
            "bench DATASET needs --split SPLIT and --model PRESET (or give a task file: bench TASK.toml)"
        );
    };
    let preset = model.0;
    // Rules on the preset's value (clap sees only that --model is given).
    if args.orderings > 0 && !preset.is_unsupervised() {
        bail!(
            "--orderings reorders the recordings of paper 000's unsupervised protocol: \
             only for fmm-paper000 / hmm-paper000, not {preset}"
        );
    }
    if preset.is_unsupervised() {
        // --shard and --resume need --out (declared), so these two cover all four.
        if args.out.is_some() || args.save_models.is_some() {
            bail!(
                "{preset} is scored without folds (paper 000's protocol) and writes no run \
                 directory; drop --out / --shard / --save-models / --resume (or run it from a \
                 task file)"
            );
        }
        return unsupervised::run(args, split, preset, out);
    }
    let mut task = flags::ad_hoc_task(args, split, preset)?;
    apply_overrides(&mut task.file, args);
    match &args.out {
        Some(run_dir) => run_and_report(&task, run_dir, true, args, out),
        // Without --out (so without --shard and --resume, which need it): a temporary run.
        None => {
            let tmp = tempfile::tempdir().context("creating a temporary run directory")?;
            run_and_report(&task, &tmp.path().join("run"), false, args, out)
        }
    }
}

/// `bench TASK.toml`: the task's models into `--out`.
fn run_task_file(args: &BenchArgs, out: &mut dyn Write) -> Result<()> {
    // --orderings needs --model (declared), so it is refused with it.
    let flags = args.flag_form_flags();
    if !flags.is_empty() {
        bail!(
            "{} is a task file: its [split], [windows] and [[models]] say what runs; drop {} \
             (the flag form's: bench DATASET --split SPLIT --model PRESET)",
            args.dataset.display(),
            flags.join(" / ")
        );
    }
    let Some(run_dir) = &args.out else {
        bail!("bench TASK needs --out RUN_DIR (where predictions and results.json go)");
    };
    let mut task = Task::open(&args.dataset)?;
    apply_overrides(&mut task.file, args);
    if task.file.models.is_empty() {
        bail!(
            "task {} has no [[models]]: nothing to run",
            args.dataset.display()
        );
    }
    run_and_report(&task, run_dir, true, args, out)
}

/// Whether the `bench` target is a task file rather than a dataset folder.
pub(crate) fn is_task_file(path: &Path) -> bool {
    path.extension().is_some_and(|e| e == "toml")
}

/// Command-line overrides of every model of a task.
fn apply_overrides(file: &mut TaskFile, args: &BenchArgs) {
    for m in &mut file.models {
        if args.max_epochs.is_some() {
            m.max_epochs = args.max_epochs;
        }
        if args.learning_rate.is_some() {
            m.learning_rate = args.learning_rate;
        }
        if let Some(s) = args.seed {
            m.seeds = vec![s];
        }
    }
}

/// Runs `task` into `run_dir` and prints the results (`keep`: the directory stays and is
/// named in the text).
fn run_and_report(
    task: &Task,
    run_dir: &Path,
    keep: bool,
    args: &BenchArgs,
    out: &mut dyn Write,
) -> Result<()> {
    let opts = RunOptions {
        shard: args.shard,
        latency_windows: args.latency_windows,
        force: args.force.is_set(),
        save_models: args.save_models.clone(),
        only: None,
        resume: args.resume,
    };
    match run_matrix(task, run_dir, &opts)? {
        Some(results) if args.json.is_set() => super::print_json(out, &results),
        Some(results) => print_results(out, &results, keep.then_some(run_dir)),
        None => {
            let (i, n) = args.shard.expect("only shards return no results");
            writeln!(
                out,
                "shard {i}/{n} of benchmark {} written to {}; join every shard with `terrabench merge`",
                task.benchmark.id,
                run_dir.display()
            )?;
            Ok(())
        }
    }
}
