//! [`FeatureBlock::ImuDiff`](terrabench_models::presets::FeatureBlock::ImuDiff): paper
//! 004's IMU differences over the window's last 11 IMU samples ([`imu_diff_into`]).

use anyhow::Result;
use terrabench_dataset::windows::WindowSet;
use terrabench_dataset::SensorKind;
use terrabench_models::features::imu_diff::{imu_diff_into, PER_STEP, STEPS};

use super::{Binding, Block, ChannelRef};

/// Gyroscope and accelerometer channels and the IMU's rate.
pub(super) struct ImuDiff {
    gyro: [ChannelRef; 3],
    accel: [ChannelRef; 3],
    fs: f64,
}

impl ImuDiff {
    pub(super) fn bind(b: &Binding) -> Result<Self> {
        let f = |n: &str| b.find(SensorKind::Imu, n);
        Ok(ImuDiff {
            gyro: [f("wx")?, f("wy")?, f("wz")?],
            accel: [f("ax")?, f("ay")?, f("az")?],
            fs: b.spec(SensorKind::Imu).nominal_rate_hz,
        })
    }
}

impl Block for ImuDiff {
    fn shape(&self) -> Vec<usize> {
        vec![STEPS * PER_STEP]
    }

    fn extract_into(&mut self, set: &WindowSet, i: usize, out: &mut [f32]) -> Result<()> {
        let ch = |(s, c): ChannelRef| set.samples(i, s).channel(c);
        imu_diff_into(self.gyro.map(ch), self.accel.map(ch), self.fs, out)?;
        Ok(())
    }
}
