//! `terrabench merge`: the shard run directories of one task (`bench TASK --shard i/n`)
//! joined into one run and scored, giving the unsharded run's predictions and
//! `results.json` (timings aside).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use terrabench_core::OutputKind;
use terrabench_leaderboards::results::ResultsFile;

use super::finalize::{finalize, reopen};
use super::run::{prepare, truths};
use super::units::{parse_unit_key, read_run, unit_path, write_json, RunFile};

/// `terrabench merge`: joins shard directories of one run into `out` and scores it.
pub fn merge(dirs: &[PathBuf], out: &Path, force: bool) -> Result<ResultsFile> {
    if dirs.is_empty() {
        bail!("merge needs at least one run directory");
    }
    let runs: Vec<RunFile> = dirs.iter().map(|d| read_run(d)).collect::<Result<_>>()?;
    let first = &runs[0];
    let n = first.shard.map_or(1, |s| s[1]);
    // Shard numbers come from files: a set, not a vector of `n` flags.
    let mut seen = std::collections::BTreeSet::new();
    for (r, d) in runs.iter().zip(dirs) {
        if r.benchmark_id != first.benchmark_id || r.task_toml != first.task_toml {
            bail!(
                "{}: a run of another task or benchmark than {}",
                d.display(),
                dirs[0].display()
            );
        }
        let (i, rn) = r.shard.map_or((0, 1), |s| (s[0], s[1]));
        if rn != n || i >= n {
            bail!(
                "{}: shard {i}/{rn}, but {} is one of {n}",
                d.display(),
                dirs[0].display()
            );
        }
        if !seen.insert(i) {
            bail!("{}: shard {i}/{n} given twice", d.display());
        }
    }
    if let Some(i) = (0..n).find(|i| !seen.contains(i)) {
        bail!("shard {i}/{n} is missing: merge needs every shard");
    }
    let task = reopen(first)?;
    let mut inputs = task.inputs();
    inputs.extend(dirs.iter().map(PathBuf::as_path));
    super::write_output(out, OutputKind::Run, &inputs, force, |stage| {
        let mut units = Vec::new();
        for (r, d) in runs.iter().zip(dirs) {
            for key in &r.units {
                let (entry, fold) = parse_unit_key(key)?;
                let to = unit_path(stage, entry, fold);
                std::fs::create_dir_all(to.parent().expect("has parent"))?;
                let from = unit_path(d, entry, fold);
                std::fs::copy(&from, &to).with_context(|| format!("copying {}", from.display()))?;
                units.push(key.clone());
            }
        }
        units.sort();
        let run_file = RunFile {
            shard: None,
            units,
            ..first.clone()
        };
        write_json(&stage.join("run.json"), &run_file)?;
        let prepared = prepare(&task)?;
        let truths = truths(&task, &prepared);
        finalize(&task, &task.file.entries(), &truths, stage, None)
    })
}
