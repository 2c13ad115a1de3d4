//! The robot: driving profile (speed, gentle turns, slope) and the 3-DOF body model of
//! DuPont et al. (paper 003, eq. 1–2) — bounce z, pitch θ, roll φ of a rigid body on four
//! spring–damper wheels — excited by the terrain under each wheel, integrated with
//! semi-implicit (symplectic) Euler at [`SIM_HZ`].

use super::random::Rng;
use super::terrain::{Profile, SegmentGround};

/// Internal simulation rate (Hz).
pub const SIM_HZ: f64 = 1000.0;
/// Gravity (m/s²).
pub const G: f64 = 9.81;

/// Vehicle parameters (a 4-wheel skid-steer robot of the Husky / ATRV-Jr size).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vehicle {
    /// Mass incl. wheels and payload (kg).
    pub m: f64,
    /// Roll inertia I_x (kg·m²).
    pub ix: f64,
    /// Pitch inertia I_y (kg·m²).
    pub iy: f64,
    /// Track width L1 (m).
    pub track: f64,
    /// Wheelbase L2 (m).
    pub wheelbase: f64,
    /// Tyre stiffness per wheel k (N/m).
    pub k: f64,
    /// Tyre damping per wheel c (N·s/m).
    pub c: f64,
    /// Wheel radius (m).
    pub wheel_radius: f64,
    /// Wheel torque per ampere of motor current, gearbox and efficiency included (N·m/A).
    pub torque_per_amp: f64,
    /// No-load current per side (A).
    pub idle_current: f64,
}

impl Vehicle {
    /// The nominal robot; a run scales mass (payload) and tyre stiffness (pressure).
    pub fn nominal() -> Vehicle {
        Vehicle {
            m: 50.0,
            ix: 1.6,
            iy: 2.0,
            track: 0.55,
            wheelbase: 0.50,
            k: 2.5e4,
            c: 300.0,
            wheel_radius: 0.165,
            torque_per_amp: 2.0,
            idle_current: 0.4,
        }
    }

    /// A run's robot: payload 0–15 kg (inertias scaled with mass), tyre stiffness ±15 %.
    pub fn for_run(rng: &mut Rng) -> Vehicle {
        let mut v = Vehicle::nominal();
        let scale = (v.m + rng.range(0.0, 15.0)) / v.m;
        v.m *= scale;
        v.ix *= scale;
        v.iy *= scale;
        v.k *= rng.range(0.85, 1.15);
        v
    }
}

/// The simulated run at [`SIM_HZ`]: kinematics and body states, one entry per step.
#[derive(Debug, Clone, Default)]
pub struct Motion {
    /// Forward speed v (m/s).
    pub v: Vec<f64>,
    /// Forward acceleration v̇ (m/s²).
    pub accel: Vec<f64>,
    /// Distance travelled s (m).
    pub s: Vec<f64>,
    /// Yaw rate ψ̇ (rad/s, positive = left turn).
    pub yaw_rate: Vec<f64>,
    /// Road grade γ (rad, positive = uphill).
    pub grade: Vec<f64>,
    /// Bounce acceleration z̈ (m/s²).
    pub z_acc: Vec<f64>,
    /// Pitch θ (rad, positive = nose up).
    pub pitch: Vec<f64>,
    /// Pitch rate θ̇ (rad/s).
    pub pitch_rate: Vec<f64>,
    /// Roll φ (rad, positive = left side up).
    pub roll: Vec<f64>,
    /// Roll rate φ̇ (rad/s).
    pub roll_rate: Vec<f64>,
    /// Power dissipated in the wheel dampers Σ c_i (ẋ_i − ż_i)² (W): roughness-induced
    /// rolling resistance F = P / v (Sandberg 1990).
    pub damper_power: Vec<f64>,
}

impl Motion {
    /// Number of steps.
    pub fn len(&self) -> usize {
        self.v.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.v.is_empty()
    }
}

/// Smooth random driving profile over `steps`: target speeds uniform in [0.3, 1.5] m/s
/// held 4–12 s, approached by a first-order lag (τ = 2 s) with |v̇| ≤ 0.25 m/s²; gentle
/// turns (|ψ̇| ≤ 0.3 rad/s, 2–6 s, ramped) with probability 0.3 per hold; grade a sum of
/// three long sinusoids of 0.1–0.6° each.
pub fn drive(rng: &mut Rng, steps: usize) -> Motion {
    let dt = 1.0 / SIM_HZ;
    let mut m = Motion::default();
    let mut v = rng.range(0.3, 1.5);
    let mut target = v;
    let mut hold = 0.0;
    let (mut turn_rate, mut turn_left, mut turn_len) = (0.0, 0.0, 1.0);
    let grade_terms: Vec<(f64, f64, f64)> = (0..3)
        .map(|_| {
            (
                rng.range(0.1, 0.6f64).to_radians(),
                rng.range(1.0 / 120.0, 1.0 / 30.0),
                rng.range(0.0, std::f64::consts::TAU),
            )
        })
        .collect();
    let mut s = 0.0;
    for k in 0..steps {
        let t = k as f64 * dt;
        if hold <= 0.0 {
            target = rng.range(0.3, 1.5);
            hold = rng.range(4.0, 12.0);
            if turn_left <= 0.0 && rng.chance(0.3) {
                turn_rate = rng.range(0.1, 0.3) * if rng.chance(0.5) { 1.0 } else { -1.0 };
                turn_len = rng.range(2.0, 6.0);
                turn_left = turn_len;
            }
        }
        hold -= dt;
        let a = ((target - v) / 2.0).clamp(-0.25, 0.25);
        v += a * dt;
        s += v * dt;
        let yaw = if turn_left > 0.0 {
            turn_left -= dt;
            let u = 1.0 - turn_left / turn_len;
            turn_rate * (std::f64::consts::PI * u).sin()
        } else {
            0.0
        };
        let grade: f64 = grade_terms
            .iter()
            .map(|(amp, f, p)| amp * (std::f64::consts::TAU * f * t + p).sin())
            .sum();
        m.v.push(v);
        m.accel.push(a);
        m.s.push(s);
        m.yaw_rate.push(yaw);
        m.grade.push(grade);
    }
    m
}

/// Integrates the body model over the run. Wheels: 1 front-left, 2 front-right,
/// 3 rear-right, 4 rear-left, at longitudinal offsets p = ±L2/2 and lateral q = ±L1/2;
/// front wheels see the profile at s + L2/2, rear wheels at s − L2/2 (the wheelbase
/// delay L2/v). Each wheel's force F_i = c_i(ẋ_i − ż_i) + k_i(x_i − z_i) with
/// z_i = z + p_i θ + q_i φ; m z̈ = ΣF_i, I_y θ̈ = Σp_i F_i, I_x φ̈ = Σq_i F_i. With equal
/// k_i, c_i this is exactly paper 003's G(s). On soft ground the tyre (k, c) is in series
/// with the ground spring k_g and in parallel with the ground damper c_g:
/// k_i = (1/k + 1/k_g)⁻¹, c_i = c + c_g.
pub fn integrate(
    veh: &Vehicle,
    profile: &Profile,
    segments: &[SegmentGround],
    motion: &mut Motion,
) {
    let dt = 1.0 / SIM_HZ;
    let (hb, ht) = (veh.wheelbase / 2.0, veh.track / 2.0);
    let p = [hb, hb, -hb, -hb];
    let q = [ht, -ht, -ht, ht];
    let kc: Vec<(f64, f64)> = segments
        .iter()
        .map(|g| {
            let gr = g.terrain.ground();
            let k = if gr.k_ground.is_finite() {
                1.0 / (1.0 / veh.k + 1.0 / gr.k_ground)
            } else {
                veh.k
            };
            (k, veh.c + gr.c_ground)
        })
        .collect();
    let heights = |s: f64| {
        let (fl, fr) = profile.at(s + hb);
        let (rl, rr) = profile.at(s - hb);
        [fl, fr, rr, rl]
    };
    // Start at static equilibrium on the initial wheel heights.
    let x0 = heights(0.0);
    let mut z = x0.iter().sum::<f64>() / 4.0;
    let mut th = (x0[0] + x0[1] - x0[2] - x0[3]) / (4.0 * hb);
    let mut ph = (x0[0] + x0[3] - x0[1] - x0[2]) / (4.0 * ht);
    let (mut zd, mut thd, mut phd) = (0.0, 0.0, 0.0);
    let mut prev = x0;
    let n = motion.len();
    motion.z_acc.reserve(n);
    for step in 0..n {
        let s = motion.s[step];
        let x = heights(s);
        let front = kc[profile.segment_at(s + hb)];
        let rear = kc[profile.segment_at(s - hb)];
        let (mut fz, mut mth, mut mph, mut power) = (0.0, 0.0, 0.0, 0.0);
        for i in 0..4 {
            let (k, c) = if i < 2 { front } else { rear };
            let xd = (x[i] - prev[i]) / dt;
            let zi = z + p[i] * th + q[i] * ph;
            let zid = zd + p[i] * thd + q[i] * phd;
            let f = c * (xd - zid) + k * (x[i] - zi);
            power += c * (xd - zid).powi(2);
            fz += f;
            mth += p[i] * f;
            mph += q[i] * f;
        }
        prev = x;
        let (zdd, thdd, phdd) = (fz / veh.m, mth / veh.iy, mph / veh.ix);
        zd += zdd * dt;
        thd += thdd * dt;
        phd += phdd * dt;
        z += zd * dt;
        th += thd * dt;
        ph += phd * dt;
        motion.z_acc.push(zdd);
        motion.pitch.push(th);
        motion.pitch_rate.push(thd);
        motion.roll.push(ph);
        motion.roll_rate.push(phd);
        motion.damper_power.push(power);
    }
}
