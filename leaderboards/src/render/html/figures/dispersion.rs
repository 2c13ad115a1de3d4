//! Figure (d): dispersion over folds: per entry, in rank order, each fold's accuracy as a
//! circle and the pooled accuracy as a diamond with its 95 % CI bar.

use std::fmt::Write as _;

use super::{accuracy_axis, model_legend, model_legend_height, pct_ticks};
use crate::board::{BoardEntry, BoardFile};
use crate::render::colour;
use crate::render::svg::{self, c, escape, Frame, Linear, Tick};
use crate::render::{models, pct};

/// Width of the plot.
const W: f64 = 1100.0;
/// Height of one entry's row.
const ROW: f64 = 30.0;

/// The figure with its caption.
pub(super) fn figure(out: &mut String, board: &BoardFile) {
    out.push_str("<figure class=\"wide\" id=\"fig-dispersion\">\n");
    plot(out, board);
    out.push_str(
        "<figcaption><b>Dispersion over folds.</b> Circles: accuracy of each fold's test \
         windows; diamond and bar: pooled accuracy and its 95 % interval.</figcaption>\n\
         </figure>\n",
    );
}

/// The plot: one row per entry, the symbol key and the model legend below.
fn plot(out: &mut String, board: &BoardFile) {
    let ms = models(board);
    let labels: Vec<String> = board
        .entries
        .iter()
        .enumerate()
        .map(|(i, e)| format!("{}. {}", i + 1, svg::ellipsize(&e.name, 34)))
        .collect();
    let label_w = labels
        .iter()
        .map(|l| svg::text_width(l))
        .fold(60.0, f64::max)
        .min(270.0);
    let frame = Frame {
        x: label_w + 24.0,
        y: 12.0,
        w: W - label_w - 24.0 - 24.0,
        h: ROW * board.entries.len() as f64,
    };
    let values = board.entries.iter().flat_map(|e| {
        let s = &e.scores;
        s.folds.iter().map(|f| f.accuracy()).chain([
            s.pooled.accuracy(),
            s.ci.accuracy().lo,
            s.ci.accuracy().hi,
        ])
    });
    let (ticks, d0, d1) = accuracy_axis(values);
    let xs = Linear {
        d0,
        d1,
        r0: frame.x,
        r1: frame.right(),
    };
    let h = frame.bottom() + 78.0 + model_legend_height(board, frame.x, W - 8.0);
    svg::open(
        out,
        "plot-dispersion",
        W,
        h,
        "Per-fold accuracy and pooled accuracy with 95 % interval, per entry",
        "One row per entry in rank order: each fold's accuracy (%) as a circle, the pooled accuracy as a diamond with its 95 % bootstrap interval.",
    );
    bands(out, frame, board.entries.len());
    let xt: Vec<Tick> = pct_ticks(&ticks, &xs);
    svg::axes(out, frame, &xt, &[], "accuracy (%)", "");
    for (i, e) in board.entries.iter().enumerate() {
        let y = frame.y + (i as f64 + 0.5) * ROW;
        entry_row(out, e, &labels[i], colour(&ms, &e.model), frame, &xs, y);
    }
    let (kx, ky) = (frame.x, frame.bottom() + 60.0);
    symbol_key(out, kx, ky);
    model_legend(out, board, kx, ky + 14.0, W - 8.0);
    svg::close(out);
}

/// Alternate row shading behind `rows` rows.
fn bands(out: &mut String, frame: Frame, rows: usize) {
    for i in (0..rows).filter(|i| i % 2 == 0) {
        let _ = writeln!(
            out,
            "<rect class=\"band\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"/>",
            c(frame.x),
            c(frame.y + i as f64 * ROW),
            c(frame.w),
            c(ROW)
        );
    }
}

/// Entry `e`'s row centred at `y`: its `label`, CI bar, fold circles and pooled diamond.
fn entry_row(
    out: &mut String,
    e: &BoardEntry,
    label: &str,
    col: &str,
    frame: Frame,
    xs: &Linear,
    y: f64,
) {
    let s = &e.scores;
    let _ = writeln!(out, "<g class=\"entry\">");
    let _ = writeln!(
        out,
        "<text class=\"cls\" x=\"{}\" y=\"{}\" text-anchor=\"end\">{}<title>{}</title></text>",
        c(frame.x - 10.0),
        c(y + 4.0),
        escape(label),
        escape(&e.name)
    );
    svg::hbar(
        out,
        y,
        xs.at(s.ci.accuracy().lo * 100.0),
        xs.at(s.ci.accuracy().hi * 100.0),
        10.0,
        col,
    );
    let nf = s.folds.len() as f64;
    for (f, m) in s.folds.iter().enumerate() {
        let dy = (f as f64 - (nf - 1.0) / 2.0) * 2.0;
        let _ = writeln!(
            out,
            "<circle class=\"fold\" cx=\"{}\" cy=\"{}\" r=\"4\" stroke=\"{col}\"><title>fold {}: {} %</title></circle>",
            c(xs.at(m.accuracy() * 100.0)),
            c(y + dy),
            f,
            pct(m.accuracy())
        );
    }
    let (px, r) = (xs.at(s.pooled.accuracy() * 100.0), 6.0);
    let _ = writeln!(
        out,
        "<path class=\"pt\" fill=\"{col}\" d=\"M{} {}L{} {}L{} {}L{} {}Z\"><title>pooled: {} % [{}, {}]</title></path>\n</g>",
        c(px),
        c(y - r),
        c(px + r),
        c(y),
        c(px),
        c(y + r),
        c(px - r),
        c(y),
        pct(s.pooled.accuracy()),
        pct(s.ci.accuracy().lo),
        pct(s.ci.accuracy().hi)
    );
}

/// The key of the three symbols, its first line at `(kx, ky)`.
fn symbol_key(out: &mut String, kx: f64, ky: f64) {
    let _ = writeln!(
        out,
        "<g class=\"legend\"><circle class=\"fold\" cx=\"{}\" cy=\"{}\" r=\"4\" stroke=\"#59636e\"/>\
         <text x=\"{}\" y=\"{}\">fold accuracy</text>\
         <path class=\"pt\" fill=\"#59636e\" d=\"M{} {}l6 6l-6 6l-6 -6Z\"/>\
         <text x=\"{}\" y=\"{}\">pooled accuracy</text>\
         <path class=\"ci\" stroke=\"#59636e\" d=\"M{} {}h28M{} {}v10M{} {}v10\"/>\
         <text x=\"{}\" y=\"{}\">95 % CI (bootstrap over recordings)</text></g>",
        c(kx + 4.0),
        c(ky),
        c(kx + 14.0),
        c(ky + 4.0),
        c(kx + 124.0),
        c(ky - 6.0),
        c(kx + 136.0),
        c(ky + 4.0),
        c(kx + 250.0),
        c(ky),
        c(kx + 250.0),
        c(ky - 5.0),
        c(kx + 278.0),
        c(ky - 5.0),
        c(kx + 286.0),
        c(ky + 4.0)
    );
}
