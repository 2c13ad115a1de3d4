//! The board as GitHub-flavoured Markdown (`README.md`): the benchmark, the ranked entries,
//! the paired comparisons, per-entry per-class figures and how to reproduce or submit.
//!
//! Every string taken from the board is escaped for Markdown tables ([`escape`]), so an
//! entry or class name with `|`, `<`, `&`, `*` or `_` cannot break the layout.

use std::fmt::Write as _;

use super::table::{Emphasis, Layout, Span, Table, Target};
use super::tables;
use super::text::{
    comparison_lines, figures_legend, prose, summary, verification_note, ABLATION_HEADING,
    BENCHMARK_LEAD, CHECK_HOW, CLAIMED_NOTE, LATENCY_NOTE, LEVELS_LEGEND, PER_ENTRY_LEAD,
    RANKING_LEAD, SEEDS_NOTE, SUBMIT_HOW,
};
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

/// `spans` (a sentence, [`prose`]) in Markdown.
fn inline(spans: &[Span]) -> String {
    self::spans(spans, false)
}

/// `s`, a sentence with `code` parts ([`prose`]), in Markdown.
fn sentence(s: &str) -> String {
    inline(&prose(s))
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
        "Entries on benchmark {} ({} {}, {} protocol, {} folds). Generated from \
         `board.json`; do not edit by hand.\n",
        code(&b.id),
        escape(&b.dataset),
        escape(&b.dataset_version),
        escape(&b.protocol),
        b.folds
    );
}

/// The benchmark's definition, with the class and entry counts.
fn benchmark(out: &mut String, board: &BoardFile) {
    let _ = writeln!(out, "## Benchmark\n\n{}\n", sentence(BENCHMARK_LEAD));
    out.push_str(&table(&tables::benchmark(board)));
    out.push('\n');
}

/// The ranked entries table; each entry links to its per-entry section. Under it the
/// legends of the figures and of the verification levels.
fn ranking(out: &mut String, board: &BoardFile) {
    out.push_str("## Ranking\n\n");
    if board.entries.is_empty() {
        let _ = writeln!(out, "No entries yet. Submit one with `{SUBMIT_COMMAND}`.\n");
        return;
    }
    let _ = writeln!(out, "{}\n", sentence(RANKING_LEAD));
    out.push_str(&table(&tables::ranking(board)));
    let _ = writeln!(out, "\n{}\n\nFigures:\n", sentence(LATENCY_NOTE));
    for (name, what) in figures_legend() {
        let _ = writeln!(out, "- **{}**: {}", escape(name), sentence(&what));
    }
    out.push_str("\nVerification levels:\n\n");
    for (level, what) in LEVELS_LEGEND {
        let _ = writeln!(out, "- **{level}**: {}", sentence(what));
    }
    let _ = writeln!(out, "\n{}\n", sentence(CLAIMED_NOTE));
}

/// Each model over its training seeds, ranked by the mean.
fn seeds(out: &mut String, board: &BoardFile) {
    if board.entries.is_empty() {
        return;
    }
    let _ = writeln!(
        out,
        "## Models over training seeds\n\n{}\n",
        sentence(SEEDS_NOTE)
    );
    out.push_str(&table(&tables::seeds(board)));
    out.push('\n');
}

/// The paired comparisons table.
fn comparisons(out: &mut String, board: &BoardFile) {
    out.push_str("## Paired comparisons\n\n");
    let (lines, show) = comparison_lines(board);
    for l in &lines {
        let _ = writeln!(out, "{}\n", sentence(l));
    }
    if show {
        out.push_str(&table(&tables::comparisons(board)));
        out.push('\n');
    }
}

/// One section per entry: its facts, per-class table and fusion ablation if any.
fn per_class(out: &mut String, board: &BoardFile) {
    if !board.entries.is_empty() {
        let _ = writeln!(out, "## Per entry\n\n{}\n", sentence(PER_ENTRY_LEAD));
    }
    for (i, e) in board.entries.iter().enumerate() {
        entry_section(out, board, i + 1, e);
    }
}

/// The section of entry `e` at `rank` (from 1): its facts, verification, per-class
/// table and fusion ablation.
fn entry_section(out: &mut String, board: &BoardFile, rank: usize, e: &BoardEntry) {
    let _ = writeln!(out, "### {}\n", escape(&entry_heading(rank, &e.name)));
    let facts: Vec<String> = summary(e).iter().map(|f| inline(f)).collect();
    let _ = writeln!(out, "{}.\n", facts.join(", "));
    let _ = writeln!(out, "{}\n", escape(&verification_note(e)));
    out.push_str(&table(&tables::per_class(board, &e.scores.pooled)));
    out.push('\n');
    if !e.variants.is_empty() {
        let _ = writeln!(out, "{ABLATION_HEADING}:\n");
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
    let _ = writeln!(
        out,
        "## Reproduce and submit\n\n{}\n\n```sh\n{SUBMIT_COMMAND}\n```\n\n{}\n\n\
         `index.html` in this folder shows the same tables with plots (confusion matrices, \
         accuracy vs window length and latency, per-fold dispersion).",
        sentence(SUBMIT_HOW),
        sentence(CHECK_HOW)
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
            "## Per entry",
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
        // One ranking row per entry, each with the table's column count (one per figure).
        let rows: Vec<&str> = md
            .lines()
            .filter(|l| l.starts_with("| ") && l.contains("](#"))
            .collect();
        assert_eq!(rows.len(), board.entries.len());
        for r in rows {
            let columns = 11 + crate::metrics::ALL.len();
            assert_eq!(r.matches(" | ").count() + 1, columns, "{r}");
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
            md.contains("| clustered McNemar p, Holm-adjusted (Durkalski 2003; Holm 1979) |"),
            "{md}"
        );
        assert!(md.contains("Holm-adjusted over every comparison on this board"));
        assert!(md.contains("the reference is `svm`, the baseline the board declares"));
        assert!(
            md.contains("| 1 / 1 | 300 | 18 | "),
            "seeds, windows, then recordings"
        );
        assert!(md.contains(" | 31 | 12 | 0.012 |"), "{md}");
        assert!(md.contains("| CI units (recordings) |"));
    }

    #[test]
    fn empty_board_renders() {
        let mut board = fixtures::single_window_no_latency();
        board.entries.clear();
        board.comparisons.clear();
        board.references = Some(Vec::new());
        let md = render_markdown(&board);
        assert!(md.contains("No entries yet"));
        assert!(md.contains("No paired comparisons"));
    }
}
