//! The README's quick start runs as written, in order, on a fresh checkout: the command
//! block marked `<!-- readme-test: quick-start -->` is executed line by line in a copy of
//! the repository layout (task files and split files copied, `tests/python` linked), with
//! `terrabench` the binary of this build, an empty cache (`TERRABENCH_HOME`) and the
//! loopback test mirror as `TERRABENCH_MIRROR`, so its first command, `fetch`, downloads.

use std::path::{Path, PathBuf};
use std::process::Command;

use terrabench_e2e::{python, python_has, repo_root, terrabench_bin, test_env, vulpi_source};

/// The commands of the README block that follows `marker`, comments removed.
fn readme_block(marker: &str) -> Vec<String> {
    let readme = std::fs::read_to_string(repo_root().join("README.md")).unwrap();
    let start = readme
        .find(marker)
        .unwrap_or_else(|| panic!("README.md has no {marker}"));
    let rest = &readme[start..];
    let open = rest.find("```sh\n").expect("a sh block after the marker") + 6;
    let close = rest[open..].find("```").expect("the block ends");
    rest[open..open + close]
        .lines()
        .map(|l| match l.find(" #") {
            Some(i) => l[..i].trim().to_string(),
            None => l.trim().to_string(),
        })
        .filter(|l| !l.is_empty())
        .collect()
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.path().is_dir() {
            copy_dir(&e.path(), &target);
        } else {
            std::fs::copy(e.path(), target).unwrap();
        }
    }
}

/// `root/repo` laid out like a checkout.
fn fresh_layout(root: &Path) -> PathBuf {
    let repo = root.join("repo");
    copy_dir(
        &repo_root().join("benchmarks").join("tasks"),
        &repo.join("benchmarks").join("tasks"),
    );
    std::fs::create_dir_all(repo.join("tests")).unwrap();
    std::os::unix::fs::symlink(
        repo_root().join("tests").join("python"),
        repo.join("tests").join("python"),
    )
    .unwrap();
    repo
}

#[test]
fn readme_quick_start_runs_as_written() {
    if vulpi_source().is_none() || !python_has(&["numpy", "pyarrow", "sklearn"]) {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let repo = fresh_layout(tmp.path());
    let home = tmp.path().join("home");
    let commands = readme_block("<!-- readme-test: quick-start -->");
    assert!(commands.len() >= 8, "{commands:?}");
    assert!(
        commands[0].starts_with("terrabench fetch vulpi"),
        "the quick start begins with the fetch: {commands:?}"
    );
    for line in &commands {
        let words: Vec<&str> = line.split_whitespace().collect();
        let program = match words[0] {
            "terrabench" => terrabench_bin(),
            "python3" => PathBuf::from(python()),
            other => panic!("README quick start runs {other}: only terrabench and python3"),
        };
        let out = Command::new(program)
            .args(&words[1..])
            .current_dir(&repo)
            .envs(test_env())
            .env("TERRABENCH_HOME", &home)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "README line failed: {line}\n{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    }
    // The split it makes is the committed one, and the board holds the external entry.
    assert_eq!(
        std::fs::read(repo.join("out/vulpi-partition.json")).unwrap(),
        std::fs::read(repo_root().join("benchmarks/tasks/splits/vulpi-partition.json")).unwrap()
    );
    let board =
        std::fs::read_to_string(repo.join("out/boards/vulpi-partition/board.json")).unwrap();
    assert!(board.contains("\"name\": \"rf\""), "{board}");
}
