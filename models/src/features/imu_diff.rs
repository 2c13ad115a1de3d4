//! IMU difference features of paper 004 (VAST): 10 consecutive samples of
//! `[dωx/dt, dωy/dt, dωz/dt, ax, ay, az, dax/dt, day/dt, daz/dt]` (90 values).
//!
//! Derivatives are backward differences `(x_t − x_{t−1}) · fs`; the features use the
//! **last** 10 samples of the window (so 11 samples are needed), step-major:
//! `out[s · 9 + j]` for step `s = 0..10` (oldest first) and quantity `j` in the order above.

use super::{check_channel, check_out};
use crate::error::{ModelError, Result};

/// Consecutive samples per feature vector.
pub const STEPS: usize = 10;
/// Quantities per sample.
pub const PER_STEP: usize = 9;

/// Writes the 90 features of one window into `out`; `gyro = [ωx, ωy, ωz]`,
/// `accel = [ax, ay, az]`, all of equal length ≥ 11, rate `fs` Hz.
pub fn imu_diff_into(
    gyro: [&[f32]; 3],
    accel: [&[f32]; 3],
    fs: f64,
    out: &mut [f32],
) -> Result<()> {
    check_out(out, STEPS * PER_STEP)?;
    if fs.is_nan() || fs <= 0.0 {
        return Err(ModelError::parameter("IMU differences", "fs", fs, "> 0 Hz"));
    }
    let n = gyro[0].len();
    for (c, x) in gyro.iter().chain(accel.iter()).enumerate() {
        check_channel(c, x, STEPS + 1)?;
        if x.len() != n {
            return Err(ModelError::LengthMismatch {
                what: "IMU channel length",
                expected: n,
                got: x.len(),
            });
        }
    }
    for s in 0..STEPS {
        let t = n - STEPS + s;
        let o = &mut out[s * PER_STEP..(s + 1) * PER_STEP];
        for a in 0..3 {
            o[a] = ((gyro[a][t] as f64 - gyro[a][t - 1] as f64) * fs) as f32;
            o[3 + a] = accel[a][t];
            o[6 + a] = ((accel[a][t] as f64 - accel[a][t - 1] as f64) * fs) as f32;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramps_give_constant_derivatives() {
        let ramp: Vec<f32> = (0..12).map(|t| t as f32 * 0.5).collect();
        let flat = vec![1.0f32; 12];
        let mut out = [0.0; 90];
        imu_diff_into(
            [&ramp, &flat, &flat],
            [&flat, &ramp, &flat],
            100.0,
            &mut out,
        )
        .unwrap();
        for s in 0..STEPS {
            let o = &out[s * 9..s * 9 + 9];
            assert!((o[0] - 50.0).abs() < 1e-4 && o[1] == 0.0 && o[2] == 0.0);
            assert_eq!(o[3], 1.0);
            assert_eq!(o[4], ramp[2 + s]);
            assert!((o[7] - 50.0).abs() < 1e-4);
        }
        assert!(imu_diff_into(
            [&ramp[..10], &flat, &flat],
            [&flat, &ramp, &flat],
            100.0,
            &mut out
        )
        .is_err());
    }
}
