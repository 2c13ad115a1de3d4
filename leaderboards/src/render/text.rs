//! The board's sentences outside its tables, worded once for both renderings: the
//! protocol's description, the legend of the verification levels, each entry's
//! verification note and summary. Unescaped: [`super::markdown`] and [`super::html`]
//! each escape for their own markup.

use super::{fixed, ms, pct, secs, short_code, NONE};
use crate::board::{BoardEntry, Reproduction, Verification};
use crate::metrics::MACRO_F1;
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
pub(crate) fn p50_p99(l: &Latency) -> String {
    format!("{} / {}", ms(l.total_p50_ms), ms(l.total_p99_ms))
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

/// What the seed table says, above it in both renderings.
pub(crate) const SEEDS_NOTE: &str = "Each model over its training seeds (a task's \
    `seeds = [...]`: one entry per seed): mean ± sample standard deviation of the seeds' \
    pooled accuracies, ranked by the mean, with every seed's figure. A model run with one \
    seed is labelled as one draw.";
