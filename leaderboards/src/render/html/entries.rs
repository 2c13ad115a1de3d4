//! The per-entry cards: each entry's confusion heatmap, per-class table and, when the run
//! reported one, its fusion ablation.

use std::fmt::Write as _;

use super::{figures, table};
use crate::board::{BoardEntry, BoardFile};
use crate::render::svg::escape;
use crate::render::text::{summary, verification_note, ABLATION_HEADING, PER_ENTRY_LEAD};
use crate::render::{colour, models, tables};

/// Per entry: confusion heatmap, per-class table, fusion ablation if any.
pub(super) fn per_entry(out: &mut String, board: &BoardFile) {
    out.push_str("<section class=\"card\" id=\"entries\">\n<h2>Per entry</h2>\n");
    if board.entries.is_empty() {
        out.push_str("<p class=\"empty\">No entries yet.</p>\n</section>\n");
        return;
    }
    let _ = writeln!(
        out,
        "<p class=\"lead\">{} Confusion matrices: rows are the true class, colour is the share \
         of the row; a declined column appears when the model declined windows (counted as \
         errors).</p>\n<div class=\"entries\">",
        escape(PER_ENTRY_LEAD)
    );
    let ms = models(board);
    for (i, e) in board.entries.iter().enumerate() {
        entry_card(out, board, &ms, i + 1, e);
    }
    out.push_str("</div>\n</section>\n");
}

/// The card of entry `e` at `rank` (from 1); `ms` are the board's models.
fn entry_card(out: &mut String, board: &BoardFile, ms: &[&str], rank: usize, e: &BoardEntry) {
    let _ = writeln!(out, "<article class=\"entry\" id=\"entry-{rank}\">");
    let _ = writeln!(
        out,
        "<h3><span class=\"rank\">{rank}</span> {}</h3>",
        escape(&e.name)
    );
    let facts: Vec<String> = summary(e).iter().map(|f| table::spans(f)).collect();
    let _ = writeln!(
        out,
        "<p class=\"sub\"><span class=\"sw\" style=\"background:{}\"></span>{}</p>",
        colour(ms, &e.model),
        facts.join(" · ")
    );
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
        let _ = writeln!(out, "<h4>{ABLATION_HEADING}</h4>");
        out.push_str(&table::table(&tables::variants(&e.variants)));
    }
    out.push_str("</article>\n");
}
