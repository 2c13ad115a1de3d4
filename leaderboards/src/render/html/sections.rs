//! The page's text sections: the title band, the ranking, seed and paired-comparison tables,
//! the benchmark's definition and how to reproduce or submit. Their tables are the
//! Markdown board's ([`crate::render::tables`]), written as HTML.

use std::fmt::Write as _;

use super::table;
use crate::board::BoardFile;
use crate::render::svg::{self, escape};
use crate::render::tables;
use crate::render::text::{protocol, CLAIMED_NOTE, LEVELS_LEGEND, SEEDS_NOTE};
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

/// The ranked entries table; each row has `data-entry`.
pub(super) fn ranking(out: &mut String, board: &BoardFile) {
    out.push_str("<section class=\"card\" id=\"ranking\">\n<h2>Ranking</h2>\n");
    out.push_str(
        "<p class=\"lead\">Ranked by pooled accuracy over every test window of every fold. \
         Brackets: 95 % interval of a bootstrap over recordings (how many: CI units). Every \
         entry was re-scored by the board from its prediction file.</p>\n",
    );
    if board.entries.is_empty() {
        let _ = writeln!(
            out,
            "<p class=\"empty\">No entries yet. Submit one with <code>{}</code>.</p>\n</section>",
            escape(SUBMIT_COMMAND)
        );
        return;
    }
    out.push_str(&table::table(&tables::ranking(board)));
    out.push_str(
        "<p class=\"note\">Latency: features + classification per window, single thread, \
         batch 1; — when the run did not report it (e.g. external predictions). Training: \
         total fit time over folds as reported by the run.</p>\n<dl class=\"legend\">",
    );
    for (level, what) in LEVELS_LEGEND {
        let _ = write!(out, "<dt>{level}</dt><dd>{}</dd>", escape(what));
    }
    let _ = writeln!(
        out,
        "</dl>\n<p class=\"note\">{}</p>\n</section>",
        escape(CLAIMED_NOTE)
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
        escape(SEEDS_NOTE)
    );
    out.push_str(&table::table(&tables::seeds(board)));
    out.push_str("</section>\n");
}

/// The paired comparisons table.
pub(super) fn comparisons(out: &mut String, board: &BoardFile) {
    out.push_str("<section class=\"card\" id=\"comparisons\">\n<h2>Paired comparisons</h2>\n");
    if board.comparisons.is_empty() {
        out.push_str(
            "<p class=\"empty\">No paired comparisons: they need two entries at one window \
             length.</p>\n</section>\n",
        );
        return;
    }
    let _ = writeln!(
        out,
        "<p class=\"lead\">At each window length, the best entry against every other on the \
         same test windows, with recordings as the independent units (windows of one \
         recording overlap and are correlated): accuracy difference in percentage points \
         with its 95 % interval (paired bootstrap over recordings), the windows only one of \
         the two classifies correctly, and the two-sided p-value of the clustered McNemar \
         test over recordings (Durkalski et al. 2003, Stat. Med. 22:2417).</p>",
    );
    out.push_str(&table::table(&tables::comparisons(board)));
    out.push_str("</section>\n");
}

/// The benchmark's definition.
pub(super) fn benchmark(out: &mut String, board: &BoardFile) {
    out.push_str(
        "<section class=\"card\" id=\"benchmark\">\n<h2>Benchmark</h2>\n\
         <p class=\"lead\">Every entry was scored on exactly this benchmark: the id hashes the \
         dataset content, the split file and the task.</p>\n",
    );
    out.push_str(&table::table(&tables::benchmark(board, false)));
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
         <p class=\"lead\">Each entry's prediction file is kept under <code>predictions/</code> \
         with its SHA-256 in <code>board.json</code>. To add or replace entries, run the \
         benchmark and submit the run directory; the board re-scores the predictions against \
         the benchmark's truth and refuses edited metrics. <code>terrabench leaderboard \
         verify BOARD</code> re-scores every stored file and checks every hash; \
         <code>terrabench leaderboard reproduce BOARD [--entry NAME]</code> re-runs entries \
         made by built-in presets from their recipes.</p>\n\
         <pre><code>{}</code></pre>\n</section>",
        escape(SUBMIT_COMMAND)
    );
}
