//! `leaderboard reproduce BOARD [--entry NAME]`: re-runs entries made by built-in presets
//! from their recipes (preset, training overrides) on the board's task, and checks that the
//! new prediction files are byte-identical to the stored ones (training on the CPU backend
//! is deterministic). Each re-run is an attempt added to the entry's list: reproduced
//! (byte-identical), reproduced within ε (every decision equal, probabilities within
//! [`EPSILON`]) or not reproduced, with who, when, at which code, on which machine and the
//! re-measured latency; signed with `--sign KEY`, it sets the entry's level when the key
//! is listed (`docs/trust.md`).

use std::io::Write;
use std::path::Path;

use anyhow::{bail, Context, Result};
use terrabench_core::output::TargetLock;
use terrabench_leaderboards::board::{
    attempt_message, record_reproduction, Attempt, BoardEntry, BoardFile, Reproduction, EPSILON,
};
use terrabench_leaderboards::entry_name::EntryName;
use terrabench_leaderboards::predictions::{differences, read};
use terrabench_leaderboards::results::{Recipe, ResultsFile};
use terrabench_models::presets::Preset;

use crate::cli::ReproduceArgs;
use crate::runner::run::{run as run_task, RunOptions};
use crate::task::{ModelSpec, Task};

/// Runs `leaderboard reproduce`.
pub(super) fn run(a: &ReproduceArgs, out: &mut dyn Write) -> Result<()> {
    let checked = super::Checked::of(&a.board, &a.task)?;
    let board = BoardFile::open(&a.board)?;
    let task = &checked.task;
    let chosen: Vec<&BoardEntry> = match &a.entry {
        Some(name) => {
            let e = board
                .entries
                .iter()
                .find(|e| &e.name == name)
                .with_context(|| format!("board {} has no entry {name:?}", a.board.display()))?;
            if e.recipe.is_none() {
                bail!(
                    "entry {name:?} has no recipe (external predictions or a model of one's \
                     own): it can be re-scored, not reproduced"
                );
            }
            vec![e]
        }
        None => board
            .entries
            .iter()
            .filter(|e| e.recipe.is_some())
            .collect(),
    };
    for entry in chosen {
        let mut attempt = reproduce(task, &a.board, entry)?;
        if let Some(key) = &a.sign {
            let message = attempt_message(&board.benchmark.id, entry, &attempt);
            let comment = format!(
                "terrabench reproduction of {}: {}",
                entry.name,
                attempt.verdict()
            );
            attempt.record_mut().signature = Some(terrabench_leaderboards::signing::sign(
                key, &message, &comment,
            )?);
        }
        let _lock = TargetLock::acquire(&a.board)?;
        record_reproduction(
            &a.board,
            &checked.against(),
            &entry.name,
            &entry.predictions_sha256,
            attempt.clone(),
            &mut super::writer(),
        )?;
        report(out, entry, &attempt)?;
    }
    super::rerender(&a.board)?;
    Ok(())
}

/// Re-runs `entry`'s recipe on `task` and compares its prediction file with the board's.
fn reproduce(task: &Task, board_dir: &Path, entry: &BoardEntry) -> Result<Attempt> {
    let recipe = entry.recipe.as_ref().expect("chosen entries have a recipe");
    let preset: Preset = recipe.preset.parse()?;
    let mut task = task_for(task, entry, recipe, preset)?;
    let tmp = tempfile::tempdir().context("creating a temporary run directory")?;
    let run_dir = tmp.path().join("run");
    let opts = RunOptions {
        latency_windows: 500,
        only: Some(vec![entry.name.clone()]),
        ..RunOptions::default()
    };
    task.path = None;
    let results = run_task(&task, &run_dir, &opts)?.expect("a whole run is scored");
    let new = results
        .entries
        .first()
        .context("the reproduction produced no entry")?;
    let (old_bytes, new_bytes) = (
        std::fs::read(board_dir.join(&entry.predictions))?,
        std::fs::read(run_dir.join(&new.predictions))?,
    );
    let mut done = Reproduction {
        at: crate::provenance::utc_now(),
        by: crate::provenance::user_at_host(),
        code_version: env!("TERRABENCH_CODE_VERSION").into(),
        machine: crate::provenance::hardware().cpu,
        latency: new.timing.latency.clone(),
        first_difference: None,
        max_difference: None,
        signature: None,
    };
    if old_bytes == new_bytes {
        return Ok(Attempt::Reproduced(done));
    }
    let (text, within) = difference(
        board_dir.join(&entry.predictions).as_path(),
        &run_dir.join(&new.predictions),
        recipe,
        &results,
        &mut done,
    )?;
    done.first_difference = Some(text);
    Ok(if within {
        Attempt::ReproducedWithinEpsilon(done)
    } else {
        Attempt::NotReproduced(done)
    })
}

/// The board's task with the entry's recipe as its only model, named so that the run's
/// entry has the board entry's name: the model is named the entry's name without its
/// window suffix (its seed suffix kept: one seed adds none).
fn task_for(task: &Task, entry: &BoardEntry, recipe: &Recipe, preset: Preset) -> Result<Task> {
    let mut file = task.file.clone();
    let multi_window = file.windows.length_s.len() > 1;
    let name = EntryName::parse(
        &entry.name,
        recipe.seed,
        multi_window.then_some(entry.window_s),
    );
    file.models = vec![ModelSpec {
        preset: preset.into(),
        name: Some(name.without_window().to_string()),
        max_epochs: recipe.max_epochs,
        learning_rate: recipe.learning_rate,
        seeds: recipe.seed.into_iter().collect(),
    }];
    let base_dir = task
        .path
        .as_deref()
        .and_then(Path::parent)
        .map_or_else(|| Path::new(".").to_path_buf(), Path::to_path_buf);
    Task::from_file(file, task.path.clone(), &base_dir)
}

/// Where the two prediction files differ, and whether the configuration did (in words),
/// and whether they are within ε: every decision equal and every probability within
/// [`EPSILON`] (the largest difference is set on `done`).
fn difference(
    old: &Path,
    new: &Path,
    recipe: &Recipe,
    results: &ResultsFile,
    done: &mut Reproduction,
) -> Result<(String, bool)> {
    let (a, b) = (read(old)?, read(new)?);
    let d = differences(&a, &b);
    let max = d.as_ref().map_or(0.0, |d| f64::from(d.max_probability));
    done.max_difference = Some(max);
    let within = d.as_ref().is_none_or(|d| d.decisions_equal) && max <= EPSILON;
    let mut what = d
        .map(|d| d.text)
        .unwrap_or_else(|| "the rows are equal; the files differ in their metadata".into());
    let config = results
        .entries
        .first()
        .and_then(|e| e.recipe.as_ref())
        .map(|r| r.config_sha256.clone());
    if config.as_deref() != Some(recipe.config_sha256.as_str()) {
        what.push_str(&format!(
            "; the preset's configuration differs (recorded {}, now {})",
            recipe.config_sha256,
            config.unwrap_or_default()
        ));
    }
    Ok((what, within))
}

/// One line on what `attempt` of `entry` gave.
fn report(out: &mut dyn Write, entry: &BoardEntry, attempt: &Attempt) -> Result<()> {
    let ms = |l: Option<&terrabench_leaderboards::results::Latency>| {
        l.map_or("—".to_string(), |l| format!("{:.4} ms", l.total_p50_ms))
    };
    let r = attempt.record();
    let signed = if r.signature.is_some() {
        "signed"
    } else {
        "unsigned: it does not change the entry's level"
    };
    match attempt {
        Attempt::Reproduced(_) => writeln!(
            out,
            "reproduced: {} (byte-identical predictions at {}; latency p50 {} here, {} \
             claimed; {signed})",
            entry.name,
            r.code_version,
            ms(r.latency.as_ref()),
            ms(entry.latency.as_ref())
        )?,
        Attempt::ReproducedWithinEpsilon(_) => writeln!(
            out,
            "reproduced within ε: {} (every decision equal, probabilities by at most {:.1e} \
             <= {EPSILON:e}; {signed}): {}",
            entry.name,
            r.max_difference.unwrap_or(0.0),
            r.first_difference.as_deref().unwrap_or("")
        )?,
        Attempt::NotReproduced(_) => writeln!(
            out,
            "not reproduced: {} ({signed}): {}",
            entry.name,
            r.first_difference.as_deref().unwrap_or("")
        )?,
    }
    Ok(())
}
