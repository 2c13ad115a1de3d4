//! The output rules, on temporary folders.

use super::*;

fn write_dataset_like(dir: &Path) {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join("dataset.json"), DATASET_V1).unwrap();
}

/// Markers as the writers write them (with their kind's tag).
const DATASET_V1: &str = "{\"format\": \"terrabench-dataset\", \"v\": 1}";
const DATASET_V2: &str = "{\"format\": \"terrabench-dataset\", \"v\": 2}";
const RUN: &str = "{\"schema\": \"terrabench-run\"}";

#[test]
fn published_output_replaces_only_its_own_kind() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("ds");
    let o = Output::begin(&out, OutputKind::Dataset, &[], false).unwrap();
    std::fs::write(o.stage().join("dataset.json"), DATASET_V1).unwrap();
    o.publish().unwrap();
    assert!(out.join("dataset.json").is_file());
    // Exists: refused without force, replaced with force.
    let e = Output::begin(&out, OutputKind::Dataset, &[], false).unwrap_err();
    assert!(matches!(e, Error::OutputExists { .. }), "{e}");
    let o = Output::begin(&out, OutputKind::Dataset, &[], true).unwrap();
    std::fs::write(o.stage().join("dataset.json"), DATASET_V2).unwrap();
    o.publish().unwrap();
    assert_eq!(
        std::fs::read_to_string(out.join("dataset.json")).unwrap(),
        DATASET_V2
    );
    // Not a run directory: refused even with force.
    let e = Output::begin(&out, OutputKind::Run, &[], true)
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a run directory (no run.json"), "{e}");
    // An unrelated folder is never replaced.
    let other = tmp.path().join("photos");
    std::fs::create_dir(&other).unwrap();
    std::fs::write(other.join("a.jpg"), "x").unwrap();
    let e = Output::begin(&other, OutputKind::Dataset, &[], true).unwrap_err();
    assert!(e.to_string().contains("refusing to replace it"), "{e}");
    assert!(other.join("a.jpg").exists());
    let leftovers: Vec<_> = std::fs::read_dir(tmp.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn outputs_overlapping_inputs_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let input = tmp.path().join("ds");
    write_dataset_like(&input);
    for (target, word) in [
        (input.clone(), "is the input"),
        (input.join("split.json"), "is inside the input"),
        (tmp.path().to_path_buf(), "contains the input"),
    ] {
        let e = Output::begin(&target, OutputKind::Split, &[&input], true)
            .unwrap_err()
            .to_string();
        assert!(e.contains(word), "{target:?}: {e}");
    }
    // Relative spellings of the same place are recognised.
    let dotted = input.join("..").join("ds");
    let e = Output::begin(&dotted, OutputKind::Dataset, &[&input], true).unwrap_err();
    assert!(e.to_string().contains("is the input"), "{e}");
    assert!(input.join("dataset.json").exists());
}

#[test]
fn second_writer_fails_at_once_and_stale_stages_are_removed() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let stale = tmp.path().join(".run.tmp-999999");
    std::fs::create_dir(&stale).unwrap();
    let unrelated = tmp.path().join(".run.tmp-x.tmp-1");
    std::fs::create_dir(&unrelated).unwrap();
    let first = Output::begin(&out, OutputKind::Run, &[], false).unwrap();
    assert!(!stale.exists(), "a killed writer's staging copy is removed");
    assert!(unrelated.exists(), "another target's staging copy is kept");
    let e = Output::begin(&out, OutputKind::Run, &[], false).unwrap_err();
    assert!(matches!(e, Error::Locked { .. }), "{e}");
    drop(first);
    assert!(!tmp.path().join(".run.lock").exists());
    assert!(!out.exists(), "nothing published");
    Output::begin(&out, OutputKind::Run, &[], false).unwrap();
}

#[test]
fn resume_adopts_the_newest_stale_stage_or_copies_the_target() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let (old, new) = (
        tmp.path().join(".run.tmp-999998"),
        tmp.path().join(".run.tmp-999999"),
    );
    std::fs::create_dir(&old).unwrap();
    std::fs::create_dir_all(new.join("units")).unwrap();
    std::fs::write(new.join("units/u.json"), "{}").unwrap();
    let later = std::time::SystemTime::now() + std::time::Duration::from_secs(60);
    std::fs::File::open(&new)
        .unwrap()
        .set_modified(later)
        .unwrap();
    let o = Output::resume(&out, OutputKind::Run, &[]).unwrap();
    assert_eq!(
        std::fs::read(o.stage().join("units/u.json")).unwrap(),
        b"{}"
    );
    assert!(!old.exists() && !new.exists(), "adopted or removed");
    std::fs::write(o.stage().join("run.json"), RUN).unwrap();
    o.publish().unwrap();
    // No staging left: the published run is copied, and stays until the new one replaces it.
    let o = Output::resume(&out, OutputKind::Run, &[]).unwrap();
    assert!(o.stage().join("units/u.json").is_file());
    assert!(out.join("units/u.json").is_file());
    drop(o);
    // Not a run: refused.
    let other = tmp.path().join("other");
    std::fs::create_dir(&other).unwrap();
    std::fs::write(other.join("notes.txt"), "mine").unwrap();
    assert!(Output::resume(&other, OutputKind::Run, &[]).is_err());
    assert!(other.join("notes.txt").is_file());
}

#[test]
fn split_files_are_recognised_by_their_format_tag() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("s.json");
    std::fs::write(&path, "{\n  \"format\": \"terrabench-split\"\n}\n").unwrap();
    let o = Output::begin(&path, OutputKind::Split, &[], true).unwrap();
    std::fs::write(
        o.stage(),
        "{\n  \"format\": \"terrabench-split\", \"v\": 2\n}\n",
    )
    .unwrap();
    o.publish().unwrap();
    assert!(std::fs::read_to_string(&path).unwrap().contains("\"v\": 2"));
    let notes = tmp.path().join("notes.json");
    std::fs::write(&notes, "{\"mine\": true}").unwrap();
    let e = Output::begin(&notes, OutputKind::Split, &[], true).unwrap_err();
    assert!(e.to_string().contains("not a split file"), "{e}");
}

#[test]
fn missing_parent_folders_are_created() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("a").join("b").join("run");
    let o = Output::begin(&out, OutputKind::Run, &[], false).unwrap();
    std::fs::write(o.stage().join("run.json"), "{}").unwrap();
    o.publish().unwrap();
    assert!(out.join("run.json").is_file());
    // Inside an input that does not exist yet as a whole path is still inside it.
    let input = tmp.path().join("a");
    let e = Output::begin(
        &input.join("new").join("x"),
        OutputKind::Run,
        &[&input],
        false,
    )
    .unwrap_err();
    assert!(e.to_string().contains("is inside the input"), "{e}");
    assert!(
        !input.join("new").exists(),
        "nothing created for a refused output"
    );
}

#[test]
fn names_cannot_leave_their_folder() {
    for bad in ["", "../x", "a/b", ".hidden", "a\\b", "x y", ".."] {
        assert!(check_name("--name", bad).is_err(), "{bad:?}");
    }
    for good in ["cnn", "svm-paper001-s21@1.7s", "rf_v2+ext"] {
        check_name("--name", good).unwrap();
    }
}

#[test]
fn a_marker_s_name_alone_does_not_make_a_folder_replaceable() {
    let tmp = tempfile::tempdir().unwrap();
    let thesis = tmp.path().join("thesis");
    std::fs::create_dir(&thesis).unwrap();
    std::fs::write(thesis.join("dataset.json"), "{}").unwrap();
    std::fs::write(thesis.join("thesis.tex"), "\\chapter{}").unwrap();
    for kind in [OutputKind::Dataset, OutputKind::Run] {
        let e = Output::begin(&thesis, kind, &[], true)
            .unwrap_err()
            .to_string();
        assert!(e.contains("refusing to replace it"), "{e}");
    }
    std::fs::write(thesis.join("dataset.json"), "not json").unwrap();
    assert!(Output::begin(&thesis, OutputKind::Dataset, &[], true).is_err());
    // Another kind's tag is not this kind's.
    std::fs::write(thesis.join("dataset.json"), RUN).unwrap();
    assert!(Output::begin(&thesis, OutputKind::Dataset, &[], true).is_err());
    assert!(thesis.join("thesis.tex").is_file() && thesis.join("dataset.json").is_file());
}

#[test]
fn a_writer_killed_between_the_renames_is_recovered_by_the_next() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("ds");
    // Killed after the old copy was set aside: no target, a backup and a staging copy.
    let backup = tmp.path().join(".ds.old-999999");
    write_dataset_like(&backup);
    write_dataset_like(&tmp.path().join(".ds.tmp-999999"));
    let o = Output::begin(&out, OutputKind::Dataset, &[], true).unwrap();
    assert_eq!(
        std::fs::read_to_string(out.join("dataset.json")).unwrap(),
        DATASET_V1
    );
    assert!(!backup.exists());
    drop(o);
    assert!(
        out.join("dataset.json").is_file(),
        "a failed retry keeps the restored copy"
    );
    // Killed after the new copy was in place: the backup is removed, the new copy kept.
    write_dataset_like(&backup);
    std::fs::write(out.join("dataset.json"), DATASET_V2).unwrap();
    let o = Output::begin(&out, OutputKind::Dataset, &[], true).unwrap();
    assert!(!backup.exists());
    assert_eq!(
        std::fs::read_to_string(out.join("dataset.json")).unwrap(),
        DATASET_V2
    );
    drop(o);
}

#[test]
fn a_folder_is_removed_whole_files_and_folders_at_every_depth() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().join("old");
    for dir in ["a/b/c", "a/d", "e"] {
        std::fs::create_dir_all(root.join(dir)).unwrap();
    }
    for (i, file) in ["f", "a/g", "a/b/h", "a/b/c/i", "a/d/j"].iter().enumerate() {
        std::fs::write(root.join(file), vec![b'x'; 1000 * i]).unwrap();
    }
    #[cfg(unix)]
    std::os::unix::fs::symlink(tmp.path(), root.join("a/link")).unwrap();
    remove_path(&root);
    assert!(!root.exists() && !root.is_symlink());
    // The link was removed, not followed.
    assert!(tmp.path().is_dir());
    remove_path(&root);
}
