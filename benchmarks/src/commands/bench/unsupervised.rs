//! `bench --model fmm-paper000|hmm-paper000`: paper 000's unsupervised protocol (Sec. III
//! and V): sliding windows of W samples over every recording, RMS log-ratio features,
//! the recordings concatenated into one time series, K clusters fitted by EM without
//! labels, clusters matched to classes by the Hungarian algorithm, and the error rate
//! against ground truth, before and after the posterior screen (τ = 0.7).
//!
//! No folds: clustering sees no labels, so the whole data is both fitted and scored (the
//! paper's protocol), whatever the split's protocol; the split file only pins the dataset.
//!
//! The series is scored in three orders ([`super::orderings`]), because the HMM's sticky
//! transitions reward a series whose terrain rarely changes: the recordings **sorted** by
//! id (the dataset's order; the paper's concatenation, few class changes), each recording
//! as **its own sequence** (only the real terrain changes inside runs), and, with
//! `--orderings N`, N seeded **random orderings** of the recordings (mean ± sd, with each
//! ordering's class-change count).

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use serde::Serialize;
use terrabench_dataset::splits::grouped::labelled_segments;
use terrabench_dataset::windows::{Balancing, WindowSpec};
use terrabench_models::mixture::Clustering;
use terrabench_models::presets::{FeatureKind, Preset};
use terrabench_models::FeatureMatrix;

use super::orderings::{class_changes, random_ordering, RecordingBlocks};
use crate::cli::BenchArgs;
use crate::featurize::Featurizer;
use crate::runner::latency::measure_latency_of;
use crate::runner::{features, Prepared};
use crate::task::Task;
use terrabench_leaderboards::results::Latency;
use terrabench_leaderboards::scoring::{mean_sd, score, Metrics};

#[derive(Debug, Serialize)]
struct Report {
    model: String,
    dataset: String,
    dataset_content_hash: String,
    split_hash: String,
    window_s: f64,
    window_samples: f64,
    stride_s: f64,
    windows: usize,
    recordings: usize,
    /// The recordings in the sorted (dataset) order: `orderings.per_ordering[].order`
    /// indexes this list.
    recording_ids: Vec<String>,
    /// Order of the series the top-level figures come from.
    order: &'static str,
    /// Class changes along that (sorted) series.
    class_changes: usize,
    /// Error over every window, each given its most probable cluster's class (sorted order).
    error_unscreened: f64,
    /// Error over the windows that pass the screen (posterior ≥ τ, not the outlier class).
    error_screened: f64,
    /// Fraction of windows the screen keeps.
    kept_fraction: f64,
    pooled_accuracy: f64,
    unscreened: Metrics,
    screened: Metrics,
    /// Each recording its own sequence (natural order, real transitions only).
    per_recording: SeriesScore,
    /// `--orderings N`: the series in N seeded random orderings of the recordings.
    #[serde(skip_serializing_if = "Option::is_none")]
    orderings: Option<OrderingsReport>,
    model_size_bytes: usize,
    latency: Latency,
    fit_s: f64,
    total_s: f64,
}

/// The figures of one fitted and scored series.
#[derive(Debug, Clone, Serialize)]
struct SeriesScore {
    /// Sequences the HMM is given (1 = the recordings concatenated).
    sequences: usize,
    /// Places where the true class changes between consecutive windows of a sequence.
    class_changes: usize,
    /// Accuracy over every window (1 − unscreened error).
    accuracy: f64,
    /// Error over the windows the τ screen keeps.
    error_screened: f64,
    /// Fraction of windows the screen keeps.
    kept_fraction: f64,
}

/// One random ordering's figures.
#[derive(Debug, Serialize)]
struct OrderingScore {
    /// Ordering number `i` (stream `["ordering", i]` of the seed).
    index: u64,
    /// The recordings in series order, as indices into `recording_ids`.
    order: Vec<usize>,
    #[serde(flatten)]
    score: SeriesScore,
}

/// Summary over the random orderings.
#[derive(Debug, Serialize)]
struct OrderingsReport {
    n: usize,
    seed: u64,
    accuracy_mean: f64,
    accuracy_sd: f64,
    error_screened_mean: f64,
    error_screened_sd: f64,
    kept_fraction_mean: f64,
    class_changes_mean: f64,
    class_changes_min: usize,
    class_changes_max: usize,
    per_ordering: Vec<OrderingScore>,
}

/// The windows' features and classes with the recording blocks they form.
struct Series<'a> {
    x: &'a FeatureMatrix,
    y: &'a [u16],
    blocks: RecordingBlocks,
    classes: &'a [String],
}

/// A fitted series: its scores and the model.
struct Scored {
    score: SeriesScore,
    unscreened: Metrics,
    screened: Metrics,
    model: Clustering,
}

impl Series<'_> {
    /// Fits a fresh `model` on the recordings in `order`, concatenated into one sequence
    /// or (`per_recording`) one sequence each, and scores it on the same windows.
    fn fit_and_score(
        &self,
        model: &Clustering,
        order: &[usize],
        per_recording: bool,
    ) -> Result<Scored> {
        let (rows, blocks) = self.blocks.series(order);
        let lengths = if per_recording {
            blocks.into_iter().filter(|&l| l > 0).collect()
        } else {
            vec![rows.len()]
        };
        let x = self.x.select_rows(&rows);
        let y: Vec<u16> = rows.iter().map(|&i| self.y[i]).collect();
        let mut model = model.clone();
        model.fit_sequences(&x, &y, &lengths, self.classes.len())?;
        let (proba, decided) = model.predict_sequences(&x, &lengths)?;
        let unscreened = score(self.classes, &y, &proba.argmax_rows());
        let kept: Vec<usize> = (0..y.len()).filter(|&i| decided[i].is_some()).collect();
        let screened = score(
            self.classes,
            &kept.iter().map(|&i| y[i]).collect::<Vec<_>>(),
            &kept.iter().map(|&i| decided[i]).collect::<Vec<_>>(),
        );
        let mut changes = 0;
        let mut at = 0;
        for &l in &lengths {
            changes += class_changes(&y[at..at + l]);
            at += l;
        }
        Ok(Scored {
            score: SeriesScore {
                sequences: lengths.len(),
                class_changes: changes,
                accuracy: unscreened.accuracy(),
                error_screened: 1.0 - screened.accuracy(),
                kept_fraction: kept.len() as f64 / y.len().max(1) as f64,
            },
            unscreened,
            screened,
            model,
        })
    }
}

/// Fits and scores `model` on `n` seeded random orderings of the series' recordings.
fn random_orderings(
    series: &Series,
    model: &Clustering,
    n: usize,
    seed: u64,
) -> Result<OrderingsReport> {
    let per_ordering = (0..n as u64)
        .map(|index| {
            let order = random_ordering(series.blocks.len(), seed, index);
            let score = series
                .fit_and_score(model, &order, false)
                .with_context(|| format!("ordering {index}"))?
                .score;
            Ok(OrderingScore {
                index,
                order,
                score,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let of = |f: fn(&SeriesScore) -> f64| {
        mean_sd(&per_ordering.iter().map(|o| f(&o.score)).collect::<Vec<_>>())
    };
    let (accuracy_mean, accuracy_sd) = of(|s| s.accuracy);
    let (error_screened_mean, error_screened_sd) = of(|s| s.error_screened);
    let changes = per_ordering.iter().map(|o| o.score.class_changes);
    Ok(OrderingsReport {
        n,
        seed,
        accuracy_mean,
        accuracy_sd,
        error_screened_mean,
        error_screened_sd,
        kept_fraction_mean: of(|s| s.kept_fraction).0,
        class_changes_mean: of(|s| s.class_changes as f64).0,
        class_changes_min: changes.clone().min().unwrap_or(0),
        class_changes_max: changes.max().unwrap_or(0),
        per_ordering,
    })
}

/// The windows of paper 000's protocol on `task`'s dataset (W-sample windows of every
/// labelled span of the clock sensor, no balancing, no folds) and their features, both
/// computed one recording at a time ([`Prepared::unfolded`], [`features`]): the
/// manifest, the window list and the feature matrix are held, never the dataset.
fn series_windows(
    task: &Task,
    kind: FeatureKind,
    window_s: f64,
    stride_s: f64,
) -> Result<(Prepared, Featurizer, FeatureMatrix)> {
    let clock = task
        .manifest
        .clock_sensor()
        .map(|s| s.kind)
        .context("dataset has no sensor")?;
    let segments = labelled_segments(&task.manifest, clock);
    let spec = WindowSpec::from_seconds(window_s, stride_s, Balancing::None);
    let p = Prepared::unfolded(task, &spec, segments)?;
    let (featurizer, x) = features(task, &p, kind).context("computing features")?;
    Ok((p, featurizer, x))
}

/// Runs the unsupervised protocol.
pub(super) fn run(
    args: &BenchArgs,
    split_path: &Path,
    preset: Preset,
    out: &mut dyn Write,
) -> Result<()> {
    let started = Instant::now();
    let kind = preset.features();
    // The flags' ad-hoc task: the dataset verified and the split checked against it, its
    // samples read one recording at a time from here on.
    let task = super::flags::ad_hoc_task(args, split_path, preset)?;
    let (split, m) = (&task.split, &task.manifest);
    let clock_hz = m.clock_sensor().map_or(1.0, |s| s.nominal_rate_hz);
    let (window_s, stride_s) =
        crate::task::default_window(preset, clock_hz, args.window_s, args.stride_s);
    let (p, mut featurizer, x) = series_windows(&task, kind, window_s, stride_s)?;
    let y: Vec<u16> = p.windows.iter().map(|w| w.class).collect();
    let series = Series {
        x: &x,
        y: &y,
        blocks: RecordingBlocks::new(&p.windows),
        classes: &m.classes,
    };
    super::orderings::check_orderings(args.orderings, series.blocks.len())?;
    let model = preset
        .clustering()
        .with_context(|| format!("{preset} is not a clustering preset"))?;

    // One time series: the recordings concatenated in the dataset's order (paper 000).
    let sorted: Vec<usize> = (0..series.blocks.len()).collect();
    let t = Instant::now();
    let fitted = series
        .fit_and_score(&model, &sorted, false)
        .with_context(|| format!("fitting {preset}"))?;
    let fit_s = t.elapsed().as_secs_f64();
    let per_recording = series
        .fit_and_score(&model, &sorted, true)
        .with_context(|| format!("fitting {preset} per recording"))?
        .score;
    let orderings = (args.orderings > 0)
        .then(|| random_orderings(&series, &model, args.orderings, args.ordering_seed))
        .transpose()?;
    let classifier = fitted.model.as_classifier();
    let latency = measure_latency_of(&mut featurizer, &task, &p, classifier, args.latency_windows)?;
    let report = Report {
        model: preset.to_string(),
        dataset: format!("{} {}", m.name, m.version),
        dataset_content_hash: m.content_hash.clone(),
        split_hash: split.split_hash.clone(),
        window_s,
        window_samples: window_s * clock_hz,
        stride_s,
        windows: y.len(),
        recordings: series.blocks.len(),
        recording_ids: series
            .blocks
            .recordings()
            .iter()
            .map(|&r| m.recordings[r as usize].id.clone())
            .collect(),
        order: "sorted recording ids, concatenated",
        class_changes: fitted.score.class_changes,
        error_unscreened: 1.0 - fitted.unscreened.accuracy(),
        error_screened: 1.0 - fitted.screened.accuracy(),
        kept_fraction: fitted.score.kept_fraction,
        pooled_accuracy: fitted.unscreened.accuracy(),
        unscreened: fitted.unscreened,
        screened: fitted.screened,
        per_recording,
        orderings,
        model_size_bytes: classifier.size_bytes(),
        latency,
        fit_s,
        total_s: started.elapsed().as_secs_f64(),
    };
    if args.json.is_set() {
        return super::super::print_json(out, &report);
    }
    print_text(out, &report)
}

fn print_text(out: &mut dyn Write, report: &Report) -> Result<()> {
    writeln!(
        out,
        "{} on {} (unsupervised), W = {:.0} samples ({:.2} s), stride {} s, {} windows of {} recordings",
        report.model,
        report.dataset,
        report.window_samples,
        report.window_s,
        report.stride_s,
        report.windows,
        report.recordings
    )?;
    writeln!(
        out,
        "  {} ({} class changes):",
        report.order, report.class_changes
    )?;
    writeln!(
        out,
        "    error, every window:       {:.2} %",
        100.0 * report.error_unscreened
    )?;
    writeln!(
        out,
        "    error after the τ screen:  {:.2} % on the {:.1} % of windows kept",
        100.0 * report.error_screened,
        100.0 * report.kept_fraction
    )?;
    let r = &report.per_recording;
    writeln!(
        out,
        "  each recording its own sequence ({} sequences, {} class changes): error {:.2} %, after the screen {:.2} % on {:.1} % kept",
        r.sequences,
        r.class_changes,
        100.0 * (1.0 - r.accuracy),
        100.0 * r.error_screened,
        100.0 * r.kept_fraction
    )?;
    if let Some(o) = &report.orderings {
        writeln!(
            out,
            "  {} random orderings (seed {}; {}–{} class changes, mean {:.1}): accuracy {:.2} ± {:.2} % (error {:.2} %), after the screen error {:.2} ± {:.2} %",
            o.n,
            o.seed,
            o.class_changes_min,
            o.class_changes_max,
            o.class_changes_mean,
            100.0 * o.accuracy_mean,
            100.0 * o.accuracy_sd,
            100.0 * (1.0 - o.accuracy_mean),
            100.0 * o.error_screened_mean,
            100.0 * o.error_screened_sd
        )?;
        for p in &o.per_ordering {
            writeln!(
                out,
                "    ordering {:>3}: {:>3} class changes, accuracy {:.2} %",
                p.index,
                p.score.class_changes,
                100.0 * p.score.accuracy
            )?;
        }
    }
    writeln!(
        out,
        "  latency per window p50 {:.4} ms (features {:.4} ms); fit {:.3} s; total {:.3} s",
        report.latency.total_p50_ms, report.latency.features_p50_ms, report.fit_s, report.total_s
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use terrabench_dataset::windows::WindowPlan;
    use terrabench_dataset::Dataset;

    #[test]
    fn windows_and_features_recording_by_recording_equal_the_in_memory_ones() {
        let tmp = tempfile::tempdir().unwrap();
        let task = crate::testing::tiny_task(tmp.path(), 1.0, 1.0, "");
        for preset in [Preset::FmmPaper000, Preset::HmmPaper000] {
            let clock_hz = task.manifest.clock_sensor().unwrap().nominal_rate_hz;
            let (window_s, stride_s) = crate::task::default_window(preset, clock_hz, None, None);
            let kind = preset.features();
            let (p, featurizer, x) = series_windows(&task, kind, window_s, stride_s).unwrap();
            // What `run` computed before, over the whole dataset loaded in memory.
            let ds = Dataset::open(&task.root).unwrap();
            let clock = ds.manifest.clock_sensor().unwrap().kind;
            let segments = labelled_segments(&ds.manifest, clock);
            let spec = WindowSpec::from_seconds(window_s, stride_s, Balancing::None);
            let plan = WindowPlan::new(&ds, &spec, &segments).unwrap();
            let mut whole = Featurizer::new(kind, &ds, plan.length_ns).unwrap();
            let set = plan.extract(&ds, &segments, whole.sensors()).unwrap();
            let x_whole = whole.matrix(&set).unwrap();
            assert!(set.len() > 10, "{} windows", set.len());
            assert!(p.windows == set.windows);
            assert_eq!(featurizer.sensors(), whole.sensors());
            assert_eq!((x.rows(), x.cols()), (x_whole.rows(), x_whole.cols()));
            assert!(x.as_slice() == x_whole.as_slice());
        }
    }
}
