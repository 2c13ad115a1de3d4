//! The learned-fusion head's design, chosen on validation data alone
//! (`docs/results/multimodal.md`, "How the learned head's design was chosen"): runs
//! `fusion-learned` with each combination of
//!
//! - the head's start: at the product of experts (`Σ log p` plus a zero-initialised MLP
//!   correction) or a free MLP;
//! - its test-time inputs: the mean of the cross-fitted inner-fold experts, or experts
//!   retrained on every training row;
//!
//! over every fold of a task, and prints each design's fold-mean accuracy on the folds'
//! validation partitions, the only figure the choice reads (no test figure is printed: the
//! selected design's test accuracy is reported by a run of it alone). The design with the
//! best validation accuracy is named; ties go to the simpler design (listed first).
//!
//! ```sh
//! cargo run --release -p terrabench --features experiments --example fusion_designs -- TASK.toml RUN_DIR
//! ```

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use terrabench::runner::run::{run_with, RunOptions};
use terrabench::runner::ModelSource;
use terrabench::task::{EntrySpec, ModelRef, ModelSpec, Task};
use terrabench_models::neural::fusion::{FusionClassifier, TestExperts};
use terrabench_models::presets::{FeatureKind, Preset};

/// The designs compared: (entry name, head at the product prior, test-time experts).
const DESIGNS: [(&str, bool, TestExperts); 4] = [
    ("free-head-retrained", false, TestExperts::Retrained),
    ("free-head-cross-fitted", false, TestExperts::CrossFitted),
    ("product-head-retrained", true, TestExperts::Retrained),
    ("product-head-cross-fitted", true, TestExperts::CrossFitted),
];

fn source<'e>(spec: &'e EntrySpec) -> Result<ModelSource<'e>> {
    let (_, prior, experts) = *DESIGNS
        .iter()
        .find(|d| d.0 == spec.name)
        .with_context(|| format!("no design {}", spec.name))?;
    let overrides = spec.overrides.clone();
    Ok(ModelSource {
        features: FeatureKind::Multimodal,
        uses_validation: true,
        iterative: true,
        make: Box::new(move |blocks| {
            let mut config = Preset::FusionLearned
                .fusion_config(blocks, &overrides)
                .expect("fusion-learned is a fusion preset")?;
            config.name = format!(
                "fusion-learned ({})",
                if prior { "product" } else { "free" }
            );
            config.head_prior = prior;
            config.test_experts = experts;
            Ok(Box::new(FusionClassifier::new(config)?))
        }),
    })
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [task_path, out] = &args[..] else {
        bail!("usage: fusion_designs TASK.toml RUN_DIR");
    };
    let mut task = Task::open(&PathBuf::from(task_path))?;
    task.file.models = DESIGNS
        .iter()
        .map(|(name, ..)| ModelSpec {
            preset: ModelRef::Custom((*name).into()),
            name: None,
            max_epochs: None,
            learning_rate: None,
            seeds: Vec::new(),
        })
        .collect();
    let opts = RunOptions {
        latency_windows: 50,
        // RUN_DIR is this example's own output: a previous run of it is replaced.
        force: true,
        ..RunOptions::default()
    };
    let results =
        run_with(&task, &PathBuf::from(out), &opts, &source)?.expect("a whole run is scored");
    println!("{:<28} {:>22}", "design", "validation (fold mean)");
    let mut best: Option<(&str, f64)> = None;
    for e in &results.entries {
        let val: Vec<f64> = e.validation_accuracy.iter().flatten().copied().collect();
        let mean = val.iter().sum::<f64>() / val.len().max(1) as f64;
        println!("{:<28} {:>22.4}", e.name, mean);
        if best.is_none_or(|(_, b)| mean > b) {
            best = Some((&e.name, mean));
        }
    }
    let (name, mean) = best.context("no design ran")?;
    println!("selected on validation: {name} ({mean:.4})");
    Ok(())
}
