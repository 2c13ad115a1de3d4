//! Duplicated content across recordings: the same raw samples stored under two recording
//! ids (a run imported twice, a copy renamed, an excerpt of a longer run). Windows of two
//! such recordings on opposite sides of a fold put the same data in training and in test,
//! which no check on time spans can see: the spans belong to different recordings.
//!
//! Every sample of every sensor is hashed from the bits of its values (scalar channels,
//! list elements, encoded image bytes; timestamps are left out, so a time-shifted copy
//! matches). Each recording's sequence of sample hashes is cut into blocks at
//! content-defined boundaries: a sample whose hash has its top [`BOUNDARY_BITS`] bits
//! zero ends a block, blocks being [`MIN_BLOCK`] to [`MAX_BLOCK`] samples long. The same
//! run of samples therefore gives the same blocks wherever it starts, and a copy that is
//! offset or trimmed still shares all but its first and last blocks. Blocks with fewer
//! than [`MIN_DISTINCT`] distinct samples (a sensor standing still, a saturated or
//! alternating reading) are left out: they recur in unrelated recordings. Two recordings
//! with a block of the same 64-bit hash share content.
//!
//! Time: one pass over every value, in parallel over sensors and recordings. Memory: the
//! sample hashes of one recording per thread, one 32-byte entry per kept block (about
//! one per 80 samples) and the shared blocks found.

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::Path;

use rayon::prelude::*;

use crate::error::Result;
use crate::manifest::{Manifest, SensorKind};
use crate::shards::SensorTable;
use crate::store::Dataset;
use terrabench_core::rng::mix;

/// A sample whose hash has this many top bits zero ends a block: blocks average about
/// `MIN_BLOCK + 2^BOUNDARY_BITS` samples.
pub const BOUNDARY_BITS: u32 = 6;
/// Fewest samples in a block (a shorter tail is not hashed).
pub const MIN_BLOCK: usize = 16;
/// Most samples in a block (a block is cut there when no boundary came).
pub const MAX_BLOCK: usize = 256;
/// Fewest distinct samples a block needs to be compared.
pub const MIN_DISTINCT: usize = 8;

const SEED: u64 = 0x7465_7272_6162_656e;

/// Where a block lies: a recording (index in the manifest) and its samples' instants
/// `[first, last + 1)` ns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BlockSpan {
    /// Index in [`Manifest::recordings`].
    pub recording: u32,
    /// Time of the block's first sample (ns).
    pub start_ns: i64,
    /// Time of its last sample plus 1 ns.
    pub end_ns: i64,
}

/// A block of one sensor's samples found in two recordings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SharedBlock {
    /// The sensor.
    pub sensor: SensorKind,
    /// Samples in the block.
    pub samples: usize,
    /// The block in the pair's first recording.
    pub a: BlockSpan,
    /// The block in its second recording.
    pub b: BlockSpan,
}

/// Two recordings that share content, with every block they share.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SharedPair {
    /// First recording (index in the manifest; `a < b`).
    pub a: u32,
    /// Second recording.
    pub b: u32,
    /// The shared blocks, by sensor then time in `a`.
    pub blocks: Vec<SharedBlock>,
}

impl SharedPair {
    /// The sensors of the shared blocks.
    pub fn sensors(&self) -> Vec<SensorKind> {
        let mut s: Vec<SensorKind> = self.blocks.iter().map(|b| b.sensor).collect();
        s.dedup();
        s
    }

    /// Samples in the shared blocks.
    pub fn samples(&self) -> usize {
        self.blocks.iter().map(|b| b.samples).sum()
    }
}

/// Two recordings that share raw samples, by id: what `inspect` lists and the audit
/// reports.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct SharedRecordings {
    /// First recording id.
    pub a: String,
    /// Second recording id.
    pub b: String,
    /// Sensors whose samples they share.
    pub sensors: Vec<SensorKind>,
    /// Shared blocks.
    pub blocks: usize,
    /// Samples in the shared blocks.
    pub samples: usize,
}

impl SharedRecordings {
    /// The pair `pair` of the dataset with `manifest`, by recording id.
    pub fn new(manifest: &Manifest, pair: &SharedPair) -> Self {
        let id = |r: u32| manifest.recordings[r as usize].id.clone();
        SharedRecordings {
            a: id(pair.a),
            b: id(pair.b),
            sensors: pair.sensors(),
            blocks: pair.blocks.len(),
            samples: pair.samples(),
        }
    }
}

impl std::fmt::Display for SharedRecordings {
    /// `recordings A and B share 9600 samples (120 blocks) of imu, wheel`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let names: Vec<&str> = self.sensors.iter().map(|s| s.name()).collect();
        write!(
            f,
            "recordings {} and {} share {} samples ({} blocks) of {}",
            self.a,
            self.b,
            self.samples,
            self.blocks,
            names.join(", ")
        )
    }
}

/// What a scan hashed and found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ContentScan {
    /// Samples hashed (every sensor).
    pub samples: u64,
    /// Blocks compared.
    pub blocks: u64,
    /// Pairs of recordings that share content, in manifest order.
    pub pairs: Vec<SharedPair>,
}

/// One block kept for comparison.
#[derive(Debug, Clone, Copy)]
struct Block {
    hash: u64,
    span: BlockSpan,
    samples: u32,
}

/// Hashes every sensor's samples and reports every pair of recordings sharing a block.
pub fn scan(ds: &Dataset) -> ContentScan {
    let mut scanner = Scanner::new(&ds.manifest);
    scanner.add(ds);
    scanner.finish()
}

/// [`scan`] of the dataset stored at `root` (whose manifest [`Dataset::open_manifest`]
/// returned), read one recording at a time ([`Dataset::each_recording`]), so memory
/// follows the largest recording and the kept blocks: what `split`, `inspect` and the
/// audit run.
pub fn scan_stored(root: &Path, manifest: &Manifest) -> Result<ContentScan> {
    let mut scanner = Scanner::new(manifest);
    Dataset::each_recording(root, manifest, &|_| true, false, |part, _| {
        scanner.add(part?);
        Ok::<(), crate::error::Error>(())
    })?;
    Ok(scanner.finish())
}

/// [`scan`] fed part by part: datasets holding some of the recordings each
/// ([`Dataset::open_recordings`]), added in manifest order, give the same scan as the
/// whole dataset while only the kept blocks stay in memory.
#[derive(Debug)]
pub struct Scanner {
    /// Per sensor (the manifest's order): its kind and the blocks kept so far.
    kept: Vec<(SensorKind, Vec<Block>)>,
    samples: u64,
}

impl Scanner {
    /// An empty scan of the dataset of `manifest`.
    pub fn new(manifest: &Manifest) -> Scanner {
        Scanner {
            kept: manifest
                .sensors
                .iter()
                .map(|s| (s.kind, Vec::new()))
                .collect(),
            samples: 0,
        }
    }

    /// Hashes the samples of `part` (recordings not added before, each whole).
    pub fn add(&mut self, part: &Dataset) {
        for table in &part.tables {
            let Some((_, kept)) = self.kept.iter_mut().find(|(k, _)| *k == table.kind) else {
                continue;
            };
            let blocks: Vec<Vec<Block>> = table
                .recordings
                .par_iter()
                .filter_map(|rr| {
                    let r = part.manifest.recording_index(&rr.id)?;
                    Some(recording_blocks(table, rr.rows.clone(), r as u32))
                })
                .collect();
            kept.extend(blocks.into_iter().flatten());
            self.samples += table.len() as u64;
        }
    }

    /// Every pair of recordings sharing a block.
    pub fn finish(self) -> ContentScan {
        let mut pairs: BTreeMap<(u32, u32), Vec<SharedBlock>> = BTreeMap::new();
        let mut blocks = 0u64;
        for (kind, mut kept) in self.kept {
            blocks += kept.len() as u64;
            kept.sort_unstable_by_key(|b| (b.hash, b.span.recording, b.span.start_ns));
            for same in kept.chunk_by(|x, y| x.hash == y.hash) {
                add_shared(&mut pairs, kind, same);
            }
        }
        ContentScan {
            samples: self.samples,
            blocks,
            pairs: pairs
                .into_iter()
                .map(|((a, b), blocks)| SharedPair { a, b, blocks })
                .collect(),
        }
    }
}

/// Records every pair of recordings among `same` (blocks of one hash, sorted by
/// recording), each recording's first block only.
fn add_shared(
    pairs: &mut BTreeMap<(u32, u32), Vec<SharedBlock>>,
    sensor: SensorKind,
    same: &[Block],
) {
    let mut firsts: Vec<&Block> = same.iter().collect();
    firsts.dedup_by_key(|b| b.span.recording);
    for (i, x) in firsts.iter().enumerate() {
        for y in &firsts[i + 1..] {
            pairs
                .entry((x.span.recording, y.span.recording))
                .or_default()
                .push(SharedBlock {
                    sensor,
                    samples: x.samples as usize,
                    a: x.span,
                    b: y.span,
                });
        }
    }
}

/// The kept blocks of one recording's rows of `table`.
fn recording_blocks(table: &SensorTable, rows: Range<usize>, recording: u32) -> Vec<Block> {
    let hashes: Vec<u64> = rows.clone().map(|r| sample_hash(table, r)).collect();
    let mut out = Vec::new();
    let mut distinct = Vec::with_capacity(MAX_BLOCK);
    for cut in cut_blocks(&hashes) {
        let h = &hashes[cut.clone()];
        distinct.clear();
        distinct.extend_from_slice(h);
        distinct.sort_unstable();
        distinct.dedup();
        if distinct.len() < MIN_DISTINCT {
            continue;
        }
        let t = &table.t_ns[rows.start + cut.start..rows.start + cut.end];
        out.push(Block {
            hash: h
                .iter()
                .fold(mix(SEED ^ h.len() as u64), |acc, &x| mix(acc ^ x)),
            span: BlockSpan {
                recording,
                start_ns: t[0],
                end_ns: t[t.len() - 1].saturating_add(1),
            },
            samples: h.len() as u32,
        });
    }
    out
}

/// Content-defined blocks of a hash sequence (module docs); a tail shorter than
/// [`MIN_BLOCK`] is dropped.
fn cut_blocks(hashes: &[u64]) -> Vec<Range<usize>> {
    let mut out = Vec::new();
    let mut start = 0;
    for (i, &h) in hashes.iter().enumerate() {
        let len = i + 1 - start;
        if (len >= MIN_BLOCK && h >> (64 - BOUNDARY_BITS) == 0) || len >= MAX_BLOCK {
            out.push(start..i + 1);
            start = i + 1;
        }
    }
    if hashes.len() - start >= MIN_BLOCK {
        out.push(start..hashes.len());
    }
    out
}

/// Hash of row `r`'s values: scalar channels, list elements, encoded image bytes.
fn sample_hash(t: &SensorTable, r: usize) -> u64 {
    let mut h = SEED;
    for ch in &t.channels {
        h = mix(h ^ u64::from(ch[r].to_bits()));
    }
    for list in &t.lists {
        for v in list.row(r) {
            h = mix(h ^ u64::from(v.to_bits()));
        }
    }
    if let Some(images) = &t.images {
        let data = images.data(r);
        let mut words = data.chunks_exact(8);
        for w in &mut words {
            h = mix(h ^ u64::from_le_bytes(w.try_into().expect("8 bytes")));
        }
        let mut tail = [0u8; 8];
        tail[..words.remainder().len()].copy_from_slice(words.remainder());
        h = mix(h ^ u64::from_le_bytes(tail));
        h = mix(h ^ data.len() as u64);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hashes of a noisy signal of `n` samples from `seed`.
    fn signal(seed: u64, n: usize) -> Vec<u64> {
        (0..n as u64)
            .map(|k| mix(seed.wrapping_mul(1 << 32) ^ k))
            .collect()
    }

    #[test]
    fn blocks_are_cut_by_content_so_an_offset_copy_shares_them() {
        let long = signal(1, 5000);
        let blocks = cut_blocks(&long);
        assert!(blocks
            .iter()
            .all(|b| (MIN_BLOCK..=MAX_BLOCK).contains(&b.len())));
        let mean = 5000.0 / blocks.len() as f64;
        assert!((50.0..120.0).contains(&mean), "mean block length {mean}");
        // The same samples from offset 37: every block after the first boundary recurs.
        let offset = &long[37..];
        let shifted: Vec<&[u64]> = cut_blocks(offset)
            .iter()
            .map(|b| &offset[b.clone()])
            .collect();
        let original: Vec<&[u64]> = blocks.iter().map(|b| &long[b.clone()]).collect();
        let common = shifted.iter().filter(|b| original.contains(b)).count();
        assert!(common + 3 >= shifted.len(), "{common} of {}", shifted.len());
    }

    #[test]
    fn flat_stretches_give_no_block_to_compare() {
        let mut t = SensorTable::new(SensorKind::Imu, vec!["x".into()]);
        t.t_ns = (0..600).collect();
        // 300 samples at rest, then 300 alternating between two readings.
        t.channels[0] = (0..600)
            .map(|k| if k < 300 { 0.0 } else { (k % 2) as f32 })
            .collect();
        assert!(recording_blocks(&t, 0..600, 0).is_empty());
        t.channels[0] = (0..600).map(|k| (k as f32 * 0.37).sin()).collect();
        assert!(!recording_blocks(&t, 0..600, 0).is_empty());
    }
}
