//! Seed ensembles: `size` copies of one network, each trained (and early-stopped on the
//! validation partitions) from its own seed, predicting with the mean of their
//! log-probabilities (the normalised geometric mean of their softmax outputs; Lakshminarayanan
//! et al. 2017 average probabilities, the mean of log-probabilities is the product of
//! experts of equal weight, [`super::fusion`], over members of one modality).
//!
//! Member 0 trains from the configuration's own seed, so an ensemble of one is the single
//! network bit for bit; member `i ≥ 1` from the `i`-th draw of SplitMix64 seeded with it,
//! so ensembles of different base seeds share no member seed. The members are trained one
//! after another (burn's seeded generator is process-wide: `train.rs`, "Determinism").
//!
//! The fit also reports the validation accuracy of every prefix of the members (the first
//! 1, 2, …, `size`), which is what chooses the ensemble size on validation data alone
//! (`benchmarks/examples/ensemble_sizes.rs`, docs/results/neural-design.md).

use serde::{Deserialize, Serialize};

use super::{softmax_rows, NeuralClassifier, NeuralConfig, Observer, SavedNeural};
use crate::classifier::{accuracy, Classifier, FitInput, FitReport};
use crate::error::{ModelError, Result};
use crate::matrix::{FeatureMatrix, Matrix};
use crate::rng::SplitMix64;

/// Kind tag of this model's saved form ([`crate::registry::load_model`]).
pub(crate) const SAVED_KIND: &str = "seed-ensemble";

/// Prefix of the fit note that lists the validation accuracy of every prefix ensemble.
pub const PREFIX_NOTE: &str = "validation accuracy of the first k members:";

/// Everything that defines an unfitted seed ensemble.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnsembleConfig {
    /// Preset name.
    pub name: String,
    /// The members' network and training options; `member.train.seed` is member 0's seed.
    pub member: NeuralConfig,
    /// Number of members (≥ 1).
    pub size: usize,
}

impl EnsembleConfig {
    /// The training seed of member `i` (see the module docs).
    pub fn member_seed(&self, i: usize) -> u64 {
        let base = self.member.train.seed;
        if i == 0 {
            return base;
        }
        let mut rng = SplitMix64::new(base);
        (1..i).for_each(|_| {
            rng.next_u64();
        });
        rng.next_u64()
    }

    fn member_config(&self, i: usize) -> NeuralConfig {
        let mut c = self.member.clone();
        c.train.seed = self.member_seed(i);
        c
    }
}

/// `size` networks of one configuration from different seeds, behind [`Classifier`].
pub struct SeedEnsemble {
    config: EnsembleConfig,
    members: Vec<NeuralClassifier>,
    observer: Option<Observer>,
}

/// The checkpoint: configuration and every member's checkpoint.
#[derive(Serialize, Deserialize)]
pub(crate) struct SavedEnsemble {
    config: EnsembleConfig,
    members: Vec<SavedNeural>,
}

impl SeedEnsemble {
    /// An unfitted ensemble; errors on `size = 0` or an input shape the network does not
    /// take.
    pub fn new(config: EnsembleConfig) -> Result<Self> {
        if config.size == 0 {
            return Err(ModelError::parameter(
                &config.name,
                "size",
                0,
                "at least one member",
            ));
        }
        NeuralClassifier::new(config.member.clone())?;
        Ok(SeedEnsemble {
            config,
            members: Vec::new(),
            observer: None,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &EnsembleConfig {
        &self.config
    }

    pub(crate) fn from_saved(saved: SavedEnsemble) -> Result<Self> {
        if saved.members.len() != saved.config.size {
            return Err(ModelError::Checkpoint {
                checkpoint: saved.config.name.clone(),
                reason: format!(
                    "holds {} members, its configuration says {}",
                    saved.members.len(),
                    saved.config.size
                ),
            });
        }
        let members = saved
            .members
            .into_iter()
            .map(NeuralClassifier::from_saved)
            .collect::<Result<_>>()?;
        Ok(SeedEnsemble {
            config: saved.config,
            members,
            observer: None,
        })
    }

    /// Probabilities on `x` of the first `k` members for every `k` (`every_prefix`) or
    /// only for all of them, from one forward pass per member: the mean of their
    /// log-probabilities, renormalised; one member gives its own probabilities, bit for bit.
    fn probas(&self, x: &FeatureMatrix, every_prefix: bool) -> Result<Vec<Matrix>> {
        let last = self
            .members
            .len()
            .checked_sub(1)
            .ok_or(ModelError::NotFitted)?;
        let mut sum: Option<Matrix> = None;
        let mut out = Vec::new();
        for (i, m) in self.members.iter().enumerate() {
            let logits = m.logits(x)?;
            if i == 0 && (every_prefix || last == 0) {
                let mut p = logits.clone();
                softmax_rows(&mut p);
                out.push(p);
            }
            if last == 0 {
                break;
            }
            let logp = log_softmax(logits);
            let sum = match &mut sum {
                None => sum.insert(logp),
                Some(acc) => {
                    acc.as_mut_slice()
                        .iter_mut()
                        .zip(logp.as_slice())
                        .for_each(|(a, b)| *a += b);
                    acc
                }
            };
            if i > 0 && (every_prefix || i == last) {
                let mut mean = sum.clone();
                let n = (i + 1) as f32;
                mean.as_mut_slice().iter_mut().for_each(|v| *v /= n);
                softmax_rows(&mut mean);
                out.push(mean);
            }
        }
        Ok(out)
    }
}

/// Row-wise log-softmax of logits.
fn log_softmax(mut m: Matrix) -> Matrix {
    let k = m.cols().max(1);
    for row in m.as_mut_slice().chunks_exact_mut(k) {
        let max = row.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        let lse = max + row.iter().map(|v| (v - max).exp()).sum::<f32>().ln();
        row.iter_mut().for_each(|v| *v -= lse);
    }
    m
}

impl Classifier for SeedEnsemble {
    crate::classifier::described_by_config!();

    fn fit_checked(&mut self, input: FitInput<'_>) -> Result<FitReport> {
        self.members.clear();
        let mut seconds = 0.0;
        let mut iterations = 0;
        let mut notes = Vec::new();
        for i in 0..self.config.size {
            let mut member = NeuralClassifier::new(self.config.member_config(i))?;
            if let Some(o) = &self.observer {
                member.observe(o.clone());
            }
            let report = member.fit_checked(input)?;
            seconds += report.fit_seconds;
            iterations += report.iterations;
            notes.extend(
                report
                    .notes
                    .into_iter()
                    .map(|n| format!("member {i} (seed {}): {n}", member.config().train.seed)),
            );
            self.members.push(member);
        }
        let (vx, vy) = input.validation().expect("the members checked it is there");
        let prefix = self
            .probas(vx, true)?
            .into_iter()
            .map(|p| {
                accuracy(&p.argmax_rows(), vy)
                    .expect("every member refused an empty validation set")
            })
            .collect::<Vec<f64>>();
        let listed: Vec<String> = prefix
            .iter()
            .enumerate()
            .map(|(k, a)| format!("{} {a:.6}", k + 1))
            .collect();
        notes.push(format!("{PREFIX_NOTE} {}", listed.join(", ")));
        Ok(FitReport {
            train_accuracy: None,
            validation_accuracy: prefix.last().copied(),
            iterations,
            fit_seconds: seconds,
            notes,
        })
    }

    fn predict_proba(&self, x: &FeatureMatrix) -> Result<Matrix> {
        Ok(self
            .probas(x, false)?
            .pop()
            .expect("one matrix for all members"))
    }

    fn predict_with_proba(&self, x: &FeatureMatrix) -> Result<(Matrix, Vec<Option<u16>>)> {
        Ok(crate::classifier::with_argmax(self.predict_proba(x)?))
    }

    fn save(&self) -> Result<Vec<u8>> {
        if self.members.is_empty() {
            return Err(ModelError::NotFitted);
        }
        let members = self
            .members
            .iter()
            .map(NeuralClassifier::saved)
            .collect::<Result<_>>()?;
        crate::classifier::save_tagged(
            SAVED_KIND,
            &SavedEnsemble {
                config: self.config.clone(),
                members,
            },
        )
    }

    fn size_bytes(&self) -> usize {
        self.members.iter().map(Classifier::size_bytes).sum()
    }

    fn observe(&mut self, observer: Observer) {
        self.observer = Some(observer);
    }
}

/// The validation accuracies of the prefix ensembles listed in a fit's notes (the note
/// [`SeedEnsemble`] writes, prefixed by [`PREFIX_NOTE`]), `None` when no note lists them.
pub fn prefix_accuracies(notes: &[String]) -> Option<Vec<f64>> {
    let listed = notes.iter().find_map(|n| {
        let at = n.find(PREFIX_NOTE)?;
        Some(&n[at + PREFIX_NOTE.len()..])
    })?;
    listed
        .split(',')
        .map(|kv| kv.split_whitespace().nth(1)?.parse().ok())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::neural::TrainConfig;
    use crate::registry::load_model;
    use crate::testdata::{blobs, check_fitted, small_cnn};

    fn config(size: usize) -> EnsembleConfig {
        EnsembleConfig {
            name: "ens".into(),
            member: small_cnn(
                "ens",
                TrainConfig {
                    max_epochs: 12,
                    seed: 11,
                    ..TrainConfig::paper001()
                },
            ),
            size,
        }
    }

    #[test]
    fn member_seeds_are_distinct_and_member_zero_is_the_base() {
        let c = config(4);
        let seeds: Vec<u64> = (0..4).map(|i| c.member_seed(i)).collect();
        assert_eq!(seeds[0], 11);
        let mut unique = seeds.clone();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), 4, "{seeds:?}");
        // Another base seed shares no member seed with this one.
        let mut other = config(4);
        other.member.train.seed = 12;
        assert!((0..4).all(|i| !seeds.contains(&other.member_seed(i))));
    }

    #[test]
    fn one_member_is_the_single_network_and_prefixes_are_reported() {
        let (x, y) = blobs(3, 12, 30, 4.0, 7);
        // The blobs' centres depend on the seed: validation rows are the same draw.
        let (vx, vy) = (x.clone(), y.clone());
        let mut single = NeuralClassifier::new(config(1).member).unwrap();
        single.fit(&x, &y, 3, Some((&vx, &vy))).unwrap();
        let mut one = SeedEnsemble::new(config(1)).unwrap();
        one.fit(&x, &y, 3, Some((&vx, &vy))).unwrap();
        assert_eq!(
            one.predict_proba(&x).unwrap(),
            single.predict_proba(&x).unwrap()
        );

        let mut three = SeedEnsemble::new(config(3)).unwrap();
        let report = three.fit(&x, &y, 3, Some((&vx, &vy))).unwrap();
        let prefix = prefix_accuracies(&report.notes).expect("the prefix note");
        assert_eq!(prefix.len(), 3);
        assert!((report.validation_accuracy.unwrap() - prefix[2]).abs() < 1e-6);
        // The first prefix is member 0 alone, which is the single network.
        let single_acc = accuracy(&single.predict(&vx).unwrap(), &vy).unwrap();
        assert!(
            (prefix[0] - single_acc).abs() < 1e-6,
            "{prefix:?} {single_acc}"
        );
        let acc = accuracy(&three.predict(&x).unwrap(), &y).unwrap();
        assert!(acc > 0.8, "accuracy {acc}");
        check_fitted("ens", &three, &x);
        // The checkpoint gives identical predictions.
        let back = load_model(&three.save().unwrap()).unwrap();
        assert_eq!(
            back.predict_proba(&x).unwrap(),
            three.predict_proba(&x).unwrap()
        );
        assert_eq!(back.size_bytes(), 3 * single.size_bytes());
    }

    #[test]
    fn bad_configurations_and_unfitted_use_are_clear_errors() {
        let e = SeedEnsemble::new(config(0)).err().unwrap().to_string();
        assert!(e.contains("at least one member"), "{e}");
        let mut bad = config(2);
        bad.member.input = vec![12];
        assert!(SeedEnsemble::new(bad).is_err());
        let m = SeedEnsemble::new(config(2)).unwrap();
        let x = FeatureMatrix::zeros(1, 12);
        assert!(matches!(m.predict_proba(&x), Err(ModelError::NotFitted)));
        assert!(m.save().is_err());
        let (x, y) = blobs(3, 12, 10, 4.0, 7);
        let mut m = SeedEnsemble::new(config(2)).unwrap();
        let e = m.fit(&x, &y, 3, None).unwrap_err().to_string();
        assert!(e.contains("validation set is empty"), "{e}");
    }

    #[test]
    fn prefix_note_parses_back() {
        let notes = vec![
            "member 0 (seed 1): 3 epochs".to_string(),
            format!("{PREFIX_NOTE} 1 0.500000, 2 0.750000"),
        ];
        assert_eq!(prefix_accuracies(&notes), Some(vec![0.5, 0.75]));
        assert_eq!(prefix_accuracies(&notes[..1]), None);
    }
}
