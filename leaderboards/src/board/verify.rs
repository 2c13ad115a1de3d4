//! Checking a whole board ([`verify`]): its content hash, every stored prediction file's
//! hash, every entry's scores re-computed from its stored file against the task's truth,
//! and the comparisons re-derived; adding the figures a board predates from the same
//! re-scoring ([`rescore`], and every [`super::submit`]); and recording what a
//! reproduction found ([`record_reproduction`]).

use std::path::Path;

use super::submit::comparisons;
use super::{read_hashed, rescore_file, Actor, BoardEntry, BoardFile, Verification, BOARD_JSON};
use crate::error::{Error, Result};
use crate::results::{BenchmarkInfo, Scores};
use crate::truth::Truth;

/// What [`verify`] checked on a board that passed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VerifyReport {
    /// Entries re-scored.
    pub entries: usize,
    /// The checks that passed, in words.
    pub checks: Vec<String>,
    /// What is not an error but worth saying: figures some entries predate.
    pub notes: Vec<String>,
}

/// Verifies the board in `board_dir` against `benchmark` and `truths` (derived by the
/// caller from the board's task): refuses the first inconsistency it finds, naming it.
/// A figure an entry predates (a metric added since it was scored) is no inconsistency:
/// the report's notes name it.
pub fn verify(
    board_dir: &Path,
    benchmark: &BenchmarkInfo,
    truths: &[Truth],
) -> Result<VerifyReport> {
    let board = open_for(board_dir, benchmark)?;
    for e in &board.entries {
        rescored(board_dir, e, truths)?;
    }
    if comparisons(board_dir, &board.entries, truths)? != board.comparisons {
        return Err(Error::rejected(format!(
            "{}: the paired comparisons differ from the ones the stored predictions give",
            board_dir.join(BOARD_JSON).display()
        )));
    }
    let notes = crate::metrics::ALL
        .iter()
        .filter_map(|m| {
            let lacking = board
                .entries
                .iter()
                .filter(|e| e.scores.pooled.figure(m).is_none())
                .count();
            (lacking > 0).then(|| {
                format!(
                    "{lacking} entr{} predate the figure {} (terrabench leaderboard rescore \
                     adds it from the stored predictions)",
                    if lacking == 1 { "y" } else { "ies" },
                    m.id
                )
            })
        })
        .collect();
    Ok(VerifyReport {
        entries: board.entries.len(),
        checks: vec![
            "board.json content matches its hash".into(),
            "every stored prediction file matches its hash".into(),
            "every entry's scores equal the ones its predictions give against the task's truth"
                .into(),
            "the paired comparisons equal the ones the stored predictions give".into(),
        ],
        notes,
    })
}

/// Adds to the board in `board_dir` every figure its entries predate, from their stored
/// prediction files re-scored against `truths` (each entry checked as [`verify`] checks
/// it, so no stored figure changes), records it in the history (`rescore`, naming the
/// entries) and writes the board; returns those entries' names (none: nothing written).
pub fn rescore(
    board_dir: &Path,
    benchmark: &BenchmarkInfo,
    truths: &[Truth],
    actor: &Actor,
) -> Result<Vec<String>> {
    let mut board = open_for(board_dir, benchmark)?;
    let names = fill_figures(board_dir, &mut board, truths, actor)?;
    if !names.is_empty() {
        board.write(&board_dir.join(BOARD_JSON))?;
    }
    Ok(names)
}

/// Gives every entry of `board` that lacks a figure the scores its stored predictions
/// give (checked to equal every figure it stores) and records that in the history;
/// returns the entries' names.
pub(super) fn fill_figures(
    board_dir: &Path,
    board: &mut BoardFile,
    truths: &[Truth],
    actor: &Actor,
) -> Result<Vec<String>> {
    let mut names = Vec::new();
    for e in &mut board.entries {
        let m = &e.scores.pooled;
        if m.figures.missing().next().is_some() {
            e.scores = rescored(board_dir, e, truths)?;
            names.push(e.name.clone());
        }
    }
    if !names.is_empty() {
        board.record("rescore", names.clone(), actor);
    }
    Ok(names)
}

/// The board in `board_dir`, intact and for `benchmark`.
pub(super) fn open_for(board_dir: &Path, benchmark: &BenchmarkInfo) -> Result<BoardFile> {
    let board = BoardFile::open(board_dir)?;
    if board.benchmark.id != benchmark.id {
        return Err(Error::rejected(format!(
            "{}: the board is for benchmark {}; the task gives {} (the dataset, split or task \
             is another, or changed since)",
            board_dir.join(BOARD_JSON).display(),
            board.benchmark.id,
            benchmark.id
        )));
    }
    Ok(board)
}

/// Entry `e`'s scores re-computed from its stored prediction file (its hash checked)
/// against the truth of its window length; refused when a figure it stores differs.
fn rescored(board_dir: &Path, e: &BoardEntry, truths: &[Truth]) -> Result<Scores> {
    let at = board_dir.join(BOARD_JSON);
    let reject =
        |what: String| Error::rejected(format!("{}: entry {:?}: {what}", at.display(), e.name));
    let path = board_dir.join(&e.predictions);
    let (_, sha) = read_hashed(&path)?;
    if sha != e.predictions_sha256 {
        return Err(reject(format!(
            "{} hashes to {sha}, board.json says {}",
            path.display(),
            e.predictions_sha256
        )));
    }
    let truth = crate::truth::at(truths, e.window_s)
        .ok_or_else(|| reject(format!("no window length {} s in the task", e.window_s)))?;
    let (scores, difference) = rescore_file(truth, &path, &e.scores)?;
    if let Some((field, c, r)) = difference {
        return Err(reject(format!(
            "board.json says {field} = {c}, its stored predictions give {r}"
        )));
    }
    Ok(scores)
}

/// Sets entry `name`'s verification to what a reproduction found, and records it in the
/// board's history.
pub fn record_reproduction(
    board_dir: &Path,
    name: &str,
    verification: Verification,
    actor: &Actor,
) -> Result<()> {
    let mut board = BoardFile::open(board_dir)?;
    let entry = board
        .entries
        .iter_mut()
        .find(|e| e.name == name)
        .ok_or_else(|| Error::rejected(format!("the board has no entry {name:?}")))?;
    entry.verification = verification;
    board.record("reproduce", vec![name.to_string()], actor);
    board.write(&board_dir.join(BOARD_JSON))
}
