//! # terrabench-dataset
//!
//! The first stage of terrabench: robot recordings become a versioned dataset folder
//! (format v2: `dataset.json` + one Parquet shard per sensor at its native rate, each
//! recording in row groups of its own, indexed in the manifest), fixed
//! split files assign its segments to train / validation / test per fold, and windows are
//! cut from those segments for feature extraction.
//!
//! A folder of CSV runs (`vulpi-runs/<CLASS>/imu_N.csv` + `pro_N.csv`, as `terrabench fetch
//! vulpi` downloads them) through every stage:
//!
//! ```no_run
//! use terrabench_core::output::{Output, OutputKind};
//! use terrabench_core::NoProgress;
//! use terrabench_dataset::{importers, splits, Dataset};
//! use terrabench_dataset::windows::{Balancing, WindowPlan, WindowSpec};
//! use terrabench_dataset::SensorKind;
//! # fn main() -> terrabench_dataset::Result<()> {
//! let opts = importers::CsvRunsOptions {
//!     name: "vulpi".into(),
//!     version: "1".into(),
//!     skip_incomplete: false,
//!     classes: Default::default(),
//! };
//! let output = Output::begin("vulpi-ds".as_ref(), OutputKind::Dataset, &[], false)?;
//! importers::import_csv_runs("vulpi-runs".as_ref(), &opts, output, &NoProgress)?;
//!
//! let ds = Dataset::open("vulpi-ds".as_ref())?;
//! let params = splits::SplitParams {
//!     protocol: splits::Protocol::Partition { partition_s: 5.0 },
//!     folds: 5,
//!     seed: 21,
//!     validation_fraction: 0.1,
//! };
//! let shared = terrabench_dataset::duplicates::scan(&ds).pairs;
//! let split = splits::make_split(&ds.manifest, &params, &shared)?;
//! let all: Vec<_> = split.folds.iter().flat_map(|f| f.test.clone()).collect();
//! let plan = WindowPlan::new(&ds, &WindowSpec::from_seconds(1.7, 0.1, Balancing::PerClass), &all)?;
//! let train = plan.extract(&ds, &split.folds[0].train, &[SensorKind::Imu, SensorKind::Wheel])?;
//! for i in 0..train.len() {
//!     let imu = train.samples(i, 0);
//!     let _wx: &[f32] = imu.channel(0);
//! }
//! # Ok(()) }
//! ```

pub(crate) mod assembly;
pub mod catalogue;
pub mod duplicates;
pub mod error;
pub mod exclusion;
pub mod importers;
pub mod inspect;
pub mod manifest;
pub mod rates;
pub mod ros2;
pub mod shards;
pub mod splits;
pub mod store;
pub mod synth;
pub mod time;
pub mod windows;

pub use error::{Error, Result};
pub use manifest::{Manifest, SensorKind};
pub use shards::SensorTable;
pub use store::{write_dataset, write_dataset_into, Dataset};
