//! The size of `cnn-ensemble`, chosen on validation data alone
//! (`docs/results/neural-design.md`, "Seed ensembles"): runs a seed ensemble of `MAX` `cnn`
//! nets over every fold of a task (the `cnn` entry's windows and seeds; one run per seed
//! given) and prints, for every prefix size `k = 1..MAX`, the fold-mean accuracy of the
//! first `k` members on the folds' validation partitions. The members of an ensemble of `k`
//! are the first `k` of the larger one (`models/src/neural/ensemble.rs`), so one fit per
//! fold measures every size. Only validation figures are printed: the test side of these
//! runs is never read. `--mixup ALPHA` trains the members with mixup
//! (`TrainConfig::mixup_alpha`), the candidate member design compared the same way.
//!
//! ```sh
//! cargo run --release -p terrabench --features experiments --example ensemble_sizes -- TASK.toml RUN_DIR MAX [--mixup ALPHA] SEED...
//! ```

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use terrabench::runner::run::{run_with, RunOptions};
use terrabench::runner::ModelSource;
use terrabench::task::{EntrySpec, ModelRef, ModelSpec, Task};
use terrabench_models::neural::ensemble::{prefix_accuracies, SeedEnsemble};
use terrabench_models::presets::{ensemble_config, Preset};

/// An ensemble of `max` `cnn` nets with the entry's overrides (its seed is member 0's),
/// trained with mixup of `alpha` when given.
fn source(spec: &EntrySpec, max: usize, alpha: Option<f64>) -> Result<ModelSource<'_>> {
    let overrides = spec.overrides.clone();
    Ok(ModelSource {
        features: Preset::CnnEnsemble.features(),
        uses_validation: true,
        iterative: true,
        make: Box::new(move |blocks| {
            let [input] = blocks else {
                bail!("cnn-ensemble reads one feature block, got {blocks:?}");
            };
            let mut config = ensemble_config(input, max, &overrides)?;
            config.member.train.mixup_alpha = alpha;
            Ok(Box::new(SeedEnsemble::new(config)?))
        }),
    })
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: ensemble_sizes TASK.toml RUN_DIR MAX [--mixup ALPHA] SEED...";
    let [task_path, out, max, rest @ ..] = &args[..] else {
        bail!(usage);
    };
    let (alpha, seeds) = match rest {
        [flag, a, seeds @ ..] if flag == "--mixup" => {
            (Some(a.parse::<f64>().context("--mixup: a number")?), seeds)
        }
        seeds => (None, seeds),
    };
    let max: usize = max.parse().context("MAX: a number of members")?;
    let seeds: Vec<u64> = seeds
        .iter()
        .map(|s| s.parse().with_context(|| format!("seed {s:?}")))
        .collect::<Result<_>>()?;
    if max == 0 || seeds.is_empty() {
        bail!("{usage} (MAX ≥ 1, one seed or more)");
    }
    let mut task = Task::open(&PathBuf::from(task_path))?;
    task.file.models = vec![ModelSpec {
        preset: ModelRef::Custom(match alpha {
            Some(a) => format!("cnn-ensemble-{max}-mixup-{a}"),
            None => format!("cnn-ensemble-{max}"),
        }),
        name: None,
        max_epochs: None,
        learning_rate: None,
        seeds: seeds.clone(),
    }];
    let source: &dyn for<'e> Fn(&'e EntrySpec) -> Result<ModelSource<'e>> =
        &|spec| source(spec, max, alpha);
    let opts = RunOptions {
        latency_windows: 10,
        // RUN_DIR is this example's own output: a previous run of it is replaced.
        force: true,
        ..RunOptions::default()
    };
    let results =
        run_with(&task, &PathBuf::from(out), &opts, source)?.expect("a whole run is scored");
    let mut by_size = vec![Vec::new(); max];
    println!("validation accuracy (fold mean) by ensemble size k");
    for e in &results.entries {
        let mut folds: Vec<Vec<f64>> = Vec::new();
        for note in &e.notes {
            if let Some(p) = prefix_accuracies(std::slice::from_ref(note)) {
                folds.push(p);
            }
        }
        if folds.len() != e.validation_accuracy.len() || folds.iter().any(|f| f.len() != max) {
            bail!(
                "{}: expected one prefix note of {max} sizes per fold",
                e.name
            );
        }
        let means: Vec<f64> = (0..max)
            .map(|k| folds.iter().map(|f| f[k]).sum::<f64>() / folds.len() as f64)
            .collect();
        let cells: Vec<String> = means
            .iter()
            .enumerate()
            .map(|(k, m)| format!("k={} {m:.4}", k + 1))
            .collect();
        println!("{:<24} {}", e.name, cells.join("  "));
        for (k, m) in means.into_iter().enumerate() {
            by_size[k].push(m);
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let cells: Vec<String> = by_size
        .iter()
        .enumerate()
        .map(|(k, v)| format!("k={} {:.4}", k + 1, mean(v)))
        .collect();
    println!("{:<24} {}", "mean over seeds", cells.join("  "));
    Ok(())
}
