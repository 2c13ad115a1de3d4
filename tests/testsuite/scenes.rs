//! Paper 002 on synthetic scenes, end to end and against independent references:
//! `synth --preset scenes` → `scenes DIR --json` gives sane, deterministic scores; the
//! L*a*b* conversion matches colour-science, our SLIC agrees with scikit-image's on the
//! same image in the same colour space, and ARI / Spearman match scikit-learn / scipy.

use std::path::Path;

use serde_json::{json, Value};
use terrabench_dataset::synth::scenes::{generate, read_scenes, Scene};
use terrabench_e2e::{path_str, python_has, run_python_json, terrabench_ok};
use terrabench_leaderboards::agreement::{adjusted_rand_index, spearman};
use terrabench_models::features::colour::lab_from_srgb;
use terrabench_models::segmentation::slic::{slic, slic_variant, SlicVariant};
use terrabench_models::segmentation::{segment, ColourImage, ColourSpace, Params};

fn scenes_json(dir: &Path) -> Value {
    let out = terrabench_ok(&["scenes", &path_str(dir), "--json"]);
    serde_json::from_str(&out).expect("scenes --json prints JSON")
}

fn without_seconds(mut v: Value) -> Value {
    for variant in v["variants"].as_array_mut().unwrap() {
        variant.as_object_mut().unwrap().remove("seconds");
    }
    v.as_object_mut().unwrap().remove("scenes_dir");
    v
}

/// `docs/results/scenes.md`'s table for `--seed 21`, as printed there: per colour space
/// (the start of its label) the ARI mean, sd and minimum, the classes per scene, and the
/// cost ρ against G_d(n0) and against the ISO class.
const DOCUMENTED: [(&str, [f64; 6]); 2] = [
    ("J'a'b'", [0.404, 0.323, 0.000, 3.1, 0.488, 0.478]),
    ("L*a*b*", [0.653, 0.136, 0.507, 16.5, 0.656, 0.685]),
];

/// The same page's IMU-only row (each terrain's own run): cost ρ against G_d(n0) and ISO.
const DOCUMENTED_IMU_ONLY: [f64; 2] = [0.678, 0.710];

/// Asserts `got` rounds to `documented`, printed with `decimals` decimals.
fn assert_as_documented(what: &str, got: f64, documented: f64, decimals: i32) {
    let half_unit = 0.5 * 10f64.powi(-decimals) + 1e-12;
    assert!(
        (got - documented).abs() <= half_unit,
        "{what}: {got} where docs/results/scenes.md says {documented}"
    );
}

/// Asserts the seed-21 report `r` gives the figures `docs/results/scenes.md` prints: 41
/// terrains in 10 scenes, each colour space's row and the IMU-only row.
fn assert_documented_figures(r: &Value) {
    assert_eq!(r["terrains"], 41, "docs/results/scenes.md: 10 (41)");
    let variants = r["variants"].as_array().unwrap();
    assert_eq!(variants.len(), DOCUMENTED.len());
    for (v, (space, figures)) in variants.iter().zip(DOCUMENTED) {
        let label = v["label"].as_str().unwrap();
        assert!(label.starts_with(space), "{label} is not {space}");
        let fields = [
            ("ari_mean", 3),
            ("ari_sd", 3),
            ("ari_min", 3),
            ("classes_mean", 1),
            ("cost_spearman_g0", 3),
            ("cost_spearman_iso", 3),
        ];
        for ((field, decimals), want) in fields.into_iter().zip(figures) {
            let got = v[field].as_f64().unwrap();
            assert_as_documented(&format!("{space} {field}"), got, want, decimals);
        }
    }
    let imu = ["imu_only_spearman_g0", "imu_only_spearman_iso"];
    for (field, want) in imu.into_iter().zip(DOCUMENTED_IMU_ONLY) {
        assert_as_documented(field, r[field].as_f64().unwrap(), want, 3);
    }
}

#[test]
fn scenes_benchmark_is_sane_and_deterministic() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    for dir in [&a, &b] {
        terrabench_ok(&[
            "synth",
            "--preset",
            "scenes",
            "--out",
            &path_str(dir),
            "--seed",
            "21",
        ]);
    }
    let (ra, rb) = (scenes_json(&a), scenes_json(&b));
    assert_eq!(
        without_seconds(ra.clone()),
        without_seconds(rb),
        "same seed, same scores"
    );
    assert_eq!(ra["scenes"], 10);
    for v in ra["variants"].as_array().unwrap() {
        let ari = v["ari_mean"].as_f64().unwrap();
        // Far above chance (ARI ≈ 0), short of perfect: textures are noisy on purpose.
        assert!(ari > 0.2 && ari < 1.0, "{}: ARI {ari}", v["label"]);
        for s in v["scenes"].as_array().unwrap() {
            assert!(s["classes"].as_u64().unwrap() >= 1);
            assert_eq!(
                s["terrain_costs"].as_array().unwrap().len() as u64,
                s["terrains"].as_u64().unwrap()
            );
        }
    }
    // The IMU alone ranks the terrains' roughness: eq. 12 grows with G_d(n0).
    let own = ra["imu_only_spearman_g0"].as_f64().unwrap();
    assert!(own > 0.5, "IMU-only cost vs G_d(n0): {own}");
    assert_documented_figures(&ra);
    let table = terrabench_ok(&["scenes", &path_str(&a)]);
    assert!(
        table.contains("J'a'b'") && table.contains("L*a*b*"),
        "{table}"
    );
}

#[test]
fn scenes_command_rejects_a_folder_that_is_not_scenes() {
    let tmp = tempfile::tempdir().unwrap();
    let out = terrabench_e2e::terrabench(&["scenes", &path_str(tmp.path())]);
    assert_ne!(out.code, Some(0));
    assert!(out.stderr.contains("scenes.json"), "{}", out.stderr);
}

/// One generated scene (seed 4) and its pipeline outputs in both colour spaces.
fn sample_scene(dir: &Path) -> Scene {
    generate(&dir.join("s"), 4, 1, false).unwrap();
    read_scenes(&dir.join("s")).unwrap().remove(0)
}

/// The SLIC job for the Python reference: J'a'b' as its two chromatic channels (eq. 1's
/// ΔE is their Euclidean distance), L*a*b* as three.
fn slic_job(img: &ColourImage, p: &Params) -> Value {
    let channels: Vec<f64> = match img.space {
        ColourSpace::Cam16Ucs => img.px.iter().flat_map(|c| [c[1], c[2]]).collect(),
        ColourSpace::Lab => img.px.iter().flat_map(|c| *c).collect(),
    };
    json!({"width": img.width, "height": img.height,
           "channels": if img.space == ColourSpace::Lab { 3 } else { 2 },
           "pixels": channels, "k": p.k, "p": p.p, "iterations": p.iterations})
}

/// Pixels on a border of `truth` (right or lower neighbour differs) that are on a border
/// of `labels` too, over all border pixels of `truth`: boundary recall, no tolerance
/// (with one pixel of tolerance any 4-pixel tiling scores above 0.9).
fn recall(labels: &[u32], truth: &[u32], w: usize) -> f64 {
    let h = truth.len() / w;
    let border = |l: &[u32], x: usize, y: usize| {
        let i = y * w + x;
        (x + 1 < w && l[i] != l[i + 1]) || (y + 1 < h && l[i] != l[i + w])
    };
    let (mut hit, mut total) = (0usize, 0usize);
    for y in 0..h {
        for x in 0..w {
            if !border(truth, x, y) {
                continue;
            }
            total += 1;
            let near = border(labels, x, y);
            hit += near as usize;
        }
    }
    hit as f64 / total.max(1) as f64
}

/// sRGB colours on a 7-step grid per channel (black, white, the gamut's edges and a few
/// inside): the L*a*b* conversion's test points.
fn rgb_grid() -> Vec<[f64; 3]> {
    let steps = [0.0, 0.03, 0.2, 0.45, 0.7, 0.95, 1.0];
    let mut rgb = Vec::new();
    for &r in &steps {
        for &g in &steps {
            for &b in &steps {
                rgb.push([r, g, b]);
            }
        }
    }
    rgb
}

/// Our L*a*b* of each of `rgb` equals colour-science's (`want`) to 1e-9 (relative above 1).
fn assert_lab_matches(rgb: &[[f64; 3]], want: &Value) {
    for (c, want) in rgb.iter().zip(want.as_array().unwrap()) {
        let got = lab_from_srgb(*c);
        for k in 0..3 {
            let w = want[k].as_f64().unwrap();
            assert!(
                (got[k] - w).abs() <= 1e-9 * w.abs().max(1.0),
                "L*a*b* {c:?}[{k}]: rust {} vs colour {w}",
                got[k]
            );
        }
    }
}

/// Our SLIC of each image against scikit-image's superpixels (`skimage`, one label list
/// per image): run as scikit-image runs it the same superpixels; by default, as good at
/// recalling the `mask`'s borders (n × n pixels) and about as many.
fn assert_slic_matches(imgs: &[ColourImage], p: &Params, mask: &[u32], n: usize, skimage: &Value) {
    let grid: Vec<u32> = (0..n * n)
        .map(|i| ((i / n / 4) * n + (i % n) / 4) as u32)
        .collect();
    for (img, theirs) in imgs.iter().zip(skimage.as_array().unwrap()) {
        let theirs: Vec<u32> = theirs
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap() as u32)
            .collect();
        let space = img.space;
        let ours = slic(img, p.k, p.p, p.iterations).unwrap().labels;
        let v = SlicVariant::SCIKIT_IMAGE;
        let as_skimage = slic_variant(img, p.k, p.p, p.iterations, v).unwrap().labels;
        // Run as scikit-image does (4S × 4S window, centre colours starting at 0) ours is
        // the same algorithm: measured ARI 0.9998 (J'a'b') and 0.985 (L*a*b*); what is
        // left differs in connectivity enforcement (skimage merges pieces below half the
        // average size, Achanta a quarter) and ties, hence 0.97.
        let same = adjusted_rand_index(&as_skimage, &theirs).unwrap();
        assert!(
            same > 0.97,
            "{space:?}: ARI(ours as skimage, skimage) = {same}"
        );
        // Achanta's initialisation (centres at their pixel's colour) converges to other
        // superpixels (ARI ≈ 0.6 against skimage's) of the same quality: both recall the
        // mask's borders alike, far above a plain 4-pixel grid (measured, seed 4: ours
        // 0.893 / skimage 0.805 / grid 0.420 in J'a'b', 0.976 / 0.968 / 0.420 in L*a*b*).
        let (ours_r, theirs_r) = (recall(&ours, mask, n), recall(&theirs, mask, n));
        eprintln!("{space:?}: ARI(ours as skimage, skimage) {same}, boundary recall ours {ours_r}, skimage {theirs_r}, 4-px grid {}", recall(&grid, mask, n));
        assert!(
            ours_r >= theirs_r - 0.02 && ours_r > recall(&grid, mask, n) + 0.3,
            "{space:?}: boundary recall {ours_r} vs skimage {theirs_r}"
        );
        let count = |l: &[u32]| l.iter().copied().max().unwrap() as f64 + 1.0;
        let ratio = count(&ours) / count(&theirs);
        assert!(
            (0.9..1.1).contains(&ratio),
            "{space:?}: superpixel counts differ: {ratio}"
        );
    }
}

/// Label pairs for ARI: the mask against each colour space's classes, then two small
/// cases (a relabelled partition, one cluster against itself).
type AriPairs = Vec<(Vec<u32>, Vec<u32>)>;

/// Value pairs for Spearman's ρ: ties on either side, and a constant side (undefined).
fn spearman_pairs() -> Vec<(Vec<f64>, Vec<f64>)> {
    vec![
        (
            vec![1.5, 1.5, 3.0, 2.0, 9.0, 0.1],
            vec![2.0, 3.0, 1.0, 4.0, 6.0, 5.0],
        ),
        (vec![1.0, 2.0, 3.0], vec![4.0, 4.0, 4.0]),
        (vec![0.3, 0.2, 0.2, 0.9, 0.1], vec![1.0, 2.0, 2.0, 8.0, 0.0]),
    ]
}

/// ARI equals scikit-learn's bit for bit, ρ scipy's to 1e-12 (undefined where scipy's is).
fn assert_agreement_matches(ari: &AriPairs, rho: &[(Vec<f64>, Vec<f64>)], r: &Value) {
    for ((a, b), want) in ari.iter().zip(r["ari"].as_array().unwrap()) {
        let got = adjusted_rand_index(a, b).unwrap();
        assert_eq!(got, want.as_f64().unwrap(), "ARI vs scikit-learn");
    }
    for ((x, y), want) in rho.iter().zip(r["spearman"].as_array().unwrap()) {
        let got = spearman(x, y).unwrap();
        match want.as_f64() {
            Some(w) => assert!(
                (got.unwrap() - w).abs() < 1e-12,
                "rho rust {got:?} vs scipy {w}"
            ),
            None => assert_eq!(got, None, "scipy: undefined"),
        }
    }
}

#[test]
fn pipeline_matches_colour_science_skimage_sklearn_and_scipy() {
    if !python_has(&["numpy", "scipy", "sklearn", "skimage", "colour"]) {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let scene = sample_scene(tmp.path());
    let n = scene.entry.size;
    let params = Params::paper002();
    let rgb = rgb_grid();
    let imgs: Vec<ColourImage> = ColourSpace::ALL
        .iter()
        .map(|&s| ColourImage::from_rgb8(&scene.rgb, n, n, s).unwrap())
        .collect();
    let mask: Vec<u32> = scene.mask.iter().map(|&v| v as u32).collect();
    let mut ari_pairs: AriPairs = imgs
        .iter()
        .map(|img| (mask.clone(), segment(img, &params).unwrap().classes))
        .collect();
    ari_pairs.push((vec![0, 0, 1, 1, 2, 2], vec![1, 1, 0, 0, 0, 3]));
    ari_pairs.push((vec![7, 7, 7], vec![7, 7, 7]));
    let rho_pairs = spearman_pairs();
    let r = run_python_json(
        "ref_scenes.py",
        &json!({
            "rgb": rgb,
            "slic": imgs.iter().map(|img| slic_job(img, &params)).collect::<Vec<_>>(),
            "ari": ari_pairs,
            "spearman": rho_pairs,
        }),
    );
    assert_lab_matches(&rgb, &r["lab"]);
    assert_slic_matches(&imgs, &params, &mask, n, &r["slic"]);
    assert_agreement_matches(&ari_pairs, &rho_pairs, &r);
}
