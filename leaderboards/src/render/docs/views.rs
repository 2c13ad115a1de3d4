//! The documentation's views of a board, each a [`Table`] of the one table model built
//! from the [`BoardFile`] alone and written by the board's own Markdown renderer, in the
//! board's own number formats, so a table in `docs/` cannot round or word a figure
//! differently from the board it quotes.
//!
//! A view shows a board's *preset entries* ([`preset_entries`]): per model and window
//! length, the entry trained at the presets' seed ([`PRESET_SEED`]) or with no seed.
//! Figure columns come from the metric registry ([`crate::metrics::ALL`]), restricted to
//! the metrics the shown scored sets carry ([`carried`]), so a metric added to terrabench
//! appears in the docs once a board has been re-scored with it, without editing a view.

use super::super::table::{code, number, text, Cell, Column, Header, Role, Row, Span, Table};
use super::super::tables::{
    col, col_sub, data, difference_cell, holm_p, metric_head, windows_count,
};
use super::super::{bytes, duration, figure, fixed, interval, models, ms, pct, secs};
use super::super::{entry_windows, NONE};
use crate::board::{BoardEntry, BoardFile};
use crate::compare::Comparison;
use crate::metrics::{Metric, ALL};
use crate::results::Latency;
use crate::scoring::Metrics;
use crate::seeds::{seed_groups, SeedGroup};

/// The training seed the neural presets use unless a task sets another: the entry at this
/// seed is the one a target is read on.
pub const PRESET_SEED: u64 = 21;

/// The models of the `seeds-cnn` view: the spectrogram CNN and the two designs built on it.
pub const CNN_DESIGNS: [&str; 3] = ["cnn", "cnn-ensemble", "cnn-deep"];

/// The training seed `e`'s recipe records, if any.
fn seed(e: &BoardEntry) -> Option<u64> {
    e.recipe.as_ref().and_then(|r| r.seed)
}

/// Per model and window length, the first entry (in board order: best pooled accuracy
/// first, ties by name) whose recipe's seed is [`PRESET_SEED`] or none.
pub(crate) fn preset_entries(board: &BoardFile) -> Vec<&BoardEntry> {
    let mut out: Vec<&BoardEntry> = Vec::new();
    for e in &board.entries {
        let preset_seed = matches!(seed(e), None | Some(PRESET_SEED));
        if preset_seed
            && !out
                .iter()
                .any(|o| o.model == e.model && o.window_s == e.window_s)
        {
            out.push(e);
        }
    }
    out
}

/// The metrics of [`ALL`] that at least one of `sets` carries, in [`ALL`] order.
fn carried<'a>(sets: impl Iterator<Item = &'a Metrics> + Clone) -> Vec<&'static Metric> {
    ALL.iter()
        .copied()
        .filter(|m| sets.clone().any(|s| s.figure(m).is_some()))
        .collect()
}

/// A cell of inline code followed by plain text (`` `cnn`, seed 21 ``).
fn code_then(c: &str, t: &str) -> Cell {
    vec![Span::Code(c.into()), Span::Text(t.into())]
}

/// `presets`: each preset entry with its verification level, every carried figure with
/// its 95 % interval, the fold dispersion, the claimed and re-measured latency, the model
/// size and the training time.
pub(crate) fn presets(board: &BoardFile) -> Table {
    let entries = preset_entries(board);
    let metrics = carried(entries.iter().map(|e| &e.scores.pooled));
    let mut columns = vec![col("entry", Role::Entry), col("verified", Role::Level)];
    columns.extend(metrics.iter().map(|m| match m.interval {
        true => col_sub(&metric_head(m), "[95 % CI]", Role::Number),
        false => col(&metric_head(m), Role::Number),
    }));
    columns.extend([
        col_sub("per fold %", "mean ± std", Role::Number),
        col_sub("latency p50, ms", "claimed / re-measured", Role::Number),
        col("model size", Role::Number),
        col_sub("training", "claimed", Role::Number),
    ]);
    let rows = entries
        .iter()
        .map(|e| {
            let s = &e.scores;
            let mut cells = vec![code(&e.name), text(e.verification.name())];
            for m in &metrics {
                let mut cell = vec![Span::Number(figure(m, s.pooled.figure(m)))];
                if let Some(i) = s.ci.intervals.get(m) {
                    cell.push(Span::Beside(interval(m, Some(i))));
                }
                cells.push(cell);
            }
            let p50 = |l: Option<&Latency>| l.map_or(NONE.into(), |l| ms(l.total_p50_ms));
            let remeasured = e.verification.record().and_then(|r| r.latency.as_ref());
            cells.extend([
                number(format!(
                    "{} ± {}",
                    pct(s.fold_accuracy_mean),
                    pct(s.fold_accuracy_std)
                )),
                number(format!("{} / {}", p50(e.latency.as_ref()), p50(remeasured))),
                number(e.model_size_bytes.map_or(NONE.into(), bytes)),
                number(e.training_s.map_or(NONE.into(), duration)),
            ]);
            Row::plain(cells)
        })
        .collect();
    data(None, false, columns, rows)
}

/// `per-class`: the preset entries' pooled F1 per class, one column per class of the
/// benchmark (its order, names as they are).
pub(crate) fn per_class(board: &BoardFile) -> Table {
    let classes = &board.benchmark.classes;
    let mut columns = vec![col("entry", Role::Entry)];
    columns.extend(classes.iter().map(|c| col(c, Role::Number)));
    let rows = preset_entries(board)
        .iter()
        .map(|e| {
            let mut cells = vec![code(&e.name)];
            cells.extend((0..classes.len()).map(|i| {
                let f1 = e.scores.pooled.per_class.get(i).map(|c| c.f1);
                number(f1.map_or(NONE.into(), |f| fixed(f, 3)))
            }));
            Row::plain(cells)
        })
        .collect();
    data(None, false, columns, rows)
}

/// The seeds of `g` that its entries' recipes record, ascending.
fn seeds_of(g: &SeedGroup) -> Vec<u64> {
    g.seeds.iter().filter_map(|s| s.seed).collect()
}

/// The seed groups of `board` with at least two seeded entries whose model `keep` accepts,
/// best mean accuracy first.
fn seeded_groups(board: &BoardFile, keep: impl Fn(&str) -> bool) -> Vec<SeedGroup> {
    seed_groups(&board.entries)
        .into_iter()
        .filter(|g| seeds_of(g).len() >= 2 && keep(&g.model))
        .collect()
}

/// The seeds any of `groups` has, ascending, each once.
fn all_seeds<'a>(groups: impl IntoIterator<Item = &'a SeedGroup>) -> Vec<u64> {
    let mut seeds: Vec<u64> = groups.into_iter().flat_map(seeds_of).collect();
    seeds.sort_unstable();
    seeds.dedup();
    seeds
}

/// A seed group's mean ± sample standard deviation of its pooled accuracies.
fn mean_sd(g: &SeedGroup) -> String {
    format!("{} ± {}", pct(g.accuracy_mean), pct(g.accuracy_sd))
}

/// `seeds`: every (model, window length) trained with at least two seeds, best mean first:
/// each seed's pooled accuracy and the mean ± sample standard deviation.
pub(crate) fn seeds(board: &BoardFile) -> Table {
    seeds_table(seeded_groups(board, |_| true))
}

/// `seeds-cnn`: [`seeds`] restricted to the [`CNN_DESIGNS`].
pub(crate) fn seeds_cnn(board: &BoardFile) -> Table {
    seeds_table(seeded_groups(board, |m| CNN_DESIGNS.contains(&m)))
}

/// The seed table of `groups`: one column per seed any of them has.
fn seeds_table(groups: Vec<SeedGroup>) -> Table {
    let seeds = all_seeds(&groups);
    let mut columns = vec![col("model", Role::Entry)];
    columns.extend(
        seeds
            .iter()
            .map(|s| col(&format!("seed {s}"), Role::Number)),
    );
    columns.push(col("mean ± sd", Role::Number));
    let rows = groups
        .iter()
        .map(|g| {
            let mut cells = vec![code(&g.name)];
            cells.extend(seeds.iter().map(|&seed| {
                let s = g.seeds.iter().find(|s| s.seed == Some(seed));
                number(s.map_or(NONE.into(), |s| pct(s.accuracy())))
            }));
            cells.push(number(mean_sd(g)));
            Row::plain(cells)
        })
        .collect();
    data(None, false, columns, rows)
}

/// `comparisons`: every comparison of the board (the reference model against every other,
/// over their seeds), in board order, with the Holm-adjusted p-value.
pub(crate) fn comparisons(board: &BoardFile) -> Table {
    let columns = vec![
        col("reference a", Role::Entry),
        col("b", Role::Entry),
        col("seeds a / b", Role::Number),
        col("accuracy a / b % (seed mean)", Role::Number),
        col_sub("difference, points", "[95 % CI]", Role::Number),
        col("only a / only b correct", Role::Number),
        col("clustered McNemar p, Holm-adjusted", Role::Number),
    ];
    let rows = board
        .comparisons
        .iter()
        .map(|c: &Comparison| {
            Row::plain(vec![
                code(&c.a),
                code(&c.b),
                number(format!("{} / {}", c.entries_a.len(), c.entries_b.len())),
                number(format!("{} / {}", pct(c.accuracy_a), pct(c.accuracy_b))),
                difference_cell(c),
                number(format!(
                    "{} / {}",
                    windows_count(c.only_a_correct),
                    windows_count(c.only_b_correct)
                )),
                number(holm_p(c)),
            ])
        })
        .collect();
    data(None, false, columns, rows)
}

/// `variants`: every variant of every entry (the fusion ablation, as the runs reported
/// it), with the figures the variants carry.
pub(crate) fn variants(board: &BoardFile) -> Table {
    let all = || board.entries.iter().flat_map(|e| &e.variants);
    let metrics = carried(all().map(|v| &v.pooled));
    let mut columns = vec![col("entry", Role::Entry), col("variant", Role::Text)];
    columns.extend(metrics.iter().map(|m| col(&metric_head(m), Role::Number)));
    let rows = board
        .entries
        .iter()
        .flat_map(|e| e.variants.iter().map(move |v| (e, v)))
        .map(|(e, v)| {
            let mut cells = vec![code(&e.name), text(&v.name)];
            cells.extend(
                metrics
                    .iter()
                    .map(|m| number(figure(m, v.pooled.figure(m)))),
            );
            Row::plain(cells)
        })
        .collect();
    data(None, false, columns, rows)
}

/// Seeds as a label: `21–25` when consecutive, else listed (`1, 3, 21`).
fn seed_span(seeds: &[u64]) -> String {
    match (seeds.first(), seeds.last()) {
        (Some(a), Some(b)) if seeds.len() > 2 && b - a + 1 == seeds.len() as u64 => {
            format!("{a}–{b}")
        }
        _ => seeds
            .iter()
            .map(u64::to_string)
            .collect::<Vec<_>>()
            .join(", "),
    }
}

/// `by-window`: one column per window length, ascending. Per model (in order of first
/// appearance) its preset entry's pooled accuracy and, when it has several seeds, their
/// mean ± sd; then, per other model, the first model's preset entry minus that model's,
/// in points to one decimal.
pub(crate) fn by_window(board: &BoardFile) -> Table {
    let windows = entry_windows(board);
    let presets = preset_entries(board);
    let groups = seeded_groups(board, |_| true);
    let preset = |model: &str, w: f64| {
        presets
            .iter()
            .find(|e| e.model == model && e.window_s == w)
            .map(|e| e.scores.pooled.accuracy())
    };
    let mut columns = vec![Column::new(Header::new(""), Role::Text)];
    columns.extend(
        windows
            .iter()
            .map(|w| col(&format!("MW {} s", secs(*w)), Role::Number)),
    );
    let per_window = |label: Cell, f: &dyn Fn(f64) -> String| {
        let mut cells = vec![label];
        cells.extend(windows.iter().map(|&w| number(f(w))));
        Row::plain(cells)
    };
    // A model's preset entry is at the presets' seed when it has seeds.
    let seeded = |model: &str| {
        presets
            .iter()
            .any(|e| e.model == model && seed(e).is_some())
    };
    let models = models(board);
    let mut rows = Vec::new();
    for &model in &models {
        let label = match seeded(model) {
            true => code_then(model, &format!(", seed {PRESET_SEED}")),
            false => code(model),
        };
        rows.push(per_window(label, &|w| {
            preset(model, w).map_or(NONE.into(), pct)
        }));
        let mine: Vec<&SeedGroup> = groups.iter().filter(|g| g.model == model).collect();
        if !mine.is_empty() {
            let what = format!(
                ", seeds {}, mean ± sd",
                seed_span(&all_seeds(mine.iter().copied()))
            );
            rows.push(per_window(code_then(model, &what), &|w| {
                mine.iter()
                    .find(|g| g.window_s == w)
                    .map_or(NONE.into(), |g| mean_sd(g))
            }));
        }
    }
    let named = |model: &str| match seeded(model) {
        true => code_then(model, &format!(" (seed {PRESET_SEED})")),
        false => code(model),
    };
    if let Some((first, others)) = models.split_first() {
        for other in others {
            let mut label = named(first);
            label.push(Span::Text(" − ".into()));
            label.extend(named(other));
            label.push(Span::Text(", points".into()));
            rows.push(per_window(
                label,
                &|w| match (preset(first, w), preset(other, w)) {
                    (Some(a), Some(b)) => fixed((a - b) * 100.0, 1),
                    _ => NONE.into(),
                },
            ));
        }
    }
    data(None, false, columns, rows)
}
