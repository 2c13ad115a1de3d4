//! # Synthetic multimodal terrain recordings (`terrabench synth`)
//!
//! Physics-based recordings of a small skid-steer robot driving over eight terrain
//! classes, written as ROS 2 MCAP bags (the topics and schemas a real robot would
//! record) plus a `labels.csv` sidecar, so the suite's main job runs on a fresh machine
//! with no download. Everything is deterministic by seed: the same seed gives
//! byte-identical files. The model, its equations and parameters with their sources are
//! in `docs/synthetic.md`.
//!
//! Pipeline of one run: [`presets`] plans terrain segments and durations → [`vehicle`]
//! draws the driving profile → [`terrain`] synthesizes ISO 8608 profiles with class
//! structure → [`vehicle::integrate`] runs paper 003's 3-DOF body model at 1 kHz →
//! [`sensors`] samples IMU, wheels and odometry; [`spectra`] and [`textures`] render
//! what the spectrometer and macro camera see → [`writer`] writes the bag.
//!
//! ```no_run
//! use terrabench_dataset::synth::{generate, SynthPreset};
//! # fn main() -> terrabench_dataset::Result<()> {
//! let summary = generate("synth-tiny".as_ref(), SynthPreset::Tiny, 21, false, &terrabench_core::NoProgress)?;
//! for run in &summary.runs {
//!     println!("{} {:?}", run.bag, run.messages);
//! }
//! # Ok(()) }
//! ```

pub mod presets;
pub mod random;
pub mod scenes;
pub mod sensors;
pub mod spectra;
pub mod terrain;
pub mod textures;
pub mod vehicle;
pub mod writer;

#[cfg(test)]
mod tests;

use std::collections::BTreeMap;
use std::path::Path;

use rayon::prelude::*;
use serde::Serialize;

pub use presets::{RunPlan, SynthPreset, MAX_HOURS};
pub use terrain::Terrain;
pub use writer::{RunMessages, TOPIC_IMAGE, TOPIC_IMU, TOPIC_ODOM, TOPIC_SPECTRUM, TOPIC_WHEELS};

use terrabench_core::output::{write_json_atomic, Output, OutputKind};
use terrabench_core::rng::tag;
use terrabench_core::Progress;

use crate::{Error, Result};
use random::Rng;
use terrain::SegmentGround;

/// Header stamp of the first message of run 0 (s since the epoch); run i starts i hours
/// later.
pub const START_S: i64 = 1_700_000_000;
/// Name of the labels sidecar.
pub const LABELS_FILE: &str = "labels.csv";

/// One label interval, in seconds from the bag's first header stamp.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Label {
    /// Start (s).
    pub start_s: f64,
    /// End (s).
    pub end_s: f64,
    /// Terrain class name.
    pub terrain: String,
}

/// One simulated run, in memory.
#[derive(Debug, Clone)]
pub struct Recording {
    /// The plan it realizes.
    pub plan: RunPlan,
    /// First header stamp (ns).
    pub start_ns: i64,
    /// Label intervals.
    pub labels: Vec<Label>,
    /// Every message.
    pub messages: RunMessages,
}

/// What was written for one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    /// Run id.
    pub id: String,
    /// Bag path relative to the output folder (as in `labels.csv`).
    pub bag: String,
    /// First header stamp (ns since the epoch).
    pub start_ns: i64,
    /// Duration (s).
    pub duration_s: f64,
    /// Label intervals.
    pub labels: Vec<Label>,
    /// Messages per topic.
    pub messages: BTreeMap<String, u64>,
    /// First and last header stamp per topic (ns).
    pub stamps_ns: BTreeMap<String, (i64, i64)>,
    /// A few decoded field values, for cross-checks by independent readers
    /// (`"/imu/data linear_acceleration.z"` = that field of the first message, ...).
    pub probe: BTreeMap<String, f64>,
    /// File size (bytes).
    pub bytes: u64,
}

/// What [`generate`] wrote.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SynthSummary {
    /// The generation preset.
    pub preset: SynthPreset,
    /// Seed.
    pub seed: u64,
    /// Class names, in label order.
    pub classes: Vec<String>,
    /// Runs in plan order.
    pub runs: Vec<RunSummary>,
}

fn stream(seed: u64, run: usize, what: &str) -> Rng {
    Rng::stream(seed, &[tag("run"), run as u64, tag(what)])
}

/// The mechanical part of one run: the robot, its motion with the body response,
/// the ground of each segment (with its drawn ISO 8608 level `g0`), the labels and the
/// height profile. [`simulate`] samples every sensor from it; the scene generator
/// ([`scenes`]) samples only the IMU.
pub struct Driven {
    /// The run's robot.
    pub vehicle: vehicle::Vehicle,
    /// Motion and body response at [`vehicle::SIM_HZ`].
    pub motion: vehicle::Motion,
    /// Ground of each planned segment.
    pub grounds: Vec<SegmentGround>,
    /// Label intervals.
    pub labels: Vec<Label>,
    /// Left and right height profiles.
    pub profile: terrain::Profile,
}

/// Drives a plan: `stream(what)` gives the random stream of each stage (`"vehicle"`,
/// `"drive"`, `"ground"`, `"profile"`), so callers choose their own stream family.
pub fn drive_plan(plan: &RunPlan, stream: &dyn Fn(&str) -> Rng) -> Driven {
    let veh = vehicle::Vehicle::for_run(&mut stream("vehicle"));
    let steps = (plan.duration_s() * vehicle::SIM_HZ).round() as usize;
    let mut motion = vehicle::drive(&mut stream("drive"), steps);
    let at_step = |t: f64| ((t * vehicle::SIM_HZ) as usize).min(steps - 1);
    let (grounds, labels) = segment_grounds(plan, &mut stream("ground"), |t| motion.s[at_step(t)]);
    let margin = veh.wheelbase;
    let profile = terrain::synthesize(
        &mut stream("profile"),
        &grounds,
        -margin,
        motion.s[steps - 1] + margin,
        veh.track,
    );
    vehicle::integrate(&veh, &profile, &grounds, &mut motion);
    Driven {
        vehicle: veh,
        motion,
        grounds,
        labels,
        profile,
    }
}

/// Simulates one run of a plan (see the module documentation for the pipeline).
pub fn simulate(plan: &RunPlan, seed: u64) -> Recording {
    let i = plan.index;
    let duration = plan.duration_s();
    let Driven {
        vehicle: veh,
        motion,
        grounds,
        labels,
        profile,
    } = drive_plan(plan, &|what| stream(seed, i, what));
    let steps = motion.len();
    let at_step = |t: f64| ((t * vehicle::SIM_HZ) as usize).min(steps - 1);

    let start_ns = (START_S + 3600 * i as i64) * 1_000_000_000;
    let imu = sensors::imu(&mut stream(seed, i, "imu"), &motion, start_ns);
    let (wheels, odom) = sensors::wheels(
        &mut stream(seed, i, "wheels"),
        &veh,
        &motion,
        &profile,
        &grounds,
        start_ns,
    );

    let mut rng = stream(seed, i, "spectra");
    let refl = per_segment(plan, &mut rng, spectra::Reflectance::for_run);
    let sky = spectra::Illumination::for_run(&mut rng);
    let segment_at = |t: f64| profile.segment_at(motion.s[at_step(t)]);
    let spectra = spectra::spectra(&mut rng, &refl, &sky, &segment_at, duration, start_ns);

    let mut rng = stream(seed, i, "images");
    let looks = per_segment(plan, &mut rng, textures::Look::for_run);
    let look_at = |t: f64| (segment_at(t), motion.s[at_step(t)]);
    let exposure = |t: f64| sky.drift(t);
    let images = textures::images(&mut rng, &look_at, &looks, &exposure, duration, start_ns);

    Recording {
        plan: plan.clone(),
        start_ns,
        labels,
        messages: RunMessages {
            imu,
            wheels,
            odom,
            spectra,
            images,
        },
    }
}

/// The ground of each planned segment, its parameters drawn from `rng`, beginning where
/// the vehicle is (`distance_at(t)`, m) when the segment's time begins (the first one
/// everywhere before); and each segment's label, its times rounded to 0.1 s.
fn segment_grounds(
    plan: &RunPlan,
    rng: &mut Rng,
    distance_at: impl Fn(f64) -> f64,
) -> (Vec<SegmentGround>, Vec<Label>) {
    let mut grounds = Vec::new();
    let mut labels = Vec::new();
    let mut t = 0.0;
    for seg in &plan.segments {
        let g = seg.terrain.ground();
        let start_m = if t == 0.0 {
            f64::NEG_INFINITY
        } else {
            distance_at(t)
        };
        grounds.push(SegmentGround {
            terrain: seg.terrain,
            start_m,
            g0: rng.log_range(g.g0.0, g.g0.1),
            rolling: rng.range(g.rolling.0, g.rolling.1),
        });
        let end = ((t + seg.duration_s) * 10.0).round() / 10.0;
        labels.push(Label {
            start_s: t,
            end_s: end,
            terrain: seg.terrain.name().into(),
        });
        t = end;
    }
    (grounds, labels)
}

/// One value per segment of the plan, drawn from `rng` in segment order.
fn per_segment<T>(plan: &RunPlan, rng: &mut Rng, draw: impl Fn(&mut Rng, Terrain) -> T) -> Vec<T> {
    plan.segments.iter().map(|s| draw(rng, s.terrain)).collect()
}

fn stamps<T>(msgs: &[(i64, T)]) -> (i64, i64) {
    (
        msgs.first().map_or(0, |m| m.0),
        msgs.last().map_or(0, |m| m.0),
    )
}

fn summarize(rec: &Recording, bag: String, bytes: u64) -> RunSummary {
    let m = &rec.messages;
    let mut probe = BTreeMap::new();
    let mut put = |k: &str, v: f64| {
        probe.insert(k.to_string(), v);
    };
    if let Some((_, x)) = m.imu.first() {
        put("/imu/data linear_acceleration.z", x.linear_acceleration.z);
        put("/imu/data angular_velocity.x", x.angular_velocity.x);
        put(
            "/imu/data orientation_covariance[0]",
            x.orientation_covariance[0],
        );
    }
    if let Some((_, x)) = m.wheels.last() {
        put("/wheels velocity[0] (last)", x.velocity[0]);
        put("/wheels effort[1] (last)", x.effort[1]);
    }
    if let Some((_, x)) = m.odom.first() {
        put("/odom twist.linear.x", x.twist.twist.linear.x);
    }
    if let Some((_, x)) = m.spectra.first() {
        put("/spectrometer len(values)", x.values.len() as f64);
        put("/spectrometer values[100]", f64::from(x.values[100]));
        put("/spectrometer light[100]", f64::from(x.light[100]));
        put(
            "/spectrometer wavelengths_nm[255]",
            f64::from(x.wavelengths_nm[255]),
        );
    }
    if let Some((_, x)) = m.images.first() {
        put("/camera/macro/compressed len(data)", x.data.len() as f64);
    }
    RunSummary {
        id: rec.plan.id.clone(),
        bag,
        start_ns: rec.start_ns,
        duration_s: rec.plan.duration_s(),
        labels: rec.labels.clone(),
        messages: m.counts(),
        stamps_ns: [
            (TOPIC_IMU, stamps(&m.imu)),
            (TOPIC_WHEELS, stamps(&m.wheels)),
            (TOPIC_ODOM, stamps(&m.odom)),
            (TOPIC_SPECTRUM, stamps(&m.spectra)),
            (TOPIC_IMAGE, stamps(&m.images)),
        ]
        .into_iter()
        .map(|(t, s)| (t.to_string(), s))
        .collect(),
        probe,
        bytes,
    }
}

/// Generates a preset into the folder `out`: `<run id>.mcap` per run plus `labels.csv`
/// (`bag,start_s,end_s,terrain`, times in seconds from each bag's first header stamp).
/// Written atomically ([`terrabench_core::output`]): into a staging sibling folder renamed at the
/// end, with `synth.json` (preset, seed, generator version) marking it as generated; an
/// existing `out` is refused unless `force`, and then replaced only if it is an earlier
/// generated folder, once the new one is complete.
pub fn generate(
    out: &Path,
    preset: SynthPreset,
    seed: u64,
    force: bool,
    progress: &dyn Progress,
) -> Result<SynthSummary> {
    let plans = presets::plan(preset, seed);
    generate_plans(out, preset, seed, None, plans, force, progress)
}

/// Like [`generate`] for the default preset grown to at least `hours` of driving
/// ([`presets::plan_hours`]: `synth --hours`), to measure how the suite scales without
/// shipping data; `synth.json` records the hours.
pub fn generate_hours(
    out: &Path,
    seed: u64,
    hours: f64,
    force: bool,
    progress: &dyn Progress,
) -> Result<SynthSummary> {
    let plans = presets::plan_hours(seed, hours).map_err(Error::Usage)?;
    generate_plans(
        out,
        SynthPreset::Default,
        seed,
        Some(hours),
        plans,
        force,
        progress,
    )
}

/// Memory one run holds while it is simulated and written, per second of driving: the
/// peak resident set of `synth --preset default` on one thread (54 MB) less that of
/// `--preset tiny` (13 MB), over the default preset's longest run (238 s), is 172 KB/s;
/// rounded up.
const RUN_BYTES_PER_S: f64 = 200_000.0;

/// How many runs to simulate at once: all (in parallel) without a memory budget; under
/// one, as many as its headroom holds ([`terrabench_core::budget::at_once`]), after
/// refusing a plan whose longest run alone cannot fit, before anything is written.
fn runs_at_once(plans: &[RunPlan]) -> Result<usize> {
    let need = |p: &RunPlan| (p.duration_s() * RUN_BYTES_PER_S) as u64;
    let Some(longest) = plans
        .iter()
        .max_by(|a, b| a.duration_s().total_cmp(&b.duration_s()))
    else {
        return Ok(1);
    };
    if terrabench_core::budget::max_memory().is_none() {
        return Ok(plans.len());
    }
    let what = format!(
        "simulating run {} ({:.0} s of driving)",
        longest.id,
        longest.duration_s()
    );
    terrabench_core::budget::check(&what, need(longest))?;
    Ok(terrabench_core::budget::at_once(
        rayon::current_num_threads(),
        need(longest),
    ))
}

fn generate_plans(
    out: &Path,
    preset: SynthPreset,
    seed: u64,
    hours: Option<f64>,
    plans: Vec<RunPlan>,
    force: bool,
    progress: &dyn Progress,
) -> Result<SynthSummary> {
    let at_once = runs_at_once(&plans)?;
    let staging = Output::begin(out, OutputKind::Recordings, &[], force)?;
    progress.start(plans.len() as u64, "synth");
    let mut runs: Vec<RunSummary> = Vec::with_capacity(plans.len());
    for batch in plans.chunks(at_once) {
        let done: Vec<RunSummary> = batch
            .par_iter()
            .map(|plan| {
                let rec = simulate(plan, seed);
                let bag = format!("{}.mcap", plan.id);
                let bytes = writer::write_mcap(&staging.stage().join(&bag), &rec.messages)?;
                progress.inc(1);
                Ok(summarize(&rec, bag, bytes))
            })
            .collect::<Result<_>>()?;
        runs.extend(done);
    }
    progress.finish();

    let mut csv = String::from("bag,start_s,end_s,terrain\n");
    for r in &runs {
        for l in &r.labels {
            csv.push_str(&format!(
                "{},{:?},{:?},{}\n",
                r.bag, l.start_s, l.end_s, l.terrain
            ));
        }
    }
    let labels = staging.stage().join(LABELS_FILE);
    std::fs::write(&labels, csv).map_err(|e| Error::io(&labels, e))?;
    let summary = SynthSummary {
        preset,
        seed,
        classes: presets::classes(preset)
            .iter()
            .map(|c| c.name().to_string())
            .collect(),
        runs,
    };
    let mut marker = serde_json::json!({
        "generator": OutputKind::Recordings.marker_tag().1,
        "terrabench_version": env!("CARGO_PKG_VERSION"),
        "preset": preset.name(),
        "seed": seed,
        "runs": summary.runs.len(),
    });
    if let Some(h) = hours {
        marker["hours"] = h.into();
    }
    write_json_atomic(
        &staging.stage().join(OutputKind::Recordings.marker()),
        &marker,
    )?;
    staging.publish()?;
    Ok(summary)
}
