//! The page's text sections: the title band, the ranking, seed and paired-comparison tables,
//! the benchmark's definition and how to reproduce or submit. Their cells are the
//! Markdown board's ([`crate::render::cells`]), escaped for HTML.

use std::fmt::Write as _;

use super::colour;
use crate::board::BoardFile;
use crate::render::cells::{
    benchmark_rows, comparison_cells, entry_cells, history_rows, protocol, seed_cells,
    CLAIMED_NOTE, LEVELS_LEGEND, P_METHOD, SEEDS_NOTE,
};
use crate::render::svg::{self, escape};
use crate::render::{models, secs, SUBMIT_COMMAND};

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
    let ms = models(board);
    out.push_str(
        "<div class=\"scroll\"><table class=\"data\" id=\"ranking-table\">\n<thead><tr>\
         <th class=\"n\">rank</th><th>entry</th><th>model</th><th>verified</th>\
         <th class=\"n\">MW (s)</th>\
         <th class=\"n\">accuracy %<br>[95 % CI]</th><th class=\"n\">macro-F1<br>[95 % CI]</th>\
         <th class=\"n\">CI units<br>(recordings)</th>\
         <th class=\"n\">per-fold accuracy %<br>mean ± std</th>\
         <th class=\"n\">latency (ms)<br>p50 / p99, claimed</th>\
         <th class=\"n\">model size<br>claimed</th>\
         <th class=\"n\">training<br>claimed</th><th>producer / code</th></tr></thead>\n<tbody>\n",
    );
    for (i, e) in board.entries.iter().enumerate() {
        let cells = entry_cells(i + 1, e);
        let _ = writeln!(
            out,
            "<tr data-entry=\"{name}\"{best}><td class=\"n\"><span class=\"rank\">{}</span></td>\
             <td class=\"entry\"><a href=\"#entry-{}\">{name}</a></td>\
             <td><span class=\"sw\" style=\"background:{}\"></span>{}</td>\
             <td class=\"level\">{}</td><td class=\"n\">{}</td>\
             <td class=\"n\"><span class=\"big\">{}</span><span class=\"sub2\">{}</span></td>\
             <td class=\"n\">{}<span class=\"sub2\">{}</span></td><td class=\"n\">{}</td>\
             <td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td>\
             <td class=\"n\">{}</td><td>{}<span class=\"sub2\"><code>{}</code></span></td></tr>",
            cells.rank,
            i + 1,
            colour(&ms, &e.model),
            escape(&e.model),
            cells.level,
            cells.window,
            cells.accuracy,
            cells.accuracy_ci,
            cells.macro_f1,
            cells.macro_f1_ci,
            cells.units,
            cells.folds,
            cells.latency,
            cells.size,
            cells.training,
            escape(&cells.producer),
            escape(&cells.code),
            name = escape(&e.name),
            best = if i == 0 { " class=\"best\"" } else { "" },
        );
    }
    out.push_str("</tbody></table></div>\n");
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
         <p class=\"lead\">{}</p>\n<div class=\"scroll\"><table class=\"data\" id=\"seeds-table\">\n\
         <thead><tr><th class=\"n\">rank</th><th>model entry</th><th>model</th>\
         <th class=\"n\">MW (s)</th><th class=\"n\">seeds</th>\
         <th class=\"n\">accuracy %<br>mean ± sd</th><th class=\"n\">macro-F1<br>mean</th>\
         <th>per seed (accuracy %)</th></tr></thead>\n<tbody>",
        escape(SEEDS_NOTE)
    );
    for c in seed_cells(board) {
        let _ = writeln!(
            out,
            "<tr><td class=\"n\">{}</td><td class=\"entry\">{}</td><td>{}</td>\
             <td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td>\
             <td class=\"n\">{}</td><td>{}</td></tr>",
            c.rank,
            escape(&c.name),
            escape(&c.model),
            c.window,
            c.seeds,
            c.accuracy,
            c.macro_f1,
            escape(&c.per_seed)
        );
    }
    out.push_str("</tbody></table></div>\n</section>\n");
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
         test over recordings (Durkalski et al. 2003, Stat. Med. 22:2417).</p>\n\
         <div class=\"scroll\"><table class=\"data\" id=\"comparison-table\">\n<thead><tr>\
         <th>a</th><th>vs b</th><th class=\"n\">MW (s)</th><th class=\"n\">windows</th>\
         <th class=\"n\">recordings</th>\
         <th class=\"n\">accuracy a / b %</th><th class=\"n\">difference (pp) [95 % CI]</th>\
         <th class=\"n\">only a correct</th><th class=\"n\">only b correct</th>\
         <th class=\"n\">{P_METHOD}</th></tr></thead>\n<tbody>",
    );
    for cmp in &board.comparisons {
        let cells = comparison_cells(cmp);
        // Significant at 5 % when the interval excludes 0.
        let class = if cmp.difference_ci.lo > 0.0 {
            " class=\"pos\""
        } else if cmp.difference_ci.hi < 0.0 {
            " class=\"neg\""
        } else {
            ""
        };
        let _ = writeln!(
            out,
            "<tr><td>{}</td><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td>\
             <td class=\"n\">{}</td>\
             <td class=\"n\">{}</td><td class=\"n\"><span{class}>{}</span>\
             <span class=\"ci\">{}</span></td><td class=\"n\">{}</td><td class=\"n\">{}</td>\
             <td class=\"n\">{}</td></tr>",
            escape(&cmp.a),
            escape(&cmp.b),
            cells.window,
            cells.windows,
            cells.recordings,
            cells.accuracies,
            cells.difference,
            cells.difference_ci,
            cells.only_a,
            cells.only_b,
            cells.p
        );
    }
    out.push_str("</tbody></table></div>\n");
    out.push_str("</section>\n");
}

/// The benchmark's definition.
pub(super) fn benchmark(out: &mut String, board: &BoardFile) {
    out.push_str(
        "<section class=\"card\" id=\"benchmark\">\n<h2>Benchmark</h2>\n\
         <p class=\"lead\">Every entry was scored on exactly this benchmark: the id hashes the \
         dataset content, the split file and the task.</p>\n<table class=\"kv\">\n",
    );
    let code = |s: &str| format!("<code>{}</code>", escape(s));
    let rows = benchmark_rows(board, &escape, &code);
    for (k, v) in rows {
        let _ = writeln!(out, "<tr><th>{k}</th><td>{v}</td></tr>");
    }
    out.push_str("</table>\n</section>\n");
}

/// Every change of the board, oldest first (nothing for a board without history).
pub(super) fn history(out: &mut String, board: &BoardFile) {
    let rows = history_rows(board);
    if rows.is_empty() {
        return;
    }
    out.push_str(
        "<section class=\"card\" id=\"history\">\n<h2>History</h2>\n\
         <div class=\"scroll\"><table class=\"data\">\n<thead><tr><th>at (UTC)</th><th>by</th>\
         <th>action</th><th>entries</th><th>code</th></tr></thead>\n<tbody>\n",
    );
    for r in rows {
        let [at, by, action, entries, code] = r.map(|c| escape(&c));
        let _ = writeln!(
            out,
            "<tr><td>{at}</td><td>{by}</td><td>{action}</td><td>{entries}</td>\
             <td><code>{code}</code></td></tr>"
        );
    }
    out.push_str("</tbody></table></div>\n</section>\n");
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
