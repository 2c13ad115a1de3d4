//! SLIC superpixels (Achanta et al., "SLIC superpixels compared to state-of-the-art
//! superpixel methods", IEEE TPAMI 34(11), 2012), with paper 002's distance (eq. 4–5):
//! `D = sqrt(ΔE² + (d_s / S)² p²)`, `S = sqrt(N / K)` the grid interval for `K = N / k`
//! superpixels of `k` pixels on average, `ΔE` the colour difference of the image's space.
//!
//! Centres start on a regular grid (no move to the lowest gradient: as
//! scikit-image's `slic`), each pixel is assigned to the nearest centre among those
//! whose 2S × 2S window holds it, centres move to the mean colour and position of their
//! pixels, for a fixed number of iterations. Connectivity is then enforced as Achanta et
//! al. do: every 4-connected piece of a label is its own superpixel, and pieces smaller
//! than a quarter of the average size join the superpixel left of (or above) their
//! first pixel.

use crate::error::{ModelError, Result};

use super::ColourImage;

/// Superpixel labels of an image.
#[derive(Debug, Clone, PartialEq)]
pub struct Superpixels {
    /// Label of every pixel, `0..n`, row-major.
    pub labels: Vec<u32>,
    /// Number of superpixels.
    pub n: usize,
}

/// Colour sum and pixel count of a region (a superpixel or a cluster of them).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RegionStats {
    /// Sum of the pixels' colours.
    pub sum: [f64; 3],
    /// Pixels.
    pub count: usize,
}

impl RegionStats {
    /// Mean colour (zero for an empty region).
    pub fn mean(&self) -> [f64; 3] {
        let n = self.count.max(1) as f64;
        self.sum.map(|v| v / n)
    }

    /// Adds another region's pixels.
    pub fn merge(&mut self, other: &RegionStats) {
        for k in 0..3 {
            self.sum[k] += other.sum[k];
        }
        self.count += other.count;
    }
}

/// Colour statistics of each of the `n` labels of `labels` over `img`.
pub fn region_means(img: &ColourImage, labels: &[u32], n: usize) -> Vec<RegionStats> {
    let mut stats = vec![RegionStats::default(); n];
    for (c, &l) in img.px.iter().zip(labels) {
        stats[l as usize].merge(&RegionStats { sum: *c, count: 1 });
    }
    stats
}

#[derive(Clone, Copy)]
struct Centre {
    x: f64,
    y: f64,
    c: [f64; 3],
}

/// Where two SLIC implementations differ while computing the same distance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlicVariant {
    /// Search window ±`reach`·S around each centre.
    pub reach: f64,
    /// Start each centre at its pixel's colour (Achanta et al.) or at colour 0
    /// (scikit-image).
    pub colour_from_pixel: bool,
}

impl SlicVariant {
    /// Achanta et al.'s (and paper 002's): a 2S × 2S window, centres start at their
    /// pixel's colour.
    pub const ACHANTA: SlicVariant = SlicVariant {
        reach: 1.0,
        colour_from_pixel: true,
    };
    /// scikit-image 0.26's `slic`: a 4S × 4S window, centre colours start at 0 (so the
    /// first assignment weighs colour magnitude). For the golden test only.
    pub const SCIKIT_IMAGE: SlicVariant = SlicVariant {
        reach: 2.0,
        colour_from_pixel: false,
    };
}

/// SLIC superpixels of `img` with `k` pixels per superpixel on average, priority `p`
/// (eq. 5) and `iterations` assignment/update rounds (module docs), as Achanta et al.
pub fn slic(img: &ColourImage, k: f64, p: f64, iterations: usize) -> Result<Superpixels> {
    slic_variant(img, k, p, iterations, SlicVariant::ACHANTA)
}

/// [`slic`] as `variant` does it.
pub fn slic_variant(
    img: &ColourImage,
    k: f64,
    p: f64,
    iterations: usize,
    variant: SlicVariant,
) -> Result<Superpixels> {
    let reach = variant.reach;
    let (w, h) = (img.width, img.height);
    if w * h == 0 || img.px.len() != w * h {
        return Err(ModelError::input(format!(
            "SLIC needs a non-empty image with one pixel per position, got {w}×{h} with {} pixels",
            img.px.len()
        )));
    }
    if !(k >= 1.0 && k.is_finite()) {
        return Err(ModelError::parameter("SLIC", "k", k, "a finite number ≥ 1"));
    }
    if reach.is_nan() || reach <= 0.0 {
        return Err(ModelError::parameter("SLIC", "reach", reach, "> 0"));
    }
    if let Some(i) = img.px.iter().position(|c| c.iter().any(|v| !v.is_finite())) {
        return Err(ModelError::NonFinite {
            what: "image pixels",
            row: i / w,
            col: i % w,
        });
    }
    let step = k.sqrt();
    let (nx, ny) = (
        ((w as f64 / step).round() as usize).max(1),
        ((h as f64 / step).round() as usize).max(1),
    );
    let (sx, sy) = (w as f64 / nx as f64, h as f64 / ny as f64);
    let mut centres: Vec<Centre> = (0..ny * nx)
        .map(|i| {
            let (x, y) = (
                (i % nx) as f64 * sx + sx / 2.0,
                (i / nx) as f64 * sy + sy / 2.0,
            );
            let c = if variant.colour_from_pixel {
                img.px[(y as usize).min(h - 1) * w + (x as usize).min(w - 1)]
            } else {
                [0.0; 3]
            };
            Centre { x, y, c }
        })
        .collect();
    // S of eq. 5 for the K centres actually placed; the search window is ±reach·S.
    let s = ((w * h) as f64 / centres.len() as f64).sqrt();
    let weight = (p / s).powi(2);
    let win = reach * s;
    let mut labels: Vec<u32> = (0..w * h)
        .map(|i| {
            let (gx, gy) = (
                ((i % w) as f64 / sx) as usize,
                ((i / w) as f64 / sy) as usize,
            );
            (gy.min(ny - 1) * nx + gx.min(nx - 1)) as u32
        })
        .collect();
    let mut dist = vec![f64::INFINITY; w * h];
    for _ in 0..iterations {
        assign(img, &centres, weight, win, &mut labels, &mut dist);
        update_centres(img, &labels, &mut centres);
    }
    let (labels, n) = enforce_connectivity(&labels, w, h, (w * h) / centres.len() / 4);
    Ok(Superpixels { labels, n })
}

/// Assigns every pixel within ±`win` of a centre to the nearest one by eq. 5's
/// `D² = ΔE² + d_s² · weight` (`weight` = (p/S)²).
fn assign(
    img: &ColourImage,
    centres: &[Centre],
    weight: f64,
    win: f64,
    labels: &mut [u32],
    dist: &mut [f64],
) {
    let (w, h) = (img.width, img.height);
    dist.iter_mut().for_each(|d| *d = f64::INFINITY);
    for (ci, ctr) in centres.iter().enumerate() {
        let x0 = (ctr.x - win).floor().max(0.0) as usize;
        let x1 = ((ctr.x + win).ceil() as usize).min(w);
        let y0 = (ctr.y - win).floor().max(0.0) as usize;
        let y1 = ((ctr.y + win).ceil() as usize).min(h);
        for y in y0..y1 {
            for x in x0..x1 {
                let i = y * w + x;
                let ds2 = (x as f64 - ctr.x).powi(2) + (y as f64 - ctr.y).powi(2);
                let d = img.space.delta_e2(img.px[i], ctr.c) + ds2 * weight;
                if d < dist[i] {
                    dist[i] = d;
                    labels[i] = ci as u32;
                }
            }
        }
    }
}

/// Moves every centre to the mean colour and position of its pixels (a centre that lost
/// all its pixels stays where it is).
fn update_centres(img: &ColourImage, labels: &[u32], centres: &mut [Centre]) {
    let mut acc = vec![([0.0f64; 5], 0usize); centres.len()];
    for (i, &l) in labels.iter().enumerate() {
        let (a, n) = &mut acc[l as usize];
        let c = img.px[i];
        a[0] += (i % img.width) as f64;
        a[1] += (i / img.width) as f64;
        for k in 0..3 {
            a[2 + k] += c[k];
        }
        *n += 1;
    }
    for (ctr, (a, n)) in centres.iter_mut().zip(acc) {
        if n > 0 {
            let f = 1.0 / n as f64;
            *ctr = Centre {
                x: a[0] * f,
                y: a[1] * f,
                c: [a[2] * f, a[3] * f, a[4] * f],
            };
        }
    }
}

/// Relabels 4-connected pieces `0..n` in raster order of their first pixel; a piece of
/// fewer than `min_size` pixels joins the label left of (else above) its first pixel,
/// when there is one.
pub fn enforce_connectivity(
    labels: &[u32],
    w: usize,
    h: usize,
    min_size: usize,
) -> (Vec<u32>, usize) {
    const NONE: u32 = u32::MAX;
    let mut out = vec![NONE; w * h];
    let mut n = 0u32;
    let mut piece = Vec::new();
    for start in 0..w * h {
        if out[start] != NONE {
            continue;
        }
        let adjacent = if start % w > 0 {
            Some(out[start - 1])
        } else if start >= w {
            Some(out[start - w])
        } else {
            None
        };
        piece.clear();
        piece.push(start);
        out[start] = n;
        let mut head = 0;
        while head < piece.len() {
            let i = piece[head];
            head += 1;
            let (x, y) = (i % w, i / w);
            let mut visit = |j: usize| {
                if out[j] == NONE && labels[j] == labels[start] {
                    out[j] = n;
                    piece.push(j);
                }
            };
            if x > 0 {
                visit(i - 1);
            }
            if x + 1 < w {
                visit(i + 1);
            }
            if y > 0 {
                visit(i - w);
            }
            if y + 1 < h {
                visit(i + w);
            }
        }
        match adjacent {
            Some(a) if piece.len() < min_size => piece.iter().for_each(|&i| out[i] = a),
            _ => n += 1,
        }
    }
    (out, n as usize)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::segmentation::ColourSpace;

    fn two_halves(w: usize, h: usize) -> ColourImage {
        let rgb: Vec<u8> = (0..w * h)
            .flat_map(|i| {
                if i % w < w / 2 {
                    [200, 30, 30]
                } else {
                    [30, 30, 200]
                }
            })
            .collect();
        ColourImage::from_rgb8(&rgb, w, h, ColourSpace::Lab).unwrap()
    }

    #[test]
    fn superpixels_follow_a_colour_edge_and_are_connected() {
        let (w, h) = (24, 20);
        let img = two_halves(w, h);
        let sp = slic(&img, 16.0, 10.0, 10).unwrap();
        // About N / k superpixels, none straddling the edge.
        assert!((20..=40).contains(&sp.n), "{}", sp.n);
        for i in 0..w * h {
            if i % w + 1 < w && (i % w + 1 == w / 2) {
                assert_ne!(sp.labels[i], sp.labels[i + 1], "edge at pixel {i}");
            }
        }
        let (again, n) = enforce_connectivity(&sp.labels, w, h, 0);
        assert_eq!((again, n), (sp.labels.clone(), sp.n), "already connected");
        assert!(slic(&img, 0.5, 10.0, 10).is_err());
    }

    #[test]
    fn small_pieces_join_their_left_neighbour() {
        // A one-pixel island of label 1 inside label 0.
        let labels = [0, 0, 0, 0, 1, 0, 0, 0, 0];
        assert_eq!(enforce_connectivity(&labels, 3, 3, 2), (vec![0; 9], 1));
        assert_eq!(enforce_connectivity(&labels, 3, 3, 1).1, 2);
    }
}
