//! Roughness traversal cost of paper 002 (eq. 12): `f_T = exp(8 · (1/N) Σ ‖(a_x, a_y)‖₂)`
//! over the N IMU samples of a window (the planar acceleration magnitude; the factor 8
//! magnifies the narrow range of values for the planner). Accelerations in the units of
//! the paper's data (g); the caller converts m/s² if needed.

use super::check_channel;
use crate::error::{ModelError, Result};

/// `exp(8 · mean ‖(ax, ay)‖₂)` of one window; `ax` and `ay` must have equal length.
pub fn traversal_cost(ax: &[f32], ay: &[f32]) -> Result<f32> {
    check_channel(0, ax, 1)?;
    check_channel(1, ay, 1)?;
    if ax.len() != ay.len() {
        return Err(ModelError::LengthMismatch {
            what: "ay samples",
            expected: ax.len(),
            got: ay.len(),
        });
    }
    let mean = ax
        .iter()
        .zip(ay)
        .map(|(&x, &y)| (x as f64).hypot(y as f64))
        .sum::<f64>()
        / ax.len() as f64;
    Ok((8.0 * mean).exp() as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cost_of_known_window() {
        // ‖(0.3, 0.4)‖ = 0.5 and ‖(0, 0)‖ = 0: mean 0.25, cost e².
        let c = traversal_cost(&[0.3, 0.0], &[0.4, 0.0]).unwrap();
        assert!((c - 2f32.exp()).abs() < 1e-5);
        assert!(traversal_cost(&[1.0], &[1.0, 2.0]).is_err());
        assert!(traversal_cost(&[], &[]).is_err());
    }
}
