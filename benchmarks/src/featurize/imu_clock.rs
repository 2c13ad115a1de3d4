//! [`FeatureBlock::ImuClockSequence`](terrabench_models::presets::FeatureBlock::ImuClockSequence),
//! MiniRocket's input: the raw channels of a window on one clock, the IMU's, `[T, Nc]`
//! time-major (IMU channels first, then wheel channels when the task's windows carry a
//! wheel sensor). `T = ⌊MW · fs_imu⌋`; a window with fewer IMU samples repeats its last
//! one (the declared length policy of the fixed-shape inputs). Wheel channels are
//! **linearly interpolated** at each IMU sample's timestamp between the two wheel
//! samples around it, and held at the window's first (last) wheel sample before
//! (after) them: the wheel runs slower than the IMU (15 against 50 Hz on Vulpi), so
//! this upsamples it without inventing content above its Nyquist frequency, and the IMU
//! keeps every sample (unlike `wheel-clock-sequence`, which decimates the IMU).

use anyhow::{bail, Result};
use terrabench_dataset::windows::{SensorWindow, WindowSet};
use terrabench_dataset::SensorKind;

use super::{Binding, Block};

/// The IMU (and wheel) sensors' positions, channel counts and the sequence length.
pub(super) struct ImuClock {
    imu: usize,
    wheel: Option<usize>,
    n_imu: usize,
    n_wheel: usize,
    steps: usize,
}

impl ImuClock {
    pub(super) fn bind(b: &Binding) -> Result<Self> {
        let imu = b.sensor_index(SensorKind::Imu, "imu-clock sequences")?;
        let wheel = b.sensors.iter().position(|&s| s == SensorKind::Wheel);
        let fs = b.spec(SensorKind::Imu).nominal_rate_hz;
        let steps = b.fixed_len(fs);
        if steps == 0 {
            bail!(
                "a window of {} s holds no IMU sample at {fs} Hz",
                b.window_s()
            );
        }
        Ok(ImuClock {
            imu,
            wheel,
            n_imu: b.spec(SensorKind::Imu).channels.len(),
            n_wheel: wheel.map_or(0, |_| b.spec(SensorKind::Wheel).channels.len()),
            steps,
        })
    }
}

impl Block for ImuClock {
    fn shape(&self) -> Vec<usize> {
        vec![self.steps, self.n_imu + self.n_wheel]
    }

    fn extract_into(&mut self, set: &WindowSet, i: usize, out: &mut [f32]) -> Result<()> {
        let imu = set.samples(i, self.imu);
        let wheel = self.wheel.map(|w| set.samples(i, w));
        if imu.is_empty() || wheel.as_ref().is_some_and(|w| w.is_empty()) {
            bail!("window {i} holds no IMU or no wheel sample");
        }
        let nc = self.n_imu + self.n_wheel;
        let ti = imu.t_ns();
        for k in 0..self.steps {
            let j = k.min(ti.len() - 1);
            let row = &mut out[k * nc..(k + 1) * nc];
            let (row_imu, row_wheel) = row.split_at_mut(self.n_imu);
            for (c, v) in row_imu.iter_mut().enumerate() {
                *v = imu.channel(c)[j];
            }
            if let Some(w) = &wheel {
                interpolate(w, ti[j], row_wheel);
            }
        }
        Ok(())
    }
}

/// Every channel of `w` linearly interpolated at time `t` (held at the ends) into `out`.
fn interpolate(w: &SensorWindow, t: i64, out: &mut [f32]) {
    let tw = w.t_ns();
    let p = tw.partition_point(|&x| x < t);
    let (lo, hi, frac) = if p == 0 {
        (0, 0, 0.0)
    } else if p == tw.len() {
        (p - 1, p - 1, 0.0)
    } else {
        let span = (tw[p] - tw[p - 1]) as f64;
        (p - 1, p, (t - tw[p - 1]) as f64 / span)
    };
    for (c, v) in out.iter_mut().enumerate() {
        let x = w.channel(c);
        *v = (x[lo] as f64 + frac * (x[hi] as f64 - x[lo] as f64)) as f32;
    }
}
