//! The grouped protocol: whole recordings as groups, stratified group k-fold.
//!
//! A recording's segments are its labelled spans within the clock sensor's coverage; its
//! class (for stratification) is the class labelling most of its time. Per class, the
//! recordings are shuffled with stream `(seed, "group", class)`, stably sorted by
//! duration (longest first) and each given to the fold holding the least time of that
//! class so far (ties: least time overall, then lowest index). A class with fewer
//! recordings than folds is reported as underpopulated: some folds test it without
//! training on it. Validation: per fold and class with two or more training recordings,
//! whole recordings chosen with stream `(seed, "gval", fold, class)` until about the
//! validation fraction of that class's training time (at least one, never all).
//! Recordings that share raw samples ([`super::shared`]) are one group.

use std::collections::BTreeMap;

use super::shared::{self, Unit};
use super::{clock_span, Assignment, Segment, SplitParams, Underpopulated};
use crate::duplicates::SharedPair;
use crate::error::Result;
use crate::manifest::{Manifest, SensorKind};
use terrabench_core::rng::{tag, SplitRng};

/// Every labelled span intersected with the clock sensor's coverage, in (recording,
/// time) order: whole recordings for single-label runs. The grouped protocol's segments,
/// and the time series of paper 000's unsupervised protocol.
pub fn labelled_segments(manifest: &Manifest, clock: SensorKind) -> Vec<Segment> {
    let mut segments = Vec::new();
    for label in &manifest.labels {
        let Some((first, end)) = clock_span(manifest, clock, &label.recording) else {
            continue;
        };
        let (start, stop) = (label.start_ns.max(first), label.end_ns.min(end));
        if stop > start {
            segments.push(Segment {
                recording: label.recording.clone(),
                start_ns: start,
                end_ns: stop,
                class: label.class.clone(),
            });
        }
    }
    segments
}

pub(crate) fn assign(
    manifest: &Manifest,
    clock: SensorKind,
    params: &SplitParams,
    pairs: &[SharedPair],
) -> Result<Assignment> {
    let segments = labelled_segments(manifest, clock);
    let groups = groups(manifest, &segments, pairs);
    let (group_fold, underpopulated) = assign_folds(manifest, &groups, params);
    let fold_of = shared::segment_folds(&groups, &group_fold, segments.len());
    let validation = shared::validation_masks(
        manifest,
        &groups,
        &group_fold,
        segments.len(),
        params,
        "gval",
    );
    Ok((segments, fold_of, validation, underpopulated))
}

/// The recordings of `segments` as groups, in the order of their (first) recording id;
/// recordings sharing content are one group. A group's class is the one labelling most
/// of its time (ties: the lower class index).
fn groups(manifest: &Manifest, segments: &[Segment], pairs: &[SharedPair]) -> Vec<Unit> {
    let leaders = shared::recording_leaders(manifest, pairs);
    let mut groups: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
    for (i, seg) in segments.iter().enumerate() {
        let key = leaders.get(&seg.recording).unwrap_or(&seg.recording);
        groups.entry(key.as_str()).or_default().push(i);
    }
    groups
        .into_values()
        .map(|members| Unit::new(manifest, segments, members))
        .collect()
}

/// Groups the grouped protocol deals: labelled recordings, those sharing content counted
/// once.
pub(crate) fn count_groups(manifest: &Manifest, pairs: &[SharedPair]) -> usize {
    let leaders = shared::recording_leaders(manifest, pairs);
    let keys: std::collections::BTreeSet<&str> = manifest
        .labels
        .iter()
        .map(|l| leaders.get(&l.recording).unwrap_or(&l.recording).as_str())
        .collect();
    keys.len()
}

/// The fold of each group: per class, shuffled, longest first, each to the fold with the
/// least time of that class so far; and the classes with fewer groups than folds.
fn assign_folds(
    manifest: &Manifest,
    groups: &[Unit],
    params: &SplitParams,
) -> (Vec<usize>, Vec<Underpopulated>) {
    let k = params.folds;
    let mut group_fold = vec![0usize; groups.len()];
    let mut class_time = vec![vec![0i64; manifest.classes.len()]; k];
    let mut fold_time = vec![0i64; k];
    let mut underpopulated = Vec::new();
    for (c, class) in manifest.classes.iter().enumerate() {
        let mut members: Vec<usize> = (0..groups.len())
            .filter(|&g| groups[g].class == c)
            .collect();
        if members.is_empty() {
            continue;
        }
        if members.len() < k {
            underpopulated.push(Underpopulated {
                class: class.clone(),
                groups: members.len(),
                folds: k,
            });
        }
        SplitRng::stream(params.seed, &[tag("group"), c as u64]).shuffle(&mut members);
        members.sort_by_key(|&g| std::cmp::Reverse(groups[g].time_ns));
        for g in members {
            let f = (0..k)
                .min_by_key(|&f| (class_time[f][c], fold_time[f], f))
                .expect("k >= 2");
            group_fold[g] = f;
            class_time[f][c] += groups[g].time_ns;
            fold_time[f] += groups[g].time_ns;
        }
    }
    (group_fold, underpopulated)
}
