//! MultiRocket-Hydra (the combination of Dempster, Schmidt & Webb 2023, "HYDRA", DMKD 37,
//! §5.3, and Tan et al. 2022, "MultiRocket", DMKD 36), as aeon 1.6's
//! `MultiRocketHydraClassifier` builds it with its defaults: the [`crate::hydra`]
//! transform (`k = 8` kernels, `g = 64` groups, at most 8 channels per group) scaled by
//! its [`SparseScaler`], beside the [`crate::multirocket`] transform (`n_kernels =
//! 6250`, 32 dilations at most) standardised (`StandardScaler`: population standard
//! deviation; constant columns, which it maps to 0, dropped), both fitted on the training
//! rows, concatenated, and `RidgeClassifierCV(alphas = logspace(−3, 3, 10))` with α by
//! exact leave-one-out ([`RidgeClassifier`], scikit-learn's GCV) on the concatenation as
//! it is (no further scaling). Seeded by the models' SplitMix64 (aeon's torch and numpy
//! draws are not reproduced: the golden test feeds aeon's parameters in).
//!
//! Rows are one window each, `T × C` time-major, or one univariate series; series shorter
//! than 10 samples are zero-padded at the end (the difference of MultiRocket needs 9).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::classifier::{with_argmax, Classifier, FitInput, FitReport};
use crate::error::{ModelError, Result};
use crate::hydra::{self, SparseScaler};
use crate::matrix::{FeatureMatrix, Matrix};
use crate::minirocket::ridge::{self, RidgeClassifier};
use crate::minirocket::{all_constant, row_shape, series};
use crate::multirocket;
use crate::rng::SplitMix64;
use crate::standardize::Standardizer;

/// Kind tag of a saved MultiRocket-Hydra ([`crate::registry::load_model`]).
pub(crate) const SAVED_KIND: &str = "multirocket-hydra";

/// Shortest series the transforms take (shorter rows are zero-padded).
const MIN_LEN: usize = 10;

/// MultiRocket-Hydra's hyper-parameters (aeon's names).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MultiRocketHydraConfig {
    /// Name in reports.
    pub name: String,
    /// Hydra's kernels per group (`n_kernels`, default 8).
    pub hydra_kernels: usize,
    /// Hydra's groups per dilation (`n_groups`, default 64).
    pub hydra_groups: usize,
    /// Hydra's most channels summed per group (`max_num_channels`, default 8).
    pub hydra_max_channels: usize,
    /// MultiRocket's `n_kernels` (default 6,250: 74 features per kernel).
    pub multirocket_kernels: usize,
    /// MultiRocket's most dilations per kernel (default 32).
    pub max_dilations_per_kernel: usize,
    /// Seed of every draw.
    pub seed: u64,
    /// Row shape `[T, C]` (time-major); `None`: each row is one univariate series.
    pub input: Option<[usize; 2]>,
    /// The ridge's α grid.
    pub alphas: Vec<f64>,
}

impl MultiRocketHydraConfig {
    /// aeon's defaults for rows of shape `input`.
    pub fn default_for(name: &str, input: Option<[usize; 2]>) -> MultiRocketHydraConfig {
        MultiRocketHydraConfig {
            name: name.into(),
            hydra_kernels: 8,
            hydra_groups: 64,
            hydra_max_channels: 8,
            multirocket_kernels: 6_250,
            max_dilations_per_kernel: 32,
            seed: 21,
            input,
            alphas: ridge::default_alphas(),
        }
    }
}

/// The fitted transforms and their scalers: everything between a row and the ridge.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Features {
    /// Series shape `[T, C]` of the rows (before padding).
    pub shape: [usize; 2],
    /// The Hydra transform.
    pub hydra: hydra::Parameters,
    /// Its scaler.
    pub sparse: SparseScaler,
    /// The MultiRocket transform.
    pub multirocket: multirocket::Parameters,
    /// Its standardisation (constant columns dropped).
    pub standard: Standardizer,
}

impl Features {
    /// Fits both transforms and their scalers on `series` (`n` padded series of
    /// `shape`); returns them with the scaled training features.
    fn fit(
        cfg: &MultiRocketHydraConfig,
        shape: [usize; 2],
        s: &[f32],
        n: usize,
    ) -> Result<(Features, FeatureMatrix)> {
        let mut rng = SplitMix64::new(cfg.seed);
        let (t, c) = (shape[0].max(MIN_LEN), shape[1]);
        let (k, g, m) = (cfg.hydra_kernels, cfg.hydra_groups, cfg.hydra_max_channels);
        let hydra = hydra::Parameters::draw(t, c, k, g, m, &mut rng)?;
        let h = FeatureMatrix::new(n, hydra.n_features(), hydra.transform(s)?)?;
        let sparse = SparseScaler::fit(&h)?;
        let (nk, md) = (cfg.multirocket_kernels, cfg.max_dilations_per_kernel);
        let multirocket = multirocket::Parameters::fit(s, t, c, nk, md, &mut rng)?;
        let mr = FeatureMatrix::new(n, multirocket.n_features(), multirocket.transform(s)?)?;
        let standard = Standardizer::fit_population(&mr)?;
        let f = Features {
            shape,
            hydra,
            sparse,
            multirocket,
            standard,
        };
        let x = f.scaled(&h, &mr)?;
        Ok((f, x))
    }

    /// Width of the scaled rows: Hydra's features and MultiRocket's kept ones.
    pub fn width(&self) -> usize {
        self.hydra.n_features() + self.standard.n_out()
    }

    /// The scaled rows of Hydra features `h` and MultiRocket features `mr` side by side.
    fn scaled(&self, h: &FeatureMatrix, mr: &FeatureMatrix) -> Result<FeatureMatrix> {
        let (nh, w) = (self.hydra.n_features(), self.width());
        let st = &self.standard;
        let mut out = vec![0.0f32; h.rows() * w];
        out.par_chunks_mut(w)
            .zip(h.as_slice().par_chunks(nh))
            .zip(mr.as_slice().par_chunks(mr.cols().max(1)))
            .for_each(|((row, hr), mrr)| {
                let (a, b) = row.split_at_mut(nh);
                self.sparse.transform_row(hr, a);
                for (((o, &j), m), s) in b.iter_mut().zip(&st.keep).zip(&st.mean).zip(&st.inv_std) {
                    *o = ((mrr[j] as f64 - m) * s) as f32;
                }
            });
        FeatureMatrix::new(h.rows(), w, out)
    }

    /// Scaled features of rows `x` (`[T, C]` time-major).
    pub fn transform(&self, x: &FeatureMatrix) -> Result<FeatureMatrix> {
        let s = series(x, self.shape, MIN_LEN);
        let h = FeatureMatrix::new(x.rows(), self.hydra.n_features(), self.hydra.transform(&s)?)?;
        let nm = self.multirocket.n_features();
        let mr = FeatureMatrix::new(x.rows(), nm, self.multirocket.transform(&s)?)?;
        self.scaled(&h, &mr)
    }
}

/// What a fit learned.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
struct Fitted {
    /// Row width fitted on.
    n_in: usize,
    features: Features,
    ridge: RidgeClassifier,
}

/// MultiRocket-Hydra + ridge classifier (module docs).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct MultiRocketHydra {
    config: MultiRocketHydraConfig,
    fitted: Option<Fitted>,
}

impl MultiRocketHydra {
    /// An unfitted model.
    pub fn new(config: MultiRocketHydraConfig) -> MultiRocketHydra {
        MultiRocketHydra {
            config,
            fitted: None,
        }
    }

    /// The α the last fit chose by leave-one-out.
    pub fn alpha(&self) -> Option<f64> {
        self.fitted.as_ref().map(|f| f.ridge.alpha)
    }
}

impl Classifier for MultiRocketHydra {
    crate::classifier::described_by_config!(saved as SAVED_KIND);

    fn fit_checked(&mut self, input: FitInput<'_>) -> Result<FitReport> {
        let (train, labels, n_classes) = (input.train(), input.labels(), input.n_classes());
        let shape = row_shape(self.config.input, train.cols(), "MultiRocket-Hydra")?;
        if all_constant(train) {
            return Err(ModelError::ConstantFeatures(train.cols()));
        }
        let cfg = &self.config;
        let s = series(train, shape, MIN_LEN);
        let (features, x) = Features::fit(cfg, shape, &s, train.rows())?;
        drop(s);
        // The blocks are scaled already: the ridge's own scaler only drops constant columns.
        let keep = Standardizer::fit(&x, false)?;
        let ridge = RidgeClassifier::fit_with(&x, labels, n_classes, &cfg.alphas, keep)?;
        let train_pred = ridge.scores(&x)?.argmax_rows();
        let notes = vec![format!(
            "{} Hydra + {} MultiRocket features ({} kept); ridge alpha {:.4} chosen by leave-one-out on {} rows",
            features.hydra.n_features(),
            features.multirocket.n_features(),
            features.standard.n_out(),
            ridge.alpha,
            train.rows()
        )];
        self.fitted = Some(Fitted {
            n_in: train.cols(),
            features,
            ridge,
        });
        let train_accuracy = crate::classifier::accuracy(&train_pred, labels);
        input.report(&*self, train_accuracy, 0, notes)
    }

    fn predict_proba(&self, x: &FeatureMatrix) -> Result<Matrix> {
        let f = self.fitted.as_ref().ok_or(ModelError::NotFitted)?;
        x.check_features(f.n_in, "MultiRocket-Hydra input")?;
        f.ridge.scores(&f.features.transform(x)?)
    }

    fn predict_with_proba(&self, x: &FeatureMatrix) -> Result<(Matrix, Vec<Option<u16>>)> {
        Ok(with_argmax(self.predict_proba(x)?))
    }

    fn size_bytes(&self) -> usize {
        self.fitted.as_ref().map_or(0, |f| {
            let (h, m) = (&f.features.hydra, &f.features.multirocket);
            4 * (h.weights.len() + m.base.biases.len() + m.diff.biases.len())
                + 8 * (h.channels.len() + m.base.channel_indices.len())
                + 8 * (f.features.sparse.mu.len() + 2 * f.features.standard.n_out())
                + f.ridge.size_bytes()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testdata::{check_fitted, normal};

    /// Two classes of 3-channel series: sine bursts at two frequencies in noise.
    fn waves(per: usize, seed: u64) -> (FeatureMatrix, Vec<u16>) {
        let mut rng = SplitMix64::new(seed);
        let (t, c) = (40, 3);
        let (mut data, mut y) = (Vec::new(), Vec::new());
        for class in 0..2u16 {
            for _ in 0..per {
                let phase = rng.next_f64() * 6.3;
                let f = if class == 0 { 0.3 } else { 0.8 };
                for k in 0..t {
                    for ch in 0..c {
                        let v = (f * k as f64 + phase + ch as f64).sin() + 0.3 * normal(&mut rng);
                        data.push(v as f32);
                    }
                }
                y.push(class);
            }
        }
        (FeatureMatrix::new(2 * per, t * c, data).unwrap(), y)
    }

    #[test]
    fn separates_frequencies_and_round_trips() {
        let (x, y) = waves(15, 4);
        let (xt, yt) = waves(8, 5);
        let mut cfg = MultiRocketHydraConfig::default_for("mrh", Some([40, 3]));
        cfg.multirocket_kernels = 840;
        let mut m = MultiRocketHydra::new(cfg.clone());
        let r = m.fit(&x, &y, 2, None).unwrap();
        assert!(r.train_accuracy.unwrap() > 0.95, "{r:?}");
        let acc = crate::classifier::accuracy(&m.predict(&xt).unwrap(), &yt).unwrap();
        assert!(acc > 0.9, "{acc}");
        check_fitted("mrh", &m, &xt);
        let mut again = MultiRocketHydra::new(cfg);
        again.fit(&x, &y, 2, None).unwrap();
        assert_eq!(
            again.predict_proba(&xt).unwrap(),
            m.predict_proba(&xt).unwrap()
        );
        assert!(m.predict(&FeatureMatrix::zeros(1, 119)).is_err());
    }
}
