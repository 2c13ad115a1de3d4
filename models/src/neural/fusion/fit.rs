//! Fitting a fusion model ([module docs](super)): product mode trains one expert per
//! modality on every training row; learned mode cross-fits, training each modality's
//! experts on `inner_folds` group-stratified inner folds so that every training row gets
//! an out-of-fold output, then one head per modality subset on those outputs.

use super::{ensemble, log_features, FusionClassifier, Member, TestExperts};
use crate::classes::ClassMap;
use crate::classifier::Classifier;
use crate::error::{ModelError, Result};
use crate::matrix::{FeatureMatrix, Matrix};
use crate::neural::nets::Architecture;
use crate::neural::{NeuralClassifier, NeuralConfig, Normalization};

/// Out-of-fold probabilities per modality, which training rows are usable, and the
/// inner-fold experts per modality.
type OutOfFold = (Vec<Matrix>, Vec<bool>, Vec<Vec<Member>>);

/// The experts per modality and the heads (with their modality masks) of a learned fit.
pub(super) type Learned = (Vec<Vec<Member>>, Vec<(u32, NeuralClassifier)>);

/// The training input of a fusion fit, cut into modality blocks.
pub(super) struct FitData<'a> {
    pub(super) blocks: Vec<FeatureMatrix>,
    pub(super) labels: &'a [u16],
    /// Group (recording or segment) of each training row, for the inner folds.
    pub(super) groups: &'a [u32],
    pub(super) n_classes: usize,
    pub(super) val_blocks: Vec<FeatureMatrix>,
    pub(super) val_labels: &'a [u16],
}

/// Inner fold of each group: stratified, within each class (a group's class is that of its
/// first row) the groups in id order take folds `0, 1, …, folds − 1` in turn.
fn inner_folds(
    groups: &[u32],
    labels: &[u16],
    n_classes: usize,
    folds: usize,
) -> std::collections::HashMap<u32, usize> {
    let mut first: std::collections::BTreeMap<u32, u16> = Default::default();
    for (&g, &l) in groups.iter().zip(labels) {
        first.entry(g).or_insert(l);
    }
    let mut by_class: Vec<Vec<u32>> = vec![Vec::new(); n_classes];
    for (&g, &l) in &first {
        by_class[l as usize].push(g);
    }
    let mut fold_of: std::collections::HashMap<u32, usize> = Default::default();
    for gs in &by_class {
        for (i, &g) in gs.iter().enumerate() {
            fold_of.insert(g, i % folds);
        }
    }
    fold_of
}

impl FusionClassifier {
    fn expert(&self, i: usize) -> Result<NeuralClassifier> {
        let mut e = NeuralClassifier::new(self.config.modalities[i].expert.clone())?;
        if let Some(o) = &self.observer {
            e.observe(o.clone());
        }
        Ok(e)
    }

    fn head(&self, mask: u32, n_classes: usize) -> Result<NeuralClassifier> {
        let mut h = NeuralClassifier::new(NeuralConfig {
            name: format!(
                "{} head {}",
                self.config.name,
                self.config.subset_name(mask)
            ),
            arch: Architecture::FusionHead {
                modalities: mask.count_ones() as usize,
                hidden: self.config.head_hidden.clone(),
                prior: self.config.head_prior,
            },
            input: vec![n_classes * mask.count_ones() as usize],
            normalization: Normalization::None,
            train: self.config.head_train.clone(),
        })?;
        if let Some(o) = &self.observer {
            h.observe(o.clone());
        }
        Ok(h)
    }

    /// Out-of-fold probabilities of every expert on the training rows (see module docs),
    /// and which rows are usable: a row whose class is absent from its inner fold's
    /// training side (a class with a single training recording, held out) cannot get
    /// a meaningful out-of-fold output, and training the head on it would teach it that
    /// every expert is wrong about that class.
    fn out_of_fold(&self, data: &FitData) -> Result<OutOfFold> {
        let (blocks, labels, n_classes) = (&data.blocks, data.labels, data.n_classes);
        let fold_of = inner_folds(data.groups, labels, n_classes, self.config.inner_folds);
        let n = labels.len();
        let mut usable = vec![false; n];
        let mut members: Vec<Vec<Member>> = (0..blocks.len()).map(|_| Vec::new()).collect();
        let mut oof: Vec<Matrix> = (0..blocks.len())
            .map(|_| Matrix::new(n, n_classes, vec![1.0 / n_classes as f32; n * n_classes]))
            .collect::<Result<_>>()?;
        for f in 0..self.config.inner_folds {
            let (held, fit): (Vec<usize>, Vec<usize>) =
                (0..n).partition(|&i| fold_of[&data.groups[i]] == f);
            if held.is_empty() || fit.is_empty() {
                continue;
            }
            // Classes present in this inner training side, relabelled 0..k'.
            let fit_labels: Vec<u16> = fit.iter().map(|&i| labels[i]).collect();
            let map = ClassMap::new(&fit_labels, n_classes);
            let y_fit = map.to_local(&fit_labels);
            for &i in &held {
                usable[i] = map.local(labels[i]).is_some();
            }
            let (val_rows, y_val) = map.to_local_known(data.val_labels);
            for (m, b) in blocks.iter().enumerate() {
                let mut e = self.expert(m)?;
                let vb = data.val_blocks[m].select_rows(&val_rows);
                e.fit(&b.select_rows(&fit), &y_fit, map.len(), Some((&vb, &y_val)))?;
                let member = Member {
                    classes: map.clone(),
                    model: e,
                };
                let p = member.predict(&b.select_rows(&held), n_classes)?;
                for (r, &i) in held.iter().enumerate() {
                    oof[m].row_mut(i).copy_from_slice(p.row(r));
                }
                members[m].push(member);
            }
        }
        Ok((oof, usable, members))
    }

    /// Product mode: one expert per modality on every training row.
    pub(super) fn fit_product(
        &self,
        data: &FitData,
        notes: &mut Vec<String>,
    ) -> Result<Vec<Vec<Member>>> {
        let n_classes = data.n_classes;
        let mut experts = Vec::new();
        for (m, b) in data.blocks.iter().enumerate() {
            let mut e = self.expert(m)?;
            let validation = Some((&data.val_blocks[m], data.val_labels));
            let r = e.fit(b, data.labels, n_classes, validation)?;
            notes.push(format!(
                "expert {}: validation accuracy {:.3}; {}",
                self.config.modalities[m].name,
                r.validation_accuracy.unwrap_or(f64::NAN),
                r.notes.join("; ")
            ));
            experts.push(vec![Member {
                classes: ClassMap::from_present((0..n_classes as u16).collect(), n_classes),
                model: e,
            }]);
        }
        Ok(experts)
    }

    /// Learned mode: the inner-fold experts and their out-of-fold outputs
    /// ([`FusionClassifier::out_of_fold`]), then one head per modality subset, trained on
    /// the usable rows' out-of-fold log-probabilities.
    pub(super) fn fit_learned(&self, data: &FitData, notes: &mut Vec<String>) -> Result<Learned> {
        let (n_classes, labels) = (data.n_classes, data.labels);
        let (oof, usable, mut experts) = self.out_of_fold(data)?;
        if self.config.test_experts == TestExperts::Retrained {
            experts = self.fit_product(data, notes)?;
        }
        let rows: Vec<usize> = (0..labels.len()).filter(|&i| usable[i]).collect();
        let head_labels: Vec<u16> = rows.iter().map(|&i| labels[i]).collect();
        if (0..n_classes).any(|c| !head_labels.contains(&(c as u16))) {
            return Err(ModelError::InsufficientData(format!(
                "{}: a class has no out-of-fold row (it needs training data in two \
                 groups); use fusion-product, or a split with more recordings per class",
                self.config.name
            )));
        }
        notes.push(format!(
            "fusion head trained on {} of {} training rows (the rest: class absent from \
             their inner fold's training side)",
            rows.len(),
            labels.len()
        ));
        let oof: Vec<Matrix> = oof.iter().map(|m| m.select_rows(&rows)).collect();
        let val_probs: Vec<Matrix> = experts
            .iter()
            .zip(&data.val_blocks)
            .map(|(e, b)| ensemble(e, b, n_classes))
            .collect::<Result<_>>()?;
        let mut heads = Vec::new();
        for mask in self.config.subsets() {
            let mut h = self.head(mask, n_classes)?;
            h.fit(
                &log_features(&oof, mask)?,
                &head_labels,
                n_classes,
                Some((&log_features(&val_probs, mask)?, data.val_labels)),
            )?;
            heads.push((mask, h));
        }
        let test_time = match self.config.test_experts {
            TestExperts::CrossFitted => format!(
                "each modality's test output is the mean of its {} inner-fold experts",
                experts[0].len()
            ),
            TestExperts::Retrained => "test outputs from experts retrained on every training \
                                       row"
            .to_string(),
        };
        notes.push(format!(
            "learned fusion on out-of-fold logits ({} inner folds by group, head {}); \
             {test_time}",
            self.config.inner_folds,
            if self.config.head_prior {
                "at the product of experts"
            } else {
                "a free MLP"
            }
        ));
        Ok((experts, heads))
    }
}
