//! Hungarian algorithm (Kuhn–Munkres, O(n³) shortest-augmenting-path form) for matching
//! unsupervised clusters to ground-truth classes, so FMM/HMM clusterings are scored as
//! paper 000 scores them (error rate against ground truth after the best relabelling).

/// Minimum-cost assignment for an `n × m` cost matrix (row-major, `n <= m` not required):
/// returns for each row its column (`None` when rows outnumber columns and it is left
/// over). Non-finite costs are treated as very large.
pub fn min_cost_assignment(cost: &[f64], n: usize, m: usize) -> Vec<Option<usize>> {
    let size = n.max(m);
    let big = cost
        .iter()
        .filter(|c| c.is_finite())
        .fold(0.0f64, |a, &c| a.max(c.abs()))
        * 4.0
        + 1.0;
    let at = |i: usize, j: usize| -> f64 {
        if i < n && j < m {
            let c = cost[i * m + j];
            if c.is_finite() {
                c
            } else {
                big
            }
        } else {
            0.0
        }
    };
    // 1-based potentials u (rows), v (cols), p[j] = row matched to column j.
    let mut u = vec![0.0; size + 1];
    let mut v = vec![0.0; size + 1];
    let mut p = vec![0usize; size + 1];
    let mut way = vec![0usize; size + 1];
    for i in 1..=size {
        p[0] = i;
        let mut j0 = 0;
        let mut minv = vec![f64::INFINITY; size + 1];
        let mut used = vec![false; size + 1];
        loop {
            used[j0] = true;
            let i0 = p[j0];
            let mut delta = f64::INFINITY;
            let mut j1 = 0;
            for j in 1..=size {
                if !used[j] {
                    let cur = at(i0 - 1, j - 1) - u[i0] - v[j];
                    if cur < minv[j] {
                        minv[j] = cur;
                        way[j] = j0;
                    }
                    if minv[j] < delta {
                        delta = minv[j];
                        j1 = j;
                    }
                }
            }
            for j in 0..=size {
                if used[j] {
                    u[p[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if p[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    let mut out = vec![None; n];
    for j in 1..=size {
        if p[j] >= 1 && p[j] <= n && j <= m {
            out[p[j] - 1] = Some(j - 1);
        }
    }
    out
}

/// Best cluster → class relabelling: maximises the number of rows whose mapped cluster
/// equals their class. `clusters[i]` / `truth[i]` per row (`None` clusters are ignored).
/// Returns `map[cluster] = class` (`None` for a cluster left unmatched).
pub fn match_clusters(
    clusters: &[Option<usize>],
    truth: &[u16],
    n_clusters: usize,
    n_classes: usize,
) -> Vec<Option<u16>> {
    let mut counts = vec![0.0f64; n_clusters * n_classes];
    for (c, &t) in clusters.iter().zip(truth) {
        if let Some(c) = *c {
            if c < n_clusters && (t as usize) < n_classes {
                counts[c * n_classes + t as usize] += 1.0;
            }
        }
    }
    let cost: Vec<f64> = counts.iter().map(|c| -c).collect();
    min_cost_assignment(&cost, n_clusters, n_classes)
        .into_iter()
        .map(|o| o.map(|j| j as u16))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    fn brute(cost: &[f64], n: usize) -> f64 {
        fn rec(cost: &[f64], n: usize, i: usize, used: &mut Vec<bool>) -> f64 {
            if i == n {
                return 0.0;
            }
            let mut best = f64::INFINITY;
            for j in 0..n {
                if !used[j] {
                    used[j] = true;
                    best = best.min(cost[i * n + j] + rec(cost, n, i + 1, used));
                    used[j] = false;
                }
            }
            best
        }
        rec(cost, n, 0, &mut vec![false; n])
    }

    #[test]
    fn optimal_on_random_small_matrices() {
        let mut rng = SplitMix64::new(7);
        for n in 1..=6 {
            for _ in 0..30 {
                let cost: Vec<f64> = (0..n * n)
                    .map(|_| (rng.next_f64() * 20.0).floor())
                    .collect();
                let a = min_cost_assignment(&cost, n, n);
                let mut seen = vec![false; n];
                let total: f64 = a
                    .iter()
                    .enumerate()
                    .map(|(i, j)| {
                        let j = j.expect("square: all matched");
                        assert!(!seen[j], "column used twice");
                        seen[j] = true;
                        cost[i * n + j]
                    })
                    .sum();
                assert_eq!(total, brute(&cost, n));
            }
        }
    }

    #[test]
    fn rectangular_and_relabel() {
        // 3 clusters, 2 classes: cluster 2 is left unmatched.
        let clusters = [Some(0), Some(0), Some(1), Some(1), Some(2), None];
        let truth = [1, 1, 0, 0, 0, 1];
        let map = match_clusters(&clusters, &truth, 3, 2);
        assert_eq!(map[0], Some(1));
        assert_eq!(map[1], Some(0));
        assert_eq!(map[2], None);
    }
}
