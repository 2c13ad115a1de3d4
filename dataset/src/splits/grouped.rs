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

use super::rng::{tag, SplitRng};
use super::{clock_span, pick_validation, Assignment, Segment, SplitParams, Underpopulated};
use crate::error::Result;
use crate::manifest::{Manifest, SensorKind};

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
) -> Result<Assignment> {
    let k = params.folds;
    let segments = labelled_segments(manifest, clock);
    // Groups: recording -> (segment indices, per-class time).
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
    let group_list: Vec<(Vec<usize>, usize, i64)> = groups
        .into_values()
        .map(|(segs, per_class)| {
            let (class, _) = per_class
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(&a.0)))
                .expect("at least one class");
            (segs, class, per_class.iter().sum())
        })
        .collect();

    let mut group_fold = vec![0usize; group_list.len()];
    let mut class_time = vec![vec![0i64; manifest.classes.len()]; k];
    let mut fold_time = vec![0i64; k];
    let mut underpopulated = Vec::new();
    for (c, class) in manifest.classes.iter().enumerate() {
        let mut members: Vec<usize> = (0..group_list.len())
            .filter(|&g| group_list[g].1 == c)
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
        members.sort_by_key(|&g| std::cmp::Reverse(group_list[g].2));
        for g in members {
            let f = (0..k)
                .min_by_key(|&f| (class_time[f][c], fold_time[f], f))
                .expect("k >= 2");
            group_fold[g] = f;
            class_time[f][c] += group_list[g].2;
            fold_time[f] += group_list[g].2;
        }
    }
    let mut fold_of = vec![0usize; segments.len()];
    for (g, (segs, _, _)) in group_list.iter().enumerate() {
        for &i in segs {
            fold_of[i] = group_fold[g];
        }
    }
    let mut validation = vec![vec![false; segments.len()]; k];
    for (f, mask) in validation.iter_mut().enumerate() {
        for c in 0..manifest.classes.len() {
            let candidates: Vec<(usize, i64)> = (0..group_list.len())
                .filter(|&g| group_fold[g] != f && group_list[g].1 == c)
                .map(|g| (g, group_list[g].2))
                .collect();
            let mut rng = SplitRng::stream(params.seed, &[tag("gval"), f as u64, c as u64]);
            for g in pick_validation(candidates, params.validation_fraction, &mut rng) {
                for &i in &group_list[g].0 {
                    mask[i] = true;
                }
            }
        }
    }
    Ok((segments, fold_of, validation, underpopulated))
}
