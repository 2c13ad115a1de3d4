//! A blend of two classifiers whose errors differ, weighted on held-out validation rows
//! (stacked generalisation, Wolpert 1992, with a two-weight combiner; the weights play the
//! part of the temperatures of Guo et al. 2017, "On calibration of modern neural
//! networks", §4.2, one per member).
//!
//! A row is the two members' feature blocks side by side. Both members are fitted on the
//! training rows only (a network stops early on the validation rows, as alone). The
//! combiner scores class `c` as `z_c = a · u_c + b · v_c`, `u` and `v` being the members'
//! outputs on the row ([`Output`]: log-probabilities floored at 1e-6, or raw scores such as
//! a ridge's decision values), and predicts `softmax(z)`. `a, b ≥ 0` minimise the mean
//! multinomial log-loss on the split file's validation rows, which neither member was
//! trained on, so the combiner never sees a member's output on its own training rows (a
//! convex problem in `(a, b)`, solved by cyclic one-dimensional Newton steps projected on
//! `a, b ≥ 0`). `a = 0` or `b = 0` is one member alone, so the choice of member is made
//! there too.
//!
//! The validation accuracy a fit reports is cross-fitted: weights fitted on one half of
//! the validation rows (alternate runs of 20 consecutive rows) classify the other half,
//! and the other way round; the weights kept are those fitted on all of them.

use serde::{Deserialize, Serialize};
use serde_json::value::RawValue;

use crate::classifier::{accuracy, with_argmax, Classifier, FitInput, FitReport};
use crate::error::{ModelError, Result};
use crate::matrix::{argmax, FeatureMatrix, Matrix};
use crate::neural::{require_validation, softmax_rows};
use crate::progress::Observer;

/// Kind tag of a saved blend ([`crate::registry::load_model`]).
pub(crate) const SAVED_KIND: &str = "blend";

/// Floor of a member's probabilities before the log.
const P_FLOOR: f32 = 1e-6;

/// Consecutive validation rows kept together on one side of the cross-fit.
const HALF_RUN: usize = 20;

/// Most sweeps of the weights' coordinate-wise Newton steps.
const MAX_SWEEPS: usize = 200;

/// What a member's `predict_proba` returns, and so how the combiner reads it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Output {
    /// Class probabilities: the combiner reads their logs (floored at 1e-6).
    Probabilities,
    /// Unnormalised class scores (a ridge's decision values): read as they are.
    Scores,
}

/// One member: its name in notes, the width of its feature block, and how its output is read.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MemberConfig {
    /// Name in notes (the member's preset).
    pub name: String,
    /// Width of its block of the row.
    pub width: usize,
    /// What its output is.
    pub output: Output,
}

/// A blend's configuration: its name and its two members, in row-block order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BlendConfig {
    /// Preset name.
    pub name: String,
    /// The two members.
    pub members: [MemberConfig; 2],
}

/// The combiner's weights `(a, b)`, one per member.
pub type Weights = [f64; 2];

/// Two fitted members and the weights fitted on validation (module docs).
pub struct Blend {
    config: BlendConfig,
    members: [Box<dyn Classifier>; 2],
    weights: Option<Weights>,
}

/// The saved form: the configuration, the weights and each member's own saved bytes.
#[derive(Serialize, Deserialize)]
pub(crate) struct SavedBlend {
    config: BlendConfig,
    weights: Weights,
    members: [Box<RawValue>; 2],
}

impl Blend {
    /// A blend of two unfitted `members` (their blocks in `config`'s order).
    pub fn new(config: BlendConfig, members: [Box<dyn Classifier>; 2]) -> Blend {
        Blend {
            config,
            members,
            weights: None,
        }
    }

    /// Restores a saved blend, reading each member with `load` (the model registry).
    pub(crate) fn from_saved(
        saved: SavedBlend,
        load: fn(&[u8]) -> Result<Box<dyn Classifier>>,
    ) -> Result<Blend> {
        let [m0, m1] = &saved.members;
        Ok(Blend {
            config: saved.config,
            members: [load(m0.get().as_bytes())?, load(m1.get().as_bytes())?],
            weights: Some(saved.weights),
        })
    }

    /// The weights the last fit chose.
    pub fn weights(&self) -> Option<Weights> {
        self.weights
    }

    /// Width of a row: both members' blocks.
    fn width(&self) -> usize {
        self.config.members.iter().map(|m| m.width).sum()
    }

    /// Columns of member `m`'s block.
    fn block(&self, x: &FeatureMatrix, m: usize) -> FeatureMatrix {
        let w0 = self.config.members[0].width;
        match m {
            0 => x.select_columns(0, w0),
            _ => x.select_columns(w0, w0 + self.config.members[1].width),
        }
    }

    /// Both members' outputs on `x`, as the combiner reads them.
    fn outputs(&self, x: &FeatureMatrix) -> Result<[Matrix; 2]> {
        x.check_width(self.width())?;
        let read = |m: usize| -> Result<Matrix> {
            let p = self.members[m].predict_proba(&self.block(x, m))?;
            Ok(read_output(p, self.config.members[m].output))
        };
        Ok([read(0)?, read(1)?])
    }
}

/// A member's output as the combiner reads it (see [`Output`]).
fn read_output(mut p: Matrix, output: Output) -> Matrix {
    match output {
        Output::Probabilities => p
            .as_mut_slice()
            .iter_mut()
            .for_each(|v| *v = v.max(P_FLOOR).ln()),
        Output::Scores => {}
    }
    p
}

/// `softmax(a · u + b · v)` row by row.
fn combine(u: &Matrix, v: &Matrix, w: Weights) -> Result<Matrix> {
    let data = u
        .as_slice()
        .iter()
        .zip(v.as_slice())
        .map(|(&a, &b)| (w[0] * a as f64 + w[1] * b as f64) as f32)
        .collect();
    let mut z = Matrix::new(u.rows(), u.cols(), data)?;
    softmax_rows(&mut z);
    Ok(z)
}

/// Mean log-loss of the rows `rows` at weights `w`, with its gradient and the diagonal of
/// its Hessian.
fn loss(f: &[Matrix; 2], y: &[u16], rows: &[usize], w: Weights) -> (f64, [f64; 2], [f64; 2]) {
    let (mut l, mut g, mut h) = (0.0, [0.0; 2], [0.0; 2]);
    let k = f[0].cols();
    let (mut z, mut p) = (vec![0.0f64; k], vec![0.0f64; k]);
    for &r in rows {
        let (u, v) = (f[0].row(r), f[1].row(r));
        for c in 0..k {
            z[c] = w[0] * u[c] as f64 + w[1] * v[c] as f64;
        }
        let max = z.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        for c in 0..k {
            p[c] = (z[c] - max).exp();
        }
        let s: f64 = p.iter().sum();
        p.iter_mut().for_each(|pc| *pc /= s);
        let t = y[r] as usize;
        l += max + s.ln() - z[t];
        for (i, x) in [u, v].into_iter().enumerate() {
            let (mut e, mut e2) = (0.0, 0.0);
            for c in 0..k {
                e += p[c] * x[c] as f64;
                e2 += p[c] * (x[c] as f64).powi(2);
            }
            g[i] += e - x[t] as f64;
            h[i] += e2 - e * e;
        }
    }
    let n = rows.len().max(1) as f64;
    (l / n, g.map(|v| v / n), h.map(|v| v / n))
}

/// The weights `a, b ≥ 0` of least mean log-loss on the rows `rows` (module docs): cyclic
/// projected Newton steps, each halved until the loss does not rise. The loss, gradient
/// and curvature of the accepted point are those the next step starts from.
fn fit_weights(f: &[Matrix; 2], y: &[u16], rows: &[usize]) -> Weights {
    let mut w = [1.0, 1.0];
    let (mut current, mut g, mut h) = loss(f, y, rows, w);
    for _ in 0..MAX_SWEEPS {
        let before = current;
        for i in 0..2 {
            let mut step = if h[i] > 1e-12 { g[i] / h[i] } else { g[i] };
            for _ in 0..40 {
                let mut next = w;
                next[i] = (w[i] - step).max(0.0);
                let at_next = loss(f, y, rows, next);
                if at_next.0 <= current {
                    w = next;
                    (current, g, h) = at_next;
                    break;
                }
                step /= 2.0;
            }
        }
        if before - current <= 1e-12 * before.abs().max(1.0) {
            break;
        }
    }
    w
}

/// Accuracy on the validation rows of weights fitted on the other half (module docs):
/// the halves alternate runs of [`HALF_RUN`] consecutive rows, so that both see every
/// class of rows that come ordered by recording, while overlapping neighbours mostly
/// stay on one side.
fn cross_fitted_accuracy(f: &[Matrix; 2], y: &[u16]) -> Option<f64> {
    let n = y.len();
    let (a, b): (Vec<usize>, Vec<usize>) = (0..n).partition(|r| (r / HALF_RUN).is_multiple_of(2));
    let halves = [a, b];
    let mut decisions = vec![None; n];
    for (fit_on, score) in [(0, 1), (1, 0)] {
        let w = fit_weights(f, y, &halves[fit_on]);
        for &r in &halves[score] {
            let (u, v) = (f[0].row(r), f[1].row(r));
            let z: Vec<f64> = u
                .iter()
                .zip(v)
                .map(|(&a, &b)| w[0] * a as f64 + w[1] * b as f64)
                .collect();
            decisions[r] = (!z.is_empty()).then(|| argmax(&z) as u16);
        }
    }
    accuracy(&decisions, y)
}

impl Classifier for Blend {
    fn name(&self) -> &str {
        &self.config.name
    }

    fn fit_checked(&mut self, input: FitInput<'_>) -> Result<FitReport> {
        let (vx, vy) = require_validation(input.validation(), &self.config.name, "its weights")?;
        if vy.len() <= HALF_RUN {
            return Err(ModelError::InsufficientData(format!(
                "{}: {} validation rows; its weights are cross-fitted on halves of runs of {HALF_RUN} rows, so it needs more than {HALF_RUN}",
                self.config.name,
                vy.len()
            )));
        }
        let (train, n_classes) = (input.train(), input.n_classes());
        train.check_width(self.width())?;
        vx.check_width(self.width())?;
        let mut notes = Vec::new();
        let mut iterations = 0;
        for m in 0..2 {
            let (bx, bv) = (self.block(train, m), self.block(vx, m));
            let validation = Some((&bv, vy));
            let member = &mut self.members[m];
            let report = match input.groups() {
                Some(g) => member.fit_grouped(&bx, input.labels(), g, n_classes, validation),
                None => member.fit(&bx, input.labels(), n_classes, validation),
            }?;
            iterations += report.iterations;
            let name = &self.config.members[m].name;
            notes.extend(report.notes.iter().map(|n| format!("member {name}: {n}")));
            if let Some(a) = report.validation_accuracy {
                notes.push(format!("member {name}: validation accuracy {a:.6}"));
            }
        }
        let f = self.outputs(vx)?;
        let all: Vec<usize> = (0..vy.len()).collect();
        let w = fit_weights(&f, vy, &all);
        let cross = cross_fitted_accuracy(&f, vy);
        notes.push(format!(
            "weights a = {:.6} ({}), b = {:.6} ({}) by least log-loss on {} validation rows; cross-fitted validation accuracy {:.6}",
            w[0],
            self.config.members[0].name,
            w[1],
            self.config.members[1].name,
            vy.len(),
            cross.unwrap_or(f64::NAN)
        ));
        self.weights = Some(w);
        Ok(FitReport {
            train_accuracy: None,
            validation_accuracy: cross,
            iterations,
            fit_seconds: input.elapsed_s(),
            notes,
        })
    }

    fn predict_proba(&self, x: &FeatureMatrix) -> Result<Matrix> {
        let w = self.weights.ok_or(ModelError::NotFitted)?;
        let [u, v] = self.outputs(x)?;
        combine(&u, &v, w)
    }

    fn predict_with_proba(&self, x: &FeatureMatrix) -> Result<(Matrix, Vec<Option<u16>>)> {
        Ok(with_argmax(self.predict_proba(x)?))
    }

    fn save(&self) -> Result<Vec<u8>> {
        let weights = self.weights.ok_or(ModelError::NotFitted)?;
        let raw = |m: usize| -> Result<Box<RawValue>> {
            let bytes = self.members[m].save()?;
            let text = String::from_utf8(bytes)
                .map_err(|e| ModelError::Internal(format!("a saved model is not UTF-8: {e}")))?;
            Ok(RawValue::from_string(text)?)
        };
        crate::classifier::save_tagged(
            SAVED_KIND,
            &SavedBlend {
                config: self.config.clone(),
                weights,
                members: [raw(0)?, raw(1)?],
            },
        )
    }

    fn config(&self) -> serde_json::Value {
        serde_json::json!({
            "blend": self.config,
            "members": [self.members[0].config(), self.members[1].config()],
        })
    }

    fn size_bytes(&self) -> usize {
        self.members.iter().map(|m| m.size_bytes()).sum::<usize>() + 16
    }

    fn observe(&mut self, observer: Observer) {
        for m in &mut self.members {
            m.observe(observer.clone());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    /// Outputs of two members on `n` rows of 3 classes: member 0 right on even rows, member 1
    /// right on rows divisible by 3, each otherwise favouring the next class.
    fn members(n: usize) -> ([Matrix; 2], Vec<u16>) {
        let mut rng = SplitMix64::new(3);
        let y: Vec<u16> = (0..n).map(|_| (rng.next_f64() * 3.0) as u16 % 3).collect();
        let out = |right: &dyn Fn(usize) -> bool, scale: f32| {
            let mut d = vec![0.0f32; n * 3];
            for r in 0..n {
                let c = if right(r) { y[r] } else { (y[r] + 1) % 3 } as usize;
                d[r * 3 + c] = scale;
            }
            Matrix::new(n, 3, d).unwrap()
        };
        ([out(&|r| r % 2 == 0, 1.0), out(&|r| r % 3 == 0, 2.0)], y)
    }

    #[test]
    fn weights_lower_the_loss_and_stay_non_negative() {
        let (f, y) = members(300);
        let all: Vec<usize> = (0..y.len()).collect();
        let w = fit_weights(&f, &y, &all);
        assert!(w.iter().all(|&v| v >= 0.0), "{w:?}");
        let fitted = loss(&f, &y, &all, w).0;
        for probe in [
            [1.0, 1.0],
            [0.0, 0.0],
            [w[0] * 1.1, w[1]],
            [w[0], w[1] * 0.9],
        ] {
            assert!(
                fitted <= loss(&f, &y, &all, probe).0 + 1e-12,
                "{w:?} vs {probe:?}"
            );
        }
        // The better member (right half the time against a third) gets the larger weight.
        assert!(w[0] > w[1], "{w:?}");
    }

    #[test]
    fn a_useless_member_gets_no_weight() {
        let (mut f, y) = members(200);
        // Member 1 always favours the class after the true one.
        let n = y.len();
        let mut d = vec![0.0f32; n * 3];
        for r in 0..n {
            d[r * 3 + (y[r] as usize + 1) % 3] = 1.0;
        }
        f[1] = Matrix::new(n, 3, d).unwrap();
        let w = fit_weights(&f, &y, &(0..n).collect::<Vec<_>>());
        assert_eq!(w[1], 0.0, "{w:?}");
        let p = combine(&f[0], &f[1], w).unwrap();
        for r in p.iter_rows() {
            assert!((r.iter().sum::<f32>() - 1.0).abs() < 1e-5);
        }
    }

    #[test]
    fn cross_fitted_accuracy_scores_each_half_with_the_other_halfs_weights() {
        let (f, y) = members(120);
        let a = cross_fitted_accuracy(&f, &y).unwrap();
        assert!((0.0..=1.0).contains(&a));
        // Member 0 alone is right on every even row: at least half, as the blend must be.
        assert!(a >= 0.5, "{a}");
    }

    /// A blend of two classical presets, each reading two of the four columns.
    fn svm_and_pnn() -> Blend {
        use crate::presets::{Overrides, Preset};
        let member = |p: Preset, output| MemberConfig {
            name: p.name().into(),
            width: 2,
            output,
        };
        let build = |p: Preset| p.build(&[], &Overrides::default()).unwrap();
        let config = BlendConfig {
            name: "blend".into(),
            members: [
                member(Preset::SvmPaper001, Output::Probabilities),
                member(Preset::PnnPaper003, Output::Scores),
            ],
        };
        Blend::new(
            config,
            [build(Preset::SvmPaper001), build(Preset::PnnPaper003)],
        )
    }

    #[test]
    fn fits_on_validation_predicts_and_round_trips() {
        let (all, labels) = crate::testdata::blobs(3, 4, 40, 5.0, 8);
        let (tr, va): (Vec<usize>, Vec<usize>) =
            (0..all.rows()).partition(|r| !r.is_multiple_of(4));
        let (x, vx) = (all.select_rows(&tr), all.select_rows(&va));
        let pick = |rows: &[usize]| rows.iter().map(|&r| labels[r]).collect::<Vec<u16>>();
        let (y, vy) = (pick(&tr), pick(&va));
        let mut m = svm_and_pnn();
        assert!(matches!(
            m.fit(&x, &y, 3, None),
            Err(ModelError::NoValidation { .. })
        ));
        let r = m.fit(&x, &y, 3, Some((&vx, &vy))).unwrap();
        let a = r.validation_accuracy.unwrap();
        assert!(a > 0.8, "{r:?}");
        assert!(r.notes.iter().any(|n| n.contains("weights a =")), "{r:?}");
        let w = m.weights().unwrap();
        assert!(
            w.iter().all(|&v| v >= 0.0) && w.iter().any(|&v| v > 0.0),
            "{w:?}"
        );
        let (_, back) = crate::testdata::check_fitted("blend", &m, &vx);
        assert_eq!(back.predict(&vx).unwrap(), m.predict(&vx).unwrap());
        assert!(matches!(
            m.predict_proba(&FeatureMatrix::zeros(1, 5)),
            Err(ModelError::FeatureLength { .. })
        ));
        assert!(m.size_bytes() > 16);
    }

    #[test]
    fn probabilities_are_read_as_logs_and_scores_as_they_are() {
        let p = Matrix::new(1, 2, vec![0.0, 1.0]).unwrap();
        let logs = read_output(p.clone(), Output::Probabilities);
        assert_eq!(logs.as_slice(), &[P_FLOOR.ln(), 0.0]);
        assert_eq!(read_output(p.clone(), Output::Scores), p);
    }
}
