//! `terrabench scenes DIR`: paper 002 as a scored benchmark on synthetic scenes
//! (`synth --preset scenes`). For each colour space (J'a'b' with eq. 1's chromatic ΔE,
//! L*a*b* with CIE76) every scene is clustered by the pipeline of
//! `terrabench_models::segmentation` with Table I's parameters
//! ([`Params::paper002`]), each class gets the eq.-12 cost of the IMU run over its
//! terrain, and the result is scored:
//!
//! - **ARI**: adjusted Rand index of the pixel classes against the ground-truth mask;
//! - **cost ρ**: Spearman correlation, pooled over every terrain of every scene, of the
//!   cost each terrain learned (its majority class's cost) with the generator's true
//!   G_d(n0), and with its ISO 8608 class (ties shared);
//! - the number of classes found against the number of terrains.
//!
//! The *IMU-only* line is the same correlation for the terrains' own run costs: what
//! the costs would score with a perfect clustering.

use std::io::Write;
use std::time::Instant;

use anyhow::{Context, Result};
use serde::Serialize;
use terrabench_dataset::synth::scenes::{read_scenes, Scene};
use terrabench_leaderboards::agreement::{adjusted_rand_index, spearman};
use terrabench_models::segmentation::cost::{assign_costs, run_cost};
use terrabench_models::segmentation::{segment, ColourImage, ColourSpace, Params};

use crate::cli::ScenesArgs;

#[derive(Serialize)]
struct SceneResult {
    id: String,
    terrains: usize,
    superpixels: usize,
    clusters: usize,
    classes: usize,
    ari: f64,
    /// Cost each terrain learned, in the scene's terrain order.
    terrain_costs: Vec<f64>,
}

#[derive(Serialize)]
struct VariantResult {
    space: ColourSpace,
    label: &'static str,
    ari_mean: f64,
    ari_sd: f64,
    ari_min: f64,
    classes_mean: f64,
    cost_spearman_g0: Option<f64>,
    cost_spearman_iso: Option<f64>,
    seconds: f64,
    scenes: Vec<SceneResult>,
}

#[derive(Serialize)]
struct Report {
    scenes_dir: String,
    scenes: usize,
    terrains: usize,
    terrains_mean: f64,
    params: Params,
    imu_only_spearman_g0: Option<f64>,
    imu_only_spearman_iso: Option<f64>,
    variants: Vec<VariantResult>,
}

/// Truth of every terrain of every scene, pooled in scene order.
struct Truth {
    run_costs: Vec<Vec<f64>>,
    g0: Vec<f64>,
    iso: Vec<f64>,
}

fn truth(scenes: &[Scene]) -> Result<Truth> {
    let mut t = Truth {
        run_costs: Vec::new(),
        g0: Vec::new(),
        iso: Vec::new(),
    };
    for s in scenes {
        let costs = s
            .imu
            .iter()
            .map(|r| run_cost(&r.ax, &r.ay))
            .collect::<std::result::Result<Vec<_>, _>>()
            .with_context(|| format!("{}: IMU runs", s.entry.id))?;
        t.run_costs.push(costs);
        for terrain in &s.entry.terrains {
            t.g0.push(terrain.g0_m3);
            let class = terrain.iso_class.bytes().next().unwrap_or(b'A');
            t.iso.push(f64::from(class.saturating_sub(b'A')));
        }
    }
    Ok(t)
}

fn run_variant(
    scenes: &[Scene],
    truth: &Truth,
    space: ColourSpace,
    params: &Params,
) -> Result<VariantResult> {
    let started = Instant::now();
    let mut results = Vec::new();
    let mut learned = Vec::new();
    for (s, run_costs) in scenes.iter().zip(&truth.run_costs) {
        let id = &s.entry.id;
        let img = ColourImage::from_rgb8(&s.rgb, s.entry.size, s.entry.size, space)
            .with_context(|| format!("{id}: image"))?;
        let seg = segment(&img, params).with_context(|| format!("{id}: segmentation"))?;
        let costs = assign_costs(&seg.classes, seg.n_classes, &s.mask, run_costs)
            .with_context(|| format!("{id}: costs"))?;
        let mask: Vec<u32> = s.mask.iter().map(|&v| u32::from(v)).collect();
        let ari = adjusted_rand_index(&mask, &seg.classes)?;
        learned.extend_from_slice(&costs.terrain_cost);
        results.push(SceneResult {
            id: id.clone(),
            terrains: s.entry.terrains.len(),
            superpixels: seg.n_superpixels,
            clusters: seg.n_clusters,
            classes: seg.n_classes,
            ari,
            terrain_costs: costs.terrain_cost,
        });
    }
    let seconds = started.elapsed().as_secs_f64();
    let aris: Vec<f64> = results.iter().map(|r| r.ari).collect();
    let (ari_mean, ari_sd) = terrabench_leaderboards::scoring::mean_sd(&aris);
    Ok(VariantResult {
        space,
        label: space.label(),
        ari_mean,
        ari_sd,
        ari_min: aris.iter().copied().fold(f64::INFINITY, f64::min),
        classes_mean: results.iter().map(|r| r.classes as f64).sum::<f64>() / results.len() as f64,
        cost_spearman_g0: spearman(&learned, &truth.g0)?,
        cost_spearman_iso: spearman(&learned, &truth.iso)?,
        seconds,
        scenes: results,
    })
}

/// Runs `scenes`.
pub fn run(args: &ScenesArgs, out: &mut dyn Write) -> Result<()> {
    let scenes = read_scenes(&args.scenes)?;
    let truth = truth(&scenes)?;
    let params = Params::paper002();
    let variants = ColourSpace::ALL
        .iter()
        .map(|&space| run_variant(&scenes, &truth, space, &params))
        .collect::<Result<Vec<_>>>()?;
    let own: Vec<f64> = truth.run_costs.iter().flatten().copied().collect();
    let report = Report {
        scenes_dir: args.scenes.display().to_string(),
        scenes: scenes.len(),
        terrains: truth.g0.len(),
        terrains_mean: truth.g0.len() as f64 / scenes.len() as f64,
        params,
        imu_only_spearman_g0: spearman(&own, &truth.g0)?,
        imu_only_spearman_iso: spearman(&own, &truth.iso)?,
        variants,
    };
    if args.json.is_set() {
        return super::print_json(out, &report);
    }
    print_table(&report, out)
}

fn fmt_rho(r: Option<f64>) -> String {
    r.map_or_else(|| "undefined".into(), |v| format!("{v:.3}"))
}

fn print_table(r: &Report, out: &mut dyn Write) -> Result<()> {
    let p = &r.params;
    writeln!(
        out,
        "paper 002 on {} scenes ({} terrains, {:.1} per scene) from {}\n  k = {}, p = {}, E_DB = {}, E_I = {}, MinPts = {}, {} SLIC iterations",
        r.scenes, r.terrains, r.terrains_mean, r.scenes_dir, p.k, p.p, p.e_db, p.e_i, p.min_pts, p.iterations
    )?;
    writeln!(
        out,
        "{:<34} {:>16} {:>9} {:>8} {:>10} {:>10} {:>7}",
        "colour space", "ARI mean ± sd", "ARI min", "classes", "cost ρ G_d", "cost ρ ISO", "time s"
    )?;
    for v in &r.variants {
        writeln!(
            out,
            "{:<34} {:>16} {:>9.3} {:>8.1} {:>10} {:>10} {:>7.2}",
            v.label,
            format!("{:.3} ± {:.3}", v.ari_mean, v.ari_sd),
            v.ari_min,
            v.classes_mean,
            fmt_rho(v.cost_spearman_g0),
            fmt_rho(v.cost_spearman_iso),
            v.seconds
        )?;
    }
    writeln!(
        out,
        "IMU only (each terrain's own run, a perfect clustering): cost ρ G_d {}, ISO {}",
        fmt_rho(r.imu_only_spearman_g0),
        fmt_rho(r.imu_only_spearman_iso)
    )?;
    Ok(())
}
