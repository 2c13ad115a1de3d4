//! The time series of paper 000's unsupervised protocol and the orders its recordings can
//! be put in. Paper 000 (Sec. V) concatenates its runs into one series and lets the HMM's
//! sticky transitions (`a·I + (1 − a)/K`) carry a terrain from window to window; how often
//! the terrain changes along that series is then a property of the file order, not of the
//! terrain. This module cuts the windows into recording blocks (each in time order) and
//! orders the blocks three ways:
//!
//! - **sorted**: the recordings in the dataset's order (sorted recording ids, e.g.
//!   `CLASS/run`: few class changes, the order the paper's figure was measured in);
//! - **random orderings**: seeded permutations of the recordings
//!   ([`SplitRng::stream`]`(seed, [tag("ordering"), i])`, Fisher–Yates), concatenated;
//! - **per recording**: each recording its own sequence, so the only terrain changes the
//!   HMM sees are the real ones inside a run (the synthetic transition runs).

use terrabench_core::rng::{tag, SplitRng};
use terrabench_dataset::windows::Window;

/// The windows of a series grouped by recording: each block holds the indices of one
/// recording's windows in time order; blocks are in order of first appearance.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct RecordingBlocks {
    /// Manifest index of each block's recording.
    recordings: Vec<u32>,
    /// Window indices of each block, in time order.
    blocks: Vec<Vec<usize>>,
}

impl RecordingBlocks {
    /// Groups `windows` by recording, each block sorted by start time.
    pub(crate) fn new(windows: &[Window]) -> Self {
        let mut order: Vec<u32> = Vec::new();
        let mut blocks: Vec<Vec<usize>> = Vec::new();
        for (i, w) in windows.iter().enumerate() {
            match order.iter().position(|&r| r == w.recording) {
                Some(b) => blocks[b].push(i),
                None => {
                    order.push(w.recording);
                    blocks.push(vec![i]);
                }
            }
        }
        for b in &mut blocks {
            b.sort_by_key(|&i| (windows[i].start_ns, i));
        }
        Self {
            recordings: order,
            blocks,
        }
    }

    /// Number of recordings.
    pub(crate) fn len(&self) -> usize {
        self.blocks.len()
    }

    /// Manifest index of the recording of each block, in block order.
    pub(crate) fn recordings(&self) -> &[u32] {
        &self.recordings
    }

    /// Window indices of the blocks concatenated in `order` (a permutation of the block
    /// indices), and the block lengths in that order.
    pub(crate) fn series(&self, order: &[usize]) -> (Vec<usize>, Vec<usize>) {
        let rows = order
            .iter()
            .flat_map(|&b| self.blocks[b].iter().copied())
            .collect();
        let lengths = order.iter().map(|&b| self.blocks[b].len()).collect();
        (rows, lengths)
    }
}

/// Random ordering number `index` of `n` recordings under `seed`: a permutation of
/// `0..n`, the same for the same `(seed, index)` whatever the other orderings.
pub(crate) fn random_ordering(n: usize, seed: u64, index: u64) -> Vec<usize> {
    let mut order: Vec<usize> = (0..n).collect();
    SplitRng::stream(seed, &[tag("ordering"), index]).shuffle(&mut order);
    order
}

/// The most random orderings `--orderings` may ask for, however many recordings there are.
pub(crate) const MAX_ORDERINGS: usize = 10_000;

/// Refuses `--orderings n` above the number of distinct orderings of `recordings`
/// recordings (`recordings!`) or above [`MAX_ORDERINGS`], before anything is fitted.
pub(crate) fn check_orderings(n: usize, recordings: usize) -> anyhow::Result<()> {
    let distinct = (1..=recordings).try_fold(1usize, |acc, k| acc.checked_mul(k));
    let cap = distinct.map_or(MAX_ORDERINGS, |d| d.min(MAX_ORDERINGS));
    if n > cap {
        let why = match distinct {
            Some(d) if d <= MAX_ORDERINGS => {
                format!("{recordings} recordings have only {d} distinct orderings")
            }
            _ => format!("at most {MAX_ORDERINGS} orderings are scored"),
        };
        anyhow::bail!("--orderings {n}: {why}; use at most {cap}");
    }
    Ok(())
}

/// Number of places where consecutive labels of a series differ.
pub(crate) fn class_changes(labels: &[u16]) -> usize {
    labels.windows(2).filter(|p| p[0] != p[1]).count()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn window(recording: u32, class: u16, start_ns: i64) -> Window {
        Window {
            segment: 0,
            recording,
            class,
            start_ns,
            end_ns: start_ns + 10,
        }
    }

    #[test]
    fn orderings_are_bounded_by_the_distinct_ones_and_a_cap() {
        check_orderings(6, 3).unwrap();
        let e = check_orderings(1_000_000_000, 3).unwrap_err().to_string();
        assert!(
            e.contains("3 recordings have only 6 distinct orderings"),
            "{e}"
        );
        check_orderings(MAX_ORDERINGS, 40).unwrap();
        let e = check_orderings(MAX_ORDERINGS + 1, 40)
            .unwrap_err()
            .to_string();
        assert!(e.contains("at most 10000 orderings"), "{e}");
    }

    #[test]
    fn orderings_are_seeded_permutations() {
        for n in [1, 2, 18, 36] {
            for i in 0..20 {
                let o = random_ordering(n, 21, i);
                assert_eq!(o, random_ordering(n, 21, i), "deterministic");
                let mut s = o.clone();
                s.sort_unstable();
                assert_eq!(s, (0..n).collect::<Vec<_>>(), "a permutation");
            }
        }
        let a: Vec<_> = (0..20).map(|i| random_ordering(18, 21, i)).collect();
        let b: Vec<_> = (0..20).map(|i| random_ordering(18, 22, i)).collect();
        assert_ne!(a, b, "the seed matters");
        let mut distinct = a.clone();
        distinct.sort();
        distinct.dedup();
        assert_eq!(distinct.len(), 20, "orderings differ from one another");
    }

    #[test]
    fn blocks_keep_time_order_and_series_follow_the_ordering() {
        // Recording 5 listed in two label intervals, out of time order.
        let w = [
            window(5, 0, 20),
            window(5, 0, 30),
            window(7, 0, 0),
            window(5, 2, 0),
            window(7, 0, 10),
        ];
        let b = RecordingBlocks::new(&w);
        assert_eq!(b.len(), 2);
        assert_eq!(b.recordings(), [5, 7]);
        assert_eq!(b.series(&[0, 1]), (vec![3, 0, 1, 2, 4], vec![3, 2]));
        assert_eq!(b.series(&[1, 0]), (vec![2, 4, 3, 0, 1], vec![2, 3]));
        let labels = |rows: &[usize]| rows.iter().map(|&i| w[i].class).collect::<Vec<_>>();
        // 2 0 0 | 0 0 against 0 0 | 2 0 0.
        assert_eq!(class_changes(&labels(&b.series(&[0, 1]).0)), 1);
        assert_eq!(class_changes(&labels(&b.series(&[1, 0]).0)), 2);
    }

    #[test]
    fn class_changes_count_label_differences() {
        assert_eq!(class_changes(&[]), 0);
        assert_eq!(class_changes(&[3]), 0);
        assert_eq!(class_changes(&[0, 0, 1, 1, 0, 2, 2]), 3);
    }
}
