//! Golden tests: features, metrics and classical models against independent reference
//! implementations (numpy / scipy, scikit-learn, hmmlearn, aeon; aeon's Hydra through committed fixtures).

use serde_json::Value;

mod features;
mod metrics;
mod minirocket;
mod mixture;
mod mr_hydra;
mod pnn;
mod svm;

/// A JSON array of numbers (a Python reference's output).
fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// A JSON array of non-negative integers.
fn usizes(v: &Value) -> Vec<usize> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_u64().unwrap() as usize)
        .collect()
}
