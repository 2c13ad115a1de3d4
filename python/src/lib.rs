//! # terrabench (Python)
//!
//! The extension module `terrabench._native` behind the Python package `terrabench`
//! (`python/python/terrabench`): datasets, audited task folds as NumPy arrays, scoring
//! and run directories, all from the Rust crates the CLI runs, so a fold's arrays are
//! `terrabench export`'s values and a score is `terrabench score`'s, bit for bit. No logic
//! lives here beyond moving values between Rust and Python:
//!
//! - [`dataset`]: a dataset folder's classes, recordings and sensors, and a sensor's table
//!   as Arrow;
//! - [`task`]: a task audited on load, its folds' windows as contiguous arrays;
//! - [`results`]: predictions scored against a task, saved as a run directory;
//! - [`arrow`]: tables in and out through the Arrow C stream interface (PyCapsules);
//! - [`errors`]: one exception hierarchy carrying the CLI's messages.

mod arrow;
mod dataset;
mod errors;
mod loaded;
mod results;
mod task;

use pyo3::prelude::*;

/// Runs the `terrabench` command line `args` (without the program name) in this process
/// and returns what it printed: `leaderboard submit` and `leaderboard init` for the
/// package's `submit` and `init_board`, the same code as the CLI.
#[pyfunction]
fn cli(py: Python<'_>, args: Vec<String>) -> PyResult<String> {
    let mut out = Vec::new();
    let argv = std::iter::once("terrabench".to_string()).chain(args);
    py.detach(|| terrabench::run_args(argv, &mut out))
        .map_err(errors::from_anyhow)?;
    Ok(String::from_utf8_lossy(&out).into_owned())
}

/// The module: classes, exceptions and functions the Python package wraps.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<dataset::Dataset>()?;
    m.add_class::<task::Task>()?;
    m.add_class::<results::Results>()?;
    m.add_class::<arrow::ArrowStream>()?;
    m.add_function(wrap_pyfunction!(cli, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
