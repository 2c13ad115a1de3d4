//! `leaderboard submit RUN_DIR --board DIR`: a run's entries re-scored against the
//! board's task and added to the board, under its lock.

use std::io::Write;

use anyhow::{Context, Result};
use terrabench_core::output::{refuse_inputs, TargetLock};
use terrabench_leaderboards::board::{submit, BoardFile};

use crate::cli::SubmitArgs;

/// Runs `leaderboard submit`.
pub(super) fn run(a: &SubmitArgs, out: &mut dyn Write) -> Result<()> {
    let board = BoardFile::open(&a.board)?;
    let task = super::board_task(&a.board, &board, a.task.task.as_deref())?;
    let mut inputs = task.inputs();
    inputs.push(&a.run);
    refuse_inputs(&a.board, &inputs)?;
    let truths = super::audited_truths(&task)?;
    // Updated in place: wait for other submissions to this board to finish, then read it
    // again (they may have changed it).
    let _lock = TargetLock::acquire(&a.board)?;
    let before = BoardFile::open(&a.board)?.entries.len();
    let report = submit(
        &a.board,
        &a.run,
        &task.benchmark,
        &truths,
        a.replace,
        &crate::provenance::actor(),
    )
    .with_context(|| format!("submitting {} to {}", a.run.display(), a.board.display()))?;
    let after = super::rerender(&a.board)?.entries.len();
    for name in &report.accepted {
        let how = if report.replaced.contains(name) {
            "replaced"
        } else {
            "accepted"
        };
        writeln!(out, "{how} (re-scored): {name}")?;
    }
    writeln!(
        out,
        "board {} updated in place ({before} entries, now {after}; submit to a copy to try a \
         run without changing it): README.md and index.html rendered",
        a.board.display()
    )?;
    Ok(())
}
