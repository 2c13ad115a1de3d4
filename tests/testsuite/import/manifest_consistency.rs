//! A dataset whose manifest was edited and re-hashed (so its own hash check passes), or
//! whose shard was damaged, is refused by every command that reads it (`inspect`, `split`,
//! `bench`), naming the shard and what disagrees (issue 16, item 4).

use std::path::Path;

use terrabench_dataset::Manifest;
use terrabench_e2e::path_str as s;
use terrabench_e2e::{flag_bench, strs, terrabench, tiny_partition};

/// Copies the dataset `ds` to `dir/NAME`, applies `edit` to its manifest and re-hashes it.
fn edited(
    ds: &Path,
    dir: &Path,
    name: &str,
    edit: impl FnOnce(&mut Manifest),
) -> std::path::PathBuf {
    let out = dir.join(name);
    std::fs::create_dir_all(out.join("shards")).unwrap();
    for e in std::fs::read_dir(ds.join("shards")).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), out.join("shards").join(e.file_name())).unwrap();
    }
    let mut m = Manifest::read(ds).unwrap();
    edit(&mut m);
    m.content_hash = m.compute_hash();
    std::fs::write(
        out.join("dataset.json"),
        serde_json::to_vec_pretty(&m).unwrap(),
    )
    .unwrap();
    out
}

/// `inspect`, `split` and the flag form of `bench` on `ds` all fail with every `expect`
/// in their message, and write nothing.
fn refused_everywhere(ds: &Path, split: &Path, dir: &Path, expect: &[&str]) {
    let out_split = dir.join("never-split.json");
    let out_run = dir.join("never-run");
    let runs = [
        vec!["inspect".to_string(), s(ds)],
        vec![
            "split".into(),
            s(ds),
            "--partition-s".into(),
            "2".into(),
            "--out".into(),
            s(&out_split),
        ],
        flag_bench(ds, split, "svm-paper001", &["--out", &s(&out_run)]),
    ];
    for args in &runs {
        let out = terrabench(&strs(args));
        assert_ne!(out.code, Some(0), "{args:?} succeeded");
        for e in expect {
            assert!(
                out.stderr.contains(e),
                "{args:?}: no {e:?} in\n{}",
                out.stderr
            );
        }
    }
    assert!(!out_split.exists() && !out_run.exists(), "nothing written");
}

#[test]
fn edited_manifests_and_damaged_shards_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let (ds, split) = tiny_partition(tmp.path(), "0.2");

    // A nominal rate of half what the shard holds.
    let slow = edited(&ds, tmp.path(), "slow", |m| {
        m.sensors[0].nominal_rate_hz /= 2.0;
    });
    let kind = Manifest::read(&ds).unwrap().sensors[0].kind.to_string();
    refused_everywhere(
        &slow,
        &split,
        tmp.path(),
        &[&format!("{kind}.parquet"), "the manifest's nominal rate"],
    );

    // A recording deleted from the manifest while its rows stay in the shards.
    let gone = edited(&ds, tmp.path(), "gone", |m| {
        let id = m.recordings.remove(0).id;
        m.labels.retain(|l| l.recording != id);
    });
    refused_everywhere(
        &gone,
        &split,
        tmp.path(),
        &["which the manifest does not list"],
    );

    // A sample count the shard does not have.
    let counts = edited(&ds, tmp.path(), "counts", |m| {
        let span = m.recordings[0].sensors.values_mut().next().unwrap();
        span.samples += 1;
    });
    refused_everywhere(&counts, &split, tmp.path(), &["samples, the manifest says"]);

    // One flipped byte in a shard: the checksum stops every command, split included.
    let flipped = edited(&ds, tmp.path(), "flipped", |_| {});
    let shard = std::fs::read_dir(flipped.join("shards"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let mut bytes = std::fs::read(&shard).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x40;
    std::fs::write(&shard, bytes).unwrap();
    refused_everywhere(&flipped, &split, tmp.path(), &["checksum mismatch"]);
}
