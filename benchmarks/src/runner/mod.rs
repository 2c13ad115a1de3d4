//! The benchmark runner: from a task's windows to per-window predictions and scored
//! results. One engine for both forms of `bench` (a task file, or the flag form's ad-hoc
//! task) and for `demo`:
//!
//! - [`Prepared`]: the windows of one window length, cut once from every segment of the
//!   split (each segment is in exactly one test fold, and on exactly one side of every
//!   fold: an unlisted segment is an error), with each window's test fold, and the
//!   [`Truth`] they define;
//! - [`run_fold`] (in `fold.rs`): one model on one fold: features gathered by segment
//!   side, fitted on the training rows only (normalization inside the models, on those
//!   rows, which [`fit_rows`] rechecks against the split file before every fit), early
//!   stopping on the validation rows, predictions on the test rows;
//! - [`audit`]: the leakage checks that must pass before anything is scored;
//! - [`run`]: the run matrix (entries × folds) with sharding and [`units`] files;
//!   [`finalize`] scores them into `results.json` through
//!   `terrabench_leaderboards::evaluate`, the same scorer boards use; [`merge`] joins
//!   shards;
//! - [`columns`], [`export`] and [`score`]: a task's windows out (to Parquet, or to the
//!   Python package's arrays), external predictions back in.
//!
//! Every output (run directory, export, checkpoints) goes through [`write_output`], one
//! home for staging, locking and refusing to overwrite inputs.

pub mod audit;
pub mod columns;
pub mod export;
pub mod finalize;
pub mod fit_rows;
mod fold;
pub mod latency;
pub mod merge;
pub mod resume;
pub mod run;
pub mod score;
pub mod units;

use std::collections::HashMap;

use anyhow::{Context, Result};
use terrabench_core::output::{Output, OutputKind};
pub use terrabench_dataset::splits::Side;
use terrabench_dataset::splits::{Segment, SplitFile};
use terrabench_dataset::windows::{Window, WindowPlan, WindowSet, WindowSpec};
use terrabench_dataset::{Dataset, Manifest, SensorKind};
use terrabench_leaderboards::results::VariantScores;
use terrabench_leaderboards::scoring::score;
use terrabench_leaderboards::truth::{Truth, TruthWindow};
use terrabench_models::presets::FeatureKind;
use terrabench_models::FeatureMatrix;

pub use fold::{run_fold, FoldInputs, FoldOutput, ModelFactory, ModelSource};

use crate::featurize::Featurizer;
use crate::task::Task;

/// Writes an output of `kind` at `out` for a command reading `inputs`: claims it first
/// ([`Output::begin`]: locked, refused if it would replace an input or something that is
/// not an output of this kind), runs `write` on the staging folder, and publishes it only
/// when `write` succeeds.
pub fn write_output<T>(
    out: &std::path::Path,
    kind: OutputKind,
    inputs: &[&std::path::Path],
    force: bool,
    write: impl FnOnce(&std::path::Path) -> Result<T>,
) -> Result<T> {
    let output = Output::begin(out, kind, inputs, force)?;
    let value = write(output.stage())?;
    output.publish()?;
    Ok(value)
}

/// The windows of one window length over every segment of a split: what they are
/// (segment, recording, span, label, test fold), not their samples. The windows are cut
/// recording by recording ([`Task::each_recording`]), and so are their features
/// ([`features`]): nothing holds the dataset's samples.
pub struct Prepared {
    /// The strides fixed for the benchmark.
    pub plan: WindowPlan,
    /// Every segment of the split once, in fold order ([`SplitFile::segments`]): what
    /// windows' `segment` indices point into.
    pub segments: Vec<Segment>,
    /// Sensors every window carries (the task's), in the order of their window sets.
    pub sensors: Vec<SensorKind>,
    /// The windows, in segment order then time: window id = index.
    pub windows: Vec<Window>,
    /// Fewest samples any window has of each sensor (in [`Prepared::sensors`] order;
    /// 0 without windows): the length of a raw export's columns.
    pub min_samples: Vec<usize>,
    /// Test fold of each window.
    pub test_fold: Vec<u32>,
    /// Side of each segment in each fold: `sides[fold][segment]`.
    pub sides: Vec<Vec<Side>>,
}

impl Prepared {
    /// Cuts the windows of `window_s` of `task` (its stride, balancing and sensors).
    /// Every segment must be on exactly one side of every fold: a segment a fold does not
    /// list is refused, never taken as training data.
    pub fn new(task: &Task, window_s: f64) -> Result<Prepared> {
        let w = &task.file.windows;
        let segments = task.split.segments();
        let (sides, segment_test_fold) = fold_sides(&task.split, &segments)?;
        let spec = WindowSpec::from_seconds(window_s, w.stride_s, w.balancing);
        let mut p = Prepared::unfolded(task, &spec, segments)
            .with_context(|| format!("cutting windows of {window_s} s"))?;
        if p.windows.is_empty() {
            let longest = p.segments.iter().map(Segment::len_ns).max().unwrap_or(0);
            anyhow::bail!(
                "no window of {window_s} s fits in the split's segments (the longest is {} s{})",
                longest as f64 / 1e9,
                if (longest as f64 / 1e9) < window_s {
                    ": use a shorter window"
                } else {
                    "; windows that miss samples of a sensor are dropped"
                }
            );
        }
        p.test_fold = p
            .windows
            .iter()
            .map(|w| segment_test_fold[w.segment as usize])
            .collect();
        p.sides = sides;
        Ok(p)
    }

    /// The windows of `spec` over `segments` carrying the task's sensors, cut recording
    /// by recording from their stamps alone ([`Task::each_recording`]) and put in segment
    /// order, with no folds (`test_fold` and `sides` empty): what paper 000's
    /// unsupervised protocol scores, and the first step of [`Prepared::new`].
    pub fn unfolded(task: &Task, spec: &WindowSpec, segments: Vec<Segment>) -> Result<Prepared> {
        let plan = WindowPlan::for_manifest(&task.manifest, spec, &segments)?;
        plan.check_count(&task.manifest, &segments)?;
        let mut windows = Vec::new();
        let mut min_samples = vec![usize::MAX; task.sensors.len()];
        // Cutting needs the stamps only.
        let pass = Pass {
            stamps_only: true,
            unsegmented: false,
        };
        cut_each(
            task,
            &plan,
            &segments,
            &task.sensors,
            &|_| true,
            pass,
            |_, set| {
                let Some(set) = set else { return Ok(()) };
                windows.extend_from_slice(&set.windows);
                for i in 0..set.len() {
                    for (s, least) in min_samples.iter_mut().enumerate() {
                        *least = (*least).min(set.samples(i, s).len());
                    }
                }
                Ok(())
            },
        )?;
        // Recording by recording → segment order (stable: time order within each).
        windows.sort_by_key(|w| w.segment);
        if windows.is_empty() {
            min_samples.fill(0);
        }
        Ok(Prepared {
            plan,
            segments,
            sensors: task.sensors.clone(),
            windows,
            min_samples,
            test_fold: Vec::new(),
            sides: Vec::new(),
        })
    }

    /// Number of windows.
    pub fn len(&self) -> usize {
        self.windows.len()
    }

    /// True when there is no window ([`Prepared::new`] refuses that).
    pub fn is_empty(&self) -> bool {
        self.windows.is_empty()
    }

    /// Window rows on `side` of fold `fold` (position in the split's fold list).
    pub fn rows(&self, fold: usize, side: Side) -> Vec<usize> {
        let sides = &self.sides[fold];
        (0..self.windows.len())
            .filter(|&i| sides[self.windows[i].segment as usize] == side)
            .collect()
    }

    /// Calls `f(set, i, id)` for every window of the recordings `wanted` picks (by
    /// manifest index), recording by recording: `set` is the recording's window set and
    /// `i` the window's index in it, `id` its index in [`Prepared::windows`].
    pub fn each_window(
        &self,
        task: &Task,
        wanted: &dyn Fn(usize) -> bool,
        f: impl FnMut(&WindowSet, usize, usize) -> Result<()>,
    ) -> Result<()> {
        self.visit(task, wanted, None, f)
    }

    /// [`Prepared::each_window`] over every window, with `whole` (when given) also
    /// called for every recording of the dataset, those without windows too, loaded
    /// whole before its windows: one read of the dataset for the audit's content scan
    /// ([`audit::SampleHashing`]) and the windows' values or features.
    pub fn each_window_and_recording(
        &self,
        task: &Task,
        whole: Option<&mut dyn FnMut(&Dataset)>,
        f: impl FnMut(&WindowSet, usize, usize) -> Result<()>,
    ) -> Result<()> {
        self.visit(task, &|_| true, whole, f)
    }

    /// The pass of [`Prepared::each_window_and_recording`] over the recordings `wanted`
    /// picks.
    fn visit(
        &self,
        task: &Task,
        wanted: &dyn Fn(usize) -> bool,
        mut whole: Option<&mut dyn FnMut(&Dataset)>,
        mut f: impl FnMut(&WindowSet, usize, usize) -> Result<()>,
    ) -> Result<()> {
        // Next window id of each segment (all of a segment's windows are in one set).
        let mut next = vec![usize::MAX; self.segments.len()];
        for (id, w) in self.windows.iter().enumerate().rev() {
            next[w.segment as usize] = id;
        }
        let pass = Pass {
            stamps_only: false,
            unsegmented: whole.is_some(),
        };
        cut_each(
            task,
            &self.plan,
            &self.segments,
            &self.sensors,
            wanted,
            pass,
            |part, set| {
                if let Some(whole) = whole.as_mut() {
                    whole(part);
                }
                let Some(set) = set else { return Ok(()) };
                for (i, w) in set.windows.iter().enumerate() {
                    let id = next[w.segment as usize];
                    if self.windows.get(id) != Some(w) {
                        let rec = &task.manifest.recordings[w.recording as usize].id;
                        anyhow::bail!("recording {rec}: windows differ from the ones cut before");
                    }
                    next[w.segment as usize] += 1;
                    f(set, i, id)?;
                }
                Ok(())
            },
        )
    }

    /// The truth these windows define: every window is a test window of one fold.
    pub fn truth(&self, m: &Manifest, benchmark_id: &str, window_s: f64) -> Truth {
        Truth {
            benchmark_id: benchmark_id.to_string(),
            dataset_content_hash: m.content_hash.clone(),
            classes: m.classes.clone(),
            folds: self.sides.len(),
            window_s,
            windows: self
                .windows
                .iter()
                .zip(&self.test_fold)
                .enumerate()
                .map(|(id, (w, &fold))| TruthWindow {
                    id: id as u32,
                    fold,
                    recording: m.recordings[w.recording as usize].id.clone(),
                    start_ns: w.start_ns,
                    end_ns: w.end_ns,
                    label: w.class,
                })
                .collect(),
        }
    }
}

/// The features of extractor `kind` of every window of `p`, computed recording by
/// recording ([`Prepared::each_window`]) into their rows (window id = row), with the
/// featurizer that made them: the same matrix as over the whole dataset's window set,
/// holding one recording's samples at a time.
pub fn features(
    task: &Task,
    p: &Prepared,
    kind: FeatureKind,
) -> Result<(Featurizer, FeatureMatrix)> {
    features_and_recordings(task, p, kind, None)
}

/// [`features`], with `whole` (when given) called for every recording read
/// ([`Prepared::each_window_and_recording`]): the features and the audit's content scan
/// from one read of the dataset.
pub fn features_and_recordings(
    task: &Task,
    p: &Prepared,
    kind: FeatureKind,
    whole: Option<&mut dyn FnMut(&Dataset)>,
) -> Result<(Featurizer, FeatureMatrix)> {
    let mut f = Featurizer::for_manifest(kind, &task.manifest, &p.sensors, p.plan.length_ns)?;
    let width = f.width();
    let mut data = f.zero_rows(p.len())?;
    p.each_window_and_recording(task, whole, |set, i, id| {
        f.extract_into(set, i, &mut data[id * width..(id + 1) * width])
    })?;
    let x = FeatureMatrix::new(p.len(), width, data)?;
    Ok((f, x))
}

/// What a pass over a task's recordings ([`cut_each`]) reads.
#[derive(Clone, Copy)]
struct Pass {
    /// Decode only the stamps: enough to cut windows, not to read them.
    stamps_only: bool,
    /// Load the recordings no segment lies in too (a content scan hashes every one).
    unsegmented: bool,
}

/// Cuts the windows of `plan` in `segments` carrying `sensors`, one recording of `task`
/// at a time (those `wanted` picks by manifest index, and only those with a segment
/// unless `pass.unsegmented`; decoding only their stamps with `pass.stamps_only`), and
/// calls `f` with each recording loaded and its window set (`None` without a segment),
/// whose windows' `segment` indices point into `segments`.
fn cut_each(
    task: &Task,
    plan: &WindowPlan,
    segments: &[Segment],
    sensors: &[SensorKind],
    wanted: &dyn Fn(usize) -> bool,
    pass: Pass,
    mut f: impl FnMut(&Dataset, Option<&WindowSet>) -> Result<()>,
) -> Result<()> {
    let m = &task.manifest;
    let mut of_recording: Vec<Vec<usize>> = vec![Vec::new(); m.recordings.len()];
    for (i, seg) in segments.iter().enumerate() {
        let r = m.recording_index(&seg.recording).ok_or_else(|| {
            anyhow::anyhow!(
                "segment {seg} names recording {:?}, not in the dataset",
                seg.recording
            )
        })?;
        of_recording[r].push(i);
    }
    let wanted = |r: usize| (pass.unsegmented || !of_recording[r].is_empty()) && wanted(r);
    task.each_recording(&wanted, pass.stamps_only, |part, r| {
        let own = &of_recording[r];
        if own.is_empty() {
            return f(part, None);
        }
        let chosen: Vec<Segment> = own.iter().map(|&i| segments[i].clone()).collect();
        let mut set = plan.extract(part, &chosen, sensors)?;
        for w in &mut set.windows {
            w.segment = own[w.segment as usize] as u32;
        }
        f(part, Some(&set))
    })
}

/// The side of every segment (`segments`, the split's test lists in fold order) in every
/// fold, and each segment's test fold. A segment tested twice, listed twice in a fold, in
/// no test list, or in none of a fold's lists is an error naming the fold and segment.
fn fold_sides(split: &SplitFile, segments: &[Segment]) -> Result<(Vec<Vec<Side>>, Vec<u32>)> {
    let mut index: HashMap<&Segment, usize> = HashMap::with_capacity(segments.len());
    for (i, s) in segments.iter().enumerate() {
        if index.insert(s, i).is_some() {
            anyhow::bail!("split: segment {s} is in two test folds");
        }
    }
    let mut test_fold = vec![u32::MAX; segments.len()];
    let mut sides = Vec::with_capacity(split.folds.len());
    for fold in &split.folds {
        let mut side: Vec<Option<Side>> = vec![None; segments.len()];
        for (s, list) in [
            (Side::Train, &fold.train),
            (Side::Validation, &fold.validation),
            (Side::Test, &fold.test),
        ] {
            for seg in list {
                let Some(&i) = index.get(seg) else {
                    anyhow::bail!(
                        "split fold {}: {s} segment {seg} is in no fold's test list",
                        fold.index
                    );
                };
                if let Some(prev) = side[i].replace(s) {
                    anyhow::bail!(
                        "split fold {}: segment {seg} is in both {prev} and {s}",
                        fold.index
                    );
                }
                if s == Side::Test {
                    test_fold[i] = fold.index as u32;
                }
            }
        }
        let listed = side.iter().zip(segments).map(|(s, seg)| {
            s.ok_or_else(|| {
                anyhow::anyhow!(
                    "split fold {}: segment {seg} is in none of its train, validation and test \
                     lists (an unlisted segment is not training data)",
                    fold.index
                )
            })
        });
        sides.push(listed.collect::<Result<Vec<Side>>>()?);
    }
    Ok((sides, test_fold))
}

/// Named variants' decisions on a fold's test windows.
pub type Variants = Vec<(String, Vec<Option<u16>>)>;

/// One fold's test labels and its variants' decisions on those windows.
pub type FoldVariants = (Vec<u16>, Variants);

/// Pools each named variant over the folds (in fold order) and scores it: pooled metrics
/// and per-fold accuracy. The fusion ablation table of both `bench` forms.
pub fn variant_scores(folds: &[FoldVariants], classes: &[String]) -> Vec<VariantScores> {
    let mut names: Vec<&str> = Vec::new();
    for (_, variants) in folds {
        for (name, _) in variants.iter() {
            if !names.contains(&name.as_str()) {
                names.push(name);
            }
        }
    }
    names
        .into_iter()
        .map(|name| {
            let (mut truth, mut decided, mut fold_accuracy) = (Vec::new(), Vec::new(), Vec::new());
            for (labels, variants) in folds {
                if let Some((_, dec)) = variants.iter().find(|v| v.0 == name) {
                    let correct = labels
                        .iter()
                        .zip(dec)
                        .filter(|(t, d)| **d == Some(**t))
                        .count();
                    fold_accuracy.push(correct as f64 / labels.len().max(1) as f64);
                    truth.extend_from_slice(labels);
                    decided.extend_from_slice(dec);
                }
            }
            VariantScores {
                name: name.to_string(),
                pooled: score(classes, &truth, &decided),
                fold_accuracy,
            }
        })
        .collect()
}
