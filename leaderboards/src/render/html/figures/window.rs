//! Figure (b): pooled accuracy vs window length, one line per model with 95 % CI bars
//! (only when the board has more than one window length).

use std::fmt::Write as _;

use super::{point_title, pooled_values, AccuracyPlot};
use crate::board::{BoardEntry, BoardFile};
use crate::render::svg::{self, c, escape, Linear, Tick};
use crate::render::{entry_windows, models, pct, secs};

/// The figure with its caption, or a note when every entry uses one window length.
pub(super) fn figure(out: &mut String, board: &BoardFile) {
    out.push_str("<figure id=\"fig-window\">\n");
    let windows = entry_windows(board);
    if windows.len() > 1 {
        plot(out, board, &windows);
        out.push_str(
            "<figcaption><b>Accuracy vs window length.</b> One line per model over its \
             entries' window lengths (points offset slightly per model so bars do not \
             overlap).</figcaption>\n",
        );
    } else {
        let _ = writeln!(
            out,
            "<p class=\"empty\">Every entry uses one window length ({} s): no accuracy vs \
             window length plot.</p>",
            secs(windows[0])
        );
    }
    out.push_str("</figure>\n");
}

/// The plot over `windows` (the board's window lengths, ascending, at least two).
fn plot(out: &mut String, board: &BoardFile, windows: &[f64]) {
    let plot = AccuracyPlot::new(board, pooled_values(board.entries.iter()));
    let frame = plot.frame;
    let (first, last) = (windows[0], windows[windows.len() - 1]);
    let span = last - first;
    let xs = Linear {
        d0: first - span * 0.08,
        d1: last + span * 0.08,
        r0: frame.x,
        r1: frame.right(),
    };
    plot.open(
        out,
        "plot-window",
        "Pooled accuracy vs window length",
        "One line per model: pooled accuracy (%) at each of its entries' window lengths (s), with 95 % bootstrap intervals.",
    );
    let xt: Vec<Tick> = windows.iter().map(|v| (xs.at(*v), secs(*v))).collect();
    plot.axes(out, &xt, "window length MW (s)");
    let ms = models(board);
    let n = ms.len() as f64;
    for (mi, model) in ms.iter().enumerate() {
        let dx = (mi as f64 - (n - 1.0) / 2.0) * 5.0;
        let x_of = |e: &BoardEntry| xs.at(e.window_s) + dx;
        series(out, board, &plot, model, svg::palette(mi), &x_of);
    }
    plot.close(out, board);
}

/// One model's line and points; `x_of` places an entry.
fn series(
    out: &mut String,
    board: &BoardFile,
    plot: &AccuracyPlot,
    model: &str,
    col: &str,
    x_of: &dyn Fn(&BoardEntry) -> f64,
) {
    let mut pts: Vec<&BoardEntry> = board.entries.iter().filter(|e| e.model == model).collect();
    pts.sort_by(|a, b| a.window_s.total_cmp(&b.window_s).then(a.name.cmp(&b.name)));
    let _ = writeln!(out, "<g class=\"model\" data-model=\"{}\">", escape(model));
    if pts.len() > 1 {
        let path: Vec<String> = pts
            .iter()
            .enumerate()
            .map(|(i, e)| {
                format!(
                    "{}{} {}",
                    if i == 0 { "M" } else { "L" },
                    c(x_of(e)),
                    c(plot.ys.at(e.scores.pooled.accuracy() * 100.0))
                )
            })
            .collect();
        let _ = writeln!(
            out,
            "<path class=\"series\" stroke=\"{col}\" d=\"{}\"/>",
            path.join("")
        );
    }
    for e in &pts {
        let ci = e.scores.ci.accuracy();
        let rest = format!(
            " [{}, {}] at {} s",
            pct(ci.lo),
            pct(ci.hi),
            secs(e.window_s)
        );
        plot.point(out, x_of(e), e, col, 4.5, &point_title(e, &rest));
    }
    out.push_str("</g>\n");
}
