//! Golden test of paper 003's PNN (`terrabench_models::pnn`) against an independent numpy
//! implementation (`tests/python/ref_pnn.py`) on identical feature matrices: the same σ
//! chosen by leave-one-partition-out, the same decisions (the unclassifiable threshold
//! included), with and without the training-row standardisation of `pnn-paper003`.
//!
//! Two problems: a seeded synthetic one with paper 003's unit mismatch (always, when
//! numpy imports), and the Vulpi partition task at MW 1.7 s: the committed split
//! file, the FFT-band rows the runner computes, every fold's fit rows (train + validation)
//! grouped by partition (when the Vulpi recordings are present).
//!
//! Rust keeps the unit-normalised patterns as f32; numpy works in f64. A decision may then
//! differ only where numpy's own margin (gap between the two best log densities, or to the
//! threshold) is below `1e-4`; every such row is counted and printed.

use std::path::Path;

use serde_json::{json, Value};
use terrabench::runner::features;
use terrabench::runner::run::prepare;
use terrabench::task::Task;
use terrabench_e2e::{fetch_vulpi, python_has, repo_root, run_python_json};
use terrabench_models::pnn::{Pnn, PnnConfig};
use terrabench_models::presets::FeatureKind;
use terrabench_models::rng::SplitMix64;
use terrabench_models::{Classifier, FeatureMatrix};

/// A decision of numpy's that is nearer than this (in log density) to changing may differ.
const NEAR_TIE: f64 = 1e-4;

/// Every row once, with classes and groups, and each fold's fit and test rows.
struct Problem {
    x: FeatureMatrix,
    y: Vec<u16>,
    groups: Vec<u32>,
    n_classes: usize,
    folds: Vec<(Vec<usize>, Vec<usize>)>,
}

/// numpy's result for every (configuration, fold) of `problem`, configuration-major.
fn reference(problem: &Problem, configs: &[PnnConfig]) -> Vec<Value> {
    let rows: Vec<Vec<f64>> = problem
        .x
        .iter_rows()
        .map(|r| r.iter().map(|&v| v as f64).collect())
        .collect();
    let problems: Vec<Value> = configs
        .iter()
        .flat_map(|c| {
            problem.folds.iter().map(move |(fit, test)| {
                json!({
                    "fit_rows": fit, "test_rows": test, "sigma_grid": c.sigma_grid,
                    "reject_quantile": c.reject_quantile, "standardize": c.standardize,
                })
            })
        })
        .collect();
    let payload = json!({
        "x": rows, "y": problem.y, "groups": problem.groups,
        "n_classes": problem.n_classes, "problems": problems,
    });
    let reference = run_python_json("ref_pnn.py", &payload);
    reference["results"].as_array().expect("results").clone()
}

/// Fits `config` on fold `fi` of `problem`, checks its σ and test decisions against
/// numpy's (`theirs`; decisions may differ only at near-ties) and returns how many test
/// rows it classifies correctly.
fn check_fold(
    problem: &Problem,
    config: &PnnConfig,
    fi: usize,
    theirs: &Value,
    what: &str,
) -> usize {
    let (fit, test) = &problem.folds[fi];
    let mut pnn = Pnn::new(config.clone());
    let labels: Vec<u16> = fit.iter().map(|&i| problem.y[i]).collect();
    let groups: Vec<u32> = fit.iter().map(|&i| problem.groups[i]).collect();
    let x_fit = problem.x.select_rows(fit);
    pnn.fit_grouped(&x_fit, &labels, &groups, problem.n_classes, None)
        .unwrap();
    let sigma = pnn.sigma().unwrap();
    let i_theirs = theirs["sigma_index"].as_u64().unwrap() as usize;
    assert_eq!(
        sigma, config.sigma_grid[i_theirs],
        "{what}, {} fold {fi}: σ {sigma} vs numpy's {} (held-out correct per σ: {})",
        config.name, config.sigma_grid[i_theirs], theirs["held_out_correct"]
    );
    let ours = pnn.predict(&problem.x.select_rows(test)).unwrap();
    let (mut differ, mut right) = (0, 0);
    for (j, o) in ours.iter().enumerate() {
        let t = theirs["decisions"][j].as_i64().unwrap();
        let t = (t >= 0).then_some(t as u16);
        if *o != t {
            differ += 1;
            let margin = theirs["margins"][j].as_f64().unwrap();
            assert!(
                margin < NEAR_TIE,
                "{what}, {} fold {fi}, test row {j}: {o:?} vs numpy's {t:?} (margin {margin})",
                config.name
            );
        }
        right += usize::from(*o == Some(problem.y[test[j]]));
    }
    let near = if differ > 0 {
        format!(" ({differ} near-ties)")
    } else {
        String::new()
    };
    eprintln!(
        "{what}, {} fold {fi}: σ = {sigma:.5} (both); {} of {} decisions identical{near}",
        config.name,
        test.len() - differ,
        test.len(),
    );
    right
}

/// Per configuration: pooled accuracy of the Rust decisions over every fold's test rows.
fn compare(problem: &Problem, what: &str) -> Vec<f64> {
    let configs = [PnnConfig::paper003(), PnnConfig::paper003_raw()];
    let results = reference(problem, &configs);
    let mut r = results.iter();
    let mut accuracies = Vec::new();
    for config in &configs {
        let right: usize = (0..problem.folds.len())
            .map(|fi| {
                check_fold(
                    problem,
                    config,
                    fi,
                    r.next().expect("one result per problem"),
                    what,
                )
            })
            .sum();
        let total: usize = problem.folds.iter().map(|(_, test)| test.len()).sum();
        let acc = right as f64 / total as f64;
        eprintln!(
            "{what}, {}: pooled accuracy {:.2} %",
            config.name,
            100.0 * acc
        );
        accuracies.push(acc);
    }
    accuracies
}

fn normal(rng: &mut SplitMix64) -> f64 {
    let u = rng.next_f64().max(1e-300);
    (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * rng.next_f64()).cos()
}

/// Three classes of positive "spectra": 6 bins of a large-unit axis (class-blind noise
/// around 50) and 6 of a small-unit one (class means 1 ± 0.4); 8-row groups, 4 folds.
fn synthetic() -> Problem {
    let mut rng = SplitMix64::new(2003);
    let (k, per, group) = (3usize, 96usize, 8usize);
    let means: Vec<f64> = (0..k * 6).map(|_| 1.0 + 0.4 * normal(&mut rng)).collect();
    let mut rows = Vec::new();
    let (mut y, mut groups) = (Vec::new(), Vec::new());
    for i in 0..k * per {
        let c = i % k;
        let mut r: Vec<f32> = (0..6)
            .map(|_| (50.0 + 5.0 * normal(&mut rng)).abs() as f32)
            .collect();
        r.extend((0..6).map(|b| (means[c * 6 + b] + 0.3 * normal(&mut rng)).abs() as f32));
        rows.push(r);
        y.push(c as u16);
        groups.push((i / (k * group) * k + c) as u32);
    }
    let n = rows.len();
    let folds = (0..4u32)
        .map(|f| (0..n).partition::<Vec<usize>, _>(|&i| groups[i] % 4 != f))
        .collect();
    Problem {
        x: FeatureMatrix::from_rows(&rows).unwrap(),
        y,
        groups,
        n_classes: k,
        folds,
    }
}

#[test]
fn pnn_matches_numpy_on_synthetic_spectra() {
    if !python_has(&["numpy"]) {
        return;
    }
    let acc = compare(&synthetic(), "synthetic");
    assert!(
        acc[0] > acc[1] + 0.1,
        "standardised {} vs raw {}",
        acc[0],
        acc[1]
    );
}

/// The Vulpi partition task of `benchmarks/tasks/vulpi-partition.toml` with the one
/// preset `pnn-paper003`, on a fresh conversion in `dir`.
fn vulpi_partition(dir: &Path) -> Option<Problem> {
    let ds = dir.join("vulpi");
    fetch_vulpi(&ds)?;
    let split = repo_root().join("benchmarks/tasks/splits/vulpi-partition.json");
    let task_path = dir.join("task.toml");
    std::fs::write(
        &task_path,
        format!(
            "name = \"vulpi-partition-pnn\"\n[dataset]\npath = \"{}\"\n[split]\npath = \"{}\"\n\
             [windows]\nlength_s = [1.7]\nstride_s = 0.1\nbalancing = \"per-class\"\n\
             sensors = [\"imu\", \"wheel\"]\n[[models]]\npreset = \"pnn-paper003\"\n",
            ds.display(),
            split.display()
        ),
    )
    .unwrap();
    let task = Task::open(&task_path).unwrap();
    let prepared = prepare(&task).unwrap();
    let (_, p) = &prepared[0];
    let (_, x) = features(&task, p, FeatureKind::FftBand).unwrap();
    let folds = (0..task.split.folds.len())
        .map(|k| {
            let rows = p.fold_rows(k, false);
            (rows.fit, rows.test)
        })
        .collect();
    Some(Problem {
        x,
        y: p.windows.iter().map(|w| w.class).collect(),
        groups: p.windows.iter().map(|w| w.segment).collect(),
        n_classes: task.manifest.classes.len(),
        folds,
    })
}

#[test]
fn pnn_matches_numpy_on_the_vulpi_partition_task() {
    if !python_has(&["numpy"]) {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let Some(problem) = vulpi_partition(tmp.path()) else {
        return;
    };
    assert_eq!(
        problem.x.cols(),
        3 * 37,
        "az, wy, wx over 3–25 Hz at 85 samples"
    );
    let acc = compare(&problem, "vulpi partition, MW 1.7 s");
    // Measured 75.61 % standardised (the bench figure, docs/results/vulpi-partition.md),
    // 50.75 % raw.
    assert!(acc[0] >= 0.75, "standardised pooled accuracy {}", acc[0]);
    assert!(acc[1] < 0.6, "raw pooled accuracy {}", acc[1]);
}
