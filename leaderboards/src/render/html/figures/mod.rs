//! The page's figures: the board-wide section (accuracy vs window length, accuracy vs
//! latency, dispersion over folds) and each entry's confusion matrix, with the accuracy
//! axis, legend and layout they share.

use std::fmt::Write as _;

use crate::board::{BoardEntry, BoardFile};
use crate::render::models;
use crate::render::svg::{self, c, escape, Frame, Linear, Tick};

mod confusion;
mod dispersion;
mod latency;
mod window;

pub(super) use confusion::fig_confusion;

/// The three board-wide figures.
pub(super) fn figures(out: &mut String, board: &BoardFile) {
    out.push_str("<section class=\"card\" id=\"figures\">\n<h2>Figures</h2>\n");
    if board.entries.is_empty() {
        out.push_str("<p class=\"empty\">No entries to plot.</p>\n</section>\n");
        return;
    }
    out.push_str(
        "<p class=\"lead\">Bars are 95 % bootstrap intervals of the pooled accuracy; colours \
         follow the model.</p>\n<div class=\"figs\">\n",
    );
    window::figure(out, board);
    latency::figure(out, board);
    out.push_str("</div>\n");
    dispersion::figure(out, board);
    out.push_str("</section>\n");
}

/// Accuracy axis (in %) covering `values` (fractions): ticks, domain low and high.
fn accuracy_axis(values: impl Iterator<Item = f64>) -> (Vec<f64>, f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v * 100.0);
        hi = hi.max(v * 100.0);
    }
    if !lo.is_finite() {
        (lo, hi) = (0.0, 100.0);
    }
    let pad = ((hi - lo) * 0.06).max(0.5);
    svg::nice_ticks((lo - pad).max(0.0), (hi + pad).min(100.0), 5)
}

/// Tick labels of an accuracy axis.
fn pct_ticks(ticks: &[f64], scale: &Linear) -> Vec<Tick> {
    let step = if ticks.len() > 1 {
        ticks[1] - ticks[0]
    } else {
        1.0
    };
    let d = svg::tick_decimals(step);
    ticks
        .iter()
        .map(|t| (scale.at(*t), svg::num(*t, d)))
        .collect()
}

/// Every accuracy a plot of `entries` shows (pooled, CI ends).
fn pooled_values<'a>(entries: impl Iterator<Item = &'a BoardEntry>) -> Vec<f64> {
    entries
        .flat_map(|e| {
            let s = &e.scores;
            [s.pooled.accuracy(), s.ci.accuracy().lo, s.ci.accuracy().hi]
        })
        .collect()
}

/// The legend labels of the board's models.
fn legend_labels(board: &BoardFile) -> Vec<String> {
    models(board)
        .iter()
        .map(|m| svg::ellipsize(m, 28))
        .collect()
}

/// Height the model legend needs from `x`, wrapping at `max_x`.
fn model_legend_height(board: &BoardFile, x: f64, max_x: f64) -> f64 {
    svg::legend_height(x, max_x, &legend_labels(board))
}

/// A legend of the board's models, left-aligned at `(x, y)`, wrapping at `max_x`; returns
/// the height it used.
fn model_legend(out: &mut String, board: &BoardFile, x: f64, y: f64, max_x: f64) -> f64 {
    let items: Vec<(&'static str, String)> = legend_labels(board)
        .into_iter()
        .enumerate()
        .map(|(i, l)| (svg::palette(i), l))
        .collect();
    svg::legend(out, x, y, max_x, &items)
}

/// Width of the accuracy-vs-x plots.
const PLOT_W: f64 = 560.0;

/// Layout of a plot of pooled accuracy (y) against something per entry (x): the frame,
/// the accuracy scale and the model legend under the frame.
struct AccuracyPlot {
    /// The plot area.
    frame: Frame,
    /// Accuracy ticks (%).
    ticks: Vec<f64>,
    /// Accuracy (%) to pixel.
    ys: Linear,
    /// Height of the model legend.
    legend_h: f64,
}

impl AccuracyPlot {
    /// The layout for a plot showing `accuracies` (fractions).
    fn new(board: &BoardFile, accuracies: Vec<f64>) -> AccuracyPlot {
        let frame = Frame {
            x: 64.0,
            y: 16.0,
            w: PLOT_W - 64.0 - 18.0,
            h: 250.0,
        };
        let (ticks, d0, d1) = accuracy_axis(accuracies.into_iter());
        let ys = Linear {
            d0,
            d1,
            r0: frame.bottom(),
            r1: frame.y,
        };
        AccuracyPlot {
            frame,
            ticks,
            ys,
            legend_h: model_legend_height(board, 48.0, PLOT_W - 12.0),
        }
    }

    /// Opens the `<svg>` (see [`svg::open`]).
    fn open(&self, out: &mut String, id: &str, title: &str, desc: &str) {
        let h = self.frame.bottom() + 62.0 + self.legend_h;
        svg::open(out, id, PLOT_W, h, title, desc);
    }

    /// Grid and axes, with x ticks `xt` (already in pixels) titled `xlabel`.
    fn axes(&self, out: &mut String, xt: &[Tick], xlabel: &str) {
        let yt = pct_ticks(&self.ticks, &self.ys);
        svg::axes(out, self.frame, xt, &yt, xlabel, "pooled accuracy (%)");
    }

    /// Entry `e`'s pooled accuracy at pixel `x`: its CI bar and a point of radius `r`
    /// with tooltip `title` (already escaped).
    fn point(&self, out: &mut String, x: f64, e: &BoardEntry, col: &str, r: f64, title: &str) {
        let s = &e.scores;
        svg::vbar(
            out,
            x,
            self.ys.at(s.ci.accuracy().lo * 100.0),
            self.ys.at(s.ci.accuracy().hi * 100.0),
            7.0,
            col,
        );
        let _ = writeln!(
            out,
            "<circle class=\"pt\" cx=\"{}\" cy=\"{}\" r=\"{r}\" fill=\"{col}\"><title>{title}</title></circle>",
            c(x),
            c(self.ys.at(s.pooled.accuracy() * 100.0)),
        );
    }

    /// The model legend, then closes the `<svg>`.
    fn close(&self, out: &mut String, board: &BoardFile) {
        let f = self.frame;
        model_legend(out, board, 48.0, f.bottom() + 56.0, PLOT_W - 12.0);
        svg::close(out);
    }
}

/// Tooltip of entry `e`'s point: its name, pooled accuracy and `rest` (already escaped).
fn point_title(e: &BoardEntry, rest: &str) -> String {
    format!(
        "{}: {} %{rest}",
        escape(&e.name),
        crate::render::pct(e.scores.pooled.accuracy())
    )
}
