//! The board as GitHub-flavoured Markdown (`README.md`): the benchmark, the ranked entries,
//! the paired comparisons, per-entry per-class figures and how to reproduce or submit.
//!
//! Every string taken from the board is escaped for Markdown tables ([`escape`]), so an
//! entry or class name with `|`, `<`, `&`, `*` or `_` cannot break the layout.

use std::fmt::Write as _;

use super::table::{Emphasis, Layout, Span, Table, Target};
use super::tables;
use super::text::{summary_cells, verification_note, CLAIMED_NOTE, LEVELS_LEGEND, SEEDS_NOTE};
use super::SUBMIT_COMMAND;
use crate::board::{BoardEntry, BoardFile};

/// Escapes `s` for inline Markdown (inside a table cell): HTML-significant characters
/// become character references, Markdown punctuation gets a backslash, `|` becomes `\|`
/// and line breaks become spaces.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '|' => out.push_str("\\|"),
            '\\' | '`' | '*' | '_' | '[' | ']' | '#' | '~' => {
                out.push('\\');
                out.push(ch);
            }
            '\n' | '\r' | '\t' => out.push(' '),
            _ => out.push(ch),
        }
    }
    out
}

/// `s` as inline code when it can be (hashes, ids), else escaped text.
fn code(s: &str) -> String {
    if s.is_empty() || s.contains('`') || s.contains(['\n', '\r']) {
        escape(s)
    } else {
        format!("`{}`", s.replace('|', "\\|"))
    }
}

/// GitHub's heading anchor of a heading text (lower case, spaces to `-`, punctuation
/// dropped) — used for the links from the ranking to the per-class sections.
fn anchor(text: &str) -> String {
    text.chars()
        .filter_map(|c| {
            if c.is_alphanumeric() || c == '-' || c == '_' {
                Some(c.to_lowercase().collect::<String>())
            } else if c == ' ' {
                Some("-".into())
            } else {
                None
            }
        })
        .collect()
}

/// Heading of the per-class section of the entry at `rank`.
fn entry_heading(rank: usize, name: &str) -> String {
    format!("{rank}. {name}")
}

/// `t` as a GitHub table: the header row (bare bars for a key-value table), the
/// alignment row, one line per row.
pub(crate) fn table(t: &Table) -> String {
    let mut out = String::from("|");
    for c in &t.columns {
        match t.layout {
            Layout::KeyValue => out.push_str(" |"),
            Layout::Data { .. } => {
                let _ = write!(out, " {} |", c.header.one_line());
            }
        }
    }
    out.push_str("\n|");
    for c in &t.columns {
        out.push_str(if c.right() { "---:|" } else { "---|" });
    }
    out.push('\n');
    for r in &t.rows {
        let cells: Vec<String> = r.cells.iter().map(|c| spans(c, r.best)).collect();
        let _ = writeln!(out, "| {} |", cells.join(" | "));
    }
    out
}

/// The cell `spans` in Markdown; `best` marks the best-ranked row.
fn spans(spans: &[Span], best: bool) -> String {
    spans
        .iter()
        .map(|s| match s {
            Span::Text(t) => escape(t),
            Span::Code(t) => code(t),
            Span::Number(t) => t.clone(),
            Span::Link {
                text,
                to: Target::Entry { rank },
            } => format!(
                "[{}](#{})",
                escape(text),
                anchor(&entry_heading(*rank, text))
            ),
            Span::Emphasis(Emphasis::Primary, t) if best => format!("**{t}**"),
            Span::Emphasis(_, t) => t.clone(),
            Span::Swatch(_) => String::new(),
            Span::Rank(n) => n.to_string(),
            Span::Below { sep, spans: below } => format!("{sep}{}", self::spans(below, best)),
            Span::Beside(t) => format!(" {t}"),
        })
        .collect()
}

/// Renders the whole `README.md`.
pub fn render_markdown(board: &BoardFile) -> String {
    let mut out = String::new();
    intro(&mut out, board);
    benchmark(&mut out, board);
    ranking(&mut out, board);
    seeds(&mut out, board);
    comparisons(&mut out, board);
    per_class(&mut out, board);
    history(&mut out, board);
    reproduce(&mut out);
    out
}

/// Title and what the board is.
fn intro(out: &mut String, board: &BoardFile) {
    let b = &board.benchmark;
    let _ = writeln!(out, "# Leaderboard: {}\n", escape(&b.task));
    let _ = writeln!(
        out,
        "Entries on benchmark {} ({} {}, {} protocol, {} folds), ranked by pooled accuracy \
         over every test window of every fold. Intervals are 95 % percentile intervals of a \
         bootstrap over recordings (how many: the CI units column), the independent units of \
         every interval and p-value here; every entry was re-scored by the board from its \
         prediction file. Generated from `board.json`; do not edit by hand.\n",
        code(&b.id),
        escape(&b.dataset),
        escape(&b.dataset_version),
        escape(&b.protocol),
        b.folds
    );
}

/// The benchmark's definition, with the class and entry counts.
fn benchmark(out: &mut String, board: &BoardFile) {
    out.push_str("## Benchmark\n\n");
    out.push_str(&table(&tables::benchmark(board, true)));
    out.push('\n');
}

/// The ranked entries table; each entry links to its per-class section.
fn ranking(out: &mut String, board: &BoardFile) {
    out.push_str("## Ranking\n\n");
    if board.entries.is_empty() {
        let _ = writeln!(out, "No entries yet. Submit one with `{SUBMIT_COMMAND}`.\n");
        return;
    }
    out.push_str(&table(&tables::ranking(board)));
    out.push_str(
        "\nLatency: features + classification per window, single thread, batch 1 \
         (— when the run did not report it, e.g. external predictions). Training: total \
         fit time over folds as the run reported it.\n",
    );
    out.push_str("\nVerification levels:\n\n");
    for (level, what) in LEVELS_LEGEND {
        let _ = writeln!(out, "- **{level}**: {what}");
    }
    let _ = writeln!(out, "\n{CLAIMED_NOTE}\n");
}

/// Each model over its training seeds, ranked by the mean.
fn seeds(out: &mut String, board: &BoardFile) {
    if board.entries.is_empty() {
        return;
    }
    let _ = writeln!(out, "## Models over training seeds\n\n{SEEDS_NOTE}\n");
    out.push_str(&table(&tables::seeds(board)));
    out.push('\n');
}

/// The paired comparisons table.
fn comparisons(out: &mut String, board: &BoardFile) {
    out.push_str("## Paired comparisons\n\n");
    if board.comparisons.is_empty() {
        out.push_str("No paired comparisons: they need two entries at one window length.\n\n");
        return;
    }
    let _ = writeln!(
        out,
        "At each window length, the best entry against every other on the same test \
         windows, with recordings as the independent units (windows of one recording \
         overlap and are correlated): accuracy difference in percentage points with its 95 % \
         interval (paired bootstrap over recordings), the windows only one of the two gets \
         right, and the two-sided p-value of the clustered McNemar test over recordings \
         (Durkalski et al. 2003, Stat. Med. 22:2417).\n",
    );
    out.push_str(&table(&tables::comparisons(board)));
    out.push('\n');
}

/// One section per entry: its summary, per-class table and fusion ablation if any.
fn per_class(out: &mut String, board: &BoardFile) {
    if !board.entries.is_empty() {
        out.push_str("## Per class\n\nPooled over every fold's test windows.\n\n");
    }
    for (i, e) in board.entries.iter().enumerate() {
        entry_section(out, board, i + 1, e);
    }
}

/// The per-class section of entry `e` at `rank` (from 1).
fn entry_section(out: &mut String, board: &BoardFile, rank: usize, e: &BoardEntry) {
    let s = summary_cells(e);
    let _ = writeln!(out, "### {}\n", escape(&entry_heading(rank, &e.name)));
    let mut note = format!(
        "Model {}, MW = {} s, {} windows, accuracy {} %, macro-F1 {}",
        escape(&e.model),
        s.window,
        s.windows,
        s.accuracy,
        s.macro_f1
    );
    if s.declined > 0 {
        let _ = write!(note, ", {} declined (counted as errors)", s.declined);
    }
    let _ = writeln!(out, "{note}.\n");
    let _ = writeln!(out, "{}\n", escape(&verification_note(e)));
    out.push_str(&table(&tables::per_class(board, &e.scores.pooled)));
    out.push('\n');
    if !e.variants.is_empty() {
        out.push_str("Fusion ablation (claimed: as the run reported it, not re-scored):\n\n");
        out.push_str(&table(&tables::variants(&e.variants)));
        out.push('\n');
    }
}

/// Every change of the board, oldest first.
fn history(out: &mut String, board: &BoardFile) {
    if board.history.is_empty() {
        return;
    }
    out.push_str("## History\n\n");
    out.push_str(&table(&tables::history(board)));
    out.push('\n');
}

/// How to reproduce and submit.
fn reproduce(out: &mut String) {
    out.push_str("## Reproduce and submit\n\n");
    let _ = writeln!(
        out,
        "Every entry's prediction file is kept under `predictions/` with its SHA-256 in \
         `board.json`. To add or replace entries, run the benchmark (any producer) and submit \
         the run directory; the board re-scores the predictions against the benchmark's \
         truth and refuses edited metrics:\n\n```sh\n{SUBMIT_COMMAND}\n```\n\n\
         `terrabench leaderboard verify BOARD` re-scores every stored prediction file and \
         checks every hash; `terrabench leaderboard reproduce BOARD [--entry NAME]` re-runs \
         entries made by built-in presets from their recipes.\n\n\
         `index.html` in this folder shows the same tables with plots (confusion matrices, \
         accuracy vs window length and latency, per-fold dispersion)."
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::fixtures;

    #[test]
    fn escapes_table_breakers() {
        assert_eq!(escape("a|b"), "a\\|b");
        assert_eq!(escape("<x> & y"), "&lt;x&gt; &amp; y");
        assert_eq!(escape("DIRT_ROAD*"), "DIRT\\_ROAD\\*");
        assert_eq!(code("sha256:ab|c"), "`sha256:ab\\|c`");
        assert_eq!(code("a`b"), "a\\`b");
    }

    #[test]
    fn markdown_has_every_section_and_escapes_names() {
        let board = fixtures::multi_window();
        let md = render_markdown(&board);
        assert!(md.starts_with("# Leaderboard: vulpi &lt;terrain&gt; &amp; co\n"));
        for h in [
            "## Benchmark",
            "## Ranking",
            "## Paired comparisons",
            "## Per class",
            "## Reproduce and submit",
        ] {
            assert!(md.contains(h), "{h}");
        }
        assert!(md.contains(SUBMIT_COMMAND));
        assert!(
            !md.contains("Fusion ablation"),
            "no variants, no ablation table"
        );
        let mut fused = board.clone();
        let pooled = fused.entries[0].scores.pooled.clone();
        fused.entries[0].variants = vec![crate::results::VariantScores {
            name: "product spectral+image".into(),
            pooled,
            fold_accuracy: vec![0.5],
        }];
        let md_fused = render_markdown(&fused);
        assert!(
            md_fused.contains("Fusion ablation") && md_fused.contains("| product spectral+image |")
        );
        assert!(md.contains("PLOUGHED &amp; wet"));
        assert!(md.contains("&lt;UNPLOUGHED&gt;"));
        assert!(!md.contains("<UNPLOUGHED>"));
        assert!(md.contains("pnn \"&lt;b&gt;\" &amp; co@1.7s"));
        // One ranking row per entry, each with the table's column count.
        let rows: Vec<&str> = md
            .lines()
            .filter(|l| l.starts_with("| ") && l.contains("](#"))
            .collect();
        assert_eq!(rows.len(), board.entries.len());
        for r in rows {
            assert_eq!(r.matches(" | ").count() + 1, 13, "{r}");
        }
        // The entry without latency shows a dash, the declined windows are noted.
        assert!(md.contains("| — |"));
        assert!(md.contains("declined (counted as errors)"));
        assert_eq!(md, render_markdown(&board.clone()));
    }

    #[test]
    fn comparisons_show_the_clustered_test_and_its_recordings() {
        let board = fixtures::single_window_no_latency();
        let md = render_markdown(&board);
        assert!(
            md.contains("| clustered McNemar p (Durkalski 2003) |"),
            "{md}"
        );
        assert!(md.contains("| 300 | 18 | "), "windows, then recordings");
        assert!(md.contains(" | 31 | 12 | 0.012 |"), "{md}");
        assert!(md.contains("| CI units (recordings) |"));
    }

    #[test]
    fn empty_board_renders() {
        let mut board = fixtures::single_window_no_latency();
        board.entries.clear();
        board.comparisons.clear();
        let md = render_markdown(&board);
        assert!(md.contains("No entries yet"));
        assert!(md.contains("No paired comparisons"));
    }
}
