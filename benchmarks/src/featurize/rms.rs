//! [`FeatureBlock::RmsLogRatios`](terrabench_models::presets::FeatureBlock::RmsLogRatios):
//! paper 000's three log RMS ratios ([`log_ratios`]) of roll rate, pitch rate, lateral and
//! longitudinal acceleration and the mean wheel speed.

use anyhow::Result;
use terrabench_dataset::windows::WindowSet;
use terrabench_dataset::SensorKind;
use terrabench_models::features::rms::{log_ratios, LogRatioInput, RMS_LOG_RATIOS};

use super::{Binding, Block, ChannelRef};

/// wx, wy, ax, ay, left and right wheel speed.
pub(super) struct LogRatios {
    channels: [ChannelRef; 6],
    speed: Vec<f32>,
}

impl LogRatios {
    pub(super) fn bind(b: &Binding) -> Result<Self> {
        let (imu, wheel) = (SensorKind::Imu, SensorKind::Wheel);
        // Wheel speeds: Vulpi's CSV columns, or the ROS 2 JointState names of the
        // synthetic bags (only log ratios are used: the unit cancels out of the
        // clustering, an affine change of the feature).
        let channels = [
            b.find(imu, "wx")?,
            b.find(imu, "wy")?,
            b.find(imu, "ax")?,
            b.find(imu, "ay")?,
            b.find_any(wheel, &["velL", "left_wheel.velocity"])?,
            b.find_any(wheel, &["velR", "right_wheel.velocity"])?,
        ];
        Ok(LogRatios {
            channels,
            speed: Vec::new(),
        })
    }
}

impl Block for LogRatios {
    fn shape(&self) -> Vec<usize> {
        vec![RMS_LOG_RATIOS]
    }

    fn extract_into(&mut self, set: &WindowSet, i: usize, out: &mut [f32]) -> Result<()> {
        let [wx, wy, ax, ay, vl, vr] = self.channels.map(|(s, c)| set.samples(i, s).channel(c));
        self.speed.clear();
        self.speed
            .extend(vl.iter().zip(vr).map(|(a, b)| 0.5 * (a + b)));
        let input = LogRatioInput {
            roll_rate: wx,
            pitch_rate: wy,
            ax,
            ay,
            speed: &self.speed,
        };
        out.copy_from_slice(&log_ratios(&input)?);
        Ok(())
    }
}
