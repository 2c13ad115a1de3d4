//! One module per subcommand.

pub mod audit;
pub mod bench;
mod bench_unsupervised;
pub mod convert;
pub mod demo;
pub mod inspect;
pub mod leaderboard;
pub mod merge;
mod run_task;
pub mod split;
pub mod synth;

/// Writes `value` as pretty JSON and a newline.
pub(crate) fn print_json<T: serde::Serialize>(
    out: &mut dyn std::io::Write,
    value: &T,
) -> anyhow::Result<()> {
    serde_json::to_writer_pretty(&mut *out, value)?;
    writeln!(out)?;
    Ok(())
}
