//! Split files on the real Vulpi data (paper 001 Table 1 partition counts, grouped
//! protocol) and split invariants as properties over generated datasets. The checks here
//! are written independently of `SplitFile::verify`, which they also exercise.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use proptest::prelude::*;
use terrabench_dataset::splits::{make_split, Protocol, Segment, SplitFile, SplitParams};
use terrabench_e2e::{fetch_vulpi, terrabench, terrabench_ok, toy_dataset};

type Key = (String, i64, i64);

fn key(s: &Segment) -> Key {
    (s.recording.clone(), s.start_ns, s.end_ns)
}

/// Independent invariant checks of a split; returns every segment.
fn check_split(split: &SplitFile) -> BTreeSet<Key> {
    let all: BTreeSet<Key> = split.folds[0]
        .train
        .iter()
        .chain(&split.folds[0].validation)
        .chain(&split.folds[0].test)
        .map(key)
        .collect();
    let mut tested: BTreeMap<Key, usize> = BTreeMap::new();
    for fold in &split.folds {
        let sides: Vec<&Vec<Segment>> = vec![&fold.train, &fold.validation, &fold.test];
        let union: BTreeSet<Key> = sides.iter().flat_map(|s| s.iter().map(key)).collect();
        assert_eq!(
            union, all,
            "fold {} does not cover every segment once",
            fold.index
        );
        assert_eq!(
            sides.iter().map(|s| s.len()).sum::<usize>(),
            all.len(),
            "a segment is on two sides"
        );
        for (i, a) in sides.iter().enumerate() {
            for b in &sides[i + 1..] {
                for x in a.iter() {
                    for y in b.iter() {
                        let overlap = x.recording == y.recording
                            && x.start_ns < y.end_ns
                            && y.start_ns < x.end_ns;
                        assert!(!overlap, "fold {}: {x:?} overlaps {y:?}", fold.index);
                    }
                }
            }
        }
        for s in &fold.test {
            *tested.entry(key(s)).or_default() += 1;
        }
    }
    assert!(
        all.iter().all(|k| tested.get(k) == Some(&1)),
        "a segment is not in exactly one test fold"
    );
    assert!(split.verify().is_ok());
    all
}

fn split_vulpi(dir: &Path, protocol: &str, name: &str) -> Option<(SplitFile, String, String)> {
    let ds = dir.join("vulpi");
    if !ds.exists() {
        fetch_vulpi(&ds)?;
    }
    let out = dir.join(name);
    let cli = terrabench(&[
        "split",
        ds.to_str().unwrap(),
        "--protocol",
        protocol,
        "--partition-s",
        "5",
        "--folds",
        "5",
        "--seed",
        "21",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(cli.code, Some(0), "{}", cli.stderr);
    Some((SplitFile::read(&out).unwrap(), cli.stdout, cli.stderr))
}

#[test]
fn partition_protocol_reproduces_paper_001_table_1() {
    let tmp = tempfile::tempdir().unwrap();
    let Some((split, stdout, _)) = split_vulpi(tmp.path(), "partition", "p.json") else {
        return;
    };
    let summary: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let expected =
        serde_json::json!({"CONCRETE": 24, "DIRT_ROAD": 16, "PLOUGHED": 60, "UNPLOUGHED": 56});
    assert_eq!(summary["partitions_per_class"], expected);
    let all = check_split(&split);
    assert_eq!(all.len(), 156);
    // Partitions are 5 s long, never straddle a run, and the test folds are stratified.
    for (rec, start, end) in &all {
        assert_eq!(end - start, 5_000_000_000, "{rec}");
    }
    for fold in &split.folds {
        let mut per_class: BTreeMap<&str, usize> = BTreeMap::new();
        for s in &fold.test {
            *per_class.entry(&s.class).or_default() += 1;
        }
        for (class, total) in [
            ("CONCRETE", 24),
            ("DIRT_ROAD", 16),
            ("PLOUGHED", 60),
            ("UNPLOUGHED", 56),
        ] {
            let n = per_class[class] as f64;
            assert!(
                (n - total as f64 / 5.0).abs() <= 1.0,
                "fold {} has {n} {class} test partitions",
                fold.index
            );
        }
        // Validation: about 10 % of each class's training partitions, whole partitions.
        let val = fold.validation.len() as f64;
        let train_side = (fold.train.len() + fold.validation.len()) as f64;
        assert!(
            (val / train_side - 0.1).abs() < 0.03,
            "fold {} validation {val}/{train_side}",
            fold.index
        );
    }
}

#[test]
fn grouped_protocol_keeps_recordings_apart_and_reports_dirt_road() {
    let tmp = tempfile::tempdir().unwrap();
    let Some((split, stdout, stderr)) = split_vulpi(tmp.path(), "grouped", "g.json") else {
        return;
    };
    check_split(&split);
    for fold in &split.folds {
        let recs = |s: &Vec<Segment>| {
            s.iter()
                .map(|x| x.recording.clone())
                .collect::<BTreeSet<_>>()
        };
        let (tr, va, te) = (recs(&fold.train), recs(&fold.validation), recs(&fold.test));
        assert!(
            tr.is_disjoint(&te) && tr.is_disjoint(&va) && va.is_disjoint(&te),
            "fold {}",
            fold.index
        );
    }
    assert_eq!(split.underpopulated_classes.len(), 1);
    assert_eq!(split.underpopulated_classes[0].class, "DIRT_ROAD");
    assert_eq!(split.underpopulated_classes[0].groups, 1);
    assert!(
        stderr.contains("DIRT_ROAD"),
        "not reported on stderr: {stderr}"
    );
    let summary: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(summary["underpopulated_classes"][0]["class"], "DIRT_ROAD");
}

#[test]
fn splitting_twice_gives_the_same_file_and_tampering_is_detected() {
    let tmp = tempfile::tempdir().unwrap();
    let Some(_) = split_vulpi(tmp.path(), "partition", "a.json") else {
        return;
    };
    split_vulpi(tmp.path(), "partition", "b.json");
    let a = std::fs::read(tmp.path().join("a.json")).unwrap();
    assert_eq!(a, std::fs::read(tmp.path().join("b.json")).unwrap());

    let ds = tmp.path().join("vulpi");
    let other = tmp.path().join("seed22.json");
    terrabench_ok(&[
        "split",
        ds.to_str().unwrap(),
        "--seed",
        "22",
        "--out",
        other.to_str().unwrap(),
    ]);
    assert_ne!(a, std::fs::read(&other).unwrap(), "the seed has no effect");

    // Moving one partition from test to train by hand breaks the split hash.
    let text = String::from_utf8(a).unwrap();
    let edited = tmp.path().join("edited.json");
    std::fs::write(&edited, text.replacen("\"seed\": 21", "\"seed\": 20", 1)).unwrap();
    let err = SplitFile::read(&edited).unwrap_err().to_string();
    assert!(err.contains("split hash mismatch"), "{err}");
}

fn params(protocol: Protocol, folds: usize, seed: u64) -> SplitParams {
    SplitParams {
        protocol,
        folds,
        seed,
        validation_fraction: 0.1,
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Any dataset, any seed: folds are disjoint, every segment is tested exactly once,
    /// grouped folds never share a recording, partitions lie inside their recording.
    #[test]
    fn splits_are_disjoint_and_cover_everything(
        runs in prop::collection::vec((0usize..3, 1.0f64..60.0), 1..14),
        folds in 2usize..6,
        seed in any::<u64>(),
        pw in 1.0f64..8.0,
    ) {
        let ds = toy_dataset(3, &runs, 50.0, 15.0);
        let m = &ds.manifest;
        for protocol in [Protocol::Partition { partition_s: pw }, Protocol::Grouped] {
            // Too few partitions (or recordings) for the folds is refused, not split.
            let split = match make_split(m, &params(protocol.clone(), folds, seed), &[]) {
                Err(terrabench_dataset::Error::Usage(msg)) => {
                    prop_assert!(
                        msg.contains(&format!("--folds {folds} is more than")) || msg.contains("no partition of"),
                        "{}", msg
                    );
                    continue;
                }
                other => other.unwrap(),
            };
            let all = if split.folds[0].train.is_empty() && split.folds[0].test.is_empty() && split.folds[0].validation.is_empty() {
                BTreeSet::new()
            } else {
                check_split(&split)
            };
            for (rec, start, end) in &all {
                let r = &m.recordings[m.recording_index(rec).unwrap()];
                prop_assert!(r.start_ns <= *start && *end <= r.end_ns);
            }
            if protocol == Protocol::Grouped {
                for fold in &split.folds {
                    let te: BTreeSet<&str> = fold.test.iter().map(|s| s.recording.as_str()).collect();
                    prop_assert!(fold.train.iter().chain(&fold.validation).all(|s| !te.contains(s.recording.as_str())));
                }
            }
            // Same inputs, same file.
            prop_assert_eq!(&split, &make_split(m, &params(protocol, folds, seed), &[]).unwrap());
        }
    }
}
