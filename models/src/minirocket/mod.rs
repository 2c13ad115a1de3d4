//! MiniRocket (Dempster, Schmidt & Webb 2021, "MINIROCKET: A Very Fast (Almost)
//! Deterministic Transform for Time Series Classification", KDD): the time-series
//! community's default baseline, as aeon 1.6's `MiniRocket` computes it for multivariate
//! series ([`kernels`]: the 84 fixed kernels, dilations, random channel combinations;
//! [`transform`]: convolutions, quantile biases, PPV features), followed by the
//! practitioner's default classifier, `StandardScaler` + `RidgeClassifierCV(alphas =
//! logspace(−3, 3, 10))` with exact leave-one-out ([`ridge`]). Seeded by the models'
//! SplitMix64, so a fit is a function of its rows and seed (aeon's numpy draws are not
//! reproduced: `tests/testsuite/golden/minirocket.rs` feeds aeon's fitted parameters in instead).
//!
//! Rows are one window each, `T × C` time-major (`[T, C]`, as the `imu-clock-sequence`
//! features lay them out), or, without a shape, one univariate series of the row's
//! length. Series shorter than 9 samples are zero-padded at the end to 9 (aeon refuses
//! them and advises exactly that padding).

pub mod kernels;
pub mod ridge;
pub mod transform;

use serde::{Deserialize, Serialize};

use crate::classifier::{with_argmax, Classifier, FitInput, FitReport};
use crate::error::{ModelError, Result};
use crate::matrix::{FeatureMatrix, Matrix};
use crate::rng::SplitMix64;
use kernels::{Parameters, KERNEL_LEN};
use ridge::RidgeClassifier;

/// Kind tag of a saved MiniRocket ([`crate::registry::load_model`]).
pub(crate) const SAVED_KIND: &str = "minirocket";

/// MiniRocket's hyper-parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MiniRocketConfig {
    /// Name in reports.
    pub name: String,
    /// Features requested (aeon's `n_kernels`, default 10,000: 9,996 used, a multiple
    /// of 84).
    pub num_features: usize,
    /// Most dilations per kernel (aeon's default 32).
    pub max_dilations_per_kernel: usize,
    /// Seed of the channel combinations and of the series the biases come from.
    pub seed: u64,
    /// Row shape `[T, C]` (time-major); `None`: each row is one univariate series.
    pub input: Option<[usize; 2]>,
    /// The ridge's α grid.
    pub alphas: Vec<f64>,
}

impl MiniRocketConfig {
    /// aeon's defaults with the default ridge grid, for rows of shape `input`.
    pub fn default_for(name: &str, input: Option<[usize; 2]>) -> MiniRocketConfig {
        MiniRocketConfig {
            name: name.into(),
            num_features: 10_000,
            max_dilations_per_kernel: 32,
            seed: 21,
            input,
            alphas: ridge::default_alphas(),
        }
    }
}

/// What a fit learned.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
struct Fitted {
    /// Row width fitted on.
    n_in: usize,
    /// Series shape `[T, C]` of the rows (before padding).
    shape: [usize; 2],
    params: Parameters,
    ridge: RidgeClassifier,
}

/// MiniRocket + ridge classifier (module docs).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct MiniRocket {
    config: MiniRocketConfig,
    fitted: Option<Fitted>,
}

impl MiniRocket {
    /// An unfitted model.
    pub fn new(config: MiniRocketConfig) -> MiniRocket {
        MiniRocket {
            config,
            fitted: None,
        }
    }

    /// The α the last fit chose by leave-one-out.
    pub fn alpha(&self) -> Option<f64> {
        self.fitted.as_ref().map(|f| f.ridge.alpha)
    }
}

/// Series shape `[T, C]` of rows `d` wide under the configured shape `input` (`None`:
/// one univariate series per row); `model` names the model in the error.
pub(crate) fn row_shape(input: Option<[usize; 2]>, d: usize, model: &str) -> Result<[usize; 2]> {
    match input {
        None => Ok([d, 1]),
        Some([t, c]) if t * c == d && t > 0 => Ok([t, c]),
        Some(s) => Err(ModelError::input(format!(
            "{model} configured for rows of shape {s:?}, got rows of {d} values"
        ))),
    }
}

/// Rows of `x` (`[T, C]` time-major) as channel-major series, zero-padded at the end to
/// at least `min_len` samples.
pub(crate) fn series(x: &FeatureMatrix, [t, c]: [usize; 2], min_len: usize) -> Vec<f32> {
    let tp = t.max(min_len);
    let mut out = vec![0.0f32; x.rows() * c * tp];
    for (row, s) in x.iter_rows().zip(out.chunks_exact_mut(c * tp)) {
        for (k, sample) in row.chunks_exact(c).enumerate() {
            for (ch, &v) in sample.iter().enumerate() {
                s[ch * tp + k] = v;
            }
        }
    }
    out
}

/// Whether every column of `x` is constant (all windows alike: nothing to learn).
pub(crate) fn all_constant(x: &FeatureMatrix) -> bool {
    let first = x.row(0);
    x.iter_rows().all(|r| r == first)
}

impl Classifier for MiniRocket {
    crate::classifier::described_by_config!(saved as SAVED_KIND);

    fn fit_checked(&mut self, input: FitInput<'_>) -> Result<FitReport> {
        let (train, labels, n_classes) = (input.train(), input.labels(), input.n_classes());
        let shape = row_shape(self.config.input, train.cols(), "MiniRocket")?;
        if all_constant(train) {
            return Err(ModelError::ConstantFeatures(train.cols()));
        }
        let cfg = &self.config;
        let mut rng = SplitMix64::new(cfg.seed);
        let (t, c) = (shape[0].max(KERNEL_LEN), shape[1]);
        let nf = cfg.num_features.max(kernels::N_KERNELS);
        let mut params = Parameters::draw(t, c, nf, cfg.max_dilations_per_kernel, &mut rng)?;
        let s = series(train, shape, KERNEL_LEN);
        transform::fit_biases(&mut params, &s, &mut rng)?;
        let features = transform::transform(&params, &s)?;
        let features = FeatureMatrix::new(train.rows(), params.n_features(), features)?;
        let ridge = RidgeClassifier::fit(&features, labels, n_classes, &cfg.alphas)?;
        let train_pred = ridge.scores(&features)?.argmax_rows();
        let notes = vec![format!(
            "{} features, {} dilations; ridge alpha {:.4} chosen by leave-one-out on {} rows",
            params.n_features(),
            params.dilations.len(),
            ridge.alpha,
            train.rows()
        )];
        self.fitted = Some(Fitted {
            n_in: train.cols(),
            shape,
            params,
            ridge,
        });
        let train_accuracy = crate::classifier::accuracy(&train_pred, labels);
        input.report(&*self, train_accuracy, 0, notes)
    }

    fn predict_proba(&self, x: &FeatureMatrix) -> Result<Matrix> {
        let f = self.fitted.as_ref().ok_or(ModelError::NotFitted)?;
        x.check_features(f.n_in, "MiniRocket input")?;
        let features = transform::transform(&f.params, &series(x, f.shape, KERNEL_LEN))?;
        let features = FeatureMatrix::new(x.rows(), f.params.n_features(), features)?;
        f.ridge.scores(&features)
    }

    fn predict_with_proba(&self, x: &FeatureMatrix) -> Result<(Matrix, Vec<Option<u16>>)> {
        Ok(with_argmax(self.predict_proba(x)?))
    }

    fn size_bytes(&self) -> usize {
        self.fitted.as_ref().map_or(0, |f| {
            4 * f.params.biases.len()
                + 8 * (f.params.channel_indices.len() + f.params.channels_per_combination.len())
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
                for k in 0..t {
                    for ch in 0..c {
                        let f = if class == 0 { 0.3 } else { 0.8 };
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
        let (x, y) = waves(20, 4);
        let (xt, yt) = waves(10, 5);
        let mut m = MiniRocket::new(MiniRocketConfig::default_for("mr", Some([40, 3])));
        let r = m.fit(&x, &y, 2, None).unwrap();
        assert!(r.train_accuracy.unwrap() > 0.95, "{r:?}");
        let acc = crate::classifier::accuracy(&m.predict(&xt).unwrap(), &yt).unwrap();
        assert!(acc > 0.9, "{acc}");
        check_fitted("mr", &m, &xt);
        let mut again = MiniRocket::new(MiniRocketConfig::default_for("mr", Some([40, 3])));
        again.fit(&x, &y, 2, None).unwrap();
        assert_eq!(
            again.predict_proba(&xt).unwrap(),
            m.predict_proba(&xt).unwrap()
        );
        assert!(m.predict(&FeatureMatrix::zeros(1, 119)).is_err());
    }
}
