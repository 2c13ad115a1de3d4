//! Per-window latency (paper 001 Table 3 revisited): feature generation + classification
//! of one window at a time, batch 1, on a one-thread pool, over windows spread evenly
//! through the set (their recordings read again, one at a time); p50 and p99 of each part.

use std::time::Instant;

use anyhow::Result;
use terrabench_dataset::windows::WindowSet;
use terrabench_leaderboards::results::Latency;
use terrabench_models::{Classifier, FeatureMatrix};

use super::Prepared;
use crate::featurize::Featurizer;
use crate::task::Task;

fn percentile_ms(sorted_ns: &[u64], q: f64) -> f64 {
    if sorted_ns.is_empty() {
        return 0.0;
    }
    let i = ((sorted_ns.len() - 1) as f64 * q).round() as usize;
    sorted_ns[i] as f64 / 1e6
}

/// Times `n` windows of `set` (spread evenly through it; at most all of them, so a huge
/// `n` allocates nothing more) through `featurizer` and `model`, single-threaded.
pub fn measure_latency(
    featurizer: &mut Featurizer,
    set: &WindowSet,
    model: &dyn Classifier,
    n: usize,
) -> Result<Latency> {
    single_threaded(|| {
        let mut timer = Timer::new(featurizer, model, n.min(set.len()));
        for i in spread(set.len(), n) {
            timer.time(set, i)?;
        }
        Ok(timer.finish())
    })
}

/// [`measure_latency`] on the windows of `p`, their recordings read one at a time (only
/// those holding a timed window).
pub fn measure_latency_of(
    featurizer: &mut Featurizer,
    task: &Task,
    p: &Prepared,
    model: &dyn Classifier,
    n: usize,
) -> Result<Latency> {
    let mut timed = vec![false; p.len()];
    let mut recordings = vec![false; task.manifest.recordings.len()];
    for i in spread(p.len(), n) {
        timed[i] = true;
        recordings[p.windows[i].recording as usize] = true;
    }
    single_threaded(|| {
        let mut timer = Timer::new(featurizer, model, n.min(p.len()));
        p.each_window(task, &|r| recordings[r], |set, i, id| match timed[id] {
            true => timer.time(set, i),
            false => Ok(()),
        })?;
        Ok(timer.finish())
    })
}

/// Runs `f` on a one-thread pool.
fn single_threaded<T: Send>(f: impl FnOnce() -> Result<T> + Send) -> Result<T> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()?
        .install(f)
}

/// `n` window indices (at most `len`) spread evenly through `0..len`.
fn spread(len: usize, n: usize) -> impl Iterator<Item = usize> {
    let n = n.min(len);
    let step = (len / n.max(1)).max(1);
    (0..len).step_by(step).take(n)
}

/// Per-window timings of features and classification.
struct Timer<'a> {
    featurizer: &'a mut Featurizer,
    model: &'a dyn Classifier,
    row: Vec<f32>,
    feat_ns: Vec<u64>,
    cls_ns: Vec<u64>,
    total_ns: Vec<u64>,
}

impl<'a> Timer<'a> {
    fn new(featurizer: &'a mut Featurizer, model: &'a dyn Classifier, n: usize) -> Self {
        Timer {
            row: vec![0.0f32; featurizer.width()],
            featurizer,
            model,
            feat_ns: Vec::with_capacity(n),
            cls_ns: Vec::with_capacity(n),
            total_ns: Vec::with_capacity(n),
        }
    }

    /// Times window `i` of `set`.
    fn time(&mut self, set: &WindowSet, i: usize) -> Result<()> {
        let t0 = Instant::now();
        self.featurizer.extract_into(set, i, &mut self.row)?;
        let t1 = Instant::now();
        let x = FeatureMatrix::new(1, self.row.len(), self.row.clone())?;
        std::hint::black_box(self.model.predict_proba(&x)?);
        let t2 = Instant::now();
        self.feat_ns.push((t1 - t0).as_nanos() as u64);
        self.cls_ns.push((t2 - t1).as_nanos() as u64);
        self.total_ns.push((t2 - t0).as_nanos() as u64);
        Ok(())
    }

    /// p50 and p99 of each part.
    fn finish(self) -> Latency {
        let (mut feat_ns, mut cls_ns, mut total_ns) = (self.feat_ns, self.cls_ns, self.total_ns);
        for v in [&mut feat_ns, &mut cls_ns, &mut total_ns] {
            v.sort_unstable();
        }
        Latency {
            windows: total_ns.len(),
            features_p50_ms: percentile_ms(&feat_ns, 0.5),
            features_p99_ms: percentile_ms(&feat_ns, 0.99),
            classify_p50_ms: percentile_ms(&cls_ns, 0.5),
            classify_p99_ms: percentile_ms(&cls_ns, 0.99),
            total_p50_ms: percentile_ms(&total_ns, 0.5),
            total_p99_ms: percentile_ms(&total_ns, 0.99),
        }
    }
}
