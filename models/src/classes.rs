//! The classes a model is fitted on, when a training side lacks some of the task's classes.
//!
//! Under the grouped protocol a class with fewer recordings than folds has no training
//! window in some folds (and a fusion expert's inner fold may lack one too). A model is
//! then fitted on the classes present, relabelled `0..k'` in ascending order of their
//! global ids, and its outputs are mapped back: an absent class is never predicted and
//! gets probability 0.

use crate::matrix::Matrix;

/// Global ↔ local class ids of one training side.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ClassMap {
    /// Global class id of each local id (ascending).
    global: Vec<u16>,
    /// Local id of each global class, if present.
    local: Vec<Option<u16>>,
}

impl ClassMap {
    /// The map of the classes present in `labels` (global ids `0..n_classes`).
    pub fn new(labels: &[u16], n_classes: usize) -> ClassMap {
        let mut present = vec![false; n_classes];
        for &l in labels {
            present[l as usize] = true;
        }
        ClassMap::from_present(
            (0..n_classes as u16)
                .filter(|&c| present[c as usize])
                .collect(),
            n_classes,
        )
    }

    /// The map whose local ids are `global` (ascending global ids below `n_classes`), as a
    /// checkpoint stores it.
    pub fn from_present(global: Vec<u16>, n_classes: usize) -> ClassMap {
        let mut local = vec![None; n_classes];
        for (i, &g) in global.iter().enumerate() {
            local[g as usize] = Some(i as u16);
        }
        ClassMap { global, local }
    }

    /// Classes the model is fitted on.
    pub fn len(&self) -> usize {
        self.global.len()
    }

    /// Whether no class is present.
    pub fn is_empty(&self) -> bool {
        self.global.is_empty()
    }

    /// Global ids of the local classes, in local order.
    pub fn globals(&self) -> &[u16] {
        &self.global
    }

    /// Local id of global class `class`, if present.
    pub fn local(&self, class: u16) -> Option<u16> {
        self.local[class as usize]
    }

    /// Global classes absent from the training side, ascending.
    pub fn absent(&self) -> impl Iterator<Item = u16> + '_ {
        (0..self.local.len() as u16).filter(|&c| self.local[c as usize].is_none())
    }

    /// Local labels of `labels`, every one of which must be present (the training labels
    /// the map was made from).
    pub fn to_local(&self, labels: &[u16]) -> Vec<u16> {
        labels
            .iter()
            .map(|&l| self.local(l).expect("training labels define the map"))
            .collect()
    }

    /// The rows of `labels` whose class is present, and their local labels.
    pub fn to_local_known(&self, labels: &[u16]) -> (Vec<usize>, Vec<u16>) {
        labels
            .iter()
            .enumerate()
            .filter_map(|(i, &l)| self.local(l).map(|c| (i, c)))
            .unzip()
    }

    /// Local decisions → global ones.
    pub fn to_global(&self, pred: &[Option<u16>]) -> Vec<Option<u16>> {
        pred.iter()
            .map(|p| p.map(|c| self.global[c as usize]))
            .collect()
    }

    /// Probabilities over the local classes → over all `n_classes` global ones (absent
    /// classes 0).
    pub fn widen(&self, p: &Matrix, n_classes: usize) -> Matrix {
        let mut out = Matrix::zeros(p.rows(), n_classes);
        for r in 0..p.rows() {
            let row = out.row_mut(r);
            for (&g, &v) in self.global.iter().zip(p.row(r)) {
                row[g as usize] = v;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn maps_present_classes_both_ways() {
        let map = ClassMap::new(&[3, 1, 3], 5);
        assert_eq!(map.globals(), &[1, 3]);
        assert_eq!(map.absent().collect::<Vec<_>>(), vec![0, 2, 4]);
        assert_eq!(map.to_local(&[1, 3]), vec![0, 1]);
        assert_eq!(map.to_local_known(&[0, 3, 2, 1]), (vec![1, 3], vec![1, 0]));
        assert_eq!(
            map.to_global(&[Some(1), None, Some(0)]),
            vec![Some(3), None, Some(1)]
        );
        let p = Matrix::new(1, 2, vec![0.25, 0.75]).unwrap();
        assert_eq!(map.widen(&p, 5).row(0), &[0.0, 0.25, 0.0, 0.75, 0.0]);
        assert_eq!(ClassMap::from_present(vec![1, 3], 5), map);
    }
}
