//! `leaderboard init BOARD --task TASK [--baseline MODEL]`: a new, empty board bound to a
//! task (declaring its comparisons' reference), staged and published whole like every
//! output.

use std::io::Write;
use std::path::{Component, Path, PathBuf};

use anyhow::{Context, Result};
use terrabench_core::hash::sha256_hex;
use terrabench_core::output::{resolve, Output, OutputKind};
use terrabench_leaderboards::board::{init, BoardTask};

use crate::cli::InitArgs;
use crate::task::Task;

/// Runs `leaderboard init`.
pub(super) fn run(a: &InitArgs, out: &mut dyn Write) -> Result<()> {
    let task = Task::open(&a.task)?;
    let output = Output::begin(
        &a.board,
        OutputKind::Board,
        &task.inputs(),
        a.force.is_set(),
    )?;
    let text = std::fs::read(&a.task).with_context(|| format!("reading {}", a.task.display()))?;
    let bound = BoardTask {
        path: relative_to(&resolve(&a.board)?, &resolve(&a.task)?)
            .display()
            .to_string(),
        sha256: sha256_hex(&text),
    };
    init(
        output.stage(),
        &task.benchmark,
        bound.clone(),
        a.baseline.as_deref(),
        &crate::provenance::actor(),
    )?;
    let board = terrabench_leaderboards::board::BoardFile::open(output.stage())?;
    super::render(output.stage(), &board)?;
    output.publish()?;
    writeln!(
        out,
        "board {} created for {} (benchmark {}), bound to {}",
        a.board.display(),
        task.file.name,
        &task.benchmark.id[..19.min(task.benchmark.id.len())],
        bound.path
    )?;
    Ok(())
}

/// The path of `target` seen from the folder `from` (both absolute).
fn relative_to(from: &Path, target: &Path) -> PathBuf {
    let (f, t): (Vec<Component>, Vec<Component>) =
        (from.components().collect(), target.components().collect());
    let common = f.iter().zip(&t).take_while(|(a, b)| a == b).count();
    let mut rel = PathBuf::new();
    for _ in common..f.len() {
        rel.push("..");
    }
    for c in &t[common..] {
        rel.push(c.as_os_str());
    }
    rel
}

#[cfg(test)]
mod tests {
    use super::relative_to;
    use std::path::Path;

    #[test]
    fn relative_paths_between_folders() {
        let r = relative_to(
            Path::new("/r/leaderboards/v"),
            Path::new("/r/benchmarks/tasks/v.toml"),
        );
        assert_eq!(r, Path::new("../../benchmarks/tasks/v.toml"));
        assert_eq!(
            relative_to(Path::new("/a"), Path::new("/a/t.toml")),
            Path::new("t.toml")
        );
    }
}
