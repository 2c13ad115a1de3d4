//! `terrabench.Dataset(path)`: a dataset folder's manifest (checked: format, content
//! hash, every shard's checksum) and, on demand, one sensor's table as Arrow.

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use terrabench_dataset::{Manifest, SensorKind};

use crate::arrow::ArrowStream;
use crate::errors::{from_dataset, Error};

/// A dataset folder: classes, recordings with their label intervals, sensors.
#[pyclass(module = "terrabench._native", frozen)]
pub struct Dataset {
    root: PathBuf,
    manifest: Manifest,
}

/// The sensor `name` names, or an error listing the dataset's sensors.
fn sensor_kind(manifest: &Manifest, name: &str) -> PyResult<SensorKind> {
    manifest
        .sensors
        .iter()
        .map(|s| s.kind)
        .find(|k| k.name() == name)
        .ok_or_else(|| {
            let have: Vec<&str> = manifest.sensors.iter().map(|s| s.kind.name()).collect();
            Error::new_err(format!(
                "dataset {} has no sensor {name:?} (it has: {})",
                manifest.name,
                have.join(", ")
            ))
        })
}

#[pymethods]
impl Dataset {
    /// Opens the dataset folder `path` (`dataset.json` and its shards), verifying its
    /// manifest and shard checksums; no samples are decoded until [`Dataset::table`].
    #[new]
    fn new(py: Python<'_>, path: PathBuf) -> PyResult<Dataset> {
        let manifest = py
            .detach(|| terrabench_dataset::Dataset::open_manifest(&path))
            .map_err(from_dataset)?;
        Ok(Dataset {
            root: path,
            manifest,
        })
    }

    /// The dataset folder.
    #[getter]
    fn path(&self) -> PathBuf {
        self.root.clone()
    }

    /// Dataset name.
    #[getter]
    fn name(&self) -> String {
        self.manifest.name.clone()
    }

    /// Dataset version.
    #[getter]
    fn version(&self) -> String {
        self.manifest.version.clone()
    }

    /// Content hash: what boards and prediction files name the dataset version by.
    #[getter]
    fn content_hash(&self) -> String {
        self.manifest.content_hash.clone()
    }

    /// Class names, in order.
    #[getter]
    fn classes(&self) -> Vec<String> {
        self.manifest.classes.clone()
    }

    /// Sensor names, in the manifest's order.
    #[getter]
    fn sensors(&self) -> Vec<String> {
        let kinds = self.manifest.sensors.iter();
        kinds.map(|s| s.kind.name().to_string()).collect()
    }

    /// What a sensor records: nominal rate, channels (name, unit), lists (name, width,
    /// unit), whether it holds images.
    fn sensor<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyDict>> {
        let kind = sensor_kind(&self.manifest, name)?;
        let spec = self
            .manifest
            .sensor(kind)
            .expect("a sensor of the manifest");
        let d = PyDict::new(py);
        d.set_item("name", kind.name())?;
        d.set_item("rate_hz", spec.nominal_rate_hz)?;
        let channels: Vec<(String, String)> = spec
            .channels
            .iter()
            .map(|c| (c.name.clone(), c.unit.clone()))
            .collect();
        d.set_item("channels", channels)?;
        let lists: Vec<(String, usize, String)> = spec
            .lists
            .iter()
            .map(|l| (l.name.clone(), l.width, l.unit.clone()))
            .collect();
        d.set_item("lists", lists)?;
        d.set_item("images", spec.images)?;
        Ok(d)
    }

    /// The recordings in manifest order: id, span, sensors, and label intervals.
    #[getter]
    fn recordings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let m = &self.manifest;
        let list = PyList::empty(py);
        for rec in &m.recordings {
            let d = PyDict::new(py);
            d.set_item("id", &rec.id)?;
            d.set_item("start_ns", rec.start_ns)?;
            d.set_item("end_ns", rec.end_ns)?;
            let sensors: Vec<&str> = rec.sensors.keys().map(|k| k.name()).collect();
            d.set_item("sensors", sensors)?;
            let labels: Vec<(i64, i64, &str)> = m
                .labels
                .iter()
                .filter(|l| l.recording == rec.id)
                .map(|l| (l.start_ns, l.end_ns, l.class.as_str()))
                .collect();
            d.set_item("labels", labels)?;
            list.append(d)?;
        }
        Ok(list)
    }

    /// Sensor `name`'s whole table (every recording, checked against the manifest) as an
    /// Arrow stream: `recording` (dictionary), `t_ns`, one float32 column per channel,
    /// fixed-size lists for spectra; the decoded buffers are handed over, not copied.
    fn table_stream(&self, py: Python<'_>, name: &str) -> PyResult<ArrowStream> {
        let kind = sensor_kind(&self.manifest, name)?;
        let batch = py
            .detach(|| {
                terrabench_dataset::Dataset::read_sensor(&self.root, &self.manifest, kind)?
                    .into_batch()
            })
            .map_err(from_dataset)?;
        Ok(ArrowStream::new(batch.schema(), vec![batch]))
    }
}
