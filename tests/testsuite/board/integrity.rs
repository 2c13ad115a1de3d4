//! Board integrity through the CLI: concurrent submissions to one board all land (they
//! queue on the board's lock) and `board.json` never goes missing; a hand edit of any
//! figure is caught by `render` and `verify`; a board that was not initialised refuses a
//! submission.

use std::path::Path;
use std::process::{Command, Stdio};

use serde_json::Value;
use terrabench_e2e::path_str as s;
use terrabench_e2e::{
    init_board, terrabench, terrabench_bin, terrabench_ok, tiny_partition, write_task, SVM_ONLY,
};

/// A copy of `run` whose one entry is called `name`.
fn renamed_run(run: &Path, to: &Path, name: &str) {
    std::fs::create_dir_all(to.join("predictions")).unwrap();
    for f in ["run.json", "predictions/svm-paper001.parquet"] {
        std::fs::copy(run.join(f), to.join(f)).unwrap();
    }
    let mut r: Value =
        serde_json::from_slice(&std::fs::read(run.join("results.json")).unwrap()).unwrap();
    r["entries"][0]["name"] = Value::from(name);
    std::fs::write(to.join("results.json"), serde_json::to_vec(&r).unwrap()).unwrap();
}

#[test]
fn concurrent_submissions_all_land_and_hand_edits_are_caught() {
    let tmp = tempfile::tempdir().unwrap();
    tiny_partition(tmp.path(), "0.2");
    let task = write_task(tmp.path(), "ds", "split.json", "", SVM_ONLY);
    let run = tmp.path().join("run");
    terrabench_ok(&["bench", &s(&task), "--out", &s(&run)]);
    let board = tmp.path().join("board");
    // Not initialised: refused, with the command that creates it.
    let r = terrabench(&["leaderboard", "submit", &s(&run), "--board", &s(&board)]);
    assert!(r.stderr.contains("leaderboard init"), "{}", r.stderr);
    init_board(&board, &task);

    let runs: Vec<_> = (1..=8)
        .map(|i| {
            let dir = tmp.path().join(format!("run{i}"));
            renamed_run(&run, &dir, &format!("svm-{i}"));
            dir
        })
        .collect();
    let children: Vec<_> = runs
        .iter()
        .map(|dir| {
            Command::new(terrabench_bin())
                .args(["leaderboard", "submit", &s(dir), "--board", &s(&board)])
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    let json = board.join("board.json");
    let mut polls = 0;
    for c in children {
        let o = c.wait_with_output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(json.is_file(), "board.json went missing");
        polls += 1;
    }
    assert_eq!(polls, 8);
    let b: Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    assert_eq!(
        b["entries"].as_array().unwrap().len(),
        8,
        "every submission kept"
    );
    terrabench_ok(&["leaderboard", "verify", &s(&board)]);

    // A hand edit of a figure: render and verify refuse the board.
    let text = std::fs::read_to_string(&json).unwrap();
    let edited = text.replacen("\"accuracy\": 0.", "\"accuracy\": 0.999", 1);
    assert_ne!(edited, text);
    std::fs::write(&json, edited).unwrap();
    let dir = s(&board);
    for args in [
        ["leaderboard", "render", dir.as_str()],
        ["leaderboard", "verify", dir.as_str()],
    ] {
        let r = terrabench(&args);
        assert_ne!(r.code, Some(0), "{args:?} accepted an edited board");
        assert!(r.stderr.contains("does not match its hash"), "{}", r.stderr);
    }
}
