//! `convert`'s arguments: the source layouts and their options.

use std::path::PathBuf;

use clap::builder::PossibleValue;
use clap::ValueEnum;
use terrabench_dataset::importers::{detect, Importer, IMPORTERS};

use super::shared::{prints, replaces, Force, Json};

/// `convert --format`: `auto` or one of the importers of
/// [`terrabench_dataset::importers::IMPORTERS`], so the values and their help are exactly
/// the importers that exist.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SourceFormat(pub Option<&'static Importer>);

impl ValueEnum for SourceFormat {
    fn value_variants<'a>() -> &'a [Self] {
        static ALL: std::sync::OnceLock<Vec<SourceFormat>> = std::sync::OnceLock::new();
        ALL.get_or_init(|| {
            std::iter::once(SourceFormat(None))
                .chain(IMPORTERS.iter().map(|i| SourceFormat(Some(i))))
                .collect()
        })
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(match self.0 {
            None => PossibleValue::new("auto").help(detect::auto_help()),
            Some(i) => PossibleValue::new(i.name).help(i.help),
        })
    }
}

/// Arguments of `convert`.
#[derive(Debug, clap::Args)]
pub struct ConvertArgs {
    /// Source folder with the recordings.
    pub src: PathBuf,
    /// Layout of the source: `auto` recognises the files of the formats it names by their
    /// first bytes; folders of CSV runs, images or spectra need their format named.
    #[arg(long, value_enum, default_value = "auto")]
    pub format: SourceFormat,
    /// Dataset folder to create. Refused if it exists, unless --force.
    #[arg(long)]
    pub out: PathBuf,
    /// Dataset name stored in the manifest [default: the source folder's name].
    #[arg(long)]
    pub name: Option<String>,
    /// Dataset version stored in the manifest; bump it when the source data changes.
    #[arg(long, default_value = "1.0.0")]
    pub dataset_version: String,
    /// `--force`: replace an existing dataset.
    #[command(flatten)]
    pub force: Force<replaces::Dataset>,
    /// csv-runs: convert the complete runs and record runs that lack a partner file as
    /// skipped in the manifest, instead of failing; a class folder left without a complete
    /// run is skipped (with a warning) too.
    #[arg(long)]
    pub skip_incomplete: bool,
    /// csv-runs / image-folder: import only these class folders (comma-separated).
    #[arg(long, value_delimiter = ',', value_name = "CLASS,...")]
    pub classes: Option<Vec<String>>,
    /// csv-runs / image-folder: leave this class folder out (repeatable); recorded as
    /// skipped in the manifest.
    #[arg(long, value_name = "CLASS")]
    pub exclude_class: Vec<String>,
    /// ros1-bag: import the complete messages of a bag that is cut off (e.g. the robot lost
    /// power) instead of refusing it; what was lost is warned and kept in dataset.json.
    #[arg(long)]
    pub salvage: bool,
    /// mcap / ros1-bag / per-sample: labels CSV. bags: `bag,start_s,end_s,terrain` (bag = path relative to SRC,
    /// seconds from the bag's first stamp, interval [start_s, end_s)). Unlabelled time stays
    /// unlabelled.
    #[arg(long, conflicts_with = "label")]
    pub labels: Option<PathBuf>,
    /// mcap / ros1-bag: label every bag with this class over its whole duration.
    #[arg(long)]
    pub label: Option<String>,
    /// image-folder: cut every image into COLSxROWS tiles (e.g. 4x3, paper 004), stored as PNG.
    #[arg(long, value_name = "COLSxROWS")]
    pub tiles: Option<String>,
    /// per-sample: IMU sampling rate of the `_imu.npy` rows [default: 50 Hz, paper 004].
    #[arg(long)]
    pub imu_rate_hz: Option<f64>,
    /// envi-sli: metadata column holding the class [default: LEVEL_3].
    #[arg(long)]
    pub class_column: Option<String>,
    /// envi-sli: drop metadata rows where COLUMN equals VALUE (repeatable), e.g.
    /// `--exclude LEVEL_4=simulated`.
    #[arg(long, value_name = "COLUMN=VALUE")]
    pub exclude: Vec<String>,
    /// envi-sli: drop classes with fewer spectra than this (listed as skipped) [default: 0].
    #[arg(long)]
    pub min_per_class: Option<usize>,
    /// mcap / ros1-bag: TOML overrides: `time = "header"|"log"` and `[[topic]]` entries
    /// with `topic`, `sensor` (imu, wheel, odometry, spectrum, image, ignore) and `time`;
    /// ros1-bag also `fields = ["left.current", ...]`: the numeric fields a message of
    /// another type stores as sensor wheel (default: all its numeric scalars).
    #[arg(long)]
    pub topics: Option<PathBuf>,
    /// Any format: leave the recording ID out (repeatable), e.g. a copy of another
    /// recording that `inspect` lists as sharing raw samples; `ID=WHY` records why in
    /// dataset.json (`import.excluded_recordings`).
    #[arg(long, value_name = "ID[=WHY]")]
    pub exclude_recording: Vec<String>,
    /// `--json`: a summary on stdout.
    #[command(flatten)]
    pub json: Json<prints::ConvertSummary>,
}
