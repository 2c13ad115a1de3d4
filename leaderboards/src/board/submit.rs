//! Creating a board bound to a task ([`init`]) and adding a run's entries to it
//! ([`submit`]): each entry verified against the truth the caller derived from the board's
//! task, on a board that verifies whole, all or nothing ([`super::commit`]).

use std::path::{Component, Path, PathBuf};

use super::commit::{fresh_path, stage, swap, tidy, unstage, Against, Writer};
use super::comparisons::rederive;
use super::verify::{fill_figures, open_verified};
use super::{
    rank, read_hashed, rescore_file, Actor, BoardEntry, BoardFile, BoardTask, Verification,
    BOARD_JSON, RESULTS_JSON,
};
use crate::entry_name::EntryName;
use crate::error::{Error, Result};
use crate::results::{BenchmarkInfo, ResultsFile};
use crate::truth::Truth;

/// Writes a new, empty board for `benchmark`, bound to `task`, declaring `baseline` (the
/// reference model of its comparisons, [`super::Reference`]), into the folder
/// `board_dir` (which the caller created, empty). A baseline that could not name an entry
/// ([`EntryName::check`]) is refused.
pub fn init(
    board_dir: &Path,
    benchmark: &BenchmarkInfo,
    task: BoardTask,
    baseline: Option<&str>,
    actor: &Actor,
) -> Result<()> {
    if let Some(b) = baseline {
        EntryName::check("--baseline", b)?;
    }
    let mut board = BoardFile::new(benchmark.clone(), task);
    board.baseline = baseline.map(str::to_string);
    board.record("init", Vec::new(), actor);
    board.write(&board_dir.join(BOARD_JSON))
}

/// What [`submit`] did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SubmitReport {
    /// Every entry of the run, now on the board (in `results.json` order).
    pub accepted: Vec<String>,
    /// Those of them that replaced an entry of the same name.
    pub replaced: Vec<String>,
}

/// An entry of the run that passed verification, ready to be written.
struct Verified {
    entry: BoardEntry,
    bytes: Vec<u8>,
    /// Extension of its prediction file (`parquet` or `csv`).
    ext: String,
}

/// Verifies every entry of the run in `run_dir` against the benchmark and, when all pass,
/// adds them to the board in `board_dir` (made by [`init`]; a folder without a board is
/// refused, and so is a board that does not pass [`super::verify`]); render it afterwards
/// with [`crate::render::render`]. Call under the board's lock.
///
/// `against` comes from the caller, who derives it from the task, the dataset and the
/// split (trusted); its truths hold one [`Truth`] per window length. Each
/// entry's prediction file must hash to what `results.json` says, pass
/// [`crate::evaluate::evaluate`], and the scores `results.json` claims must equal the
/// recomputed ones exactly. All or nothing: when any entry is rejected nothing is written.
///
/// An entry name that `bench` and `score` would refuse ([`EntryName::check`]) is refused.
/// Accepted entries' prediction files are copied to `predictions/<stem>.<ext>` (the entry
/// name's [`EntryName::file_stem`] and the source's extension), or, when a replaced
/// entry's file has that name, beside it ([`super::commit`]). An entry of the same name
/// as one on the board is refused unless `replace`, which is recorded in the board's
/// history. Entries already on the board that predate a figure get it first, from their
/// stored prediction files (recorded as `rescore`, as [`super::rescore`] does). Entries
/// are ranked by pooled accuracy (ties by name), and the comparisons recomputed: at each
/// window length, the reference model against every other, each over its seeds, on
/// decisions re-derived from the stored prediction files ([`super::comparisons`]).
pub fn submit(
    board_dir: &Path,
    run_dir: &Path,
    against: &Against,
    replace: bool,
    writer: &mut Writer,
) -> Result<SubmitReport> {
    let results_path = run_dir.join(RESULTS_JSON);
    let results = ResultsFile::read(&results_path)?;
    let rp = results_path.display();
    if results.benchmark.id != against.benchmark.id {
        return Err(Error::rejected(format!(
            "{rp}: results.json is for benchmark {}; the task gives {} (another split, \
             dataset or task?)",
            results.benchmark.id, against.benchmark.id
        )));
    }
    let mut board = open_verified(board_dir, against)?;
    tidy(board_dir, &board)?;
    fill_figures(board_dir, &mut board, against.truths, &writer.actor)?;
    let mut verified: Vec<Verified> = Vec::new();
    for entry in &results.entries {
        let v = verify_entry(run_dir, &results, entry, against.truths)?;
        if !replace && board.entries.iter().any(|e| e.name == v.entry.name) {
            return Err(Error::rejected(format!(
                "{rp}: entry {:?} is already on the board; pass --replace to replace it \
                 (recorded in the board's history) or rename the entry",
                v.entry.name
            )));
        }
        let stem = EntryName::file_stem(&v.entry.name);
        let clash = verified
            .iter()
            .map(|v| &v.entry)
            .chain(board.entries.iter())
            .find(|e| e.name != v.entry.name && EntryName::file_stem(&e.name) == stem);
        if let Some(other) = clash {
            return Err(Error::rejected(format!(
                "{rp}: entry {:?}: its prediction file name {stem} is already used by entry \
                 {:?}; rename one",
                v.entry.name, other.name
            )));
        }
        verified.push(v);
    }
    let mut staged = Vec::new();
    let done = place(board_dir, &mut board, verified, writer, &mut staged).and_then(|report| {
        rederive(board_dir, &mut board, against.truths)?;
        let new: Vec<String> = report
            .accepted
            .iter()
            .filter(|n| !report.replaced.contains(n))
            .cloned()
            .collect();
        if !new.is_empty() {
            board.record("submit", new, &writer.actor);
        }
        if !report.replaced.is_empty() {
            board.record("replace", report.replaced.clone(), &writer.actor);
        }
        swap(board_dir, &mut board, writer)?;
        Ok(report)
    });
    if done.is_err() {
        unstage(board_dir, &staged);
    }
    done
}

/// Checks one entry of a run: its window length is the task's, its prediction file is
/// inside the run directory and unchanged since the run, and its claimed scores equal the
/// ones recomputed from the file against the truth.
fn verify_entry(
    run_dir: &Path,
    results: &ResultsFile,
    entry: &crate::results::EntryResult,
    truths: &[Truth],
) -> Result<Verified> {
    let rp = run_dir.join(RESULTS_JSON);
    let rp = rp.display();
    let name = &entry.name;
    let reject = |what: String| Error::rejected(format!("{rp}: entry {name:?}: {what}"));
    EntryName::check("its name", name).map_err(|e| {
        reject(format!(
            "{e}; bench and score refuse such a name too: rename the entry"
        ))
    })?;
    if results.entries.iter().filter(|e| e.name == *name).count() > 1 {
        return Err(reject("the run has two entries of this name".into()));
    }
    let truth = crate::truth::at(truths, entry.window_s).ok_or_else(|| {
        reject(format!(
            "window length {} s is not one of the task's ({:?})",
            entry.window_s,
            truths.iter().map(|t| t.window_s).collect::<Vec<_>>()
        ))
    })?;
    let (path, bytes, sha) = unchanged_predictions(run_dir, entry, &reject)?;
    let rel = Path::new(&entry.predictions);
    let (scores, difference) = rescore_file(truth, &path, &entry.scores)?;
    if let Some((at, c, r)) = difference {
        return Err(reject(format!(
            "results.json claims {at} = {c}, recomputed from the predictions: {r}"
        )));
    }
    // `predictions::read` accepted the file, so it ends in `.parquet` or `.csv`.
    let ext = rel
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    Ok(Verified {
        entry: BoardEntry {
            name: name.clone(),
            model: entry.model.clone(),
            window_s: entry.window_s,
            // Set when the file is placed on the board ([`place`]).
            predictions: String::new(),
            predictions_sha256: sha,
            scores,
            variants: entry.variants.clone(),
            latency: entry.timing.latency.clone(),
            model_size_bytes: entry.model_size_bytes,
            training_s: (!entry.timing.fit_s.is_empty()).then(|| entry.timing.fit_s.iter().sum()),
            validation_accuracy: mean_validation(&entry.validation_accuracy),
            provenance: results.provenance.clone(),
            recipe: entry.recipe.clone(),
            verification: Verification::Rescored,
            attempts: Vec::new(),
        },
        bytes,
        ext,
    })
}

/// The mean of the run's per-fold validation accuracies when every fold reported one
/// (the figure a board may choose its reference by: a claim of the run).
fn mean_validation(per_fold: &[Option<f64>]) -> Option<f64> {
    let v: Option<Vec<f64>> = per_fold.iter().copied().collect();
    v.filter(|v| !v.is_empty())
        .map(|v| v.iter().sum::<f64>() / v.len() as f64)
}

/// The prediction file of `entry` (its path, bytes and sha256), checked to be inside
/// `run_dir` and to hash to what `results.json` says; `reject` words a refusal.
fn unchanged_predictions(
    run_dir: &Path,
    entry: &crate::results::EntryResult,
    reject: &dyn Fn(String) -> Error,
) -> Result<(PathBuf, Vec<u8>, String)> {
    let rel = Path::new(&entry.predictions);
    if !rel
        .components()
        .all(|c| matches!(c, Component::Normal(_) | Component::CurDir))
    {
        return Err(reject(format!(
            "prediction file {:?} is not a path inside the run directory",
            entry.predictions
        )));
    }
    let path = run_dir.join(rel);
    let (bytes, sha) = read_hashed(&path)?;
    if sha != entry.predictions_sha256 {
        return Err(reject(format!(
            "{}: prediction file changed after the run (its sha256 is {sha}, results.json \
             says {})",
            path.display(),
            entry.predictions_sha256
        )));
    }
    Ok((path, bytes, sha))
}

/// Stages the verified entries' prediction files in the board folder under names no
/// stored file has ([`fresh_path`]; `staged` collects them) and puts the entries on the
/// board (replacing entries of the same name, whose attempts go with them), best pooled
/// accuracy first.
fn place(
    board_dir: &Path,
    board: &mut BoardFile,
    verified: Vec<Verified>,
    writer: &mut Writer,
    staged: &mut Vec<String>,
) -> Result<SubmitReport> {
    let mut report = SubmitReport::default();
    for mut v in verified {
        let stem = EntryName::file_stem(&v.entry.name);
        let (rel, write) = fresh_path(board_dir, &stem, &v.ext, &v.entry.predictions_sha256)?;
        if write {
            stage(board_dir, &rel, &v.bytes, writer)?;
            staged.push(rel.clone());
        }
        v.entry.predictions = rel;
        report.accepted.push(v.entry.name.clone());
        if let Some(old) = board.entries.iter_mut().find(|e| e.name == v.entry.name) {
            report.replaced.push(v.entry.name.clone());
            *old = v.entry;
        } else {
            board.entries.push(v.entry);
        }
    }
    rank(&mut board.entries);
    Ok(report)
}
