//! The text cells of the board's tables, formatted once for both renderings: the
//! benchmark's definition, the ranking, the paired comparisons and, per entry, its
//! summary, per-class figures and fusion ablation. Cells are unescaped (except where a
//! renderer passes its escapes in): [`super::markdown`] and [`super::html`] each escape
//! for their own markup.

use super::{
    bytes, class_name, duration, fixed, ms, p_value, pct, secs, short_code, signed_pp, NONE,
};
use crate::board::{BoardEntry, BoardFile, Reproduction, Verification};
use crate::compare::Comparison;
use crate::metrics::MACRO_F1;
use crate::results::{Latency, VariantScores};
use crate::scoring::Metrics;

/// The benchmark table's rows, the same in both renderings: `text` escapes plain values
/// for the target markup and `code` marks hashes. The protocol row carries the partition
/// protocol's adjacency (the audit's figure), and a board bound to a task names it.
pub(crate) fn benchmark_rows(
    board: &BoardFile,
    text: &dyn Fn(&str) -> String,
    code: &dyn Fn(&str) -> String,
) -> Vec<(&'static str, String)> {
    let b = &board.benchmark;
    let list = |items: Vec<String>| items.join(", ");
    let mut rows = vec![
        ("benchmark id", code(&b.id)),
        (
            "task",
            format!("{} (task hash {})", text(&b.task), code(&b.task_hash)),
        ),
    ];
    if let Some(t) = &board.task {
        rows.push((
            "board bound to",
            format!("{} ({})", text(&t.path), code(&t.sha256)),
        ));
    }
    rows.extend([
        (
            "dataset",
            format!("{} {}", text(&b.dataset), text(&b.dataset_version)),
        ),
        ("dataset content hash", code(&b.dataset_content_hash)),
        ("split hash", code(&b.split_hash)),
        ("protocol", text(&protocol(b))),
        ("folds", b.folds.to_string()),
        ("classes", list(b.classes.iter().map(|c| text(c)).collect())),
        (
            "window lengths (MW)",
            list(
                b.window_s
                    .iter()
                    .map(|w| format!("{} s", secs(*w)))
                    .collect(),
            ),
        ),
        ("stride", format!("{} s", secs(b.stride_s))),
        ("balancing", text(&b.balancing)),
    ]);
    rows
}

/// The protocol with, for the partition protocol, its adjacency: the share of test
/// partitions that touch a training partition of the same recording in their fold.
pub(crate) fn protocol(b: &crate::results::BenchmarkInfo) -> String {
    match b.adjacency {
        Some(a) => format!(
            "{} (adjacency {} %: test partitions with a temporally adjacent training \
             partition of the same recording, the protocol's known optimism)",
            b.protocol,
            pct(a)
        ),
        None => b.protocol.clone(),
    }
}

/// The legend of the verification levels, under the ranking of both renderings.
pub(crate) const LEVELS_LEGEND: [(&str, &str); 3] = [
    (
        "reproduced",
        "terrabench leaderboard reproduce re-ran the entry's recorded recipe (task, preset, \
         configuration hash, seed) and got a byte-identical prediction file.",
    ),
    (
        "re-scored",
        "its prediction file was checked against the benchmark's truth and re-scored; since \
         the labels are public this proves consistency, not origin.",
    ),
    (
        "not reproduced",
        "a re-run of its recipe gave other predictions; its figures are those of the \
         submitted file.",
    ),
];

/// What the legend says of the columns the board cannot check.
pub(crate) const CLAIMED_NOTE: &str = "Latency, model size, training time and fusion variants \
    are the submitter's claims (marked claimed); a reproduced entry also shows the latency \
    re-measured by the reproducing machine. What each level proves: docs/trust.md.";

/// The sentences on how far `entry` is verified, under its heading.
pub(crate) fn verification_note(entry: &BoardEntry) -> String {
    let done = |r: &Reproduction| {
        format!(
            "on {} by {} at code {} ({})",
            r.at,
            r.by,
            short_code(&r.code_version),
            r.machine
        )
    };
    let latency = |r: &Reproduction| match &r.latency {
        Some(m) => format!(
            " Latency p50 / p99 re-measured there: {} ms (claimed: {}).",
            p50_p99(m),
            entry
                .latency
                .as_ref()
                .map_or(NONE.into(), |c| format!("{} ms", p50_p99(c)))
        ),
        None => String::new(),
    };
    match &entry.verification {
        Verification::Rescored => "Verification: re-scored. Its predictions were checked \
            against the truth; latency, size, training time and variants are claimed."
            .into(),
        Verification::Reproduced(r) => format!(
            "Verification: reproduced {}: a byte-identical prediction file.{}",
            done(r),
            latency(r)
        ),
        Verification::NotReproduced(r) => format!(
            "Verification: not reproduced {}: the first differing prediction is {}. Its \
             figures are the submitted file's.{}",
            done(r),
            r.first_difference.as_deref().unwrap_or(NONE),
            latency(r)
        ),
    }
}

/// `p50 / p99` of a latency in milliseconds (the unit is left to the caller).
fn p50_p99(l: &Latency) -> String {
    format!("{} / {}", ms(l.total_p50_ms), ms(l.total_p99_ms))
}

/// One row of the board's history: when, who, what, which entries, at which code.
pub(crate) fn history_rows(board: &BoardFile) -> Vec<[String; 5]> {
    board
        .history
        .iter()
        .map(|h| {
            [
                h.at.clone(),
                h.by.clone(),
                h.action.clone(),
                if h.entries.is_empty() {
                    NONE.into()
                } else {
                    h.entries.join(", ")
                },
                short_code(&h.code_version),
            ]
        })
        .collect()
}

/// Text cells of one ranked entry, shared by the Markdown and the HTML table (unescaped:
/// each renderer escapes for its own markup).
pub(crate) struct EntryCells {
    /// Rank, from 1.
    pub rank: String,
    /// Verification level ([`Verification::name`]).
    pub level: &'static str,
    /// Window length (s).
    pub window: String,
    /// Pooled accuracy (%).
    pub accuracy: String,
    /// Its 95 % interval, `[lo, hi]` (%).
    pub accuracy_ci: String,
    /// Macro-F1.
    pub macro_f1: String,
    /// Its 95 % interval.
    pub macro_f1_ci: String,
    /// Recordings the intervals resample.
    pub units: String,
    /// Per-fold accuracy, `mean ± std` (%).
    pub folds: String,
    /// Latency `p50 / p99` (ms) or `—`.
    pub latency: String,
    /// Model size or `—`.
    pub size: String,
    /// Training time or `—`.
    pub training: String,
    /// Producer.
    pub producer: String,
    /// Shortened code version.
    pub code: String,
}

/// Formats the table cells of `entry` at `rank` (from 1).
pub(crate) fn entry_cells(rank: usize, entry: &BoardEntry) -> EntryCells {
    let s = &entry.scores;
    EntryCells {
        rank: rank.to_string(),
        level: entry.verification.name(),
        window: secs(entry.window_s),
        accuracy: pct(s.pooled.accuracy()),
        accuracy_ci: format!("[{}, {}]", pct(s.ci.accuracy().lo), pct(s.ci.accuracy().hi)),
        macro_f1: fixed(s.pooled.figures.required(MACRO_F1), 3),
        macro_f1_ci: {
            let i = s.ci.intervals.required(MACRO_F1);
            format!("[{}, {}]", fixed(i.lo, 3), fixed(i.hi, 3))
        },
        units: s.ci.units.to_string(),
        folds: format!(
            "{} ± {}",
            pct(s.fold_accuracy_mean),
            pct(s.fold_accuracy_std)
        ),
        latency: entry.latency.as_ref().map_or(NONE.into(), p50_p99),
        size: entry.model_size_bytes.map_or(NONE.into(), bytes),
        training: entry.training_s.map_or(NONE.into(), duration),
        producer: entry.provenance.producer.clone(),
        code: short_code(&entry.provenance.code_version),
    }
}

/// Text cells of one paired comparison (unescaped).
pub(crate) struct ComparisonCells {
    /// Window length (s).
    pub window: String,
    /// Windows compared.
    pub windows: String,
    /// Recordings, the independent units of the interval and the p-value.
    pub recordings: String,
    /// Accuracies `a` / `b` (%).
    pub accuracies: String,
    /// Difference in percentage points.
    pub difference: String,
    /// Its 95 % interval.
    pub difference_ci: String,
    /// Windows only `a` got right.
    pub only_a: String,
    /// Windows only `b` got right.
    pub only_b: String,
    /// Two-sided p-value of the clustered McNemar test over recordings.
    pub p: String,
}

/// The method of the comparisons' p-value, as the tables head its column.
pub(crate) const P_METHOD: &str = "clustered McNemar p (Durkalski 2003)";

/// Formats the table cells of `cmp`.
pub(crate) fn comparison_cells(cmp: &Comparison) -> ComparisonCells {
    ComparisonCells {
        window: secs(cmp.window_s),
        windows: cmp.windows.to_string(),
        recordings: cmp.recordings.to_string(),
        accuracies: format!("{} / {}", pct(cmp.accuracy_a), pct(cmp.accuracy_b)),
        difference: signed_pp(cmp.difference),
        difference_ci: format!(
            "[{}, {}]",
            signed_pp(cmp.difference_ci.lo),
            signed_pp(cmp.difference_ci.hi)
        ),
        only_a: cmp.only_a_correct.to_string(),
        only_b: cmp.only_b_correct.to_string(),
        p: p_value(cmp.clustered_mcnemar.p),
    }
}

/// The facts of an entry shown under its heading.
pub(crate) struct SummaryCells {
    /// Window length (s).
    pub window: String,
    /// Windows scored.
    pub windows: String,
    /// Pooled accuracy (%).
    pub accuracy: String,
    /// Pooled macro-F1.
    pub macro_f1: String,
    /// Windows the model declined.
    pub declined: usize,
}

/// Formats the summary of `entry`.
pub(crate) fn summary_cells(entry: &BoardEntry) -> SummaryCells {
    let m = &entry.scores.pooled;
    SummaryCells {
        window: secs(entry.window_s),
        windows: m.windows.to_string(),
        accuracy: pct(m.accuracy()),
        macro_f1: fixed(m.figures.required(MACRO_F1), 3),
        declined: m.declined,
    }
}

/// Text cells of one row of an entry's per-class table.
pub(crate) struct ClassCells {
    /// Class name.
    pub class: String,
    /// Precision.
    pub precision: String,
    /// Recall.
    pub recall: String,
    /// Specificity.
    pub specificity: String,
    /// F1.
    pub f1: String,
    /// Windows of the class.
    pub support: String,
}

impl ClassCells {
    /// The numeric cells in column order: precision, recall, specificity, F1, support.
    pub fn numbers(&self) -> [&str; 5] {
        [
            &self.precision,
            &self.recall,
            &self.specificity,
            &self.f1,
            &self.support,
        ]
    }
}

/// Formats the per-class rows of `m`, in class order; a class without a name in `m` is
/// named by [`class_name`].
pub(crate) fn class_cells(board: &BoardFile, m: &Metrics) -> Vec<ClassCells> {
    m.per_class
        .iter()
        .enumerate()
        .map(|(ci, pc)| ClassCells {
            class: if pc.class.is_empty() {
                class_name(board, m, ci)
            } else {
                pc.class.clone()
            },
            precision: fixed(pc.precision, 3),
            recall: fixed(pc.recall, 3),
            specificity: fixed(pc.specificity, 3),
            f1: fixed(pc.f1, 3),
            support: pc.support.to_string(),
        })
        .collect()
}

/// Text cells of one fusion-ablation variant.
pub(crate) struct VariantCells {
    /// Variant name.
    pub name: String,
    /// Pooled accuracy (%).
    pub accuracy: String,
    /// Pooled macro-F1.
    pub macro_f1: String,
}

impl VariantCells {
    /// The numeric cells in column order: accuracy, macro-F1.
    pub fn numbers(&self) -> [&str; 2] {
        [&self.accuracy, &self.macro_f1]
    }
}

/// Formats the cells of variant `v`.
pub(crate) fn variant_cells(v: &VariantScores) -> VariantCells {
    VariantCells {
        name: v.name.clone(),
        accuracy: pct(v.pooled.accuracy()),
        macro_f1: fixed(v.pooled.figures.required(MACRO_F1), 3),
    }
}

/// What the seed table says, above it in both renderings.
pub(crate) const SEEDS_NOTE: &str = "Each model over its training seeds (a task's \
    `seeds = [...]`: one entry per seed): mean ± sample standard deviation of the seeds' \
    pooled accuracies, ranked by the mean, with every seed's figure. A model run with one \
    seed is labelled as one draw.";

/// One row of the seed table.
pub(crate) struct SeedCells {
    pub rank: String,
    pub name: String,
    pub model: String,
    pub window: String,
    pub seeds: String,
    pub accuracy: String,
    pub macro_f1: String,
    pub per_seed: String,
}

/// The seed table's rows ([`crate::seeds::seed_groups`]), best mean first.
pub(crate) fn seed_cells(board: &BoardFile) -> Vec<SeedCells> {
    crate::seeds::seed_groups(&board.entries)
        .iter()
        .enumerate()
        .map(|(i, g)| {
            let n = g.seeds.len();
            let one = n == 1;
            SeedCells {
                rank: (i + 1).to_string(),
                name: g.name.clone(),
                model: g.model.clone(),
                window: secs(g.window_s),
                seeds: if one {
                    "1 (one draw)".into()
                } else {
                    n.to_string()
                },
                accuracy: if one {
                    pct(g.accuracy_mean)
                } else {
                    format!("{} ± {}", pct(g.accuracy_mean), pct(g.accuracy_sd))
                },
                macro_f1: fixed(
                    g.means
                        .iter()
                        .find(|(m, _)| *m == MACRO_F1)
                        .and_then(|(_, v)| *v)
                        .unwrap_or(f64::NAN),
                    3,
                ),
                per_seed: g
                    .seeds
                    .iter()
                    .map(|s| match s.seed {
                        Some(seed) => format!("seed {seed}: {}", pct(s.accuracy())),
                        None => format!("preset's seed: {}", pct(s.accuracy())),
                    })
                    .collect::<Vec<_>>()
                    .join("; "),
            }
        })
        .collect()
}
