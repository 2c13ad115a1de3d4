//! The Python package (`python/`, built by `.ci/run` with `pip install ./python`): its
//! pytest suite (`python/tests`) run against this build's `terrabench` binary on a tiny
//! synthetic task and a leaking copy of its split, so the one test command covers it.
//! The suite checks that folds equal `export` bit for bit (raw and moments), that
//! `Results.save` writes `score`'s figures, and that leaks and bad predictions are refused
//! with the CLI's messages.

use std::process::Command;

use terrabench_e2e::path_str as s;
use terrabench_e2e::{
    leaking_split, python, python_has, repo_root, terrabench_bin, tiny_task, write_task, SVM_ONLY,
};

#[test]
fn the_python_package_passes_its_pytest_suite() {
    if !python_has(&["terrabench", "pytest", "pyarrow", "pandas"]) {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let task = tiny_task(tmp.path(), SVM_ONLY);
    let leaky_dir = tmp.path().join("leaky");
    std::fs::create_dir(&leaky_dir).unwrap();
    leaking_split(
        &tmp.path().join("split.json"),
        &leaky_dir.join("split.json"),
    );
    let leaky = write_task(&leaky_dir, "../ds", "split.json", "", SVM_ONLY);
    let out = Command::new(python())
        .args([
            "-m",
            "pytest",
            "-q",
            "-p",
            "no:cacheprovider",
            "python/tests",
        ])
        .current_dir(repo_root())
        .env("TERRABENCH_BIN", terrabench_bin())
        .env("TERRABENCH_PYTEST_TASK", &task)
        .env("TERRABENCH_PYTEST_LEAKY_TASK", &leaky)
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .output()
        .expect("python3 -m pytest starts");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "pytest failed (task {}):\n{stdout}\n{}",
        s(&task),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains(" passed") && !stdout.contains("skipped"),
        "{stdout}"
    );
}
