//! The board as one static HTML page (`index.html`): inline CSS, no JavaScript and no
//! external resource (fonts, images, scripts), so it opens from disk or any static host
//! without a console message. Its tables are the Markdown board's; its figures are inline
//! SVG drawn with [`super::svg`]:
//!
//! - accuracy vs window length, one line per model with 95 % CI bars (only when the board
//!   has more than one window length);
//! - accuracy vs latency (median total per-window latency, log scale) for entries that
//!   report latency;
//! - dispersion: each entry's per-fold accuracies and its pooled accuracy with CI;
//! - per entry, the pooled confusion matrix as a row-normalised heatmap (the declined
//!   column only when some window was declined).
//!
//! Each ranking row carries `data-entry="<entry name>"`; each figure is an `<svg>` with a
//! `<title>`. Every string from the board is escaped with [`svg::escape`].
//!
//! This module assembles the page; `sections` holds the sections with the board-wide
//! tables, `entries` the per-entry cards, `figures` the plots, `table` the HTML of a
//! [`crate::render::table::Table`] and `style` the CSS.

use std::fmt::Write as _;

use super::svg::escape;
use crate::board::BoardFile;

mod entries;
mod figures;
mod sections;
mod style;
mod table;

pub(crate) use table::table;

/// Renders the whole `index.html`.
pub fn render_html(board: &BoardFile) -> String {
    let b = &board.benchmark;
    let mut out = String::new();
    out.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    out.push_str("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
    let _ = writeln!(
        out,
        "<title>Leaderboard: {} — terrabench</title>",
        escape(&b.task)
    );
    // An empty data: icon: the browser asks for no /favicon.ico (no failed request).
    out.push_str("<link rel=\"icon\" href=\"data:,\">\n");
    let _ = writeln!(out, "<style>{}</style>\n</head>\n<body>", style::CSS);

    sections::header(&mut out, board);
    out.push_str("<main class=\"wrap\">\n");
    sections::ranking(&mut out, board);
    sections::seeds(&mut out, board);
    sections::comparisons(&mut out, board);
    figures::figures(&mut out, board);
    entries::per_entry(&mut out, board);
    sections::benchmark(&mut out, board);
    sections::history(&mut out, board);
    sections::reproduce(&mut out);
    out.push_str("</main>\n");
    let _ = writeln!(
        out,
        "<footer>Generated from <code>board.json</code> by terrabench-leaderboards {}. \
         Static page: no scripts, no external resources.</footer>\n</body>\n</html>",
        env!("CARGO_PKG_VERSION")
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::fixtures;

    /// Every `<svg` has a `<title` right after it.
    fn svgs_have_titles(page: &str) -> usize {
        let mut n = 0;
        for part in page.split("<svg ").skip(1) {
            let head = &part[..part.find("</svg>").expect("closed svg")];
            assert!(head.contains("<title id="), "svg without title");
            n += 1;
        }
        n
    }

    #[test]
    fn page_is_static_and_self_contained() {
        let page = render_html(&fixtures::multi_window());
        assert!(page.starts_with("<!DOCTYPE html>"));
        let lower = page.to_lowercase();
        assert!(!lower.contains("<script"));
        assert!(!lower.contains("javascript:"));
        // The SVG namespace is a name, not a resource.
        assert!(!lower
            .replace("http://www.w3.org/2000/svg", "")
            .contains("http://"));
        assert!(!lower.contains("https://"));
        assert!(!lower.contains(" onload=") && !lower.contains(" onclick="));
        // 3 board figures + 1 confusion matrix per entry.
        assert_eq!(svgs_have_titles(&page), 3 + 4);
    }

    #[test]
    fn names_are_escaped_everywhere() {
        let board = fixtures::multi_window();
        let page = render_html(&board);
        assert!(!page.contains("<b>\""));
        assert!(!page.contains("<UNPLOUGHED>"));
        assert!(!page.contains("<terrain>"));
        assert!(page.contains("PLOUGHED &amp; wet"));
        assert!(page.contains("&lt;UNPLOUGHED&gt;"));
        assert!(page.contains("<h1>vulpi &lt;terrain&gt; &amp; co</h1>"));
        for e in &board.entries {
            assert!(
                page.contains(&format!("<tr data-entry=\"{}\"", escape(&e.name))),
                "{}",
                e.name
            );
        }
        assert!(page.contains("data-entry=\"pnn &quot;&lt;b&gt;&quot; &amp; co@1.7s\""));
        // No raw ampersand that is not a character reference.
        for (i, _) in page.match_indices('&') {
            let rest = &page[i..];
            let semi = rest.find(';').expect("reference ends");
            assert!(
                semi <= 6
                    && rest[1..semi]
                        .chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '#'),
                "raw & at {}",
                &rest[..rest.len().min(20)]
            );
        }
    }

    #[test]
    fn same_board_same_bytes() {
        let a = render_html(&fixtures::multi_window());
        let b = render_html(&fixtures::multi_window());
        assert_eq!(a, b);
        assert!(!a.contains("NaN") && !a.contains("inf"));
        assert!(!a.contains("-0.0 ") && !a.contains("\"-0.0\""));
    }

    #[test]
    fn multi_window_board_plots_accuracy_vs_window() {
        let page = render_html(&fixtures::multi_window());
        assert!(page.contains("id=\"plot-window\""));
        assert!(page.contains("<path class=\"series\""));
        assert!(page.contains("id=\"plot-latency\""));
        // The entry without latency is named under the latency plot.
        assert!(page.contains("Not shown (no latency): pnn &quot;&lt;b&gt;&quot; &amp; co@1.7s."));
    }

    #[test]
    fn single_window_no_latency_board_says_so() {
        let page = render_html(&fixtures::single_window_no_latency());
        assert!(!page.contains("id=\"plot-window\""));
        assert!(page.contains("Every entry uses one window length (1.7 s)"));
        assert!(!page.contains("id=\"plot-latency\""));
        assert!(page.contains("No entry reports latency"));
        assert!(page.contains("id=\"plot-dispersion\""));
        assert_eq!(svgs_have_titles(&page), 1 + 2);
        assert!(page.contains("<td class=\"n\">—</td>"));
    }

    #[test]
    fn declined_column_only_when_some_window_was_declined() {
        let board = fixtures::multi_window();
        let page = render_html(&board);
        let with = board
            .entries
            .iter()
            .position(|e| e.scores.pooled.declined > 0)
            .expect("fixture declines");
        for (i, _) in board.entries.iter().enumerate() {
            let start = page
                .find(&format!("id=\"plot-confusion-{}\"", i + 1))
                .unwrap();
            let svg_part = &page[start..start + page[start..].find("</svg>").unwrap()];
            assert_eq!(
                svg_part.contains(">declined</text>"),
                i == with,
                "entry {i}"
            );
            let k = board.benchmark.classes.len();
            let cells = svg_part.matches("<rect class=\"cell\"").count();
            assert_eq!(cells, k * (k + usize::from(i == with)));
        }
    }

    #[test]
    fn empty_board_renders() {
        let mut board = fixtures::single_window_no_latency();
        board.entries.clear();
        board.comparisons.clear();
        let page = render_html(&board);
        assert!(page.contains("No entries yet"));
        assert!(!page.contains("<svg"));
    }
}
