//! `task.score(predictions)`: a prediction table read by the scoring crate's reader
//! (`read_batches`, the Parquet reader's columns and checks) and scored by
//! `terrabench_leaderboards::evaluate` against the task's truth, as `terrabench score`
//! does; [`Results::save`] writes the run directory `score --out` writes
//! (`write_external_run`), with the predictions as the canonical Parquet file.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use pyo3::prelude::*;
use terrabench::runner::score::{write_external_run, ExternalRun};
use terrabench_core::output::{Output, OutputKind};
use terrabench_leaderboards::evaluate::evaluate;
use terrabench_leaderboards::predictions::{read_batches, write_parquet, PredictionSet};
use terrabench_leaderboards::results::Scores;

use crate::arrow::import;
use crate::errors::{from_anyhow, from_leaderboards, Error};
use crate::loaded::Loaded;

/// What errors call a table handed over from Python.
const SOURCE: &str = "predictions table";

/// Scores the Arrow table `table` for the task `loaded`, as entry `name`.
pub fn score_table(
    loaded: &Arc<Loaded>,
    table: &Bound<'_, PyAny>,
    name: Option<String>,
) -> PyResult<Results> {
    let (schema, batches) = import(table)?;
    let kv: BTreeMap<String, String> = schema.metadata().clone().into_iter().collect();
    let py = table.py();
    let (set, scores) = py
        .detach(
            || -> terrabench_leaderboards::Result<(PredictionSet, Scores)> {
                let set =
                    read_batches(Path::new(SOURCE), schema, &kv, batches.into_iter().map(Ok))?;
                let (task, w) = (&loaded.task, &loaded.windows);
                let truth = w
                    .prepared
                    .truth(&task.manifest, &task.benchmark.id, w.window_s);
                let evaluation = evaluate(&truth, &set, SOURCE)?;
                Ok((set, evaluation.scores))
            },
        )
        .map_err(|e| {
            let message = e.to_string();
            from_leaderboards(&e, message)
        })?;
    let name = name
        .or_else(|| set.meta.model.clone())
        .unwrap_or_else(|| "python".to_string());
    Ok(Results {
        loaded: loaded.clone(),
        name,
        set,
        scores,
    })
}

/// Predictions scored against a task: the figures `terrabench score` gives.
#[pyclass(module = "terrabench._native", frozen)]
pub struct Results {
    loaded: Arc<Loaded>,
    name: String,
    set: PredictionSet,
    scores: Scores,
}

#[pymethods]
impl Results {
    /// Entry name (the run directory's prediction file is `predictions/<name>.parquet`).
    #[getter]
    fn name(&self) -> String {
        self.name.clone()
    }

    /// The scores as `results.json` holds them (JSON: pooled and per-fold metrics,
    /// per-class figures, intervals over recordings).
    #[getter]
    fn scores_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.scores).map_err(|e| Error::new_err(e.to_string()))
    }

    /// Writes the run directory `run_dir` (`results.json`, the predictions as Parquet,
    /// `run.json`), refusing to replace an existing one unless `force`; returns the
    /// `results.json` written (JSON). `leaderboard submit` accepts it.
    #[pyo3(signature = (run_dir, force=false))]
    fn save(&self, py: Python<'_>, run_dir: PathBuf, force: bool) -> PyResult<String> {
        let results = py
            .detach(|| -> anyhow::Result<String> {
                let task = &self.loaded.task;
                let output = Output::begin(&run_dir, OutputKind::Run, &task.inputs(), force)?;
                let mut set = self.set.clone();
                let meta = &mut set.meta;
                meta.benchmark_id
                    .get_or_insert_with(|| task.benchmark.id.clone());
                meta.dataset_content_hash
                    .get_or_insert_with(|| task.manifest.content_hash.clone());
                meta.window_s.get_or_insert(self.loaded.windows.window_s);
                meta.model.get_or_insert_with(|| self.name.clone());
                let tmp = tempfile::tempdir()?;
                let file = tmp.path().join("predictions.parquet");
                write_parquet(&file, &set)?;
                let bytes = std::fs::read(&file)?;
                let run = ExternalRun {
                    name: self.name.clone(),
                    model: set.meta.model.clone(),
                    window_s: self.loaded.windows.window_s,
                    scores: self.scores.clone(),
                    file_ext: "parquet",
                    file_bytes: &bytes,
                    note: format!(
                        "external predictions from Python (terrabench {})",
                        env!("CARGO_PKG_VERSION")
                    ),
                };
                let results = write_external_run(task, output, run)?;
                Ok(serde_json::to_string(&results)?)
            })
            .map_err(from_anyhow)?;
        Ok(results)
    }
}
