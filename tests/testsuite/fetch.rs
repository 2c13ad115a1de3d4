//! `terrabench fetch` and `datasets` against the loopback HTTP server over the test
//! mirror: a fetch equals a convert of the same files, a second fetch transfers nothing,
//! every failure (flipped byte, truncated file, 404, stall, full disk, interrupted
//! download) names the file and leaves nothing partial, two fetches at once share the
//! cache, and a task naming its dataset by catalogue name fetches it once.

use std::path::{Path, PathBuf};

use terrabench_e2e::http::{Fault, Server};
use terrabench_e2e::{mirror_path, repo_root, terrabench_bin, terrabench_env, vulpi_source};

/// The file the failure tests break.
const VICTIM: &str = "data/vulpi/CONCRETE/imu_1.csv";
/// Its sha256 (the catalogue's), so its cache key.
const VICTIM_SHA: &str = "70d8759e3e247f29721931569c86fd6f48159073f094c02556fdef2898bc95ac";
/// The content hash of `convert <vulpi> --format csv-runs` that the committed splits record.
const VULPI_HASH: &str = "sha256:22859aea5050c71e34e5d0d40b592c78d7d515a7950330c7fd808dcd8fee1efd";

/// A server over BorealTC's tree in the mirror, an empty cache, and the `--mirror` value.
struct Site {
    server: Server,
    mirror: String,
    tmp: tempfile::TempDir,
}

impl Site {
    fn new() -> Option<Site> {
        vulpi_source()?;
        let root = mirror_path("norlab-ulaval/BorealTC")?;
        let server = Server::start(&root);
        let mirror = server.url.clone();
        Some(Site {
            server,
            mirror,
            tmp: tempfile::tempdir().unwrap(),
        })
    }

    fn home(&self) -> PathBuf {
        self.tmp.path().join("home")
    }

    /// `terrabench fetch vulpi --mirror ... ARGS` with this site's cache.
    fn fetch(&self, args: &[&str]) -> terrabench_e2e::CliOutput {
        let home = self.home();
        let mut all = vec!["fetch", "vulpi", "--mirror", &self.mirror];
        all.extend_from_slice(args);
        terrabench_env(
            &all,
            &[
                ("TERRABENCH_HOME", home.to_str().unwrap()),
                ("TERRABENCH_FETCH_TIMEOUT_S", "1"),
            ],
        )
    }

    fn fetch_json(&self, args: &[&str]) -> serde_json::Value {
        let mut all = args.to_vec();
        all.push("--json");
        let out = self.fetch(&all);
        assert_eq!(out.code, Some(0), "fetch failed:\n{}", out.stderr);
        serde_json::from_str(&out.stdout).unwrap()
    }

    /// Paths under the cache's `files/` (sorted).
    fn cached_files(&self) -> Vec<String> {
        let dir = self.home().join("files");
        let mut names: Vec<String> = std::fs::read_dir(&dir)
            .map(|d| {
                d.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                    .collect()
            })
            .unwrap_or_default();
        names.sort();
        names
    }
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn a_fetch_equals_a_convert_and_a_second_fetch_transfers_nothing() {
    let Some(site) = Site::new() else { return };
    let first = site.fetch_json(&[]);
    assert_eq!(first["downloaded"], 36, "{first}");
    assert_eq!(first["content_hash"], VULPI_HASH);
    let sent = site.server.bytes_sent();
    assert_eq!(first["transferred_bytes"], sent);
    // The same content hash as `convert` of the source folder.
    let converted = site.tmp.path().join("converted");
    let src = vulpi_source().unwrap();
    let out = terrabench_env(
        &[
            "convert",
            s(&src),
            "--format",
            "csv-runs",
            "--out",
            s(&converted),
            "--json",
        ],
        &[],
    );
    let summary: serde_json::Value = serde_json::from_str(&out.stdout).unwrap();
    assert_eq!(summary["content_hash"], VULPI_HASH);
    // dataset.json records where the files came from.
    let dir = PathBuf::from(first["out"].as_str().unwrap());
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("dataset.json")).unwrap()).unwrap();
    let p = &manifest["provenance"];
    assert_eq!(p["source"], "https://github.com/norlab-ulaval/BorealTC");
    assert_eq!(p["commit"], "fe64e386694528899db299e78a859dcab82f6b01");
    assert_eq!(p["files"].as_array().unwrap().len(), 36);
    assert_eq!(p["files"][0]["path"], "data/vulpi/CONCRETE/imu_1.csv");
    assert_eq!(p["files"][0]["sha256"], VICTIM_SHA);
    // Again: nothing transferred, nothing converted.
    let second = site.fetch_json(&[]);
    assert_eq!(second["already_cached"], true);
    assert_eq!(second["transferred_bytes"], 0);
    // Into another folder: converted from the cached files, still nothing transferred.
    let other = site.tmp.path().join("other");
    let third = site.fetch_json(&["--out", s(&other)]);
    assert_eq!(
        (third["downloaded"].clone(), third["reused"].clone()),
        (0.into(), 36.into())
    );
    assert_eq!(third["content_hash"], VULPI_HASH);
    assert_eq!(
        site.server.bytes_sent(),
        sent,
        "a cached fetch transferred bytes"
    );
    // A task naming the dataset by catalogue name finds it in the cache.
    let task = repo_root().join("benchmarks/tasks/vulpi-partition.toml");
    let home = site.home();
    let audit = terrabench_env(&["audit", s(&task)], &[("TERRABENCH_HOME", s(&home))]);
    assert_eq!(audit.code, Some(0), "{}", audit.stderr);
    assert!(!audit.stderr.contains("fetching"), "{}", audit.stderr);
}

#[test]
fn each_failure_names_the_file_and_leaves_nothing_partial() {
    for (fault, expect) in [
        (Fault::FlipByte, "sha256 is"),
        (Fault::Truncate, "size is"),
        (Fault::NotFound, "HTTP 404 (not found)"),
        (Fault::Stall, "the server sent nothing for 1 s"),
    ] {
        let Some(site) = Site::new() else { return };
        site.server.fault(VICTIM, fault);
        let out_dir = site.tmp.path().join("out");
        let out = site.fetch(&["--out", s(&out_dir)]);
        assert_ne!(out.code, Some(0), "{fault:?}: the fetch succeeded");
        out.assert_stderr_contains(&[&format!("{}{VICTIM}", site.mirror), expect]);
        assert!(!out_dir.exists(), "{fault:?}: --out was written");
        let staged: Vec<_> = std::fs::read_dir(site.tmp.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with(".out"))
            .collect();
        assert!(staged.is_empty(), "{fault:?}: left {staged:?}");
        let key = format!("sha256-{VICTIM_SHA}");
        let files = site.cached_files();
        assert!(!files.contains(&key), "{fault:?}: the bad file was cached");
        if matches!(fault, Fault::FlipByte | Fault::Truncate) {
            assert!(
                !files.contains(&format!("{key}.part")),
                "{fault:?}: the bad copy was kept"
            );
        }
        assert!(!site.home().join("datasets").join("vulpi-1.0.0").exists());
    }
}

#[test]
fn an_interrupted_download_resumes_where_it_stopped() {
    let Some(site) = Site::new() else { return };
    site.server.fault(VICTIM, Fault::Cut);
    let out = site.fetch(&[]);
    assert_ne!(out.code, Some(0));
    out.assert_stderr_contains(&[VICTIM, "run the fetch again to resume"]);
    let part = site
        .home()
        .join("files")
        .join(format!("sha256-{VICTIM_SHA}.part"));
    let had = std::fs::metadata(&part)
        .expect("the partial download is kept")
        .len();
    assert!(had > 0);
    assert!(!site
        .cached_files()
        .contains(&format!("sha256-{VICTIM_SHA}")));
    site.server.clear_faults();
    let done = site.fetch_json(&[]);
    assert_eq!(done["content_hash"], VULPI_HASH);
    let requests = site.server.requests();
    let resumed = requests.iter().rfind(|r| r.path == VICTIM).unwrap();
    assert_eq!(resumed.range_from, Some(had), "{resumed:?}");
    assert_eq!(resumed.sent, 131_341 - had);
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_disk_is_named() {
    let Some(site) = Site::new() else { return };
    let files = site.home().join("files");
    std::fs::create_dir_all(&files).unwrap();
    // Writes to /dev/full fail with ENOSPC, as on a full disk.
    let part = files.join(format!("sha256-{VICTIM_SHA}.part"));
    std::os::unix::fs::symlink("/dev/full", &part).unwrap();
    let out = site.fetch(&["--jobs", "1"]);
    assert_ne!(out.code, Some(0));
    out.assert_stderr_contains(&[
        &format!("sha256-{VICTIM_SHA}.part"),
        "no space left on the device",
    ]);
    assert!(!site.home().join("datasets").join("vulpi-1.0.0").exists());
}

#[test]
fn two_fetches_at_once_share_the_cache() {
    let Some(site) = Site::new() else { return };
    let home = site.home();
    let spawn = || {
        std::process::Command::new(terrabench_bin())
            .args(["fetch", "vulpi", "--mirror", &site.mirror, "--json"])
            .env("TERRABENCH_HOME", &home)
            .output()
            .unwrap()
    };
    let (a, b) = std::thread::scope(|sc| {
        let a = sc.spawn(spawn);
        let b = sc.spawn(spawn);
        (a.join().unwrap(), b.join().unwrap())
    });
    for o in [&a, &b] {
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["content_hash"], VULPI_HASH);
    }
    // Every file was downloaded once: the second fetch waited and found the first's work.
    assert_eq!(site.server.requests().len(), 36);
}

#[test]
fn datasets_lists_the_catalogue_and_what_is_cached() {
    let Some(site) = Site::new() else { return };
    let home = site.home();
    let list = || -> serde_json::Value {
        let out = terrabench_env(&["datasets", "--json"], &[("TERRABENCH_HOME", s(&home))]);
        serde_json::from_str(&out.stdout).unwrap()
    };
    let before = list();
    let names: Vec<&str> = before
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["borealtc", "husky-robot-localization", "vulpi"]);
    assert_eq!(before[1]["licence"], "BSD-3-Clause");
    assert_eq!(before[0]["files_of_unknown_size"], 4);
    assert!(before[2]["cached"].is_null());
    site.fetch_json(&[]);
    let after = list();
    assert!(after[2]["cached"]
        .as_str()
        .unwrap()
        .ends_with("datasets/vulpi-1.0.0"));
}

#[test]
fn the_husky_bag_fetched_equals_its_conversion() {
    let Some(root) = mirror_path("cra-ros-pkg/robot_localization") else {
        return;
    };
    let server = Server::start(&root);
    let tmp = tempfile::tempdir().unwrap();
    let home = tmp.path().join("home");
    let fetched = terrabench_env(
        &[
            "fetch",
            "husky-robot-localization",
            "--mirror",
            &server.url,
            "--json",
        ],
        &[("TERRABENCH_HOME", s(&home))],
    );
    assert_eq!(fetched.code, Some(0), "{}", fetched.stderr);
    let fetched: serde_json::Value = serde_json::from_str(&fetched.stdout).unwrap();
    let out = tmp.path().join("converted");
    let bag = root.join("test/test1.bag");
    let converted = terrabench_env(
        &[
            "convert",
            s(&bag),
            "--out",
            s(&out),
            "--name",
            "husky-robot-localization",
            "--json",
        ],
        &[],
    );
    let converted: serde_json::Value = serde_json::from_str(&converted.stdout).unwrap();
    assert_eq!(fetched["content_hash"], converted["content_hash"]);
}
