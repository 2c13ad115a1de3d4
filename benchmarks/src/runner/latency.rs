//! Per-window latency (paper 001 Table 3 revisited): feature generation + classification
//! of one window at a time, batch 1, on a one-thread pool, over windows spread evenly
//! through the set; p50 and p99 of each part.

use std::time::Instant;

use anyhow::Result;
use terrabench_dataset::windows::WindowSet;
use terrabench_leaderboards::results::Latency;
use terrabench_models::{Classifier, FeatureMatrix};

use crate::featurize::Featurizer;

fn percentile_ms(sorted_ns: &[u64], q: f64) -> f64 {
    if sorted_ns.is_empty() {
        return 0.0;
    }
    let i = ((sorted_ns.len() - 1) as f64 * q).round() as usize;
    sorted_ns[i] as f64 / 1e6
}

/// Times `n` windows of `set` through `featurizer` and `model`, single-threaded.
pub fn measure_latency(
    featurizer: &mut Featurizer,
    set: &WindowSet,
    model: &dyn Classifier,
    n: usize,
) -> Result<Latency> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()?
        .install(|| time_windows(featurizer, set, model, n))
}

fn time_windows(
    featurizer: &mut Featurizer,
    set: &WindowSet,
    model: &dyn Classifier,
    n: usize,
) -> Result<Latency> {
    let n = n.min(set.len());
    let step = (set.len() / n.max(1)).max(1);
    let mut row = vec![0.0f32; featurizer.width()];
    let (mut feat_ns, mut cls_ns, mut total_ns) = (
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    );
    for i in (0..set.len()).step_by(step).take(n) {
        let t0 = Instant::now();
        featurizer.extract_into(set, i, &mut row)?;
        let t1 = Instant::now();
        let x = FeatureMatrix::new(1, row.len(), row.clone())?;
        std::hint::black_box(model.predict_proba(&x)?);
        let t2 = Instant::now();
        feat_ns.push((t1 - t0).as_nanos() as u64);
        cls_ns.push((t2 - t1).as_nanos() as u64);
        total_ns.push((t2 - t0).as_nanos() as u64);
    }
    for v in [&mut feat_ns, &mut cls_ns, &mut total_ns] {
        v.sort_unstable();
    }
    Ok(Latency {
        windows: total_ns.len(),
        features_p50_ms: percentile_ms(&feat_ns, 0.5),
        features_p99_ms: percentile_ms(&feat_ns, 0.99),
        classify_p50_ms: percentile_ms(&cls_ns, 0.5),
        classify_p99_ms: percentile_ms(&cls_ns, 0.99),
        total_p50_ms: percentile_ms(&total_ns, 0.5),
        total_p99_ms: percentile_ms(&total_ns, 0.99),
    })
}
