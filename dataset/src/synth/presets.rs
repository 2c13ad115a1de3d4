//! What a preset generates: which terrain classes, how many runs of each, how long, and
//! which runs cross from one terrain to another. Durations are drawn from the seed, so a
//! preset plus a seed fixes the whole plan.

use serde::{Deserialize, Serialize};

use super::random::Rng;
use super::terrain::Terrain;
use terrabench_core::rng::tag;

/// A generation preset of `terrabench synth --preset` (named apart from the model
/// presets of `terrabench-models`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SynthPreset {
    /// For tests: 3 classes (asphalt, grass, gravel), 3 runs of about 10 s, one of them
    /// with a transition; generated in well under a second.
    Tiny,
    /// The demo dataset: 8 classes, 4 runs of 2–4 min per class plus 4 runs with a
    /// transition mid-run (about 1.8 h of driving).
    Default,
}

impl SynthPreset {
    /// Name as written on the command line (`tiny`, `default`).
    pub fn name(self) -> &'static str {
        match self {
            SynthPreset::Tiny => "tiny",
            SynthPreset::Default => "default",
        }
    }
}

impl std::str::FromStr for SynthPreset {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "tiny" => Ok(SynthPreset::Tiny),
            "default" => Ok(SynthPreset::Default),
            other => Err(format!(
                "unknown preset {other:?} (expected tiny or default)"
            )),
        }
    }
}

impl std::fmt::Display for SynthPreset {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One stretch of a run on a single terrain, by duration.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedSegment {
    /// Terrain driven on.
    pub terrain: Terrain,
    /// Duration in seconds.
    pub duration_s: f64,
}

/// One run (one bag): its id, index (for its random streams and its start time) and
/// terrain segments in driving order.
#[derive(Debug, Clone, PartialEq)]
pub struct RunPlan {
    /// Run id, also the bag's file stem (`asphalt_1`, `asphalt-grass_1`).
    pub id: String,
    /// Position in the plan.
    pub index: usize,
    /// Segments in order.
    pub segments: Vec<PlannedSegment>,
}

impl RunPlan {
    /// Total duration in seconds.
    pub fn duration_s(&self) -> f64 {
        self.segments.iter().map(|s| s.duration_s).sum()
    }
}

/// Classes of a preset, in label order.
pub fn classes(preset: SynthPreset) -> Vec<Terrain> {
    match preset {
        SynthPreset::Tiny => vec![Terrain::Asphalt, Terrain::Grass, Terrain::Gravel],
        SynthPreset::Default => Terrain::ALL.to_vec(),
    }
}

/// The runs a preset generates for `seed`.
pub fn plan(preset: SynthPreset, seed: u64) -> Vec<RunPlan> {
    let mut rng = Rng::stream(seed, &[tag("plan")]);
    let mut runs = Vec::new();
    let mut push = |id, segments| push_run(&mut runs, id, segments);
    match preset {
        SynthPreset::Tiny => {
            push("asphalt_1".into(), vec![seg(Terrain::Asphalt, 10.0)]);
            push("gravel_1".into(), vec![seg(Terrain::Gravel, 10.0)]);
            push(
                "grass-gravel_1".into(),
                vec![seg(Terrain::Grass, 6.0), seg(Terrain::Gravel, 4.0)],
            );
        }
        SynthPreset::Default => default_block(&mut rng, 0, &mut push),
    }
    runs
}

/// A segment of `duration_s` rounded to whole tenths of a second (short label times in
/// labels.csv).
fn seg(terrain: Terrain, duration_s: f64) -> PlannedSegment {
    PlannedSegment {
        terrain,
        duration_s: (duration_s * 10.0).round() / 10.0,
    }
}

/// Appends a run, numbered by its position.
fn push_run(runs: &mut Vec<RunPlan>, id: String, segments: Vec<PlannedSegment>) {
    let index = runs.len();
    runs.push(RunPlan {
        id,
        index,
        segments,
    });
}

/// The default preset's runs of block `block` (0 is the default preset itself): for every
/// class 4 runs of 2–4 min numbered from `4 block + 1`, then 4 runs with a transition
/// mid-run numbered `block + 1`, durations drawn from `rng`.
fn default_block(rng: &mut Rng, block: usize, push: &mut dyn FnMut(String, Vec<PlannedSegment>)) {
    for t in Terrain::ALL {
        for k in 1..=4 {
            let d = rng.range(120.0, 240.0);
            push(format!("{}_{}", t.name(), 4 * block + k), vec![seg(t, d)]);
        }
    }
    let pairs = [
        (Terrain::Asphalt, Terrain::Grass),
        (Terrain::Concrete, Terrain::Gravel),
        (Terrain::Soil, Terrain::Grass),
        (Terrain::Sand, Terrain::Snow),
    ];
    for (a, b) in pairs {
        let (da, db) = (rng.range(60.0, 90.0), rng.range(60.0, 90.0));
        push(
            format!("{}-{}_{}", a.name(), b.name(), block + 1),
            vec![seg(a, da), seg(b, db)],
        );
    }
}

/// Largest `--hours` accepted: about 5,600 runs, 400 GB of bags.
pub const MAX_HOURS: f64 = 1000.0;

/// The default preset grown to at least `hours` of driving: its own runs (block 0, the
/// same as [`plan`]), then further blocks of the same design, each from its own random
/// stream `(seed, "plan", block)`, until the total reaches `hours`. Deterministic by seed;
/// any `hours` up to the default's own 1.8 h gives exactly [`plan`]'s runs.
pub fn plan_hours(seed: u64, hours: f64) -> Result<Vec<RunPlan>, String> {
    if !(hours.is_finite() && hours > 0.0 && hours <= MAX_HOURS) {
        return Err(format!(
            "--hours {hours}: expected a number of hours in (0, {MAX_HOURS}]"
        ));
    }
    let mut runs = plan(SynthPreset::Default, seed);
    let total = |runs: &[RunPlan]| runs.iter().map(RunPlan::duration_s).sum::<f64>();
    let mut block = 1;
    while total(&runs) < hours * 3600.0 {
        let mut rng = Rng::stream(seed, &[tag("plan"), block as u64]);
        default_block(&mut rng, block, &mut |id, segments| {
            push_run(&mut runs, id, segments)
        });
        block += 1;
    }
    Ok(runs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plans_are_deterministic_and_cover_every_class() {
        assert_eq!(plan(SynthPreset::Default, 3), plan(SynthPreset::Default, 3));
        assert_ne!(plan(SynthPreset::Default, 3), plan(SynthPreset::Default, 4));
        for preset in [SynthPreset::Tiny, SynthPreset::Default] {
            let runs = plan(preset, 1);
            for c in classes(preset) {
                assert!(runs
                    .iter()
                    .any(|r| r.segments.iter().any(|s| s.terrain == c)));
            }
            assert!(
                runs.iter().any(|r| r.segments.len() > 1),
                "a transition run"
            );
        }
        assert_eq!("tiny".parse::<SynthPreset>().unwrap(), SynthPreset::Tiny);
        // --hours grows the default by whole blocks, keeping its own runs first.
        let base = plan(SynthPreset::Default, 3);
        assert_eq!(plan_hours(3, 1.0).unwrap(), base);
        let big = plan_hours(3, 6.0).unwrap();
        assert_eq!(big[..base.len()], base[..]);
        assert!(big.iter().map(RunPlan::duration_s).sum::<f64>() >= 6.0 * 3600.0);
        assert_eq!(big, plan_hours(3, 6.0).unwrap());
        let ids: std::collections::BTreeSet<&str> = big.iter().map(|r| r.id.as_str()).collect();
        assert_eq!(ids.len(), big.len(), "run ids unique");
        assert!(plan_hours(3, 0.0).is_err() && plan_hours(3, f64::NAN).is_err());
        assert!("huge".parse::<SynthPreset>().is_err());
    }
}
