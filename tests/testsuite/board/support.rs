//! Helpers of the board tests: what the fabricated benchmark's boards are checked
//! against, and a snapshot of a board folder.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use terrabench_leaderboards::board::{Against, VerifyReport, Writer};
use terrabench_leaderboards::signing::Keyring;
use terrabench_leaderboards::truth::Truth;

use super::submit::{actor, benchmark, truth};

/// `f` of what the fabricated benchmark's boards are checked against: `truths`, no keys.
pub(super) fn with_against<R>(truths: &[Truth], f: impl FnOnce(&Against) -> R) -> R {
    let (benchmark, keys) = (benchmark(), Keyring::default());
    f(&Against {
        benchmark: &benchmark,
        truths,
        keys: &keys,
    })
}

/// `board::verify` of the board at `dir` against the fabricated benchmark, no keys listed.
pub(super) fn verify_board(dir: &Path) -> terrabench_leaderboards::Result<VerifyReport> {
    with_against(&[truth()], |a| {
        terrabench_leaderboards::board::verify(dir, a)
    })
}

/// `board::rescore` of the board at `dir`, as [`verify_board`] checks it.
pub(super) fn rescore_board(dir: &Path) -> terrabench_leaderboards::Result<Vec<String>> {
    let mut w = Writer::new(actor());
    with_against(&[truth()], |a| {
        terrabench_leaderboards::board::rescore(dir, a, None, &mut w)
    })
}

/// Every file under `dir` with its bytes.
pub(super) fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    if !dir.exists() {
        return out;
    }
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().to_path_buf();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}
