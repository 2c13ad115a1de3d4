//! The dataset catalogue: public datasets by name. Each entry (`dataset/catalogue/*.toml`,
//! embedded in the binary, so it works from any directory) pins a source (a git
//! repository at a commit, or a base URL), lists every file with its size and checksums
//! (sha256 where known, the git blob id where the source is a repository), and says how
//! the files become a terrabench dataset (the importer and its options).
//!
//! [`fetch::fetch`] downloads the files into a content-addressed cache
//! ([`cache::Home`]), verifies them ([`verify`]), converts them with the entry's options
//! and records where they came from in the manifest ([`crate::manifest::Provenance`]).

pub mod cache;
pub mod download;
pub mod error;
pub mod fetch;
pub mod verify;

use std::path::PathBuf;

use serde::Deserialize;

use crate::importers::classes::ClassSelection;
use crate::importers::{importer, ImportOptions, Importer};
pub use error::{FetchError, FetchResult};

/// The entries, one registration line per dataset: (file name, TOML text).
const ENTRIES: &[(&str, &str)] = &[
    ("vulpi.toml", include_str!("../../catalogue/vulpi.toml")),
    (
        "borealtc.toml",
        include_str!("../../catalogue/borealtc.toml"),
    ),
    (
        "husky-robot-localization.toml",
        include_str!("../../catalogue/husky-robot-localization.toml"),
    ),
];

/// One public dataset: what it is, where its files are, how they are converted.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Entry {
    /// The name `fetch` and task files use (`[dataset] catalogue = "NAME"`).
    pub name: String,
    /// The dataset version written to the manifest.
    pub version: String,
    /// One line: what the recordings are.
    pub description: String,
    /// Sensor kinds it holds (`imu`, `wheel`, ...).
    pub modalities: Vec<String>,
    /// The licence of the files.
    pub licence: String,
    /// The publication to cite.
    pub citation: String,
    /// Where the files are.
    pub source: Source,
    /// How the files become a dataset.
    pub import: ImportSpec,
    /// Every file, with its checksums.
    pub files: Vec<File>,
}

/// Where an entry's files are published.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Source {
    /// A GitHub repository at a pinned commit; file paths are relative to its root.
    Git {
        /// `https://github.com/OWNER/REPO`.
        repository: String,
        /// The full commit id (40 hex digits).
        commit: String,
    },
    /// Files under a base URL; file paths are relative to it.
    Url {
        /// The base URL (ends with `/`).
        base: String,
    },
}

impl Source {
    /// The base URL the file paths are appended to: for a GitHub repository its raw
    /// content at the commit (`https://raw.githubusercontent.com/OWNER/REPO/COMMIT/`).
    pub fn base_url(&self) -> String {
        match self {
            Source::Git { repository, commit } => {
                let repo = github_repo(repository).unwrap_or(repository);
                format!("https://raw.githubusercontent.com/{repo}/{commit}/")
            }
            Source::Url { base } => with_slash(base),
        }
    }

    /// Where this source lies inside a mirror of several sources
    /// (`TERRABENCH_MIRROR`): `OWNER/REPO` for a GitHub repository, the URL without
    /// its scheme otherwise.
    pub fn mirror_key(&self) -> String {
        match self {
            Source::Git { repository, .. } => github_repo(repository)
                .unwrap_or(repository)
                .trim_end_matches('/')
                .to_string(),
            Source::Url { base } => without_scheme(base).trim_end_matches('/').to_string(),
        }
    }

    /// The source in words: the repository and its commit, or the URL.
    pub fn describe(&self) -> String {
        match self {
            Source::Git { repository, commit } => format!("{repository} at {commit}"),
            Source::Url { base } => base.clone(),
        }
    }
}

fn github_repo(repository: &str) -> Option<&str> {
    repository
        .strip_prefix("https://github.com/")
        .map(|r| r.trim_end_matches('/'))
}

fn without_scheme(url: &str) -> &str {
    url.split_once("://").map_or(url, |(_, rest)| rest)
}

/// `s` ending with one `/`.
pub(crate) fn with_slash(s: &str) -> String {
    format!("{}/", s.trim_end_matches('/'))
}

/// One file of an entry.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct File {
    /// Path relative to the source's root (`data/vulpi/CONCRETE/imu_1.csv`).
    pub path: String,
    /// Size in bytes, where known.
    #[serde(default)]
    pub size: Option<u64>,
    /// SHA-256 of the content (hex), where known.
    #[serde(default)]
    pub sha256: Option<String>,
    /// Git blob id (sha1 of `blob <size>\0` + content, hex) where the source is a
    /// repository.
    #[serde(default)]
    pub git_blob: Option<String>,
}

/// How an entry's files are converted: the importer and the `convert` flags it takes.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImportSpec {
    /// What is converted: a folder or file, relative to the source's root.
    pub root: String,
    /// The importer (a `convert --format` value).
    pub format: String,
    /// `--skip-incomplete`.
    #[serde(default)]
    pub skip_incomplete: bool,
    /// `--classes`: only these class folders.
    #[serde(default)]
    pub classes: Option<Vec<String>>,
    /// `--exclude-class`: class folders left out.
    #[serde(default)]
    pub exclude_class: Vec<String>,
    /// `--label`: one class over every recording.
    #[serde(default)]
    pub label: Option<String>,
    /// `--labels`: a labels file, relative to the source's root.
    #[serde(default)]
    pub labels: Option<String>,
    /// `--exclude-recording`: recordings left out, each with why (`exclude =
    /// [{recording = "CONCRETE/3", why = "a copy of CONCRETE/2"}]`).
    #[serde(default)]
    pub exclude: Vec<crate::exclusion::ExcludedRecording>,
}

impl Entry {
    /// The importer the entry names (checked when the catalogue is read).
    pub fn importer(&self) -> &'static Importer {
        importer(&self.import.format).expect("checked by Entry::check")
    }

    /// The importer's options for a source tree rooted at `tree`.
    pub fn import_options(&self, tree: &std::path::Path) -> ImportOptions {
        let spec = &self.import;
        ImportOptions {
            skip_incomplete: spec.skip_incomplete,
            classes: ClassSelection {
                only: spec.classes.clone(),
                exclude: spec.exclude_class.clone(),
            },
            label: spec.label.clone(),
            labels: spec.labels.as_ref().map(|l| tree.join(l)),
            ..ImportOptions::new(self.name.clone(), self.version.clone())
        }
    }

    /// Total size of the files whose size is known, and how many files have none.
    pub fn known_bytes(&self) -> (u64, usize) {
        let known = self.files.iter().filter_map(|f| f.size).sum();
        (
            known,
            self.files.iter().filter(|f| f.size.is_none()).count(),
        )
    }

    /// `NAME-VERSION`: the entry's folder in the cache.
    pub fn slug(&self) -> String {
        format!("{}-{}", self.name, self.version)
    }

    fn check(&self) -> Result<(), String> {
        crate::importers::check_flags(self.importer_checked()?, &self.import_options("".as_ref()))
            .map_err(|e| e.to_string())?;
        terrabench_core::output::check_name("dataset name", &self.slug())
            .map_err(|e| e.to_string())?;
        if let Source::Git { commit, .. } = &self.source {
            if commit.len() != 40 || !commit.bytes().all(|b| b.is_ascii_hexdigit()) {
                return Err(format!(
                    "commit {commit:?} is not a full 40-digit commit id"
                ));
            }
        }
        let mut seen = std::collections::BTreeSet::new();
        for f in &self.files {
            check_file(f)?;
            if !seen.insert(f.path.as_str()) {
                return Err(format!("{} is listed twice", f.path));
            }
        }
        if self
            .files
            .iter()
            .all(|f| !in_root(&f.path, &self.import.root))
        {
            return Err(format!("no file lies in root {}", self.import.root));
        }
        for e in &self.import.exclude {
            if e.recording.is_empty() || e.why.trim().is_empty() {
                return Err(format!(
                    "exclude {:?}: every exclusion names its recording and why",
                    e.recording
                ));
            }
        }
        Ok(())
    }

    fn importer_checked(&self) -> Result<&'static Importer, String> {
        importer(&self.import.format)
            .ok_or_else(|| format!("format {:?} is not an importer", self.import.format))
    }
}

fn in_root(path: &str, root: &str) -> bool {
    path == root || path.starts_with(&with_slash(root))
}

fn check_file(f: &File) -> Result<(), String> {
    let safe = !f.path.is_empty()
        && !f.path.starts_with('/')
        && f.path
            .split('/')
            .all(|c| !c.is_empty() && c != "." && c != "..");
    if !safe {
        return Err(format!(
            "file path {:?} must be relative, without . or ..",
            f.path
        ));
    }
    if f.sha256.is_none() && f.git_blob.is_none() {
        return Err(format!(
            "{}: neither sha256 nor git_blob: it cannot be verified",
            f.path
        ));
    }
    for (what, hex, len) in [("sha256", &f.sha256, 64), ("git_blob", &f.git_blob, 40)] {
        if let Some(h) = hex {
            if h.len() != len || !h.bytes().all(|b| matches!(b, b'0'..=b'9' | b'a'..=b'f')) {
                return Err(format!(
                    "{}: {what} {h:?} is not {len} lower-case hex digits",
                    f.path
                ));
            }
        }
    }
    Ok(())
}

/// Parses one entry's TOML text and checks it (`file` names it in errors).
pub fn parse_entry(file: &str, text: &str) -> FetchResult<Entry> {
    let entry: Entry = toml::from_str(text).map_err(|e| FetchError::Catalogue {
        file: file.into(),
        message: e.to_string(),
    })?;
    entry.check().map_err(|message| FetchError::Catalogue {
        file: file.into(),
        message,
    })?;
    Ok(entry)
}

/// Every entry of the catalogue, sorted by name.
pub fn entries() -> &'static [Entry] {
    static ALL: std::sync::OnceLock<Vec<Entry>> = std::sync::OnceLock::new();
    ALL.get_or_init(|| {
        let mut all: Vec<Entry> = ENTRIES
            .iter()
            .map(|(file, text)| {
                parse_entry(file, text).unwrap_or_else(|e| panic!("catalogue entry {e}"))
            })
            .collect();
        all.sort_by(|a, b| a.name.cmp(&b.name));
        all
    })
}

/// The entry named `name`, or an error listing the names there are.
pub fn entry(name: &str) -> FetchResult<&'static Entry> {
    entries()
        .iter()
        .find(|e| e.name == name)
        .ok_or_else(|| FetchError::UnknownDataset {
            name: name.into(),
            known: entries().iter().map(|e| e.name.clone()).collect(),
        })
}

/// The path of `file` inside a tree laid out as the source (`tree/data/vulpi/...`).
pub fn tree_path(tree: &std::path::Path, file: &File) -> PathBuf {
    tree.join(&file.path)
}

#[cfg(test)]
mod tests;
