//! Every table of a board, built once from the [`BoardFile`] as a [`Table`] that both the
//! Markdown and the HTML renderer write: the benchmark's definition, the ranking, the
//! seed summary, the paired comparisons, the history and, per entry, its per-class
//! figures and fusion ablation. The figure columns come from the metric registry
//! ([`crate::metrics::ALL`]), so a metric added there appears in every table at once.

use super::table::{code, number, text, Cell, Column, Emphasis, Header, Layout, Role, Row, Span};
use super::table::{Table, Target};
use super::text::{p50_p99, protocol};
use super::{
    bytes, class_name, colour, duration, figure, interval, models, p_value, pct, secs, short_code,
    signed_pp, NONE,
};
use crate::board::{BoardEntry, BoardFile};
use crate::compare::Comparison;
use crate::metrics::{Format, Metric, ACCURACY, ALL};
use crate::results::VariantScores;
use crate::scoring::Metrics;

/// The method of the comparisons' p-value, as the tables head its column: the clustered
/// McNemar p, Holm-adjusted over the board's comparisons (the raw one is in `board.json`).
pub(crate) const P_METHOD: &str = "clustered McNemar p, Holm-adjusted (Durkalski 2003; Holm 1979)";

/// A data table of `columns` (header, role) and `rows`.
pub(crate) fn data(
    id: Option<&'static str>,
    scroll: bool,
    columns: Vec<Column>,
    rows: Vec<Row>,
) -> Table {
    Table {
        layout: Layout::Data { id, scroll },
        columns,
        rows,
    }
}

/// A column of `role` headed `main`.
pub(crate) fn col(main: &str, role: Role) -> Column {
    Column::new(Header::new(main), role)
}

/// A column of `role` headed `main` over the qualifier `sub`.
pub(crate) fn col_sub(main: &str, sub: &str, role: Role) -> Column {
    Column::new(Header::sub(main, sub), role)
}

/// A metric's name as a column head: with `%` when it is shown as a percentage.
pub(crate) fn metric_head(m: &Metric) -> String {
    match m.format {
        Format::Percent => format!("{} %", m.name),
        Format::Fraction => m.name.to_string(),
    }
}

/// The benchmark's definition, key by value. The protocol row carries the partition
/// protocol's adjacency (the audit's figure), a board bound to a task names it, the
/// class row ends with the number of classes and the last row counts the entries.
pub(crate) fn benchmark(board: &BoardFile) -> Table {
    let b = &board.benchmark;
    let kv = |k: &str, v: Cell| Row::plain(vec![text(k), v]);
    let mut rows = vec![
        kv("benchmark id", code(&b.id)),
        kv(
            "task",
            vec![
                Span::Text(b.task.clone()),
                Span::Text(" (task hash ".into()),
                Span::Code(b.task_hash.clone()),
                Span::Text(")".into()),
            ],
        ),
    ];
    if let Some(t) = &board.task {
        rows.push(kv(
            "board bound to",
            vec![
                Span::Text(t.path.clone()),
                Span::Text(" (".into()),
                Span::Code(t.sha256.clone()),
                Span::Text(")".into()),
            ],
        ));
    }
    let classes = format!("{} ({})", b.classes.join(", "), b.classes.len());
    let windows: Vec<String> = b
        .window_s
        .iter()
        .map(|w| format!("{} s", secs(*w)))
        .collect();
    rows.extend([
        kv(
            "dataset",
            text(format!("{} {}", b.dataset, b.dataset_version)),
        ),
        kv("dataset content hash", code(&b.dataset_content_hash)),
        kv("split hash", code(&b.split_hash)),
        kv("protocol", text(protocol(b))),
        kv("folds", number(b.folds.to_string())),
        kv("classes", text(classes)),
        kv("window lengths (MW)", number(windows.join(", "))),
        kv("stride", number(format!("{} s", secs(b.stride_s)))),
        kv("balancing", text(&b.balancing)),
    ]);
    rows.push(kv("entries", number(board.entries.len().to_string())));
    let columns = vec![col("", Role::Text), col("", Role::Text)];
    Table {
        layout: Layout::KeyValue,
        columns,
        rows,
    }
}

/// The ranked entries: one row per entry, each linking to its section, with every
/// figure (pooled, with its 95 % interval), the dispersion over folds, the claims and the
/// producer.
pub(crate) fn ranking(board: &BoardFile) -> Table {
    let ms = models(board);
    let rows = board
        .entries
        .iter()
        .enumerate()
        .map(|(i, e)| Row {
            cells: ranking_cells(i + 1, e, colour(&ms, &e.model)),
            entry: Some(e.name.clone()),
            best: i == 0,
        })
        .collect();
    data(Some("ranking-table"), true, ranking_columns(), rows)
}

/// The ranking's columns: the entry, one per figure (with its interval), the dispersion,
/// the claims and the producer.
fn ranking_columns() -> Vec<Column> {
    let mut columns = vec![
        col("rank", Role::Number),
        col("entry", Role::Entry),
        col("model", Role::Text),
        col("verified", Role::Level),
        col("MW (s)", Role::Number),
    ];
    for m in ALL {
        let head = metric_head(m);
        columns.push(match m.interval {
            true => col_sub(&head, "[95 % CI]", Role::Number),
            false => col(&head, Role::Number),
        });
    }
    columns.extend([
        col_sub("CI units", "(recordings)", Role::Number),
        col_sub("per-fold accuracy %", "mean ± std", Role::Number),
        col_sub("latency p50 / p99", "ms, claimed", Role::Number),
        col_sub("model size", "claimed", Role::Number),
        col_sub("training", "claimed", Role::Number),
        col("producer / code", Role::Text),
    ]);
    columns
}

/// The ranking's cells of entry `e` at `rank` (from 1), its model drawn in `colour`.
fn ranking_cells(rank: usize, e: &BoardEntry, colour: &'static str) -> Vec<Cell> {
    let s = &e.scores;
    let mut cells = vec![
        vec![Span::Rank(rank)],
        vec![Span::Link {
            text: e.name.clone(),
            to: Target::Entry { rank },
        }],
        vec![Span::Swatch(colour), Span::Text(e.model.clone())],
        text(e.verification.name()),
        number(secs(e.window_s)),
    ];
    for m in ALL {
        let value = figure(m, s.pooled.figure(m));
        let mut cell = vec![if *m == ACCURACY {
            Span::Emphasis(Emphasis::Primary, value)
        } else {
            Span::Number(value)
        }];
        if m.interval {
            cell.push(Span::Below {
                sep: " ",
                spans: vec![Span::Number(interval(m, s.ci.intervals.get(m)))],
            });
        }
        cells.push(cell);
    }
    cells.extend([
        number(s.ci.units.to_string()),
        number(format!(
            "{} ± {}",
            pct(s.fold_accuracy_mean),
            pct(s.fold_accuracy_std)
        )),
        number(e.latency.as_ref().map_or(NONE.into(), p50_p99)),
        number(e.model_size_bytes.map_or(NONE.into(), bytes)),
        number(e.training_s.map_or(NONE.into(), duration)),
        vec![
            Span::Text(e.provenance.producer.clone()),
            Span::Below {
                sep: " / ",
                spans: vec![Span::Code(short_code(&e.provenance.code_version))],
            },
        ],
    ]);
    cells
}

/// Each model over its training seeds ([`crate::seeds::seed_groups`]), best mean
/// accuracy first: the accuracy's mean ± sample standard deviation, every other
/// figure's mean, and each seed's accuracy.
pub(crate) fn seeds(board: &BoardFile) -> Table {
    let mut columns = vec![
        col("rank", Role::Number),
        col("model entry", Role::Entry),
        col("model", Role::Text),
        col("MW (s)", Role::Number),
        col("seeds", Role::Number),
    ];
    for m in ALL {
        let sub = if *m == ACCURACY { "mean ± sd" } else { "mean" };
        columns.push(col_sub(&metric_head(m), sub, Role::Number));
    }
    columns.push(col("per seed (accuracy %)", Role::Text));
    let rows = crate::seeds::seed_groups(&board.entries)
        .iter()
        .enumerate()
        .map(|(i, g)| {
            let one = g.seeds.len() == 1;
            let mut cells = vec![
                number((i + 1).to_string()),
                text(&g.name),
                text(&g.model),
                number(secs(g.window_s)),
                number(if one {
                    "1 (one draw)".into()
                } else {
                    g.seeds.len().to_string()
                }),
            ];
            for &(m, mean) in &g.means {
                cells.push(number(match (m == ACCURACY, one) {
                    (true, false) => format!("{} ± {}", pct(g.accuracy_mean), pct(g.accuracy_sd)),
                    (true, true) => pct(g.accuracy_mean),
                    (false, _) => figure(m, mean),
                }));
            }
            let per_seed: Vec<String> = g
                .seeds
                .iter()
                .map(|s| match s.seed {
                    Some(seed) => format!("seed {seed}: {}", pct(s.accuracy())),
                    None => format!("preset's seed: {}", pct(s.accuracy())),
                })
                .collect();
            cells.push(text(per_seed.join("; ")));
            Row::plain(cells)
        })
        .collect();
    data(Some("seeds-table"), true, columns, rows)
}

/// The paired comparisons: per pair of models, the seeds each is made of, the seed-mean
/// accuracy difference with its interval (marked when the interval excludes 0), the
/// discordant windows and the Holm-adjusted clustered p-value.
pub(crate) fn comparisons(board: &BoardFile) -> Table {
    let columns = vec![
        col("reference a", Role::Text),
        col("vs b", Role::Text),
        col("MW (s)", Role::Number),
        col("seeds a / b", Role::Number),
        col("windows", Role::Number),
        col("recordings", Role::Number),
        col("accuracy a / b % (seed mean)", Role::Number),
        col("difference (pp) [95 % CI]", Role::Number),
        col("only a correct", Role::Number),
        col("only b correct", Role::Number),
        col(P_METHOD, Role::Number),
    ];
    let rows = board.comparisons.iter().map(comparison_row).collect();
    data(Some("comparison-table"), true, columns, rows)
}

/// The row of one comparison.
fn comparison_row(c: &Comparison) -> Row {
    Row::plain(vec![
        text(&c.a),
        text(&c.b),
        number(secs(c.window_s)),
        number(format!("{} / {}", c.entries_a.len(), c.entries_b.len())),
        number(c.windows.to_string()),
        number(c.recordings.to_string()),
        number(format!("{} / {}", pct(c.accuracy_a), pct(c.accuracy_b))),
        difference_cell(c),
        number(windows_count(c.only_a_correct)),
        number(windows_count(c.only_b_correct)),
        number(holm_p(c)),
    ])
}

/// A count of windows averaged over seed pairings: whole when it is, else one decimal.
pub(crate) fn windows_count(x: f64) -> String {
    if x.fract() == 0.0 {
        format!("{x:.0}")
    } else {
        format!("{x:.1}")
    }
}

/// A comparison's Holm-adjusted p-value as the tables show it (`—` on a comparison
/// stored before the adjustment, which is never rendered: [`super::text::comparison_lines`]).
pub(crate) fn holm_p(c: &Comparison) -> String {
    c.p_holm.map_or(NONE.to_string(), p_value)
}

/// A comparison's accuracy difference in points with its interval beside it, marked by
/// whether the interval lies above, below or around 0 (significant at 5 % when it
/// excludes 0).
pub(crate) fn difference_cell(c: &Comparison) -> Cell {
    let ci = c.difference_ci;
    let mark = if ci.lo > 0.0 {
        Emphasis::Better
    } else if ci.hi < 0.0 {
        Emphasis::Worse
    } else {
        Emphasis::Even
    };
    vec![
        Span::Emphasis(mark, signed_pp(c.difference)),
        Span::Beside(format!("[{}, {}]", signed_pp(ci.lo), signed_pp(ci.hi))),
    ]
}

/// Every change of the board, oldest first.
pub(crate) fn history(board: &BoardFile) -> Table {
    let columns = ["at (UTC)", "by", "action", "entries", "code"]
        .map(|h| col(h, Role::Text))
        .to_vec();
    let rows = board
        .history
        .iter()
        .map(|h| {
            let entries = if h.entries.is_empty() {
                NONE.to_string()
            } else {
                h.entries.join(", ")
            };
            Row::plain(vec![
                text(&h.at),
                text(&h.by),
                text(&h.action),
                text(entries),
                code(short_code(&h.code_version)),
            ])
        })
        .collect();
    data(None, true, columns, rows)
}

/// The per-class figures of `m`, in class order; a class without a name in `m` is named
/// by [`class_name`].
pub(crate) fn per_class(board: &BoardFile, m: &Metrics) -> Table {
    let mut columns = vec![col("class", Role::Text)];
    for h in ["precision", "recall", "specificity", "F1", "support"] {
        columns.push(col(h, Role::Number));
    }
    let f = |x: f64| number(super::fixed(x, 3));
    let rows = m
        .per_class
        .iter()
        .enumerate()
        .map(|(ci, pc)| {
            let name = if pc.class.is_empty() {
                class_name(board, m, ci)
            } else {
                pc.class.clone()
            };
            Row::plain(vec![
                text(name),
                f(pc.precision),
                f(pc.recall),
                f(pc.specificity),
                f(pc.f1),
                number(pc.support.to_string()),
            ])
        })
        .collect();
    data(None, false, columns, rows)
}

/// The fusion ablation of an entry: each variant's pooled figures as the run reported
/// them.
pub(crate) fn variants(variants: &[VariantScores]) -> Table {
    let mut columns = vec![col("variant", Role::Text)];
    columns.extend(ALL.iter().map(|m| col(&metric_head(m), Role::Number)));
    let rows = variants
        .iter()
        .map(|v| {
            let mut cells = vec![text(&v.name)];
            cells.extend(ALL.iter().map(|m| number(figure(m, v.pooled.figure(m)))));
            Row::plain(cells)
        })
        .collect();
    data(None, false, columns, rows)
}
