//! Resumable runs: a run killed after some units (the kill point `unit-written` of
//! `terrabench::test_hooks` aborts it as a crash would) and resumed with `bench --resume`
//! gives the results and prediction files of an uninterrupted run; a unit file edited in
//! between is run again, not trusted; a finished run resumed reruns nothing.

use std::path::{Path, PathBuf};

use terrabench::test_hooks::{KillPoint, KILL_AT};
use terrabench_e2e::path_str as s;
use terrabench_e2e::SVM_AND_QUICK_CNN as MODELS;
use terrabench_e2e::{run_outcome, terrabench_bin, terrabench_ok, tiny_task};

/// `bench TASK --out OUT` killed after its `after`-th unit file: must not succeed.
fn killed_run(task: &Path, out: &Path, after: usize) {
    let status = std::process::Command::new(terrabench_bin())
        .args(["bench", &s(task), "--out", &s(out)])
        .env(KILL_AT, KillPoint::UnitWritten.at(after))
        .stderr(std::process::Stdio::null())
        .status()
        .unwrap();
    assert!(
        !status.success(),
        "the run was to be killed: is the binary built without the `test-hooks` feature?"
    );
    assert!(!out.exists(), "a killed run publishes nothing");
}

/// The staging folder a killed run left for `out`.
fn stale_stage(out: &Path) -> PathBuf {
    let name = out.file_name().unwrap().to_string_lossy().to_string();
    std::fs::read_dir(out.parent().unwrap())
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| {
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with(&format!(".{name}.tmp-"))
        })
        .expect("a staging folder left behind")
}

fn resume(task: &Path, out: &Path) -> String {
    let r = terrabench_e2e::terrabench(&["bench", &s(task), "--out", &s(out), "--resume"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    r.stderr
}

#[test]
fn killed_runs_resume_to_the_uninterrupted_results() {
    let tmp = tempfile::tempdir().unwrap();
    let task = tiny_task(tmp.path(), MODELS);
    let whole = tmp.path().join("whole");
    terrabench_ok(&["bench", &s(&task), "--out", &s(&whole)]);
    let expected = run_outcome(&whole);

    // Killed after 3 of 4 units (svm's two folds, then cnn's fold 0), then resumed.
    let run = tmp.path().join("run");
    killed_run(&task, &run, 3);
    let units = stale_stage(&run).join("units");
    assert!(units.join("cnn-paper001/fold-0.json.sha256").is_file());
    let log = resume(&task, &run);
    assert!(
        log.contains("3 of 4 units done and verified, 1 to run"),
        "{log}"
    );
    assert_eq!(run_outcome(&run), expected);

    // A unit file edited after the kill is run again.
    let again = tmp.path().join("again");
    killed_run(&task, &again, 3);
    let unit = stale_stage(&again).join("units/svm-paper001/fold-0.json");
    let text = std::fs::read_to_string(&unit).unwrap();
    std::fs::write(&unit, text.replacen("\"fit_s\": ", "\"fit_s\": 1", 1)).unwrap();
    let log = resume(&task, &again);
    assert!(
        log.contains("2 of 4 units done and verified, 2 to run"),
        "{log}"
    );
    assert_eq!(run_outcome(&again), expected);

    // A finished run resumed: nothing to run, same results.
    let log = resume(&task, &whole);
    assert!(
        log.contains("4 of 4 units done and verified, 0 to run"),
        "{log}"
    );
    assert_eq!(run_outcome(&whole), expected);
}

/// The recipe is part of a unit: a task whose `max_epochs` changed after a finished run
/// reruns that entry's units on `--resume` (saying so), keeps the others, and ends equal
/// to a fresh run of the edited task.
#[test]
fn resume_reruns_units_fitted_with_another_recipe() {
    let tmp = tempfile::tempdir().unwrap();
    let one_epoch = MODELS.replace("max_epochs = 2", "max_epochs = 1");
    let task = tiny_task(tmp.path(), &one_epoch);
    let run = tmp.path().join("run");
    terrabench_ok(&["bench", &s(&task), "--out", &s(&run)]);

    let text = std::fs::read_to_string(&task).unwrap();
    std::fs::write(&task, text.replace("max_epochs = 1", "max_epochs = 2")).unwrap();
    let fresh = tmp.path().join("fresh");
    terrabench_ok(&["bench", &s(&task), "--out", &s(&fresh)]);

    let log = resume(&task, &run);
    assert!(
        log.contains("2 of 4 units done and verified, 2 to run"),
        "{log}"
    );
    assert!(
        log.contains("unit cnn-paper001/fold-0: recipe changed: fitted with max_epochs 1"),
        "{log}"
    );
    assert!(log.contains("the task has max_epochs 2"), "{log}");
    assert_eq!(run_outcome(&run), run_outcome(&fresh));
}
