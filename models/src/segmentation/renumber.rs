//! Unique renumbering of clusters (paper 002, Sec. III-A and eq. 8–11): DBSCAN numbers
//! every connected cluster separately, so two patches of the same terrain get two
//! numbers. Clusters are compared by mean colour, *without regard for proximity*, and a
//! cluster joins the known class of smallest `ΔE` among those within the looser
//! threshold `E_I` (eq. 8–11 with `E_I` in place of `E_T`: U holds the differences below
//! the threshold, m = argmin U, or a new class n + 1 when U is empty).
//!
//! Clusters are visited from the largest to the smallest (ties by cluster number), so a
//! class is founded by its largest cluster, as the paper's robot samples "the largest
//! cluster per class"; a class's colour is the pixel-weighted mean of its clusters so far
//! ("F_v is updated accordingly").

use super::slic::RegionStats;
use super::ColourSpace;

/// The class of every cluster (`0..n_classes`, numbered in the order founded) and the
/// number of classes.
pub fn renumber(clusters: &[RegionStats], e_i: f64, space: ColourSpace) -> (Vec<u32>, usize) {
    let mut order: Vec<usize> = (0..clusters.len()).collect();
    order.sort_by_key(|&c| (std::cmp::Reverse(clusters[c].count), c));
    let mut classes: Vec<RegionStats> = Vec::new();
    let mut class_of = vec![0u32; clusters.len()];
    for c in order {
        let mean = clusters[c].mean();
        let best = classes
            .iter()
            .enumerate()
            .map(|(k, s)| (space.delta_e(mean, s.mean()), k))
            .filter(|&(d, _)| d < e_i)
            .min_by(|a, b| a.0.total_cmp(&b.0));
        let k = match best {
            Some((_, k)) => k,
            None => {
                classes.push(RegionStats::default());
                classes.len() - 1
            }
        };
        classes[k].merge(&clusters[c]);
        class_of[c] = k as u32;
    }
    (class_of, classes.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn region(lab: [f64; 3], count: usize) -> RegionStats {
        RegionStats {
            sum: lab.map(|v| v * count as f64),
            count,
        }
    }

    #[test]
    fn similar_clusters_share_a_class_and_the_largest_founds_it() {
        let clusters = [
            region([50.0, 10.0, 0.0], 5),
            region([50.0, 40.0, 0.0], 100),
            region([50.0, 14.0, 0.0], 50),
            region([50.0, 45.0, 0.0], 10),
        ];
        let (class_of, n) = renumber(&clusters, 8.0, ColourSpace::Lab);
        assert_eq!(n, 2);
        assert_eq!(class_of, vec![1, 0, 1, 0]);
        let (_, n) = renumber(&clusters, 1.0, ColourSpace::Lab);
        assert_eq!(n, 4);
        assert_eq!(renumber(&[], 8.0, ColourSpace::Lab), (vec![], 0));
    }
}
