//! Agreement between two labelings and between two rankings, for unsupervised results
//! (paper 002's colour clusters against a ground-truth mask, learned costs against true
//! roughness).
//!
//! - [`adjusted_rand_index`]: Hubert & Arabie, "Comparing partitions", J. Classif. 2,
//!   1985; computed from the pair-confusion counts exactly as scikit-learn's
//!   `adjusted_rand_score` (integer counts, one division at the end), so the two agree
//!   to the last bit in practice.
//! - [`spearman`]: Spearman's ρ, the Pearson correlation of average ranks (ties share
//!   their mean rank), as `scipy.stats.spearmanr`.

use crate::error::{Error, Result};

/// Adjusted Rand index of two labelings of the same items: 1 for identical partitions,
/// about 0 for independent ones (it can be negative). Labels are arbitrary integers.
/// As scikit-learn: 1.0 when both put all items in one cluster, or every item in its own.
pub fn adjusted_rand_index(a: &[u32], b: &[u32]) -> Result<f64> {
    if a.len() != b.len() || a.is_empty() {
        return Err(Error::rejected(format!(
            "adjusted Rand index needs two non-empty labelings of equal length (got {} and {})",
            a.len(),
            b.len()
        )));
    }
    let mut pairs: std::collections::HashMap<(u32, u32), i128> = std::collections::HashMap::new();
    let mut rows: std::collections::HashMap<u32, i128> = std::collections::HashMap::new();
    let mut cols: std::collections::HashMap<u32, i128> = std::collections::HashMap::new();
    for (&x, &y) in a.iter().zip(b) {
        *pairs.entry((x, y)).or_default() += 1;
        *rows.entry(x).or_default() += 1;
        *cols.entry(y).or_default() += 1;
    }
    let n = a.len() as i128;
    // scikit-learn's pair_confusion_matrix: C11 = Σ n_ij² − n, C01 = Σ_ij n_ij n_·j − Σ n_ij²,
    // C10 = Σ_ij n_ij n_i· − Σ n_ij², C00 = n² − C01 − C10 − Σ n_ij².
    let sum_sq: i128 = pairs.values().map(|v| v * v).sum();
    let c01: i128 = pairs.iter().map(|(k, v)| v * cols[&k.1]).sum::<i128>() - sum_sq;
    let c10: i128 = pairs.iter().map(|(k, v)| v * rows[&k.0]).sum::<i128>() - sum_sq;
    let c11 = sum_sq - n;
    let c00 = n * n - c01 - c10 - sum_sq;
    let (tn, fp, fneg, tp) = (c00, c01, c10, c11);
    if fneg == 0 && fp == 0 {
        return Ok(1.0);
    }
    let num = tp * tn - fneg * fp;
    let den = (tp + fneg) * (fneg + tn) + (tp + fp) * (fp + tn);
    Ok(2.0 * (num as f64) / den as f64)
}

/// Average ranks (1-based) of `x`: tied values share the mean of their ranks.
pub fn average_ranks(x: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..x.len()).collect();
    order.sort_by(|&i, &j| x[i].total_cmp(&x[j]));
    let mut ranks = vec![0.0; x.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && x[order[j + 1]] == x[order[i]] {
            j += 1;
        }
        let r = (i + j) as f64 / 2.0 + 1.0;
        for &k in &order[i..=j] {
            ranks[k] = r;
        }
        i = j + 1;
    }
    ranks
}

/// Spearman's rank correlation of paired samples `x`, `y`; `None` when it is undefined
/// (one of them constant: scipy returns NaN). Errors on unequal lengths, fewer than two
/// pairs or non-finite values.
pub fn spearman(x: &[f64], y: &[f64]) -> Result<Option<f64>> {
    if x.len() != y.len() || x.len() < 2 || x.iter().chain(y).any(|v| !v.is_finite()) {
        return Err(Error::rejected(format!(
            "Spearman correlation needs two finite samples of equal length ≥ 2 (got {} and {})",
            x.len(),
            y.len()
        )));
    }
    let (rx, ry) = (average_ranks(x), average_ranks(y));
    let n = rx.len() as f64;
    let (mx, my) = (rx.iter().sum::<f64>() / n, ry.iter().sum::<f64>() / n);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in rx.iter().zip(&ry) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx) * (a - mx);
        syy += (b - my) * (b - my);
    }
    if sxx == 0.0 || syy == 0.0 {
        return Ok(None);
    }
    Ok(Some((sxy / (sxx * syy).sqrt()).clamp(-1.0, 1.0)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ari_of_known_partitions() {
        assert_eq!(
            adjusted_rand_index(&[0, 0, 1, 1], &[5, 5, 3, 3]).unwrap(),
            1.0
        );
        assert_eq!(adjusted_rand_index(&[0, 0, 0], &[1, 1, 1]).unwrap(), 1.0);
        // scikit-learn: adjusted_rand_score([0, 0, 1, 1], [0, 0, 1, 2]) = 0.5714285714285715.
        let v = adjusted_rand_index(&[0, 0, 1, 1], &[0, 0, 1, 2]).unwrap();
        assert!((v - 4.0 / 7.0).abs() < 1e-15, "{v}");
        // adjusted_rand_score([0, 0, 1, 1], [0, 1, 0, 1]) = -0.5.
        assert_eq!(
            adjusted_rand_index(&[0, 0, 1, 1], &[0, 1, 0, 1]).unwrap(),
            -0.5
        );
        assert!(adjusted_rand_index(&[0], &[0, 1]).is_err());
        assert!(adjusted_rand_index(&[], &[]).is_err());
    }

    #[test]
    fn spearman_with_ties_and_constants() {
        assert_eq!(
            average_ranks(&[3.0, 1.0, 3.0, 2.0]),
            vec![3.5, 1.0, 3.5, 2.0]
        );
        assert_eq!(
            spearman(&[1.0, 2.0, 3.0], &[10.0, 20.0, 30.0]).unwrap(),
            Some(1.0)
        );
        assert_eq!(
            spearman(&[1.0, 2.0, 3.0], &[3.0, 2.0, 1.0]).unwrap(),
            Some(-1.0)
        );
        assert_eq!(spearman(&[1.0, 2.0, 3.0], &[5.0, 5.0, 5.0]).unwrap(), None);
        assert!(spearman(&[1.0], &[1.0]).is_err());
        assert!(spearman(&[1.0, f64::NAN], &[1.0, 2.0]).is_err());
    }
}
