//! Arguments of `leaderboard init | submit | reproduce | verify | rescore | baseline |
//! render | doc-tables`.

use std::path::PathBuf;

use clap::Subcommand;

use super::shared::{replaces, BoardTask, Force};

/// Arguments of `leaderboard`.
#[derive(Debug, clap::Args)]
pub struct LeaderboardArgs {
    /// What to do.
    #[command(subcommand)]
    pub action: LeaderboardAction,
}

/// `leaderboard` actions.
#[derive(Debug, Subcommand)]
pub enum LeaderboardAction {
    /// Create a board bound to a task: its truth (dataset, split, windows) always comes
    /// from that task, never from a submission. Submitting needs a board made this way.
    Init(InitArgs),
    /// Re-score a run's prediction files against the board's task and add its entries:
    /// accepted only if the benchmark id matches, every test window is present exactly
    /// once with valid probabilities, and the claimed metrics equal the re-scored ones.
    /// Entries arrive as "re-scored"; the board is rendered afterwards.
    Submit(SubmitArgs),
    /// Re-run entries made by built-in presets from their recipes and check that the new
    /// prediction files are byte-identical: marks them "reproduced" (with the re-measured
    /// latency) or "not reproduced" (with the first differing window).
    Reproduce(ReproduceArgs),
    /// Check a board: its content hash, every level against the reproductions signed by a
    /// listed key, every stored prediction file's hash, every entry's scores re-computed
    /// against the task's truth, the paired comparisons; notes stale files.
    Verify(VerifyArgs),
    /// Add the figures a board predates (metrics added to terrabench since its entries
    /// were scored) from its stored prediction files, re-scored against the task's truth:
    /// no model re-runs and no stored figure changes. Recorded in the board's history;
    /// the board is rendered afterwards. `submit` does the same before it adds entries.
    /// A level record of an older board (one unsigned reproduction) is kept as an unsigned
    /// attempt, and the entry's level becomes what its signed attempts give; a task file
    /// whose text changed (same benchmark id) is recorded again.
    Rescore(VerifyArgs),
    /// Declare (or, with --clear, remove) the board's baseline: the model every other is
    /// compared against at each window length, over their seeds, with Holm-adjusted
    /// p-values. Without one, the reference is the model with the best mean validation
    /// accuracy when every entry reports one, else there are no comparisons; a test figure
    /// never chooses it. Recorded in the board's history; the board is rendered afterwards.
    Baseline(BaselineArgs),
    /// Write the board's README.md and index.html (SVG plots) again; refuses a board that
    /// does not verify (as `verify`).
    Render(RenderArgs),
    /// Make a signing key pair for `reproduce --sign`: NAME.key (secret, unencrypted,
    /// owner-only, never overwritten) and NAME.pub (commit it to the boards' keys folder).
    Keygen(KeygenArgs),
    /// Regenerate the board tables of Markdown documents from the boards: every block
    /// between a line `<!-- board-table: BOARD VIEW -->` and a line `<!-- board-table: end
    /// -->` becomes that view of BOARDS/BOARD/board.json, in the board's own formats; every
    /// other line is kept. Views: presets, per-class, seeds, seeds-cnn, comparisons,
    /// by-window, variants (docs/results.md, "How the figures are made"). An unknown view or
    /// board is an error naming the file and line, and then no file is written.
    DocTables(DocTablesArgs),
}

/// Arguments of `leaderboard init`.
#[derive(Debug, clap::Args)]
pub struct InitArgs {
    /// Board folder to create.
    pub board: PathBuf,
    /// Task file the board is bound to.
    #[arg(long)]
    pub task: PathBuf,
    /// The model the board's comparisons use as their reference (a model name: an entry
    /// name without its seed and window suffixes, e.g. svm-paper001); it can be set later
    /// with `leaderboard baseline`.
    #[arg(long, value_name = "MODEL")]
    pub baseline: Option<String>,
    /// `--force`: replace an existing board with an empty one.
    #[command(flatten)]
    pub force: Force<replaces::Board>,
}

/// Arguments of `leaderboard baseline`.
#[derive(Debug, clap::Args)]
pub struct BaselineArgs {
    /// Board folder.
    pub board: PathBuf,
    /// The model to declare (a model on the board).
    #[arg(required_unless_present = "clear", conflicts_with = "clear")]
    pub model: Option<String>,
    /// Remove the declared baseline instead.
    #[arg(long)]
    pub clear: bool,
    /// `--task`: the task file, if not the board's.
    #[command(flatten)]
    pub task: BoardTask,
}

/// Arguments of `leaderboard submit`.
#[derive(Debug, clap::Args)]
pub struct SubmitArgs {
    /// Run directory (with results.json and predictions/).
    pub run: PathBuf,
    /// Board folder (made by `leaderboard init`). Updated in place: submit to a copy of a
    /// published board (leaderboards/) to try a run.
    #[arg(long)]
    pub board: PathBuf,
    /// `--task`: the task file, if not the board's.
    #[command(flatten)]
    pub task: BoardTask,
    /// Replace entries of the same names already on the board (recorded in its history).
    #[arg(long)]
    pub replace: bool,
}

/// Arguments of `leaderboard reproduce`.
#[derive(Debug, clap::Args)]
pub struct ReproduceArgs {
    /// Board folder.
    pub board: PathBuf,
    /// Entry to reproduce [default: every entry with a recipe].
    #[arg(long)]
    pub entry: Option<String>,
    /// `--task`: the task file, if not the board's.
    #[command(flatten)]
    pub task: BoardTask,
    /// Sign each attempt with this secret key (made by `leaderboard keygen`): only a
    /// signed attempt by a listed key sets the entry's level.
    #[arg(long, value_name = "KEY")]
    pub sign: Option<PathBuf>,
}

/// Arguments of `leaderboard keygen`.
#[derive(Debug, clap::Args)]
pub struct KeygenArgs {
    /// Folder for the key pair (created if missing; keep it outside the repository).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Name of the key pair (its file stem).
    #[arg(long, default_value = "maintainer")]
    pub name: String,
}

/// Arguments of `leaderboard verify` and `leaderboard rescore`.
#[derive(Debug, clap::Args)]
pub struct VerifyArgs {
    /// Board folder.
    pub board: PathBuf,
    /// `--task`: the task file, if not the board's.
    #[command(flatten)]
    pub task: BoardTask,
}

/// Arguments of `leaderboard render`.
#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// Board folder.
    pub board: PathBuf,
    /// `--task`: the task file, if not the board's.
    #[command(flatten)]
    pub task: BoardTask,
}

/// Arguments of `leaderboard doc-tables`.
#[derive(Debug, clap::Args)]
pub struct DocTablesArgs {
    /// Markdown files, or folders whose `.md` files (recursively) are read.
    #[arg(required = true, value_name = "DOCS")]
    pub docs: Vec<PathBuf>,
    /// Folder of the boards the markers name, one sub-folder per board
    /// (BOARDS/BOARD/board.json; each board's content hash and levels are checked).
    #[arg(long, value_name = "BOARDS", default_value = "leaderboards")]
    pub boards: PathBuf,
    /// Folder of the maintainers' public keys that a level above re-scored must be signed
    /// by [default: BOARDS/keys].
    #[arg(long, value_name = "DIR")]
    pub keys: Option<PathBuf>,
    /// Write nothing: list the blocks that differ from their boards (file, line, board and
    /// view, the first differing line) and exit non-zero when any does.
    #[arg(long)]
    pub check: bool,
}
