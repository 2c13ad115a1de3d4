//! `terrabench leaderboard init | submit | reproduce | verify | rescore | render |
//! doc-tables`.
//!
//! A board is bound to a task when it is created ([`init`]); every truth a submission,
//! verification or reproduction is checked against is derived from that task (its dataset
//! and split file, cut into windows here), never from a submission. A new board is
//! assembled in a staging folder and published whole; an existing board is updated in
//! place under its lock, so concurrent submissions queue up instead of losing each other's
//! entries, and every file is replaced atomically. [`doc_tables`] reads boards only: it
//! rewrites the board tables of Markdown documents from them.

mod doc_tables;
mod init;
mod reproduce;
mod submit;

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use terrabench_core::output::TargetLock;
use terrabench_leaderboards::board::BoardFile;
use terrabench_leaderboards::truth::Truth;

use crate::cli::{LeaderboardAction, LeaderboardArgs, VerifyArgs};
use crate::runner::run::{prepare, truths};
use crate::task::Task;

/// Runs `leaderboard`.
pub fn run(args: &LeaderboardArgs, out: &mut dyn Write) -> Result<()> {
    match &args.action {
        LeaderboardAction::Init(a) => init::run(a, out),
        LeaderboardAction::Submit(a) => submit::run(a, out),
        LeaderboardAction::Reproduce(a) => reproduce::run(a, out),
        LeaderboardAction::Verify(a) => {
            let board = BoardFile::open(&a.board)?;
            let task = board_task(&a.board, &board, a.task.task.as_deref())?;
            let report = terrabench_leaderboards::board::verify(
                &a.board,
                &task.benchmark,
                &audited_truths(&task)?,
            )?;
            writeln!(
                out,
                "board {} verified: {} entr{}",
                a.board.display(),
                report.entries,
                if report.entries == 1 { "y" } else { "ies" }
            )?;
            for c in &report.checks {
                writeln!(out, "  ok  {c}")?;
            }
            for n in &report.notes {
                writeln!(out, "  note  {n}")?;
            }
            Ok(())
        }
        LeaderboardAction::Rescore(a) => rescore(a, out),
        LeaderboardAction::DocTables(a) => doc_tables::run(a, out),
        LeaderboardAction::Render(a) => {
            let board = BoardFile::open(&a.board)?;
            render(&a.board, &board)?;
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

/// The task a board is bound to (`given`, or the one it recorded, relative to the board
/// folder), checked to give the board's benchmark.
fn board_task(board_dir: &Path, board: &BoardFile, given: Option<&Path>) -> Result<Task> {
    let path: PathBuf = match (given, &board.task) {
        (Some(p), _) => p.to_path_buf(),
        (None, Some(t)) => board_dir.join(&t.path),
        (None, None) => bail!(
            "{}: the board records no task; pass --task TASK",
            board_dir.display()
        ),
    };
    let task =
        Task::open(&path).with_context(|| format!("the task of board {}", board_dir.display()))?;
    if task.benchmark.id != board.benchmark.id {
        bail!(
            "{}: the board is for benchmark {}; task {} gives {} (another dataset, split or \
             windows)",
            board_dir.display(),
            board.benchmark.id,
            path.display(),
            task.benchmark.id
        );
    }
    Ok(task)
}

/// Runs `leaderboard rescore`: the figures the board's entries predate, added from their
/// stored prediction files under the board's lock, and the board rendered.
fn rescore(a: &VerifyArgs, out: &mut dyn Write) -> Result<()> {
    let board = BoardFile::open(&a.board)?;
    let task = board_task(&a.board, &board, a.task.task.as_deref())?;
    let truths = audited_truths(&task)?;
    let _lock = TargetLock::acquire(&a.board)?;
    let names = terrabench_leaderboards::board::rescore(
        &a.board,
        &task.benchmark,
        &truths,
        &crate::provenance::actor(),
    )?;
    rerender(&a.board)?;
    if names.is_empty() {
        writeln!(out, "board {}: no entry lacks a figure", a.board.display())?;
    } else {
        writeln!(
            out,
            "board {}: figures added to {} entries from their stored predictions (every \
             stored figure unchanged; recorded in the history): README.md and index.html \
             rendered",
            a.board.display(),
            names.len()
        )?;
    }
    Ok(())
}

/// The audited truth of every window length of `task`.
fn audited_truths(task: &Task) -> Result<Vec<Truth>> {
    let prepared = prepare(task)?;
    crate::runner::audit::audit(task, &prepared)?;
    Ok(truths(task, &prepared))
}

/// Renders the board in `board_dir` from its `board.json`.
fn render(board_dir: &Path, board: &BoardFile) -> Result<()> {
    terrabench_leaderboards::render::render(board_dir, board)?;
    Ok(())
}

/// Reads the board in `dir` again (after an update) and renders it.
fn rerender(dir: &Path) -> Result<BoardFile> {
    let board = BoardFile::open(dir)?;
    render(dir, &board)?;
    Ok(board)
}
