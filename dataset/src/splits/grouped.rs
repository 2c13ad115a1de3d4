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

use std::collections::BTreeMap;

use super::{clock_span, pick_validation, Assignment, Segment, SplitParams, Underpopulated};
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

/// A recording as a group: its segments (indices), majority class and labelled time.
struct Group {
    segments: Vec<usize>,
    class: usize,
    time_ns: i64,
}

pub(crate) fn assign(
    manifest: &Manifest,
    clock: SensorKind,
    params: &SplitParams,
) -> Result<Assignment> {
    let segments = labelled_segments(manifest, clock);
    let groups = groups(manifest, &segments);
    let (group_fold, underpopulated) = assign_folds(manifest, &groups, params);
    let mut fold_of = vec![0usize; segments.len()];
    for (g, group) in groups.iter().enumerate() {
        for &i in &group.segments {
            fold_of[i] = group_fold[g];
        }
    }
    let validation = validation_masks(manifest, &groups, &group_fold, segments.len(), params);
    Ok((segments, fold_of, validation, underpopulated))
}

/// The recordings of `segments` as groups, in recording-id order; a group's class is the
/// one labelling most of its time (ties: the lower class index).
fn groups(manifest: &Manifest, segments: &[Segment]) -> Vec<Group> {
    // Recording -> (segment indices, per-class time).
    let mut groups: BTreeMap<&str, (Vec<usize>, Vec<i64>)> = BTreeMap::new();
    for (i, seg) in segments.iter().enumerate() {
        let g = groups
            .entry(seg.recording.as_str())
            .or_insert_with(|| (Vec::new(), vec![0; manifest.classes.len()]));
        g.0.push(i);
        g.1[manifest
            .class_index(&seg.class)
            .expect("validated manifest")] += seg.len_ns();
    }
    groups
        .into_values()
        .map(|(segments, per_class)| {
            let (class, _) = per_class
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(&a.0)))
                .expect("at least one class");
            Group {
                segments,
                class,
                time_ns: per_class.iter().sum(),
            }
        })
        .collect()
}

/// The fold of each group: per class, shuffled, longest first, each to the fold with the
/// least time of that class so far; and the classes with fewer groups than folds.
fn assign_folds(
    manifest: &Manifest,
    groups: &[Group],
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

/// Per fold, the segments set aside for validation: whole training groups per class.
fn validation_masks(
    manifest: &Manifest,
    groups: &[Group],
    group_fold: &[usize],
    segments: usize,
    params: &SplitParams,
) -> Vec<Vec<bool>> {
    let mut validation = vec![vec![false; segments]; params.folds];
    for (f, mask) in validation.iter_mut().enumerate() {
        for c in 0..manifest.classes.len() {
            let candidates: Vec<(usize, i64)> = (0..groups.len())
                .filter(|&g| group_fold[g] != f && groups[g].class == c)
                .map(|g| (g, groups[g].time_ns))
                .collect();
            let mut rng = SplitRng::stream(params.seed, &[tag("gval"), f as u64, c as u64]);
            for g in pick_validation(candidates, params.validation_fraction, &mut rng) {
                for &i in &groups[g].segments {
                    mask[i] = true;
                }
            }
        }
    }
    validation
}
