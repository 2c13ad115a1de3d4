//! The text summary of a scored run, for every command that produces one (`bench` in
//! both forms, `merge`, `score`): read off the `results.json` the runner wrote, so each
//! form shows the same figures, one column per registered metric
//! (`terrabench_leaderboards::metrics::ALL`). A run of a single entry also gets every
//! figure's interval and its per-fold, per-class, latency and notes detail.

use std::io::Write;
use std::path::Path;

use anyhow::Result;
use terrabench_leaderboards::bootstrap::Interval;
use terrabench_leaderboards::metrics::{Format, Metric, ACCURACY, ALL};
use terrabench_leaderboards::results::{EntryResult, ResultsFile};
use terrabench_leaderboards::scoring::Metrics;

/// Width of a metric's column: its name, at least 8.
fn width(m: &Metric) -> usize {
    m.name.len().max(8)
}

/// `x` as `m` is shown (`84.47%`, `0.845`), `—` when the results predate `m`.
fn figure(m: &Metric, x: Option<f64>) -> String {
    match (m.format, x) {
        (_, None) => "—".into(),
        (Format::Percent, Some(x)) => format!("{:.2}%", 100.0 * x),
        (Format::Fraction, Some(x)) => format!("{x:.3}"),
    }
}

/// `[lo, hi]` as `m` is shown.
fn interval(m: &Metric, i: Interval) -> String {
    format!("[{}, {}]", figure(m, Some(i.lo)), figure(m, Some(i.hi)))
}

/// `name value` of every metric of `pooled`, two spaces apart.
fn named_figures(pooled: &Metrics) -> String {
    ALL.iter()
        .map(|m| format!("{} {}", m.name, figure(m, pooled.figure(m))))
        .collect::<Vec<_>>()
        .join("  ")
}

/// Prints `r`; `run_dir` is named when the run directory is kept.
pub(crate) fn print_results(
    out: &mut dyn Write,
    r: &ResultsFile,
    run_dir: Option<&Path>,
) -> Result<()> {
    let b = &r.benchmark;
    writeln!(
        out,
        "{} — {} {} ({} protocol, {} folds), benchmark {}",
        b.task,
        b.dataset,
        b.dataset_version,
        b.protocol,
        b.folds,
        &b.id[..19.min(b.id.len())]
    )?;
    write!(out, "  {:<28} {:>6}", "entry", "MW s")?;
    for m in ALL {
        write!(out, " {:>w$}", m.name, w = width(m))?;
        if *m == ACCURACY {
            write!(out, " {:>17}", "95% CI (recording)")?;
        }
    }
    writeln!(out, " {:>15} {:>10} {:>8}", "per fold", "p50 ms", "fit s")?;
    for e in &r.entries {
        entry_line(out, e)?;
    }
    if let [e] = &r.entries[..] {
        entry_detail(out, e)?;
    }
    if let Some(t) = &r.timing {
        let rss = t.peak_rss_bytes.map_or(String::new(), |b| {
            format!(", peak memory {:.0} MB", b as f64 / 1e6)
        });
        let rss = match t.max_memory_bytes {
            Some(max) => format!("{rss} (budget {:.0} MB)", max as f64 / 1e6),
            None => rss,
        };
        writeln!(out, "  run: {:.2} s{rss}", t.total_s)?;
    }
    if let Some(dir) = run_dir {
        writeln!(out, "  predictions and results.json in {}", dir.display())?;
    }
    Ok(())
}

fn entry_line(out: &mut dyn Write, e: &EntryResult) -> Result<()> {
    let s = &e.scores;
    let lat = e
        .timing
        .latency
        .as_ref()
        .map_or("—".to_string(), |l| format!("{:.4}", l.total_p50_ms));
    let fit = if e.timing.fit_s.is_empty() {
        "—".to_string()
    } else {
        format!("{:.1}", e.timing.fit_s.iter().sum::<f64>())
    };
    write!(out, "  {:<28} {:>6}", e.name, e.window_s)?;
    for m in ALL {
        write!(out, " {:>w$}", figure(m, s.pooled.figure(m)), w = width(m))?;
        if *m == ACCURACY {
            let ci = s.ci.accuracy();
            write!(out, " {:>7.2}–{:>6.2} %", 100.0 * ci.lo, 100.0 * ci.hi)?;
        }
    }
    writeln!(
        out,
        " {:>7.2} ± {:>5.2} {:>10} {:>8}",
        100.0 * s.fold_accuracy_mean,
        100.0 * s.fold_accuracy_std,
        lat,
        fit
    )?;
    for v in &e.variants {
        let folds: Vec<String> = v
            .fold_accuracy
            .iter()
            .map(|a| format!("{:.1}", 100.0 * a))
            .collect();
        writeln!(
            out,
            "    variant {:<36} {}  per fold {}",
            v.name,
            named_figures(&v.pooled),
            folds.join(" ")
        )?;
    }
    Ok(())
}

/// Per fold, per class, latency and notes of one entry.
fn entry_detail(out: &mut dyn Write, e: &EntryResult) -> Result<()> {
    let s = &e.scores;
    let intervals: Vec<String> = ALL
        .iter()
        .map(|m| {
            let ci =
                s.ci.intervals
                    .get(m)
                    .map(|i| format!(" {}", interval(m, i)));
            format!(
                "{} {}{}",
                m.name,
                figure(m, s.pooled.figure(m)),
                ci.unwrap_or_default()
            )
        })
        .collect();
    writeln!(
        out,
        "  pooled, 95 % intervals over {} recordings: {}",
        s.ci.units,
        intervals.join(", ")
    )?;
    writeln!(out, "  fold  test windows  accuracy  validation accuracy")?;
    for (k, f) in s.folds.iter().enumerate() {
        let val = e
            .validation_accuracy
            .get(k)
            .copied()
            .flatten()
            .map_or("—".to_string(), |v| format!("{:.2} %", 100.0 * v));
        writeln!(
            out,
            "  {k:>4} {:>13} {:>7.2} % {:>20}",
            f.windows,
            100.0 * f.accuracy(),
            val
        )?;
    }
    writeln!(
        out,
        "  {:<16} {:>9} {:>7} {:>6} {:>7}",
        "class", "precision", "recall", "F1", "support"
    )?;
    for c in &s.pooled.per_class {
        writeln!(
            out,
            "  {:<16} {:>9.3} {:>7.3} {:>6.3} {:>7}",
            c.class, c.precision, c.recall, c.f1, c.support
        )?;
    }
    if s.pooled.declined > 0 {
        writeln!(out, "  declined to classify: {} windows", s.pooled.declined)?;
    }
    if let Some(l) = &e.timing.latency {
        writeln!(
            out,
            "  latency per window (1 thread, batch 1): features p50 {:.4} ms, classify p50 \
             {:.4} ms, total p50 {:.4} / p99 {:.4} ms; model {} bytes",
            l.features_p50_ms,
            l.classify_p50_ms,
            l.total_p50_ms,
            l.total_p99_ms,
            e.model_size_bytes.unwrap_or(0)
        )?;
    }
    for n in &e.notes {
        writeln!(out, "  note: {n}")?;
    }
    Ok(())
}
