//! The page's text sections: the title band, the ranking, seed and paired-comparison tables,
//! the benchmark's definition and how to reproduce or submit. Their tables are the
//! Markdown board's ([`crate::render::tables`]), written as HTML.

use std::fmt::Write as _;

use super::table;
use crate::board::BoardFile;
use crate::render::svg::{self, escape};
use crate::render::tables;
use crate::render::text::{
    comparison_lines, figures_legend, prose, protocol, BENCHMARK_LEAD, CHECK_HOW, CLAIMED_NOTE,
    LATENCY_NOTE, LEVELS_LEGEND, RANKING_LEAD, SEEDS_NOTE, SUBMIT_HOW,
};
use crate::render::{secs, SUBMIT_COMMAND};

/// Title band: task, key facts, table of contents.
pub(super) fn header(out: &mut String, board: &BoardFile) {
    let b = &board.benchmark;
    out.push_str("<header class=\"top\"><div class=\"wrap\">\n");
    out.push_str("<p class=\"kicker\">terrabench leaderboard</p>\n");
    let _ = writeln!(out, "<h1>{}</h1>", escape(&b.task));
    out.push_str("<ul class=\"facts\">\n");
    let facts = [
        (
            "dataset",
            format!("{} {}", escape(&b.dataset), escape(&b.dataset_version)),
        ),
        ("protocol", escape(&protocol(b))),
        ("folds", b.folds.to_string()),
        ("classes", b.classes.len().to_string()),
        (
            "MW",
            b.window_s
                .iter()
                .map(|w| format!("{} s", secs(*w)))
                .collect::<Vec<_>>()
                .join(", "),
        ),
        ("entries", board.entries.len().to_string()),
    ];
    for (k, v) in facts {
        let _ = writeln!(out, "<li>{k} <b>{v}</b></li>");
    }
    let _ = writeln!(
        out,
        "<li>benchmark <code>{}</code></li>",
        escape(&svg::ellipsize(&b.id, 24))
    );
    out.push_str("</ul>\n<nav class=\"toc\">");
    let mut toc = vec![
        ("ranking", "Ranking"),
        ("seeds", "Over seeds"),
        ("comparisons", "Paired comparisons"),
        ("figures", "Figures"),
        ("entries", "Per entry"),
        ("benchmark", "Benchmark"),
    ];
    if !board.history.is_empty() {
        toc.push(("history", "History"));
    }
    toc.push(("reproduce", "Reproduce"));
    for (id, label) in toc {
        let _ = write!(out, "<a href=\"#{id}\">{label}</a>");
    }
    out.push_str("</nav>\n</div></header>\n");
}

/// `s`, a sentence with `code` parts ([`prose`]), in HTML.
pub(super) fn sentence(s: &str) -> String {
    table::spans(&prose(s))
}

/// The ranked entries table (each row has `data-entry`), with the legends of the figures
/// and of the verification levels under it.
pub(super) fn ranking(out: &mut String, board: &BoardFile) {
    out.push_str("<section class=\"card\" id=\"ranking\">\n<h2>Ranking</h2>\n");
    if board.entries.is_empty() {
        let _ = writeln!(
            out,
            "<p class=\"empty\">No entries yet. Submit one with <code>{}</code>.</p>\n</section>",
            escape(SUBMIT_COMMAND)
        );
        return;
    }
    let _ = writeln!(out, "<p class=\"lead\">{}</p>", sentence(RANKING_LEAD));
    out.push_str(&table::table(&tables::ranking(board)));
    let _ = write!(
        out,
        "<p class=\"note\">{}</p>\n<dl class=\"legend\">",
        sentence(LATENCY_NOTE)
    );
    for (name, what) in figures_legend() {
        let _ = write!(out, "<dt>{}</dt><dd>{}</dd>", escape(name), sentence(&what));
    }
    out.push_str("</dl>\n<dl class=\"legend\">");
    for (level, what) in LEVELS_LEGEND {
        let _ = write!(out, "<dt>{level}</dt><dd>{}</dd>", sentence(what));
    }
    let _ = writeln!(
        out,
        "</dl>\n<p class=\"note\">{}</p>\n</section>",
        sentence(CLAIMED_NOTE)
    );
}

/// Each model over its training seeds, ranked by the mean.
pub(super) fn seeds(out: &mut String, board: &BoardFile) {
    if board.entries.is_empty() {
        return;
    }
    let _ = writeln!(
        out,
        "<section class=\"card\" id=\"seeds\">\n<h2>Models over training seeds</h2>\n\
         <p class=\"lead\">{}</p>",
        sentence(SEEDS_NOTE)
    );
    out.push_str(&table::table(&tables::seeds(board)));
    out.push_str("</section>\n");
}

/// The paired comparisons table.
pub(super) fn comparisons(out: &mut String, board: &BoardFile) {
    out.push_str("<section class=\"card\" id=\"comparisons\">\n<h2>Paired comparisons</h2>\n");
    let (lines, show) = comparison_lines(board);
    let class = if show { "lead" } else { "empty" };
    for l in &lines {
        let _ = writeln!(out, "<p class=\"{class}\">{}</p>", sentence(l));
    }
    if show {
        out.push_str(&table::table(&tables::comparisons(board)));
    }
    out.push_str("</section>\n");
}

/// The benchmark's definition.
pub(super) fn benchmark(out: &mut String, board: &BoardFile) {
    let _ = writeln!(
        out,
        "<section class=\"card\" id=\"benchmark\">\n<h2>Benchmark</h2>\n\
         <p class=\"lead\">{}</p>",
        sentence(BENCHMARK_LEAD)
    );
    out.push_str(&table::table(&tables::benchmark(board)));
    out.push_str("</section>\n");
}

/// Every change of the board, oldest first (nothing for a board without history).
pub(super) fn history(out: &mut String, board: &BoardFile) {
    if board.history.is_empty() {
        return;
    }
    out.push_str("<section class=\"card\" id=\"history\">\n<h2>History</h2>\n");
    out.push_str(&table::table(&tables::history(board)));
    out.push_str("</section>\n");
}

/// How to reproduce and submit.
pub(super) fn reproduce(out: &mut String) {
    let _ = writeln!(
        out,
        "<section class=\"card\" id=\"reproduce\">\n<h2>Reproduce and submit</h2>\n\
         <p class=\"lead\">{}</p>\n<pre><code>{}</code></pre>\n<p class=\"lead\">{}</p>\n\
         </section>",
        sentence(SUBMIT_HOW),
        escape(SUBMIT_COMMAND),
        sentence(CHECK_HOW)
    );
}
