//! `terrabench leaderboard init | submit | reproduce | verify | rescore | baseline | render
//! | doc-tables`.
//!
//! A board is bound to a task when it is created ([`init`]); every truth a submission,
//! verification or reproduction is checked against is derived from that task (its dataset
//! and split file, cut into windows here), never from a submission. A new board is
//! assembled in a staging folder and published whole; an existing board is checked whole
//! and updated in place under its lock, so concurrent submissions queue up instead of
//! losing each other's entries, and each update is all or nothing
//! (`terrabench_leaderboards::board`, "commit"). [`doc_tables`] reads boards only: it
//! rewrites the board tables of Markdown documents from them.

mod doc_tables;
mod init;
mod reproduce;
mod submit;

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use terrabench_core::hash::sha256_hex;
use terrabench_core::output::TargetLock;
use terrabench_leaderboards::board::{Against, BoardFile, Writer};
use terrabench_leaderboards::signing::Keyring;
use terrabench_leaderboards::truth::Truth;

use crate::cli::{
    BaselineArgs, BoardTask, KeygenArgs, LeaderboardAction, LeaderboardArgs, VerifyArgs,
};
use crate::runner::run::{prepare, truths};
use crate::task::Task;

/// Runs `leaderboard`.
pub fn run(args: &LeaderboardArgs, out: &mut dyn Write) -> Result<()> {
    match &args.action {
        LeaderboardAction::Init(a) => init::run(a, out),
        LeaderboardAction::Submit(a) => submit::run(a, out),
        LeaderboardAction::Reproduce(a) => reproduce::run(a, out),
        LeaderboardAction::Verify(a) => verify(a, out),
        LeaderboardAction::Rescore(a) => rescore(a, out),
        LeaderboardAction::Baseline(a) => baseline(a, out),
        LeaderboardAction::DocTables(a) => doc_tables::run(a, out),
        LeaderboardAction::Keygen(a) => keygen(a, out),
        LeaderboardAction::Render(a) => {
            let checked = Checked::of(&a.board, &a.task)?;
            let _lock = TargetLock::acquire(&a.board)?;
            terrabench_leaderboards::board::verify(&a.board, &checked.against())?;
            rerender(&a.board)?;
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

/// What a board command checks a board against: the board's task, its audited truths and
/// the listed keys.
struct Checked {
    task: Task,
    task_path: PathBuf,
    truths: Vec<Truth>,
    keys: Keyring,
}

impl Checked {
    /// The task the board in `board_dir` is bound to (`--task`, or the one it records),
    /// checked to give the board's benchmark id (the binding: `docs/trust.md`), its
    /// audited truths, and the keys of `--keys` (default: `keys` beside the board folder).
    fn of(board_dir: &Path, args: &BoardTask) -> Result<Checked> {
        let board = BoardFile::open(board_dir)?;
        let (task, task_path) = board_task(board_dir, &board, args.task.as_deref())?;
        let truths = audited_truths(&task)?;
        let keys_dir = args.keys.clone().unwrap_or_else(|| {
            let abs = std::path::absolute(board_dir).unwrap_or_else(|_| board_dir.into());
            abs.parent()
                .map_or_else(|| "keys".into(), |p| p.join("keys"))
        });
        let keys = Keyring::load(&keys_dir)?;
        Ok(Checked {
            task,
            task_path,
            truths,
            keys,
        })
    }

    fn against(&self) -> Against<'_> {
        Against {
            benchmark: &self.task.benchmark,
            truths: &self.truths,
            keys: &self.keys,
        }
    }

    /// `sha256:` of the task file's text now.
    fn task_text_sha256(&self) -> Result<String> {
        let text = std::fs::read(&self.task_path)
            .with_context(|| format!("reading {}", self.task_path.display()))?;
        Ok(sha256_hex(&text))
    }
}

/// The writer of a board change: the actor, and the kill points of a board write (armed
/// only in test builds).
fn writer<'a>() -> Writer<'a> {
    Writer::new(crate::provenance::actor())
        .observed(|step| crate::test_hooks::reached(crate::test_hooks::KillPoint::of_board(step)))
}

/// Runs `leaderboard verify`.
fn verify(a: &VerifyArgs, out: &mut dyn Write) -> Result<()> {
    let checked = Checked::of(&a.board, &a.task)?;
    let report = terrabench_leaderboards::board::verify(&a.board, &checked.against())?;
    writeln!(
        out,
        "board {} verified: {} entr{}",
        a.board.display(),
        report.entries,
        if report.entries == 1 { "y" } else { "ies" }
    )?;
    writeln!(
        out,
        "  ok  bound to task {} (its benchmark id is the board's)",
        checked.task_path.display()
    )?;
    for c in &report.checks {
        writeln!(out, "  ok  {c}")?;
    }
    let board = BoardFile::open(&a.board)?;
    if board
        .task
        .as_ref()
        .is_some_and(|t| t.sha256 != checked.task_text_sha256().unwrap_or_default())
    {
        writeln!(
            out,
            "  note  the task file's text changed since the board recorded it (same benchmark \
             id, so the binding holds; `terrabench leaderboard rescore` records the new text)"
        )?;
    }
    for n in &report.notes {
        writeln!(out, "  note  {n}")?;
    }
    Ok(())
}

/// Runs `leaderboard keygen`.
fn keygen(a: &KeygenArgs, out: &mut dyn Write) -> Result<()> {
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let (secret, public) = terrabench_leaderboards::signing::keygen(&a.out, &a.name)?;
    writeln!(
        out,
        "secret key {} (unencrypted, readable by you only: keep it off the repository and \
         shared disks)\npublic key {} (commit it to the boards' keys folder, e.g. \
         leaderboards/keys/, so its signatures count)",
        secret.display(),
        public.display()
    )?;
    Ok(())
}

/// The task a board is bound to (`given`, or the one it recorded, relative to the board
/// folder) and its path, checked to give the board's benchmark.
fn board_task(
    board_dir: &Path,
    board: &BoardFile,
    given: Option<&Path>,
) -> Result<(Task, PathBuf)> {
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
    Ok((task, path))
}

/// Runs `leaderboard rescore`: the figures the board's entries predate added from their
/// stored prediction files, old level records migrated and the task text recorded again,
/// under the board's lock, and the board rendered.
fn rescore(a: &VerifyArgs, out: &mut dyn Write) -> Result<()> {
    let checked = Checked::of(&a.board, &a.task)?;
    let _lock = TargetLock::acquire(&a.board)?;
    let names = terrabench_leaderboards::board::rescore(
        &a.board,
        &checked.against(),
        Some(&checked.task_text_sha256()?),
        &mut writer(),
    )?;
    rerender(&a.board)?;
    if names.is_empty() {
        writeln!(out, "board {}: no entry lacks a figure", a.board.display())?;
    } else {
        writeln!(
            out,
            "board {}: {} entries brought up to date from their stored predictions (figures \
             added, old level records kept as unsigned attempts; every stored figure \
             unchanged; recorded in the history): README.md and index.html rendered",
            a.board.display(),
            names.len()
        )?;
    }
    Ok(())
}

/// Runs `leaderboard baseline`: the declared baseline set (or removed) on the verified
/// board under its lock, its comparisons re-derived, and the board rendered.
fn baseline(a: &BaselineArgs, out: &mut dyn Write) -> Result<()> {
    let checked = Checked::of(&a.board, &a.task)?;
    let _lock = TargetLock::acquire(&a.board)?;
    let model = a.model.as_deref().filter(|_| !a.clear);
    terrabench_leaderboards::board::set_baseline(
        &a.board,
        &checked.against(),
        model,
        &mut writer(),
    )?;
    let board = rerender(&a.board)?;
    match model {
        Some(m) => writeln!(out, "board {}: baseline {m}", a.board.display())?,
        None => writeln!(out, "board {}: no baseline declared", a.board.display())?,
    }
    for r in board.references.iter().flatten() {
        writeln!(
            out,
            "  {}",
            r.sentence(|x| format!("{:.2}", x * 100.0)).replace('`', "")
        )?;
    }
    writeln!(
        out,
        "  {} comparisons, Holm-adjusted; README.md and index.html rendered",
        board.comparisons.len()
    )?;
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
