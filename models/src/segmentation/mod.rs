//! # Colour clustering of terrain images (paper 002, Sec. III-A)
//!
//! Paper 002 clusters a top-down image of the ground into terrain classes by colour:
//! the image in a perceptually uniform colour space → SLIC superpixels ([`slic`], eq.
//! 4–5) → DBSCAN over the superpixel adjacency graph with the colour threshold `E_DB`
//! ([`dbscan`]) → clusters renumbered into unique classes when their mean colours are
//! within the looser `E_I`, wherever they are ([`renumber`], eq. 8–11 with `E_I`). Each
//! class then gets the traversal cost of eq. 12 from the IMU run over its terrain
//! ([`cost`]).
//!
//! Two colour spaces, as the paper's Fig. 2 compares: CAM16-UCS `J'a'b'` with the
//! chromatic `ΔE` of eq. 1 (J' ignored, against illumination changes), and CIE L*a*b*
//! (D65) with the CIE76 `ΔE` (all three components).
//!
//! ```
//! use terrabench_models::segmentation::{segment, ColourImage, ColourSpace, Params};
//! let rgb: Vec<u8> = (0..32 * 32).flat_map(|i| if i % 32 < 16 { [200, 40, 40] } else { [40, 160, 40] }).collect();
//! let img = ColourImage::from_rgb8(&rgb, 32, 32, ColourSpace::Cam16Ucs).unwrap();
//! let seg = segment(&img, &Params::paper002()).unwrap();
//! assert_eq!(seg.n_classes, 2);
//! ```

pub mod cost;
pub mod dbscan;
pub mod renumber;
pub mod slic;

use serde::Serialize;

use crate::error::{ModelError, Result};
use crate::features::colour::{chromatic_delta_e, cie76_delta_e, lab_from_srgb, Cam16Ucs};

/// The colour space a pipeline works in, with its colour difference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ColourSpace {
    /// CAM16-UCS `J'a'b'`; `ΔE = sqrt(Δa'² + Δb'²)` (paper 002, eq. 1).
    Cam16Ucs,
    /// CIE L*a*b* (D65); `ΔE*ab` CIE76, Euclidean over L*, a*, b*.
    Lab,
}

impl ColourSpace {
    /// Both spaces, J'a'b' first (the paper's choice).
    pub const ALL: [ColourSpace; 2] = [ColourSpace::Cam16Ucs, ColourSpace::Lab];

    /// Name in reports: `J'a'b'` or `L*a*b*`.
    pub fn label(self) -> &'static str {
        match self {
            ColourSpace::Cam16Ucs => "J'a'b' (CAM16-UCS, chromatic ΔE)",
            ColourSpace::Lab => "L*a*b* (CIE76 ΔE)",
        }
    }

    /// The colour difference of this space.
    pub fn delta_e(self, p: [f64; 3], q: [f64; 3]) -> f64 {
        match self {
            ColourSpace::Cam16Ucs => chromatic_delta_e(p, q),
            ColourSpace::Lab => cie76_delta_e(p, q),
        }
    }

    /// The squared colour difference (SLIC's inner loop).
    pub fn delta_e2(self, p: [f64; 3], q: [f64; 3]) -> f64 {
        let d = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
        match self {
            ColourSpace::Cam16Ucs => d[1] * d[1] + d[2] * d[2],
            ColourSpace::Lab => d[0] * d[0] + d[1] * d[1] + d[2] * d[2],
        }
    }
}

/// An image converted to a colour space: row-major pixels.
#[derive(Debug, Clone)]
pub struct ColourImage {
    /// Width (pixels).
    pub width: usize,
    /// Height (pixels).
    pub height: usize,
    /// Colour of every pixel (`J'a'b'` or `L*a*b*`, 0–100 scale).
    pub px: Vec<[f64; 3]>,
    /// The space.
    pub space: ColourSpace,
}

impl ColourImage {
    /// Converts interleaved 8-bit sRGB (`width × height × 3` bytes).
    pub fn from_rgb8(rgb: &[u8], width: usize, height: usize, space: ColourSpace) -> Result<Self> {
        if width == 0 || height == 0 || rgb.len() != width * height * 3 {
            return Err(ModelError::input(format!(
                "image of {width}×{height} pixels needs {} RGB bytes, got {}",
                width * height * 3,
                rgb.len()
            )));
        }
        let cam = Cam16Ucs::srgb_default();
        let px = rgb
            .chunks_exact(3)
            .map(|p| {
                let c = [p[0], p[1], p[2]].map(|v| v as f64 / 255.0);
                match space {
                    ColourSpace::Cam16Ucs => cam.from_srgb(c),
                    ColourSpace::Lab => lab_from_srgb(c),
                }
            })
            .collect();
        Ok(ColourImage {
            width,
            height,
            px,
            space,
        })
    }
}

/// The parameters of paper 002's Table I (and SLIC's iteration count).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Params {
    /// Average pixels per superpixel `k` (Table I: 10 to 25).
    pub k: f64,
    /// Colour-versus-distance priority `p` of eq. 5 (Table I: < 35).
    pub p: f64,
    /// DBSCAN colour threshold `E_DB` (Table I: < 4).
    pub e_db: f64,
    /// Unique-renumbering colour threshold `E_I` (Table I: < 8).
    pub e_i: f64,
    /// DBSCAN's MinPts, the superpixel itself included (not in the paper).
    pub min_pts: usize,
    /// SLIC iterations.
    pub iterations: usize,
}

impl Params {
    /// The values used for the paper-002 benchmark, chosen from the paper before any
    /// score was seen (docs/results/scenes.md): k = 16 (inside 10–25, a 4-pixel
    /// grid interval), p = 10 (inside < 35; Achanta et al.'s own compactness for
    /// CIELAB), E_DB = 4 and E_I = 8 (Table I's bounds, used as the strict `ΔE <`
    /// tests), MinPts = 4 (Ester et al. 1996's value for 2-D data), 10 SLIC iterations
    /// (Achanta et al.: "10 iterations suffice for most images").
    pub fn paper002() -> Params {
        Params {
            k: 16.0,
            p: 10.0,
            e_db: 4.0,
            e_i: 8.0,
            min_pts: 4,
            iterations: 10,
        }
    }

    fn check(&self) -> Result<()> {
        let finite = |v: f64, lo: f64, closed: bool| v.is_finite() && (v > lo || closed && v == lo);
        let checks = [
            (
                "k",
                self.k,
                finite(self.k, 1.0, true),
                "a finite number ≥ 1",
            ),
            (
                "p",
                self.p,
                finite(self.p, 0.0, true),
                "a finite number ≥ 0",
            ),
            (
                "e_db",
                self.e_db,
                finite(self.e_db, 0.0, false),
                "a finite number > 0",
            ),
            (
                "e_i",
                self.e_i,
                finite(self.e_i, 0.0, false),
                "a finite number > 0",
            ),
            ("min_pts", self.min_pts as f64, self.min_pts >= 1, "≥ 1"),
            (
                "iterations",
                self.iterations as f64,
                self.iterations >= 1,
                "≥ 1",
            ),
        ];
        match checks.into_iter().find(|c| !c.2) {
            Some((name, value, _, allowed)) => {
                Err(ModelError::parameter("segmentation", name, value, allowed))
            }
            None => Ok(()),
        }
    }
}

/// The pipeline's result for one image.
#[derive(Debug, Clone)]
pub struct Segmentation {
    /// Superpixel of every pixel.
    pub superpixels: Vec<u32>,
    /// Number of superpixels.
    pub n_superpixels: usize,
    /// DBSCAN cluster of every superpixel (noise superpixels are clusters of their own).
    pub clusters: Vec<u32>,
    /// Number of DBSCAN clusters.
    pub n_clusters: usize,
    /// Unique class of every pixel after renumbering.
    pub classes: Vec<u32>,
    /// Number of classes.
    pub n_classes: usize,
}

/// Runs the whole clustering pipeline of the module docs on `img`.
pub fn segment(img: &ColourImage, params: &Params) -> Result<Segmentation> {
    params.check()?;
    let sp = slic::slic(img, params.k, params.p, params.iterations)?;
    let stats = slic::region_means(img, &sp.labels, sp.n);
    let graph = dbscan::adjacency(&sp.labels, img.width, img.height, sp.n);
    let means: Vec<[f64; 3]> = stats.iter().map(|s| s.mean()).collect();
    let (clusters, n_clusters) =
        dbscan::dbscan(&means, &graph, params.e_db, params.min_pts, img.space);
    let mut cluster_stats = vec![slic::RegionStats::default(); n_clusters];
    for (s, &c) in stats.iter().zip(&clusters) {
        cluster_stats[c as usize].merge(s);
    }
    let (class_of, n_classes) = renumber::renumber(&cluster_stats, params.e_i, img.space);
    let classes = sp
        .labels
        .iter()
        .map(|&l| class_of[clusters[l as usize] as usize])
        .collect();
    Ok(Segmentation {
        superpixels: sp.labels,
        n_superpixels: sp.n,
        clusters,
        n_clusters,
        classes,
        n_classes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_input_is_an_error() {
        assert!(ColourImage::from_rgb8(&[0; 5], 1, 2, ColourSpace::Lab).is_err());
        assert!(ColourImage::from_rgb8(&[], 0, 0, ColourSpace::Lab).is_err());
        let img = ColourImage::from_rgb8(&[10; 48], 4, 4, ColourSpace::Lab).unwrap();
        let mut p = Params::paper002();
        p.e_db = f64::NAN;
        assert!(segment(&img, &p).is_err());
        p = Params::paper002();
        p.k = 0.0;
        assert!(segment(&img, &p).is_err());
    }

    #[test]
    fn lightness_splits_lab_but_not_jab() {
        // Left half 20 % darker than the right (a light shadow on one surface): eq. 1's
        // chromatic ΔE' = 3.06 < E_DB keeps one class, CIE76 ΔE = 15.8 splits it
        // (values from colour-science 0.4.7).
        let (w, h) = (32, 16);
        let rgb: Vec<u8> = (0..w * h)
            .flat_map(|i| {
                if i % w < w / 2 {
                    [96, 144, 64]
                } else {
                    [120, 180, 80]
                }
            })
            .collect();
        let p = Params::paper002();
        let jab = ColourImage::from_rgb8(&rgb, w, h, ColourSpace::Cam16Ucs).unwrap();
        let lab = ColourImage::from_rgb8(&rgb, w, h, ColourSpace::Lab).unwrap();
        let dj = ColourSpace::Cam16Ucs.delta_e(jab.px[0], jab.px[w - 1]);
        assert!((dj - 3.061).abs() < 0.01, "{dj}");
        let sj = segment(&jab, &p).unwrap();
        assert_eq!(sj.n_classes, 1);
        assert_eq!(sj.classes.len(), w * h);
        let sl = segment(&lab, &p).unwrap();
        assert_eq!(sl.n_classes, 2);
        assert_ne!(sl.classes[0], sl.classes[w - 1]);
    }
}
