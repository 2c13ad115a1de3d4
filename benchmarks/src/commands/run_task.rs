//! `bench TASK --out RUN_DIR [--shard i/n]` and the flag form with `--out` (an ad-hoc task
//! of one model): the runner of [`crate::runner::run`], and the text summary every
//! run-producing command prints.

use std::io::Write;
use std::path::Path;

use anyhow::{bail, Context, Result};
use terrabench_leaderboards::results::ResultsFile;

use super::bench::{balancing_of, Flags, DEFAULT_STRIDE_S, DEFAULT_WINDOW_S};
use crate::cli::BenchArgs;
use crate::runner::run::{run as run_matrix, RunOptions};
use crate::task::{
    Alignment, DatasetSection, ModelSpec, Normalization, SplitSection, Task, TaskFile,
    WindowsSection,
};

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

/// Runs a task file.
pub(crate) fn run(args: &BenchArgs, out: &mut dyn Write) -> Result<()> {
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
    run_and_report(&task, run_dir, args, out)
}

/// The flag form with `--out`: an ad-hoc task of the flags' model, dataset and split.
pub(crate) fn run_flags(flags: &Flags, out: &mut dyn Write) -> Result<()> {
    let args = flags.args;
    let Some(run_dir) = &args.out else {
        bail!("--shard needs --out RUN_DIR");
    };
    if super::bench::is_unsupervised(flags.model) {
        bail!(
            "{} is scored without folds (paper 000's protocol) and writes no run directory; drop --out",
            flags.model
        );
    }
    let abs = |p: &Path| {
        std::fs::canonicalize(p).with_context(|| format!("{} does not exist", p.display()))
    };
    let mut file = TaskFile {
        name: format!("{} on {}", flags.model, args.dataset.display()),
        description: "ad-hoc task from `terrabench bench` flags".into(),
        dataset: DatasetSection {
            path: abs(&args.dataset)?,
            make: None,
        },
        split: SplitSection {
            path: abs(flags.split)?,
            make: None,
        },
        windows: WindowsSection {
            length_s: vec![args.window_s.unwrap_or(DEFAULT_WINDOW_S)],
            stride_s: args.stride_s.unwrap_or(DEFAULT_STRIDE_S),
            balancing: balancing_of(args.balancing),
            sensors: Vec::new(),
            alignment: Alignment::NativeInterval,
            normalization: Normalization::TrainingOnly,
        },
        models: vec![ModelSpec {
            preset: flags.model.to_string(),
            name: None,
            max_epochs: None,
            learning_rate: None,
            seeds: Vec::new(),
        }],
    };
    apply_overrides(&mut file, args);
    let task = Task::from_file(file, None, Path::new("."))?;
    run_and_report(&task, run_dir, args, out)
}

fn run_and_report(
    task: &Task,
    run_dir: &Path,
    args: &BenchArgs,
    out: &mut dyn Write,
) -> Result<()> {
    let opts = RunOptions {
        shard: args.shard,
        latency_windows: args.latency_windows,
        force: args.force,
    };
    match run_matrix(task, run_dir, &opts)? {
        Some(results) if args.json => super::print_json(out, &results),
        Some(results) => print_summary(out, &results, run_dir),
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

/// The text summary of a scored run.
pub(crate) fn print_summary(out: &mut dyn Write, r: &ResultsFile, run_dir: &Path) -> Result<()> {
    let b = &r.benchmark;
    writeln!(
        out,
        "{} — {} {} ({} protocol, {} folds), benchmark {}",
        b.task,
        b.dataset,
        b.dataset_version,
        b.protocol,
        b.folds,
        &b.id[..19.min(b.id.len())]
    )?;
    writeln!(
        out,
        "  {:<28} {:>6} {:>8} {:>17} {:>8} {:>15} {:>10} {:>8}",
        "entry",
        "MW s",
        "accuracy",
        "95% CI (recording)",
        "macro-F1",
        "per fold",
        "p50 ms",
        "fit s"
    )?;
    for e in &r.entries {
        let s = &e.scores;
        let lat = e
            .timing
            .latency
            .as_ref()
            .map_or("—".to_string(), |l| format!("{:.4}", l.total_p50_ms));
        let fit = if e.timing.fit_s.is_empty() {
            "—".to_string()
        } else {
            format!("{:.1}", e.timing.fit_s.iter().sum::<f64>())
        };
        writeln!(
            out,
            "  {:<28} {:>6} {:>7.2}% {:>7.2}–{:>6.2} % {:>8.3} {:>7.2} ± {:>5.2} {:>10} {:>8}",
            e.name,
            e.window_s,
            100.0 * s.pooled.accuracy,
            100.0 * s.ci.accuracy.lo,
            100.0 * s.ci.accuracy.hi,
            s.pooled.macro_f1,
            100.0 * s.fold_accuracy_mean,
            100.0 * s.fold_accuracy_std,
            lat,
            fit
        )?;
        for v in &e.variants {
            writeln!(
                out,
                "    variant {:<36} {:>7.2}%  macro-F1 {:.3}",
                v.name,
                100.0 * v.pooled.accuracy,
                v.pooled.macro_f1
            )?;
        }
    }
    writeln!(
        out,
        "  predictions and results.json in {}",
        run_dir.display()
    )?;
    Ok(())
}
