//! The rendered board page in a real browser: a hand-built board (four entries, two window
//! lengths, one entry without latency, class and entry names with `&`, `<` and `"`) is
//! rendered into a temporary folder and opened with headless Chromium. The DOM Chromium
//! builds must hold a `data-entry` row for every entry and every SVG figure, the browser
//! must log no console message or uncaught error (the page has no scripts and no external
//! resources, so any such line is a bug), and a screenshot is written to
//! `target/test-artifacts/board.png` for a human to look at.
//!
//! Needs Debian's `chromium` (`.ci/run` installs it). Without it the test says `SKIPPED`
//! on a developer machine and fails under CI (`CI` set).

use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use terrabench_e2e::repo_root;
use terrabench_leaderboards::board::Reference;
use terrabench_leaderboards::board::{BoardEntry, BoardFile, BOARD_SCHEMA, BOARD_SCHEMA_VERSION};
use terrabench_leaderboards::bootstrap::Interval;
use terrabench_leaderboards::compare::{ClusteredMcNemar, Comparison};
use terrabench_leaderboards::evaluate::scores;
use terrabench_leaderboards::results::{BenchmarkInfo, Hardware, Latency, Provenance, Scores};
use terrabench_leaderboards::truth::{Truth, TruthWindow};

/// Longest a Chromium invocation may take before it is killed.
const CHROMIUM_TIMEOUT: Duration = Duration::from_secs(60);

/// `/usr/bin/chromium`, else `chromium` on `PATH`; `None` (SKIPPED, or a panic under CI)
/// when neither exists.
fn chromium() -> Option<PathBuf> {
    let fixed = PathBuf::from("/usr/bin/chromium");
    if fixed.exists() {
        return Some(fixed);
    }
    let found = Command::new("which")
        .arg("chromium")
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| PathBuf::from(String::from_utf8_lossy(&o.stdout).trim()))
        .filter(|p| p.exists());
    if found.is_none() {
        let msg = "chromium is not installed: this test opens the rendered board in headless \
                   Chromium (apt-get install chromium; .ci/run installs it)";
        if std::env::var_os("CI").is_some() {
            panic!("{msg}");
        }
        eprintln!("SKIPPED: {msg}");
    }
    found
}

/// Output of one Chromium run.
struct Run {
    stdout: String,
    stderr: String,
    success: bool,
}

/// Runs headless Chromium on `page` with `extra` arguments and a fresh empty profile,
/// killing it after [`CHROMIUM_TIMEOUT`].
fn run_chromium(bin: &Path, page: &Path, extra: &[String]) -> Run {
    let profile = tempfile::tempdir().expect("profile dir");
    let mut cmd = Command::new(bin);
    cmd.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--enable-logging=stderr",
        "--v=0",
    ])
    .arg(format!("--user-data-dir={}", profile.path().display()))
    .args(extra)
    .arg(format!("file://{}", page.display()))
    .stdin(Stdio::null())
    .stdout(Stdio::piped())
    .stderr(Stdio::piped());
    let mut child = cmd.spawn().expect("chromium starts");
    // Drain both pipes on threads so a chatty browser cannot block on a full pipe.
    let mut out_pipe = child.stdout.take().expect("stdout");
    let mut err_pipe = child.stderr.take().expect("stderr");
    let out_t = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = out_pipe.read_to_string(&mut s);
        s
    });
    let err_t = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = err_pipe.read_to_string(&mut s);
        s
    });
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait on chromium") {
            break status;
        }
        if start.elapsed() > CHROMIUM_TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            panic!(
                "chromium did not finish within {} s on {}",
                CHROMIUM_TIMEOUT.as_secs(),
                page.display()
            );
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    Run {
        stdout: out_t.join().unwrap_or_default(),
        stderr: err_t.join().unwrap_or_default(),
        success: status.success(),
    }
}

/// The scores of 480 windows of `classes` in 5 folds and 18 recordings, decided right
/// about `acc` of the time (a seeded LCG picks the errors), every `decline`-th window
/// declined when `decline > 0`: scored by `evaluate::scores`, as a board scores.
fn scored(classes: &[String], acc: f64, decline: usize, seed: u64) -> Scores {
    let (n, k) = (480usize, classes.len() as u64);
    let mut x = seed ^ 0x9e37_79b9_7f4a_7c15;
    let mut next = move || {
        x = x
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        x >> 33
    };
    let truth = Truth {
        benchmark_id: "sha256:html".into(),
        dataset_content_hash: "sha256:html".into(),
        classes: classes.to_vec(),
        folds: 5,
        window_s: 1.7,
        windows: (0..n)
            .map(|i| TruthWindow {
                id: i as u32,
                fold: (i / 96) as u32,
                recording: format!("rec-{:02}", i * 18 / n),
                start_ns: i as i64,
                end_ns: i as i64 + 1,
                label: (i as u64 % k) as u16,
            })
            .collect(),
    };
    let decisions: Vec<Option<u16>> = truth
        .windows
        .iter()
        .enumerate()
        .map(|(i, w)| {
            let t = w.label as u64;
            if decline > 0 && i % decline == 0 {
                None
            } else if (next() % 1000) as f64 / 1000.0 < acc {
                Some(t as u16)
            } else {
                Some(((t + 1 + next() % (k - 1)) % k) as u16)
            }
        })
        .collect();
    scores(&truth, &decisions)
}

/// One board entry.
fn entry(
    classes: &[String],
    name: &str,
    model: &str,
    window_s: f64,
    acc: f64,
    latency_ms: Option<f64>,
    decline: usize,
) -> BoardEntry {
    let seed = name.bytes().map(u64::from).sum::<u64>();
    BoardEntry {
        name: name.into(),
        model: model.into(),
        window_s,
        predictions: format!(
            "predictions/{}.parquet",
            name.replace(['<', '>', '"', '&', ' '], "_")
        ),
        predictions_sha256: format!("sha256:{:064x}", seed),
        scores: scored(classes, acc, decline, seed * 31),
        variants: Vec::new(),
        latency: latency_ms.map(|p50| Latency {
            windows: 500,
            features_p50_ms: p50 * 0.6,
            features_p99_ms: p50 * 0.9,
            classify_p50_ms: p50 * 0.4,
            classify_p99_ms: p50 * 0.6,
            total_p50_ms: p50,
            total_p99_ms: p50 * 1.5,
        }),
        model_size_bytes: latency_ms.map(|l| (l * 2.0e7) as usize),
        training_s: Some(0.3 + acc * 4.0),
        validation_accuracy: None,
        provenance: Provenance {
            terrabench_version: "0.1.0".into(),
            code_version: "2920a7e0c0ffee00000000000000000000000000".into(),
            seeds: BTreeMap::from([("split".to_string(), 21), ("bootstrap".to_string(), 7)]),
            hardware: Hardware {
                cpu: "test cpu".into(),
                cores: 2,
                memory_gib: Some(8.0),
                os: "linux".into(),
                arch: "x86_64".into(),
            },
            threads: 2,
            neural_backend: None,
            producer: if latency_ms.is_some() {
                "terrabench".into()
            } else {
                "external".into()
            },
        },
        recipe: None,
        verification: Default::default(),
        attempts: Vec::new(),
    }
}

/// At each window length, the best of `entries` (ranked) against every other.
fn comparisons(entries: &[BoardEntry]) -> Vec<Comparison> {
    let mut comparisons = Vec::new();
    for w in [1.7, 3.0] {
        let at: Vec<&BoardEntry> = entries.iter().filter(|e| e.window_s == w).collect();
        for other in &at[1..] {
            let (a, b) = (at[0], *other);
            let d = a.scores.pooled.accuracy() - b.scores.pooled.accuracy();
            comparisons.push(Comparison {
                a: a.name.clone(),
                b: b.name.clone(),
                entries_a: vec![a.name.clone()],
                entries_b: vec![b.name.clone()],
                window_s: w,
                windows: 480,
                recordings: 18,
                accuracy_a: a.scores.pooled.accuracy(),
                accuracy_b: b.scores.pooled.accuracy(),
                difference: d,
                difference_ci: Interval {
                    lo: d - 0.05,
                    hi: d + 0.04,
                },
                only_a_correct: 97.0,
                only_b_correct: 18.0,
                clustered_mcnemar: ClusteredMcNemar {
                    statistic: 9.8,
                    p: 0.0017,
                },
                p_holm: Some(0.0034),
            });
        }
    }
    comparisons
}

/// The board under test: ranked best first, comparisons at each window length.
/// The board's entries: (name, model, window s, accuracy, latency ms, every n-th window
/// declined).
fn entries(classes: &[String]) -> Vec<BoardEntry> {
    [
        (
            "svm-paper001@1.7s",
            "svm-paper001",
            1.7,
            0.845,
            Some(0.015),
            0,
        ),
        ("svm-paper001@3s", "svm-paper001", 3.0, 0.87, Some(0.021), 0),
        ("pnn-paper003@3s", "pnn-paper003", 3.0, 0.55, Some(0.091), 9),
        (
            "lab <team> & \"friends\"@1.7s",
            "external cnn",
            1.7,
            0.66,
            None,
            0,
        ),
    ]
    .into_iter()
    .map(|(name, model, w, acc, latency, decline)| {
        entry(classes, name, model, w, acc, latency, decline)
    })
    .collect()
}

fn board() -> BoardFile {
    let classes: Vec<String> = ["CONCRETE", "DIRT_ROAD", "PLOUGHED & wet", "UNPLOUGHED"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let mut entries = entries(&classes);
    terrabench_leaderboards::board::rank(&mut entries);
    let comparisons = comparisons(&entries);
    let references = [1.7, 3.0]
        .map(|w| Reference::Baseline {
            window_s: w,
            model: entries
                .iter()
                .find(|e| e.window_s == w)
                .unwrap()
                .name
                .clone(),
        })
        .to_vec();
    let mut board = BoardFile {
        schema: BOARD_SCHEMA.into(),
        schema_version: BOARD_SCHEMA_VERSION,
        benchmark: BenchmarkInfo {
            id: format!("sha256:{}", "ab12".repeat(16)),
            task: "vulpi-terrain & friends".into(),
            task_hash: format!("sha256:{}", "7a5c".repeat(16)),
            dataset: "vulpi".into(),
            dataset_version: "1.0.0".into(),
            dataset_content_hash: format!("sha256:{}", "c0ff".repeat(16)),
            split_hash: format!("sha256:{}", "5eed".repeat(16)),
            protocol: "partition".into(),
            folds: 5,
            classes,
            window_s: vec![1.7, 3.0],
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

/// `s` as the browser serialises an attribute value: `&` and `"` always escaped; newer
/// Chromium also escapes `<` and `>` in attributes, older does not, so both are accepted.
fn attribute_forms(s: &str) -> [String; 2] {
    let base = s.replace('&', "&amp;").replace('"', "&quot;");
    [base.clone(), base.replace('<', "&lt;").replace('>', "&gt;")]
}

/// Fails on any page console message or uncaught error Chromium logged on `stderr`.
fn assert_no_console_messages(stderr: &str) {
    let bad: Vec<&str> = stderr
        .lines()
        .filter(|l| l.contains("CONSOLE") || l.contains("Uncaught"))
        .collect();
    assert!(bad.is_empty(), "console messages:\n{}", bad.join("\n"));
}

#[test]
fn rendered_board_opens_in_chromium_without_console_errors() {
    let Some(bin) = chromium() else { return };
    let board = board();
    let dir = tempfile::tempdir().expect("board dir");
    terrabench_leaderboards::render::render(dir.path(), &board).expect("render");
    let page = dir.path().join("index.html");
    assert!(dir.path().join("README.md").exists());

    // 1. The DOM the browser builds.
    let run = run_chromium(&bin, &page, &["--dump-dom".to_string()]);
    assert!(run.success, "chromium --dump-dom failed:\n{}", run.stderr);
    let dom = &run.stdout;
    assert!(dom.contains("<svg"), "no svg in the DOM:\n{dom}");
    for e in &board.entries {
        let forms = attribute_forms(&e.name);
        assert!(
            forms
                .iter()
                .any(|f| dom.contains(&format!("<tr data-entry=\"{f}\""))),
            "no data-entry row for {:?} in the DOM",
            e.name
        );
    }
    for id in ["plot-window", "plot-latency", "plot-dispersion"] {
        assert!(dom.contains(&format!("id=\"{id}\"")), "figure {id} missing");
    }
    for rank in 1..=board.entries.len() {
        assert!(
            dom.contains(&format!("id=\"plot-confusion-{rank}\"")),
            "confusion matrix {rank} missing"
        );
    }
    let svgs = dom.matches("<svg").count();
    assert_eq!(svgs, 3 + board.entries.len(), "svg figures in the DOM");
    assert_eq!(
        dom.matches("<title id=\"plot-").count(),
        svgs,
        "every svg has a title"
    );
    // Class names with `&` arrive as text, not as markup.
    assert!(dom.contains("PLOUGHED &amp; wet"));
    assert!(!dom.contains("<team>"), "an entry name became markup");
    // No script, and the browser logged no page console message nor uncaught error.
    assert!(!dom.to_lowercase().contains("<script"));
    assert_no_console_messages(&run.stderr);

    // 2. A screenshot for a human.
    let artifacts = repo_root().join("target").join("test-artifacts");
    std::fs::create_dir_all(&artifacts).expect("target/test-artifacts");
    let png = artifacts.join("board.png");
    let _ = std::fs::remove_file(&png);
    let run = run_chromium(
        &bin,
        &page,
        &[
            format!("--screenshot={}", png.display()),
            "--window-size=1280,2400".to_string(),
        ],
    );
    assert!(run.success, "chromium --screenshot failed:\n{}", run.stderr);
    assert_no_console_messages(&run.stderr);
    let bytes = std::fs::read(&png).unwrap_or_else(|e| panic!("{}: {e}", png.display()));
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "not a PNG");
    // A blank 1280 × 2400 page compresses to a few kB; the rendered board is far larger.
    assert!(
        bytes.len() > 50_000,
        "screenshot is only {} bytes",
        bytes.len()
    );
    println!("board screenshot: {}", png.display());
}
