//! The board's trust promises through the CLI (`docs/trust.md`): a level claimed without a
//! signature by a listed key, a re-hashed edit of a figure and swapped prediction files
//! are refused by `verify`, `render` and `submit`, without printing the hash that would
//! make the edit pass; a rejected `submit --replace` (a second entry's name too long for a
//! file) leaves the board untouched; a kill at every point of `submit --replace` leaves a
//! board that verifies, and the next write removes what the kill left; the binding to the
//! task is its benchmark id (a comment in the task file is no change, another window
//! length is).

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;
use terrabench_e2e::path_str as s;
use terrabench_e2e::{init_board, terrabench, terrabench_bin, terrabench_ok, tiny_partition};
use terrabench_leaderboards::board::BoardFile;

use super::submit::snapshot;

/// The task of the tests: the tiny partition dataset, one window length, `models`.
fn task(dir: &Path, name: &str, models: &str) -> PathBuf {
    let task = dir.join(name);
    std::fs::write(
        &task,
        format!(
            "name = \"tiny\"\n[dataset]\npath = \"ds\"\n[split]\npath = \"split.json\"\n\
             [windows]\nlength_s = [1.0]\nstride_s = 0.5\n{models}"
        ),
    )
    .unwrap();
    task
}

/// A tiny dataset, a board bound to its task holding `svm-paper001`, a second run whose
/// entry `svm-paper001` is another model (so `--replace` writes a new file), and a third
/// whose entry `pnn-paper003` is new.
struct Fixture {
    root: PathBuf,
    board: PathBuf,
    other: PathBuf,
    pnn: PathBuf,
}

impl Fixture {
    fn new(root: &Path) -> Fixture {
        tiny_partition(root, "0.2");
        let t = task(root, "task.toml", "[[models]]\npreset = \"svm-paper001\"\n");
        let t2 = task(
            root,
            "task-pnn.toml",
            "[[models]]\npreset = \"pnn-paper003\"\nname = \"svm-paper001\"\n",
        );
        let t3 = task(
            root,
            "task-new.toml",
            "[[models]]\npreset = \"pnn-paper003\"\n",
        );
        let (run, other, pnn) = (root.join("run"), root.join("other"), root.join("pnn"));
        for (t, out) in [(&t, &run), (&t2, &other), (&t3, &pnn)] {
            terrabench_ok(&["bench", &s(t), "--out", &s(out)]);
        }
        let board = root.join("board");
        init_board(&board, &t);
        terrabench_ok(&["leaderboard", "submit", &s(&run), "--board", &s(&board)]);
        Fixture {
            root: root.to_path_buf(),
            board,
            other,
            pnn,
        }
    }

    /// A copy of the other run with a second entry whose name is 300 characters long.
    fn long_name_run(&self) -> PathBuf {
        let long = self.root.join("long");
        for (rel, bytes) in snapshot(&self.other) {
            std::fs::create_dir_all(long.join(&rel).parent().unwrap()).unwrap();
            std::fs::write(long.join(rel), bytes).unwrap();
        }
        let rp = long.join("results.json");
        let mut r: Value = serde_json::from_slice(&std::fs::read(&rp).unwrap()).unwrap();
        let mut second = r["entries"][0].clone();
        second["name"] = Value::from("p".repeat(300));
        r["entries"].as_array_mut().unwrap().push(second);
        std::fs::write(&rp, serde_json::to_vec(&r).unwrap()).unwrap();
        long
    }

    /// A copy of the board beside it (the same relative path to the task).
    fn copy(&self, name: &str) -> PathBuf {
        let to = self.root.join(name);
        std::fs::create_dir_all(to.join("predictions")).unwrap();
        for (rel, bytes) in snapshot(&self.board) {
            std::fs::write(to.join(rel), bytes).unwrap();
        }
        to
    }
}

/// The board at `dir` edited by `f` (on its JSON) and re-hashed, as a forger would.
fn forge(dir: &Path, f: impl FnOnce(&mut Value)) {
    let path = dir.join("board.json");
    let mut v = serde_json::to_value(BoardFile::read(&path).unwrap()).unwrap();
    f(&mut v);
    let mut b: BoardFile = serde_json::from_value(v).unwrap();
    b.write(&path).unwrap();
}

/// `verify`, `render` and `submit` of the board at `dir` all fail with `want` in their
/// message, and none prints the board's content hash.
fn refused_everywhere(dir: &Path, run: &Path, want: &str) {
    let hash = BoardFile::read(&dir.join("board.json"))
        .unwrap()
        .compute_hash();
    let d = s(dir);
    for args in [
        vec!["leaderboard", "verify", d.as_str()],
        vec!["leaderboard", "render", d.as_str()],
        vec![
            "leaderboard",
            "submit",
            run.to_str().unwrap(),
            "--board",
            d.as_str(),
        ],
    ] {
        let r = terrabench(&args);
        assert_ne!(r.code, Some(0), "{args:?} accepted a broken board");
        assert!(r.stderr.contains(want), "{args:?}: {}", r.stderr);
        assert!(
            !r.stderr.contains(&hash),
            "{args:?} printed the hash: {}",
            r.stderr
        );
    }
}

#[test]
fn forged_levels_and_broken_boards_are_refused_by_every_command() {
    let tmp = tempfile::tempdir().unwrap();
    let fx = Fixture::new(tmp.path());
    terrabench_ok(&[
        "leaderboard",
        "submit",
        &s(&fx.pnn),
        "--board",
        &s(&fx.board),
    ]);
    // A level hand-set to reproduced, the content hash recomputed.
    let claimed = fx.copy("claimed");
    forge(&claimed, |v| {
        v["entries"][0]["verification"] = serde_json::json!({
            "level": "reproduced", "at": "2026-12-24T00:00:00Z", "by": "forger@host",
            "code_version": "abc", "machine": "any"
        })
    });
    refused_everywhere(&claimed, &fx.other, "claims \"reproduced\"");
    // A figure edited and re-hashed.
    let edited = fx.copy("edited");
    forge(&edited, |v| {
        v["entries"][0]["scores"]["pooled"]["accuracy"] = Value::from(0.999);
    });
    refused_everywhere(
        &edited,
        &fx.other,
        "board.json says pooled.accuracy = 0.999",
    );
    // Two stored prediction files swapped.
    let swapped = fx.copy("swapped");
    let b = BoardFile::read(&swapped.join("board.json")).unwrap();
    let (p, q) = (
        swapped.join(&b.entries[0].predictions),
        swapped.join(&b.entries[1].predictions),
    );
    let (x, y) = (std::fs::read(&p).unwrap(), std::fs::read(&q).unwrap());
    std::fs::write(&p, &y).unwrap();
    std::fs::write(&q, &x).unwrap();
    refused_everywhere(
        &swapped,
        &fx.other,
        "does not match the sha256 board.json records",
    );
    let r = terrabench(&["leaderboard", "verify", &s(&swapped)]);
    for sha in [
        &b.entries[0].predictions_sha256,
        &b.entries[1].predictions_sha256,
    ] {
        assert!(!r.stderr.contains(sha.as_str()), "{}", r.stderr);
    }
    // An unhashed edit: the message does not hand out the hash.
    let text = std::fs::read_to_string(fx.board.join("board.json")).unwrap();
    let bad = fx.copy("bad");
    std::fs::write(
        bad.join("board.json"),
        text.replacen("\"dataset_version\": \"", "\"dataset_version\": \"x", 1),
    )
    .unwrap();
    let r = terrabench(&["leaderboard", "verify", &s(&bad)]);
    assert!(r.stderr.contains("does not match its hash"), "{}", r.stderr);
    assert!(!r.stderr.contains("sha256:"), "{}", r.stderr);
}

#[test]
fn replace_is_all_or_nothing_even_when_killed() {
    let tmp = tempfile::tempdir().unwrap();
    let fx = Fixture::new(tmp.path());
    // The first entry replaces svm-paper001, the second's name is 300 characters.
    // Refused, and not one byte of the board changes.
    let long = fx.long_name_run();
    let before = snapshot(&fx.board);
    let b = s(&fx.board);
    let args = [
        "leaderboard",
        "submit",
        &s(&long),
        "--board",
        &b,
        "--replace",
    ];
    let out = terrabench(&args);
    assert_ne!(out.code, Some(0));
    assert!(out.stderr.contains("(at most 200)"), "{}", out.stderr);
    assert_eq!(
        snapshot(&fx.board),
        before,
        "a refused replace changed the board"
    );

    // A kill at every point of a replace: the board verifies after it (the old one or the
    // new one), and the next replace lands and leaves no stale file.
    let old = BoardFile::read(&fx.board.join("board.json")).unwrap();
    for point in ["board-file-written:1", "board-staged:1", "board-swapped:1"] {
        let copy = fx.copy(&format!("k-{}", point.replace(':', "-")));
        let c = s(&copy);
        let other = s(&fx.other);
        let replace = ["leaderboard", "submit", &other, "--board", &c, "--replace"];
        let killed = Command::new(terrabench_bin())
            .args(replace)
            .env("TERRABENCH_KILL_AT", point)
            .output()
            .unwrap();
        assert!(!killed.status.success(), "{point}: not killed");
        let err = String::from_utf8_lossy(&killed.stderr);
        assert!(err.contains("aborting"), "{point}: {err}");
        let v = terrabench_ok(&["leaderboard", "verify", &c]);
        let now = BoardFile::read(&copy.join("board.json")).unwrap();
        let swapped = point.starts_with("board-swapped");
        assert_eq!(now.entries.len(), 1, "{point}");
        assert_eq!(
            now == old,
            !swapped,
            "{point}: neither the old board nor the new"
        );
        assert!(
            v.contains("note  stale file"),
            "{point}: the kill left a file: {v}"
        );
        terrabench_ok(&replace);
        let v = terrabench_ok(&["leaderboard", "verify", &c]);
        assert!(!v.contains("stale file"), "{point}: {v}");
    }
}

#[test]
fn the_binding_is_the_benchmark_id() {
    let tmp = tempfile::tempdir().unwrap();
    let fx = Fixture::new(tmp.path());
    let t = tmp.path().join("task.toml");
    let text = std::fs::read_to_string(&t).unwrap();
    // A comment changes the text, not the benchmark: the board verifies, says so, and
    // `rescore` records the new text.
    std::fs::write(&t, format!("# a comment\n{text}")).unwrap();
    let v = terrabench_ok(&["leaderboard", "verify", &s(&fx.board)]);
    assert!(v.contains("task file's text changed"), "{v}");
    terrabench_ok(&["leaderboard", "rescore", &s(&fx.board)]);
    let b = BoardFile::read(&fx.board.join("board.json")).unwrap();
    assert_eq!(b.history.last().unwrap().action, "rebind");
    let v = terrabench_ok(&["leaderboard", "verify", &s(&fx.board)]);
    assert!(!v.contains("text changed"), "{v}");
    // Another stride is another benchmark: every command refuses.
    std::fs::write(&t, text.replace("stride_s = 0.5", "stride_s = 0.25")).unwrap();
    for args in [
        vec!["leaderboard", "verify"],
        vec!["leaderboard", "render"],
        vec!["leaderboard", "reproduce"],
    ] {
        let r = terrabench(&[args[0], args[1], &s(&fx.board)]);
        assert_ne!(r.code, Some(0), "{args:?}");
        assert!(
            r.stderr.contains("the board is for benchmark"),
            "{}",
            r.stderr
        );
    }
    let r = terrabench(&[
        "leaderboard",
        "submit",
        &s(&fx.other),
        "--board",
        &s(&fx.board),
    ]);
    assert!(
        r.stderr.contains("the board is for benchmark"),
        "{}",
        r.stderr
    );
}
