//! Arguments of the commands on synthetic data: `synth`, `scenes` and `demo`.

use std::path::PathBuf;

use super::shared::{prints, replaces, Force, Json};

/// Arguments of `synth`.
#[derive(Debug, clap::Args)]
pub struct SynthArgs {
    /// Folder to create (bags + labels.csv). Refused if it exists, unless --force.
    #[arg(long)]
    pub out: PathBuf,
    /// `tiny` (3 classes, seconds; for tests), `default` (8 classes, the demo) or
    /// `scenes` (10 terrain mosaics with masks and IMU runs, for `terrabench scenes`).
    #[arg(long, default_value = "default")]
    pub preset: String,
    /// Seed: the same seed gives byte-identical bags.
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
    /// default preset: grow it to at least this many hours of driving (more runs of the
    /// same design, deterministic by seed), to measure scaling.
    #[arg(long, value_name = "H")]
    pub hours: Option<f64>,
    /// `--force`: replace an existing folder of synthetic recordings.
    #[command(flatten)]
    pub force: Force<replaces::Recordings>,
    /// `--json`: a summary on stdout.
    #[command(flatten)]
    pub json: Json<prints::SynthSummary>,
}

/// Arguments of `scenes`.
#[derive(Debug, clap::Args)]
pub struct ScenesArgs {
    /// Folder written by `terrabench synth --preset scenes`.
    pub scenes: PathBuf,
    /// `--json`: every scene's figures.
    #[command(flatten)]
    pub json: Json<prints::ScenesResults>,
}

/// Arguments of `demo`.
#[derive(Debug, clap::Args)]
pub struct DemoArgs {
    /// Output folder: recordings, dataset, split, task, run and board.
    #[arg(long, default_value = "out/demo")]
    pub out: PathBuf,
    /// Synthetic preset (`default`: 8 classes, the demo; `tiny`: seconds, for tests).
    #[arg(long, default_value = "default")]
    pub preset: String,
    /// Neural presets: maximum epochs [default: the demo task's, chosen to finish in
    /// under 10 minutes on 2 cores].
    #[arg(long)]
    pub max_epochs: Option<usize>,
}
