//! `convert`'s arguments: the source layouts and their options.

use std::path::PathBuf;

use clap::ValueEnum;

use super::shared::{prints, replaces, Force, Json};

/// Source layouts `convert` understands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SourceFormat {
    /// Detect a bag source by its magic bytes: `.bag` files (ROS 1) or `.mcap` files
    /// (ROS 2), one file or a folder of them. Other layouts need their --format.
    Auto,
    /// Run folders `SRC/<CLASS>/imu_<run>.csv` + `pro_<run>.csv` (paper 001, BorealTC).
    CsvRuns,
    /// ROS 2 bags in MCAP storage (CDR): one `.mcap` file or a folder searched recursively.
    Mcap,
    /// ROS 1 bags (format 2.0; chunks uncompressed, bz2 or lz4): one `.bag` file or a folder
    /// searched recursively. Messages are decoded from the definitions the bag carries.
    #[value(name = "ros1-bag")]
    Ros1Bag,
    /// USGS Spectral Library 7 ASCII files (`splib07a_*_AREF.txt` + wavelength file).
    UsgsAscii,
    /// ENVI spectral library (`spectra.sli` + `.hdr`) with a metadata CSV (`spectra.csv`).
    EnviSli,
    /// Image folders `SRC/<CLASS>/*.png|jpg` (or images directly in SRC, class = stem).
    ImageFolder,
    /// Paper 004's per-sample layout: `NNNNNNN_img.jpg`, `_spec.npy`, `_imu.npy` + labels.csv.
    PerSample,
}

/// Arguments of `convert`.
#[derive(Debug, clap::Args)]
pub struct ConvertArgs {
    /// Source folder with the recordings.
    pub src: PathBuf,
    /// Layout of the source: `auto` recognises ROS 1 bags and MCAP files by their first
    /// bytes; folders of CSV runs, images or spectra need their format named.
    #[arg(long, value_enum, default_value_t = SourceFormat::Auto)]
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
    /// Convert the complete runs and record runs that lack a partner file as skipped in
    /// the manifest, instead of failing; a class folder left without a complete run is
    /// skipped (with a warning) too.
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
    /// envi-sli: metadata column holding the class (e.g. LEVEL_3).
    #[arg(long, default_value = "LEVEL_3")]
    pub class_column: String,
    /// envi-sli: drop metadata rows where COLUMN equals VALUE (repeatable), e.g.
    /// `--exclude LEVEL_4=simulated`.
    #[arg(long, value_name = "COLUMN=VALUE")]
    pub exclude: Vec<String>,
    /// envi-sli: drop classes with fewer spectra than this (listed as skipped).
    #[arg(long, default_value_t = 0)]
    pub min_per_class: usize,
    /// mcap / ros1-bag: TOML overrides: `time = "header"|"log"` and `[[topic]]` entries
    /// with `topic`, `sensor` (imu, wheel, odometry, spectrum, image, ignore) and `time`;
    /// ros1-bag also `fields = ["left.current", ...]`: the numeric fields a message of
    /// another type stores as sensor wheel (default: all its numeric scalars).
    #[arg(long)]
    pub topics: Option<PathBuf>,
    /// `--json`: a summary on stdout.
    #[command(flatten)]
    pub json: Json<prints::ConvertSummary>,
}
