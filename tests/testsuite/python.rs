//! The Python package (`python/`, built by `.ci/run` with `pip install ./python`): its
//! pytest suite (`python/tests`) run against this build's `terrabench` binary on a tiny
//! synthetic task and a leaking copy of its split, so the one test command covers it.
//! The suite checks that folds equal `export` bit for bit (raw and moments), that
//! `Results.save` writes `score`'s figures, that leaks and bad predictions are refused
//! with the CLI's messages, and (with the test mirror) that `terrabench.fetch` gives the
//! CLI fetch's dataset over two loopback servers, one of which flips a byte of a file.

use std::process::Command;

use terrabench_e2e::http::{Fault, Server};
use terrabench_e2e::path_str as s;
use terrabench_e2e::{
    leaking_split, mirror_path, python, python_has, repo_root, terrabench_bin, tiny_task,
    write_task, SVM_ONLY,
};

/// The file the faulty server corrupts (one flipped byte: its size is right, its
/// sha256 is not).
const VICTIM: &str = "data/vulpi/CONCRETE/imu_1.csv";

/// `TERRABENCH_PYTEST_MIRROR`, `..._BAD_MIRROR` and `..._BAD_FILE` for the fetch tests:
/// a clean and a faulty server over BorealTC's tree in the test mirror; none without
/// a mirror (the fetch tests then skip).
fn mirror_env() -> Vec<(&'static str, String)> {
    let Some(root) = mirror_path("norlab-ulaval/BorealTC") else {
        return Vec::new();
    };
    let (good, bad) = (Server::start(&root), Server::start(&root));
    bad.fault(VICTIM, Fault::FlipByte);
    vec![
        ("TERRABENCH_PYTEST_MIRROR", good.url),
        ("TERRABENCH_PYTEST_BAD_MIRROR", bad.url),
        ("TERRABENCH_PYTEST_BAD_FILE", VICTIM.to_string()),
    ]
}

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
    let mirror = mirror_env();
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
        .envs(mirror.iter().map(|(k, v)| (k, v)))
        .output()
        .expect("python3 -m pytest starts");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "pytest failed (task {}):\n{stdout}\n{}",
        s(&task),
        String::from_utf8_lossy(&out.stderr)
    );
    // Only the fetch tests may skip, and only without a test mirror (under CI its
    // absence fails above).
    assert!(
        stdout.contains(" passed") && (mirror.is_empty() || !stdout.contains("skipped")),
        "{stdout}"
    );
}
