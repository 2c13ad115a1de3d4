//! Records the code version (git commit, `-dirty` when the work tree had changes) for the
//! provenance of results: `TERRABENCH_CODE_VERSION`, `unknown` outside a git checkout.

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    let version = match git(&["rev-parse", "HEAD"]) {
        Some(commit) => {
            let dirty = git(&["status", "--porcelain", "--untracked-files=no"])
                .is_some_and(|s| !s.is_empty());
            if dirty {
                format!("{commit}-dirty")
            } else {
                commit
            }
        }
        None => "unknown".into(),
    };
    println!("cargo:rustc-env=TERRABENCH_CODE_VERSION={version}");
    for path in version_inputs() {
        println!("cargo:rerun-if-changed={}", path.display());
    }
    println!("cargo:rerun-if-changed=build.rs");
}

/// The git files whose change means a new code version: this work tree's `HEAD` and
/// `index` (in a linked work tree they are under `.git/worktrees/NAME`, and `.git` is a
/// file), the branch `HEAD` points to and `packed-refs` (in the common git folder).
fn version_inputs() -> Vec<std::path::PathBuf> {
    let (Some(dir), Some(common)) = (
        git(&["rev-parse", "--absolute-git-dir"]),
        git(&["rev-parse", "--path-format=absolute", "--git-common-dir"]),
    ) else {
        return Vec::new();
    };
    let (dir, common) = (
        std::path::PathBuf::from(dir),
        std::path::PathBuf::from(common),
    );
    let mut paths = vec![
        dir.join("HEAD"),
        dir.join("index"),
        common.join("packed-refs"),
    ];
    if let Some(branch) = git(&["symbolic-ref", "-q", "HEAD"]) {
        paths.push(common.join(branch));
    }
    paths.retain(|p| p.exists());
    paths
}
