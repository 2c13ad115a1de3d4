//! The step every importer ends with: decoded samples become sensor tables, the tables
//! give each recording its span per sensor, and recordings and label intervals make the
//! manifest draft of an [`Imported`] (or, for importers that write their shards as they
//! go, a manifest from each recording's spans). Spans follow `docs/dataset-format.md`: a recording
//! starts at its earliest sample over the sensors and ends (exclusive) one nominal period
//! after its latest one, so single-sample recordings at 1 Hz span `[0, 1 s)`.

use std::collections::{BTreeMap, BTreeSet};

use crate::manifest::{
    ImportInfo, LabelInterval, ListSpec, Manifest, Recording, SensorKind, SensorSpan, SensorSpec,
    SourceFile,
};
use crate::shards::{ImageColumn, ListColumn, SensorTable};

/// What an in-memory importer produces: a manifest still missing `shards` and
/// `content_hash` (filled in by [`crate::write_dataset_into`]), and the sensor tables.
#[derive(Debug, Clone)]
pub struct Imported {
    /// Manifest without shards or content hash.
    pub manifest: Manifest,
    /// One table per sensor, in the manifest's sensor order.
    pub tables: Vec<SensorTable>,
}

/// An import being assembled: sensors with their filled tables, then the recordings and
/// labels added over them.
pub(crate) struct Assembly {
    /// Sensors in manifest order.
    pub sensors: Vec<SensorSpec>,
    /// One table per sensor, in the same order, rows sorted by recording id.
    pub tables: Vec<SensorTable>,
    /// Recordings in the order added (the importers add them sorted by id).
    pub recordings: Vec<Recording>,
    /// Label intervals in the order added.
    pub labels: Vec<LabelInterval>,
}

impl Assembly {
    /// Starts from filled tables and their sensors.
    pub fn new(sensors: Vec<SensorSpec>, tables: Vec<SensorTable>) -> Self {
        Assembly {
            sensors,
            tables,
            recordings: Vec::new(),
            labels: Vec::new(),
        }
    }

    /// Adds the recording `id` with its span over every table holding rows of it;
    /// returns that span `[start_ns, end_ns)`.
    pub fn add_recording(&mut self, id: &str, sources: Vec<SourceFile>) -> (i64, i64) {
        let mut spans = BTreeMap::new();
        for (spec, table) in self.sensors.iter().zip(&self.tables) {
            let Some(rows) = table.rows_of(id) else {
                continue;
            };
            let t = &table.t_ns[rows];
            let (Some(&first), Some(&last)) = (t.first(), t.last()) else {
                continue;
            };
            spans.insert(
                spec.kind,
                SensorSpan {
                    samples: t.len() as u64,
                    first_ns: first,
                    last_ns: last,
                },
            );
        }
        self.add_recording_spans(id, sources, spans)
    }

    /// Adds the recording `id` whose samples lie at `spans` per sensor (every sensor of
    /// `spans` must be one of the assembly's), for importers that write the rows as they
    /// go and keep only the spans; returns its span `[start_ns, end_ns)`.
    pub fn add_recording_spans(
        &mut self,
        id: &str,
        sources: Vec<SourceFile>,
        spans: BTreeMap<SensorKind, SensorSpan>,
    ) -> (i64, i64) {
        let (mut start, mut end) = (i64::MAX, i64::MIN);
        for spec in &self.sensors {
            if let Some(span) = spans.get(&spec.kind) {
                start = start.min(span.first_ns);
                end = end.max(span.last_ns + spec.period_ns());
            }
        }
        self.recordings.push(Recording {
            id: id.to_string(),
            sources,
            start_ns: start,
            end_ns: end,
            sensors: spans,
        });
        (start, end)
    }

    /// Labels `[start_ns, end_ns)` of recording `id` with `class`.
    pub fn label(&mut self, id: &str, start_ns: i64, end_ns: i64, class: &str) {
        self.labels.push(LabelInterval {
            recording: id.to_string(),
            start_ns,
            end_ns,
            class: class.to_string(),
        });
    }

    /// The classes the labels name, sorted: the class list of importers whose classes
    /// are whatever the labels say.
    pub fn label_classes(&self) -> Vec<String> {
        let classes: BTreeSet<&str> = self.labels.iter().map(|l| l.class.as_str()).collect();
        classes.into_iter().map(String::from).collect()
    }

    /// The manifest draft (no shards, no content hash yet) with the tables.
    pub fn finish(
        self,
        name: &str,
        version: &str,
        classes: Vec<String>,
        import: ImportInfo,
    ) -> Imported {
        let manifest = Manifest::draft(
            name.to_string(),
            version.to_string(),
            classes,
            self.sensors,
            self.recordings,
            self.labels,
            import,
        );
        Imported {
            manifest,
            tables: self.tables,
        }
    }
}

/// Appends row-major samples of `stride` interleaved values to the scalar channels:
/// channel `c` takes the value at offset `c` of every sample (values past the last
/// channel are dropped).
pub(crate) fn extend_interleaved(channels: &mut [Vec<f32>], values: &[f32], stride: usize) {
    for (c, out) in channels.iter_mut().enumerate() {
        out.extend(values.iter().skip(c).step_by(stride.max(1)));
    }
}

/// Adds empty list columns `(name, unit)` of `width` values to a sensor and its table.
pub(crate) fn add_lists(
    spec: &mut SensorSpec,
    table: &mut SensorTable,
    lists: &[(&str, &str)],
    width: usize,
) {
    spec.lists = lists
        .iter()
        .map(|&(name, unit)| ListSpec {
            name: name.into(),
            width,
            unit: unit.into(),
        })
        .collect();
    table.lists = lists
        .iter()
        .map(|&(name, _)| ListColumn {
            name: name.into(),
            width,
            values: Vec::new(),
        })
        .collect();
}

/// Makes a sensor and its table hold encoded images (an empty image column).
pub(crate) fn add_images(spec: &mut SensorSpec, table: &mut SensorTable) {
    spec.images = true;
    table.images = Some(ImageColumn::new());
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spans_cover_every_sensor_and_one_period_more() {
        let mut imu = SensorTable::new(SensorKind::Imu, vec!["a".into()]);
        imu.append_rows("r", [0, 500_000_000]);
        extend_interleaved(&mut imu.channels, &[1.0, 9.0, 2.0, 9.0], 2);
        assert_eq!(imu.channels, vec![vec![1.0, 2.0]]);
        let mut image = SensorTable::new(SensorKind::Image, Vec::new());
        image.append_rows("r", [700_000_000]);
        let sensors = vec![
            SensorSpec::scalar(SensorKind::Imu, 2.0, Vec::new()),
            SensorSpec::scalar(SensorKind::Image, 1.0, Vec::new()),
        ];
        let mut asm = Assembly::new(sensors, vec![imu, image]);
        assert_eq!(asm.add_recording("r", Vec::new()), (0, 1_700_000_000));
        assert_eq!(asm.recordings[0].sensors[&SensorKind::Image].samples, 1);
        asm.label("r", 0, 1, "b");
        asm.label("r", 1, 2, "a");
        assert_eq!(asm.label_classes(), ["a", "b"]);
    }
}
