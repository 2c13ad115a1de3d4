//! Paper 000's self-supervised visual track (Sec. IV): the robot labels what it sees by
//! what it feels. The proprioceptive windows are clustered without labels (the FMM of
//! Sec. III, [`crate::mixture`]), every window the posterior screen keeps (best posterior
//! ≥ τ, not the outlier class) takes its cluster as label, and the colour-histogram SVM
//! (one-vs-all RBF, "decline to classify", C and width by paper 000's grid search,
//! [`SvmConfig::paper000`]) is
//! trained on the images of those windows. At prediction time only the images are used.
//!
//! A row is the proprioceptive block (the first [`SelfSupervisedConfig::proprio_width`]
//! columns: paper 000's three RMS log-ratios) followed by the visual block (the 512-bin
//! colour histogram). The true training labels are used once, to name the K clusters by
//! the Hungarian matching of paper 000's scoring (the same relabelling `fmm-paper000`
//! makes); the SVM is trained on the cluster names, never on the true labels. The FMM is
//! chosen over the HMM because it ignores the order of the training rows: the HMM would
//! read the runner's row order (recordings, segments) as a time series, and segment
//! boundaries come from the labels.

use serde::{Deserialize, Serialize};

use crate::classes::ClassMap;
use crate::classifier::{accuracy, Classifier, FitInput, FitReport};
use crate::error::{ModelError, Result};
use crate::matrix::{FeatureMatrix, Matrix};
use crate::mixture::{FmmClassifier, MixtureConfig};
use crate::svm::{Svm, SvmConfig};

/// Kind tag of this model's saved form ([`crate::registry::load_model`]).
pub(crate) const SAVED_KIND: &str = "self-supervised-svm";

/// Name of the [`Classifier::variants`] entry: the proprioceptive clusters alone.
pub const CLUSTERS_VARIANT: &str = "proprioceptive clusters";

/// Settings of the self-supervised visual classifier.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SelfSupervisedConfig {
    /// Name shown in reports.
    pub name: String,
    /// Width of the proprioceptive block at the start of each row.
    pub proprio_width: usize,
    /// The clustering of the proprioceptive block (paper 000: ε = 1e-3, τ = 0.7).
    pub clustering: MixtureConfig,
    /// The visual SVM (paper 000: one-vs-all RBF, C and width by grid search, unscaled
    /// counts).
    pub svm: SvmConfig,
}

impl SelfSupervisedConfig {
    /// Paper 000's recipe for rows of `proprio_width` proprioceptive features followed by
    /// the colour histogram.
    pub fn paper000(name: &str, proprio_width: usize) -> Self {
        Self {
            name: name.into(),
            proprio_width,
            clustering: MixtureConfig::paper000(name),
            svm: SvmConfig {
                name: name.into(),
                ..SvmConfig::paper000()
            },
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Fitted {
    clusters: FmmClassifier,
    svm: Svm,
    /// The classes the clusters named on the training rows (the SVM's classes, global
    /// ids ascending).
    named: Vec<u16>,
    n_classes: usize,
}

impl Fitted {
    fn named(&self) -> ClassMap {
        ClassMap::from_present(self.named.clone(), self.n_classes)
    }
}

/// The self-supervised visual classifier (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SelfSupervisedSvm {
    /// Settings.
    pub config: SelfSupervisedConfig,
    fitted: Option<Fitted>,
}

impl SelfSupervisedSvm {
    /// An unfitted model.
    pub fn new(config: SelfSupervisedConfig) -> Self {
        Self {
            config,
            fitted: None,
        }
    }

    /// Width of the proprioceptive block, after checking that `x` has a visual block too.
    fn split_at(&self, x: &FeatureMatrix) -> Result<usize> {
        let p = self.config.proprio_width;
        if p == 0 || x.cols() <= p {
            return Err(ModelError::input(format!(
                "{}: rows need {p} proprioceptive columns followed by a visual block, got {} columns",
                self.config.name,
                x.cols()
            )));
        }
        Ok(p)
    }

    /// The proprioceptive block of `x` (its first columns).
    fn proprio(&self, x: &FeatureMatrix) -> Result<FeatureMatrix> {
        Ok(x.select_columns(0, self.split_at(x)?))
    }

    /// The visual block of `x` (the columns after the proprioceptive ones).
    fn visual_block(&self, x: &FeatureMatrix) -> Result<FeatureMatrix> {
        Ok(x.select_columns(self.split_at(x)?, x.cols()))
    }

    fn fitted(&self) -> Result<&Fitted> {
        self.fitted.as_ref().ok_or(ModelError::NotFitted)
    }

    /// The SVM's probabilities and decisions over every class, from the visual block.
    fn visual(&self, x: &FeatureMatrix) -> Result<(Matrix, Vec<Option<u16>>)> {
        let f = self.fitted()?;
        let (p, d) = f.svm.predict_with_proba(&self.visual_block(x)?)?;
        let named = f.named();
        Ok((named.widen(&p, f.n_classes), named.to_global(&d)))
    }
}

impl Classifier for SelfSupervisedSvm {
    crate::classifier::described_by_config!(saved as SAVED_KIND);

    /// Clusters, names the clusters, then fits the visual SVM on the kept windows' cluster
    /// labels; its grid search ([`crate::svm::grid`]) holds out whole groups (each row its
    /// own when none are given) and scores against the cluster labels too.
    fn fit_checked(&mut self, input: FitInput<'_>) -> Result<FitReport> {
        let (train, labels, n_classes) = (input.train(), input.labels(), input.n_classes());
        let groups = input.groups_or_rows();
        let (proprio, visual) = (self.proprio(train)?, self.visual_block(train)?);
        // The true labels name the clusters (Hungarian matching) and nothing else.
        let mut clusters = FmmClassifier::new(self.config.clustering.clone());
        let cluster_fit = clusters.fit(&proprio, labels, n_classes, None)?;
        let decided = clusters.predict(&proprio)?;
        let kept: Vec<usize> = (0..decided.len())
            .filter(|&i| decided[i].is_some())
            .collect();
        let cluster_labels: Vec<u16> = kept.iter().filter_map(|&i| decided[i]).collect();
        let named = ClassMap::new(&cluster_labels, n_classes);
        if named.len() < 2 {
            return Err(ModelError::InsufficientData(format!(
                "{}: the clustering kept {} of {} training windows and named {} class(es); \
                 the visual SVM needs at least two",
                self.config.name,
                kept.len(),
                train.rows(),
                named.len()
            )));
        }
        let mut svm = Svm::new(self.config.svm.clone());
        let svm_fit = svm.fit_grouped(
            &visual.select_rows(&kept),
            &named.to_local(&cluster_labels),
            &kept.iter().map(|&i| groups[i]).collect::<Vec<_>>(),
            named.len(),
            None,
        )?;
        let agreement = accuracy(
            &cluster_labels.iter().map(|&c| Some(c)).collect::<Vec<_>>(),
            &kept.iter().map(|&i| labels[i]).collect::<Vec<_>>(),
        )
        .unwrap_or(0.0);
        self.fitted = Some(Fitted {
            clusters,
            svm,
            named: named.globals().to_vec(),
            n_classes,
        });
        let mut notes = vec![format!(
            "visual SVM trained on the cluster labels of {} of {} training windows (the rest \
             screened out); those labels agree with the true ones on {:.1} % of them",
            kept.len(),
            train.rows(),
            100.0 * agreement
        )];
        notes.extend(svm_fit.notes);
        // No training-accuracy pass: predicting the training set costs an SVM fit's worth.
        let iterations = cluster_fit.iterations + svm_fit.iterations;
        input.report(self, None, iterations, notes)
    }

    fn predict_proba(&self, x: &FeatureMatrix) -> Result<Matrix> {
        Ok(self.visual(x)?.0)
    }

    fn predict(&self, x: &FeatureMatrix) -> Result<Vec<Option<u16>>> {
        Ok(self.visual(x)?.1)
    }

    fn predict_with_proba(&self, x: &FeatureMatrix) -> Result<(Matrix, Vec<Option<u16>>)> {
        self.visual(x)
    }

    /// The proprioceptive clusters alone on the same rows ([`CLUSTERS_VARIANT`]): what the
    /// labels the SVM learned from would say.
    fn variants(&self, x: &FeatureMatrix) -> Result<Vec<(String, Matrix)>> {
        let p = self.fitted()?.clusters.predict_proba(&self.proprio(x)?)?;
        Ok(vec![(CLUSTERS_VARIANT.to_string(), p)])
    }

    fn size_bytes(&self) -> usize {
        self.fitted
            .as_ref()
            .map_or(0, |f| f.clusters.size_bytes() + f.svm.size_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;
    use crate::testdata::{check_fitted, normal};

    /// Rows of 3 proprioceptive features (class centres 8 apart) and a 4-wide "visual"
    /// block whose centre depends on the class (counts-like scale, 20 apart).
    fn rows(per: usize, seed: u64) -> (FeatureMatrix, Vec<u16>) {
        let mut rng = SplitMix64::new(seed);
        let mut data = Vec::new();
        let mut y = Vec::new();
        for c in 0..3u16 {
            for _ in 0..per {
                for j in 0..3 {
                    let centre = if j == c as usize { 8.0 } else { 0.0 };
                    data.push((centre + normal(&mut rng)) as f32);
                }
                for j in 0..4 {
                    let centre = if j == c as usize { 20.0 } else { 5.0 };
                    data.push((centre + normal(&mut rng)) as f32);
                }
                y.push(c);
            }
        }
        (FeatureMatrix::new(3 * per, 7, data).unwrap(), y)
    }

    #[test]
    fn learns_from_clusters_and_predicts_from_the_visual_block() {
        let (x, y) = rows(40, 3);
        let mut m = SelfSupervisedSvm::new(SelfSupervisedConfig::paper000("ss", 3));
        let r = m.fit(&x, &y, 3, None).unwrap();
        assert!(r.notes[0].contains("120 training windows"), "{:?}", r.notes);
        let (xt, yt) = rows(20, 4);
        let acc = accuracy(&m.predict(&xt).unwrap(), &yt).unwrap();
        assert!(acc > 0.9, "accuracy {acc}");
        // The proprioceptive block is not read at prediction time.
        let mut blind = xt.clone();
        for i in 0..blind.rows() {
            blind.row_mut(i)[..3].fill(0.0);
        }
        assert_eq!(m.predict(&blind).unwrap(), m.predict(&xt).unwrap());
        let v = m.variants(&xt).unwrap();
        assert_eq!(v[0].0, CLUSTERS_VARIANT);
        let clusters = accuracy(&v[0].1.argmax_rows(), &yt).unwrap();
        assert!(clusters > 0.9, "clusters alone {clusters}");
        check_fitted("ss", &m, &xt);
    }

    #[test]
    fn true_labels_only_name_the_clusters() {
        // Corrupting a fifth of the true training labels leaves the Hungarian naming, hence
        // the cluster labels the SVM learns from, unchanged: the same model results.
        let (x, y) = rows(40, 7);
        let corrupt: Vec<u16> = y
            .iter()
            .enumerate()
            .map(|(i, &c)| if i % 5 == 0 { (c + 1) % 3 } else { c })
            .collect();
        let fit = |labels: &[u16]| {
            let mut m = SelfSupervisedSvm::new(SelfSupervisedConfig::paper000("ss", 3));
            m.fit(&x, labels, 3, None).unwrap();
            m
        };
        let (a, b) = (fit(&y), fit(&corrupt));
        let (xt, _) = rows(20, 8);
        assert_eq!(a.predict_proba(&xt).unwrap(), b.predict_proba(&xt).unwrap());
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        let (x, y) = rows(10, 6);
        let mut m = SelfSupervisedSvm::new(SelfSupervisedConfig::paper000("ss", 3));
        assert!(matches!(m.predict(&x), Err(ModelError::NotFitted)));
        let empty = FeatureMatrix::new(0, 7, vec![]).unwrap();
        assert!(matches!(
            m.fit(&empty, &[], 3, None),
            Err(ModelError::EmptyTrainingSet)
        ));
        let mut nan = x.clone();
        nan.row_mut(4)[5] = f32::NAN;
        assert!(matches!(
            m.fit(&nan, &y, 3, None),
            Err(ModelError::NonFinite { row: 4, col: 5, .. })
        ));
        let constant = FeatureMatrix::new(30, 7, vec![1.0; 210]).unwrap();
        assert!(m.fit(&constant, &y, 3, None).is_err());
        m.fit(&x, &y, 3, None).unwrap();
        let wide = FeatureMatrix::zeros(2, 8);
        assert!(matches!(
            m.predict(&wide),
            Err(ModelError::FeatureLength {
                expected: 4,
                got: 5
            })
        ));
    }

    #[test]
    fn refuses_rows_without_a_visual_block() {
        let (x, y) = rows(10, 5);
        let mut m = SelfSupervisedSvm::new(SelfSupervisedConfig::paper000("ss", 7));
        let e = m.fit(&x, &y, 3, None).unwrap_err().to_string();
        assert!(e.contains("7 proprioceptive columns"), "{e}");
        assert!(matches!(
            m.predict(&x),
            Err(ModelError::InvalidInput(_) | ModelError::NotFitted)
        ));
    }
}
