//! Verification levels: an entry made by a built-in preset is re-run from its recipe by
//! `leaderboard reproduce --sign KEY` and marked reproduced when the new prediction file
//! is byte-identical; a recipe that does not match the predictions (a changed seed, another
//! preset) is marked not reproduced, naming the first differing window. Every attempt is
//! kept; an unsigned one changes no level; the `minisign` tool checks the signatures; a
//! signature by a key that is not listed is refused.

use std::path::Path;
use std::process::Command;

use serde_json::Value;
use terrabench_e2e::path_str as s;
use terrabench_e2e::{init_board, terrabench, terrabench_ok, tiny_partition, write_task};
use terrabench_leaderboards::board::{attempt_message, BoardFile};

const MODELS: &str =
    "[[models]]\npreset = \"svm-paper001\"\n\n[[models]]\npreset = \"cnn\"\nmax_epochs = 2\n";

fn board_json(board: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(board.join("board.json")).unwrap()).unwrap()
}

/// Entry `name` of the board JSON `board`.
fn entry<'a>(board: &'a Value, name: &str) -> &'a Value {
    board["entries"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["name"] == name)
        .unwrap_or_else(|| panic!("no entry {name}"))
}

fn level<'a>(board: &'a Value, name: &str) -> &'a Value {
    &entry(board, name)["verification"]
}

#[test]
fn honest_entries_reproduce_and_forged_recipes_do_not() {
    let tmp = tempfile::tempdir().unwrap();
    tiny_partition(tmp.path(), "0.2");
    let task = write_task(
        tmp.path(),
        "ds",
        "split.json",
        "balancing = \"none\"\n",
        MODELS,
    );
    let run = tmp.path().join("run");
    terrabench_ok(&["bench", &s(&task), "--out", &s(&run)]);

    let secret = tmp.path().join("secret");
    let key = maintainer_key(tmp.path(), &secret);

    // Honest: both entries reproduce byte for byte; the re-measured latency is recorded.
    let board = tmp.path().join("board");
    init_board(&board, &task);
    terrabench_ok(&["leaderboard", "submit", &s(&run), "--board", &s(&board)]);
    let b = board_json(&board);
    assert_eq!(level(&b, "cnn")["level"], "rescored");
    let out = terrabench_ok(&["leaderboard", "reproduce", &s(&board), "--sign", &key]);
    assert!(
        out.contains("reproduced: svm-paper001 (byte-identical"),
        "{out}"
    );
    assert!(out.contains("reproduced: cnn (byte-identical"), "{out}");
    let b = board_json(&board);
    for entry in ["svm-paper001", "cnn"] {
        let v = level(&b, entry);
        assert_eq!(v["level"], "reproduced", "{v}");
        assert!(v["latency"]["total_p50_ms"].as_f64().unwrap() > 0.0, "{v}");
        assert!(v["by"].as_str().unwrap().contains('@'), "{v}");
        assert!(v["signature"]["minisig"].is_string(), "{v}");
    }
    terrabench_ok(&["leaderboard", "verify", &s(&board)]);
    let readme = std::fs::read_to_string(board.join("README.md")).unwrap();
    assert!(readme.contains("reproduced"), "{readme}");
    minisign_checks(&board, tmp.path(), "cnn");
    // An unsigned attempt is kept beside the signed one and changes no level.
    terrabench_ok(&["leaderboard", "reproduce", &s(&board), "--entry", "cnn"]);
    let b = board_json(&board);
    let cnn = entry(&b, "cnn");
    assert_eq!(cnn["attempts"].as_array().unwrap().len(), 2, "{cnn}");
    assert_eq!(cnn["verification"]["level"], "reproduced");
    terrabench_ok(&["leaderboard", "verify", &s(&board)]);
    forged_signature_is_refused(&board, &secret);
    forged_recipes_do_not_reproduce(tmp.path(), &run, &task, &key);
}

/// A run whose recipes claim another seed for cnn and another preset for the SVM entry:
/// signed attempts mark both not reproduced, naming the first differing window.
fn forged_recipes_do_not_reproduce(dir: &Path, run: &Path, task: &Path, key: &str) {
    let results = run.join("results.json");
    let mut r: Value = serde_json::from_slice(&std::fs::read(&results).unwrap()).unwrap();
    for e in r["entries"].as_array_mut().unwrap() {
        match e["name"].as_str().unwrap() {
            "cnn" => e["recipe"]["seed"] = Value::from(5),
            _ => e["recipe"]["preset"] = Value::from("pnn-paper003"),
        }
    }
    std::fs::write(&results, serde_json::to_vec_pretty(&r).unwrap()).unwrap();
    let forged = dir.join("forged");
    init_board(&forged, task);
    terrabench_ok(&["leaderboard", "submit", &s(run), "--board", &s(&forged)]);
    let out = terrabench_ok(&["leaderboard", "reproduce", &s(&forged), "--sign", key]);
    assert!(
        out.contains("not reproduced: cnn (signed): window "),
        "{out}"
    );
    assert!(
        out.contains("not reproduced: svm-paper001 (signed): window "),
        "{out}"
    );
    let b = board_json(&forged);
    let v = level(&b, "svm-paper001");
    assert_eq!(v["level"], "not-reproduced", "{v}");
    let diff = v["first_difference"].as_str().unwrap();
    assert!(
        diff.contains("fold ") && diff.contains("in the other"),
        "{diff}"
    );
    assert!(
        diff.contains("the preset's configuration differs"),
        "{diff}"
    );
    // A not-reproduced entry keeps its (re-scored) figures.
    assert!(b["entries"][0]["scores"]["pooled"]["accuracy"].is_number());
}

/// `minisign -V` checks the signature of `entry`'s first attempt on `board` over the
/// message rebuilt from the board (skipped, with a note, where minisign is not installed:
/// `.ci/run` installs it).
fn minisign_checks(board: &Path, dir: &Path, entry: &str) {
    if Command::new("minisign").arg("-v").output().is_err() {
        eprintln!("minisign not installed: its check of the signature skipped");
        return;
    }
    let b = BoardFile::read(&board.join("board.json")).unwrap();
    let e = b.entries.iter().find(|e| e.name == entry).unwrap();
    let attempt = &e.attempts[0];
    let msg = dir.join("attempt.txt");
    std::fs::write(&msg, attempt_message(&b.benchmark.id, e, attempt)).unwrap();
    let sig = &attempt.record().signature.as_ref().unwrap().minisig;
    std::fs::write(dir.join("attempt.txt.minisig"), sig).unwrap();
    let check = || {
        Command::new("minisign")
            .args(["-V", "-p", &s(&dir.join("keys/m.pub")), "-m", &s(&msg)])
            .output()
            .unwrap()
    };
    let out = check();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // One byte of the record changed: minisign refuses it too.
    let mut text = std::fs::read(&msg).unwrap();
    text[0] ^= 1;
    std::fs::write(&msg, text).unwrap();
    assert!(!check().status.success());
}

/// The signatures of the board's first entry re-made with a key that is not listed (the
/// content hash recomputed): `verify` refuses the board, naming the key.
fn forged_signature_is_refused(board: &Path, secret: &Path) {
    terrabench_ok(&[
        "leaderboard",
        "keygen",
        "--out",
        &s(secret),
        "--name",
        "mallory",
    ]);
    let path = board.join("board.json");
    let mut b = BoardFile::read(&path).unwrap();
    let id = b.benchmark.id.clone();
    let e = b.entries[0].clone();
    let forged = e
        .attempts
        .iter()
        .map(|a| {
            let msg = attempt_message(&id, &e, a);
            terrabench_leaderboards::signing::sign(&secret.join("mallory.key"), &msg, "x").unwrap()
        })
        .collect::<Vec<_>>();
    for (a, sig) in b.entries[0].attempts.iter_mut().zip(forged) {
        a.record_mut().signature = Some(sig);
    }
    let level = b.entries[0].attempts[0].level();
    b.entries[0].verification = level;
    b.write(&path).unwrap();
    let r = terrabench(&["leaderboard", "verify", &s(board)]);
    assert_ne!(r.code, Some(0));
    assert!(r.stderr.contains("which is not listed"), "{}", r.stderr);
}

/// A maintainer's key pair made in `secret`, its public key listed in `dir/keys` (beside
/// the boards of `dir`); returns the secret key's path. A second keygen of the name fails.
fn maintainer_key(dir: &Path, secret: &Path) -> String {
    terrabench_ok(&["leaderboard", "keygen", "--out", &s(secret), "--name", "m"]);
    std::fs::create_dir_all(dir.join("keys")).unwrap();
    std::fs::copy(secret.join("m.pub"), dir.join("keys/m.pub")).unwrap();
    let r = terrabench(&["leaderboard", "keygen", "--out", &s(secret), "--name", "m"]);
    assert_ne!(r.code, Some(0), "a key pair was overwritten");
    s(&secret.join("m.key"))
}
