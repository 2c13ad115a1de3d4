//! `terrabench.Task(path, features=None)`: a task file opened and audited as `export`
//! does (the same windows, ids, folds and refusals), its data columns computed once
//! ([`TaskWindows`]); each fold side's windows leave as one contiguous float32 array
//! gathered in Rust, with their labels, ids and recordings as NumPy arrays.

use std::path::PathBuf;
use std::sync::Arc;

use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use terrabench::cli::WindowChoice;
use terrabench::runner::columns::TaskWindows;
use terrabench::runner::Side;
use terrabench::task::Task as RunnerTask;
use terrabench_models::presets::FeatureKind;

use crate::errors::{from_anyhow, Error};
use crate::loaded::Loaded;
use crate::results::{score_table, Results};

/// The window side `name` names (`train`, `validation` or `test`).
fn side(name: &str) -> PyResult<Side> {
    [Side::Train, Side::Validation, Side::Test]
        .into_iter()
        .find(|s| s.name() == name)
        .ok_or_else(|| Error::new_err(format!("no side {name:?}: train, validation or test")))
}

/// One fold side's windows: values (`windows × Σ column length`), class indices, window
/// ids and recording indices (into the dataset's recordings).
type Part<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray1<u32>>,
    Bound<'py, PyArray1<u32>>,
);

/// A task file, opened and audited.
#[pyclass(module = "terrabench._native", frozen)]
pub struct Task {
    pub(crate) loaded: Arc<Loaded>,
}

#[pymethods]
impl Task {
    /// Opens the task file `path`, cuts the windows of window length `window_s` (the
    /// task's only one by default) and audits them; `features` is `None` for raw samples
    /// or an extractor name `export --features` offers (e.g. `"moments"`).
    #[new]
    #[pyo3(signature = (path, features=None, window_s=None))]
    fn new(
        py: Python<'_>,
        path: PathBuf,
        features: Option<&str>,
        window_s: Option<f64>,
    ) -> PyResult<Task> {
        let kind = features
            .map(|f| f.parse::<FeatureKind>())
            .transpose()
            .map_err(|e| Error::new_err(e.to_string()))?;
        let loaded = py
            .detach(|| -> anyhow::Result<Loaded> {
                let task = RunnerTask::open(&path)?;
                let window = WindowChoice { window_s }.index(&task)?;
                let windows = TaskWindows::new(&task, window, kind)?;
                Ok(Loaded { task, windows })
            })
            .map_err(from_anyhow)?;
        Ok(Task {
            loaded: Arc::new(loaded),
        })
    }

    /// Task name.
    #[getter]
    fn name(&self) -> String {
        self.loaded.task.file.name.clone()
    }

    /// Benchmark id: what prediction files, results and boards are keyed by.
    #[getter]
    fn benchmark_id(&self) -> String {
        self.loaded.task.benchmark.id.clone()
    }

    /// Class names in order: `y` indexes them, `p_<class>` columns follow them.
    #[getter]
    fn classes(&self) -> Vec<String> {
        self.loaded.task.manifest.classes.clone()
    }

    /// Recording ids in the dataset's order: `recording` indices point into them.
    #[getter]
    fn recording_ids(&self) -> Vec<String> {
        let recs = &self.loaded.task.manifest.recordings;
        recs.iter().map(|r| r.id.clone()).collect()
    }

    /// The dataset folder.
    #[getter]
    fn dataset_path(&self) -> PathBuf {
        self.loaded.task.root.clone()
    }

    /// Window length (s).
    #[getter]
    fn window_s(&self) -> f64 {
        self.loaded.windows.window_s
    }

    /// `None` for raw windows, else the feature extractor's name.
    #[getter]
    fn features(&self) -> Option<&'static str> {
        self.loaded.windows.features.map(FeatureKind::name)
    }

    /// The data columns as `task.json` of an export lists them (JSON).
    #[getter]
    fn columns_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.loaded.windows.infos).map_err(|e| Error::new_err(e.to_string()))
    }

    /// Sensors left out of raw windows (images), with why.
    #[getter]
    fn skipped(&self) -> Vec<String> {
        self.loaded.windows.skipped.clone()
    }

    /// Fold indices in the split's order.
    #[getter]
    fn fold_indices(&self) -> Vec<usize> {
        self.loaded
            .task
            .split
            .folds
            .iter()
            .map(|f| f.index)
            .collect()
    }

    /// The windows on side `side` of the fold at position `fold`: one contiguous
    /// `windows × Σ column length` float32 array (window after window, columns in
    /// order: the values `export` writes), class indices, window ids, recording indices.
    fn part<'py>(&self, py: Python<'py>, fold: usize, side_name: &str) -> PyResult<Part<'py>> {
        let s = side(side_name)?;
        let w = &self.loaded.windows;
        if fold >= w.prepared.sides.len() {
            return Err(Error::new_err(format!(
                "no fold at position {fold}: the task has {}",
                w.prepared.sides.len()
            )));
        }
        let (x, width, rows) = py.detach(|| {
            let rows = w.rows(fold, s);
            let all: Vec<usize> = (0..w.columns.len()).collect();
            let width: usize = w.columns.iter().map(|c| c.length).sum();
            (w.gather(&all, &rows), width, rows)
        });
        let x = Array2::from_shape_vec((rows.len(), width), x)
            .map_err(|e| Error::new_err(e.to_string()))?;
        let windows = &w.prepared.windows;
        let y: Vec<i64> = rows.iter().map(|&i| i64::from(windows[i].class)).collect();
        let ids: Vec<u32> = rows.iter().map(|&i| i as u32).collect();
        let recs: Vec<u32> = rows.iter().map(|&i| windows[i].recording).collect();
        Ok((
            PyArray2::from_owned_array(py, x),
            PyArray1::from_vec(py, y),
            PyArray1::from_vec(py, ids),
            PyArray1::from_vec(py, recs),
        ))
    }

    /// Scores `table` (an Arrow table in the prediction-file format) against the task's
    /// truth, as `terrabench score` does; `name` names the entry (default: the table's
    /// `terrabench.model` metadata, else `python`).
    #[pyo3(signature = (table, name=None))]
    fn score_table(&self, table: &Bound<'_, PyAny>, name: Option<String>) -> PyResult<Results> {
        score_table(&self.loaded, table, name)
    }
}
