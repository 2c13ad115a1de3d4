//! The board's sentences outside its tables, worded once for both renderings: the
//! sections' leads and notes, the protocol's description, the legends of the figures and
//! of the verification levels, each entry's verification note and summary. Unescaped:
//! [`super::markdown`] and [`super::html`] each mark up and escape them for their own
//! markup (a sentence's `code` parts through [`prose`]).

use super::table::Span;
use super::{figure, interval, ms, pct, secs, short_code, NONE};
use crate::board::{BoardEntry, BoardFile, Reproduction, Verification};
use crate::metrics::{Direction, Format, ALL};
use crate::results::Latency;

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
pub(crate) const LEVELS_LEGEND: [(&str, &str); 4] = [
    (
        "reproduced",
        "`terrabench leaderboard reproduce` re-ran the entry's recorded recipe (task, preset, \
         configuration hash, seed) and got a byte-identical prediction file, in an attempt \
         signed by a maintainer's key.",
    ),
    (
        "reproduced within ε",
        "a signed re-run gave every decision equal and every probability within 1e-5 (the \
         largest difference is stated): the same model rounded by other kernels.",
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
    let level = match &entry.verification {
        Verification::Rescored => "Verification: re-scored. Its predictions were checked \
            against the truth; latency, size, training time and variants are claimed."
            .into(),
        Verification::ReproducedWithinEpsilon(r) => format!(
            "Verification: reproduced within ε {}: every decision equal, probabilities by at \
             most {:.1e}.{}",
            done(r),
            r.max_difference.unwrap_or(0.0),
            latency(r)
        ),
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
    };
    if entry.attempts.is_empty() {
        return level;
    }
    let attempts: Vec<String> = entry
        .attempts
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let r = a.record();
            let signed = r
                .signature
                .as_ref()
                .map_or("unsigned, not counted".to_string(), |s| {
                    format!("signed by key {}", s.key_id)
                });
            let diff = r.max_difference.map_or(String::new(), |d| {
                format!(", probabilities by at most {d:.1e}")
            });
            format!("{}. {} {}{diff} ({signed})", i + 1, a.verdict(), done(r))
        })
        .collect();
    format!("{level} Reproduction attempts: {}.", attempts.join("; "))
}

/// `p50 / p99` of a latency in milliseconds (the unit is left to the caller).
pub(crate) fn p50_p99(l: &Latency) -> String {
    format!("{} / {}", ms(l.total_p50_ms), ms(l.total_p99_ms))
}

/// The facts of entry `e` under its heading, in order: its model, window length and
/// windows, every figure with its 95 % interval, and its declined windows if any.
pub(crate) fn summary(e: &BoardEntry) -> Vec<Vec<Span>> {
    let m = &e.scores.pooled;
    let mut facts = vec![
        vec![Span::Text(format!("model {}", e.model))],
        vec![Span::Number(format!("MW {} s", secs(e.window_s)))],
        vec![Span::Number(format!("{} windows", m.windows))],
    ];
    for metric in ALL {
        let value = m.figure(metric);
        let unit = match (metric.format, value) {
            (Format::Percent, Some(_)) => " %",
            _ => "",
        };
        let mut figures = format!("{}{unit}", figure(metric, value));
        if let Some(i) = e.scores.ci.intervals.get(metric) {
            figures = format!("{figures} {}", interval(metric, Some(i)));
        }
        facts.push(vec![
            Span::Text(format!("{} ", metric.name)),
            Span::Number(figures),
        ]);
    }
    if m.declined > 0 {
        facts.push(vec![Span::Number(format!(
            "{} declined (counted as errors)",
            m.declined
        ))]);
    }
    facts
}

/// The legend of the figures, under the ranking of both renderings: each metric's name
/// with its definition, direction and citation.
pub(crate) fn figures_legend() -> Vec<(&'static str, String)> {
    ALL.iter()
        .map(|m| {
            let direction = match m.direction {
                Direction::HigherIsBetter => "higher is better",
                Direction::LowerIsBetter => "lower is better",
            };
            (
                m.name,
                format!("{}; {direction}. Source: {}.", m.definition, m.citation),
            )
        })
        .collect()
}

/// `s` as spans: the parts between backticks are code, the rest text (the board's
/// sentences are written once this way and marked up by each renderer).
pub(crate) fn prose(s: &str) -> Vec<Span> {
    s.split('`')
        .enumerate()
        .filter(|(_, part)| !part.is_empty())
        .map(|(i, part)| match i % 2 {
            0 => Span::Text(part.to_string()),
            _ => Span::Code(part.to_string()),
        })
        .collect()
}

/// What the ranking is, above it in both renderings.
pub(crate) const RANKING_LEAD: &str = "Ranked by pooled accuracy over every test window of \
    every fold. Intervals are 95 % percentile intervals of a bootstrap over recordings (how \
    many: the CI units column), the independent units of every interval and p-value here; \
    every entry was re-scored by the board from its prediction file.";

/// What the latency and training columns hold, under the ranking.
pub(crate) const LATENCY_NOTE: &str = "Latency: features + classification per window, single \
    thread, batch 1 (— when the run did not report it, e.g. external predictions). Training: \
    total fit time over folds as the run reported it.";

/// What the paired comparisons are, above their table.
pub(crate) const COMPARISONS_LEAD: &str = "At each window length, the reference model (named \
    below: the baseline the board declares, else the best mean validation accuracy over its \
    seeds; never chosen by a test figure) against every other model, each over all its \
    training seeds, on the same test windows, with recordings as the independent units \
    (windows of one recording overlap and are correlated): the seed-mean accuracy difference \
    in percentage points with its 95 % interval (paired bootstrap over recordings), the \
    windows only one of the two classifies correctly (averaged over every pairing of their \
    seeds), and the two-sided p-value of the clustered McNemar test over recordings on the \
    seed-averaged discordance (Durkalski et al. 2003, Stat. Med. 22:2417), Holm-adjusted \
    over every comparison on this board (Holm 1979, Scand. J. Statist. 6:65).";

/// Why a board shows no comparison.
pub(crate) const NO_COMPARISONS: &str =
    "No paired comparisons: they need two models at one window length.";

/// Why a board written before models were compared over their seeds shows none.
pub(crate) const STALE_COMPARISONS: &str = "The stored comparisons predate comparing models \
    over their seeds against a reference chosen without the test side, with Holm-adjusted \
    p-values, and are not shown: `terrabench leaderboard rescore BOARD` re-derives them.";

/// The sentences of the comparisons section (each `code`-marked as [`prose`] reads it)
/// and whether its table follows: the lead and each window length's reference, or why
/// there is no comparison.
pub(crate) fn comparison_lines(board: &BoardFile) -> (Vec<String>, bool) {
    let Some(references) = &board.references else {
        let why = if board.comparisons.is_empty() {
            NO_COMPARISONS
        } else {
            STALE_COMPARISONS
        };
        return (vec![why.to_string()], false);
    };
    let table = !board.comparisons.is_empty();
    let mut lines = Vec::new();
    if table {
        lines.push(COMPARISONS_LEAD.to_string());
    } else if references.is_empty() {
        lines.push(NO_COMPARISONS.to_string());
    }
    lines.extend(references.iter().map(|r| r.sentence(pct)));
    (lines, table)
}

/// What the benchmark table is.
pub(crate) const BENCHMARK_LEAD: &str = "Every entry was scored on exactly this benchmark: \
    the id hashes the dataset content, the split file and the task.";

/// What the per-entry sections show.
pub(crate) const PER_ENTRY_LEAD: &str = "Pooled over every fold's test windows.";

/// The heading of an entry's fusion ablation.
pub(crate) const ABLATION_HEADING: &str =
    "Fusion ablation (claimed: as the run reported it, not re-scored)";

/// How to add entries, before the submit command.
pub(crate) const SUBMIT_HOW: &str = "Each entry's prediction file is kept under \
    `predictions/` with its SHA-256 in `board.json`. To add or replace entries, run the \
    benchmark (any producer) and submit the run directory; the board re-scores the \
    predictions against the benchmark's truth and refuses edited metrics:";

/// What the other board commands do, after the submit command.
pub(crate) const CHECK_HOW: &str = "`terrabench leaderboard verify BOARD` re-scores every \
    stored prediction file and checks every hash; `terrabench leaderboard rescore BOARD` \
    adds the figures the board predates from the same files; `terrabench leaderboard \
    reproduce BOARD [--entry NAME]` re-runs entries made by built-in presets from their \
    recipes.";

/// What the seed table says, above it in both renderings.
pub(crate) const SEEDS_NOTE: &str = "Each model over its training seeds (a task's \
    `seeds = [...]`: one entry per seed): mean ± sample standard deviation of the seeds' \
    pooled accuracies, ranked by the mean, with every seed's figure. A model run with one \
    seed is labelled as one draw.";
