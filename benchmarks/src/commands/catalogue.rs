//! `terrabench datasets` and `terrabench fetch`: the catalogue
//! ([`terrabench_dataset::catalogue`]) listed, and one of its datasets downloaded,
//! verified, cached and converted. [`resolve`] is how a task file naming its dataset by
//! catalogue name (`[dataset] catalogue = "vulpi"`) finds it: in the cache, or fetched
//! after saying so on stderr.

use std::io::Write;

use anyhow::Result;
use serde::Serialize;
use terrabench_dataset::catalogue::cache::Home;
use terrabench_dataset::catalogue::fetch::{self as fetching, base_for, cached, FetchOptions};
use terrabench_dataset::catalogue::{entries, entry};

use crate::cli::{DatasetsArgs, FetchArgs};
use crate::progress::Bars;

/// One line of `datasets --json`.
#[derive(Debug, Serialize)]
struct Listed<'a> {
    name: &'a str,
    version: &'a str,
    description: &'a str,
    modalities: &'a [String],
    licence: &'a str,
    citation: &'a str,
    source: String,
    files: usize,
    /// Bytes of the files whose size the catalogue pins.
    bytes: u64,
    /// Files whose size is not pinned (verified by git blob id).
    files_of_unknown_size: usize,
    /// The cached dataset folder, if fetched.
    cached: Option<String>,
}

/// Runs `datasets`.
pub fn list(args: &DatasetsArgs, out: &mut dyn Write) -> Result<()> {
    let home = Home::from_env()?;
    let listed: Vec<Listed> = entries()
        .iter()
        .map(|e| {
            let (bytes, unknown) = e.known_bytes();
            Listed {
                name: &e.name,
                version: &e.version,
                description: &e.description,
                modalities: &e.modalities,
                licence: &e.licence,
                citation: &e.citation,
                source: e.source.describe(),
                files: e.files.len(),
                bytes,
                files_of_unknown_size: unknown,
                cached: cached(e, &home).map(|(dir, _)| dir.display().to_string()),
            }
        })
        .collect();
    if args.json.is_set() {
        return super::print_json(out, &listed);
    }
    for l in &listed {
        let unknown = match l.files_of_unknown_size {
            0 => String::new(),
            n => format!(" + {n} of unknown size"),
        };
        writeln!(
            out,
            "{} {}  {} files, {:.1} MB{unknown}  {}  [{}]\n  {}\n  {}\n  source: {}",
            l.name,
            l.version,
            l.files,
            l.bytes as f64 / 1e6,
            l.licence,
            l.cached
                .as_deref()
                .map_or("not cached".into(), |d| format!("cached: {d}")),
            l.description,
            l.citation,
            l.source
        )?;
    }
    writeln!(out, "cache: {} (TERRABENCH_HOME)", home.root().display())?;
    Ok(())
}

/// What `fetch --json` prints.
#[derive(Debug, Serialize)]
struct Summary<'a> {
    name: &'a str,
    version: &'a str,
    out: String,
    content_hash: &'a str,
    files: usize,
    downloaded: usize,
    reused: usize,
    transferred_bytes: u64,
    already_cached: bool,
}

/// Runs `fetch`.
pub fn fetch(args: &FetchArgs, out: &mut dyn Write) -> Result<()> {
    let entry = entry(&args.name)?;
    let opts = FetchOptions {
        home: Home::from_env()?,
        base: base_for(entry, args.mirror.as_deref()),
        out: args.out.clone(),
        force: args.force.is_set(),
        threads: args.jobs,
    };
    let done = fetching::fetch(entry, &opts, &Bars::bytes(), &Bars::default())?;
    let summary = Summary {
        name: &entry.name,
        version: &entry.version,
        out: done.dir.display().to_string(),
        content_hash: &done.manifest.content_hash,
        files: entry.files.len(),
        downloaded: done.downloaded,
        reused: done.reused,
        transferred_bytes: done.transferred_bytes,
        already_cached: done.already_cached,
    };
    if args.json.is_set() {
        return super::print_json(out, &summary);
    }
    if done.already_cached {
        writeln!(
            out,
            "{} {} is in the cache: {} (nothing transferred)",
            summary.name, summary.version, summary.out
        )?;
    } else {
        writeln!(
            out,
            "fetched {} {} into {}: {} files ({} downloaded, {:.1} MB; {} from the cache)",
            summary.name,
            summary.version,
            summary.out,
            summary.files,
            summary.downloaded,
            summary.transferred_bytes as f64 / 1e6,
            summary.reused
        )?;
    }
    writeln!(out, "  content hash {}", summary.content_hash)?;
    Ok(())
}
