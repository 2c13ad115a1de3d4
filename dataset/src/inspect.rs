//! `terrabench inspect`: what a dataset holds: classes, recordings, per-sensor rates,
//! channels, samples, duration per class, and gaps (an interval longer than 1.5× the
//! nominal period).

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;

use crate::duplicates::{Scanner, SharedRecordings};
use crate::error::{Error, Result};
use crate::manifest::{Channel, ListSpec, Manifest, SensorKind, SensorSpec, Skipped};
use crate::store::Dataset;
use crate::time::ns_to_seconds;

/// An interval between consecutive samples longer than this many nominal periods is a gap.
pub const GAP_FACTOR: f64 = 1.5;

/// Summary of one class.
#[derive(Debug, Clone, Serialize)]
pub struct ClassSummary {
    /// Class name.
    pub class: String,
    /// Recordings with time labelled with this class.
    pub recordings: usize,
    /// Labelled time (s).
    pub duration_s: f64,
}

/// Gaps of one sensor (in one recording, or over the dataset).
#[derive(Debug, Clone, Default, Serialize)]
pub struct Gaps {
    /// Number of intervals longer than [`GAP_FACTOR`] nominal periods.
    pub count: usize,
    /// Time missing beyond one period, summed over the gaps (s).
    pub missing_s: f64,
    /// Longest interval between two samples (s).
    pub longest_interval_s: f64,
}

/// Summary of one sensor over the dataset.
#[derive(Debug, Clone, Serialize)]
pub struct SensorSummary {
    /// Sensor kind.
    pub kind: SensorKind,
    /// Nominal rate from the manifest (Hz).
    pub nominal_rate_hz: f64,
    /// Rate from the median sample interval over all recordings (Hz).
    pub measured_rate_hz: f64,
    /// Channels and units.
    pub channels: Vec<Channel>,
    /// List columns (spectra).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub lists: Vec<ListSpec>,
    /// Wavelength range of the lists (nm), for spectra.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wavelength_range_nm: Option<(f32, f32)>,
    /// True when samples are encoded images.
    pub images: bool,
    /// Samples over all recordings.
    pub samples: usize,
    /// Gaps over all recordings.
    pub gaps: Gaps,
}

/// Summary of one recording.
#[derive(Debug, Clone, Serialize)]
pub struct RecordingSummary {
    /// Recording id.
    pub id: String,
    /// Classes labelling it.
    pub classes: Vec<String>,
    /// Duration (s).
    pub duration_s: f64,
    /// Samples per sensor.
    pub samples: BTreeMap<SensorKind, usize>,
    /// Gaps per sensor.
    pub gaps: BTreeMap<SensorKind, Gaps>,
}

/// Everything `inspect` reports.
#[derive(Debug, Clone, Serialize)]
pub struct Inspection {
    /// Dataset name.
    pub name: String,
    /// Dataset version.
    pub version: String,
    /// Manifest content hash.
    pub content_hash: String,
    /// Per class.
    pub classes: Vec<ClassSummary>,
    /// Per sensor.
    pub sensors: Vec<SensorSummary>,
    /// Per recording.
    pub recordings: Vec<RecordingSummary>,
    /// Files the importer left out.
    pub skipped: Vec<Skipped>,
    /// Pairs of recordings that share raw samples ([`crate::duplicates`]): copies a split
    /// keeps on one side of every fold, or that `convert --exclude-recording` drops.
    pub shared_content: Vec<SharedRecordings>,
}

/// Computes the inspection summary of the dataset at `root` one recording at a time:
/// the manifest ([`Dataset::open_manifest`]: shard sizes, checksums, row-group index),
/// then each recording ([`Dataset::load_recordings`], checked against the manifest as
/// [`Dataset::open`] checks it) fed to an [`Inspector`] and to the duplicate detector
/// ([`Scanner`]). Memory: the manifest, one recording, per sensor the distinct sample
/// intervals (for the median rate) and the detector's kept blocks, never the dataset.
pub fn inspect(root: &Path) -> Result<Inspection> {
    let manifest = Dataset::open_manifest(root)?;
    let mut inspector = Inspector::new(&manifest);
    let mut scanner = Scanner::new(&manifest);
    Dataset::each_recording(root, &manifest, &|_| true, false, |part, _| {
        let part = part?;
        inspector.add(part);
        scanner.add(part);
        Ok::<(), Error>(())
    })?;
    let mut report = inspector.finish();
    report.shared_content = scanner
        .finish()
        .pairs
        .iter()
        .map(|p| SharedRecordings::new(&manifest, p))
        .collect();
    Ok(report)
}

/// The inspection summary built recording by recording: [`Inspector::add`] each part of
/// the dataset (stamps are enough), then [`Inspector::finish`]. Fed every recording
/// once, in manifest order, it gives what the whole dataset gives.
pub struct Inspector<'m> {
    manifest: &'m Manifest,
    recordings: Vec<RecordingSummary>,
    sensors: Vec<SensorTally>,
}

/// What is kept of one sensor between recordings.
#[derive(Default)]
struct SensorTally {
    samples: usize,
    gaps: Gaps,
    /// How often each sample interval (ns) occurs: the median of every interval without
    /// holding them all.
    intervals: BTreeMap<i64, u64>,
    count: u64,
}

impl<'m> Inspector<'m> {
    /// An inspector of the dataset of `manifest`, nothing added yet.
    pub fn new(manifest: &'m Manifest) -> Self {
        Inspector {
            manifest,
            recordings: recording_summaries(manifest),
            sensors: manifest
                .sensors
                .iter()
                .map(|_| SensorTally::default())
                .collect(),
        }
    }

    /// Adds the recordings `part` holds (a [`Dataset`] of this manifest with some of its
    /// recordings loaded, stamps at least; tables in the manifest's sensor order).
    pub fn add(&mut self, part: &Dataset) {
        let m = self.manifest;
        for ((spec, table), tally) in m.sensors.iter().zip(&part.tables).zip(&mut self.sensors) {
            let period = spec.period_ns() as f64;
            for rows in &table.recordings {
                let t = &table.t_ns[rows.rows.clone()];
                let g = gaps(t, period, &mut |dt| {
                    *tally.intervals.entry(dt).or_insert(0) += 1;
                    tally.count += 1;
                });
                tally.samples += t.len();
                tally.gaps.count += g.count;
                tally.gaps.missing_s += g.missing_s;
                tally.gaps.longest_interval_s =
                    tally.gaps.longest_interval_s.max(g.longest_interval_s);
                if let Some(i) = m.recording_index(&rows.id) {
                    self.recordings[i].samples.insert(spec.kind, t.len());
                    self.recordings[i].gaps.insert(spec.kind, g);
                }
            }
        }
    }

    /// The summary of everything added.
    pub fn finish(self) -> Inspection {
        let m = self.manifest;
        let sensors = m
            .sensors
            .iter()
            .zip(self.sensors)
            .map(|(spec, tally)| sensor_summary(spec, tally))
            .collect();
        Inspection {
            name: m.name.clone(),
            version: m.version.clone(),
            content_hash: m.content_hash.clone(),
            classes: class_summaries(m),
            sensors,
            recordings: self.recordings,
            skipped: m.import.skipped.clone(),
            shared_content: Vec::new(),
        }
    }
}

/// Per class: recordings and labelled time.
fn class_summaries(m: &Manifest) -> Vec<ClassSummary> {
    m.classes
        .iter()
        .map(|class| {
            let labels: Vec<_> = m.labels.iter().filter(|l| &l.class == class).collect();
            let mut recs: Vec<&str> = labels.iter().map(|l| l.recording.as_str()).collect();
            recs.dedup();
            ClassSummary {
                class: class.clone(),
                recordings: recs.len(),
                duration_s: labels
                    .iter()
                    .map(|l| ns_to_seconds(l.end_ns - l.start_ns))
                    .sum(),
            }
        })
        .collect()
}

/// Per recording: its classes and duration; samples and gaps are filled in per sensor.
fn recording_summaries(m: &Manifest) -> Vec<RecordingSummary> {
    m.recordings
        .iter()
        .map(|r| {
            let mut classes: Vec<String> = m
                .labels
                .iter()
                .filter(|l| l.recording == r.id)
                .map(|l| l.class.clone())
                .collect();
            classes.dedup();
            RecordingSummary {
                id: r.id.clone(),
                classes,
                duration_s: r.duration_s(),
                samples: BTreeMap::new(),
                gaps: BTreeMap::new(),
            }
        })
        .collect()
}

/// One sensor over the dataset, from its tally.
fn sensor_summary(spec: &SensorSpec, tally: SensorTally) -> SensorSummary {
    // The interval at sorted position `count / 2`, as a selection over all of them gives.
    let mid = tally.count / 2;
    let mut seen = 0;
    let median = tally.intervals.iter().find_map(|(&dt, &n)| {
        seen += n;
        (seen > mid).then_some(dt)
    });
    SensorSummary::new(
        spec,
        median.map_or(0.0, |dt| 1e9 / dt as f64),
        tally.samples,
        tally.gaps,
    )
}

impl SensorSummary {
    /// The summary of `spec`'s sensor given what was measured over its samples.
    fn new(spec: &SensorSpec, measured_rate_hz: f64, samples: usize, gaps: Gaps) -> Self {
        SensorSummary {
            kind: spec.kind,
            nominal_rate_hz: spec.nominal_rate_hz,
            measured_rate_hz,
            channels: spec.channels.clone(),
            lists: spec.lists.clone(),
            wavelength_range_nm: spec
                .wavelengths_nm
                .first()
                .zip(spec.wavelengths_nm.last())
                .map(|(a, b)| (*a, *b)),
            images: spec.images,
            samples,
            gaps,
        }
    }
}

/// Gaps of one recording's sample times `t` for a nominal period of `period` ns; each
/// interval (ns) is also given to `interval`.
fn gaps(t: &[i64], period: f64, interval: &mut dyn FnMut(i64)) -> Gaps {
    let mut g = Gaps::default();
    for w in t.windows(2) {
        let dt = (w[1] - w[0]) as f64;
        interval(w[1] - w[0]);
        g.longest_interval_s = g.longest_interval_s.max(dt / 1e9);
        if dt > GAP_FACTOR * period {
            g.count += 1;
            g.missing_s += (dt - period) / 1e9;
        }
    }
    g
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assembly::{add_lists, Assembly};
    use crate::manifest::{Channel, ImportInfo};
    use crate::shards::SensorTable;
    use crate::write_dataset;

    /// The summary as computed before inspection streamed: over the whole dataset loaded
    /// in memory, every sample interval of a sensor held for its median.
    fn in_memory(dataset: &Dataset) -> Inspection {
        let m = &dataset.manifest;
        let mut recordings = recording_summaries(m);
        let mut sensors = Vec::new();
        for (spec, table) in m.sensors.iter().zip(&dataset.tables) {
            let period = spec.period_ns() as f64;
            let mut all = Gaps::default();
            let mut dts = Vec::with_capacity(table.len());
            for rows in &table.recordings {
                let t = &table.t_ns[rows.rows.clone()];
                let g = gaps(t, period, &mut |dt| dts.push(dt));
                all.count += g.count;
                all.missing_s += g.missing_s;
                all.longest_interval_s = all.longest_interval_s.max(g.longest_interval_s);
                if let Some(i) = m.recording_index(&rows.id) {
                    recordings[i].samples.insert(spec.kind, t.len());
                    recordings[i].gaps.insert(spec.kind, g);
                }
            }
            let measured_rate_hz = if dts.is_empty() {
                0.0
            } else {
                let mid = dts.len() / 2;
                1e9 / *dts.select_nth_unstable(mid).1 as f64
            };
            sensors.push(SensorSummary::new(spec, measured_rate_hz, table.len(), all));
        }
        Inspection {
            name: m.name.clone(),
            version: m.version.clone(),
            content_hash: m.content_hash.clone(),
            classes: class_summaries(m),
            sensors,
            recordings,
            skipped: m.import.skipped.clone(),
            shared_content: crate::duplicates::scan(dataset)
                .pairs
                .iter()
                .map(|p| SharedRecordings::new(m, p))
                .collect(),
        }
    }

    fn json(i: &Inspection) -> String {
        serde_json::to_string_pretty(i).unwrap()
    }

    /// Three recordings with jittered stamps and gaps; `c` has no wheel samples; `a` and
    /// `b` have a few spectra (a list column, as a spectrometer's).
    fn gappy(dir: &Path) {
        let mut imu = SensorTable::new(SensorKind::Imu, vec!["ax".into()]);
        let mut wheel = SensorTable::new(SensorKind::Wheel, vec!["v".into()]);
        let stamps = |n: i64, period: i64, gap_every: i64| {
            let mut t = 0;
            (0..n)
                .map(|k| {
                    t += period + (k * 7919 % 13) * 1000;
                    if gap_every > 0 && k % gap_every == gap_every - 1 {
                        t += 3 * period;
                    }
                    t
                })
                .collect::<Vec<i64>>()
        };
        for (id, n_imu, n_wheel, gap) in [("a", 900, 90, 97), ("b", 400, 40, 0), ("c", 250, 0, 31)]
        {
            let t = stamps(n_imu, 10_000_000, gap);
            imu.channels[0].extend(t.iter().map(|&x| x as f32));
            imu.append_rows(id, t);
            let t = stamps(n_wheel, 100_000_000, gap / 10);
            wheel.channels[0].extend(t.iter().map(|&x| -(x as f32)));
            wheel.append_rows(id, t);
        }
        let ch = |n: &str| {
            vec![Channel {
                name: n.into(),
                unit: "1".into(),
            }]
        };
        let mut spectrum_spec = SensorSpec::scalar(SensorKind::Spectrum, 1.0, Vec::new());
        let mut spectra = SensorTable::new(SensorKind::Spectrum, Vec::new());
        add_lists(&mut spectrum_spec, &mut spectra, &[("values", "counts")], 3);
        for (id, n) in [("a", 5), ("b", 4)] {
            spectra.append_rows(id, (0..n).map(|k| k * 1_000_000_000 + k * 7_000_000));
            spectra.lists[0].values.extend((0..3 * n).map(|v| v as f32));
        }
        let sensors = vec![
            SensorSpec::scalar(SensorKind::Imu, 100.0, ch("ax")),
            SensorSpec::scalar(SensorKind::Wheel, 10.0, ch("v")),
            spectrum_spec,
        ];
        let mut asm = Assembly::new(sensors, vec![imu, wheel, spectra]);
        for id in ["a", "b", "c"] {
            asm.add_recording(id, Vec::new());
        }
        let imported = asm.finish(
            "gappy",
            "1",
            Vec::new(),
            ImportInfo::new("gappy", Vec::new(), Vec::new()),
        );
        write_dataset(dir, false, imported.manifest, &imported.tables).unwrap();
    }

    #[test]
    fn inspection_one_recording_at_a_time_equals_the_in_memory_one() {
        let tmp = tempfile::tempdir().unwrap();
        let toy = tmp.path().join("gappy");
        gappy(&toy);
        let streamed = inspect(&toy).unwrap();
        assert_eq!(
            json(&streamed),
            json(&in_memory(&Dataset::open(&toy).unwrap()))
        );
        assert!(streamed.sensors.iter().all(|s| s.measured_rate_hz > 0.0));
        assert_eq!(streamed.sensors[2].lists.len(), 1);
        let toy = inspect(&toy).unwrap();
        assert!(toy.sensors[0].gaps.count > 0, "{:?}", toy.sensors[0].gaps);
        assert!(!toy.recordings[2].samples.contains_key(&SensorKind::Wheel));
    }
}
