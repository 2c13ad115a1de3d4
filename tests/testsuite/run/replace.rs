//! Replacing an output never loses both copies (`terrabench_core::output`): `convert
//! --out D --force` killed at either rename (kill points `old-set-aside`, `new-in-place`
//! of `terrabench::test_hooks`) leaves a copy the next writer of D recovers, even a retry
//! that fails; and `--force` replaces only a folder whose marker is terrabench's own, not
//! one that merely holds a file of that name.

use std::path::Path;

use terrabench::test_hooks::{KillPoint, KILL_AT};
use terrabench_e2e::path_str as s;
use terrabench_e2e::{convert_bags, strs, synth, terrabench, terrabench_bin, terrabench_ok};

/// `convert BAGS --format mcap --labels LABELS --out DS --force`.
fn convert_force(bags: &Path, labels: &Path, ds: &Path) -> Vec<String> {
    [
        "convert",
        &s(bags),
        "--format",
        "mcap",
        "--labels",
        &s(labels),
        "--out",
        &s(ds),
        "--force",
        "--name",
        "ds",
    ]
    .iter()
    .map(|a| a.to_string())
    .collect()
}

/// Names in `dir` that start with `.ds.old-` (backups of `ds` being replaced).
fn backups(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".ds.old-"))
        .collect()
}

fn manifest(ds: &Path) -> Vec<u8> {
    std::fs::read(ds.join("dataset.json")).expect("the dataset has its manifest")
}

#[test]
fn a_convert_killed_between_its_renames_loses_no_copy() {
    let tmp = tempfile::tempdir().unwrap();
    let (bags, ds) = (tmp.path().join("bags"), tmp.path().join("ds"));
    synth(&bags, "tiny", 3);
    convert_bags(&bags, &ds);
    let old = manifest(&ds);
    let labels = bags.join("labels.csv");
    let args = convert_force(&bags, &labels, &ds);
    let missing_labels = convert_force(&bags, &tmp.path().join("none.csv"), &ds);
    for point in [KillPoint::OldSetAside, KillPoint::NewInPlace] {
        let status = std::process::Command::new(terrabench_bin())
            .args(&args)
            .env(KILL_AT, point.at(1))
            .stderr(std::process::Stdio::null())
            .stdout(std::process::Stdio::null())
            .status()
            .unwrap();
        assert!(!status.success(), "{point:?}: the convert was to be killed");
        assert_eq!(
            backups(tmp.path()).len(),
            1,
            "{point:?}: the old copy is kept aside"
        );
        match point {
            KillPoint::OldSetAside => assert!(!ds.exists(), "killed before the new copy moved in"),
            _ => assert_eq!(manifest(&ds), old, "the new copy (same input) is in place"),
        }
        // A retry that fails still recovers: the dataset is there and opens.
        let r = terrabench(&strs(&missing_labels));
        assert_ne!(r.code, Some(0), "{}", r.stderr);
        assert_eq!(manifest(&ds), old, "{point:?}");
        assert!(backups(tmp.path()).is_empty(), "{point:?}");
        terrabench_ok(&["inspect", &s(&ds)]);
    }
    terrabench_ok(&strs(&args));
    terrabench_ok(&["inspect", &s(&ds)]);
}

#[test]
fn force_needs_terrabench_s_own_marker() {
    let tmp = tempfile::tempdir().unwrap();
    let bags = tmp.path().join("bags");
    synth(&bags, "tiny", 3);
    let thesis = tmp.path().join("thesis");
    std::fs::create_dir(&thesis).unwrap();
    std::fs::write(thesis.join("dataset.json"), "{}").unwrap();
    std::fs::write(thesis.join("thesis.tex"), "\\chapter{Terrain}").unwrap();
    let r = terrabench(&strs(&convert_force(
        &bags,
        &bags.join("labels.csv"),
        &thesis,
    )));
    assert_eq!(r.code, Some(1), "{}", r.stderr);
    assert!(
        r.stderr.contains(
            "refusing to replace it: it is not a dataset (dataset.json is not terrabench's"
        ),
        "{}",
        r.stderr
    );
    assert_eq!(std::fs::read(thesis.join("dataset.json")).unwrap(), b"{}");
    assert!(thesis.join("thesis.tex").is_file());
}
