//! The importer contract: what every source format declares ([`Importer`]: its name, how
//! it is detected, which `convert` flags it takes, whether it streams) and the one shape
//! every importer has: it writes the dataset through a staged
//! [`terrabench_core::output::Output`] and returns the manifest it published.
//!
//! Why that shape: the bag and CSV importers stream (a few recordings decoded at a time,
//! their rows written to the shards as they go, memory flat in the number of recordings),
//! so they must hold the output; the in-memory importers (spectral libraries, image
//! folders, the per-sample layout) build their tables and hand them to
//! [`crate::write_dataset_into`], which writes through the same output. A streaming
//! source returned to the caller instead would make every in-memory importer pretend to
//! stream, and every caller drive the writers. So `convert` needs no per-format code:
//! it picks the importer ([`super::IMPORTERS`], or [`super::detect::detect`] for `--format
//! auto`), lets [`check_flags`] refuse flags the importer does not take, and calls it.

use std::path::{Path, PathBuf};

use super::classes::ClassSelection;
use super::tiling::Tiling;
use super::Imported;
use crate::error::{Error, Result};
use crate::manifest::Manifest;
use terrabench_core::output::Output;
use terrabench_core::progress::Progress;

/// A `convert` flag that only some importers take.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImportFlag {
    /// `--skip-incomplete`: convert what is complete, list the rest as skipped.
    SkipIncomplete,
    /// `--classes`: import only these class folders.
    Classes,
    /// `--exclude-class`: leave a class folder out.
    ExcludeClass,
    /// `--salvage`: import the complete part of a cut-off file.
    Salvage,
    /// `--labels`: a labels CSV.
    Labels,
    /// `--label`: one class over every recording.
    Label,
    /// `--topics`: which topic is which sensor.
    Topics,
    /// `--tiles`: cut images into tiles.
    Tiles,
    /// `--imu-rate-hz`: the rate of IMU rows that carry no time.
    ImuRateHz,
    /// `--class-column`: the metadata column holding the class.
    ClassColumn,
    /// `--exclude`: drop metadata rows by value.
    Exclude,
    /// `--min-per-class`: drop small classes.
    MinPerClass,
}

impl ImportFlag {
    /// Every flag, in `convert --help` order.
    pub const ALL: [ImportFlag; 12] = [
        ImportFlag::SkipIncomplete,
        ImportFlag::Classes,
        ImportFlag::ExcludeClass,
        ImportFlag::Salvage,
        ImportFlag::Labels,
        ImportFlag::Label,
        ImportFlag::Topics,
        ImportFlag::Tiles,
        ImportFlag::ImuRateHz,
        ImportFlag::ClassColumn,
        ImportFlag::Exclude,
        ImportFlag::MinPerClass,
    ];

    /// The flag as written on the command line.
    pub fn flag(self) -> &'static str {
        match self {
            ImportFlag::SkipIncomplete => "--skip-incomplete",
            ImportFlag::Classes => "--classes",
            ImportFlag::ExcludeClass => "--exclude-class",
            ImportFlag::Salvage => "--salvage",
            ImportFlag::Labels => "--labels",
            ImportFlag::Label => "--label",
            ImportFlag::Topics => "--topics",
            ImportFlag::Tiles => "--tiles",
            ImportFlag::ImuRateHz => "--imu-rate-hz",
            ImportFlag::ClassColumn => "--class-column",
            ImportFlag::Exclude => "--exclude",
            ImportFlag::MinPerClass => "--min-per-class",
        }
    }
}

/// Everything `convert` can ask of an importer. Each importer reads the fields of the
/// flags it declares ([`Importer::flags`]) and the name and version; [`check_flags`]
/// refuses a request that sets any other.
#[derive(Debug, Clone, Default)]
pub struct ImportOptions {
    /// Dataset name written to the manifest.
    pub name: String,
    /// Dataset version written to the manifest.
    pub version: String,
    /// [`ImportFlag::SkipIncomplete`].
    pub skip_incomplete: bool,
    /// [`ImportFlag::Classes`] (`only`) and [`ImportFlag::ExcludeClass`] (`exclude`).
    pub classes: ClassSelection,
    /// [`ImportFlag::Salvage`].
    pub salvage: bool,
    /// [`ImportFlag::Labels`].
    pub labels: Option<PathBuf>,
    /// [`ImportFlag::Label`].
    pub label: Option<String>,
    /// [`ImportFlag::Topics`].
    pub topics: Option<PathBuf>,
    /// [`ImportFlag::Tiles`].
    pub tiles: Option<Tiling>,
    /// [`ImportFlag::ImuRateHz`].
    pub imu_rate_hz: Option<f64>,
    /// [`ImportFlag::ClassColumn`].
    pub class_column: Option<String>,
    /// [`ImportFlag::Exclude`]: `(column, value)` pairs.
    pub exclude: Vec<(String, String)>,
    /// [`ImportFlag::MinPerClass`].
    pub min_per_class: Option<usize>,
}

impl ImportOptions {
    /// Options with a name and version and no flag set.
    pub fn new(name: impl Into<String>, version: impl Into<String>) -> Self {
        ImportOptions {
            name: name.into(),
            version: version.into(),
            ..Default::default()
        }
    }

    /// Whether the request sets `flag`.
    pub fn sets(&self, flag: ImportFlag) -> bool {
        match flag {
            ImportFlag::SkipIncomplete => self.skip_incomplete,
            ImportFlag::Classes => self.classes.only.is_some(),
            ImportFlag::ExcludeClass => !self.classes.exclude.is_empty(),
            ImportFlag::Salvage => self.salvage,
            ImportFlag::Labels => self.labels.is_some(),
            ImportFlag::Label => self.label.is_some(),
            ImportFlag::Topics => self.topics.is_some(),
            ImportFlag::Tiles => self.tiles.is_some(),
            ImportFlag::ImuRateHz => self.imu_rate_hz.is_some(),
            ImportFlag::ClassColumn => self.class_column.is_some(),
            ImportFlag::Exclude => !self.exclude.is_empty(),
            ImportFlag::MinPerClass => self.min_per_class.is_some(),
        }
    }
}

/// How files of a format are recognised by their first bytes (`--format auto`).
#[derive(Debug, Clone, Copy)]
pub struct Magic {
    /// The bytes such a file starts with.
    pub bytes: &'static [u8],
    /// The extension of such files in a folder, without the dot.
    pub extension: &'static str,
    /// Such a file in words, with an article (`a ROS 1 bag`).
    pub noun: &'static str,
    /// What identifies it, in words (`#ROSBAG V2.0`).
    pub detail: &'static str,
    /// Other versions of the container that are recognised but not read: the prefix
    /// they share with [`Magic::bytes`] (the version follows it, up to a newline) and
    /// what to do with such a file.
    pub other_versions: Option<(&'static [u8], &'static str)>,
}

/// Reads a source into a staged dataset and publishes it: (source, options, output,
/// progress) → the published manifest.
pub type ImportFn = fn(&Path, &ImportOptions, Output, &dyn Progress) -> Result<Manifest>;

/// One source format: how `convert` names, detects, checks and runs it.
#[derive(Clone, Copy)]
pub struct Importer {
    /// The `--format` value, also the manifest's `import.format`.
    pub name: &'static str,
    /// One line for `convert --help`: the layout it reads.
    pub help: &'static str,
    /// The flags it takes beyond the name and version.
    pub flags: &'static [ImportFlag],
    /// How its files are detected by `--format auto`; `None`: it must be named.
    pub magic: Option<Magic>,
    /// Whether it writes a few recordings at a time (memory flat in the recordings) or
    /// holds the whole source's values before writing.
    pub streams: bool,
    /// Runs it.
    pub import: ImportFn,
}

impl std::fmt::Debug for Importer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Importer")
            .field("name", &self.name)
            .finish()
    }
}

impl PartialEq for Importer {
    fn eq(&self, other: &Importer) -> bool {
        self.name == other.name
    }
}

impl Eq for Importer {}

/// Writes what an in-memory importer built into `output` and publishes it
/// ([`crate::write_dataset_into`]): how those importers end.
pub(crate) fn write_imported(imported: Imported, output: Output) -> Result<Manifest> {
    crate::store::write_dataset_into(output, imported.manifest, &imported.tables)
}

/// The importer named `name` (a `--format` value).
pub fn importer(name: &str) -> Option<&'static Importer> {
    super::IMPORTERS.iter().find(|i| i.name == name)
}

/// Refuses a request that sets a flag `importer` does not take, naming the flag, the
/// formats that take it and the one in use.
pub fn check_flags(importer: &Importer, opts: &ImportOptions) -> Result<()> {
    for flag in ImportFlag::ALL {
        if opts.sets(flag) && !importer.flags.contains(&flag) {
            let takers: Vec<&str> = super::IMPORTERS
                .iter()
                .filter(|i| i.flags.contains(&flag))
                .map(|i| i.name)
                .collect();
            return Err(Error::Usage(format!(
                "{} applies to --format {} only (this source is read as --format {})",
                flag.flag(),
                takers.join(", "),
                importer.name
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::importers::IMPORTERS;

    #[test]
    fn names_are_unique_and_every_flag_has_a_taker() {
        for (i, a) in IMPORTERS.iter().enumerate() {
            assert!(
                IMPORTERS[i + 1..].iter().all(|b| b.name != a.name),
                "{}",
                a.name
            );
            assert_eq!(importer(a.name), Some(a));
        }
        for flag in ImportFlag::ALL {
            assert!(
                IMPORTERS.iter().any(|i| i.flags.contains(&flag)),
                "{} is taken by no importer",
                flag.flag()
            );
        }
    }

    #[test]
    fn a_flag_of_another_format_is_refused_by_name() {
        let csv = importer("csv-runs").unwrap();
        let mut opts = ImportOptions::new("d", "1");
        assert!(check_flags(csv, &opts).is_ok());
        opts.salvage = true;
        let e = check_flags(csv, &opts).unwrap_err().to_string();
        assert_eq!(
            e,
            "--salvage applies to --format mcap, ros1-bag only (this source is read as --format \
             csv-runs)"
        );
        opts.salvage = false;
        opts.labels = Some("l.csv".into());
        let e = check_flags(csv, &opts).unwrap_err().to_string();
        assert!(
            e.starts_with("--labels applies to --format mcap, ros1-bag, per-sample only"),
            "{e}"
        );
    }
}
