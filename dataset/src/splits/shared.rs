//! Recordings that share raw samples, kept together by both protocols.
//!
//! The pairs come from the audit's detector ([`crate::duplicates`]). A block of samples
//! found in two recordings must not be tested in one copy and fitted on in the other, so
//! the split treats what the copies touch as one unit:
//!
//! - `grouped`: recordings sharing a block are one group (transitively), dealt to a fold
//!   and to validation as a whole.
//! - `partition`: every partition that a shared block overlaps, in either copy, joins one
//!   unit with the partitions its copy overlaps (transitively); a unit goes to one fold,
//!   and to validation or training as a whole. A block straddling a partition boundary
//!   joins both partitions, so a copied stretch usually becomes one unit.
//!
//! Without shared content every unit is a single partition (or recording) and the
//! protocols give exactly the folds they gave before.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::{pick_validation, FoldSides, Segment, SideSet, SpanIndex, SplitParams};
use crate::duplicates::{BlockSpan, SharedBlock, SharedPair};
use crate::manifest::Manifest;
use terrabench_core::rng::{tag, SplitRng};

/// A shared block whose copies are on opposite sides of a fold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Crossing {
    /// Fold position in the split.
    pub fold: usize,
    /// The block.
    pub block: SharedBlock,
    /// Sides its copy in `a` touches.
    pub a_sides: SideSet,
    /// Sides its copy in `b` touches.
    pub b_sides: SideSet,
}

impl SharedPair {
    /// The first shared block (fold by fold) whose one copy is tested where the other is
    /// fitted on (train or validation); `None` when the copies never cross.
    pub fn crossing(&self, manifest: &Manifest, sides: &FoldSides) -> Option<Crossing> {
        let id = |r: u32| manifest.recordings[r as usize].id.as_str();
        (0..sides.len()).find_map(|fold| {
            self.blocks.iter().find_map(|block| {
                let touched =
                    |s: &BlockSpan| sides.touched(fold, id(s.recording), s.start_ns, s.end_ns);
                let (a_sides, b_sides) = (touched(&block.a), touched(&block.b));
                a_sides.crosses(b_sides).then_some(Crossing {
                    fold,
                    block: *block,
                    a_sides,
                    b_sides,
                })
            })
        })
    }
}

/// Recordings that share raw samples with one another (transitively), as a split file
/// records them: kept on one side of every fold.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SharedGroup {
    /// Recording ids, sorted.
    pub recordings: Vec<String>,
    /// Samples in the blocks shared between recordings of the group (every pair summed).
    pub shared_samples: u64,
}

/// Union-find over `0..n`, each root the lowest member (so components come out in the
/// order of their first member).
struct Components(Vec<usize>);

impl Components {
    fn new(n: usize) -> Self {
        Components((0..n).collect())
    }

    fn root(&mut self, mut x: usize) -> usize {
        while self.0[x] != x {
            self.0[x] = self.0[self.0[x]];
            x = self.0[x];
        }
        x
    }

    fn join(&mut self, a: usize, b: usize) {
        let (a, b) = (self.root(a), self.root(b));
        let (lo, hi) = (a.min(b), a.max(b));
        self.0[hi] = lo;
    }

    /// The components, each sorted, in the order of their lowest member.
    fn groups(mut self) -> Vec<Vec<usize>> {
        let mut by_root: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
        for x in 0..self.0.len() {
            let r = self.root(x);
            by_root.entry(r).or_default().push(x);
        }
        by_root.into_values().collect()
    }
}

/// The groups of recordings (manifest indices) that share content, each with two or more
/// members, and the samples they share.
fn recording_components(manifest: &Manifest, pairs: &[SharedPair]) -> Vec<(Vec<usize>, u64)> {
    let mut c = Components::new(manifest.recordings.len());
    for p in pairs {
        c.join(p.a as usize, p.b as usize);
    }
    let groups: Vec<Vec<usize>> = c.groups().into_iter().filter(|g| g.len() > 1).collect();
    groups
        .into_iter()
        .map(|g| {
            let samples = pairs
                .iter()
                .filter(|p| g.contains(&(p.a as usize)))
                .map(|p| p.samples() as u64)
                .sum();
            (g, samples)
        })
        .collect()
}

/// What a split file records: the groups of recordings sharing content, by their first
/// recording id.
pub fn shared_groups(manifest: &Manifest, pairs: &[SharedPair]) -> Vec<SharedGroup> {
    let mut out: Vec<SharedGroup> = recording_components(manifest, pairs)
        .into_iter()
        .map(|(g, shared_samples)| {
            let mut recordings: Vec<String> = g
                .iter()
                .map(|&r| manifest.recordings[r].id.clone())
                .collect();
            recordings.sort();
            SharedGroup {
                recordings,
                shared_samples,
            }
        })
        .collect();
    out.sort_by(|a, b| a.recordings.cmp(&b.recordings));
    out
}

/// For each recording id that shares content, the smallest id of its group: the key the
/// grouped protocol merges recordings by.
pub(crate) fn recording_leaders(
    manifest: &Manifest,
    pairs: &[SharedPair],
) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    for group in shared_groups(manifest, pairs) {
        for r in &group.recordings {
            out.insert(r.clone(), group.recordings[0].clone());
        }
    }
    out
}

/// Partition protocol: `segments` (indices) as units, in the order of their first
/// member: the partitions a shared block overlaps in one copy joined with those its copy
/// overlaps.
pub(crate) fn segment_units(
    manifest: &Manifest,
    segments: &[Segment],
    pairs: &[SharedPair],
) -> Vec<Vec<usize>> {
    let mut c = Components::new(segments.len());
    if pairs.is_empty() {
        return c.groups();
    }
    let index = SpanIndex::new(
        segments
            .iter()
            .enumerate()
            .map(|(i, s)| (s.recording.as_str(), s.start_ns, s.end_ns, i)),
    );
    let id = |r: u32| manifest.recordings[r as usize].id.as_str();
    for pair in pairs {
        for block in &pair.blocks {
            let touched: Vec<usize> = [(pair.a, &block.a), (pair.b, &block.b)]
                .into_iter()
                .flat_map(|(r, span)| index.overlapping(id(r), span.start_ns, span.end_ns))
                .map(|&(_, _, i)| i)
                .collect();
            for w in touched.windows(2) {
                c.join(w[0], w[1]);
            }
        }
    }
    c.groups()
}

/// Segments (indices) dealt to a fold, and chosen for validation, as one: a partition
/// or a recording, or those sharing raw samples. Its class is the one labelling most of
/// its time (ties: the lower class index), how it is stratified.
pub(crate) struct Unit {
    /// Segment indices, ascending.
    pub members: Vec<usize>,
    /// Class index.
    pub class: usize,
    /// Labelled time (ns).
    pub time_ns: i64,
}

impl Unit {
    /// The unit of `members` (indices into `segments`).
    pub fn new(manifest: &Manifest, segments: &[Segment], members: Vec<usize>) -> Unit {
        let mut per_class = vec![0i64; manifest.classes.len()];
        for &i in &members {
            let c = manifest
                .class_index(&segments[i].class)
                .expect("validated manifest");
            per_class[c] += segments[i].len_ns();
        }
        let (class, _) = per_class
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(&a.0)))
            .expect("at least one class");
        Unit {
            members,
            class,
            time_ns: per_class.iter().sum(),
        }
    }
}

/// The test fold of each of `segments` segments, from the fold of each unit.
pub(crate) fn segment_folds(units: &[Unit], unit_fold: &[usize], segments: usize) -> Vec<usize> {
    let mut fold_of = vec![usize::MAX; segments];
    for (unit, &f) in units.iter().zip(unit_fold) {
        for &i in &unit.members {
            fold_of[i] = f;
        }
    }
    fold_of
}

/// Per fold, the segments set aside for validation: per class, whole training units
/// chosen with stream `(seed, stream, fold, class)` ([`super::pick_validation`]).
pub(crate) fn validation_masks(
    manifest: &Manifest,
    units: &[Unit],
    unit_fold: &[usize],
    segments: usize,
    params: &SplitParams,
    stream: &str,
) -> Vec<Vec<bool>> {
    let mut validation = vec![vec![false; segments]; params.folds];
    for (f, mask) in validation.iter_mut().enumerate() {
        for c in 0..manifest.classes.len() {
            let candidates: Vec<(usize, i64)> = (0..units.len())
                .filter(|&u| unit_fold[u] != f && units[u].class == c)
                .map(|u| (u, units[u].time_ns))
                .collect();
            let mut rng = SplitRng::stream(params.seed, &[tag(stream), f as u64, c as u64]);
            for u in pick_validation(candidates, params.validation_fraction, &mut rng) {
                for &i in &units[u].members {
                    mask[i] = true;
                }
            }
        }
    }
    validation
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assembly::Assembly;
    use crate::manifest::{Channel, ImportInfo, SensorKind, SensorSpec};
    use crate::shards::SensorTable;
    use crate::splits::{make_split, FoldSides, Protocol, SplitParams};
    use crate::store::Dataset;
    use terrabench_core::rng::mix;

    #[test]
    fn components_are_transitive_and_ordered_by_first_member() {
        let mut c = Components::new(6);
        c.join(4, 1);
        c.join(5, 4);
        c.join(3, 2);
        assert_eq!(c.groups(), vec![vec![0], vec![1, 4, 5], vec![2, 3]]);
    }

    /// IMU at 50 Hz: `X/1` (40 s) and `X/2` (its first 20 s, the same values and
    /// stamps), `X/3`, `Y/1` .. `Y/3` (30 s each, their own values); one label per run.
    fn with_a_copy() -> Dataset {
        let runs: [(&str, u64, usize); 6] = [
            ("X/1", 1, 2000),
            ("X/2", 1, 1000),
            ("X/3", 3, 1500),
            ("Y/1", 4, 1500),
            ("Y/2", 5, 1500),
            ("Y/3", 6, 1500),
        ];
        let mut imu = SensorTable::new(SensorKind::Imu, vec!["ax".into()]);
        for (id, seed, n) in runs {
            imu.append_rows(id, (0..n as i64).map(|i| i * 20_000_000));
            imu.channels[0].extend((0..n as u64).map(|k| (mix(seed << 32 ^ k) >> 40) as f32));
        }
        let channel = vec![Channel {
            name: "ax".into(),
            unit: "1".into(),
        }];
        let spec = SensorSpec::scalar(SensorKind::Imu, 50.0, channel);
        let mut asm = Assembly::new(vec![spec], vec![imu]);
        for (id, _, _) in runs {
            let (start, end) = asm.add_recording(id, Vec::new());
            asm.label(id, start, end, &id[..1]);
        }
        let classes = vec!["X".to_string(), "Y".to_string()];
        let imported = asm.finish("copy", "1", classes, ImportInfo::new("toy", vec![], vec![]));
        Dataset {
            root: "copy".into(),
            manifest: imported.manifest,
            tables: imported.tables,
        }
    }

    #[test]
    fn both_protocols_keep_a_copied_prefix_on_one_side_of_every_fold() {
        let ds = with_a_copy();
        let pairs = crate::duplicates::scan(&ds).pairs;
        assert_eq!(pairs.len(), 1);
        assert_eq!((pairs[0].a, pairs[0].b), (0, 1));
        let mut crossed_blind = 0;
        for protocol in [Protocol::Partition { partition_s: 5.0 }, Protocol::Grouped] {
            for seed in 0..12 {
                let params = SplitParams {
                    protocol: protocol.clone(),
                    folds: 2,
                    seed,
                    validation_fraction: 0.3,
                };
                let split = make_split(&ds.manifest, &params, &pairs).unwrap();
                assert_eq!(split.shared_content.len(), 1);
                assert_eq!(split.shared_content[0].recordings, ["X/1", "X/2"]);
                let sides = FoldSides::new(&split);
                assert_eq!(pairs[0].crossing(&ds.manifest, &sides), None, "{params:?}");
                let blind = make_split(&ds.manifest, &params, &[]).unwrap();
                assert!(blind.shared_content.is_empty());
                let sides = FoldSides::new(&blind);
                crossed_blind += usize::from(pairs[0].crossing(&ds.manifest, &sides).is_some());
            }
        }
        // The check above means something: blind splits put the copies across sides.
        assert!(crossed_blind > 0);
    }

    #[test]
    fn a_shared_block_joins_the_partitions_both_copies_overlap() {
        let ds = with_a_copy();
        let pairs = crate::duplicates::scan(&ds).pairs;
        let segments =
            crate::splits::partition::partitions(&ds.manifest, SensorKind::Imu, 5_000_000_000);
        let units = segment_units(&ds.manifest, &segments, &pairs);
        // X/1 has 8 partitions, X/2 (its first 20 s) 4: the copy's 4 and the 4 they
        // copy are one unit; everything else stands alone.
        let joined: Vec<&Vec<usize>> = units.iter().filter(|u| u.len() > 1).collect();
        assert_eq!(joined.len(), 1, "{units:?}");
        let names: Vec<(&str, i64)> = joined[0]
            .iter()
            .map(|&i| {
                (
                    segments[i].recording.as_str(),
                    segments[i].start_ns / 1_000_000_000,
                )
            })
            .collect();
        let expected: Vec<(&str, i64)> = [0, 5, 10, 15]
            .iter()
            .map(|&t| ("X/1", t))
            .chain([0, 5, 10, 15].iter().map(|&t| ("X/2", t)))
            .collect();
        assert_eq!(names, expected);
        assert_eq!(units.len(), segments.len() - 7);
    }
}
