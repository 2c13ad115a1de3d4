//! Outputs never destroy anything (`terrabench_core::output`): each case a user could
//! hit by pointing `--out` at the wrong place is refused, `--force` or not, with nothing of
//! theirs lost and no staging copy left behind; concurrent writers to one output fail at
//! once instead of silently losing a result; a killed writer's leftovers are cleaned by
//! the next run.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use terrabench_core::hash::sha256_hex;
use terrabench_core::output::TargetLock;
use terrabench_e2e::path_str as s;
use terrabench_e2e::{
    flag_bench, init_board, partition_split, strs, terrabench, terrabench_bin, terrabench_ok,
    tiny_partition, write_task, SVM_ONLY,
};

/// Every file under `dir` with its sha256, sorted: what must not change.
fn snapshot(dir: &Path) -> Vec<(PathBuf, String)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let digest = sha256_hex(&fs::read(&p).unwrap());
                out.push((p.strip_prefix(dir).unwrap().to_path_buf(), digest));
            }
        }
    }
    out.sort();
    out
}

/// Hidden leftovers (`.NAME.tmp-*` staging copies, `.NAME.lock`) in `dir`.
fn leftovers(dir: &Path) -> Vec<String> {
    fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-") || n.ends_with(".lock"))
        .collect()
}

/// Asserts `dir` holds no [`leftovers`].
fn assert_no_leftovers(dir: &Path) {
    let left = leftovers(dir);
    assert!(left.is_empty(), "{left:?}");
}

/// Runs `args`, expects a one-line failure containing `expect`.
fn refused(args: &[&str], expect: &str) {
    let r = terrabench(args);
    assert_ne!(r.code, Some(0), "{args:?} should be refused");
    let err = r.stderr.trim_end();
    assert_eq!(err.lines().count(), 1, "not one line: {err}");
    assert!(err.contains(expect), "{args:?}: {err:?} lacks {expect:?}");
}

/// The tiny synthetic dataset, its bags and a partition split in `dir`.
fn tiny(dir: &Path) -> (PathBuf, PathBuf, PathBuf) {
    let (ds, split) = tiny_partition(dir, "0.2");
    (dir.join("bags"), ds, split)
}

/// The tiny synthetic data in `dir` ([`tiny`]) and a task of `svm-paper001` on it
/// (`dir/task.toml`): the dataset and the task.
fn svm_task(dir: &Path) -> (PathBuf, PathBuf) {
    let (_, ds, split) = tiny(dir);
    let task = write_task(dir, &s(&ds), &s(&split), "", SVM_ONLY);
    (ds, task)
}

fn convert_args<'a>(bags: &'a str, labels: &'a str, out: &'a str) -> Vec<&'a str> {
    vec![
        "convert", bags, "--format", "mcap", "--labels", labels, "--out", out, "--force",
    ]
}

#[test]
fn no_output_may_replace_contain_or_sit_inside_an_input() {
    let tmp = tempfile::tempdir().unwrap();
    let (bags, ds, split) = tiny(tmp.path());
    let labels = s(&bags.join("labels.csv"));
    let before = (snapshot(&bags), snapshot(&ds), fs::read(&split).unwrap());

    // convert SRC --out SRC --force: the source recordings stay.
    refused(
        &convert_args(&s(&bags), &labels, &s(&bags)),
        "the output is the input",
    );
    // --out containing the source (its parent folder).
    refused(
        &convert_args(&s(&bags), &labels, &s(tmp.path())),
        "the output contains the input",
    );
    // bench DS --out DS --force: the dataset stays.
    let bench = |out: &str| flag_bench(&ds, &split, "svm-paper001", &["--out", out, "--force"]);
    refused(&strs(&bench(&s(&ds))), "the output is the input");
    // split DS --out DS/dataset.json --force: the manifest stays.
    refused(
        &[
            "split",
            &s(&ds),
            "--out",
            &s(&ds.join("dataset.json")),
            "--force",
        ],
        "the output is inside the input",
    );
    // The split file itself as a run directory.
    refused(&strs(&bench(&s(&split))), "the output is the input");
    assert_eq!(
        before,
        (snapshot(&bags), snapshot(&ds), fs::read(&split).unwrap())
    );
    assert_no_leftovers(tmp.path());
}

#[test]
fn force_replaces_only_an_output_of_the_same_kind() {
    let tmp = tempfile::tempdir().unwrap();
    let (bags, ds, split) = tiny(tmp.path());
    let labels = s(&bags.join("labels.csv"));
    // An unrelated, non-empty folder is never deleted.
    let photos = tmp.path().join("photos");
    fs::create_dir(&photos).unwrap();
    fs::write(photos.join("holiday.jpg"), b"not a dataset").unwrap();
    refused(
        &convert_args(&s(&bags), &labels, &s(&photos)),
        "refusing to replace it: it is not a dataset (no dataset.json in it)",
    );
    assert!(photos.join("holiday.jpg").exists());
    // A dataset is not a run directory, nor a split file, nor a board.
    let other_ds = tmp.path().join("ds2");
    terrabench_ok(&convert_args(&s(&bags), &labels, &s(&other_ds)));
    let kept = snapshot(&other_ds);
    refused(
        &strs(&flag_bench(
            &ds,
            &split,
            "svm-paper001",
            &["--out", &s(&other_ds), "--force"],
        )),
        "it is not a run directory (no run.json in it)",
    );
    refused(
        &["split", &s(&ds), "--out", &s(&other_ds), "--force"],
        "it is a folder, not a file",
    );
    let notes = tmp.path().join("notes.json");
    fs::write(&notes, b"{\"mine\": true}").unwrap();
    refused(
        &["split", &s(&ds), "--out", &s(&notes), "--force"],
        "it is not a split file",
    );
    assert_eq!(fs::read(&notes).unwrap(), b"{\"mine\": true}");
    assert_eq!(kept, snapshot(&other_ds));
    // The same kind is replaced with --force (and refused without it).
    refused(
        &["split", &s(&ds), "--out", &s(&split)],
        "output already exists (pass --force to replace it)",
    );
    partition_split(&ds, &split, &["--force"]);
    terrabench_ok(&convert_args(&s(&bags), &labels, &s(&other_ds)));
    assert_no_leftovers(tmp.path());
}

#[test]
fn names_that_become_paths_cannot_leave_their_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let (_, task) = svm_task(tmp.path());
    let preds = tmp.path().join("p.csv");
    fs::write(&preds, "window_id,fold,predicted\n").unwrap();
    let run = tmp.path().join("run");
    refused(
        &[
            "score",
            &s(&task),
            "--predictions",
            &s(&preds),
            "--out",
            &s(&run),
            "--name",
            "../../../x",
        ],
        "\"../../../x\" cannot be a file name",
    );
    assert!(!run.exists());
    assert!(!tmp.path().join("x.csv").exists());
    // An entry name in a task file likewise.
    fs::write(
        &task,
        fs::read_to_string(&task).unwrap() + "name = \"../escape\"\n",
    )
    .unwrap();
    refused(
        &["bench", &s(&task), "--out", &s(&run)],
        "entry name \"../escape\" cannot be a file name",
    );
}

#[test]
fn a_second_writer_fails_at_once_and_nothing_is_lost() {
    let tmp = tempfile::tempdir().unwrap();
    let (bags, _, _) = tiny(tmp.path());
    let labels = s(&bags.join("labels.csv"));
    let out = tmp.path().join("shared-out");
    // Another process (this test) holds the lock of the output: convert fails at once.
    {
        let _held = TargetLock::try_acquire(&out).unwrap();
        let t = Instant::now();
        refused(
            &convert_args(&s(&bags), &labels, &s(&out)),
            "another terrabench process is writing it",
        );
        assert!(t.elapsed() < Duration::from_secs(5), "did not fail at once");
        assert!(!out.exists());
    }
    // Four converts at once: each either publishes a complete dataset or is refused with
    // a message; the dataset left is a valid one and nothing is half-written.
    let children: Vec<_> = (0..4)
        .map(|_| {
            Command::new(terrabench_bin())
                .args(convert_args(&s(&bags), &labels, &s(&out)))
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    let mut ok = 0;
    for c in children {
        let o = c.wait_with_output().unwrap();
        if o.status.success() {
            ok += 1;
        } else {
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(
                err.contains("another terrabench process is writing it"),
                "unexpected failure: {err}"
            );
        }
    }
    assert!(ok >= 1, "no convert succeeded");
    terrabench_ok(&["inspect", &s(&out)]);
    assert_no_leftovers(tmp.path());
}

#[test]
fn a_killed_run_leaves_nothing_in_place_and_the_next_run_cleans_up() {
    let tmp = tempfile::tempdir().unwrap();
    let (_, ds, split) = tiny(tmp.path());
    let run = tmp.path().join("run");
    let args = |epochs: &str| {
        flag_bench(
            &ds,
            &split,
            "cnn",
            &["--max-epochs", epochs, "--out", &s(&run)],
        )
    };
    let mut child = Command::new(terrabench_bin())
        .args(args("500"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Kill it (SIGKILL: no cleanup code runs) while it is writing its staging folder: as
    // soon as the first fold's unit is there, with the other fold still to fit. (A fixed
    // delay after the folder appears is a race: on a fast CPU the whole run takes 0.25 s.)
    let t = Instant::now();
    let first_unit = || {
        fs::read_dir(tmp.path()).unwrap().any(|e| {
            let e = e.unwrap();
            e.file_name().to_string_lossy().starts_with(".run.tmp-")
                && e.path().join("units/cnn/fold-0.json").is_file()
        })
    };
    while !first_unit() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before its first unit was seen"
        );
        assert!(
            t.elapsed() < Duration::from_secs(60),
            "no staging folder with a unit appeared"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!run.exists(), "a killed run published nothing");
    assert!(
        !leftovers(tmp.path()).is_empty(),
        "the kill left its staging folder"
    );
    // The next run to the same --out removes it and succeeds.
    terrabench_ok(&strs(&args("1")));
    assert!(run.join("results.json").is_file());
    assert_no_leftovers(tmp.path());
}

#[test]
fn merge_and_boards_refuse_to_write_over_their_inputs() {
    let tmp = tempfile::tempdir().unwrap();
    let (ds, task) = svm_task(tmp.path());
    let run = tmp.path().join("run");
    terrabench_ok(&["bench", &s(&task), "--out", &s(&run)]);
    let before = snapshot(&run);
    refused(
        &["merge", &s(&run), "--out", &s(&run), "--force"],
        "the output is the input",
    );
    refused(
        &[
            "leaderboard",
            "init",
            &s(&ds),
            "--task",
            &s(&task),
            "--force",
        ],
        "the output is the input",
    );
    let bags = tmp.path().join("bags");
    refused(
        &["leaderboard", "submit", &s(&run), "--board", &s(&bags)],
        "not a leaderboard (no board.json)",
    );
    assert_eq!(before, snapshot(&run));
    // A new board is created whole by init; a submission updates it in place and says so;
    // the same entry again needs --replace.
    let board = tmp.path().join("board");
    init_board(&board, &task);
    let first = terrabench_ok(&["leaderboard", "submit", &s(&run), "--board", &s(&board)]);
    assert!(first.contains("updated in place"), "{first}");
    refused(
        &["leaderboard", "submit", &s(&run), "--board", &s(&board)],
        "is already on the board; pass --replace",
    );
    let again = terrabench_ok(&[
        "leaderboard",
        "submit",
        &s(&run),
        "--board",
        &s(&board),
        "--replace",
    ]);
    assert!(
        again.contains("replaced (re-scored): svm-paper001"),
        "{again}"
    );
    assert_no_leftovers(tmp.path());
}
