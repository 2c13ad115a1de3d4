//! `terrabench` binary: parse, run, and report failure as one line on stderr.

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = terrabench::Cli::parse();
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    match terrabench::run(cli, &mut out) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // `{:#}` joins the context chain with ": " on one line.
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
