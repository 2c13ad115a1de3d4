//! Rendering of a board: `README.md` (tables, readable on GitHub) and `index.html` (one
//! static, self-contained page: inline CSS, no scripts, no external resources, with inline
//! SVG plots drawn by hand: confusion matrices, accuracy vs window length, accuracy vs
//! latency, per-fold dispersion).
//!
//! Both are pure functions of the [`BoardFile`], so a board folder can be re-rendered at any
//! time and the same `board.json` always gives the same bytes (numbers with fixed
//! precision, no timestamps). The number formats live here, once, so the Markdown and the
//! HTML tables always agree; [`markdown`] and [`html`] only differ in markup and escaping,
//! and [`svg`] holds the drawing helpers of the plots.

use std::path::Path;

use crate::board::{BoardEntry, BoardFile};
use crate::compare::Comparison;
use crate::scoring::Metrics;

pub mod html;
pub mod markdown;
pub mod svg;

/// File name of the rendered Markdown board.
pub const README: &str = "README.md";
/// File name of the rendered HTML board.
pub const INDEX_HTML: &str = "index.html";

/// Writes `board_dir/README.md` and `board_dir/index.html` for `board`, each atomically.
pub fn render(board_dir: &Path, board: &BoardFile) -> crate::Result<()> {
    crate::write_atomic(
        &board_dir.join(README),
        markdown::render_markdown(board).as_bytes(),
    )?;
    crate::write_atomic(
        &board_dir.join(INDEX_HTML),
        html::render_html(board).as_bytes(),
    )
}

/// The command that adds (or replaces) a run's entries on a board.
pub const SUBMIT_COMMAND: &str = "terrabench leaderboard submit RUN_DIR --board DIR";

/// Placeholder for a figure that is not known.
const NONE: &str = "—";

/// `x` as a percentage with two decimals (`0.8447` → `84.47`), `—` when not finite.
pub(crate) fn pct(x: f64) -> String {
    fixed(x * 100.0, 2)
}

/// `x` with `d` decimals, `—` when not finite, never `-0.00`.
pub(crate) fn fixed(x: f64, d: usize) -> String {
    if x.is_finite() {
        svg::num(x, d)
    } else {
        NONE.into()
    }
}

/// A signed difference in percentage points (`+1.25`, `-0.40`).
pub(crate) fn signed_pp(x: f64) -> String {
    let s = fixed(x * 100.0, 2);
    if x.is_finite() && !s.starts_with('-') && s.chars().any(|c| c.is_ascii_digit() && c != '0') {
        format!("+{s}")
    } else {
        s
    }
}

/// The benchmark table's rows, the same in both renderings: `text` escapes plain values
/// for the target markup and `code` marks hashes.
pub(crate) fn benchmark_rows(
    b: &crate::results::BenchmarkInfo,
    text: &dyn Fn(&str) -> String,
    code: &dyn Fn(&str) -> String,
) -> Vec<(&'static str, String)> {
    let list = |items: Vec<String>| items.join(", ");
    vec![
        ("benchmark id", code(&b.id)),
        (
            "task",
            format!("{} (task hash {})", text(&b.task), code(&b.task_hash)),
        ),
        (
            "dataset",
            format!("{} {}", text(&b.dataset), text(&b.dataset_version)),
        ),
        ("dataset content hash", code(&b.dataset_content_hash)),
        ("split hash", code(&b.split_hash)),
        ("protocol", text(&b.protocol)),
        ("folds", b.folds.to_string()),
        ("classes", list(b.classes.iter().map(|c| text(c)).collect())),
        (
            "window lengths (MW)",
            list(
                b.window_s
                    .iter()
                    .map(|w| format!("{} s", secs(*w)))
                    .collect(),
            ),
        ),
        ("stride", format!("{} s", secs(b.stride_s))),
        ("balancing", text(&b.balancing)),
    ]
}

/// A configuration value in seconds (window length, stride): up to three decimals, trailing
/// zeros dropped (`1.7`, `0.25`, `3`).
pub(crate) fn secs(x: f64) -> String {
    if !x.is_finite() {
        return NONE.into();
    }
    let s = svg::num(x, 3);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

/// A latency in milliseconds with about three significant digits.
pub(crate) fn ms(x: f64) -> String {
    let d = match x.abs() {
        v if v >= 100.0 => 0,
        v if v >= 10.0 => 1,
        v if v >= 1.0 => 2,
        v if v >= 0.01 => 3,
        _ => 4,
    };
    fixed(x, d)
}

/// A size in bytes, decimal units (`339 kB`, `1.2 MB`).
pub(crate) fn bytes(n: usize) -> String {
    let units = ["B", "kB", "MB", "GB", "TB"];
    let mut v = n as f64;
    let mut u = 0;
    while v >= 1000.0 && u + 1 < units.len() {
        v /= 1000.0;
        u += 1;
    }
    match u {
        0 => format!("{n} B"),
        _ if v >= 10.0 => format!("{} {}", svg::num(v, 0), units[u]),
        _ => format!("{} {}", svg::num(v, 1), units[u]),
    }
}

/// A duration in seconds (`0.27 s`, `42.0 s`, `3.5 min`, `1.2 h`).
pub(crate) fn duration(s: f64) -> String {
    if !s.is_finite() {
        NONE.into()
    } else if s < 10.0 {
        format!("{} s", svg::num(s, 2))
    } else if s < 120.0 {
        format!("{} s", svg::num(s, 1))
    } else if s < 7200.0 {
        format!("{} min", svg::num(s / 60.0, 1))
    } else {
        format!("{} h", svg::num(s / 3600.0, 1))
    }
}

/// A p-value: three decimals, scientific below 0.001.
pub(crate) fn p_value(p: f64) -> String {
    if !p.is_finite() {
        NONE.into()
    } else if p >= 0.001 {
        svg::num(p, 3)
    } else if p == 0.0 {
        "0".into()
    } else {
        format!("{p:.1e}")
    }
}

/// The code version shortened for a table: a git commit to 12 hex digits, `-dirty` kept.
pub(crate) fn short_code(v: &str) -> String {
    let (base, dirty) = match v.strip_suffix("-dirty") {
        Some(b) => (b, "-dirty"),
        None => (v, ""),
    };
    if base.len() > 12 && base.chars().all(|c| c.is_ascii_hexdigit()) {
        format!("{}{dirty}", &base[..12])
    } else {
        v.to_string()
    }
}

/// Name of class `i`: the benchmark's, else the metrics', else `#i`.
pub(crate) fn class_name(board: &BoardFile, m: &Metrics, i: usize) -> String {
    board
        .benchmark
        .classes
        .get(i)
        .or_else(|| m.per_class.get(i).map(|c| &c.class))
        .cloned()
        .unwrap_or_else(|| format!("#{i}"))
}

/// Distinct window lengths of the board's entries, ascending.
pub(crate) fn entry_windows(board: &BoardFile) -> Vec<f64> {
    let mut w: Vec<f64> = board.entries.iter().map(|e| e.window_s).collect();
    w.sort_by(|a, b| a.total_cmp(b));
    w.dedup();
    w
}

/// Distinct models of the board in order of first appearance (best entry first), which
/// fixes each model's colour on the page.
pub(crate) fn models(board: &BoardFile) -> Vec<&str> {
    let mut out: Vec<&str> = Vec::new();
    for e in &board.entries {
        if !out.contains(&e.model.as_str()) {
            out.push(&e.model);
        }
    }
    out
}

/// Text cells of one ranked entry, shared by the Markdown and the HTML table (unescaped:
/// each renderer escapes for its own markup).
pub(crate) struct EntryCells {
    /// Rank, from 1.
    pub rank: String,
    /// Window length (s).
    pub window: String,
    /// Pooled accuracy (%).
    pub accuracy: String,
    /// Its 95 % interval, `[lo, hi]` (%).
    pub accuracy_ci: String,
    /// Macro-F1.
    pub macro_f1: String,
    /// Its 95 % interval.
    pub macro_f1_ci: String,
    /// Per-fold accuracy, `mean ± std` (%).
    pub folds: String,
    /// Latency `p50 / p99` (ms) or `—`.
    pub latency: String,
    /// Model size or `—`.
    pub size: String,
    /// Training time or `—`.
    pub training: String,
    /// Producer.
    pub producer: String,
    /// Shortened code version.
    pub code: String,
}

/// Formats the table cells of `entry` at `rank` (from 1).
pub(crate) fn entry_cells(rank: usize, entry: &BoardEntry) -> EntryCells {
    let s = &entry.scores;
    EntryCells {
        rank: rank.to_string(),
        window: secs(entry.window_s),
        accuracy: pct(s.pooled.accuracy),
        accuracy_ci: format!("[{}, {}]", pct(s.ci.accuracy.lo), pct(s.ci.accuracy.hi)),
        macro_f1: fixed(s.pooled.macro_f1, 3),
        macro_f1_ci: format!(
            "[{}, {}]",
            fixed(s.ci.macro_f1.lo, 3),
            fixed(s.ci.macro_f1.hi, 3)
        ),
        folds: format!(
            "{} ± {}",
            pct(s.fold_accuracy_mean),
            pct(s.fold_accuracy_std)
        ),
        latency: entry.latency.as_ref().map_or(NONE.into(), |l| {
            format!("{} / {}", ms(l.total_p50_ms), ms(l.total_p99_ms))
        }),
        size: entry.model_size_bytes.map_or(NONE.into(), bytes),
        training: entry.training_s.map_or(NONE.into(), duration),
        producer: entry.provenance.producer.clone(),
        code: short_code(&entry.provenance.code_version),
    }
}

/// Text cells of one paired comparison (unescaped).
pub(crate) struct ComparisonCells {
    /// Window length (s).
    pub window: String,
    /// Windows compared.
    pub windows: String,
    /// Accuracies `a` / `b` (%).
    pub accuracies: String,
    /// Difference in percentage points.
    pub difference: String,
    /// Its 95 % interval.
    pub difference_ci: String,
    /// Windows only `a` got right.
    pub only_a: String,
    /// Windows only `b` got right.
    pub only_b: String,
    /// McNemar p.
    pub p: String,
}

/// Formats the table cells of `cmp`.
pub(crate) fn comparison_cells(cmp: &Comparison) -> ComparisonCells {
    ComparisonCells {
        window: secs(cmp.window_s),
        windows: cmp.windows.to_string(),
        accuracies: format!("{} / {}", pct(cmp.accuracy_a), pct(cmp.accuracy_b)),
        difference: signed_pp(cmp.difference),
        difference_ci: format!(
            "[{}, {}]",
            signed_pp(cmp.difference_ci.lo),
            signed_pp(cmp.difference_ci.hi)
        ),
        only_a: cmp.only_a_correct.to_string(),
        only_b: cmp.only_b_correct.to_string(),
        p: p_value(cmp.mcnemar_p),
    }
}

/// Boards built by hand for the unit tests of the renderers.
#[cfg(test)]
pub(crate) mod fixtures {
    use std::collections::BTreeMap;

    use crate::board::{BoardEntry, BoardFile, BOARD_SCHEMA, BOARD_SCHEMA_VERSION};
    use crate::bootstrap::Interval;
    use crate::compare::Comparison;
    use crate::results::{
        BenchmarkInfo, ConfidenceIntervals, Hardware, Latency, Provenance, Scores,
    };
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
        let seed = name.bytes().map(u64::from).sum::<u64>();
        let folds: Vec<Metrics> = (0..5)
            .map(|f| metrics(classes, 60, acc, decline, seed + f))
            .collect();
        let pooled = metrics(classes, 300, acc, decline, seed + 99);
        let accs: Vec<f64> = folds.iter().map(|m| m.accuracy).collect();
        let mean = accs.iter().sum::<f64>() / accs.len() as f64;
        let std = (accs.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / accs.len() as f64).sqrt();
        let a = pooled.accuracy;
        let f = pooled.macro_f1;
        BoardEntry {
            name: name.into(),
            model: model.into(),
            window_s,
            predictions: format!("predictions/{name}.parquet"),
            predictions_sha256: "sha256:00".into(),
            scores: Scores {
                pooled,
                folds,
                fold_accuracy_mean: mean,
                fold_accuracy_std: std,
                ci: ConfidenceIntervals {
                    level: 0.95,
                    resamples: 1000,
                    seed: 7,
                    unit: "recording".into(),
                    accuracy: Interval {
                        lo: a - 0.04,
                        hi: (a + 0.035).min(1.0),
                    },
                    macro_f1: Interval {
                        lo: f - 0.05,
                        hi: (f + 0.04).min(1.0),
                    },
                },
            },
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
        }
    }

    /// A board with `entries` (re-ranked by pooled accuracy, ties by name) and a comparison
    /// of the first two at the same window length, when any.
    pub fn board(classes: &[&str], windows: &[f64], mut entries: Vec<BoardEntry>) -> BoardFile {
        entries.sort_by(|a, b| {
            b.scores
                .pooled
                .accuracy
                .total_cmp(&a.scores.pooled.accuracy)
                .then(a.name.cmp(&b.name))
        });
        let mut comparisons = Vec::new();
        for (i, a) in entries.iter().enumerate() {
            for b in &entries[i + 1..] {
                if a.window_s == b.window_s {
                    comparisons.push(Comparison {
                        a: a.name.clone(),
                        b: b.name.clone(),
                        window_s: a.window_s,
                        windows: 300,
                        accuracy_a: a.scores.pooled.accuracy,
                        accuracy_b: b.scores.pooled.accuracy,
                        difference: a.scores.pooled.accuracy - b.scores.pooled.accuracy,
                        difference_ci: Interval {
                            lo: -0.01,
                            hi: 0.08,
                        },
                        only_a_correct: 31,
                        only_b_correct: 12,
                        mcnemar_p: 0.00482,
                    });
                }
            }
        }
        BoardFile {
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
            },
            entries,
            comparisons,
        }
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
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn number_formats() {
        assert_eq!(pct(0.84469), "84.47");
        assert_eq!(signed_pp(0.0125), "+1.25");
        assert_eq!(signed_pp(-0.004), "-0.40");
        assert_eq!(signed_pp(0.0), "0.00");
        assert_eq!(secs(1.7), "1.7");
        assert_eq!(secs(3.0), "3");
        assert_eq!(secs(0.25), "0.25");
        assert_eq!(ms(0.0153), "0.015");
        assert_eq!(ms(0.0013), "0.0013");
        assert_eq!(ms(12.345), "12.3");
        assert_eq!(bytes(339_000), "339 kB");
        assert_eq!(bytes(1_234_567), "1.2 MB");
        assert_eq!(bytes(512), "512 B");
        assert_eq!(duration(0.27), "0.27 s");
        assert_eq!(duration(210.0), "3.5 min");
        assert_eq!(p_value(0.04821), "0.048");
        assert_eq!(p_value(0.0000123), "1.2e-5");
        assert_eq!(
            short_code("0123456789abcdef0123456789abcdef01234567-dirty"),
            "0123456789ab-dirty"
        );
        assert_eq!(short_code("unknown"), "unknown");
    }

    #[test]
    fn render_writes_both_files_deterministically() {
        let dir = tempfile::tempdir().unwrap();
        let board = fixtures::multi_window();
        render(dir.path(), &board).unwrap();
        let md = std::fs::read(dir.path().join(README)).unwrap();
        let page = std::fs::read(dir.path().join(INDEX_HTML)).unwrap();
        render(dir.path(), &board.clone()).unwrap();
        assert_eq!(std::fs::read(dir.path().join(README)).unwrap(), md);
        assert_eq!(std::fs::read(dir.path().join(INDEX_HTML)).unwrap(), page);
        assert!(!dir.path().join("README.partial").exists());
        assert!(!dir.path().join("index.partial").exists());
    }

    #[test]
    fn render_reports_an_unwritable_folder() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("no/such/board");
        let err = render(&missing, &fixtures::multi_window()).unwrap_err();
        assert!(err.to_string().contains("README"), "{err}");
    }
}
