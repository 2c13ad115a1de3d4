//! The depth of the spectrogram CNN, chosen on validation data alone
//! (`docs/results/neural-design.md`, "A deeper spectrogram CNN"): trains one design over
//! every fold of a task (the `cnn` entry's features, windows and training options; one run
//! per seed given) and prints each seed's fold-mean accuracy on the folds' validation
//! partitions, and their mean. Only validation figures are printed: the test side of these
//! runs is never read.
//!
//! `DESIGN` is `cnn` (the preset: one conv of 16 planes) or the comma-separated plane
//! counts of a `deep-cnn`'s conv → BN → ReLU stages, e.g. `16,32`.
//!
//! ```sh
//! cargo run --release -p terrabench --features experiments --example cnn_designs -- TASK.toml RUN_DIR DESIGN SEED...
//! ```

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use terrabench::runner::run::{run_with, RunOptions};
use terrabench::runner::ModelSource;
use terrabench::task::{EntrySpec, ModelRef, ModelSpec, Task};
use terrabench_models::neural::{Architecture, NeuralClassifier};
use terrabench_models::presets::Preset;

/// `cnn` with the entry's overrides, its architecture replaced by `arch` when given.
fn source(spec: &EntrySpec, arch: Option<Architecture>) -> Result<ModelSource<'_>> {
    let overrides = spec.overrides.clone();
    Ok(ModelSource {
        features: Preset::Cnn.features(),
        uses_validation: true,
        iterative: true,
        make: Box::new(move |blocks| {
            let [input] = blocks else {
                bail!("cnn reads one feature block, got {blocks:?}");
            };
            let mut config = Preset::Cnn.neural_config(input).expect("cnn is neural");
            overrides.apply(&mut config.train);
            if let Some(arch) = &arch {
                config.arch = arch.clone();
            }
            Ok(Box::new(NeuralClassifier::new(config)?))
        }),
    })
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: cnn_designs TASK.toml RUN_DIR DESIGN SEED...";
    let [task_path, out, design, seeds @ ..] = &args[..] else {
        bail!(usage);
    };
    let arch = match design.as_str() {
        "cnn" => None,
        widths => Some(Architecture::DeepCnn {
            widths: widths
                .split(',')
                .map(|w| {
                    w.parse()
                        .with_context(|| format!("DESIGN plane count {w:?}"))
                })
                .collect::<Result<_>>()?,
            dropout: 0.25,
        }),
    };
    let seeds: Vec<u64> = seeds
        .iter()
        .map(|s| s.parse().with_context(|| format!("seed {s:?}")))
        .collect::<Result<_>>()?;
    if seeds.is_empty() {
        bail!("{usage} (one seed or more)");
    }
    let mut task = Task::open(&PathBuf::from(task_path))?;
    task.file.models = vec![ModelSpec {
        preset: ModelRef::Custom(format!("design-{}", design.replace(',', "-"))),
        name: None,
        max_epochs: None,
        learning_rate: None,
        seeds,
    }];
    let source: &dyn for<'e> Fn(&'e EntrySpec) -> Result<ModelSource<'e>> =
        &|spec| source(spec, arch.clone());
    let opts = RunOptions {
        latency_windows: 200,
        // RUN_DIR is this example's own output: a previous run of it is replaced.
        force: true,
        ..RunOptions::default()
    };
    let results =
        run_with(&task, &PathBuf::from(out), &opts, source)?.expect("a whole run is scored");
    println!("validation accuracy (fold mean) of design {design}");
    let mut means = Vec::new();
    for e in &results.entries {
        let folds: Vec<f64> = e.validation_accuracy.iter().flatten().copied().collect();
        if folds.len() != e.validation_accuracy.len() || folds.is_empty() {
            bail!("{}: a fold has no validation accuracy", e.name);
        }
        let mean = folds.iter().sum::<f64>() / folds.len() as f64;
        let latency = e
            .timing
            .latency
            .as_ref()
            .map_or(f64::NAN, |l| l.total_p50_ms);
        let fit_s: f64 = e.timing.fit_s.iter().sum();
        println!(
            "{:<28} {mean:.4}   fit {fit_s:.1} s   latency p50 {latency:.4} ms",
            e.name
        );
        means.push(mean);
    }
    let mean = means.iter().sum::<f64>() / means.len() as f64;
    println!("{:<28} {mean:.4}", "mean over seeds");
    Ok(())
}
