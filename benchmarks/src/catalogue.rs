//! Catalogue datasets named by a task file (`[dataset] catalogue = "NAME"`): the copy in
//! the cache, else fetched into it, so every command that reads a task finds its data the
//! same way `terrabench fetch NAME` puts it there.

use std::path::PathBuf;

use anyhow::Result;
use terrabench_dataset::catalogue::cache::Home;
use terrabench_dataset::catalogue::fetch::{self as fetching, base_for, cached, FetchOptions};
use terrabench_dataset::catalogue::{entry, Entry};

use crate::progress::Bars;

/// The dataset folder of catalogue entry `name` for a task: the cached one, else fetched
/// into the cache (from `TERRABENCH_MIRROR` when set) after saying so on stderr.
pub fn resolve(name: &str) -> Result<PathBuf> {
    let entry: &Entry = entry(name)?;
    let home = Home::from_env()?;
    if let Some((dir, _)) = cached(entry, &home) {
        return Ok(dir);
    }
    let base = base_for(entry, None);
    eprintln!(
        "dataset {name} is not in the cache {}: fetching it from {} (terrabench fetch {name})",
        home.root().display(),
        base.locate("")
    );
    let opts = FetchOptions {
        home,
        base,
        out: None,
        force: false,
        threads: 4,
    };
    Ok(fetching::fetch(entry, &opts, &Bars::bytes(), &Bars::default())?.dir)
}
