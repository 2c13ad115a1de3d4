//! `terrabench fetch NAME`: a catalogue entry's files downloaded (in parallel, resumed,
//! verified) into the cache, laid out as the source's tree (links into the cache),
//! converted with the entry's importer options, and published with their provenance in
//! `dataset.json` ([`crate::manifest::Provenance`], outside the content hash, so a
//! fetched dataset has the content hash of `convert` on the same files).
//!
//! Nothing half-done is ever used: a file enters the cache only verified, the dataset
//! appears only complete (staged [`Output`]), and the entry's lock ([`Home::lock`]) makes
//! a second fetch of the same dataset wait for the first and then find its work.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

use terrabench_core::output::{write_json_atomic, Output, OutputKind};
use terrabench_core::progress::Progress;

use super::cache::Home;
use super::download::{Base, Downloader};
use super::error::{FetchError, FetchResult};
use super::verify::{verify, Digests};
use super::Entry;
use crate::manifest::{FileChecksum, Manifest, Provenance};

/// What to fetch into, and from where.
#[derive(Debug, Clone)]
pub struct FetchOptions {
    /// The cache.
    pub home: Home,
    /// Where the files are read from ([`base_for`]).
    pub base: Base,
    /// Write the dataset here instead of the cache's `datasets/NAME-VERSION`.
    pub out: Option<PathBuf>,
    /// Replace an existing `out` (or reconvert the cached dataset).
    pub force: bool,
    /// Parallel downloads.
    pub threads: usize,
}

/// What a fetch did.
#[derive(Debug, Clone)]
pub struct Fetched {
    /// The dataset folder.
    pub dir: PathBuf,
    /// Its manifest.
    pub manifest: Manifest,
    /// Bytes transferred (0 when every file was cached).
    pub transferred_bytes: u64,
    /// Files downloaded.
    pub downloaded: usize,
    /// Files found verified in the cache.
    pub reused: usize,
    /// True when the converted dataset was already in the cache (nothing done).
    pub already_cached: bool,
}

/// Where `entry`'s files come from: `mirror` (a URL or a folder laid out as the source's
/// tree), else `TERRABENCH_MIRROR` (a mirror of several sources, each under its
/// [`super::Source::mirror_key`]), else the source itself.
pub fn base_for(entry: &Entry, mirror: Option<&str>) -> Base {
    if let Some(m) = mirror {
        return Base::parse(m);
    }
    match std::env::var("TERRABENCH_MIRROR") {
        Ok(root) if !root.is_empty() => Base::parse(&root).join(&entry.source.mirror_key()),
        _ => Base::Http(entry.source.base_url()),
    }
}

/// The converted dataset of `entry` in the cache, if it is there and was fetched from the
/// files the entry pins (its manifest reads back with its content hash).
pub fn cached(entry: &Entry, home: &Home) -> Option<(PathBuf, Manifest)> {
    let dir = home.dataset_dir(entry);
    let manifest = Manifest::read(&dir).ok()?;
    let p = manifest.provenance.as_ref()?;
    let same_files = p.files.len() == entry.files.len()
        && p.files.iter().zip(&entry.files).all(|(got, want)| {
            got.path == want.path
                && want.sha256.as_ref().is_none_or(|s| *s == got.sha256)
                && want
                    .git_blob
                    .as_ref()
                    .is_none_or(|b| Some(b) == got.git_blob.as_ref())
        });
    (p.catalogue == entry.name && same_files).then_some((dir, manifest))
}

/// Fetches `entry`: `bytes` reports the downloads (in bytes), `convert` the conversion.
pub fn fetch(
    entry: &Entry,
    opts: &FetchOptions,
    bytes: &dyn Progress,
    convert: &dyn Progress,
) -> FetchResult<Fetched> {
    let root = opts.home.root();
    std::fs::create_dir_all(root).map_err(|e| FetchError::io(root, e))?;
    let home = Home::at(root.canonicalize().map_err(|e| FetchError::io(root, e))?);
    let _lock = home.lock(entry)?;
    if opts.out.is_none() && !opts.force {
        if let Some((dir, manifest)) = cached(entry, &home) {
            return Ok(Fetched {
                dir,
                manifest,
                transferred_bytes: 0,
                downloaded: 0,
                reused: 0,
                already_cached: true,
            });
        }
    }
    let target = opts.out.clone().unwrap_or_else(|| home.dataset_dir(entry));
    let scratch = home.scratch()?;
    let tree = scratch.path().join("tree");
    // Claim the output before downloading anything; the cache's own copy (stale or
    // incomplete) is always replaced.
    let output = Output::begin(
        &target,
        OutputKind::Dataset,
        &[&tree],
        opts.force || opts.out.is_none(),
    )?;
    let got = ensure_files(entry, &home, &opts.base, opts.threads, bytes)?;
    link_tree(entry, &home, &tree)?;
    let imported = scratch.path().join("import");
    let manifest = import(entry, &tree, &imported, convert)?;
    let provenance = provenance(entry, &opts.base, &got.digests);
    let manifest = publish(output, &imported, manifest, provenance)?;
    Ok(Fetched {
        dir: target,
        manifest,
        transferred_bytes: got.transferred,
        downloaded: got.downloaded,
        reused: entry.files.len() - got.downloaded,
        already_cached: false,
    })
}

/// One file verified in the cache, with the bytes transferred for it (`None`: it was
/// cached already).
type Ensured = (Digests, Option<u64>);

/// The verified files of a fetch.
struct Files {
    digests: Vec<Digests>,
    transferred: u64,
    downloaded: usize,
}

/// Every file of `entry` verified in the cache, downloading those missing on `threads`
/// threads; the first error in file order is returned.
fn ensure_files(
    entry: &Entry,
    home: &Home,
    base: &Base,
    threads: usize,
    progress: &dyn Progress,
) -> FetchResult<Files> {
    let missing: Vec<&super::File> = entry
        .files
        .iter()
        .filter(|f| !home.file_path(f).exists())
        .collect();
    progress.start(missing.iter().filter_map(|f| f.size).sum(), "downloading");
    let downloader = Downloader::new();
    let next = AtomicUsize::new(0);
    let failed = AtomicBool::new(false);
    let results: Mutex<Vec<Option<FetchResult<Ensured>>>> =
        Mutex::new(entry.files.iter().map(|_| None).collect());
    std::thread::scope(|s| {
        for _ in 0..threads.clamp(1, 16) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= entry.files.len() || failed.load(Ordering::Relaxed) {
                    break;
                }
                let r = ensure_one(&entry.files[i], home, base, &downloader, progress);
                failed.fetch_or(r.is_err(), Ordering::Relaxed);
                results.lock().expect("not poisoned")[i] = Some(r);
            });
        }
    });
    progress.finish();
    let mut files = Files {
        digests: Vec::with_capacity(entry.files.len()),
        transferred: 0,
        downloaded: 0,
    };
    for r in results.into_inner().expect("not poisoned") {
        // A file not reached (another failed first) leaves `None`; the error comes first.
        let Some(r) = r else { continue };
        let (d, transferred) = r?;
        files.digests.push(d);
        files.transferred += transferred.unwrap_or(0);
        files.downloaded += usize::from(transferred.is_some());
    }
    Ok(files)
}

/// One file verified in the cache: the cached copy if it verifies (a bad one is deleted
/// and fetched again), else downloaded into `.part`, verified and renamed (with the
/// bytes transferred).
fn ensure_one(
    file: &super::File,
    home: &Home,
    base: &Base,
    downloader: &Downloader,
    progress: &dyn Progress,
) -> FetchResult<Ensured> {
    let _lock = home.lock_file(file)?;
    let path = home.file_path(file);
    if path.exists() {
        match verify(&path, file, &path.display().to_string()) {
            Ok(d) => return Ok((d, None)),
            Err(FetchError::Mismatch { .. }) => {} // deleted: fetched again below
            Err(e) => return Err(e),
        }
    }
    let part = home.part_path(file);
    let n = downloader.fetch(base, &file.path, &part, file.size, progress)?;
    let d = verify(&part, file, &base.locate(&file.path))?;
    std::fs::rename(&part, &path).map_err(|e| FetchError::io(&path, e))?;
    Ok((d, Some(n)))
}

/// `tree/<path>` → the cached file, for every file of `entry`.
fn link_tree(entry: &Entry, home: &Home, tree: &Path) -> FetchResult<()> {
    for f in &entry.files {
        let link = super::tree_path(tree, f);
        let dir = link.parent().expect("a file path has a parent");
        std::fs::create_dir_all(dir).map_err(|e| FetchError::io(dir, e))?;
        let cached = home.file_path(f);
        #[cfg(unix)]
        std::os::unix::fs::symlink(&cached, &link).map_err(|e| FetchError::io(&link, e))?;
        #[cfg(not(unix))]
        std::fs::copy(&cached, &link).map_err(|e| FetchError::io(&link, e))?;
    }
    Ok(())
}

/// Converts the tree with the entry's importer into the folder `into`.
fn import(
    entry: &Entry,
    tree: &Path,
    into: &Path,
    progress: &dyn Progress,
) -> FetchResult<Manifest> {
    let importer = entry.importer();
    let opts = entry.import_options(tree);
    crate::importers::check_flags(importer, &opts)?;
    let output = Output::begin(into, OutputKind::Dataset, &[tree], false)?;
    Ok(crate::exclusion::import_excluding(
        importer,
        &tree.join(&entry.import.root),
        &opts,
        &entry.import.exclude,
        output,
        progress,
    )?)
}

fn provenance(entry: &Entry, base: &Base, digests: &[Digests]) -> Provenance {
    let (source, commit) = match &entry.source {
        super::Source::Git { repository, commit } => (repository.clone(), Some(commit.clone())),
        super::Source::Url { base } => (base.clone(), None),
    };
    Provenance {
        catalogue: entry.name.clone(),
        source,
        commit,
        root: entry.import.root.clone(),
        fetched_from: base.locate(""),
        files: entry
            .files
            .iter()
            .zip(digests)
            .map(|(f, d)| FileChecksum {
                path: f.path.clone(),
                size: d.size,
                sha256: d.sha256.clone(),
                git_blob: f.git_blob.as_ref().map(|_| d.git_blob.clone()),
            })
            .collect(),
    }
}

/// Moves the imported dataset into `output`'s stage with its provenance, and publishes.
fn publish(
    output: Output,
    imported: &Path,
    mut manifest: Manifest,
    provenance: Provenance,
) -> FetchResult<Manifest> {
    move_tree(imported, output.stage())?;
    manifest.provenance = Some(provenance);
    write_json_atomic(
        &output.stage().join(crate::manifest::MANIFEST_FILE),
        &manifest,
    )?;
    output.publish()?;
    Ok(manifest)
}

/// Moves every entry of `from` into `to` (renamed; copied where `to` is on another
/// file system).
fn move_tree(from: &Path, to: &Path) -> FetchResult<()> {
    let entries = std::fs::read_dir(from).map_err(|e| FetchError::io(from, e))?;
    for e in entries {
        let e = e.map_err(|e| FetchError::io(from, e))?;
        let dest = to.join(e.file_name());
        if std::fs::rename(e.path(), &dest).is_err() {
            copy_tree(&e.path(), &dest)?;
        }
    }
    Ok(())
}

fn copy_tree(from: &Path, to: &Path) -> FetchResult<()> {
    if !from.is_dir() {
        std::fs::copy(from, to).map_err(|e| FetchError::io(to, e))?;
        return Ok(());
    }
    std::fs::create_dir_all(to).map_err(|e| FetchError::io(to, e))?;
    for e in std::fs::read_dir(from).map_err(|e| FetchError::io(from, e))? {
        let e = e.map_err(|e| FetchError::io(from, e))?;
        copy_tree(&e.path(), &to.join(e.file_name()))?;
    }
    Ok(())
}
