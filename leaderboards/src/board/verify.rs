//! Checking a whole board ([`verify`]): its content hash, every entry's level against its
//! signed attempts, every stored prediction file's hash, every entry's scores re-computed
//! from its stored file against the task's truth, and the comparisons re-derived. Every
//! write starts from a board that passes these checks ([`open_verified`]): adding the
//! figures a board predates ([`rescore`], and every [`super::submit`]) and recording a
//! reproduction attempt ([`record_reproduction`]).

use std::path::Path;

use super::attempts::{add_attempt, check_levels, migrate_levels};
use super::commit::{stale_files, swap, tidy, Against, Writer};
use super::comparisons::{comparisons, rederive, stored_are};
use super::reference::is_baseline;
use super::{read_hashed, rescore_file, Actor, Attempt, BoardEntry, BoardFile, BOARD_JSON};
use crate::error::{Error, Result};
use crate::results::{BenchmarkInfo, Scores};
use crate::seeds::seed_groups;
use crate::truth::Truth;

/// What [`verify`] checked on a board that passed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VerifyReport {
    /// Entries re-scored.
    pub entries: usize,
    /// The checks that passed, in words.
    pub checks: Vec<String>,
    /// What is not an error but worth saying: figures some entries predate, stale files.
    pub notes: Vec<String>,
}

/// Verifies the board in `board_dir` against `against` (derived by the caller from the
/// board's task): refuses the first inconsistency it finds, naming it. A figure an entry
/// predates (a metric added since it was scored) is no inconsistency, nor is a stale file
/// (left by a write that failed or was killed; the next write removes it): the report's
/// notes name them.
pub fn verify(board_dir: &Path, against: &Against) -> Result<VerifyReport> {
    let board = open_verified(board_dir, against)?;
    let mut notes: Vec<String> = crate::metrics::ALL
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
    let old_f1 = board
        .entries
        .iter()
        .filter(|e| e.scores.predates_fixed_labels())
        .count();
    if old_f1 > 0 {
        notes.push(format!(
            "{old_f1} entr{} predate macro-F1 intervals over the test truth's classes \
             (terrabench leaderboard rescore re-derives them from the stored predictions)",
            if old_f1 == 1 { "y" } else { "ies" }
        ));
    }
    if board.references.is_none() && !board.comparisons.is_empty() {
        notes.push(
            "the paired comparisons predate comparing models over their seeds with a reference \
             chosen without the test side and Holm-adjusted p-values (terrabench leaderboard \
             rescore re-derives them; they are not rendered until then)"
                .into(),
        );
    }
    for path in stale_files(board_dir, &board)? {
        notes.push(format!(
            "stale file {} (no entry names it: left by a write that failed or was killed; \
             the next write to the board removes it)",
            path.display()
        ));
    }
    Ok(VerifyReport {
        entries: board.entries.len(),
        checks: vec![
            "board.json content matches its hash".into(),
            format!(
                "every level is the one the attempts signed by a key in {} give",
                against.keys.dir().display()
            ),
            "every stored prediction file matches its hash".into(),
            "every entry's scores equal the ones its predictions give against the task's truth"
                .into(),
            "the paired comparisons equal the ones the stored predictions give".into(),
        ],
        notes,
    })
}

/// The board in `board_dir`, checked whole: its content hash, its benchmark, every level,
/// every stored file and figure, the comparisons ([`check_whole`]).
pub(super) fn open_verified(board_dir: &Path, against: &Against) -> Result<BoardFile> {
    let board = open_for(board_dir, against.benchmark)?;
    check_whole(board_dir, &board, against)?;
    Ok(board)
}

/// Every check of [`verify`] but the content hash, on `board` (read from `board_dir`).
fn check_whole(board_dir: &Path, board: &BoardFile, against: &Against) -> Result<()> {
    check_levels(board, against.keys, &board_dir.join(BOARD_JSON))?;
    for e in &board.entries {
        rescored(board_dir, e, against.truths)?;
    }
    if !stored_are(board, &comparisons(board_dir, board, against.truths)?) {
        return Err(Error::rejected(format!(
            "{}: the paired comparisons or their references differ from the ones the stored \
             predictions and the declared baseline give",
            board_dir.join(BOARD_JSON).display()
        )));
    }
    Ok(())
}

/// Brings the board in `board_dir` up to date without changing a stored figure: every
/// figure its entries predate added from their stored prediction files (each entry checked
/// as [`verify`] checks it), every level record of an older board kept as an unsigned
/// attempt ([`migrate_levels`]), and the recorded task text hash set to `task_sha256`
/// when it differs (the binding is the benchmark id, checked by the caller), and the
/// comparisons re-derived when they predate comparing models over their seeds (or a figure
/// they read was just added). Each is recorded in the history (`rescore`, `migrate`,
/// `rebind`, `compare`); returns the entries whose figures or levels changed (none, no
/// rebind and no new comparisons: nothing written). Call under the board's lock.
pub fn rescore(
    board_dir: &Path,
    against: &Against,
    task_sha256: Option<&str>,
    writer: &mut Writer,
) -> Result<Vec<String>> {
    let mut board = open_for(board_dir, against.benchmark)?;
    let migrated = migrate_levels(&mut board, against.keys);
    check_whole(board_dir, &board, against)?;
    tidy(board_dir, &board)?;
    if !migrated.is_empty() {
        board.record("migrate", migrated.clone(), &writer.actor);
    }
    let mut names = fill_figures(board_dir, &mut board, against.truths, &writer.actor)?;
    let compared = rederive(board_dir, &mut board, against.truths)?;
    if compared {
        board.record("compare", Vec::new(), &writer.actor);
    }
    let rebind = match (task_sha256, board.task.as_mut()) {
        (Some(sha), Some(t)) if t.sha256 != sha => {
            t.sha256 = sha.to_string();
            true
        }
        _ => false,
    };
    if rebind {
        board.record("rebind", Vec::new(), &writer.actor);
    }
    for n in migrated {
        if !names.contains(&n) {
            names.push(n);
        }
    }
    if !names.is_empty() || rebind || compared {
        swap(board_dir, &mut board, writer)?;
    }
    Ok(names)
}

/// Gives every entry of `board` that lacks a figure, or whose macro-F1 interval predates
/// the fixed label set, the scores its stored predictions give (checked to equal every
/// figure it stores but that interval) and records that in the history; returns the
/// entries' names.
pub(super) fn fill_figures(
    board_dir: &Path,
    board: &mut BoardFile,
    truths: &[Truth],
    actor: &Actor,
) -> Result<Vec<String>> {
    let mut names = Vec::new();
    for e in &mut board.entries {
        let m = &e.scores.pooled;
        if m.figures.missing().next().is_some() || e.scores.predates_fixed_labels() {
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
        // Neither hash is printed: the file's would make an edit of board.json pass.
        return Err(reject(format!(
            "{} does not match the sha256 board.json records for it (replaced or edited \
             since it was stored): restore the board from version control",
            path.display()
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

/// Adds `attempt` to entry `name` of the board in `board_dir` (checked whole first), sets
/// the entry's level to what its signed attempts give and records it in the history.
/// Refused when the entry's prediction file is no longer `predictions_sha256`, the one
/// the attempt was compared with (the entry was replaced meanwhile). Call under the
/// board's lock.
pub fn record_reproduction(
    board_dir: &Path,
    against: &Against,
    name: &str,
    predictions_sha256: &str,
    attempt: Attempt,
    writer: &mut Writer,
) -> Result<()> {
    let mut board = open_verified(board_dir, against)?;
    tidy(board_dir, &board)?;
    if board
        .entries
        .iter()
        .any(|e| e.name == name && e.predictions_sha256 != predictions_sha256)
    {
        return Err(Error::rejected(format!(
            "{}: entry {name:?} was replaced while it was reproduced: reproduce it again",
            board_dir.display()
        )));
    }
    add_attempt(&mut board, against.keys, name, attempt)?;
    board.record("reproduce", vec![name.to_string()], &writer.actor);
    swap(board_dir, &mut board, writer)
}

/// Sets (or, with `None`, removes) the baseline the board in `board_dir` declares (checked
/// whole first) and re-derives its comparisons; recorded in the history (`baseline`). A
/// baseline that names no model on the board is refused. Call under the board's lock.
pub fn set_baseline(
    board_dir: &Path,
    against: &Against,
    baseline: Option<&str>,
    writer: &mut Writer,
) -> Result<()> {
    let mut board = open_verified(board_dir, against)?;
    tidy(board_dir, &board)?;
    fill_figures(board_dir, &mut board, against.truths, &writer.actor)?;
    if let Some(b) = baseline {
        let groups = seed_groups(&board.entries);
        if !groups.iter().any(|g| is_baseline(g, b)) {
            let models: Vec<&str> = groups.iter().map(|g| g.name.as_str()).collect();
            return Err(Error::rejected(format!(
                "{}: no model {b:?} on the board (its models: {})",
                board_dir.join(BOARD_JSON).display(),
                models.join(", ")
            )));
        }
    }
    board.baseline = baseline.map(str::to_string);
    rederive(board_dir, &mut board, against.truths)?;
    board.record(
        "baseline",
        baseline.map(|b| vec![b.to_string()]).unwrap_or_default(),
        &writer.actor,
    );
    swap(board_dir, &mut board, writer)
}
