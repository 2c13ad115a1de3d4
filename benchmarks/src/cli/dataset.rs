//! Arguments of the dataset commands besides `convert`: `inspect` and `split`.

use std::path::PathBuf;

use clap::ValueEnum;

use super::shared::{prints, replaces, Force, Json};

/// Arguments of `inspect`.
#[derive(Debug, clap::Args)]
pub struct InspectArgs {
    /// Dataset folder (made by `convert`).
    pub dataset: PathBuf,
    /// `--json`: the summary as JSON.
    #[command(flatten)]
    pub json: Json<prints::InspectSummary>,
}

/// Split protocols.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ProtocolArg {
    /// Paper 001: recordings cut into non-overlapping partitions of --partition-s seconds,
    /// stratified k-fold over partitions.
    Partition,
    /// Whole recordings as groups, stratified group k-fold: no run is ever on two sides.
    Grouped,
}

/// Arguments of `split`.
#[derive(Debug, clap::Args)]
pub struct SplitArgs {
    /// Dataset folder (made by `convert`).
    pub dataset: PathBuf,
    /// Split protocol.
    #[arg(long, value_enum, default_value = "partition")]
    pub protocol: ProtocolArg,
    /// Partition length in seconds (partition protocol).
    #[arg(long, default_value_t = 5.0)]
    pub partition_s: f64,
    /// Number of folds.
    #[arg(long, default_value_t = 5)]
    pub folds: usize,
    /// Seed of the split's random generator (SplitMix64; same seed, same file everywhere).
    #[arg(long, default_value_t = 21)]
    pub seed: u64,
    /// Fraction of each fold's training side, per class, set aside as whole partitions
    /// (or recordings) for validation.
    #[arg(long, default_value_t = 0.1)]
    pub validation_fraction: f64,
    /// Split file to write. Refused if it exists, unless --force.
    #[arg(long)]
    pub out: PathBuf,
    /// `--force`: replace an existing split file.
    #[command(flatten)]
    pub force: Force<replaces::SplitFile>,
    /// `--json`: a summary on stdout.
    #[command(flatten)]
    pub json: Json<prints::SplitSummary>,
}
