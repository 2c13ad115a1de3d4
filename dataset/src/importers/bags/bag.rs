//! One bag decoded message by message, whatever its container: each message's
//! connection (channel) is mapped to a sensor once (see `topics`), checked (one topic per
//! sensor) and decoded by the container's decoder into that sensor's samples, stamped by
//! the topic's clock.

use std::collections::BTreeMap;
use std::path::Path;

use super::recording_id;
use super::samples::{sort_samples, Samples};
use super::topics::{topic_mapping, TopicsFile};
use crate::error::{Error, Result};
use crate::manifest::{Salvaged, SensorKind, TimeSource, TopicInfo};
use terrabench_core::hash::sha256_hex;

/// A decoded bag.
pub(crate) struct Bag {
    /// Path relative to the source (as in the labels CSV).
    pub rel: String,
    /// Recording id.
    pub id: String,
    /// SHA-256 of the file.
    pub sha256: String,
    /// First stamp over the mapped topics (ns): the origin of the labels' seconds.
    pub base_ns: i64,
    /// Samples per mapped sensor, sorted by time.
    pub sensors: BTreeMap<SensorKind, Samples>,
    /// Every topic seen, mapped or not.
    pub topics: BTreeMap<String, TopicInfo>,
    /// What was lost when a damaged bag was salvaged.
    pub salvaged: Option<Salvaged>,
    /// Per bag: the mapping of each connection, decided on first sight, and the topic
    /// each sensor takes its samples from.
    routes: Routes,
}

/// A message as the shared pipeline sees it.
pub(crate) struct MessageMeta<'a> {
    /// Connection (channel) id within the bag.
    pub connection: u32,
    /// Topic.
    pub topic: &'a str,
    /// Message type as the bag names it.
    pub schema: &'a str,
    /// Log (record) time, ns since the epoch.
    pub log_time_ns: i64,
}

#[derive(Default)]
struct Routes {
    mapping: BTreeMap<u32, Option<(SensorKind, TimeSource)>>,
    sensor_topic: BTreeMap<SensorKind, String>,
}

impl Routes {
    /// Claims `sensor` for `topic`; a second topic for one sensor is an error.
    fn claim(&mut self, sensor: SensorKind, topic: &str, path: &Path) -> Result<()> {
        match self.sensor_topic.get(&sensor) {
            Some(t) if t != topic => Err(Error::invalid(
                path,
                format!(
                    "topics {t} and {topic} both map to sensor {sensor}: pick one in --topics (sensor = \"ignore\")"
                ),
            )),
            Some(_) => Ok(()),
            None => {
                self.sensor_topic.insert(sensor, topic.to_string());
                Ok(())
            }
        }
    }
}

impl Bag {
    /// An empty bag for the file `rel` whose bytes are `bytes`.
    pub(crate) fn new(rel: &str, bytes: &[u8]) -> Bag {
        Bag {
            rel: rel.to_string(),
            id: recording_id(rel),
            sha256: sha256_hex(bytes),
            base_ns: i64::MAX,
            sensors: BTreeMap::new(),
            topics: BTreeMap::new(),
            salvaged: None,
            routes: Routes::default(),
        }
    }

    /// Counts message `n` (1-based, file order) on its topic and, when the topic maps to
    /// a sensor, decodes it with `decode` (sensor, samples → header stamp in ns, `None`
    /// for a message without a header) into that sensor's samples.
    pub(crate) fn add_message<E: std::fmt::Display>(
        &mut self,
        meta: &MessageMeta,
        n: usize,
        path: &Path,
        overrides: Option<&TopicsFile>,
        decode: impl FnOnce(SensorKind, &mut Samples) -> Result<Option<i64>, E>,
    ) -> Result<()> {
        let decision = *self
            .routes
            .mapping
            .entry(meta.connection)
            .or_insert_with(|| topic_mapping(overrides, meta.topic, meta.schema));
        // Looked up before it is inserted: no key to allocate for every message.
        match self.topics.get_mut(meta.topic) {
            Some(info) => info.messages += 1,
            None => {
                let info = TopicInfo {
                    topic: meta.topic.to_string(),
                    schema: meta.schema.to_string(),
                    sensor: decision.map(|d| d.0),
                    time_source: decision.map(|d| d.1),
                    messages: 1,
                };
                self.topics.insert(meta.topic.to_string(), info);
            }
        }
        let Some((sensor, time_source)) = decision else {
            return Ok(());
        };
        self.routes.claim(sensor, meta.topic, path)?;
        let samples = self.sensors.entry(sensor).or_insert_with(Samples::initial);
        let at = |m: &dyn std::fmt::Display| {
            Error::invalid(path, format!("message {n} on {}: {m}", meta.topic))
        };
        let before = samples.value_counts();
        let stamp = decode(sensor, samples).map_err(|e| at(&e))?;
        samples.check_finite(before).map_err(|e| at(&e))?;
        let t = match (time_source, stamp) {
            (TimeSource::Header, Some(stamp)) => stamp,
            (TimeSource::Header, None) => {
                return Err(at(&format!(
                    "{} has no header stamp: set time = \"log\" for this topic in --topics",
                    meta.schema
                )))
            }
            (TimeSource::Log, _) => meta.log_time_ns,
        };
        samples.t_ns.push(t);
        self.base_ns = self.base_ns.min(t);
        Ok(())
    }

    /// Ends the decoding: a bag without any mapped topic is an error; each sensor's
    /// samples are sorted by time.
    pub(crate) fn finish(mut self, path: &Path) -> Result<Bag> {
        if self.sensors.is_empty() {
            return Err(Error::invalid(
                path,
                "no topic maps to a sensor (see --topics)",
            ));
        }
        for (sensor, samples) in self.sensors.iter_mut() {
            let topic = &self.routes.sensor_topic[sensor];
            let at = |m: String| Error::invalid(path, format!("{topic}: {m}"));
            check_stamps(&samples.t_ns).map_err(at)?;
            sort_samples(samples).map_err(at)?;
        }
        Ok(self)
    }
}

/// Smallest distance (ns) a stamp must lie from its neighbours to count as a jump.
const MIN_JUMP_NS: i64 = 10_000_000_000;

/// Refuses stamps (one topic's samples in message order) that cannot be right: a stamp
/// far from both its neighbours (more than 1000 median intervals and 10 s: one flipped
/// byte in a header stamp moves a sample years away and would stretch the recording), or
/// one that goes back more than that before the latest stamp so far (header stamps may be
/// slightly out of order; they are sorted afterwards). The message names the topic's
/// sample (1-based, message order) and the size of the jump.
pub(crate) fn check_stamps(t: &[i64]) -> std::result::Result<(), String> {
    if t.len() < 3 {
        return Ok(());
    }
    let mut dts: Vec<i64> = t
        .windows(2)
        .map(|w| (w[1] - w[0]).saturating_abs())
        .collect();
    let mid = dts.len() / 2;
    let median = *dts.select_nth_unstable(mid).1;
    let tol = median.saturating_mul(1000).max(MIN_JUMP_NS);
    let far = |a: i64, b: i64| a.abs_diff(b) > tol as u64;
    let secs = |d: u64| d as f64 / 1e9;
    for i in 0..t.len() {
        let prev = i.checked_sub(1).map(|p| t[p]);
        let next = t.get(i + 1).copied();
        let isolated = [prev, next].iter().flatten().all(|&n| far(t[i], n))
            && match (prev, next) {
                // At the ends, the neighbour must agree with its own neighbour.
                (None, Some(n)) => !far(n, t[i + 2]),
                (Some(p), None) => !far(p, t[i - 2]),
                _ => true,
            };
        if isolated {
            let d = prev.or(next).map_or(0, |n| t[i].abs_diff(n));
            return Err(format!(
                "sample {} has the stamp {} ns, {:.0} s away from its neighbours' (a corrupt \
                 header stamp?)",
                i + 1,
                t[i],
                secs(d)
            ));
        }
    }
    let mut latest = t[0];
    for (i, &x) in t.iter().enumerate().skip(1) {
        if x < latest && far(x, latest) {
            return Err(format!(
                "sample {} has the stamp {x} ns, {:.0} s before an earlier sample's (stamps \
                 going back)",
                i + 1,
                secs(latest.abs_diff(x))
            ));
        }
        latest = latest.max(x);
    }
    Ok(())
}

/// Checks that every topic the `--topics` file (at `path`) names is in some bag.
pub(crate) fn check_topics_used(file: &TopicsFile, path: &Path, bags: &[Bag]) -> Result<()> {
    for topic in file.topics() {
        if !bags.iter().any(|b| b.topics.contains_key(topic)) {
            return Err(Error::invalid(
                path,
                format!("topic {topic} is not in any bag"),
            ));
        }
    }
    Ok(())
}

/// Every topic of the bags once, with its messages summed over the bags (the mapping of
/// the first bag that has it).
pub(crate) fn merge_topics(bags: &[Bag]) -> Vec<TopicInfo> {
    let mut topics: BTreeMap<String, TopicInfo> = BTreeMap::new();
    for b in bags {
        for (name, info) in &b.topics {
            topics
                .entry(name.clone())
                .and_modify(|t| t.messages += info.messages)
                .or_insert_with(|| info.clone());
        }
    }
    topics.into_values().collect()
}

#[cfg(test)]
mod tests {
    use super::check_stamps;

    #[test]
    fn stamps_far_from_both_neighbours_or_going_far_back_are_refused() {
        let t: Vec<i64> = (0..100)
            .map(|k| 1_700_000_000_000_000_000 + k * 10_000_000)
            .collect();
        assert!(check_stamps(&t).is_ok());
        // A gap (the sensor paused 60 s) is not a jump: each side agrees with itself.
        let mut gap = t.clone();
        gap[50..].iter_mut().for_each(|x| *x += 60_000_000_000);
        assert!(check_stamps(&gap).is_ok());
        // One stamp flung 1.6e9 s away, in the middle, first or last.
        for i in [0, 40, 99] {
            let mut bad = t.clone();
            bad[i] += 1_600_000_000_000_000_000;
            let e = check_stamps(&bad).unwrap_err();
            assert!(e.contains(&format!("sample {}", i + 1)), "{e}");
        }
        // Slightly out of order is fine (sorted later), far back is not.
        let mut swapped = t.clone();
        swapped.swap(10, 11);
        assert!(check_stamps(&swapped).is_ok());
        let mut back = t.clone();
        back[60..].iter_mut().for_each(|x| *x -= 3_600_000_000_000);
        assert!(check_stamps(&back).unwrap_err().contains("sample 61"));
        assert!(check_stamps(&t[..2]).is_ok(), "too few samples to judge");
    }
}
