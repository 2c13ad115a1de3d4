//! Terrain classes and their ground: road-roughness height profiles after ISO 8608
//! (power-law displacement PSD, synthesized as a sum of sinusoids with random phases) plus
//! each class's structure (brick joints, slab joints, stones, furrows, ripples, tufts),
//! and the ground's compliance and rolling resistance. Every parameter is listed with its
//! source in `docs/synthetic.md`.

use serde::{Deserialize, Serialize};

use super::random::Rng;

/// A terrain class of the synthetic datasets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Terrain {
    /// Asphalt road.
    Asphalt,
    /// Brick (clay paver) pavement.
    Brick,
    /// Concrete slabs.
    Concrete,
    /// Lawn grass.
    Grass,
    /// Loose gravel.
    Gravel,
    /// Dry sand.
    Sand,
    /// Packed snow.
    Snow,
    /// Ploughed soil (furrows).
    Soil,
}

impl Terrain {
    /// All classes, in label order.
    pub const ALL: [Terrain; 8] = [
        Terrain::Asphalt,
        Terrain::Brick,
        Terrain::Concrete,
        Terrain::Grass,
        Terrain::Gravel,
        Terrain::Sand,
        Terrain::Snow,
        Terrain::Soil,
    ];

    /// Label name (lower case), as written in `labels.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Terrain::Asphalt => "asphalt",
            Terrain::Brick => "brick",
            Terrain::Concrete => "concrete",
            Terrain::Grass => "grass",
            Terrain::Gravel => "gravel",
            Terrain::Sand => "sand",
            Terrain::Snow => "snow",
            Terrain::Soil => "soil",
        }
    }

    /// The ground model of the class (see `docs/synthetic.md`, table "ground").
    pub fn ground(self) -> Ground {
        // ISO 8608 class bounds of G_d(n0) in 1e-6 m³: A < 32, B 32–128, C 128–512,
        // D 512–2048, E 2048–8192.
        let g = |lo: f64, hi: f64| (lo * 1e-6, hi * 1e-6);
        match self {
            Terrain::Asphalt => Ground {
                g0: g(2.0, 16.0),
                structure: Structure::None,
                k_ground: f64::INFINITY,
                c_ground: 0.0,
                contact_m: 0.03,
                rolling: (0.010, 0.018),
                slip: 0.01,
            },
            Terrain::Concrete => Ground {
                g0: g(6.0, 32.0),
                structure: Structure::Slabs {
                    length_m: (2.5, 4.5),
                    gap_m: 0.012,
                    depth_m: 0.006,
                    step_m: 0.002,
                },
                k_ground: f64::INFINITY,
                c_ground: 0.0,
                contact_m: 0.03,
                rolling: (0.015, 0.024),
                slip: 0.01,
            },
            Terrain::Brick => Ground {
                g0: g(32.0, 110.0),
                structure: Structure::Bricks {
                    length_m: (0.09, 0.21),
                    gap_m: 0.008,
                    depth_m: (0.002, 0.006),
                    offset_m: 0.0015,
                },
                k_ground: f64::INFINITY,
                c_ground: 0.0,
                contact_m: 0.03,
                rolling: (0.018, 0.030),
                slip: 0.015,
            },
            Terrain::Grass => Ground {
                g0: g(100.0, 400.0),
                structure: Structure::Bumps {
                    per_m: (2.0, 6.0),
                    height_m: 0.005,
                    length_m: (0.05, 0.15),
                },
                k_ground: 6.0e4,
                c_ground: 150.0,
                contact_m: 0.07,
                rolling: (0.045, 0.07),
                slip: 0.05,
            },
            Terrain::Gravel => Ground {
                g0: g(512.0, 2048.0),
                structure: Structure::Bumps {
                    per_m: (10.0, 25.0),
                    height_m: 0.006,
                    length_m: (0.02, 0.05),
                },
                k_ground: 2.0e5,
                c_ground: 60.0,
                contact_m: 0.035,
                rolling: (0.035, 0.06),
                slip: 0.04,
            },
            Terrain::Sand => Ground {
                g0: g(64.0, 256.0),
                structure: Structure::Ripples {
                    period_m: (0.08, 0.15),
                    amplitude_m: (0.001, 0.004),
                },
                k_ground: 2.5e4,
                c_ground: 400.0,
                contact_m: 0.10,
                rolling: (0.12, 0.18),
                slip: 0.10,
            },
            Terrain::Snow => Ground {
                g0: g(32.0, 128.0),
                structure: Structure::Bumps {
                    per_m: (0.5, 2.0),
                    height_m: 0.01,
                    length_m: (0.1, 0.3),
                },
                k_ground: 2.0e4,
                c_ground: 350.0,
                contact_m: 0.10,
                rolling: (0.08, 0.12),
                slip: 0.09,
            },
            Terrain::Soil => Ground {
                g0: g(600.0, 2000.0),
                structure: Structure::Furrows {
                    period_m: (0.3, 0.8),
                    amplitude_m: (0.012, 0.03),
                },
                k_ground: 8.0e4,
                c_ground: 150.0,
                contact_m: 0.06,
                rolling: (0.07, 0.11),
                slip: 0.06,
            },
        }
    }
}

/// Class-specific structure added on top of the ISO 8608 random profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Structure {
    /// None (asphalt).
    None,
    /// Concrete slabs: expansion joints every `length_m` (uniform range), each a gap of
    /// `gap_m` and `depth_m`, and a random step of ±`step_m` between slabs.
    Slabs {
        /// Slab length range (m).
        length_m: (f64, f64),
        /// Joint width (m).
        gap_m: f64,
        /// Joint depth (m).
        depth_m: f64,
        /// Standard deviation of the slab-to-slab height step (m).
        step_m: f64,
    },
    /// Brick pavers: a joint every brick length (per run in the range, i.e. bricks laid
    /// across or along the track), joint depth per run in range, each brick offset by a
    /// random ±`offset_m` (uneven laying). Left and right tracks are offset by half a brick.
    Bricks {
        /// Brick length along the track (m).
        length_m: (f64, f64),
        /// Joint width (m).
        gap_m: f64,
        /// Joint depth range (m).
        depth_m: (f64, f64),
        /// Standard deviation of a brick's height offset (m).
        offset_m: f64,
    },
    /// Random raised-cosine bumps (stones, tufts, clods): Poisson, `per_m` per metre of
    /// track (range per run), height exponential with mean `height_m`.
    Bumps {
        /// Rate per metre (range per run).
        per_m: (f64, f64),
        /// Mean height (m).
        height_m: f64,
        /// Length range (m).
        length_m: (f64, f64),
    },
    /// Periodic ridges of ploughed soil crossed at an angle: period along the track and
    /// amplitude drawn per run.
    Furrows {
        /// Period range (m).
        period_m: (f64, f64),
        /// Peak-to-trough amplitude range (m).
        amplitude_m: (f64, f64),
    },
    /// Wind ripples on sand.
    Ripples {
        /// Period range (m).
        period_m: (f64, f64),
        /// Amplitude range (m).
        amplitude_m: (f64, f64),
    },
}

/// Ground parameters of a class.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ground {
    /// Range of the ISO 8608 PSD level G_d(n0) (m³), log-uniform per run.
    pub g0: (f64, f64),
    /// Structure on top of the random profile.
    pub structure: Structure,
    /// Ground stiffness per wheel in series with the tyre (N/m); infinite = rigid.
    pub k_ground: f64,
    /// Ground damping per wheel in parallel with the tyre's (N·s/m).
    pub c_ground: f64,
    /// Contact-patch length (m): the tyre envelops shorter wavelengths (moving average).
    pub contact_m: f64,
    /// Rolling-resistance coefficient range, uniform per run.
    pub rolling: (f64, f64),
    /// Mean longitudinal slip ratio.
    pub slip: f64,
}

/// ISO 8608 reference spatial frequency n0 (cycles/m).
pub const N0: f64 = 0.1;
/// ISO 8608 waviness exponent w.
pub const WAVINESS: f64 = 2.0;
/// Profile sampling step (m).
pub const DX: f64 = 0.005;
/// Spatial frequency band synthesized (cycles/m): wavelengths 20 m down to 1.7 cm.
pub const N_BAND: (f64, f64) = (0.05, 60.0);
/// Number of sinusoids (log-spaced bands).
pub const N_SINES: usize = 160;

/// Height profiles of the left and right wheel tracks of one run on a grid of step
/// [`DX`] from `origin_m`, plus the terrain index at each grid point.
#[derive(Debug, Clone)]
pub struct Profile {
    /// Distance of grid point 0 (m).
    pub origin_m: f64,
    /// Left track heights (m).
    pub left: Vec<f64>,
    /// Right track heights (m).
    pub right: Vec<f64>,
    /// Segment index at each grid point.
    pub segment: Vec<u8>,
}

impl Profile {
    fn index(&self, s: f64) -> (usize, f64) {
        let x = ((s - self.origin_m) / DX).max(0.0);
        let i = (x as usize).min(self.left.len() - 2);
        (i, (x - i as f64).min(1.0))
    }

    /// Left and right heights at distance `s` (linear interpolation).
    pub fn at(&self, s: f64) -> (f64, f64) {
        let (i, f) = self.index(s);
        (
            self.left[i] + f * (self.left[i + 1] - self.left[i]),
            self.right[i] + f * (self.right[i + 1] - self.right[i]),
        )
    }

    /// Segment index at distance `s`.
    pub fn segment_at(&self, s: f64) -> usize {
        let (i, _) = self.index(s);
        self.segment[i] as usize
    }
}

/// Per-run ground of one segment: its class, the distance where it begins, and the
/// parameters drawn for this run.
#[derive(Debug, Clone)]
pub struct SegmentGround {
    /// Terrain class.
    pub terrain: Terrain,
    /// Start distance (m).
    pub start_m: f64,
    /// Drawn PSD level G_d(n0) (m³).
    pub g0: f64,
    /// Drawn rolling-resistance coefficient.
    pub rolling: f64,
}

/// Synthesizes the two track profiles over `[from_m, to_m]` for the given segments
/// (ordered by `start_m`, the first starting at or before `from_m`).
///
/// ISO 8608: G_d(n) = G_d(n0) (n/n0)^−w. The band [`N_BAND`] is cut into [`N_SINES`]
/// log-spaced sub-bands; sub-band i contributes a sinusoid of amplitude
/// A_i = √(2 G_d(n_i) Δn_i) at a frequency jittered inside it, with a random phase
/// (Shinozuka & Jan 1972). Left and right tracks share a component with weight
/// ρ(n) = exp(−n·B) (coherent long waves, independent short ones; B = track width) and
/// add independent ones with weight √(1−ρ²). The unit-level profile is scaled by
/// √G_d(n0) of the segment under each point (cross-faded over 0.5 m), the structure is
/// added, and the result is averaged over the contact-patch length.
pub fn synthesize(
    rng: &mut Rng,
    segments: &[SegmentGround],
    from_m: f64,
    to_m: f64,
    track_m: f64,
) -> Profile {
    let n = ((to_m - from_m) / DX).ceil() as usize + 2;
    let ratio = (N_BAND.1 / N_BAND.0).powf(1.0 / N_SINES as f64);
    // Phasors per track: amplitude·e^{iφ}, rotated by e^{i 2π n DX} per sample.
    let mut comps = Vec::with_capacity(N_SINES);
    for i in 0..N_SINES {
        let lo = N_BAND.0 * ratio.powi(i as i32);
        let hi = lo * ratio;
        let nf = lo * (hi / lo).powf(rng.uniform());
        let g = (nf / N0).powf(-WAVINESS); // unit G_d(n0) = 1
        let a = (2.0 * g * (hi - lo)).sqrt();
        let rho = (-nf * track_m).exp();
        let w = (1.0 - rho * rho).sqrt();
        let (pc, pl, pr) = (
            rng.range(0.0, std::f64::consts::TAU),
            rng.range(0.0, std::f64::consts::TAU),
            rng.range(0.0, std::f64::consts::TAU),
        );
        let phase0 = std::f64::consts::TAU * nf * from_m;
        let cl = (
            a * (rho * pc.cos() + w * pl.cos()),
            a * (rho * pc.sin() + w * pl.sin()),
        );
        let cr = (
            a * (rho * pc.cos() + w * pr.cos()),
            a * (rho * pc.sin() + w * pr.sin()),
        );
        let rot = |c: (f64, f64), ang: f64| {
            (
                c.0 * ang.cos() - c.1 * ang.sin(),
                c.0 * ang.sin() + c.1 * ang.cos(),
            )
        };
        let step = std::f64::consts::TAU * nf * DX;
        comps.push((rot(cl, phase0), rot(cr, phase0), (step.cos(), step.sin())));
    }
    let mut left = vec![0.0; n];
    let mut right = vec![0.0; n];
    for (mut cl, mut cr, (c, s)) in comps {
        for k in 0..n {
            left[k] += cl.0;
            right[k] += cr.0;
            cl = (cl.0 * c - cl.1 * s, cl.0 * s + cl.1 * c);
            cr = (cr.0 * c - cr.1 * s, cr.0 * s + cr.1 * c);
        }
    }
    // Segment of each point, and the √G0 scale cross-faded over 0.5 m around boundaries.
    let seg_of = |x: f64| segments.iter().rposition(|g| g.start_m <= x).unwrap_or(0);
    let fade = 0.5;
    let mut segment = vec![0u8; n];
    for k in 0..n {
        let x = from_m + k as f64 * DX;
        let j = seg_of(x);
        segment[k] = j as u8;
        let mut scale = segments[j].g0.sqrt();
        if j > 0 && x - segments[j].start_m < fade {
            let t = (x - segments[j].start_m) / fade;
            scale = (1.0 - t) * segments[j - 1].g0.sqrt() + t * scale;
        }
        left[k] *= scale;
        right[k] *= scale;
    }
    // Structure and contact-patch smoothing, segment by segment.
    for (j, g) in segments.iter().enumerate() {
        let lo = ((g.start_m - from_m) / DX).max(0.0) as usize;
        let hi = segments.get(j + 1).map_or(n, |h| {
            (((h.start_m - from_m) / DX).max(0.0) as usize).min(n)
        });
        if lo >= hi {
            continue;
        }
        let ground = g.terrain.ground();
        let x0 = from_m + lo as f64 * DX;
        add_structure(
            rng,
            &ground.structure,
            &mut left[lo..hi],
            &mut right[lo..hi],
            x0,
        );
        let w = ((ground.contact_m / DX).round() as usize).max(1);
        smooth(&mut left[lo..hi], w);
        smooth(&mut right[lo..hi], w);
    }
    Profile {
        origin_m: from_m,
        left,
        right,
        segment,
    }
}

/// Centred moving average of width `w` samples (tyre envelopment of the contact patch).
fn smooth(x: &mut [f64], w: usize) {
    if w <= 1 || x.len() < w {
        return;
    }
    let mut prefix = Vec::with_capacity(x.len() + 1);
    prefix.push(0.0);
    for v in x.iter() {
        prefix.push(prefix.last().unwrap() + v);
    }
    let h = w / 2;
    for (k, v) in x.iter_mut().enumerate() {
        let a = k.saturating_sub(h);
        let b = (k + w - h).min(prefix.len() - 1);
        *v = (prefix[b] - prefix[a]) / (b - a) as f64;
    }
}

fn raised_cosine(x: &mut [f64], centre: usize, half: usize, height: f64) {
    let lo = centre.saturating_sub(half);
    let hi = (centre + half).min(x.len());
    for (k, v) in x.iter_mut().enumerate().take(hi).skip(lo) {
        let u = (k as f64 - centre as f64) / half as f64;
        *v += height * 0.5 * (1.0 + (std::f64::consts::PI * u).cos());
    }
}

fn add_structure(rng: &mut Rng, st: &Structure, left: &mut [f64], right: &mut [f64], x0: f64) {
    let n = left.len();
    match *st {
        Structure::None => {}
        Structure::Slabs {
            length_m,
            gap_m,
            depth_m,
            step_m,
        } => {
            // Slab joints run across the road: both tracks see the same joints.
            let mut pos = rng.range(0.0, length_m.1);
            let mut level = 0.0;
            let mut k0 = 0;
            while k0 < n {
                let k1 = ((pos / DX) as usize).min(n);
                for k in k0..k1 {
                    left[k] += level;
                    right[k] += level;
                }
                let g1 = (k1 + (gap_m / DX) as usize).min(n);
                for k in k1..g1 {
                    left[k] -= depth_m;
                    right[k] -= depth_m;
                }
                level = rng.normal(0.0, step_m);
                k0 = g1;
                pos += rng.range(length_m.0, length_m.1);
            }
        }
        Structure::Bricks {
            length_m,
            gap_m,
            depth_m,
            offset_m,
        } => {
            let len = rng.range(length_m.0, length_m.1);
            let depth = rng.range(depth_m.0, depth_m.1);
            for (track, shift) in [(&mut *left, 0.0), (&mut *right, 0.5)] {
                let mut pos = (shift + rng.range(0.0, 0.1)) * len;
                let mut k0 = 0;
                while k0 < n {
                    let k1 = ((pos / DX) as usize).min(n);
                    let level = rng.normal(0.0, offset_m);
                    for v in &mut track[k0..k1] {
                        *v += level;
                    }
                    let g1 = (k1 + (gap_m / DX).round() as usize).min(n);
                    for v in &mut track[k1..g1] {
                        *v -= depth;
                    }
                    k0 = g1;
                    pos += len * rng.range(0.97, 1.03);
                }
            }
        }
        Structure::Bumps {
            per_m,
            height_m,
            length_m,
        } => {
            let rate = rng.range(per_m.0, per_m.1);
            for track in [&mut *left, &mut *right] {
                let mut pos = 0.0;
                loop {
                    pos += -(1.0 - rng.uniform()).ln() / rate;
                    let c = (pos / DX) as usize;
                    if c >= n {
                        break;
                    }
                    let h = -height_m * (1.0 - rng.uniform()).ln();
                    let half = ((rng.range(length_m.0, length_m.1) / 2.0 / DX) as usize).max(1);
                    raised_cosine(track, c, half, h);
                }
            }
        }
        Structure::Furrows {
            period_m,
            amplitude_m,
        }
        | Structure::Ripples {
            period_m,
            amplitude_m,
        } => {
            let p = rng.range(period_m.0, period_m.1);
            let a = rng.range(amplitude_m.0, amplitude_m.1);
            // Crossing at an angle: the right track sees the ridges shifted.
            let shift = rng.range(0.0, 1.0);
            for (k, (l, r)) in left.iter_mut().zip(right.iter_mut()).enumerate() {
                let x = x0 + k as f64 * DX;
                let jitter = 1.0 + 0.1 * (0.37 * x).sin();
                *l += 0.5 * a * (std::f64::consts::TAU * x / p * jitter).cos();
                *r += 0.5 * a * (std::f64::consts::TAU * (x / p * jitter + shift)).cos();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iso_profile_has_the_requested_roughness() {
        // RMS of the unit-level sum of sinusoids over a band equals √∫G dn.
        let mut rng = Rng::stream(1, &[2]);
        let g0 = 64e-6;
        let seg = [SegmentGround {
            terrain: Terrain::Asphalt,
            start_m: 0.0,
            g0,
            rolling: 0.01,
        }];
        let p = synthesize(&mut rng, &seg, 0.0, 400.0, 0.55);
        let mean = p.left.iter().sum::<f64>() / p.left.len() as f64;
        let rms =
            (p.left.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / p.left.len() as f64).sqrt();
        // ∫ G0 (n/n0)^-2 dn over the band = G0 n0² (1/n_lo − 1/n_hi).
        let expected = (g0 * N0 * N0 * (1.0 / N_BAND.0 - 1.0 / N_BAND.1)).sqrt();
        assert!(
            (rms / expected - 1.0).abs() < 0.5,
            "rms {rms} vs {expected}"
        );
    }
}
