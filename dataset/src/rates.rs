//! Sampling rates inferred from timestamps: what the importers record as a sensor's
//! nominal rate, and what the store checks every recording against before it writes.

use std::path::Path;

use crate::error::{Error, Result};

/// Largest relative difference allowed between one source's inferred rate and the median
/// rate of all sources of the same sensor.
pub const RATE_TOLERANCE: f64 = 0.02;

/// Sampling rate from the median interval between consecutive timestamps (≥ 2 samples).
pub fn inferred_rate_hz(t_ns: &[i64]) -> f64 {
    let dts: Vec<f64> = t_ns.windows(2).map(|w| (w[1] - w[0]) as f64).collect();
    1e9 / median(dts)
}

/// The nominal rate of a sensor from its sources (path, timestamps): the median of their
/// inferred rates, rounded to 1 mHz. A source whose rate differs from it by more than
/// [`RATE_TOLERANCE`] is an error naming it; `what` names the sensor in the message.
pub fn nominal_rate_hz(sources: &[(&Path, &[i64])], what: &str) -> Result<f64> {
    let rates: Vec<(f64, &Path)> = sources
        .iter()
        .filter(|(_, t)| t.len() >= 2)
        .map(|(p, t)| (inferred_rate_hz(t), *p))
        .collect();
    let first = sources.first().map_or(Path::new("."), |s| s.0);
    consensus_rate_hz(&rates, first, what)
}

/// [`nominal_rate_hz`] from each source's inferred rate (sources with two samples or
/// more), for importers that keep only a summary of each file; `first` is the first
/// source's path, named when no source has two samples.
pub(crate) fn consensus_rate_hz(rates: &[(f64, &Path)], first: &Path, what: &str) -> Result<f64> {
    if rates.is_empty() {
        let path = first;
        return Err(Error::invalid(
            path,
            format!("{what}: fewer than two samples, cannot infer a rate"),
        ));
    }
    let consensus = median(rates.iter().map(|r| r.0).collect());
    for &(rate, path) in rates {
        if ((rate - consensus) / consensus).abs() > RATE_TOLERANCE {
            return Err(Error::invalid(
                path,
                format!("inferred rate {rate:.3} Hz differs from the other {what} files ({consensus:.3} Hz)"),
            ));
        }
    }
    Ok((consensus * 1000.0).round() / 1000.0)
}

fn median(mut values: Vec<f64>) -> f64 {
    let mid = values.len() / 2;
    let (_, m, _) = values.select_nth_unstable_by(mid, f64::total_cmp);
    *m
}
