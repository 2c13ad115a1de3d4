//! Rendering of a board: `README.md` (tables, readable on GitHub) and `index.html` (one
//! static, self-contained page: inline CSS, no scripts, no external resources, with inline
//! SVG plots drawn by hand: confusion matrices, accuracy vs window length, accuracy vs
//! latency, per-fold dispersion).
//!
//! Both are pure functions of the [`BoardFile`], so a board folder can be re-rendered at any
//! time and the same `board.json` always gives the same bytes (numbers with fixed
//! precision, no timestamps). The number formats live here, every table is built once
//! (`tables`, as the `table` model) and every sentence worded once (`text`), so the
//! Markdown and the HTML board always agree; [`markdown`] and [`html`] only differ in
//! markup and escaping, and [`svg`] holds the drawing helpers of the plots. [`docs`] builds
//! the documentation's views of a board from the same tables and formats, and refreshes
//! the marked board tables of Markdown documents.

use std::path::Path;

use crate::board::BoardFile;
use crate::bootstrap::Interval;
use crate::metrics::{Format, Metric};
use crate::scoring::Metrics;

pub mod docs;
#[cfg(test)]
pub(crate) mod fixtures;
pub mod html;
pub mod markdown;
pub mod svg;
pub(crate) mod table;
pub(crate) mod tables;
pub(crate) mod text;

/// File name of the rendered Markdown board.
pub const README: &str = "README.md";
/// File name of the rendered HTML board.
pub const INDEX_HTML: &str = "index.html";

/// Writes `board_dir/README.md` and `board_dir/index.html` for `board`, each atomically.
pub fn render(board_dir: &Path, board: &BoardFile) -> crate::Result<()> {
    board.check_integrity(&board_dir.join(crate::board::BOARD_JSON))?;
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

/// A figure of metric `m` as boards show it (`84.47` for a percentage, `0.845` for a
/// fraction), `—` when the board predates `m`.
pub(crate) fn figure(m: &Metric, x: Option<f64>) -> String {
    match (m.format, x) {
        (_, None) => NONE.into(),
        (Format::Percent, Some(x)) => pct(x),
        (Format::Fraction, Some(x)) => fixed(x, 3),
    }
}

/// An interval of metric `m`, `[lo, hi]` as its figure is shown, `—` when the board
/// predates it.
pub(crate) fn interval(m: &Metric, i: Option<Interval>) -> String {
    match i {
        Some(i) => format!("[{}, {}]", figure(m, Some(i.lo)), figure(m, Some(i.hi))),
        None => NONE.into(),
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

/// Colour of `model`: the palette's colour at its index among the board's models `ms`.
pub(crate) fn colour(ms: &[&str], model: &str) -> &'static str {
    svg::palette(ms.iter().position(|m| *m == model).unwrap_or(0))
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
