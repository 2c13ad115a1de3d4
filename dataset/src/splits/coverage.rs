//! A split file checked against the dataset it names ([`SplitFile::check_against`]):
//! a file whose hash is intact can still have been edited and re-hashed, so the audit
//! re-derives what the file should say from the dataset and the file's own parameters.
//!
//! - Labels: every listed (and excluded) segment lies in one label interval of the
//!   dataset and carries its class (a recording relabelled in the split is refused).
//! - Coverage: the protocol's segments are regenerated from the manifest
//!   ([`super::partition::partitions`], [`super::grouped::labelled_segments`]) with the
//!   split's clock sensor and parameters; every fold lists each of them in exactly one of
//!   its three lists unless the file excludes it, and lists nothing else. So no segment
//!   silently drops out of a fold (the runner would otherwise not know where it belongs)
//!   and no segment is invented or stretched.

use std::collections::HashMap;

use super::check::{lists, Listed, SplitError};
use super::{grouped, partition, Protocol, Segment, SplitFile};
use crate::manifest::{LabelInterval, Manifest};

/// Label intervals per recording, sorted by start.
struct Labels<'m> {
    by_recording: HashMap<&'m str, Vec<&'m LabelInterval>>,
}

impl<'m> Labels<'m> {
    fn new(manifest: &'m Manifest) -> Self {
        let mut by_recording: HashMap<&str, Vec<&LabelInterval>> = HashMap::new();
        for l in &manifest.labels {
            by_recording
                .entry(l.recording.as_str())
                .or_default()
                .push(l);
        }
        for v in by_recording.values_mut() {
            v.sort_by_key(|l| (l.start_ns, l.end_ns));
        }
        Labels { by_recording }
    }

    /// The segment's class is the dataset's label over all of it.
    fn check(&self, manifest: &Manifest, at: Listed, seg: &Segment) -> Result<(), SplitError> {
        let segment = || seg.to_string();
        if manifest.recording_index(&seg.recording).is_none() {
            return Err(SplitError::UnknownRecording {
                at,
                segment: segment(),
            });
        }
        let labels = self.by_recording.get(seg.recording.as_str());
        let holding = labels.and_then(|ls| {
            let n = ls.partition_point(|l| l.start_ns <= seg.start_ns);
            ls[..n].iter().rev().find(|l| l.end_ns >= seg.end_ns)
        });
        match holding {
            None => Err(SplitError::Unlabelled {
                at,
                segment: segment(),
            }),
            Some(l) if l.class != seg.class => Err(SplitError::Relabelled {
                at,
                segment: segment(),
                class: seg.class.clone(),
                dataset_class: l.class.clone(),
            }),
            Some(_) => Ok(()),
        }
    }
}

impl SplitFile {
    /// Checks the split against the dataset of `manifest` (module docs): its clock and
    /// classes are the dataset's, every segment carries the dataset's label, and every
    /// fold lists each segment of the protocol exactly once, unless excluded. Returns the
    /// number of segments the protocol cuts.
    pub fn check_against(&self, manifest: &Manifest) -> Result<usize, SplitError> {
        let clock = manifest
            .clock_sensor()
            .ok_or_else(|| SplitError::Parameters("the dataset has no sensor".into()))?;
        if clock.kind != self.clock_sensor {
            return Err(SplitError::Clock {
                split: self.clock_sensor,
                dataset: clock.kind,
            });
        }
        if self.classes != manifest.classes {
            return Err(SplitError::Classes {
                split: self.classes.clone(),
                dataset: manifest.classes.clone(),
            });
        }
        let labels = Labels::new(manifest);
        let excluded = Listed {
            fold: None,
            list: "excluded",
        };
        for seg in &self.excluded {
            labels.check(manifest, excluded, seg)?;
        }
        for fold in &self.folds {
            for (list, segments) in lists(fold) {
                let at = Listed {
                    fold: Some(fold.index),
                    list,
                };
                for seg in segments {
                    labels.check(manifest, at, seg)?;
                }
            }
        }
        let protocol = protocol_segments(manifest, self)?;
        self.check_coverage(&protocol)?;
        Ok(protocol.len())
    }

    /// Every fold lists each of `protocol` exactly once unless excluded, and nothing else.
    fn check_coverage(&self, protocol: &[Segment]) -> Result<(), SplitError> {
        let name = self.params.protocol.name();
        let index: HashMap<(&str, i64, i64), usize> = protocol
            .iter()
            .enumerate()
            .map(|(i, s)| ((s.recording.as_str(), s.start_ns, s.end_ns), i))
            .collect();
        let lookup = |at: Listed, seg: &Segment| {
            index
                .get(&(seg.recording.as_str(), seg.start_ns, seg.end_ns))
                .copied()
                .ok_or_else(|| SplitError::NotProtocol {
                    at,
                    segment: seg.to_string(),
                    protocol: name,
                })
        };
        let mut excluded = vec![false; protocol.len()];
        for seg in &self.excluded {
            let at = Listed {
                fold: None,
                list: "excluded",
            };
            excluded[lookup(at, seg)?] = true;
        }
        let mut listed = vec![0u8; protocol.len()];
        for fold in &self.folds {
            listed.fill(0);
            for (list, segments) in lists(fold) {
                let at = Listed {
                    fold: Some(fold.index),
                    list,
                };
                for seg in segments {
                    let i = lookup(at, seg)?;
                    listed[i] = listed[i].saturating_add(1);
                }
            }
            let wrong = (0..protocol.len()).find(|&i| listed[i] != u8::from(!excluded[i]));
            if let Some(i) = wrong {
                let (fold, segment) = (fold.index, protocol[i].to_string());
                let times = usize::from(listed[i]) + usize::from(excluded[i]);
                return Err(match times {
                    0 => SplitError::Missing {
                        fold,
                        segment,
                        protocol: name,
                    },
                    _ => SplitError::Relisted {
                        fold,
                        segment,
                        times,
                    },
                });
            }
        }
        Ok(())
    }
}

/// The segments the split's protocol cuts from the dataset with the split's own clock and
/// parameters, bounded like `split` bounds them (absurd parameters are refused before
/// anything is cut).
fn protocol_segments(manifest: &Manifest, split: &SplitFile) -> Result<Vec<Segment>, SplitError> {
    let clock = manifest
        .sensor(split.clock_sensor)
        .ok_or_else(|| SplitError::Parameters(format!("no {} sensor", split.clock_sensor)))?;
    let params = |e: crate::Error| SplitError::Parameters(e.to_string());
    Ok(match split.params.protocol {
        Protocol::Partition { partition_s } => {
            let pw_ns = super::check_partitions(manifest, clock, partition_s, split.params.folds)
                .map_err(params)?;
            partition::partitions(manifest, clock.kind, pw_ns)
        }
        Protocol::Grouped => {
            super::check_groups(manifest, split.params.folds, &[]).map_err(params)?;
            grouped::labelled_segments(manifest, clock.kind)
        }
    })
}
