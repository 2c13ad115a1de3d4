//! DBSCAN (Ester et al., "A density-based algorithm for discovering clusters in large
//! spatial databases with noise", KDD 1996) over superpixels, as paper 002 (Sec. III-A)
//! uses it: the ε-neighbourhood of a superpixel is the superpixels *adjacent* to it in
//! the image whose mean colours are within `ΔE < E_DB`. A superpixel with at least
//! MinPts members in its neighbourhood (itself included) is a core point; clusters grow
//! from core points through their neighbourhoods, border points join the first cluster
//! that reaches them. Noise superpixels (in no cluster) become clusters of their own, so
//! every pixel has a label; the renumbering step ([`super::renumber`]) then joins them to
//! a class of similar colour, where there is one.

use super::ColourSpace;

/// Adjacency lists of the `n` labels of a `w × h` label image (4-connectivity), each
/// sorted and without duplicates.
pub fn adjacency(labels: &[u32], w: usize, h: usize, n: usize) -> Vec<Vec<u32>> {
    let mut adj: Vec<Vec<u32>> = vec![Vec::new(); n];
    let mut link = |a: u32, b: u32| {
        if a != b {
            adj[a as usize].push(b);
            adj[b as usize].push(a);
        }
    };
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            if x + 1 < w {
                link(labels[i], labels[i + 1]);
            }
            if y + 1 < h {
                link(labels[i], labels[i + w]);
            }
        }
    }
    for a in &mut adj {
        a.sort_unstable();
        a.dedup();
    }
    adj
}

/// DBSCAN of the nodes with colours `means` over the graph `adj` (module docs): the
/// cluster of every node, `0..n_clusters`, clusters numbered in order of their first
/// node, noise nodes numbered after the clusters in node order.
pub fn dbscan(
    means: &[[f64; 3]],
    adj: &[Vec<u32>],
    eps: f64,
    min_pts: usize,
    space: ColourSpace,
) -> (Vec<u32>, usize) {
    let n = means.len();
    let near: Vec<Vec<u32>> = (0..n)
        .map(|i| {
            adj[i]
                .iter()
                .copied()
                .filter(|&j| space.delta_e(means[i], means[j as usize]) < eps)
                .collect()
        })
        .collect();
    let core: Vec<bool> = near.iter().map(|v| v.len() + 1 >= min_pts).collect();
    const NONE: u32 = u32::MAX;
    let mut cluster = vec![NONE; n];
    let mut next = 0u32;
    let mut queue = Vec::new();
    for seed in 0..n {
        if cluster[seed] != NONE || !core[seed] {
            continue;
        }
        cluster[seed] = next;
        queue.clear();
        queue.push(seed);
        while let Some(u) = queue.pop() {
            for &v in &near[u] {
                let v = v as usize;
                if cluster[v] == NONE {
                    cluster[v] = next;
                    if core[v] {
                        queue.push(v);
                    }
                }
            }
        }
        next += 1;
    }
    for c in cluster.iter_mut().filter(|c| **c == NONE) {
        *c = next;
        next += 1;
    }
    (cluster, next as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn adjacency_of_a_strip() {
        let labels = [0, 0, 1, 2, 2, 1];
        let adj = adjacency(&labels, 3, 2, 3);
        assert_eq!(adj, vec![vec![1, 2], vec![0, 2], vec![0, 1]]);
    }

    #[test]
    fn chain_of_similar_nodes_is_one_cluster_and_outlier_is_noise() {
        // A path 0-1-2-3-4: 0..3 similar, 4 far. MinPts 2: 0..3 core, 4 noise.
        let means = [
            [0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 2.0, 0.0],
            [0.0, 3.0, 0.0],
            [0.0, 30.0, 0.0],
        ];
        let adj = vec![vec![1], vec![0, 2], vec![1, 3], vec![2, 4], vec![3]];
        let (c, n) = dbscan(&means, &adj, 1.5, 2, ColourSpace::Cam16Ucs);
        assert_eq!((c, n), (vec![0, 0, 0, 0, 1], 2));
        // MinPts 3: the chain's ends are border points of the same cluster.
        let (c, n) = dbscan(&means, &adj, 1.5, 3, ColourSpace::Cam16Ucs);
        assert_eq!((c, n), (vec![0, 0, 0, 0, 1], 2));
        // Not adjacent, not clustered, however similar: 0 and 2 without 1.
        let adj = vec![vec![], vec![], vec![]];
        let (_, n) = dbscan(&means[..3], &adj, 10.0, 1, ColourSpace::Cam16Ucs);
        assert_eq!(n, 3);
    }
}
