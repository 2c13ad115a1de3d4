//! Figure (c): pooled accuracy vs median total per-window latency (log scale), one
//! labelled point per entry that reports latency.

use std::fmt::Write as _;

use super::{point_title, pooled_values, AccuracyPlot};
use crate::board::{BoardEntry, BoardFile};
use crate::render::colour;
use crate::render::models;
use crate::render::svg::{self, c, escape, Frame, Log, Tick};

/// A label's box: left, right, top, bottom.
type LabelBox = (f64, f64, f64, f64);

/// Median total latency of `e` (ms); 1 when it reports none.
fn p50(e: &BoardEntry) -> f64 {
    e.latency.as_ref().map_or(1.0, |l| l.total_p50_ms)
}

/// The figure with its caption naming the entries left out, or a note when no entry
/// reports latency.
pub(super) fn figure(out: &mut String, board: &BoardFile) {
    out.push_str("<figure id=\"fig-latency\">\n");
    let timed: Vec<&BoardEntry> = board
        .entries
        .iter()
        .filter(|e| {
            e.latency
                .as_ref()
                .is_some_and(|l| l.total_p50_ms.is_finite() && l.total_p50_ms > 0.0)
        })
        .collect();
    if timed.is_empty() {
        out.push_str(
            "<p class=\"empty\">No entry reports latency: no accuracy vs latency plot.</p>\n",
        );
    } else {
        plot(out, board, &timed);
        let missing: Vec<String> = board
            .entries
            .iter()
            .filter(|e| !timed.iter().any(|t| t.name == e.name))
            .map(|e| escape(&e.name))
            .collect();
        out.push_str(
            "<figcaption><b>Accuracy vs latency.</b> Median per-window latency (features + \
             classification, 1 thread, batch 1), log scale.",
        );
        if !missing.is_empty() {
            let _ = write!(out, " Not shown (no latency): {}.", missing.join(", "));
        }
        out.push_str("</figcaption>\n");
    }
    out.push_str("</figure>\n");
}

/// The plot of the `timed` entries (those with a positive latency).
fn plot(out: &mut String, board: &BoardFile, timed: &[&BoardEntry]) {
    let ms = models(board);
    let lo = timed.iter().map(|e| p50(e)).fold(f64::INFINITY, f64::min);
    let hi = timed.iter().map(|e| p50(e)).fold(0.0, f64::max);
    let (xticks, x0, x1) = svg::log_ticks(lo, hi);
    let plot = AccuracyPlot::new(board, pooled_values(timed.iter().copied()));
    let frame = plot.frame;
    let xs = Log::new(x0, x1, frame.x, frame.right());
    plot.open(
        out,
        "plot-latency",
        "Pooled accuracy vs median latency",
        "Each entry with a reported latency: pooled accuracy (%) against median per-window latency (ms, log scale), with 95 % bootstrap intervals.",
    );
    let xt: Vec<Tick> = xticks
        .iter()
        .map(|t| (xs.at(*t), svg::log_label(*t)))
        .collect();
    plot.axes(out, &xt, "median latency per window (ms, log scale)");
    let mut placed: Vec<LabelBox> = Vec::new();
    for e in timed {
        let (x, y) = (
            xs.at(p50(e)),
            plot.ys.at(e.scores.pooled.accuracy() * 100.0),
        );
        let _ = writeln!(out, "<g class=\"entry\">");
        let rest = format!(" at {} ms", crate::render::ms(p50(e)));
        let title = point_title(e, &rest);
        plot.point(out, x, e, colour(&ms, &e.model), 5.0, &title);
        let label = svg::ellipsize(&e.name, 26);
        let (right, dy) = place_label(&mut placed, frame, x, y, svg::text_width(&label) * 0.92);
        let _ = writeln!(
            out,
            "<text class=\"tag\" x=\"{}\" y=\"{}\" text-anchor=\"{}\">{}</text>\n</g>",
            c(if right { x + 8.0 } else { x - 8.0 }),
            c(y + dy),
            if right { "start" } else { "end" },
            escape(&label)
        );
    }
    plot.close(out, board);
}

/// Where the label (`tw` wide) of the point `(x, y)` goes: right of it or left, and its
/// baseline offset. Of four candidate spots (right/left, above/below), the first that
/// overlaps no label in `placed` and stays inside `frame` wins; its box joins `placed`.
fn place_label(placed: &mut Vec<LabelBox>, frame: Frame, x: f64, y: f64, tw: f64) -> (bool, f64) {
    let candidates = [(true, -6.0), (true, 14.0), (false, -6.0), (false, 14.0)];
    let boxed = |(right, dy): (bool, f64)| {
        let x0 = if right { x + 8.0 } else { x - 8.0 - tw };
        (x0, x0 + tw, y + dy - 11.0, y + dy + 2.0)
    };
    let fits = |b: &LabelBox| {
        b.0 >= frame.x + 2.0
            && b.1 <= frame.right() - 2.0
            && b.2 >= frame.y
            && b.3 <= frame.bottom()
            && !placed
                .iter()
                .any(|p| b.0 < p.1 && p.0 < b.1 && b.2 < p.3 && p.2 < b.3)
    };
    let (right, dy) = candidates
        .into_iter()
        .find(|cand| fits(&boxed(*cand)))
        .unwrap_or((x + 8.0 + tw <= frame.right(), -6.0));
    placed.push(boxed((right, dy)));
    (right, dy)
}
