//! The board's paired comparisons: at each window length, the reference model
//! ([`super::reference`]: the declared baseline or the best by validation, never by test)
//! against every other model, each model over all its seeds ([`crate::seeds`]), on the
//! decisions re-derived from the stored prediction files (the clustered test of
//! [`crate::compare`], recordings as the units). The raw p-values of every comparison the
//! board shows, over all window lengths, are adjusted together by Holm's procedure
//! ([`crate::compare::holm`]); both are stored.

use std::collections::HashMap;
use std::path::Path;

use super::reference::{choose_reference, Reference};
use super::{BoardEntry, BoardFile};
use crate::bootstrap::{DEFAULT_RESAMPLES, DEFAULT_SEED};
use crate::compare::{compare_models, holm, Comparison, Side};
use crate::error::Result;
use crate::evaluate::{decisions, recording_groups};
use crate::seeds::{seed_groups, SeedGroup};
use crate::truth::{same_window, Truth};

/// What a board's comparisons are: the reference of each window length that has entries
/// (ascending window length) and the comparisons, Holm-adjusted together.
pub(super) type Derived = (Vec<Reference>, Vec<Comparison>);

/// The references and comparisons of `board` (its entries' prediction files under
/// `board_dir`, scored against `truths`).
pub(super) fn comparisons(
    board_dir: &Path,
    board: &BoardFile,
    truths: &[Truth],
) -> Result<Derived> {
    let mut truths: Vec<&Truth> = truths.iter().collect();
    truths.sort_by(|a, b| a.window_s.total_cmp(&b.window_s));
    let groups = seed_groups(&board.entries);
    let (mut references, mut out) = (Vec::new(), Vec::new());
    for truth in truths {
        let at: Vec<&BoardEntry> = board
            .entries
            .iter()
            .filter(|e| same_window(e.window_s, truth.window_s))
            .collect();
        if at.is_empty() {
            continue;
        }
        let models: Vec<SeedGroup> = groups
            .iter()
            .filter(|g| same_window(g.window_s, truth.window_s))
            .cloned()
            .collect();
        let reference = choose_reference(truth.window_s, board.baseline.as_deref(), &models, &at);
        if let Some(model) = reference.model() {
            out.extend(against_reference(board_dir, truth, &at, &models, model)?);
        }
        references.push(reference);
    }
    let adjusted = holm(
        &out.iter()
            .map(|c| c.clustered_mcnemar.p)
            .collect::<Vec<_>>(),
    );
    for (c, p) in out.iter_mut().zip(adjusted) {
        c.p_holm = Some(p);
    }
    Ok((references, out))
}

/// At `truth`'s window length, the model `reference` against every other of `models`
/// (best mean accuracy first), each over its seeds' decisions from the stored files of
/// `entries`.
fn against_reference(
    board_dir: &Path,
    truth: &Truth,
    entries: &[&BoardEntry],
    models: &[SeedGroup],
    reference: &str,
) -> Result<Vec<Comparison>> {
    let mut decided: HashMap<&str, Vec<Option<u16>>> = HashMap::new();
    for e in entries {
        let path = board_dir.join(&e.predictions);
        let set = crate::predictions::read(&path)?;
        decided.insert(
            &e.name,
            decisions(truth, &set, &path.display().to_string())?,
        );
    }
    let names = |g: &SeedGroup| g.seeds.iter().map(|s| s.entry.clone()).collect::<Vec<_>>();
    let seeds = |names: &[String]| -> Vec<&[Option<u16>]> {
        names
            .iter()
            .map(|n| decided[n.as_str()].as_slice())
            .collect()
    };
    let labels: Vec<u16> = truth.windows.iter().map(|w| w.label).collect();
    let groups = recording_groups(truth);
    let a = models
        .iter()
        .find(|g| g.name == reference)
        .expect("the reference is one of the models");
    let (a_names, mut out) = (names(a), Vec::new());
    let a_seeds = seeds(&a_names);
    for b in models.iter().filter(|g| g.name != reference) {
        let b_names = names(b);
        let b_seeds = seeds(&b_names);
        out.push(compare_models(
            Side {
                name: &a.name,
                entries: &a_names,
                seeds: &a_seeds,
            },
            Side {
                name: &b.name,
                entries: &b_names,
                seeds: &b_seeds,
            },
            truth.window_s,
            &labels,
            &groups,
            DEFAULT_RESAMPLES,
            DEFAULT_SEED,
        ));
    }
    Ok(out)
}

/// Sets `board`'s references and comparisons to what its entries give; whether they
/// changed.
pub(super) fn rederive(board_dir: &Path, board: &mut BoardFile, truths: &[Truth]) -> Result<bool> {
    let (references, comparisons) = comparisons(board_dir, board, truths)?;
    let changed =
        board.references.as_ref() != Some(&references) || board.comparisons != comparisons;
    board.references = Some(references);
    board.comparisons = comparisons;
    Ok(changed)
}

/// Whether `board`'s stored comparisons are what its entries give (`derived`); a board
/// written before models were compared over their seeds (no recorded references) has
/// comparisons of another kind, which `rescore` and `submit` re-derive.
pub(super) fn stored_are(board: &BoardFile, derived: &Derived) -> bool {
    match &board.references {
        Some(r) => (r, &board.comparisons) == (&derived.0, &derived.1),
        None => true,
    }
}
