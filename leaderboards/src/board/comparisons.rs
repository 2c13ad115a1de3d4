//! The board's paired comparisons: at each window length, the best-ranked entry against
//! every other on the decisions re-derived from the stored prediction files (the
//! clustered test of [`crate::compare`], recordings as the units).

use std::path::Path;

use super::BoardEntry;
use crate::bootstrap::{DEFAULT_RESAMPLES, DEFAULT_SEED};
use crate::compare::{compare, Comparison};
use crate::error::Result;
use crate::evaluate::{decisions, recording_groups};
use crate::truth::{same_window, Truth};

/// At each window length (ascending), the best-ranked entry of `entries` (sorted best
/// first) against every other, on decisions re-derived from the stored prediction files.
pub(super) fn comparisons(
    board_dir: &Path,
    entries: &[BoardEntry],
    truths: &[Truth],
) -> Result<Vec<Comparison>> {
    let mut truths: Vec<&Truth> = truths.iter().collect();
    truths.sort_by(|a, b| a.window_s.total_cmp(&b.window_s));
    let mut out = Vec::new();
    for truth in truths {
        let at: Vec<&BoardEntry> = entries
            .iter()
            .filter(|e| same_window(e.window_s, truth.window_s))
            .collect();
        if at.len() < 2 {
            continue;
        }
        let decided = |e: &BoardEntry| -> Result<Vec<Option<u16>>> {
            let path = board_dir.join(&e.predictions);
            let set = crate::predictions::read(&path)?;
            decisions(truth, &set, &path.display().to_string())
        };
        let labels: Vec<u16> = truth.windows.iter().map(|w| w.label).collect();
        let groups = recording_groups(truth);
        let best = decided(at[0])?;
        for other in &at[1..] {
            out.push(compare(
                &at[0].name,
                &other.name,
                truth.window_s,
                &labels,
                &best,
                &decided(other)?,
                &groups,
                DEFAULT_RESAMPLES,
                DEFAULT_SEED,
            ));
        }
    }
    Ok(out)
}
