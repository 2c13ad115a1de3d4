//! `terrabench export TASK --out DIR [--features raw|NAME]`.

use std::io::Write;

use anyhow::Result;

use crate::cli::ExportArgs;
use crate::runner::export::export;
use crate::task::Task;

/// Runs `export`.
pub fn run(args: &ExportArgs, out: &mut dyn Write) -> Result<()> {
    let task = Task::open(&args.task)?;
    let window = args.window.index(&task)?;
    let summary = export(
        &task,
        &args.out,
        args.features.0,
        window,
        args.force.is_set(),
    )?;
    if args.json.is_set() {
        return super::print_json(out, &summary);
    }
    let t = &summary.task;
    writeln!(
        out,
        "exported {} (benchmark {}) to {}: MW {} s, {} features, {} folds, {:.1} MB in {:.2} s",
        t.task,
        t.benchmark_id,
        args.out.display(),
        t.window_s,
        t.features,
        t.folds.len(),
        summary.bytes as f64 / 1e6,
        summary.seconds
    )?;
    for f in &t.folds {
        writeln!(
            out,
            "  fold {}: train {} / validation {} / test {} windows",
            f.fold, f.train.1, f.validation.1, f.test.1
        )?;
    }
    for s in &t.skipped {
        writeln!(out, "  not exported: {s}")?;
    }
    writeln!(
        out,
        "  predict every fold's test windows, then: terrabench score {} --predictions FILE --out RUN_DIR",
        args.task.display()
    )?;
    Ok(())
}
