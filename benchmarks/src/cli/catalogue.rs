//! Arguments of the catalogue commands: `datasets` (what the catalogue offers) and
//! `fetch` (download, verify, cache and convert one of its datasets).

use std::path::PathBuf;

use super::shared::{prints, replaces, Force, Json};

/// Arguments of `datasets`.
#[derive(Debug, clap::Args)]
pub struct DatasetsArgs {
    /// `--json`: the catalogue as JSON.
    #[command(flatten)]
    pub json: Json<prints::Catalogue>,
}

/// Arguments of `fetch`.
#[derive(Debug, clap::Args)]
pub struct FetchArgs {
    /// Catalogue name of the dataset (`terrabench datasets` lists them).
    pub name: String,
    /// Write the dataset here [default: the cache, TERRABENCH_HOME/datasets/NAME-VERSION,
    /// where task files naming the dataset find it]. Refused if it exists, unless --force.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Read the files from BASE instead of the source: a URL, or a folder laid out like
    /// the source's tree (paths relative to the repository root, e.g.
    /// `data/vulpi/CONCRETE/imu_1.csv`), for offline sites and tests [default:
    /// TERRABENCH_MIRROR/OWNER/REPO when that is set, a mirror of several sources].
    #[arg(long, value_name = "BASE")]
    pub mirror: Option<String>,
    /// Parallel downloads.
    #[arg(long, default_value_t = 4)]
    pub jobs: usize,
    /// `--force`: replace `--out` (or reconvert the cached dataset).
    #[command(flatten)]
    pub force: Force<replaces::Fetched>,
    /// `--json`: a summary on stdout.
    #[command(flatten)]
    pub json: Json<prints::FetchSummary>,
}
