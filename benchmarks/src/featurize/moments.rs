//! [`FeatureBlock::Moments`](terrabench_models::presets::FeatureBlock::Moments): paper
//! 001's four moments (mean, standard deviation, skewness, kurtosis) of every channel of
//! every sensor the windows carry, at native rate ([`moments_into`]).

use anyhow::{bail, Result};
use terrabench_dataset::windows::WindowSet;
use terrabench_models::features::moments::{moments_into, MOMENTS_PER_CHANNEL};

use super::{Binding, Block, ChannelRef};

/// Most channels one window may have (a fixed stack buffer keeps extraction allocation-free).
const MAX_CHANNELS: usize = 64;

/// Every channel of every sensor, in the window set's order.
pub(super) struct Moments {
    channels: Vec<ChannelRef>,
}

impl Moments {
    pub(super) fn bind(b: &Binding) -> Result<Self> {
        let mut channels = Vec::new();
        for (s, &k) in b.sensors.iter().enumerate() {
            channels.extend((0..b.spec(k).channels.len()).map(|c| (s, c)));
        }
        if channels.len() > MAX_CHANNELS {
            bail!(
                "{}: {} channels, moments support at most {MAX_CHANNELS}",
                b.ds.name,
                channels.len()
            );
        }
        if channels.is_empty() {
            let names: Vec<&str> = b.sensors.iter().map(|s| s.name()).collect();
            bail!(
                "moments need sample channels; the windows' sensors ({}) have none",
                names.join(", ")
            );
        }
        Ok(Moments { channels })
    }
}

impl Block for Moments {
    fn shape(&self) -> Vec<usize> {
        vec![MOMENTS_PER_CHANNEL * self.channels.len()]
    }

    fn extract_into(&mut self, set: &WindowSet, i: usize, out: &mut [f32]) -> Result<()> {
        let mut slices: [&[f32]; MAX_CHANNELS] = [&[]; MAX_CHANNELS];
        for (slot, &(s, c)) in slices.iter_mut().zip(&self.channels) {
            *slot = set.samples(i, s).channel(c);
        }
        moments_into(&slices[..self.channels.len()], out)?;
        Ok(())
    }
}
