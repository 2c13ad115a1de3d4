//! One exception hierarchy: `terrabench.Error` for every refusal, `AuditError` when a
//! task is refused for a leak between the sides of a fold (by the audit, or by the split
//! reader: [`terrabench::runner::audit::is_leak`]), `PredictionError` for predictions that cannot
//! be scored (missing, duplicated or unknown windows, NaN, wrong classes). Each carries
//! the message the CLI prints for the same input (`{:#}`: the context chain on one line).

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use terrabench::runner::audit::is_leak;

create_exception!(
    _native,
    Error,
    PyException,
    "A terrabench refusal, with the message the CLI prints for it."
);
create_exception!(
    _native,
    AuditError,
    Error,
    "The task was refused for a leak: its split lets train, validation and test share data."
);
create_exception!(
    _native,
    PredictionError,
    Error,
    "Predictions that cannot be scored against the task, naming the row or window."
);

/// Adds the exception classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("Error", py.get_type::<Error>())?;
    m.add("AuditError", py.get_type::<AuditError>())?;
    m.add("PredictionError", py.get_type::<PredictionError>())?;
    Ok(())
}

/// `e` as the exception of its kind: [`AuditError`] for a leak ([`is_leak`]: the
/// audit's refusals and the split reader's leaks), [`PredictionError`] for a prediction
/// file's or table's rejection, else [`Error`].
pub fn from_anyhow(e: anyhow::Error) -> PyErr {
    let message = format!("{e:#}");
    if is_leak(&e) {
        return AuditError::new_err(message);
    }
    if let Some(err) = e.downcast_ref::<terrabench_leaderboards::Error>() {
        return from_leaderboards(err, message);
    }
    Error::new_err(message)
}

/// A scoring crate error: rejections and unreadable tables are [`PredictionError`]s.
pub fn from_leaderboards(e: &terrabench_leaderboards::Error, message: String) -> PyErr {
    use terrabench_leaderboards::Error as L;
    match e {
        L::Rejected { .. } | L::Format { .. } => PredictionError::new_err(message),
        L::Io { .. } | L::NewerSchema { .. } | L::Output(_) => Error::new_err(message),
    }
}

/// A dataset crate error as [`Error`].
pub fn from_dataset(e: terrabench_dataset::Error) -> PyErr {
    Error::new_err(e.to_string())
}
