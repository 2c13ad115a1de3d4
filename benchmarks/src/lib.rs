//! # terrabench (CLI)
//!
//! The `terrabench` command-line tool. [`run`] executes parsed arguments, so tests drive
//! the CLI in-process; `main.rs` only parses, runs and turns errors into one line on
//! stderr with a non-zero exit.

pub mod cli;
pub mod commands;
pub mod featurize;
mod progress;
pub mod provenance;
pub mod runner;
pub mod task;

use std::io::Write;

pub use cli::Cli;

/// Runs one command, writing its normal output to `out`.
pub fn run(cli: Cli, out: &mut dyn Write) -> anyhow::Result<()> {
    match cli.command {
        cli::Command::Convert(args) => commands::convert::run(&args, out),
        cli::Command::Inspect(args) => commands::inspect::run(&args, out),
        cli::Command::Split(args) => commands::split::run(&args, out),
        cli::Command::Bench(args) => commands::bench::run(&args, out),
        cli::Command::Synth(args) => commands::synth::run(&args, out),
        cli::Command::Audit(args) => commands::audit::run(&args, out),
        cli::Command::Merge(args) => commands::merge::run(&args, out),
        cli::Command::Export(args) => commands::export::run(&args, out),
        cli::Command::Score(args) => commands::score::run(&args, out),
        cli::Command::Leaderboard(args) => commands::leaderboard::run(&args, out),
        cli::Command::Demo(args) => commands::demo::run(&args, out),
    }
}

/// Parses `args` (including the program name) and runs them.
pub fn run_args<I, S>(args: I, out: &mut dyn Write) -> anyhow::Result<()>
where
    I: IntoIterator<Item = S>,
    S: Into<std::ffi::OsString> + Clone,
{
    use clap::Parser;
    let cli = Cli::try_parse_from(args)?;
    run(cli, out)
}
