//! The per-entry cards: each entry's confusion heatmap, per-class table and, when the run
//! reported one, its fusion ablation.

use std::fmt::Write as _;

use super::{figures, table};
use crate::board::{BoardEntry, BoardFile};
use crate::render::svg::escape;
use crate::render::text::{summary_cells, verification_note};
use crate::render::{colour, models, tables};

/// Per entry: confusion heatmap, per-class table, fusion ablation if any.
pub(super) fn per_entry(out: &mut String, board: &BoardFile) {
    out.push_str("<section class=\"card\" id=\"entries\">\n<h2>Per entry</h2>\n");
    if board.entries.is_empty() {
        out.push_str("<p class=\"empty\">No entries yet.</p>\n</section>\n");
        return;
    }
    out.push_str(
        "<p class=\"lead\">Pooled over every fold's test windows. Confusion matrices: rows are \
         the true class, colour is the share of the row; a declined column appears when the \
         model declined windows (counted as errors).</p>\n<div class=\"entries\">\n",
    );
    let ms = models(board);
    for (i, e) in board.entries.iter().enumerate() {
        entry_card(out, board, &ms, i + 1, e);
    }
    out.push_str("</div>\n</section>\n");
}

/// The card of entry `e` at `rank` (from 1); `ms` are the board's models.
fn entry_card(out: &mut String, board: &BoardFile, ms: &[&str], rank: usize, e: &BoardEntry) {
    let s = summary_cells(e);
    let _ = writeln!(out, "<article class=\"entry\" id=\"entry-{rank}\">");
    let _ = writeln!(
        out,
        "<h3><span class=\"rank\">{rank}</span> {}</h3>",
        escape(&e.name)
    );
    let mut sub = format!(
        "<span class=\"sw\" style=\"background:{}\"></span>{} · MW {} s · {} windows · \
         accuracy {} % · macro-F1 {}",
        colour(ms, &e.model),
        escape(&e.model),
        s.window,
        s.windows,
        s.accuracy,
        s.macro_f1
    );
    if s.declined > 0 {
        let _ = write!(sub, " · {} declined", s.declined);
    }
    let _ = writeln!(out, "<p class=\"sub\">{sub}</p>");
    let _ = writeln!(
        out,
        "<p class=\"verification\">{}</p>",
        escape(&verification_note(e))
    );
    out.push_str("<figure>\n");
    figures::fig_confusion(out, board, rank, e);
    out.push_str("</figure>\n");
    out.push_str(&table::table(&tables::per_class(board, &e.scores.pooled)));
    if !e.variants.is_empty() {
        out.push_str("<h4>Fusion ablation (claimed: as the run reported it, not re-scored)</h4>\n");
        out.push_str(&table::table(&tables::variants(&e.variants)));
    }
    out.push_str("</article>\n");
}
