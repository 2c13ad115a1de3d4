//! Figures keyed by metric id: the one value per metric that a scored set stores
//! ([`Figures<f64>`] in `Metrics`) or its bootstrap interval ([`Figures<Interval>`] in
//! `ConfidenceIntervals`). Stored flattened into the object that holds them, where
//! `accuracy` and `macro_f1` stood in schema version 1, keys in alphabetical order: a file
//! written before a metric existed reads and hashes exactly as it did, and only lacks that
//! metric's key.

use std::collections::BTreeMap;

use serde::{de::Error as _, Deserialize, Deserializer, Serialize};

use super::{Metric, ALL};
use crate::bootstrap::Interval;

/// A kind of value stored per metric.
pub trait Figure: Copy {
    /// Whether metric `m` has a value of this kind.
    fn applies(m: &Metric) -> bool;
}

/// Every metric has a value.
impl Figure for f64 {
    fn applies(_: &Metric) -> bool {
        true
    }
}

/// The interval-bearing metrics have an interval.
impl Figure for Interval {
    fn applies(m: &Metric) -> bool {
        m.interval
    }
}

/// One value per metric, keyed by [`Metric::id`]. Holds every required metric's value
/// ([`Metric::required`]): built from all metrics, or read from a file, which is refused
/// without one. A value for an id this build does not know (written by a newer terrabench)
/// is kept, so the file still hashes the same.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(transparent)]
pub struct Figures<T>(BTreeMap<String, T>);

impl<T: Figure> Figures<T> {
    /// `f` of every metric a value of this kind applies to.
    pub fn from_fn(mut f: impl FnMut(&'static Metric) -> T) -> Figures<T> {
        Figures::from_pairs(
            ALL.iter()
                .copied()
                .filter(|m| T::applies(m))
                .map(|m| (m, f(m))),
        )
    }

    /// The figures of `pairs`, which hold every metric this kind applies to.
    pub(crate) fn from_pairs(pairs: impl IntoIterator<Item = (&'static Metric, T)>) -> Figures<T> {
        Figures(
            pairs
                .into_iter()
                .map(|(m, v)| (m.id.to_string(), v))
                .collect(),
        )
    }

    /// The value of `m`; `None` when the file it was read from predates `m`.
    pub fn get(&self, m: &Metric) -> Option<T> {
        self.0.get(m.id).copied()
    }

    /// The value of `m`, a required metric (every file stores it).
    ///
    /// # Panics
    /// When `m` is not required and absent (a caller bug: use [`Figures::get`]).
    pub fn required(&self, m: &Metric) -> T {
        self.get(m)
            .unwrap_or_else(|| panic!("figure {:?} is not required: use get", m.id))
    }

    /// The known metrics of this kind that have no value (the file predates them), in
    /// [`ALL`] order.
    pub fn missing(&self) -> impl Iterator<Item = &'static Metric> + '_ {
        ALL.iter()
            .copied()
            .filter(|m| T::applies(m) && !self.0.contains_key(m.id))
    }

    /// Sets the value of `m` (tests building figures by hand).
    #[cfg(test)]
    pub(crate) fn set(&mut self, m: &Metric, value: T) {
        self.0.insert(m.id.to_string(), value);
    }

    /// Stored ids this build does not know.
    pub fn unknown(&self) -> impl Iterator<Item = &str> {
        self.0
            .keys()
            .map(String::as_str)
            .filter(|id| super::find(id).is_none())
    }
}

impl<'de, T: Figure + Deserialize<'de>> Deserialize<'de> for Figures<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let map = BTreeMap::<String, T>::deserialize(d)?;
        match ALL
            .iter()
            .find(|m| m.required && T::applies(m) && !map.contains_key(m.id))
        {
            Some(m) => Err(D::Error::custom(format!("figure {:?} missing", m.id))),
            None => Ok(Figures(map)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::ACCURACY;

    #[test]
    fn reads_back_what_it_writes_and_refuses_a_missing_required_figure() {
        let f = Figures::<f64>::from_fn(|m| m.id.len() as f64);
        let text = serde_json::to_string(&f).unwrap();
        let back: Figures<f64> = serde_json::from_str(&text).unwrap();
        assert_eq!(back, f);
        assert_eq!(back.required(ACCURACY), 8.0);
        assert_eq!(back.missing().count(), 0);
        let e = serde_json::from_str::<Figures<f64>>(r#"{"macro_f1": 0.5}"#).unwrap_err();
        assert!(e.to_string().contains("figure \"accuracy\" missing"), "{e}");
    }

    #[test]
    fn unknown_ids_are_kept_and_named() {
        let text = r#"{"accuracy": 0.5, "macro_f1": 0.4, "from_the_future": 0.1}"#;
        let f: Figures<f64> = serde_json::from_str(text).unwrap();
        assert_eq!(f.unknown().collect::<Vec<_>>(), ["from_the_future"]);
        let again: serde_json::Value = serde_json::to_value(&f).unwrap();
        assert_eq!(again["from_the_future"], 0.1);
    }
}
