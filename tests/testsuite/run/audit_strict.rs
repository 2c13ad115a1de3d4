//! The stricter audit end to end: split files edited by hand and re-hashed, so
//! they are "intact", are still refused when they relabel a recording, list a test segment
//! again on the training side, leave a segment out of a fold, or hide an overlap in an
//! unsorted list; a recording imported twice under two ids is found by its content (and
//! kept on one side of every fold by `split`); the
//! partition protocol's adjacency is reported. Every case is refused by `audit` and by
//! `bench` before anything is written.

use std::path::Path;

use terrabench_dataset::splits::SplitFile;
use terrabench_e2e::path_str as s;
use terrabench_e2e::{
    convert_bags, partition_split, synth, terrabench, terrabench_ok, tiny_partition, write_task,
    SVM_ONLY,
};

/// Writes `split` (re-hashed, so its own hash check passes) as `dir/NAME.json` and a task
/// over it; returns `audit`'s stderr after checking that both `audit` and `bench` fail and
/// `bench` wrote nothing.
fn refused(dir: &Path, name: &str, mut split: SplitFile) -> String {
    split.split_hash = split.compute_hash();
    let file = format!("{name}.json");
    // `SplitFile::write` checks nothing: the point is a file a hand edit could produce.
    std::fs::write(
        dir.join(&file),
        serde_json::to_vec_pretty(&split).expect("split serializes"),
    )
    .unwrap();
    let task = write_task(dir, "ds", &file, "", SVM_ONLY);
    let audit = terrabench(&["audit", &s(&task)]);
    assert_ne!(
        audit.code,
        Some(0),
        "{name}: audit passed:\n{}",
        audit.stdout
    );
    let out = dir.join(format!("run-{name}"));
    let bench = terrabench(&["bench", &s(&task), "--out", &s(&out)]);
    assert_ne!(bench.code, Some(0), "{name}: bench ran");
    assert!(!out.exists(), "{name}: bench wrote {}", out.display());
    audit.stderr
}

#[test]
fn hand_edited_splits_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let (_, split_path) = tiny_partition(tmp.path(), "0.2");
    let split = SplitFile::read(&split_path).unwrap();
    let task = write_task(tmp.path(), "ds", "split.json", "", SVM_ONLY);
    let ok = terrabench_ok(&["audit", &s(&task)]);
    assert!(ok.contains("audit passed"), "{ok}");
    assert!(
        ok.contains("adjacency:"),
        "partition adjacency reported:\n{ok}"
    );

    // 1. Relabelled: every segment of one recording given another class.
    let victim = split.folds[0].test[0].clone();
    let other = split
        .classes
        .iter()
        .find(|c| **c != victim.class)
        .unwrap()
        .clone();
    let mut relabelled = split.clone();
    for fold in &mut relabelled.folds {
        for seg in fold
            .train
            .iter_mut()
            .chain(&mut fold.validation)
            .chain(&mut fold.test)
        {
            if seg.recording == victim.recording {
                seg.class = other.clone();
            }
        }
    }
    let err = refused(tmp.path(), "relabelled", relabelled);
    assert!(
        err.contains(&format!(
            "labelled {other} in the split, {} in the dataset",
            victim.class
        )),
        "{err}"
    );

    // 2. Duplicated: fold 0's first test segment also in its training list.
    let mut duplicated = split.clone();
    duplicated.folds[0].train.push(victim.clone());
    let err = refused(tmp.path(), "duplicated", duplicated);
    assert!(
        err.contains("fold 0") && err.contains(&victim.recording),
        "{err}"
    );

    // 3. Missing: a training segment of fold 0 dropped from every list of that fold.
    let mut missing = split.clone();
    let dropped = missing.folds[0].train.remove(0);
    let err = refused(tmp.path(), "missing", missing);
    assert!(
        err.contains("is in none of") && err.contains(&dropped.recording),
        "{err}"
    );

    // 4. Unsorted: the training list reversed, its last segment stretched over the first
    // test segment of the same recording. A walk that assumed sorted lists missed it.
    let mut unsorted = split.clone();
    let fold = &mut unsorted.folds[0];
    fold.train.reverse();
    let t = fold.test[0].clone();
    let at = fold
        .train
        .iter()
        .position(|g| g.recording == t.recording && g.class == t.class)
        .expect("a training segment in the test segment's recording");
    fold.train[at].start_ns = fold.train[at].start_ns.min(t.start_ns);
    fold.train[at].end_ns = fold.train[at].end_ns.max(t.end_ns);
    let err = refused(tmp.path(), "unsorted", unsorted);
    assert!(err.contains("overlap"), "{err}");
}

/// `split` keeps the two copies on one side of every fold, and the audit reports them;
/// a split made blind to them is refused (`duplicates.rs`).
#[test]
fn a_recording_imported_twice_is_found() {
    let tmp = tempfile::tempdir().unwrap();
    let bags = tmp.path().join("bags");
    synth(&bags, "tiny", 3);
    std::fs::copy(bags.join("asphalt_1.mcap"), bags.join("asphalt_2.mcap")).unwrap();
    let labels = bags.join("labels.csv");
    let mut text = std::fs::read_to_string(&labels).unwrap();
    text.push_str("asphalt_2.mcap,0.0,10.0,asphalt\n");
    std::fs::write(&labels, text).unwrap();
    let ds = tmp.path().join("ds");
    convert_bags(&bags, &ds);
    partition_split(&ds, &tmp.path().join("split.json"), &[]);
    let task = write_task(tmp.path(), "ds", "split.json", "", SVM_ONLY);
    let audit = terrabench(&["audit", &s(&task)]);
    assert_eq!(audit.code, Some(0), "{}", audit.stderr);
    for part in ["asphalt_1", "asphalt_2", "on the same side of every fold"] {
        assert!(
            audit.stdout.contains(part),
            "no {part:?} in\n{}",
            audit.stdout
        );
    }
}
