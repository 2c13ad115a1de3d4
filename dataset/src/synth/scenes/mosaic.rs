//! Scene mosaics: irregular terrain regions (Voronoi cells of jittered sites, the
//! coordinates domain-warped by fractal noise so that borders meander), each region
//! filled with its terrain's macro texture ([`Look`], the camera model of
//! `docs/synthetic.md` §6), all under one illumination per scene: a global gain, a
//! colour temperature (red/blue balance) and either a soft cast shadow, lit by bluish
//! skylight, or a linear brightness gradient.

use serde::{Deserialize, Serialize};

use super::super::random::Rng;
use super::super::textures::{fbm, Look};

/// Smallest share of the pixels a terrain's regions must cover; plans below it are
/// redrawn (a terrain that barely shows cannot be clustered or driven over).
pub const MIN_SHARE: f64 = 0.04;
/// Colour-temperature swing: red × (1 + 0.12 t), blue × (1 − 0.12 t), t ∈ [−1, 1].
const TEMPERATURE_SWING: f64 = 0.12;
/// Sensor noise per channel (8-bit counts), as the macro camera's.
const NOISE: f64 = 3.0;

/// Spatial variation of the light over a scene.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Shading {
    /// A soft-edged elliptical cast shadow: brightness × (1 − depth) inside, bluish
    /// (lit by skylight only), a smooth edge `edge_px` wide.
    Shadow {
        /// Centre, column (px).
        cx: f64,
        /// Centre, row (px).
        cy: f64,
        /// Semi-axes (px).
        rx: f64,
        /// Semi-axes (px).
        ry: f64,
        /// Brightness lost in the shadow (0–1).
        depth: f64,
        /// Width of the soft edge (px).
        edge_px: f64,
    },
    /// Brightness × (1 + amount · u), u from −1 to 1 across the scene along `angle_rad`.
    Gradient {
        /// Direction of increasing light (rad).
        angle_rad: f64,
        /// Relative change at either side.
        amount: f64,
    },
}

/// One scene's light.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Illumination {
    /// Global gain (exposure error and light level together).
    pub gain: f64,
    /// Colour temperature t ∈ [−1, 1]: positive is warm (red up, blue down).
    pub temperature: f64,
    /// Shadow or gradient.
    pub shading: Shading,
}

impl Illumination {
    /// Draws a scene's light: gain 0.65–1.25, temperature uniform in [−1, 1], a shadow or
    /// a gradient with equal chance (shadow depth 0.35–0.6, gradient ±0.15–0.35).
    pub fn draw(rng: &mut Rng, size: usize) -> Illumination {
        let s = size as f64;
        let gain = rng.range(0.65, 1.25);
        let temperature = rng.range(-1.0, 1.0);
        let shading = if rng.chance(0.5) {
            Shading::Shadow {
                cx: rng.range(0.0, s),
                cy: rng.range(0.0, s),
                rx: rng.range(0.2, 0.45) * s,
                ry: rng.range(0.2, 0.45) * s,
                depth: rng.range(0.35, 0.6),
                edge_px: rng.range(3.0, 12.0),
            }
        } else {
            Shading::Gradient {
                angle_rad: rng.range(0.0, std::f64::consts::TAU),
                amount: rng.range(0.15, 0.35),
            }
        };
        Illumination {
            gain,
            temperature,
            shading,
        }
    }

    /// Per-channel factor at pixel (x, y) of a `size`-pixel square scene.
    fn factor(&self, x: f64, y: f64, size: usize) -> [f64; 3] {
        let t = TEMPERATURE_SWING * self.temperature;
        let wb = [1.0 + t, 1.0, 1.0 - t];
        let (light, blue) = match self.shading {
            Shading::Shadow {
                cx,
                cy,
                rx,
                ry,
                depth,
                edge_px,
            } => {
                // Signed distance (px, approximately) outside the ellipse's border.
                let r = (((x - cx) / rx).powi(2) + ((y - cy) / ry).powi(2)).sqrt();
                let out = (r - 1.0) * rx.min(ry);
                let inside = 1.0 - smoothstep(-edge_px / 2.0, edge_px / 2.0, out);
                (1.0 - depth * inside, inside)
            }
            Shading::Gradient { angle_rad, amount } => {
                let h = size as f64 / 2.0;
                let u = ((x - h) * angle_rad.cos() + (y - h) * angle_rad.sin()) / h;
                (1.0 + amount * u.clamp(-1.0, 1.0), 0.0)
            }
        };
        // Skylight in the shadow: red × 0.92, blue × 1.12 at full shadow.
        let sky = [1.0 - 0.08 * blue, 1.0, 1.0 + 0.12 * blue];
        [0, 1, 2].map(|c| self.gain * wb[c] * light * sky[c])
    }
}

fn smoothstep(a: f64, b: f64, x: f64) -> f64 {
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Region map of a `size`×`size` scene with `n` terrains: each pixel's terrain index
/// (0..n), from the nearest of 2n jittered sites (two per terrain) in coordinates
/// displaced by up to ±12 % of the side by fractal noise. Redrawn (from the same stream)
/// until every terrain covers at least [`MIN_SHARE`] of the scene, at most 50 times.
pub fn regions(rng: &mut Rng, size: usize, n: usize) -> Vec<u8> {
    let s = size as f64;
    let mut best: (f64, Vec<u8>) = (-1.0, Vec::new());
    for _ in 0..50 {
        let sites: Vec<(f64, f64, u8)> = (0..2 * n)
            .map(|j| (rng.range(0.0, s), rng.range(0.0, s), (j % n) as u8))
            .collect();
        let (wx, wy) = (rng.next_u64(), rng.next_u64());
        let mut map = Vec::with_capacity(size * size);
        for y in 0..size {
            for x in 0..size {
                let (fx, fy) = (x as f64 / (s / 3.0), y as f64 / (s / 3.0));
                let px = x as f64 + 0.25 * s * fbm(wx, fx, fy, 3, 0.5);
                let py = y as f64 + 0.25 * s * fbm(wy, fx, fy, 3, 0.5);
                let nearest = sites
                    .iter()
                    .map(|&(sx, sy, t)| ((px - sx).powi(2) + (py - sy).powi(2), t))
                    .min_by(|a, b| a.0.total_cmp(&b.0))
                    .map_or(0, |(_, t)| t);
                map.push(nearest);
            }
        }
        let mut counts = vec![0usize; n];
        map.iter().for_each(|&t| counts[t as usize] += 1);
        let share = counts.iter().copied().min().unwrap_or(0) as f64 / map.len() as f64;
        if share >= MIN_SHARE {
            return map;
        }
        if share > best.0 {
            best = (share, map);
        }
    }
    best.1
}

/// Renders the scene: pixel (x, y) takes the texture of its region's look (one texture
/// seed per terrain, so a terrain's regions are one continuous surface), times the
/// illumination factor, plus sensor noise; interleaved RGB8.
pub fn render(
    rng: &mut Rng,
    map: &[u8],
    size: usize,
    looks: &[Look],
    light: &Illumination,
) -> Vec<u8> {
    let seeds: Vec<u64> = looks.iter().map(|_| rng.next_u64()).collect();
    let mut rgb = Vec::with_capacity(map.len() * 3);
    for (i, &t) in map.iter().enumerate() {
        let (x, y) = ((i % size) as f64, (i / size) as f64);
        let c = looks[t as usize].pixel(seeds[t as usize], x, y, 0.0);
        let f = light.factor(x, y, size);
        for ch in 0..3 {
            let v = c[ch] * f[ch] + rng.normal(0.0, NOISE);
            rgb.push(v.round().clamp(0.0, 255.0) as u8);
        }
    }
    rgb
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::terrain::Terrain;

    #[test]
    fn regions_cover_every_terrain_and_are_deterministic() {
        let a = regions(&mut Rng::stream(3, &[1]), 96, 4);
        let b = regions(&mut Rng::stream(3, &[1]), 96, 4);
        assert_eq!(a, b);
        assert_eq!(a.len(), 96 * 96);
        for t in 0..4u8 {
            let share = a.iter().filter(|&&v| v == t).count() as f64 / a.len() as f64;
            assert!(share >= MIN_SHARE, "terrain {t}: {share}");
        }
    }

    #[test]
    fn shadow_darkens_and_blues_its_inside() {
        let light = Illumination {
            gain: 1.0,
            temperature: 0.0,
            shading: Shading::Shadow {
                cx: 50.0,
                cy: 50.0,
                rx: 20.0,
                ry: 20.0,
                depth: 0.5,
                edge_px: 4.0,
            },
        };
        let inside = light.factor(50.0, 50.0, 100);
        let outside = light.factor(5.0, 5.0, 100);
        assert_eq!(outside, [1.0, 1.0, 1.0]);
        assert!((inside[1] - 0.5).abs() < 1e-9);
        assert!(inside[2] > inside[1] && inside[0] < inside[1]);
        let looks = [Look::for_run(&mut Rng::stream(1, &[2]), Terrain::Grass)];
        let img = render(&mut Rng::stream(1, &[3]), &[0; 16], 4, &looks, &light);
        assert_eq!(img.len(), 48);
    }
}
