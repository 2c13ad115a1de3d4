//! # terrabench (CLI)
//!
//! The `terrabench` command-line tool. [`run`] executes parsed arguments, so tests drive
//! the CLI in-process; `main.rs` only parses, runs and turns errors into one line on
//! stderr with a non-zero exit.

mod catalogue;
pub mod cli;
pub mod commands;
pub mod featurize;
pub mod printable;
mod progress;
pub mod provenance;
pub mod runner;
pub mod task;
pub mod test_hooks;
#[cfg(test)]
mod testing;

pub use cli::Cli;

pub use commands::{run, run_args};
