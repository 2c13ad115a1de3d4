//! `leaderboard submit RUN_DIR --board DIR`: a run's entries re-scored against the
//! board's task and added to the board, under its lock.

use std::io::Write;

use anyhow::{Context, Result};
use terrabench_core::output::{refuse_inputs, TargetLock};
use terrabench_leaderboards::board::{submit, BoardFile};

use crate::cli::SubmitArgs;

/// Runs `leaderboard submit`.
pub(super) fn run(a: &SubmitArgs, out: &mut dyn Write) -> Result<()> {
    let checked = super::Checked::of(&a.board, &a.task)?;
    let mut inputs = checked.task.inputs();
    inputs.push(&a.run);
    refuse_inputs(&a.board, &inputs)?;
    // Updated in place: wait for other submissions to this board to finish, then read it
    // again (they may have changed it) and check it whole before building on it.
    let _lock = TargetLock::acquire(&a.board)?;
    let before = BoardFile::open(&a.board)?.entries.len();
    let report = submit(
        &a.board,
        &a.run,
        &checked.against(),
        a.replace,
        &mut super::writer(),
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
