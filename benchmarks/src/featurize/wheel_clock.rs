//! [`FeatureBlock::WheelClockSequence`](terrabench_models::presets::FeatureBlock::WheelClockSequence):
//! IMU and wheel channels on the wheel clock, `[T, Nc]`, IMU channels first, `T =
//! ⌊MW · fs_wheel⌋` (a window with fewer wheel samples repeats its last one). Policy:
//! **decimation** — wheel sample `k` takes the first IMU sample at or after its time (the
//! last one when none is), like MATLAB's `downsample`. No anti-aliasing filter, on
//! purpose: vibration above the wheel rate's Nyquist frequency aliases into the sequence
//! instead of being averaged away, and that energy is what separates the terrains (a box
//! mean over each wheel period scored 79.6 % against 81.3 % on the Vulpi partition task,
//! docs/results/neural-design.md).

use anyhow::{bail, Result};
use terrabench_dataset::windows::WindowSet;
use terrabench_dataset::SensorKind;

use super::{Binding, Block};

/// The IMU and wheel sensors' positions, channel counts and the sequence length.
pub(super) struct WheelClock {
    imu: usize,
    wheel: usize,
    n_imu: usize,
    n_wheel: usize,
    steps: usize,
}

impl WheelClock {
    pub(super) fn bind(b: &Binding) -> Result<Self> {
        let pos = |k| b.sensor_index(k, "wheel-clock sequences");
        let (imu, wheel) = (pos(SensorKind::Imu)?, pos(SensorKind::Wheel)?);
        let fs = b.spec(SensorKind::Wheel).nominal_rate_hz;
        let steps = b.fixed_len(fs);
        if steps < 2 {
            bail!(
                "a window of {} s holds under two wheel samples at {fs} Hz",
                b.window_s()
            );
        }
        Ok(WheelClock {
            imu,
            wheel,
            n_imu: b.spec(SensorKind::Imu).channels.len(),
            n_wheel: b.spec(SensorKind::Wheel).channels.len(),
            steps,
        })
    }
}

impl Block for WheelClock {
    fn shape(&self) -> Vec<usize> {
        vec![self.steps, self.n_imu + self.n_wheel]
    }

    fn extract_into(&mut self, set: &WindowSet, i: usize, out: &mut [f32]) -> Result<()> {
        let (imu, wheel) = (set.samples(i, self.imu), set.samples(i, self.wheel));
        if imu.is_empty() || wheel.is_empty() {
            bail!("window {i} holds no IMU or no wheel sample");
        }
        let nc = self.n_imu + self.n_wheel;
        let (ti, tw) = (imu.t_ns(), wheel.t_ns());
        for k in 0..self.steps {
            let kw = k.min(tw.len() - 1);
            let t = tw[kw];
            let j = ti.partition_point(|&x| x < t).min(ti.len() - 1);
            let row = &mut out[k * nc..(k + 1) * nc];
            let (row_imu, row_wheel) = row.split_at_mut(self.n_imu);
            for (c, v) in row_imu.iter_mut().enumerate() {
                *v = imu.channel(c)[j];
            }
            for (c, v) in row_wheel.iter_mut().enumerate() {
                *v = wheel.channel(c)[kw];
            }
        }
        Ok(())
    }
}
