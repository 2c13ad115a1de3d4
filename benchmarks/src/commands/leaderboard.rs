//! `terrabench leaderboard submit RUN_DIR --board DIR` and `leaderboard render DIR`.
//!
//! The truth a submission is re-scored against comes from the task (its dataset and split
//! file, cut into windows here), never from the submission.

use std::io::Write;

use anyhow::{Context, Result};
use terrabench_leaderboards::board::{submit, BoardFile};

use crate::cli::{LeaderboardAction, LeaderboardArgs};
use crate::runner::run::{prepare, read_run, reopen, truths};
use crate::task::Task;

/// Runs `leaderboard`.
pub fn run(args: &LeaderboardArgs, out: &mut dyn Write) -> Result<()> {
    match &args.action {
        LeaderboardAction::Submit(a) => {
            let task = match &a.task {
                Some(path) => Task::open(path)?,
                None => reopen(&read_run(&a.run)?)
                    .with_context(|| format!("reopening the task of {}", a.run.display()))?,
            };
            let prepared = prepare(&task)?;
            crate::runner::audit::audit(&task, &prepared)?;
            let truths = truths(&task, &prepared);
            let report = submit(&a.board, &a.run, &task.benchmark, &truths).with_context(|| {
                format!("submitting {} to {}", a.run.display(), a.board.display())
            })?;
            for name in &report.accepted {
                let how = if report.replaced.contains(name) {
                    "replaced"
                } else {
                    "accepted"
                };
                writeln!(out, "{how}: {name}")?;
            }
            writeln!(
                out,
                "board {}: README.md and index.html rendered",
                a.board.display()
            )?;
            Ok(())
        }
        LeaderboardAction::Render(a) => {
            let board = BoardFile::read(&a.board.join("board.json"))?;
            terrabench_leaderboards::render::render(&a.board, &board)?;
            writeln!(
                out,
                "rendered {} and {}",
                a.board.join("README.md").display(),
                a.board.join("index.html").display()
            )?;
            Ok(())
        }
    }
}
