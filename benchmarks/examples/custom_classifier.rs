//! Bring your own classifier, in Rust: implement [`Classifier`] for a new model and run
//! it through the same runner, scoring and board as the built-in presets
//! (`docs/external.md`).
//!
//! The model is k-nearest neighbours (k = 7, Euclidean, on paper 001's moments features
//! standardized with training statistics only); probabilities are the neighbours' vote
//! shares. Run it on any task file; its `[[models]]` are replaced by this one model:
//!
//! ```sh
//! cargo run --release -p terrabench --example custom_classifier -- \
//!     benchmarks/tasks/vulpi-partition.toml out/runs/knn
//! terrabench leaderboard submit out/runs/knn --board out/board-with-knn
//! ```

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use serde::Serialize;
use terrabench::runner::run::{run_with, RunOptions};
use terrabench::runner::ModelSource;
use terrabench::task::{ModelRef, ModelSpec, Task};
use terrabench_models::presets::FeatureKind;
use terrabench_models::standardize::Standardizer;
use terrabench_models::{Classifier, FeatureMatrix, FitInput, FitReport, Matrix, ModelError};

/// k-nearest neighbours on standardized rows.
#[derive(Serialize)]
struct Knn {
    k: usize,
    n_classes: usize,
    scaler: Option<Standardizer>,
    rows: Vec<f64>,
    labels: Vec<u16>,
}

impl Knn {
    fn new(k: usize) -> Knn {
        Knn {
            k,
            n_classes: 0,
            scaler: None,
            rows: Vec::new(),
            labels: Vec::new(),
        }
    }
}

impl Classifier for Knn {
    fn name(&self) -> &str {
        "knn-moments"
    }

    /// `fit` and `fit_grouped` have checked the rows (non-empty, finite, one label each,
    /// every class present) before they call this.
    fn fit_checked(&mut self, input: FitInput<'_>) -> terrabench_models::Result<FitReport> {
        // Statistics from the training rows only: the runner never passes test rows here.
        let scaler = Standardizer::fit(input.train(), true)?;
        self.rows = scaler.transform(input.train())?;
        self.scaler = Some(scaler);
        self.labels = input.labels().to_vec();
        self.n_classes = input.n_classes();
        Ok(FitReport::default())
    }

    fn predict_proba(&self, x: &FeatureMatrix) -> terrabench_models::Result<Matrix> {
        let scaler = self.scaler.as_ref().ok_or(ModelError::NotFitted)?;
        let q = scaler.transform(x)?;
        let d = scaler.keep.len();
        let n = self.labels.len();
        let k = self.k.min(n);
        let mut out = vec![0.0f32; x.rows() * self.n_classes];
        let mut dist: Vec<(f64, u16)> = Vec::with_capacity(n);
        for (r, row) in q.chunks_exact(d.max(1)).enumerate() {
            dist.clear();
            dist.extend(
                self.rows
                    .chunks_exact(d.max(1))
                    .zip(&self.labels)
                    .map(|(t, &l)| {
                        (
                            row.iter()
                                .zip(t)
                                .map(|(a, b)| (a - b) * (a - b))
                                .sum::<f64>(),
                            l,
                        )
                    }),
            );
            // Ties broken by training order: deterministic.
            dist.select_nth_unstable_by(k - 1, |a, b| a.0.total_cmp(&b.0));
            for &(_, l) in &dist[..k] {
                out[r * self.n_classes + l as usize] += 1.0 / k as f32;
            }
        }
        Matrix::new(x.rows(), self.n_classes, out)
    }

    fn save(&self) -> terrabench_models::Result<Vec<u8>> {
        Ok(serde_json::to_vec(self)?)
    }

    fn size_bytes(&self) -> usize {
        self.rows.len() * 8 + self.labels.len() * 2
    }
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [task_path, out] = &args[..] else {
        bail!("usage: custom_classifier TASK.toml RUN_DIR");
    };
    let mut task = Task::open(&PathBuf::from(task_path))?;
    // The entry name is what the board shows; `preset` names the model in results.json.
    task.file.models = vec![ModelSpec {
        preset: ModelRef::Custom("knn-moments".into()),
        name: None,
        max_epochs: None,
        learning_rate: None,
        seeds: Vec::new(),
    }];
    let opts = RunOptions {
        latency_windows: 200,
        force: true,
        ..RunOptions::default()
    };
    let results = run_with(&task, &PathBuf::from(out), &opts, &|_| {
        Ok(ModelSource::custom(FeatureKind::Moments, || {
            Box::new(Knn::new(7))
        }))
    })
    .context("running knn-moments")?
    .expect("a whole run is scored");
    for e in &results.entries {
        println!(
            "{}: pooled accuracy {:.2} % [{:.2}, {:.2}] (bootstrap over recordings), macro-F1 {:.3}",
            e.name,
            100.0 * e.scores.pooled.accuracy(),
            100.0 * e.scores.ci.accuracy().lo,
            100.0 * e.scores.ci.accuracy().hi,
            e.scores
                .pooled
                .figure(terrabench_leaderboards::metrics::MACRO_F1)
                .unwrap_or(f64::NAN)
        );
    }
    println!("run in {out}; submit it with `terrabench leaderboard submit {out} --board DIR`");
    Ok(())
}
