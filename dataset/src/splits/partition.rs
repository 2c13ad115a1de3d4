//! Paper 001's partition protocol (Vulpi et al. 2021, §III, Fig. 2, Table 1).
//!
//! Each labelled span, intersected with the clock sensor's coverage `[first, last +
//! period)`, is cut into consecutive partitions of `PW` nanoseconds from its start; an
//! incomplete tail is dropped. Folds: per class (in dataset order), the class's partitions
//! are shuffled with stream `(seed, "fold", class)` and dealt round-robin to folds,
//! continuing the deal where the previous class stopped, so every class is spread evenly
//! (stratified) and fold sizes differ by at most one. Validation: per fold and class,
//! whole training partitions chosen with stream `(seed, "val", fold, class)`.
//!
//! Partitions that share raw samples with another recording's ([`super::shared`]) are
//! dealt, and chosen for validation, as one unit, so no copy of a shared block is tested
//! where another is fitted on.

use super::shared::{self, Unit};
use super::{clock_span, Assignment, Segment, SplitParams, Underpopulated};
use crate::duplicates::SharedPair;
use crate::error::Result;
use crate::manifest::{LabelInterval, Manifest, SensorKind};
use terrabench_core::rng::{tag, SplitRng};

/// Where the partitions of one label interval start and how many there are: the interval
/// intersected with the clock sensor's coverage, cut from its start.
fn label_partitions(
    manifest: &Manifest,
    clock: SensorKind,
    label: &LabelInterval,
    pw_ns: i64,
) -> Option<(i64, i64)> {
    let (first, end) = clock_span(manifest, clock, &label.recording)?;
    let start = label.start_ns.max(first);
    let stop = label.end_ns.min(end);
    Some((start, (stop - start).max(0) / pw_ns))
}

/// Partitions of `pw_ns` per class (dataset order), counted without cutting them, so
/// absurd parameters are refused before anything is allocated.
pub fn count_per_class(manifest: &Manifest, clock: SensorKind, pw_ns: i64) -> Vec<u64> {
    let mut counts = vec![0u64; manifest.classes.len()];
    for label in &manifest.labels {
        if let (Some((_, n)), Some(c)) = (
            label_partitions(manifest, clock, label, pw_ns),
            manifest.class_index(&label.class),
        ) {
            counts[c] += n as u64;
        }
    }
    counts
}

/// Cuts every labelled span into partitions of `pw_ns`, in (recording, time) order.
pub fn partitions(manifest: &Manifest, clock: SensorKind, pw_ns: i64) -> Vec<Segment> {
    let mut out = Vec::new();
    for label in &manifest.labels {
        let Some((start, n)) = label_partitions(manifest, clock, label, pw_ns) else {
            continue;
        };
        out.extend((0..n).map(|k| Segment {
            recording: label.recording.clone(),
            start_ns: start + k * pw_ns,
            end_ns: start + (k + 1) * pw_ns,
            class: label.class.clone(),
        }));
    }
    out
}

/// Deals units of partitions to folds and picks validation units (module docs); `pairs`
/// are the recordings that share content ([`super::shared`]).
pub(crate) fn assign(
    manifest: &Manifest,
    clock: SensorKind,
    pw_ns: i64,
    params: &SplitParams,
    pairs: &[SharedPair],
) -> Result<Assignment> {
    let segments = partitions(manifest, clock, pw_ns);
    let units: Vec<Unit> = shared::segment_units(manifest, &segments, pairs)
        .into_iter()
        .map(|members| Unit::new(manifest, &segments, members))
        .collect();
    let (unit_fold, underpopulated) = deal(manifest, &segments, &units, params.folds, params.seed);
    let fold_of = shared::segment_folds(&units, &unit_fold, segments.len());
    let validation =
        shared::validation_masks(manifest, &units, &unit_fold, segments.len(), params, "val");
    Ok((segments, fold_of, validation, underpopulated))
}

/// The fold of each unit: per class, the class's units shuffled with stream `(seed,
/// "fold", class)`, stably sorted largest first, each to the fold holding the fewest
/// partitions of that class so far (ties: fewest overall, then lowest index). With single
/// partitions this is the round-robin deal continuing where the previous class stopped.
fn deal(
    manifest: &Manifest,
    segments: &[Segment],
    units: &[Unit],
    k: usize,
    seed: u64,
) -> (Vec<usize>, Vec<Underpopulated>) {
    let mut unit_fold = vec![usize::MAX; units.len()];
    let mut class_count = vec![vec![0usize; manifest.classes.len()]; k];
    let mut fold_count = vec![0usize; k];
    let mut underpopulated = Vec::new();
    for (c, class) in manifest.classes.iter().enumerate() {
        let mut members: Vec<usize> = (0..units.len()).filter(|&u| units[u].class == c).collect();
        if members.len() < k {
            underpopulated.push(Underpopulated {
                class: class.clone(),
                groups: members.len(),
                folds: k,
            });
        }
        SplitRng::stream(seed, &[tag("fold"), c as u64]).shuffle(&mut members);
        members.sort_by_key(|&u| std::cmp::Reverse(units[u].members.len()));
        for u in members {
            let f = (0..k)
                .min_by_key(|&f| (class_count[f][c], fold_count[f], f))
                .expect("k >= 2");
            unit_fold[u] = f;
            for &i in &units[u].members {
                let ci = manifest
                    .class_index(&segments[i].class)
                    .expect("validated manifest");
                class_count[f][ci] += 1;
                fold_count[f] += 1;
            }
        }
    }
    (unit_fold, underpopulated)
}
