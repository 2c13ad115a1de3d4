//! Per-class traversal cost (paper 002, Sec. III-B, eq. 12–13): the robot drives over a
//! class's terrain, and the class's cost is `f_T = exp(8 · (1/N) Σ ‖(a_x, a_y)‖₂)` of that
//! run's IMU samples ([`crate::features::roughness::traversal_cost`], accelerations in g).
//!
//! Which run a class gets: the run over the terrain that covers most of the class's
//! pixels (where the robot, driving "over the largest cluster per class", would mostly
//! be). The cost a *terrain* learns is then the cost of the class that covers most of
//! its pixels: a terrain merged into another terrain's class inherits that terrain's
//! cost, so the costs measure the clustering and the IMU roughness together.

use crate::error::{ModelError, Result};
use crate::features::roughness::traversal_cost;

/// Standard gravity (m/s²), to express accelerations in g as eq. 12 expects.
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// Eq. 12 of one IMU run given in m/s².
pub fn run_cost(ax_ms2: &[f64], ay_ms2: &[f64]) -> Result<f64> {
    let g = |v: &[f64]| -> Vec<f32> { v.iter().map(|&a| (a / STANDARD_GRAVITY) as f32).collect() };
    Ok(traversal_cost(&g(ax_ms2), &g(ay_ms2))? as f64)
}

/// Costs of one segmented image.
#[derive(Debug, Clone, PartialEq)]
pub struct CostMap {
    /// Terrain driven over for each class (the majority terrain of its pixels).
    pub class_terrain: Vec<usize>,
    /// Cost of each class.
    pub class_cost: Vec<f64>,
    /// Class covering most of each terrain.
    pub terrain_class: Vec<usize>,
    /// Cost each terrain learns (its majority class's cost).
    pub terrain_cost: Vec<f64>,
}

/// Index of the largest value; ties go to the lower index.
fn argmax(values: impl Iterator<Item = usize>) -> usize {
    values
        .enumerate()
        .fold(
            (0, 0),
            |best, (i, v)| if v > best.1 { (i, v) } else { best },
        )
        .0
}

/// Assigns costs (module docs) to the `n_classes` classes of a pixel class map, given
/// the terrain of every pixel (`mask`, values `0..run_costs.len()`) and the eq.-12 cost
/// of each terrain's run.
pub fn assign_costs(
    classes: &[u32],
    n_classes: usize,
    mask: &[u8],
    run_costs: &[f64],
) -> Result<CostMap> {
    if classes.len() != mask.len() {
        return Err(ModelError::LengthMismatch {
            what: "terrain mask pixels",
            expected: classes.len(),
            got: mask.len(),
        });
    }
    let n_t = run_costs.len();
    let mut counts = vec![0usize; n_classes * n_t];
    for (&c, &t) in classes.iter().zip(mask) {
        if c as usize >= n_classes || t as usize >= n_t {
            return Err(ModelError::input(format!(
                "class {c} or terrain {t} out of range ({n_classes} classes, {n_t} terrains)"
            )));
        }
        counts[c as usize * n_t + t as usize] += 1;
    }
    let class_terrain: Vec<usize> = (0..n_classes)
        .map(|c| argmax((0..n_t).map(|t| counts[c * n_t + t])))
        .collect();
    let class_cost: Vec<f64> = class_terrain.iter().map(|&t| run_costs[t]).collect();
    let terrain_class: Vec<usize> = (0..n_t)
        .map(|t| argmax((0..n_classes).map(|c| counts[c * n_t + t])))
        .collect();
    let terrain_cost = terrain_class.iter().map(|&c| class_cost[c]).collect();
    Ok(CostMap {
        class_terrain,
        class_cost,
        terrain_class,
        terrain_cost,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merged_terrains_inherit_the_majority_cost() {
        // Terrains 0 and 1 in one class (terrain 0 the larger), terrain 2 alone.
        let mask = [0, 0, 0, 1, 1, 2, 2];
        let classes = [0, 0, 0, 0, 0, 1, 1];
        let m = assign_costs(&classes, 2, &mask, &[1.5, 3.0, 9.0]).unwrap();
        assert_eq!(m.class_terrain, vec![0, 2]);
        assert_eq!(m.class_cost, vec![1.5, 9.0]);
        assert_eq!(m.terrain_class, vec![0, 0, 1]);
        assert_eq!(m.terrain_cost, vec![1.5, 1.5, 9.0]);
        assert!(assign_costs(&classes, 2, &mask[..3], &[1.0]).is_err());
        assert!(assign_costs(&classes, 1, &mask, &[1.0, 1.0, 1.0]).is_err());
    }

    #[test]
    fn run_cost_is_eq_12_in_g() {
        let g = STANDARD_GRAVITY;
        let c = run_cost(&[0.3 * g, 0.0], &[0.4 * g, 0.0]).unwrap();
        assert!((c - 2f64.exp()).abs() < 1e-5);
    }
}
