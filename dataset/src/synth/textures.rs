//! Macro texture camera: 64×64 RGB images of the ground (2 mm per pixel, a 12.8-cm
//! footprint) drawn procedurally per class — fractal value noise (fBm), grains, stones,
//! blades, joints — under the run's illumination, with white-balance error, exposure
//! error and sensor noise; encoded as PNG.

use super::random::{Draw, Rng};
use super::terrain::Terrain;
use crate::ros2::{CompressedImage, Header, Time};

/// Image rate (Hz).
pub const IMAGE_HZ: f64 = 1.0;
/// Image side (pixels).
pub const SIZE: usize = 64;
/// Ground sampling distance (m per pixel).
pub const PIXEL_M: f64 = 0.002;

/// Hash-based lattice value noise in [0, 1), smooth (smoothstep interpolation).
pub(crate) fn value_noise(seed: u64, x: f64, y: f64) -> f64 {
    let h = |i: i64, j: i64| {
        let mut z = seed
            ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
            ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    let (i, j) = (x.floor() as i64, y.floor() as i64);
    let (fx, fy) = (x - x.floor(), y - y.floor());
    let (sx, sy) = (fx * fx * (3.0 - 2.0 * fx), fy * fy * (3.0 - 2.0 * fy));
    let a = h(i, j) + sx * (h(i + 1, j) - h(i, j));
    let b = h(i, j + 1) + sx * (h(i + 1, j + 1) - h(i, j + 1));
    a + sy * (b - a)
}

/// Fractal Brownian motion: `octaves` of value noise, each at twice the frequency and
/// `gain` times the amplitude of the previous; result roughly in [−0.5, 0.5].
pub(crate) fn fbm(seed: u64, x: f64, y: f64, octaves: u32, gain: f64) -> f64 {
    let (mut sum, mut amp, mut f, mut norm) = (0.0, 1.0, 1.0, 0.0);
    for o in 0..octaves {
        sum += amp * (value_noise(seed.wrapping_add(o as u64 * 7919), x * f, y * f) - 0.5);
        norm += amp;
        amp *= gain;
        f *= 2.0;
    }
    sum / norm
}

/// Colour of bare soil showing through grass and snow.
const SOIL: [f64; 3] = [95.0, 72.0, 52.0];

/// `c` scaled by `f`.
fn scale(c: [f64; 3], f: f64) -> [f64; 3] {
    [c[0] * f, c[1] * f, c[2] * f]
}

/// Linear interpolation from `a` (t = 0) to `c` (t = 1).
fn mix(a: [f64; 3], c: [f64; 3], t: f64) -> [f64; 3] {
    [
        a[0] + t * (c[0] - a[0]),
        a[1] + t * (c[1] - a[1]),
        a[2] + t * (c[2] - a[2]),
    ]
}

/// A run's appearance of one class: base colour and texture parameters.
#[derive(Debug, Clone)]
pub struct Look {
    terrain: Terrain,
    base: [f64; 3],
    p: [f64; 3],
}

impl Look {
    /// Draws a run's look (colour variation: wet/dry, aged, sparse): the class colour
    /// scaled by a brightness factor of spread `spread` and 4 % per channel, then the
    /// class's texture parameters.
    pub fn for_run(rng: &mut Rng, terrain: Terrain) -> Look {
        use Draw::{Uniform as U, Zero as Z};
        let (colour, spread, draws): ([f64; 3], f64, [Draw; 3]) = match terrain {
            Terrain::Asphalt => ([70.0, 70.0, 72.0], 0.15, [U(0.05, 0.2), Z, Z]),
            Terrain::Concrete => ([135.0, 132.0, 125.0], 0.12, [U(0.0, 0.02), Z, Z]),
            Terrain::Brick => ([155.0, 68.0, 50.0], 0.12, [U(0.09, 0.21), Z, Z]),
            Terrain::Grass => ([70.0, 110.0, 45.0], 0.12, [U(0.4, 1.0), U(0.0, 0.6), Z]),
            Terrain::Gravel => ([125.0, 118.0, 105.0], 0.12, [U(6.0, 14.0), Z, Z]),
            Terrain::Sand => (
                [175.0, 152.0, 118.0],
                0.12,
                [U(10.0, 25.0), U(0.0, std::f64::consts::PI), Z],
            ),
            Terrain::Snow => ([215.0, 220.0, 228.0], 0.08, [U(0.0, 0.2), Z, Z]),
            Terrain::Soil => ([85.0, 62.0, 45.0], 0.15, [U(0.2, 0.4), Z, Z]),
        };
        let b = 1.0 + spread * rng.gauss();
        let base = [
            colour[0] * b * (1.0 + 0.04 * rng.gauss()),
            colour[1] * b * (1.0 + 0.04 * rng.gauss()),
            colour[2] * b * (1.0 + 0.04 * rng.gauss()),
        ];
        let p = Draw::sample_all(draws, rng);
        Look { terrain, base, p }
    }

    /// Linear RGB (0–255 scale) of pixel (x, y) for the image seeded `seed`.
    pub(crate) fn pixel(&self, seed: u64, x: f64, y: f64, along_m: f64) -> [f64; 3] {
        let b = self.base;
        match self.terrain {
            Terrain::Asphalt => {
                let n = fbm(seed, x / 16.0, y / 16.0, 3, 0.5);
                let grain = value_noise(seed ^ 1, x / 1.5, y / 1.5);
                let stone = if grain > 1.0 - self.p[0] { 1.6 } else { 1.0 };
                scale(b, (1.0 + 0.25 * n) * stone)
            }
            Terrain::Concrete => {
                let n = fbm(seed, x / 24.0, y / 24.0, 4, 0.55);
                let pore = value_noise(seed ^ 2, x / 1.2, y / 1.2) < self.p[0];
                scale(b, (1.0 + 0.15 * n) * if pore { 0.6 } else { 1.0 })
            }
            Terrain::Brick => self.brick(seed, x, y, along_m),
            Terrain::Grass => self.grass(seed, x, y),
            Terrain::Gravel => self.gravel(seed, x, y),
            Terrain::Sand => {
                let (c, s) = (self.p[1].cos(), self.p[1].sin());
                let ripple = (std::f64::consts::TAU * (x * c + y * s) / self.p[0]).sin();
                let grain = value_noise(seed ^ 10, x, y) - 0.5;
                scale(
                    b,
                    1.0 + 0.06 * ripple
                        + 0.25 * grain
                        + 0.08 * fbm(seed, x / 12.0, y / 12.0, 3, 0.5),
                )
            }
            Terrain::Snow => self.snow(seed, x, y),
            Terrain::Soil => {
                let n = fbm(seed, x / 10.0, y / 10.0, 5, 0.6);
                let clod = value_noise(seed ^ 13, x / 5.0, y / 5.0);
                scale(
                    b,
                    (1.0 + 0.6 * n * (1.0 + self.p[0])) * if clod > 0.85 { 1.3 } else { 1.0 },
                )
            }
        }
    }

    /// Running bond, bricks p0 long (along the track) × 0.1 m, 8-mm mortar.
    fn brick(&self, seed: u64, x: f64, y: f64, along_m: f64) -> [f64; 3] {
        let ym = y * PIXEL_M + along_m;
        let row = (x * PIXEL_M / 0.1).floor();
        let u = (ym / self.p[0] + 0.5 * row).rem_euclid(1.0) * self.p[0];
        let v = (x * PIXEL_M).rem_euclid(0.1);
        if u < 0.008 || v < 0.008 {
            scale(
                [150.0, 148.0, 140.0],
                0.8 + 0.3 * fbm(seed ^ 3, x / 3.0, y / 3.0, 2, 0.5),
            )
        } else {
            let brick = value_noise(seed ^ 4, row, (ym / self.p[0] + 0.5 * row).floor());
            scale(
                self.base,
                (0.85 + 0.3 * brick) * (1.0 + 0.2 * fbm(seed, x / 8.0, y / 8.0, 3, 0.5)),
            )
        }
    }

    /// Blades: anisotropic noise stretched along a per-image direction, soil between.
    fn grass(&self, seed: u64, x: f64, y: f64) -> [f64; 3] {
        let blade = value_noise(seed ^ 5, x / 1.2, y / 7.0) * 0.6
            + value_noise(seed ^ 6, (x + y) / 1.5, (y - x) / 6.0) * 0.4;
        let cover = blade > self.p[1] * 0.7 + 0.1;
        let g = mix([150.0, 140.0, 70.0], self.base, self.p[0]);
        if cover {
            scale(g, 0.7 + 0.6 * blade)
        } else {
            scale(SOIL, 0.5 + 0.4 * blade)
        }
    }

    /// Stones: cells of a jittered grid; each has its own colour, dark gaps.
    fn gravel(&self, seed: u64, x: f64, y: f64) -> [f64; 3] {
        let cs = self.p[0];
        let (ci, cj) = ((x / cs).floor(), (y / cs).floor());
        let mut best = (f64::MAX, 0.0, 0.0);
        for di in -1..=1 {
            for dj in -1..=1 {
                let (i, j) = (ci + di as f64, cj + dj as f64);
                let px = (i + value_noise(seed ^ 7, i, j)) * cs;
                let py = (j + value_noise(seed ^ 8, i, j)) * cs;
                let d = ((x - px).powi(2) + (y - py).powi(2)).sqrt();
                if d < best.0 {
                    best = (d, i, j);
                }
            }
        }
        let tone = value_noise(seed ^ 9, best.1, best.2);
        let stone = mix(self.base, [160.0, 140.0, 115.0], tone);
        let shade = (1.0 - (best.0 / cs).powi(2) * 0.8).max(0.2);
        scale(
            stone,
            shade * (1.0 + 0.1 * fbm(seed, x / 3.0, y / 3.0, 2, 0.5)),
        )
    }

    /// Snow: blue-grey shading, sparkles, patches of dirt.
    fn snow(&self, seed: u64, x: f64, y: f64) -> [f64; 3] {
        let n = fbm(seed, x / 20.0, y / 20.0, 4, 0.5);
        let sparkle = if value_noise(seed ^ 11, x, y) > 0.985 {
            1.15
        } else {
            1.0
        };
        let c = mix(
            self.base,
            [170.0, 185.0, 215.0],
            (0.3 - n).clamp(0.0, 1.0) * 0.8,
        );
        mix(
            scale(c, sparkle),
            SOIL,
            self.p[0] * (value_noise(seed ^ 12, x / 4.0, y / 4.0) > 0.8) as u8 as f64,
        )
    }

    /// Renders one image: `exposure` is the illumination relative to what the camera's
    /// exposure was set for, `wb` the white-balance error per channel.
    pub fn render(&self, rng: &mut Rng, along_m: f64, exposure: f64, wb: [f64; 3]) -> Vec<u8> {
        let seed = rng.next_u64();
        let mut px = Vec::with_capacity(SIZE * SIZE * 3);
        for y in 0..SIZE {
            for x in 0..SIZE {
                let c = self.pixel(seed, x as f64, y as f64, along_m);
                for ch in 0..3 {
                    let v = c[ch] * exposure * wb[ch] + rng.normal(0.0, 3.0);
                    px.push(v.round().clamp(0.0, 255.0) as u8);
                }
            }
        }
        px
    }
}

/// PNG bytes of an RGB8 image.
pub fn encode_png(rgb: &[u8], width: u32, height: u32) -> Vec<u8> {
    use image::ImageEncoder;
    let mut buf = Vec::new();
    image::codecs::png::PngEncoder::new(&mut buf)
        .write_image(rgb, width, height, image::ExtendedColorType::Rgb8)
        .expect("in-memory PNG encoding of a valid RGB8 buffer cannot fail");
    buf
}

/// Camera messages of one run. `look_at(t)` gives the look under the camera and the
/// distance travelled `t` s into the run; `exposure(t)` the illumination relative to the
/// auto-exposure's setting.
pub fn images(
    rng: &mut Rng,
    look_at: &dyn Fn(f64) -> (usize, f64),
    looks: &[Look],
    exposure: &dyn Fn(f64) -> f64,
    duration_s: f64,
    t0_ns: i64,
) -> Vec<(i64, CompressedImage)> {
    let wb = [rng.range(0.9, 1.1), 1.0, rng.range(0.9, 1.1)];
    let n = (duration_s * IMAGE_HZ).floor() as usize;
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let t = k as f64 / IMAGE_HZ;
        let (seg, along) = look_at(t);
        // Auto-exposure compensates most of the drift; 8 % residual error per frame.
        let e = exposure(t).powf(0.3) * (1.0 + 0.08 * rng.gauss());
        let rgb = looks[seg].render(rng, along, e, wb);
        let ns = t0_ns + (k as f64 * 1e9 / IMAGE_HZ) as i64;
        out.push((
            ns,
            CompressedImage {
                header: Header {
                    stamp: Time::from_ns(ns),
                    frame_id: "macro_camera".into(),
                },
                format: "png".into(),
                data: encode_png(&rgb, SIZE as u32, SIZE as u32),
            },
        ));
    }
    out
}
