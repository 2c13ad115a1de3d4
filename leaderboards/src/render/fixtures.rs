//! Boards built by hand for the unit tests of the renderers.

use std::collections::BTreeMap;

use crate::board::{BoardEntry, BoardFile, Reproduction, BOARD_SCHEMA, BOARD_SCHEMA_VERSION};
use crate::bootstrap::Interval;
use crate::compare::{ClusteredMcNemar, Comparison};
use crate::metrics::{Figures, ACCURACY};
use crate::results::{BenchmarkInfo, ConfidenceIntervals, Hardware, Latency, Provenance, Scores};
use crate::scoring::{score, Metrics};

/// Metrics of `n` windows over `k` classes with about `acc` correct; every `decline`-th
/// window declined when `decline > 0`.
pub fn metrics(classes: &[String], n: usize, acc: f64, decline: usize, seed: u64) -> Metrics {
    let k = classes.len() as u64;
    let mut x = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let mut next = || {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        x >> 33
    };
    let mut truth = Vec::new();
    let mut pred = Vec::new();
    for i in 0..n {
        let t = (i as u64 % k) as u16;
        truth.push(t);
        if decline > 0 && i % decline == decline - 1 {
            pred.push(None);
        } else if (next() % 1000) as f64 / 1000.0 < acc {
            pred.push(Some(t));
        } else {
            pred.push(Some(((t as u64 + 1 + next() % (k - 1)) % k) as u16));
        }
    }
    score(classes, &truth, &pred)
}

/// An entry named `name` of `model` at `window_s`.
pub fn entry(
    classes: &[String],
    name: &str,
    model: &str,
    window_s: f64,
    acc: f64,
    latency: Option<f64>,
    decline: usize,
) -> BoardEntry {
    BoardEntry {
        name: name.into(),
        model: model.into(),
        window_s,
        predictions: format!("predictions/{name}.parquet"),
        predictions_sha256: "sha256:00".into(),
        scores: scores(classes, acc, decline, name),
        variants: Vec::new(),
        latency: latency.map(|p50| Latency {
            windows: 200,
            features_p50_ms: p50 * 0.7,
            features_p99_ms: p50,
            classify_p50_ms: p50 * 0.3,
            classify_p99_ms: p50 * 0.5,
            total_p50_ms: p50,
            total_p99_ms: p50 * 1.4,
        }),
        model_size_bytes: Some(339_000 + name.len() * 1000),
        training_s: Some(0.27 * (1 + name.len()) as f64),
        validation_accuracy: None,
        provenance: Provenance {
            terrabench_version: "0.1.0".into(),
            code_version: "0123456789abcdef0123456789abcdef01234567-dirty".into(),
            seeds: BTreeMap::from([("split".to_string(), 21)]),
            hardware: Hardware {
                cpu: "test".into(),
                cores: 2,
                memory_gib: None,
                os: "linux".into(),
                arch: "x86_64".into(),
            },
            threads: 1,
            neural_backend: None,
            producer: "terrabench".into(),
        },
        recipe: None,
        verification: Default::default(),
        attempts: Vec::new(),
    }
}

/// The scores of a fabricated entry `name` of accuracy about `acc` (`decline` windows
/// declined), seeded by its name.
fn scores(classes: &[String], acc: f64, decline: usize, name: &str) -> Scores {
    let seed = name.bytes().map(u64::from).sum::<u64>();
    let folds: Vec<Metrics> = (0..5)
        .map(|f| metrics(classes, 60, acc, decline, seed + f))
        .collect();
    let pooled = metrics(classes, 300, acc, decline, seed + 99);
    let accs: Vec<f64> = folds.iter().map(|m| m.accuracy()).collect();
    let mean = accs.iter().sum::<f64>() / accs.len() as f64;
    let std = (accs.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / accs.len() as f64).sqrt();
    let intervals = Figures::from_fn(|m| {
        let v = pooled.figure(m).unwrap_or(0.0);
        let (below, above) = if m == ACCURACY {
            (0.04, 0.035)
        } else {
            (0.05, 0.04)
        };
        Interval {
            lo: v - below,
            hi: (v + above).min(1.0),
        }
    });
    Scores {
        pooled,
        folds,
        fold_accuracy_mean: mean,
        fold_accuracy_std: std,
        ci: ConfidenceIntervals {
            level: 0.95,
            resamples: 1000,
            seed: 7,
            unit: "recording".into(),
            units: 18,
            macro_f1_labels: Some(classes.to_vec()),
            intervals,
        },
    }
}

/// A board with `entries` (re-ranked by pooled accuracy, ties by name) and, at each window
/// length, a comparison of the first entry there (its reference, the declared baseline)
/// with every other, Holm-adjusted.
pub fn board(classes: &[&str], windows: &[f64], mut entries: Vec<BoardEntry>) -> BoardFile {
    crate::board::rank(&mut entries);
    let (mut comparisons, mut references) = (Vec::new(), Vec::new());
    for &w in windows {
        let at: Vec<&BoardEntry> = entries.iter().filter(|e| e.window_s == w).collect();
        let Some((a, rest)) = at.split_first() else {
            continue;
        };
        references.push(crate::board::Reference::Baseline {
            window_s: w,
            model: a.name.clone(),
        });
        for b in rest {
            comparisons.push(Comparison {
                a: a.name.clone(),
                b: b.name.clone(),
                entries_a: vec![a.name.clone()],
                entries_b: vec![b.name.clone()],
                window_s: a.window_s,
                windows: 300,
                recordings: 18,
                accuracy_a: a.scores.pooled.accuracy(),
                accuracy_b: b.scores.pooled.accuracy(),
                difference: a.scores.pooled.accuracy() - b.scores.pooled.accuracy(),
                difference_ci: Interval {
                    lo: -0.01,
                    hi: 0.08,
                },
                only_a_correct: 31.0,
                only_b_correct: 12.0,
                clustered_mcnemar: ClusteredMcNemar {
                    statistic: 6.3,
                    p: 0.0121,
                },
                p_holm: None,
            });
        }
    }
    let adjusted = crate::compare::holm(
        &comparisons
            .iter()
            .map(|c| c.clustered_mcnemar.p)
            .collect::<Vec<_>>(),
    );
    for (c, p) in comparisons.iter_mut().zip(adjusted) {
        c.p_holm = Some(p);
    }
    let mut board = BoardFile {
        schema: BOARD_SCHEMA.into(),
        schema_version: BOARD_SCHEMA_VERSION,
        benchmark: BenchmarkInfo {
            id: "sha256:feedbeef".into(),
            task: "vulpi <terrain> & co".into(),
            task_hash: "sha256:7a5c".into(),
            dataset: "vulpi".into(),
            dataset_version: "1.0.0".into(),
            dataset_content_hash: "sha256:c0ffee".into(),
            split_hash: "sha256:5p11t".into(),
            protocol: "partition".into(),
            folds: 5,
            classes: classes.iter().map(|c| c.to_string()).collect(),
            window_s: windows.to_vec(),
            stride_s: 0.1,
            balancing: "per-class".into(),
            adjacency: None,
        },
        entries,
        comparisons,
        baseline: None,
        references: Some(references),
        task: None,
        history: Vec::new(),
        content_sha256: String::new(),
    };
    board.content_sha256 = board.compute_hash();
    board
}

/// Class names of the fixtures, with markup characters in them.
pub fn classes() -> Vec<String> {
    ["CONCRETE", "DIRT_ROAD", "PLOUGHED & wet", "<UNPLOUGHED>"]
        .iter()
        .map(|s| s.to_string())
        .collect()
}

/// Two models at two window lengths, one entry without latency, one with declined
/// windows, names with `<`, `&` and `"`.
pub fn multi_window() -> BoardFile {
    let cl = classes();
    let refs: Vec<&str> = cl.iter().map(|s| s.as_str()).collect();
    board(
        &refs,
        &[1.7, 3.0],
        vec![
            entry(&cl, "svm@1.7s", "svm-paper001", 1.7, 0.84, Some(0.015), 0),
            entry(&cl, "svm@3s", "svm-paper001", 3.0, 0.88, Some(0.021), 0),
            entry(
                &cl,
                "pnn \"<b>\" & co@1.7s",
                "pnn-paper003",
                1.7,
                0.51,
                None,
                0,
            ),
            entry(&cl, "pnn@3s", "pnn-paper003", 3.0, 0.58, Some(0.09), 7),
        ],
    )
}

/// One window length, no latency anywhere.
pub fn single_window_no_latency() -> BoardFile {
    let cl = classes();
    let refs: Vec<&str> = cl.iter().map(|s| s.as_str()).collect();
    board(
        &refs,
        &[1.7],
        vec![
            entry(&cl, "svm", "svm-paper001", 1.7, 0.84, None, 0),
            entry(&cl, "pnn", "pnn-paper003", 1.7, 0.51, None, 0),
        ],
    )
}

/// An unsigned reproduction record by `by`.
pub fn reproduction(by: &str) -> Reproduction {
    Reproduction {
        at: "2026-12-24T00:00:00Z".into(),
        by: by.into(),
        code_version: "c".into(),
        machine: "cpu".into(),
        latency: None,
        first_difference: None,
        max_difference: None,
        signature: None,
    }
}
