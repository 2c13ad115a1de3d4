//! Window extraction: fixed-length windows slid over split segments, with every
//! requested sensor's samples in the window's time span `[start, start + length)`.
//!
//! Windows never leave their segment, so windows of disjoint segments never share a raw
//! sample. Balancing follows paper 001 (Vulpi et al. 2021, §III: "the stride ST is
//! adjusted for each terrain type to have a comparable number of samples"): with
//! [`Balancing::PerClass`], class `c` gets stride `ST · n_c / n_min`, where `n_c` is the
//! number of windows class `c` yields at the base stride over the reference segments
//! (normally every segment of the split, so strides are the same in every fold), rounded
//! down to a whole number of clock-sensor periods.
//!
//! Extraction computes every window's sample ranges up front into two flat vectors (one
//! allocation for the whole set, none per window); a window's samples are then borrowed
//! slices of the dataset's column vectors.

use std::ops::Range;

use crate::error::{Error, Result};
use crate::manifest::{Manifest, SensorKind};
use crate::shards::SensorTable;
use crate::splits::Segment;
use crate::store::Dataset;

/// How strides are chosen per class.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Balancing {
    /// The same stride for every class.
    None,
    /// Paper 001's per-class strides: every class yields about the same number of windows.
    PerClass,
}

/// Window length, base stride and balancing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowSpec {
    /// Window length (ns).
    pub length_ns: i64,
    /// Base stride (ns).
    pub stride_ns: i64,
    /// Per-class stride policy.
    pub balancing: Balancing,
    /// A window is kept only if each sensor has at least this fraction of the samples its
    /// nominal rate promises over the window (guards against gaps). Default 0.9.
    pub min_coverage: f64,
}

impl WindowSpec {
    /// A spec from seconds, with the default coverage of 0.9.
    pub fn from_seconds(length_s: f64, stride_s: f64, balancing: Balancing) -> Self {
        WindowSpec {
            length_ns: crate::time::seconds_to_ns(length_s),
            stride_ns: crate::time::seconds_to_ns(stride_s),
            balancing,
            min_coverage: 0.9,
        }
    }
}

/// Per-class strides fixed for a whole benchmark.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowPlan {
    /// Window length (ns).
    pub length_ns: i64,
    /// Stride per class index of the dataset (ns).
    pub class_stride_ns: Vec<i64>,
    min_coverage: f64,
}

/// Most windows one extraction may cut: enough for hundreds of hours of driving at paper
/// 001's 0.1 s stride, few enough that the window index stays small in memory.
pub const MAX_WINDOWS: u64 = 20_000_000;

/// Number of windows of `length` with `stride` that fit in a span of `span` ns.
pub fn windows_in(span: i64, length: i64, stride: i64) -> i64 {
    if span < length {
        0
    } else {
        (span - length) / stride + 1
    }
}

impl WindowPlan {
    /// Fixes the strides: the base stride for every class, or paper 001's per-class
    /// strides computed over `reference` segments (use every segment of the split).
    pub fn new(dataset: &Dataset, spec: &WindowSpec, reference: &[Segment]) -> Result<WindowPlan> {
        WindowPlan::for_manifest(&dataset.manifest, spec, reference)
    }

    /// [`WindowPlan::new`] from the manifest alone (strides need no sample).
    pub fn for_manifest(
        manifest: &Manifest,
        spec: &WindowSpec,
        reference: &[Segment],
    ) -> Result<WindowPlan> {
        if spec.length_ns <= 0 || spec.stride_ns <= 0 {
            return Err(Error::Usage(format!(
                "window length and stride must be positive (got {} ns and {} ns)",
                spec.length_ns, spec.stride_ns
            )));
        }
        let clock = manifest.clock_sensor();
        let period = clock.map(|s| s.period_ns()).unwrap_or(1).max(1);
        for (what, ns) in [
            ("window length", spec.length_ns),
            ("stride", spec.stride_ns),
        ] {
            if ns < period {
                return Err(Error::Usage(format!(
                    "{what} {} s is shorter than one sample period of the {} sensor ({} s)",
                    ns as f64 / 1e9,
                    clock.map_or("clock".to_string(), |c| c.kind.to_string()),
                    period as f64 / 1e9
                )));
            }
        }
        let classes = &manifest.classes;
        let mut class_stride_ns = vec![spec.stride_ns; classes.len()];
        if spec.balancing == Balancing::PerClass {
            let mut counts = vec![0i64; classes.len()];
            for seg in reference {
                let c = class_of(manifest, seg)?;
                counts[c] += windows_in(seg.len_ns(), spec.length_ns, spec.stride_ns);
            }
            if let Some(&n_min) = counts.iter().filter(|&&n| n > 0).min() {
                for (stride, &n) in class_stride_ns.iter_mut().zip(&counts) {
                    if n > 0 {
                        let ideal = (spec.stride_ns as i128 * n as i128 / n_min as i128) as i64;
                        *stride = (ideal / period * period).max(spec.stride_ns);
                    }
                }
            }
        }
        Ok(WindowPlan {
            length_ns: spec.length_ns,
            class_stride_ns,
            min_coverage: spec.min_coverage,
        })
    }

    /// How many windows [`WindowPlan::extract`] would consider in `segments` (before the
    /// coverage check drops any), computed without cutting them.
    pub fn count(&self, dataset: &Dataset, segments: &[Segment]) -> Result<u64> {
        self.count_in(&dataset.manifest, segments)
    }

    /// [`WindowPlan::count`] from the manifest alone.
    pub fn count_in(&self, manifest: &Manifest, segments: &[Segment]) -> Result<u64> {
        let mut n = 0u64;
        for seg in segments {
            let stride = self.class_stride_ns[class_of(manifest, seg)?];
            n = n.saturating_add(windows_in(seg.len_ns(), self.length_ns, stride).max(0) as u64);
        }
        Ok(n)
    }

    /// Refuses a plan that would cut more than [`MAX_WINDOWS`] windows in `segments`.
    pub fn check_count(&self, manifest: &Manifest, segments: &[Segment]) -> Result<()> {
        let n = self.count_in(manifest, segments)?;
        if n > MAX_WINDOWS {
            return Err(Error::Usage(format!(
                "windows of {} s would cut {n} windows (more than {MAX_WINDOWS}): use a longer \
                 stride",
                self.length_ns as f64 / 1e9
            )));
        }
        Ok(())
    }

    /// Extracts the windows of `segments` for `sensors`, in segment order. Refuses, before
    /// allocating, a plan that would cut more than [`MAX_WINDOWS`] windows.
    pub fn extract<'a>(
        &self,
        dataset: &'a Dataset,
        segments: &[Segment],
        sensors: &[SensorKind],
    ) -> Result<WindowSet<'a>> {
        self.check_count(&dataset.manifest, segments)?;
        let tables: Vec<usize> = sensors
            .iter()
            .map(|&k| dataset.table_index(k))
            .collect::<Result<_>>()?;
        let min_samples: Vec<usize> = tables
            .iter()
            .map(|&t| {
                let rate = dataset.manifest.sensors[t].nominal_rate_hz;
                (self.min_coverage * rate * self.length_ns as f64 / 1e9).floor() as usize
            })
            .collect();
        let mut set = WindowSet {
            dataset,
            sensors: sensors.to_vec(),
            tables,
            windows: Vec::new(),
            ranges: Vec::new(),
        };
        for (si, seg) in segments.iter().enumerate() {
            let class = class_of(&dataset.manifest, seg)?;
            let recording = dataset
                .manifest
                .recording_index(&seg.recording)
                .ok_or_else(|| {
                    Error::Usage(format!(
                        "segment names recording {:?}, not in the dataset",
                        seg.recording
                    ))
                })?;
            let rows: Vec<Range<usize>> = set
                .tables
                .iter()
                .map(|&t| dataset.tables[t].rows_of(&seg.recording).unwrap_or(0..0))
                .collect();
            let stride = self.class_stride_ns[class];
            let n = windows_in(seg.len_ns(), self.length_ns, stride);
            'windows: for k in 0..n {
                let start = seg.start_ns + k * stride;
                let end = start + self.length_ns;
                let mark = set.ranges.len();
                for ((&t, rows), &min) in set.tables.iter().zip(&rows).zip(&min_samples) {
                    let times = &dataset.tables[t].t_ns[rows.clone()];
                    let lo = times.partition_point(|&x| x < start);
                    let hi = lo + times[lo..].partition_point(|&x| x < end);
                    if hi - lo < min.max(1) {
                        set.ranges.truncate(mark);
                        continue 'windows;
                    }
                    set.ranges
                        .push(((rows.start + lo) as u32, (rows.start + hi) as u32));
                }
                set.windows.push(Window {
                    segment: si as u32,
                    recording: recording as u32,
                    class: class as u16,
                    start_ns: start,
                    end_ns: end,
                });
            }
        }
        Ok(set)
    }
}

fn class_of(manifest: &Manifest, seg: &Segment) -> Result<usize> {
    manifest.class_index(&seg.class).ok_or_else(|| {
        Error::Usage(format!(
            "segment has class {:?}, not in the dataset",
            seg.class
        ))
    })
}

/// One window: where it is and what it is labelled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Window {
    /// Index of its segment in the list given to [`WindowPlan::extract`].
    pub segment: u32,
    /// Index of its recording in the manifest.
    pub recording: u32,
    /// Class index in the manifest.
    pub class: u16,
    /// Start (inclusive, ns).
    pub start_ns: i64,
    /// End (exclusive, ns).
    pub end_ns: i64,
}

/// Windows extracted from a dataset, with their per-sensor sample ranges.
#[derive(Debug, Clone)]
pub struct WindowSet<'a> {
    dataset: &'a Dataset,
    /// Sensors in the order given to [`WindowPlan::extract`].
    pub sensors: Vec<SensorKind>,
    tables: Vec<usize>,
    /// The windows, in segment order then time.
    pub windows: Vec<Window>,
    ranges: Vec<(u32, u32)>,
}

impl<'a> WindowSet<'a> {
    /// The dataset the windows were cut from.
    pub fn dataset(&self) -> &'a Dataset {
        self.dataset
    }

    /// Number of windows.
    pub fn len(&self) -> usize {
        self.windows.len()
    }

    /// True when no window fits.
    pub fn is_empty(&self) -> bool {
        self.windows.is_empty()
    }

    /// The samples of sensor number `s` (position in [`WindowSet::sensors`]) in window `i`.
    pub fn samples(&self, i: usize, s: usize) -> SensorWindow<'a> {
        let (lo, hi) = self.ranges[i * self.sensors.len() + s];
        SensorWindow {
            table: &self.dataset.tables[self.tables[s]],
            rows: lo as usize..hi as usize,
        }
    }
}

/// Borrowed samples of one sensor inside one window.
#[derive(Debug, Clone)]
pub struct SensorWindow<'a> {
    table: &'a SensorTable,
    rows: Range<usize>,
}

impl<'a> SensorWindow<'a> {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// True when the window holds no sample of this sensor.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Timestamps (ns).
    pub fn t_ns(&self) -> &'a [i64] {
        &self.table.t_ns[self.rows.clone()]
    }

    /// Values of channel `c`.
    pub fn channel(&self, c: usize) -> &'a [f32] {
        &self.table.channels[c][self.rows.clone()]
    }

    /// Number of channels.
    pub fn n_channels(&self) -> usize {
        self.table.channels.len()
    }

    /// Row `k` (0-based within the window) of list column `l` (e.g. a spectrum).
    pub fn list_row(&self, l: usize, k: usize) -> &'a [f32] {
        self.table.lists[l].row(self.rows.start + k)
    }

    /// The encoded image (PNG/JPEG bytes) of sample `k` within the window, for image
    /// sensors.
    pub fn image(&self, k: usize) -> Option<&'a [u8]> {
        let table: &'a SensorTable = self.table;
        table.images.as_ref().map(|im| im.data(self.rows.start + k))
    }

    /// Row range in the sensor's table.
    pub fn rows(&self) -> Range<usize> {
        self.rows.clone()
    }
}
