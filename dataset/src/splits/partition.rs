//! Paper 001's partition protocol (Vulpi et al. 2021, §III, Fig. 2, Table 1).
//!
//! Each labelled span, intersected with the clock sensor's coverage `[first, last +
//! period)`, is cut into consecutive partitions of `PW` nanoseconds from its start; an
//! incomplete tail is dropped. Folds: per class (in dataset order), the class's partitions
//! are shuffled with stream `(seed, "fold", class)` and dealt round-robin to folds,
//! continuing the deal where the previous class stopped, so every class is spread evenly
//! (stratified) and fold sizes differ by at most one. Validation: per fold and class,
//! whole training partitions chosen with stream `(seed, "val", fold, class)`.

use super::{clock_span, pick_validation, Assignment, Segment, SplitParams, Underpopulated};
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

pub(crate) fn assign(
    manifest: &Manifest,
    clock: SensorKind,
    pw_ns: i64,
    params: &SplitParams,
) -> Result<Assignment> {
    let segments = partitions(manifest, clock, pw_ns);
    let k = params.folds;
    let mut fold_of = vec![usize::MAX; segments.len()];
    let mut dealt = 0usize;
    let mut underpopulated = Vec::new();
    for (c, class) in manifest.classes.iter().enumerate() {
        let mut members: Vec<usize> = (0..segments.len())
            .filter(|&i| segments[i].class == *class)
            .collect();
        if members.len() < k {
            underpopulated.push(Underpopulated {
                class: class.clone(),
                groups: members.len(),
                folds: k,
            });
        }
        SplitRng::stream(params.seed, &[tag("fold"), c as u64]).shuffle(&mut members);
        for i in members {
            fold_of[i] = dealt % k;
            dealt += 1;
        }
    }
    let mut validation = vec![vec![false; segments.len()]; k];
    for (f, mask) in validation.iter_mut().enumerate() {
        for (c, class) in manifest.classes.iter().enumerate() {
            let candidates: Vec<(usize, i64)> = (0..segments.len())
                .filter(|&i| fold_of[i] != f && segments[i].class == *class)
                .map(|i| (i, segments[i].len_ns()))
                .collect();
            let mut rng = SplitRng::stream(params.seed, &[tag("val"), f as u64, c as u64]);
            for i in pick_validation(candidates, params.validation_fraction, &mut rng) {
                mask[i] = true;
            }
        }
    }
    Ok((segments, fold_of, validation, underpopulated))
}
