//! Where the tests' real data comes from: the test mirror, a folder laid out like the
//! public sources' trees (`norlab-ulaval/BorealTC/data/vulpi/...`,
//! `cra-ros-pkg/robot_localization/test/test1.bag`) plus `fixtures/` for recordings the
//! catalogue does not offer (the Vulpi runs as ROS 2 bags, the Husky bag as MCAP, the
//! spectral libraries, the texture photographs). `.ci/run` lays it out and names it in
//! `TERRABENCH_TEST_MIRROR`. Catalogue datasets are fetched from it through a loopback
//! HTTP server ([`mirror_server`]), so downloads, verification, cache and conversion are
//! tested for real.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use crate::http::Server;

/// The command that provides the test data.
pub const GET_DATA: &str =
    "run `bash .ci/run`, which lays out the test mirror and sets TERRABENCH_TEST_MIRROR";

/// The test mirror's root, if `TERRABENCH_TEST_MIRROR` names a folder.
fn mirror_root() -> Option<PathBuf> {
    std::env::var_os("TERRABENCH_TEST_MIRROR")
        .map(PathBuf::from)
        .filter(|p| p.is_dir())
}

/// `what` is absent: `None` with a note on stderr, or under CI (`CI` set) a failure
/// naming the command that gets it.
fn absent<T>(what: &str) -> Option<T> {
    let msg = format!("{what} is absent: {GET_DATA}");
    if std::env::var_os("CI").is_some() {
        panic!("{msg}");
    }
    eprintln!("SKIPPED: {msg}");
    None
}

/// `rel` inside the test mirror (`norlab-ulaval/BorealTC/data/vulpi`,
/// `fixtures/vulpi-mcap`), or `None` (or a failure under CI) when it is absent.
pub fn mirror_path(rel: &str) -> Option<PathBuf> {
    match mirror_root().map(|m| m.join(rel)) {
        Some(p) if p.exists() => Some(p),
        _ => absent(&format!("test data {rel}")),
    }
}

/// A recording the catalogue does not offer: `fixtures/<rel>` in the test mirror.
pub fn test_data(rel: &str) -> Option<PathBuf> {
    mirror_path(&format!("fixtures/{rel}"))
}

/// The Vulpi CSV runs as their source publishes them (`data/vulpi` of BorealTC).
pub fn vulpi_source() -> Option<PathBuf> {
    mirror_path("norlab-ulaval/BorealTC/data/vulpi")
}

/// One loopback server over the test mirror for the whole test process, if there is a
/// mirror.
pub fn mirror_server() -> Option<&'static Server> {
    static SERVER: OnceLock<Option<Server>> = OnceLock::new();
    SERVER
        .get_or_init(|| mirror_root().map(|root| Server::start(&root)))
        .as_ref()
}

/// The cache the tests' `terrabench` runs use (`TERRABENCH_HOME`): one folder under
/// `target/`, kept between runs (its locks make concurrent test processes safe).
pub fn test_home() -> PathBuf {
    crate::repo_root().join("target").join("test-home")
}

/// The environment of every `terrabench` run of the tests: the test cache, and the
/// loopback mirror as `TERRABENCH_MIRROR` when there is a mirror.
pub fn test_env() -> Vec<(&'static str, String)> {
    let mut env = vec![("TERRABENCH_HOME", test_home().display().to_string())];
    if let Some(server) = mirror_server() {
        env.push(("TERRABENCH_MIRROR", server.url.clone()));
    }
    env
}

/// `terrabench fetch vulpi --out OUT` from the loopback mirror; returns the source
/// folder of the runs (in the mirror), or `None` when there is no mirror.
pub fn fetch_vulpi(out: &Path) -> Option<PathBuf> {
    let src = vulpi_source()?;
    crate::terrabench_ok(&["fetch", "vulpi", "--out", out.to_str().expect("utf-8 path")]);
    Some(src)
}
