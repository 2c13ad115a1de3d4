//! Arguments of the commands around a task's runs besides `bench`: `audit`, `export`,
//! `score` (external predictions) and `merge` (shards).

use std::path::PathBuf;

use clap::builder::PossibleValue;
use clap::ValueEnum;
use terrabench_models::presets::FeatureKind;

use super::shared::{prints, replaces, Force, Json, WindowChoice};

/// Arguments of `audit`.
#[derive(Debug, clap::Args)]
pub struct AuditArgs {
    /// Task file.
    pub task: PathBuf,
    /// `--json`: the report as JSON.
    #[command(flatten)]
    pub json: Json<prints::AuditReport>,
}

/// Arguments of `export`.
#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    /// Task file.
    pub task: PathBuf,
    /// Folder to write: fold-<k>/{train,validation,test}.parquet and task.json. Refused if
    /// it exists, unless --force.
    #[arg(long)]
    pub out: PathBuf,
    /// `raw` (every sensor channel as a fixed-size list at its native rate) or a feature
    /// extractor's rows.
    #[arg(long, default_value = "raw")]
    pub features: FeaturesArg,
    /// `--window-s`: which of the task's window lengths.
    #[command(flatten)]
    pub window: WindowChoice,
    /// `--force`: replace an existing export.
    #[command(flatten)]
    pub force: Force<replaces::Export>,
    /// `--json`: task.json and the export's size and time.
    #[command(flatten)]
    pub json: Json<prints::ExportSummary>,
}

/// Arguments of `score`.
#[derive(Debug, clap::Args)]
pub struct ScoreArgs {
    /// Task file the predictions were made for.
    pub task: PathBuf,
    /// Prediction file (.parquet or .csv): window_id, fold, then p_<class> columns or a
    /// `predicted` class name (docs/external.md).
    #[arg(long)]
    pub predictions: PathBuf,
    /// Run directory to write (results.json, the prediction file, run.json); submit it
    /// with `leaderboard submit`.
    #[arg(long, value_name = "RUN_DIR")]
    pub out: PathBuf,
    /// Entry name [default: the file's model metadata, else its file stem].
    #[arg(long)]
    pub name: Option<String>,
    /// `--window-s`: which of the task's window lengths the predictions are for.
    #[command(flatten)]
    pub window: WindowChoice,
    /// `--force`: replace an existing run directory.
    #[command(flatten)]
    pub force: Force<replaces::RunDir>,
    /// `--json`: results.json.
    #[command(flatten)]
    pub json: Json<prints::ScoreResults>,
}

/// Arguments of `merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// Shard run directories (`bench TASK --shard i/n --out DIR`), every shard once.
    #[arg(required = true)]
    pub runs: Vec<PathBuf>,
    /// Run directory to write.
    #[arg(long)]
    pub out: PathBuf,
    /// `--force`: replace an existing run directory.
    #[command(flatten)]
    pub force: Force<replaces::RunDir>,
}

/// `export --features`: `raw` or one of the extractors of [`FeatureKind::computable`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FeaturesArg(pub Option<FeatureKind>);

impl ValueEnum for FeaturesArg {
    fn value_variants<'a>() -> &'a [Self] {
        static ALL: std::sync::OnceLock<Vec<FeaturesArg>> = std::sync::OnceLock::new();
        ALL.get_or_init(|| {
            std::iter::once(FeaturesArg(None))
                .chain(FeatureKind::computable().map(|k| FeaturesArg(Some(k))))
                .collect()
        })
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(match self.0 {
            None => PossibleValue::new("raw").help("every sensor channel at its native rate"),
            Some(k) => PossibleValue::new(k.name()),
        })
    }
}
