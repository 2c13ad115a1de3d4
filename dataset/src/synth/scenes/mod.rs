//! # Synthetic terrain scenes for paper 002 (`terrabench synth --preset scenes`)
//!
//! Paper 002 (Sec. III) clusters a top-down image of the ground by colour and learns each
//! cluster's traversal cost from the IMU while the robot drives over it. A *scene* is
//! that situation in miniature: a mosaic RGB image of 3–5 terrains in irregular regions
//! ([`mosaic`]) with a per-pixel ground-truth mask, under one varying illumination, plus
//! one IMU run over each of its terrains, simulated by the same vehicle and ISO 8608
//! terrain models as `synth` ([`super::drive_plan`], [`super::sensors::imu`]). The
//! truth is the terrain of every pixel and each run's ISO 8608 level G_d(n0) and class.
//!
//! Written to a folder (see `docs/synthetic.md`, "Scenes"):
//! `scene_NN.png` (RGB8), `scene_NN_mask.png` (8-bit grey, the index of the pixel's
//! terrain in the scene's list), `scene_NN_<terrain>_imu.csv`
//! (`t_s,ax,ay,az,wx,wy,wz`, m/s² and rad/s at 100 Hz) and `scenes.json`, the manifest
//! and output marker. Deterministic by seed; byte-identical files for a seed.

pub mod mosaic;
mod read;

use std::fmt::Write as _;
use std::path::Path;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

pub use mosaic::{Illumination, Shading};
pub use read::{read_scenes, Scene, SceneImu};

use super::presets::{PlannedSegment, RunPlan};
use super::random::Rng;
use super::terrain::Terrain;
use super::textures::{encode_png, Look};
use super::{drive_plan, sensors, START_S};
use crate::{Error, Result};
use terrabench_core::output::{write_json_atomic, Output, OutputKind};
use terrabench_core::rng::tag;

/// Name of the manifest (also the output's marker, [`OutputKind::Scenes`]).
pub const MANIFEST: &str = "scenes.json";
/// Scenes of the preset.
pub const N_SCENES: usize = 10;
/// Side of a scene (pixels, 2 mm each as the macro camera's: 0.48 m).
pub const SIZE: usize = 240;
/// Duration of each IMU run (s).
pub const RUN_S: f64 = 20.0;

/// One terrain of a scene, with the truth about its run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneTerrain {
    /// Terrain name (as in `labels.csv`).
    pub name: String,
    /// Its value in the mask.
    pub mask_value: u8,
    /// Pixels of the scene it covers.
    pub pixels: usize,
    /// ISO 8608 level G_d(n0) of the run's ground (m³, n0 = 0.1 cycles/m).
    pub g0_m3: f64,
    /// ISO 8608 class of `g0_m3` (A–H).
    pub iso_class: String,
    /// The IMU run's CSV, relative to the folder.
    pub imu: String,
}

/// One scene's entry in the manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneEntry {
    /// Scene id (`scene_01`, ...).
    pub id: String,
    /// RGB image, relative to the folder.
    pub image: String,
    /// Mask image, relative to the folder.
    pub mask: String,
    /// Width = height (pixels).
    pub size: usize,
    /// The light it was rendered under.
    pub illumination: Illumination,
    /// Its terrains, in mask order.
    pub terrains: Vec<SceneTerrain>,
}

/// The manifest `scenes.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneManifest {
    /// Always `"terrabench synth --preset scenes"`.
    pub generator: String,
    /// Version of terrabench that wrote it.
    pub terrabench_version: String,
    /// Seed.
    pub seed: u64,
    /// Scenes.
    pub scenes: Vec<SceneEntry>,
}

/// ISO 8608:2016 class of a displacement PSD level G_d(n0) (m³): A below 32·10⁻⁶, each
/// following class 4 times wider (B up to 128·10⁻⁶, ... G up to 131 072·10⁻⁶), H above.
pub fn iso_class(g0_m3: f64) -> char {
    let mut bound = 32e-6;
    for c in ['A', 'B', 'C', 'D', 'E', 'F', 'G'] {
        if g0_m3 < bound {
            return c;
        }
        bound *= 4.0;
    }
    'H'
}

fn stream(seed: u64, scene: usize, what: &[u64]) -> Rng {
    let mut tags = vec![tag("scene"), scene as u64];
    tags.extend_from_slice(what);
    Rng::stream(seed, &tags)
}

/// 3–5 distinct terrains of the eight, drawn for one scene.
fn draw_terrains(rng: &mut Rng) -> Vec<Terrain> {
    let n = 3 + rng.below(3) as usize;
    let mut all = Terrain::ALL.to_vec();
    for i in 0..n {
        let j = i + rng.below((all.len() - i) as u64) as usize;
        all.swap(i, j);
    }
    all.truncate(n);
    all
}

/// An IMU run of [`RUN_S`] over `terrain` and the G_d(n0) its ground was drawn with;
/// CSV text `t_s,ax,ay,az,wx,wy,wz`.
fn imu_run(seed: u64, scene: usize, k: usize, terrain: Terrain) -> (f64, String) {
    let plan = RunPlan {
        id: format!("scene_{scene:02}_{}", terrain.name()),
        index: k,
        segments: vec![PlannedSegment {
            terrain,
            duration_s: RUN_S,
        }],
    };
    let run = |what: &str| stream(seed, scene, &[tag("run"), k as u64, tag(what)]);
    let driven = drive_plan(&plan, &run);
    let start_ns = START_S * 1_000_000_000;
    let imu = sensors::imu(&mut run("imu"), &driven.motion, start_ns);
    let mut csv = String::from("t_s,ax,ay,az,wx,wy,wz\n");
    for (ns, m) in &imu {
        let (a, w) = (&m.linear_acceleration, &m.angular_velocity);
        let _ = writeln!(
            csv,
            "{:.2},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6}",
            (ns - start_ns) as f64 * 1e-9,
            a.x,
            a.y,
            a.z,
            w.x,
            w.y,
            w.z
        );
    }
    (driven.grounds[0].g0, csv)
}

/// Renders scene `s` and simulates its runs; writes its files into `dir`.
fn write_scene(dir: &Path, seed: u64, s: usize) -> Result<SceneEntry> {
    let id = format!("scene_{:02}", s + 1);
    let terrains = draw_terrains(&mut stream(seed, s, &[tag("terrains")]));
    let map = mosaic::regions(
        &mut stream(seed, s, &[tag("regions")]),
        SIZE,
        terrains.len(),
    );
    let mut rng = stream(seed, s, &[tag("looks")]);
    let looks: Vec<Look> = terrains
        .iter()
        .map(|&t| Look::for_run(&mut rng, t))
        .collect();
    let light = Illumination::draw(&mut stream(seed, s, &[tag("light")]), SIZE);
    let rgb = mosaic::render(
        &mut stream(seed, s, &[tag("render")]),
        &map,
        SIZE,
        &looks,
        &light,
    );
    let (image, mask) = (format!("{id}.png"), format!("{id}_mask.png"));
    write_png(&dir.join(&image), &rgb, true)?;
    write_png(&dir.join(&mask), &map, false)?;
    let mut entries = Vec::new();
    for (k, &t) in terrains.iter().enumerate() {
        let (g0, csv) = imu_run(seed, s, k, t);
        let imu = format!("{id}_{}_imu.csv", t.name());
        std::fs::write(dir.join(&imu), csv).map_err(|e| Error::io(dir.join(&imu), e))?;
        entries.push(SceneTerrain {
            name: t.name().into(),
            mask_value: k as u8,
            pixels: map.iter().filter(|&&v| v as usize == k).count(),
            g0_m3: g0,
            iso_class: iso_class(g0).to_string(),
            imu,
        });
    }
    Ok(SceneEntry {
        id,
        image,
        mask,
        size: SIZE,
        illumination: light,
        terrains: entries,
    })
}

/// Writes an RGB8 (`rgb`) or 8-bit grey image of the scene size as PNG.
fn write_png(path: &Path, px: &[u8], rgb: bool) -> Result<()> {
    let bytes = if rgb {
        encode_png(px, SIZE as u32, SIZE as u32)
    } else {
        use image::ImageEncoder;
        let mut buf = Vec::new();
        image::codecs::png::PngEncoder::new(&mut buf)
            .write_image(px, SIZE as u32, SIZE as u32, image::ExtendedColorType::L8)
            .map_err(|e| Error::invalid(path, e.to_string()))?;
        buf
    };
    std::fs::write(path, bytes).map_err(|e| Error::io(path, e))
}

/// Memory one scene holds while it is rendered and written: the peak resident set of
/// `synth --preset scenes` on two threads (15.7 MB) less that on one (12.2 MB), rounded
/// up.
const SCENE_BYTES: u64 = 4_000_000;

/// Generates `n_scenes` scenes for `seed` into the folder `out` (atomic, through
/// [`terrabench_core::output`]: refused if `out` exists unless `force`, which replaces only an
/// earlier scenes folder). Scenes are rendered in parallel, each from its own streams, as
/// many at once as the memory budget holds; a budget that cannot hold one is refused
/// before anything is written.
pub fn generate(out: &Path, seed: u64, n_scenes: usize, force: bool) -> Result<SceneManifest> {
    if n_scenes == 0 || n_scenes > 99 {
        return Err(Error::Usage(format!(
            "scenes: {n_scenes} scenes requested, expected 1 to 99"
        )));
    }
    terrabench_core::budget::check("rendering one scene", SCENE_BYTES)?;
    let at_once = terrabench_core::budget::at_once(rayon::current_num_threads(), SCENE_BYTES);
    let staging = Output::begin(out, OutputKind::Scenes, &[], force)?;
    let mut scenes = Vec::with_capacity(n_scenes);
    for batch in (0..n_scenes).collect::<Vec<_>>().chunks(at_once) {
        let written = batch
            .par_iter()
            .map(|&s| write_scene(staging.stage(), seed, s))
            .collect::<Result<Vec<_>>>()?;
        scenes.extend(written);
    }
    let manifest = SceneManifest {
        generator: OutputKind::Scenes.marker_tag().1.into(),
        terrabench_version: env!("CARGO_PKG_VERSION").into(),
        seed,
        scenes,
    };
    write_json_atomic(&staging.stage().join(MANIFEST), &manifest)?;
    staging.publish()?;
    Ok(manifest)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iso_classes_follow_the_standard_bounds() {
        assert_eq!(iso_class(16e-6), 'A');
        assert_eq!(iso_class(32e-6), 'B');
        assert_eq!(iso_class(200e-6), 'C');
        assert_eq!(iso_class(1000e-6), 'D');
        assert_eq!(iso_class(3000e-6), 'E');
        assert_eq!(iso_class(1.0), 'H');
    }

    #[test]
    fn scenes_are_deterministic_and_read_back() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a"), dir.path().join("b"));
        let ma = generate(&a, 5, 2, false).unwrap();
        let mb = generate(&b, 5, 2, false).unwrap();
        assert_eq!(ma, mb);
        for e in &ma.scenes {
            for f in [&e.image, &e.mask] {
                assert_eq!(
                    std::fs::read(a.join(f)).unwrap(),
                    std::fs::read(b.join(f)).unwrap()
                );
            }
            assert!((3..=5).contains(&e.terrains.len()));
            let total: usize = e.terrains.iter().map(|t| t.pixels).sum();
            assert_eq!(total, SIZE * SIZE);
        }
        let scenes = read_scenes(&a).unwrap();
        assert_eq!(scenes.len(), 2);
        let s = &scenes[0];
        assert_eq!(s.rgb.len(), SIZE * SIZE * 3);
        assert_eq!(s.mask.len(), SIZE * SIZE);
        assert_eq!(s.imu.len(), s.entry.terrains.len());
        assert_eq!(s.imu[0].ax.len(), (RUN_S * sensors::IMU_HZ) as usize);
        assert!(
            generate(&a, 5, 2, false).is_err(),
            "existing folder refused"
        );
        assert!(generate(&dir.path().join("c"), 5, 0, false).is_err());
    }
}
