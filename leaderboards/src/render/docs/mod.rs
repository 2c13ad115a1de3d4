//! Board tables in Markdown documents, generated from the committed boards. A table of a
//! board's figures sits between two marker lines,
//!
//! ```text
//! <!-- board-table: BOARD VIEW -->
//! | ... the table ... |
//! <!-- board-table: end -->
//! ```
//!
//! and is that [`View`] of `BOARDS/BOARD/board.json`, written by the board's Markdown
//! renderer ([`super::markdown`]) in the board's number formats. [`refresh`] rewrites every
//! block of a text from its board (leaving every other byte as it is) and says which
//! blocks differed, so a check can fail when a document and a board disagree and a
//! refresh can make them agree.
//!
//! A marker is a whole line starting at its first column; one that names no known view,
//! no board, or that is not closed is an error naming the file and line.

mod views;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub use views::{CNN_DESIGNS, PRESET_SEED};

use super::markdown;
use super::table::Table;
use crate::board::{check_levels, BoardFile};
use crate::error::{Error, Result};
use crate::signing::Keyring;

/// How a marker line starts.
pub const MARKER: &str = "<!-- board-table:";

/// The line that closes a block.
pub const END: &str = "<!-- board-table: end -->";

/// A table of a board that a document can show.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    /// Per model, the entry at the presets' seed (or without one), ranked: its
    /// verification, every figure with its interval, the fold dispersion, the claimed and
    /// re-measured latency, the model size and the training time.
    Presets,
    /// The same entries' pooled F1 per class.
    PerClass,
    /// Every model trained with several seeds: each seed's accuracy, mean ± sd.
    Seeds,
    /// [`View::Seeds`] of the spectrogram CNN designs ([`CNN_DESIGNS`]).
    SeedsCnn,
    /// Every paired comparison: the reference model against every other, over seeds.
    Comparisons,
    /// Accuracy per window length: each model's preset entry, a seeded model's seed mean,
    /// and the first model's lead over each other one.
    ByWindow,
    /// Every variant (fusion ablation) of every entry.
    Variants,
}

impl View {
    /// Every view, in the order the help lists them.
    pub const ALL: [View; 7] = [
        View::Presets,
        View::PerClass,
        View::Seeds,
        View::SeedsCnn,
        View::Comparisons,
        View::ByWindow,
        View::Variants,
    ];

    /// The view's name in a marker.
    pub fn name(self) -> &'static str {
        match self {
            View::Presets => "presets",
            View::PerClass => "per-class",
            View::Seeds => "seeds",
            View::SeedsCnn => "seeds-cnn",
            View::Comparisons => "comparisons",
            View::ByWindow => "by-window",
            View::Variants => "variants",
        }
    }

    /// The view named `name`, if any.
    pub fn parse(name: &str) -> Option<View> {
        View::ALL.into_iter().find(|v| v.name() == name)
    }

    /// The view of `board` as a table.
    fn table(self, board: &BoardFile) -> Table {
        match self {
            View::Presets => views::presets(board),
            View::PerClass => views::per_class(board),
            View::Seeds => views::seeds(board),
            View::SeedsCnn => views::seeds_cnn(board),
            View::Comparisons => views::comparisons(board),
            View::ByWindow => views::by_window(board),
            View::Variants => views::variants(board),
        }
    }

    /// The view of `board` in Markdown: the block between its markers.
    pub fn markdown(self, board: &BoardFile) -> String {
        markdown::table(&self.table(board))
    }
}

/// The names of every view, comma-separated (for messages).
fn view_names() -> String {
    View::ALL.map(View::name).join(", ")
}

/// The boards that markers name, each read once from `DIR/NAME/board.json` and checked
/// as `verify` checks a board's own file: its content hash, and every level against the
/// attempts signed by a key of `keys` ([`crate::board::check_levels`]), so no document
/// shows a level a forger set by hand.
#[derive(Debug)]
pub struct Boards {
    dir: PathBuf,
    keys: Keyring,
    read: BTreeMap<String, BoardFile>,
}

impl Boards {
    /// The boards in the folder `dir` (one sub-folder per board), their levels checked
    /// against `keys`.
    pub fn new(dir: impl Into<PathBuf>, keys: Keyring) -> Boards {
        Boards {
            dir: dir.into(),
            keys,
            read: BTreeMap::new(),
        }
    }

    /// The folder of board `name`.
    pub fn folder(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Board `name`, read on first use; refuses a name that is not one folder name.
    fn get(&mut self, name: &str) -> Result<&BoardFile> {
        if !self.read.contains_key(name) {
            terrabench_core::output::check_name("board name", name)?;
            let folder = self.folder(name);
            let board = BoardFile::open(&folder)?;
            check_levels(&board, &self.keys, &folder.join(crate::board::BOARD_JSON))?;
            self.read.insert(name.to_string(), board);
        }
        Ok(&self.read[name])
    }
}

/// The first line where a block and its board's view differ.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Difference {
    /// Its line in the document (from 1).
    pub line: usize,
    /// The document's line there (empty past its block's end).
    pub doc: String,
    /// The view's line there (empty past the view's end).
    pub board: String,
}

/// One marked block of a document.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Block {
    /// The line of its opening marker (from 1).
    pub line: usize,
    /// The board it shows.
    pub board: String,
    /// The view of the board it shows.
    pub view: View,
    /// Where it differs from the board's view; `None` when it shows it exactly.
    pub difference: Option<Difference>,
}

impl Block {
    /// What the marker says: `BOARD VIEW`.
    pub fn label(&self) -> String {
        format!("{} {}", self.board, self.view.name())
    }
}

/// A document with every block refreshed from its board.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Refreshed {
    /// The document.
    pub path: PathBuf,
    /// Its blocks, in order.
    pub blocks: Vec<Block>,
    /// Its text with every block the view of its board.
    pub text: String,
}

impl Refreshed {
    /// The blocks that differ from their boards.
    pub fn stale(&self) -> impl Iterator<Item = &Block> {
        self.blocks.iter().filter(|b| b.difference.is_some())
    }
}

/// What a marker line says.
enum Marker {
    /// `<!-- board-table: BOARD VIEW -->`.
    Open(String, View),
    /// `<!-- board-table: end -->`.
    End,
}

/// The marker on `line` (its text without the line break), if it is one; `at` names the
/// document and line in an error.
fn marker(line: &str, at: &dyn Fn(String) -> Error) -> Result<Option<Marker>> {
    let Some(rest) = line.strip_prefix(MARKER) else {
        return Ok(None);
    };
    let Some(inner) = rest.trim_end().strip_suffix("-->") else {
        return Err(at(format!(
            "a {MARKER} marker must end with `-->` on its line"
        )));
    };
    let words: Vec<&str> = inner.split_whitespace().collect();
    match words[..] {
        ["end"] => Ok(Some(Marker::End)),
        [board, view] => match View::parse(view) {
            Some(v) => Ok(Some(Marker::Open(board.to_string(), v))),
            None => Err(at(format!(
                "unknown view `{view}` of board `{board}` (views: {})",
                view_names()
            ))),
        },
        _ => Err(at(format!(
            "a marker is `{MARKER} BOARD VIEW -->` or `{END}`, not `{}`",
            line.trim_end()
        ))),
    }
}

/// The first line where `doc` and `fresh` differ, numbered from `first` (the line of the
/// block's first table line).
fn first_difference(doc: &str, fresh: &str, first: usize) -> Option<Difference> {
    if doc == fresh {
        return None;
    }
    let (mut d, mut f) = (doc.lines(), fresh.lines());
    for i in 0.. {
        match (d.next(), f.next()) {
            (Some(a), Some(b)) if a == b => continue,
            (None, None) => break,
            (a, b) => {
                return Some(Difference {
                    line: first + i,
                    doc: a.unwrap_or_default().to_string(),
                    board: b.unwrap_or_default().to_string(),
                })
            }
        }
    }
    // Same lines, other line breaks (a missing final newline, `\r\n`).
    Some(Difference {
        line: first,
        doc: String::new(),
        board: String::new(),
    })
}

/// An open block: where it starts, what it shows, the view of its board, and what the
/// document holds in it so far.
struct Open {
    line: usize,
    board: String,
    view: View,
    fresh: String,
    doc: String,
}

/// `text`, the document `path`, with every block the view of its board from `boards`;
/// every line outside the blocks kept as it is.
pub fn refresh(path: &Path, text: &str, boards: &mut Boards) -> Result<Refreshed> {
    let mut out = String::with_capacity(text.len());
    let mut blocks = Vec::new();
    let mut open: Option<Open> = None;
    for (i, line) in text.split_inclusive('\n').enumerate() {
        let n = i + 1;
        let at = |what: String| Error::format(path, format!("line {n}: {what}"));
        match (
            marker(line.trim_end_matches(['\n', '\r']), &at)?,
            open.take(),
        ) {
            (None, Some(mut o)) => {
                o.doc.push_str(line);
                open = Some(o);
            }
            (None, None) => out.push_str(line),
            (Some(Marker::Open(board, view)), None) => {
                let read = boards
                    .get(&board)
                    .map_err(|e| at(format!("board `{board}`: {e}")))?;
                open = Some(Open {
                    line: n,
                    fresh: view.markdown(read),
                    board,
                    view,
                    doc: String::new(),
                });
                out.push_str(line);
            }
            (Some(Marker::Open(..)), Some(o)) => {
                return Err(at(format!(
                    "a block opens inside the block of line {} (close it with `{END}`)",
                    o.line
                )))
            }
            (Some(Marker::End), None) => {
                return Err(at(format!("`{END}` closes no block")));
            }
            (Some(Marker::End), Some(o)) => {
                out.push_str(&o.fresh);
                out.push_str(line);
                blocks.push(Block {
                    line: o.line,
                    difference: first_difference(&o.doc, &o.fresh, o.line + 1),
                    board: o.board,
                    view: o.view,
                });
            }
        }
    }
    if let Some(o) = open {
        return Err(Error::format(
            path,
            format!(
                "line {}: the block `{} {}` has no `{END}` line",
                o.line,
                o.board,
                o.view.name()
            ),
        ));
    }
    Ok(Refreshed {
        path: path.to_path_buf(),
        blocks,
        text: out,
    })
}

/// The Markdown files of `paths`: each file as given, and every `.md` file under each
/// folder (recursively), in sorted order.
pub fn markdown_files(paths: &[PathBuf]) -> Result<Vec<PathBuf>> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) -> Result<()> {
        let io = |source| Error::Io {
            path: dir.to_path_buf(),
            source,
        };
        let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(io)?
            .map(|e| e.map(|e| e.path()))
            .collect::<std::io::Result<_>>()
            .map_err(io)?;
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, out)?;
            } else if p.extension().is_some_and(|x| x == "md") {
                out.push(p);
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() {
            walk(p, &mut out)?;
        } else {
            out.push(p.clone());
        }
    }
    Ok(out)
}

/// Every Markdown file of `paths` ([`markdown_files`]) refreshed in memory from `boards`;
/// nothing is written, so an error in one file leaves every file as it was.
pub fn refresh_files(paths: &[PathBuf], boards: &mut Boards) -> Result<Vec<Refreshed>> {
    markdown_files(paths)?
        .into_iter()
        .map(|path| {
            let text = std::fs::read_to_string(&path).map_err(|source| Error::Io {
                path: path.clone(),
                source,
            })?;
            refresh(&path, &text, boards)
        })
        .collect()
}

/// Writes each of `files` that has a stale block, atomically; returns how many.
pub fn write(files: &[Refreshed]) -> Result<usize> {
    let stale: Vec<&Refreshed> = files
        .iter()
        .filter(|f| f.stale().next().is_some())
        .collect();
    for f in &stale {
        crate::write_atomic(&f.path, f.text.as_bytes())?;
    }
    Ok(stale.len())
}

#[cfg(test)]
mod tests;
