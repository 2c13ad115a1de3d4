//! One module per subcommand, and [`run`], which dispatches parsed arguments to them.

use std::io::Write;

use crate::cli::Command;

pub mod audit;
pub mod bench;
pub mod catalogue;
pub mod convert;
pub mod demo;
pub mod export;
pub mod inspect;
pub mod leaderboard;
pub mod merge;
pub mod scenes;
pub mod score;
pub mod slurm;
pub mod split;
pub mod synth;

/// Runs one command, writing its normal output to `out`.
pub fn run(cli: crate::cli::Cli, out: &mut dyn Write) -> anyhow::Result<()> {
    terrabench_core::budget::set_max_memory(cli.max_memory);
    crate::test_hooks::install();
    let done = match cli.command {
        Command::Datasets(args) => catalogue::list(&args, out),
        Command::Fetch(args) => catalogue::fetch(&args, out),
        Command::Convert(args) => convert::run(&args, out),
        Command::Inspect(args) => inspect::run(&args, out),
        Command::Split(args) => split::run(&args, out),
        Command::Bench(args) => bench::run(&args, out),
        Command::Synth(args) => synth::run(&args, out),
        Command::Scenes(args) => scenes::run(&args, out),
        Command::Audit(args) => audit::run(&args, out),
        Command::Merge(args) => merge::run(&args, out),
        Command::Slurm(args) => slurm::run(&args, out),
        Command::Export(args) => export::run(&args, out),
        Command::Score(args) => score::run(&args, out),
        Command::Leaderboard(args) => leaderboard::run(&args, out),
        Command::Demo(args) => demo::run(&args, out),
    };
    // A refusal explains itself; a finished command over its budget says so.
    if let (Ok(()), Some(warning)) = (&done, terrabench_core::budget::overrun_warning()) {
        eprintln!("warning: {warning}");
    }
    done
}

/// Parses `args` (including the program name) and runs them.
pub fn run_args<I, S>(args: I, out: &mut dyn Write) -> anyhow::Result<()>
where
    I: IntoIterator<Item = S>,
    S: Into<std::ffi::OsString> + Clone,
{
    let cli = crate::cli::Cli::parse_args(args)?;
    run(cli, out)
}

/// Writes `value` as pretty JSON and a newline.
pub(crate) fn print_json<T: serde::Serialize>(
    out: &mut dyn Write,
    value: &T,
) -> anyhow::Result<()> {
    serde_json::to_writer_pretty(&mut *out, value)?;
    writeln!(out)?;
    Ok(())
}

/// `n` and the noun, singular or plural: "1 recording", "3 recordings", "2 classes".
pub(crate) fn count(n: usize, noun: &str) -> String {
    match (n, noun.ends_with('s')) {
        (1, _) => format!("1 {noun}"),
        (_, true) => format!("{n} {noun}es"),
        (_, false) => format!("{n} {noun}s"),
    }
}
