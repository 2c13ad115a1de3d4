//! `terrabench audit TASK`: the leakage checks of [`crate::runner::audit`].

use std::io::Write;

use anyhow::Result;

use crate::cli::AuditArgs;
use crate::runner::{audit::audit, run::prepare};
use crate::task::Task;

/// Runs `audit`.
pub fn run(args: &AuditArgs, out: &mut dyn Write) -> Result<()> {
    let task = Task::open(&args.task)?;
    let prepared = prepare(&task)?;
    let report = audit(&task, &prepared)?;
    if args.json.is_set() {
        return super::print_json(out, &report);
    }
    writeln!(
        out,
        "audit passed: {} (benchmark {})",
        task.file.name, report.benchmark_id
    )?;
    for c in &report.checks {
        writeln!(out, "  ok  {c}")?;
    }
    if let Some(a) = report.adjacency {
        writeln!(
            out,
            "  adjacency: {:.1} % of test partitions touch a training partition of the same \
             recording in their fold (the partition protocol's known optimism; reported, not \
             refused)",
            100.0 * a
        )?;
    }
    for s in &report.shared_content {
        writeln!(
            out,
            "  note {s}, on the same side of every fold (reported, not refused)"
        )?;
    }
    for w in &report.windows {
        let folds: Vec<String> = w
            .folds
            .iter()
            .map(|(a, b, c)| format!("{a}/{b}/{c}"))
            .collect();
        writeln!(
            out,
            "  MW {} s: {} windows; per fold train/validation/test {}",
            w.window_s,
            w.windows,
            folds.join(", ")
        )?;
    }
    Ok(())
}
