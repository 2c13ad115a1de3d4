//! `terrabench synth`: physics-based synthetic multimodal recordings as ROS 2 bags (MCAP)
//! plus `labels.csv`, the embedded default that needs no download (docs/synthetic.md).

use std::io::Write;
use std::time::Instant;

use anyhow::Result;
use serde::Serialize;
use terrabench_dataset::synth::{generate, generate_hours, scenes, SynthPreset};

use crate::cli::SynthArgs;
use crate::progress::Bars;

#[derive(Serialize)]
struct Summary<'a> {
    out: String,
    preset: &'a str,
    seed: u64,
    classes: &'a [String],
    runs: usize,
    messages: u64,
    bytes: u64,
    driving_s: f64,
    elapsed_s: f64,
}

/// Runs `synth`.
pub fn run(args: &SynthArgs, out: &mut dyn Write) -> Result<()> {
    let started = Instant::now();
    if args.preset == "scenes" {
        return synth_scenes(args, started, out);
    }
    let preset: SynthPreset = args.preset.parse().map_err(anyhow::Error::msg)?;
    let summary = match args.hours {
        None => generate(
            &args.out,
            preset,
            args.seed,
            args.force.is_set(),
            &Bars::default(),
        )?,
        Some(h) if preset == SynthPreset::Default => generate_hours(
            &args.out,
            args.seed,
            h,
            args.force.is_set(),
            &Bars::default(),
        )?,
        Some(_) => {
            anyhow::bail!("--hours grows the default preset; drop it or use --preset default")
        }
    };
    let s = Summary {
        out: args.out.display().to_string(),
        preset: preset.name(),
        seed: args.seed,
        classes: &summary.classes,
        runs: summary.runs.len(),
        messages: summary.runs.iter().flat_map(|r| r.messages.values()).sum(),
        bytes: summary.runs.iter().map(|r| r.bytes).sum(),
        driving_s: summary.runs.iter().map(|r| r.duration_s).sum(),
        elapsed_s: started.elapsed().as_secs_f64(),
    };
    if args.json.is_set() {
        return super::print_json(out, &s);
    }
    writeln!(
        out,
        "wrote {} runs ({:.0} s of driving, {} classes: {}) to {} in {:.1} s\n  {} messages, {:.1} MB; labels in {}/labels.csv\n  next: terrabench convert {} --format mcap --labels {}/labels.csv --out DATASET",
        s.runs,
        s.driving_s,
        s.classes.len(),
        s.classes.join(", "),
        s.out,
        s.elapsed_s,
        s.messages,
        s.bytes as f64 / 1e6,
        s.out,
        s.out,
        s.out
    )?;
    Ok(())
}

/// `synth --preset scenes`: paper 002's scenes (`terrabench_dataset::synth::scenes`).
fn synth_scenes(args: &SynthArgs, started: Instant, out: &mut dyn Write) -> Result<()> {
    if args.hours.is_some() {
        anyhow::bail!("--hours grows the default preset; drop it for --preset scenes");
    }
    let m = scenes::generate(&args.out, args.seed, scenes::N_SCENES, args.force.is_set())?;
    let terrains: usize = m.scenes.iter().map(|s| s.terrains.len()).sum();
    if args.json.is_set() {
        return super::print_json(out, &m);
    }
    writeln!(
        out,
        "wrote {} scenes ({}×{} px, {terrains} terrains with an IMU run each) to {} in {:.1} s\n  next: terrabench scenes {}",
        m.scenes.len(),
        scenes::SIZE,
        scenes::SIZE,
        args.out.display(),
        started.elapsed().as_secs_f64(),
        args.out.display()
    )?;
    Ok(())
}
