//! # terrabench-models
//!
//! Feature extractors and classical classifiers: the stage after windows.
//!
//! - [`features`]: pure functions over borrowed channel slices (one `&[f32]` per channel,
//!   native rate), one module per extractor, each citing its paper and equation;
//! - [`Classifier`]: the interface every model implements (fit, predict probabilities,
//!   save/load, size), shared with the neural models;
//! - [`svm`], [`pnn`], [`mixture`]: SMO support vector machines (papers 000, 001), the
//!   probabilistic neural network (paper 003), Gaussian mixtures and HMMs (paper 000),
//!   and [`self_supervised`]: paper 000's visual SVM trained on the clusters' labels;
//! - [`segmentation`]: paper 002's colour clustering of terrain images (SLIC, DBSCAN over
//!   superpixels, unique renumbering) and per-class traversal costs;
//! - [`minirocket`]: MiniRocket + ridge, the time-series classification baseline, and
//!   [`mr_hydra`]: MultiRocket-Hydra + ridge ([`hydra`], [`multirocket`]: its transforms);
//! - [`presets`]: the named configurations the benchmarks run ([`presets::Preset`]:
//!   `svm-paper001`, `cnn`, ...), and [`registry`]: every saved model kind, for
//!   [`load_model`].
//!
//! ```
//! use terrabench_models::presets::{Overrides, Preset};
//! use terrabench_models::FeatureMatrix;
//! let x = FeatureMatrix::new(4, 1, vec![0.0, 0.1, 1.0, 1.1]).unwrap();
//! let preset: Preset = "svm-paper001".parse().unwrap();
//! let mut svm = preset.build(&[], &Overrides::default()).unwrap();
//! svm.fit(&x, &[0, 0, 1, 1], 2, None).unwrap();
//! let p = svm.predict_proba(&x).unwrap();
//! assert_eq!((p.rows(), p.cols()), (4, 2));
//! ```

pub mod blend;
pub mod classes;
pub mod classifier;
pub mod error;
pub mod features;
pub mod hydra;
pub mod matrix;
pub mod minirocket;
pub mod mixture;
pub mod mr_hydra;
pub mod multirocket;
pub mod neural;
pub mod pnn;
pub mod presets;
pub mod progress;
pub mod registry;
pub mod rng;
pub mod segmentation;
pub mod self_supervised;
pub mod standardize;
pub mod svm;

pub use classes::ClassMap;
pub use classifier::{Classifier, FitInput, FitReport, Predictions};
pub use error::{ModelError, Result};
pub use matrix::{FeatureMatrix, Matrix};
pub use registry::load_model;

#[cfg(test)]
pub(crate) mod testdata {
    //! Seeded synthetic data for unit tests.
    use crate::classifier::Classifier;
    use crate::matrix::{FeatureMatrix, Matrix};
    use crate::neural::{Architecture, NeuralConfig, Normalization, TrainConfig};
    use crate::rng::SplitMix64;

    /// Standard normal by Box–Muller.
    pub fn normal(rng: &mut SplitMix64) -> f64 {
        rng.normal()
    }

    /// `k` Gaussian blobs in `d` dimensions, `per` rows each, centres `spread` apart,
    /// rows in class order.
    pub fn blobs(
        k: usize,
        d: usize,
        per: usize,
        spread: f64,
        seed: u64,
    ) -> (FeatureMatrix, Vec<u16>) {
        let mut rng = SplitMix64::new(seed);
        let centres: Vec<f64> = (0..k * d).map(|_| normal(&mut rng) * spread).collect();
        let mut data = Vec::new();
        let mut y = Vec::new();
        for c in 0..k {
            for _ in 0..per {
                for j in 0..d {
                    data.push((centres[c * d + j] + normal(&mut rng)) as f32);
                }
                y.push(c as u16);
            }
        }
        (FeatureMatrix::new(k * per, d, data).unwrap(), y)
    }

    /// A 4-filter CNN without dropout on `2 × 3 × 2` rows (per-channel normalization),
    /// trained as `train`: the small network of the neural unit tests.
    pub fn small_cnn(name: &str, train: TrainConfig) -> NeuralConfig {
        NeuralConfig {
            name: name.into(),
            arch: Architecture::Cnn {
                filters: 4,
                dropout: 0.0,
            },
            input: vec![2, 3, 2],
            normalization: Normalization::PerChannel,
            train,
        }
    }

    /// Checks what every fitted model promises on rows `x`: probability rows sum to 1, the
    /// saved model loads under its name with the same probabilities, and one pass
    /// ([`Classifier::predict_with_proba`]) gives what the two methods give. Returns the
    /// probabilities and the reloaded model.
    pub fn check_fitted(
        name: &str,
        m: &dyn Classifier,
        x: &FeatureMatrix,
    ) -> (Matrix, Box<dyn Classifier>) {
        let p = m.predict_proba(x).unwrap();
        for row in p.iter_rows() {
            assert!(
                (row.iter().sum::<f32>() - 1.0).abs() < 1e-4,
                "{name}: {row:?}"
            );
        }
        let back = crate::load_model(&m.save().unwrap()).unwrap();
        assert_eq!(back.name(), name);
        assert_eq!(back.predict_proba(x).unwrap(), p, "{name}");
        let both = (p.clone(), m.predict(x).unwrap());
        assert_eq!(m.predict_with_proba(x).unwrap(), both, "{name}");
        (p, back)
    }
}
