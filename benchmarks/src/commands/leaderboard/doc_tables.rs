//! `leaderboard doc-tables DOCS... [--boards BOARDS] [--check]`: the board tables of
//! Markdown documents regenerated from the boards (`terrabench_leaderboards::render::docs`),
//! or, with `--check`, the blocks that differ listed and the command failed.

use std::io::Write;

use anyhow::{bail, Result};
use terrabench_leaderboards::board::BOARD_JSON;
use terrabench_leaderboards::render::docs::{self, Block, Boards, Refreshed};
use terrabench_leaderboards::signing::Keyring;

use crate::cli::DocTablesArgs;

/// Runs `leaderboard doc-tables`.
pub(super) fn run(a: &DocTablesArgs, out: &mut dyn Write) -> Result<()> {
    let keys_dir = a.keys.clone().unwrap_or_else(|| a.boards.join("keys"));
    let mut boards = Boards::new(&a.boards, Keyring::load(&keys_dir)?);
    // Every file refreshed in memory first: a bad marker anywhere writes nothing.
    let files = docs::refresh_files(&a.docs, &mut boards)?;
    let total: usize = files.iter().map(|f| f.blocks.len()).sum();
    let stale: Vec<(&Refreshed, &Block)> = files
        .iter()
        .flat_map(|f| f.stale().map(move |b| (f, b)))
        .collect();
    if a.check {
        for (f, b) in &stale {
            let d = b
                .difference
                .as_ref()
                .expect("a stale block has a difference");
            writeln!(
                out,
                "{}:{}: `{}` differs from {} (line {}: the doc has `{}`, the board gives `{}`)",
                f.path.display(),
                b.line,
                b.label(),
                boards.folder(&b.board).join(BOARD_JSON).display(),
                d.line,
                d.doc,
                d.board
            )?;
        }
        if !stale.is_empty() {
            bail!(
                "{} of {total} board tables differ from their boards; refresh them with `{}`",
                stale.len(),
                refresh_command(a)
            );
        }
        writeln!(
            out,
            "{total} board tables in {} files match their boards",
            files.len()
        )?;
        return Ok(());
    }
    let written = docs::write(&files)?;
    for (f, b) in &stale {
        writeln!(
            out,
            "refreshed {}:{} `{}`",
            f.path.display(),
            b.line,
            b.label()
        )?;
    }
    writeln!(
        out,
        "{} of {total} board tables refreshed in {written} files (the others already matched \
         their boards)",
        stale.len()
    )?;
    Ok(())
}

/// The command that refreshes what `a` checks.
fn refresh_command(a: &DocTablesArgs) -> String {
    let docs: Vec<String> = a.docs.iter().map(|p| p.display().to_string()).collect();
    format!(
        "terrabench leaderboard doc-tables {} --boards {}",
        docs.join(" "),
        a.boards.display()
    )
}
