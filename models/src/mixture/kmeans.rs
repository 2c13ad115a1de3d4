//! k-means++ seeding (Arthur & Vassilvitskii 2007) and Lloyd iterations with seeded
//! restarts: the initialisation of the mixture and HMM EM (paper 000 fits both by EM
//! from several starts because of local maxima, Section VI).

#![allow(clippy::needless_range_loop)] // index loops mirror Lloyd's algorithm

use crate::rng::SplitMix64;

/// Result of the best restart.
#[derive(Clone, Debug)]
pub struct KMeans {
    /// `k × d` centroids.
    pub centroids: Vec<f64>,
    /// Cluster of each row.
    pub assign: Vec<usize>,
    /// Sum of squared distances to the assigned centroid.
    pub inertia: f64,
}

fn sq(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// One k-means++ + Lloyd run (at most `max_iter` iterations) from `rng`.
fn run(x: &[f64], d: usize, k: usize, rng: &mut SplitMix64, max_iter: usize) -> KMeans {
    let n = x.len() / d;
    let row = |i: usize| &x[i * d..(i + 1) * d];
    let mut c = Vec::with_capacity(k * d);
    c.extend_from_slice(row(rng.below(n)));
    let mut dist: Vec<f64> = (0..n).map(|i| sq(row(i), &c[0..d])).collect();
    for _ in 1..k {
        let total: f64 = dist.iter().sum();
        let pick = if total > 0.0 {
            let mut t = rng.next_f64() * total;
            let mut p = n - 1;
            for (i, &di) in dist.iter().enumerate() {
                if t < di {
                    p = i;
                    break;
                }
                t -= di;
            }
            p
        } else {
            rng.below(n)
        };
        let start = c.len();
        c.extend_from_slice(row(pick));
        for (i, di) in dist.iter_mut().enumerate() {
            *di = di.min(sq(row(i), &c[start..start + d]));
        }
    }
    let mut assign = vec![0usize; n];
    let mut inertia = f64::INFINITY;
    for _ in 0..max_iter {
        let mut changed = false;
        inertia = 0.0;
        for i in 0..n {
            let (mut best, mut bd) = (0, f64::INFINITY);
            for j in 0..k {
                let dd = sq(row(i), &c[j * d..(j + 1) * d]);
                if dd < bd {
                    bd = dd;
                    best = j;
                }
            }
            changed |= assign[i] != best;
            assign[i] = best;
            inertia += bd;
        }
        let mut sum = vec![0.0; k * d];
        let mut cnt = vec![0usize; k];
        for i in 0..n {
            cnt[assign[i]] += 1;
            for (s, v) in sum[assign[i] * d..(assign[i] + 1) * d]
                .iter_mut()
                .zip(row(i))
            {
                *s += v;
            }
        }
        for j in 0..k {
            if cnt[j] > 0 {
                for t in 0..d {
                    c[j * d + t] = sum[j * d + t] / cnt[j] as f64;
                }
            }
        }
        if !changed {
            break;
        }
    }
    KMeans {
        centroids: c,
        assign,
        inertia,
    }
}

/// Best of `restarts` seeded k-means++ runs (lowest inertia) on rows `x` (`n × d`).
pub fn kmeans(x: &[f64], d: usize, k: usize, restarts: usize, seed: u64) -> KMeans {
    let mut rng = SplitMix64::new(seed);
    let mut best: Option<KMeans> = None;
    for _ in 0..restarts.max(1) {
        let r = run(x, d, k, &mut rng, 300);
        if best.as_ref().is_none_or(|b| r.inertia < b.inertia) {
            best = Some(r);
        }
    }
    best.expect("at least one restart")
}
