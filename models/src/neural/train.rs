//! The one training loop of every net: AdamW, gradient clipping by norm, learning rate
//! reduced on a validation-loss plateau, early stopping with the best-validation weights
//! restored, class-weighted cross-entropy, seeded shuffling.
//!
//! Paper 001's MATLAB options are the reference (Adam, at most 150 epochs, mini-batch 10,
//! validation patience 8, gradient threshold 6, learning-rate drop 0.1); the differences
//! are AdamW's decoupled weight decay and that validation windows come from the split
//! file's validation partitions, never from windows overlapping training ones.
//!
//! Determinism: burn's CPU backend draws initial weights and dropout masks from one
//! process-wide generator, so a fit holds `TRAIN_LOCK` from seeding to the last step:
//! two fits never interleave their draws, and the same seed gives the same weights.
//! Loading a checkpoint (whose placeholder weights are drawn before the record replaces
//! them) takes the lock too. (A consequence: neural fits run one at a time; each uses the
//! backend's own threads.)

use std::sync::Mutex;
use std::time::Instant;

use burn::grad_clipping::GradientClippingConfig;
use burn::module::Module;
use burn::nn::loss::{CrossEntropyLoss, CrossEntropyLossConfig};
use burn::optim::{AdamWConfig, GradientsParams, ModuleOptimizer};
use burn::prelude::*;
use burn::tensor::TensorData;
use serde::{Deserialize, Serialize};

use super::backend;
use super::nets::{Architecture, Net};
use crate::error::{ModelError, Result};
use crate::matrix::argmax;
use crate::progress::{EpochReport, Observer};
use crate::rng::SplitMix64;

/// Serialises neural fits (see the module docs).
pub(crate) static TRAIN_LOCK: Mutex<()> = Mutex::new(());

/// Holds [`TRAIN_LOCK`] for a test that draws from burn's process-wide generator (weights,
/// inputs), which a seeded fit in a parallel test must not share.
#[cfg(test)]
pub(crate) fn test_lock() -> std::sync::MutexGuard<'static, ()> {
    TRAIN_LOCK.lock().unwrap_or_else(|e| e.into_inner())
}

/// Optimiser and stopping rules.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainConfig {
    /// Upper bound on epochs (paper 001: 150).
    pub max_epochs: usize,
    /// Mini-batch size (paper 001: 10).
    pub batch_size: usize,
    /// Initial learning rate.
    pub learning_rate: f64,
    /// AdamW decoupled weight decay.
    pub weight_decay: f32,
    /// Gradient clipping by L2 norm (paper 001: 6).
    pub grad_clip_norm: Option<f32>,
    /// Stop after this many epochs without a lower validation loss (paper 001: 8).
    pub patience: usize,
    /// Multiply the learning rate by `plateau_factor` after this many epochs without a lower
    /// validation loss.
    pub plateau_patience: usize,
    /// Learning-rate drop factor (paper 001: 0.1).
    pub plateau_factor: f64,
    /// Weight the loss by inverse class frequency (mean weight 1).
    pub class_weights: bool,
    /// Seed of weight initialisation, dropout and shuffling.
    pub seed: u64,
    /// Mixup (Zhang et al. 2018): each mini-batch is mixed with a permutation of itself,
    /// `x = λ·x_a + (1 − λ)·x_b`, and the loss is `λ·CE(y_a) + (1 − λ)·CE(y_b)`, with one
    /// `λ ~ Beta(α, α)` per batch; `None` trains on the rows as they are. Absent from the
    /// JSON form when off, so configurations without it keep their hashes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mixup_alpha: Option<f64>,
}

impl TrainConfig {
    /// Paper 001's options with AdamW at 1e-3 and a plateau drop after 4 epochs.
    pub fn paper001() -> Self {
        TrainConfig {
            max_epochs: 150,
            batch_size: 10,
            learning_rate: 1e-3,
            weight_decay: 1e-4,
            grad_clip_norm: Some(6.0),
            patience: 8,
            plateau_patience: 4,
            plateau_factor: 0.1,
            class_weights: true,
            seed: 21,
            mixup_alpha: None,
        }
    }
}

/// Rows for training or evaluation: row-major `n × d`, already normalised.
pub(crate) struct Rows<'a> {
    pub x: &'a [f32],
    pub y: &'a [u16],
    pub d: usize,
}

impl Rows<'_> {
    fn n(&self) -> usize {
        self.y.len()
    }
}

/// A trained net (inference mode) and its history.
pub(crate) struct Trained {
    pub net: Net,
    pub history: Vec<EpochReport>,
    pub best_epoch: usize,
    pub seconds: f64,
}

fn tensor_of(rows: &Rows, idx: &[usize], device: &Device) -> Tensor<2> {
    let mut buf = Vec::with_capacity(idx.len() * rows.d);
    for &i in idx {
        buf.extend_from_slice(&rows.x[i * rows.d..(i + 1) * rows.d]);
    }
    Tensor::from_data(TensorData::new(buf, [idx.len(), rows.d]), device)
}

/// Logits of `x` (`n × d`, normalised) from an inference-mode net, in chunks, on the CPU
/// inference device.
pub(crate) fn logits(net: &Net, x: &[f32], d: usize) -> Result<Vec<f32>> {
    let device = backend::inference_device();
    let n = x.len() / d.max(1);
    let mut out = Vec::new();
    const CHUNK: usize = 512;
    for start in (0..n).step_by(CHUNK) {
        let end = (start + CHUNK).min(n);
        let t = Tensor::<2>::from_data(
            TensorData::new(x[start * d..end * d].to_vec(), [end - start, d]),
            &device,
        );
        let l = net.forward(t).into_data();
        out.extend(l.try_into_vec::<f32>().map_err(|e| {
            ModelError::Numerical(format!("reading logits back from the backend: {e:?}"))
        })?);
    }
    Ok(out)
}

/// Unweighted mean cross-entropy and accuracy of `logits` (`n × k`) against `y`.
pub(crate) fn loss_and_accuracy(logits: &[f32], y: &[u16], k: usize) -> (f64, f64) {
    let (mut loss, mut ok) = (0.0f64, 0usize);
    for (row, &t) in logits.chunks_exact(k).zip(y) {
        let max = row.iter().copied().fold(f32::NEG_INFINITY, f32::max) as f64;
        let lse = max
            + row
                .iter()
                .map(|&v| (v as f64 - max).exp())
                .sum::<f64>()
                .ln();
        loss += lse - row[t as usize] as f64;
        let arg = argmax(row);
        ok += (arg == t as usize) as usize;
    }
    let n = y.len().max(1) as f64;
    (loss / n, ok as f64 / n)
}

fn class_weights(y: &[u16], k: usize) -> Vec<f32> {
    let mut counts = vec![0usize; k];
    for &c in y {
        counts[c as usize] += 1;
    }
    let n = y.len() as f64;
    counts
        .iter()
        .map(|&c| (n / (k as f64 * c.max(1) as f64)) as f32)
        .collect()
}

/// Trains `arch` on `train`, early-stopping on `validation` (non-empty: the caller,
/// [`super::NeuralClassifier`], refuses an empty one with its name in the message).
pub(crate) fn train(
    arch: &Architecture,
    shape: &[usize],
    n_classes: usize,
    train: &Rows,
    validation: &Rows,
    cfg: &TrainConfig,
    observer: Option<&Observer>,
) -> Result<Trained> {
    if cfg.batch_size == 0 {
        return Err(ModelError::parameter("training", "batch_size", 0, "≥ 1"));
    }
    if cfg.max_epochs == 0 {
        return Err(ModelError::parameter("training", "max_epochs", 0, "≥ 1"));
    }
    let started = Instant::now();
    // A poisoned lock only means another fit panicked; the generator is re-seeded below.
    let _guard = TRAIN_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let device = backend::training_device();
    device.seed(cfg.seed);
    let mut net = Net::init(arch, shape, n_classes, &device)?;
    let mut step = Stepper::new(arch, train, n_classes, cfg, device);
    let mut rng = SplitMix64::new(cfg.seed ^ 0x7472_6169_6e21);
    let mut order: Vec<usize> = (0..train.n()).collect();
    let mut schedule = Schedule::new(cfg);
    let mut best_net = net.valid();
    let mut history = Vec::new();
    for epoch in 1..=cfg.max_epochs {
        for i in (1..order.len()).rev() {
            order.swap(i, rng.below(i + 1));
        }
        let (trained, seen) = step.epoch(net, &order, schedule.lr, epoch)?;
        net = trained;
        let inference = net.valid();
        let l = logits(&inference, validation.x, validation.d)?;
        let (val_loss, val_acc) = loss_and_accuracy(&l, validation.y, n_classes);
        let report = EpochReport {
            epoch,
            max_epochs: cfg.max_epochs,
            train_loss: seen.loss_sum / seen.rows.max(1) as f64,
            train_accuracy: seen.correct as f64 / seen.rows.max(1) as f64,
            validation_loss: val_loss,
            validation_accuracy: val_acc,
            learning_rate: schedule.lr,
        };
        if let Some(o) = observer {
            o(&report);
        }
        history.push(report);
        match schedule.after_epoch(epoch, val_loss) {
            Verdict::Best => best_net = inference,
            Verdict::Stop => break,
            Verdict::Continue => {}
        }
    }
    Ok(Trained {
        net: best_net,
        history,
        best_epoch: schedule.best_epoch,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// What an epoch's mini-batches saw (in training mode: dropout on).
struct Seen {
    /// Batch losses times batch sizes (class-weighted when configured).
    loss_sum: f64,
    correct: usize,
    rows: usize,
}

/// The optimiser side of a fit: AdamW with clipping and the (weighted) loss.
struct Stepper<'a> {
    arch: &'a Architecture,
    train: &'a Rows<'a>,
    batch_size: usize,
    optim: ModuleOptimizer,
    ce: CrossEntropyLoss,
    device: Device,
    /// Mixup's α and its own generator (separate from shuffling, so a fit without mixup
    /// keeps its draws).
    mixup: Option<(f64, SplitMix64)>,
}

impl<'a> Stepper<'a> {
    fn new(
        arch: &'a Architecture,
        train: &'a Rows<'a>,
        n_classes: usize,
        cfg: &TrainConfig,
        device: Device,
    ) -> Self {
        let optim = AdamWConfig::new()
            .with_weight_decay(cfg.weight_decay)
            .with_grad_clipping(cfg.grad_clip_norm.map(GradientClippingConfig::Norm))
            .init();
        let weights = cfg.class_weights.then(|| class_weights(train.y, n_classes));
        let ce = CrossEntropyLossConfig::new()
            .with_weights(weights)
            .init(&device);
        Stepper {
            arch,
            train,
            batch_size: cfg.batch_size,
            optim,
            ce,
            device,
            mixup: cfg
                .mixup_alpha
                .map(|a| (a, SplitMix64::new(cfg.seed ^ 0x6d69_7875_7021))),
        }
    }

    /// One pass over the training rows in the mini-batches of `order`, at learning rate
    /// `lr`; an error when the loss stops being finite.
    fn epoch(
        &mut self,
        mut net: Net,
        order: &[usize],
        lr: f64,
        epoch: usize,
    ) -> Result<(Net, Seen)> {
        let train = self.train;
        let mut seen = Seen {
            loss_sum: 0.0,
            correct: 0,
            rows: 0,
        };
        for batch in order.chunks(self.batch_size) {
            // Batch norm needs two rows for batch statistics.
            if batch.len() < 2 {
                continue;
            }
            let x = tensor_of(train, batch, &self.device);
            let targets = |rows: &[usize]| {
                let t: Vec<i64> = rows.iter().map(|&i| train.y[i] as i64).collect();
                Tensor::<1, Int>::from_data(TensorData::new(t, [rows.len()]), &self.device)
            };
            let (out, loss) = match &mut self.mixup {
                None => {
                    let out = net.forward(x);
                    let loss = self.ce.forward(out.clone(), targets(batch));
                    (out, loss)
                }
                Some((alpha, rng)) => {
                    let lambda = beta_symmetric(*alpha, rng);
                    let mut partner = batch.to_vec();
                    for i in (1..partner.len()).rev() {
                        partner.swap(i, rng.below(i + 1));
                    }
                    let xb = tensor_of(train, &partner, &self.device);
                    let mixed = x.mul_scalar(lambda).add(xb.mul_scalar(1.0 - lambda));
                    let out = net.forward(mixed);
                    let loss = self
                        .ce
                        .forward(out.clone(), targets(batch))
                        .mul_scalar(lambda)
                        .add(
                            self.ce
                                .forward(out.clone(), targets(&partner))
                                .mul_scalar(1.0 - lambda),
                        );
                    (out, loss)
                }
            };
            let pred = out.argmax(1).into_data();
            let loss_value: f32 = loss.clone().into_scalar::<f32>();
            if !loss_value.is_finite() {
                return Err(ModelError::Numerical(format!(
                    "{} training loss became {loss_value} in epoch {epoch}",
                    self.arch.kind()
                )));
            }
            seen.loss_sum += loss_value as f64 * batch.len() as f64;
            seen.rows += batch.len();
            if let Ok(p) = pred.try_into_vec::<i64>() {
                seen.correct += p
                    .iter()
                    .zip(batch)
                    .filter(|(p, &i)| **p == train.y[i] as i64)
                    .count();
            }
            let grads = GradientsParams::from_grads(loss.backward(), &net);
            net = self.optim.step(lr, net, grads);
        }
        Ok((net, seen))
    }
}

/// A draw of `Beta(α, α)` by Jöhnk's method (exact for any α > 0; mixup's α is small,
/// where it accepts quickly): `x = u^{1/α}`, `y = v^{1/α}`, accepted when `x + y ≤ 1`,
/// giving `x / (x + y)`.
fn beta_symmetric(alpha: f64, rng: &mut SplitMix64) -> f64 {
    loop {
        let x = rng.next_f64().powf(1.0 / alpha);
        let y = rng.next_f64().powf(1.0 / alpha);
        if x + y <= 1.0 && x + y > 0.0 {
            return x / (x + y);
        }
    }
}

/// What [`Schedule::after_epoch`] decides.
enum Verdict {
    /// A new lowest validation loss: keep this epoch's weights.
    Best,
    /// Out of patience: stop.
    Stop,
    Continue,
}

/// Early stopping and the learning-rate plateau drop, on the validation loss.
struct Schedule {
    lr: f64,
    best_loss: f64,
    best_epoch: usize,
    since_best: usize,
    since_drop: usize,
    patience: usize,
    plateau_patience: usize,
    plateau_factor: f64,
}

impl Schedule {
    fn new(cfg: &TrainConfig) -> Self {
        Schedule {
            lr: cfg.learning_rate,
            best_loss: f64::INFINITY,
            best_epoch: 0,
            since_best: 0,
            since_drop: 0,
            patience: cfg.patience,
            plateau_patience: cfg.plateau_patience,
            plateau_factor: cfg.plateau_factor,
        }
    }

    /// Records `epoch`'s validation loss; drops the learning rate after `plateau_patience`
    /// epochs without a new best.
    fn after_epoch(&mut self, epoch: usize, val_loss: f64) -> Verdict {
        if val_loss < self.best_loss {
            (self.best_loss, self.best_epoch) = (val_loss, epoch);
            self.since_best = 0;
            self.since_drop = 0;
            return Verdict::Best;
        }
        self.since_best += 1;
        self.since_drop += 1;
        if self.since_best >= self.patience {
            return Verdict::Stop;
        }
        if self.since_drop >= self.plateau_patience {
            self.lr *= self.plateau_factor;
            self.since_drop = 0;
        }
        Verdict::Continue
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn beta_draws_are_symmetric_and_concentrate_at_the_ends_for_small_alpha() {
        let mut rng = SplitMix64::new(3);
        let draws: Vec<f64> = (0..20_000).map(|_| beta_symmetric(0.2, &mut rng)).collect();
        assert!(draws.iter().all(|&x| (0.0..=1.0).contains(&x)));
        let mean = draws.iter().sum::<f64>() / draws.len() as f64;
        assert!((mean - 0.5).abs() < 0.01, "mean {mean}");
        // Var of Beta(α, α) = 1 / (4 (2α + 1)) = 0.1786 at α = 0.2.
        let var = draws.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / draws.len() as f64;
        assert!((var - 1.0 / (4.0 * 1.4)).abs() < 0.005, "variance {var}");
    }

    #[test]
    fn mixup_off_leaves_the_configuration_json_as_it_was() {
        let plain = serde_json::to_value(TrainConfig::paper001()).unwrap();
        assert!(plain.get("mixup_alpha").is_none());
        let back: TrainConfig = serde_json::from_value(plain).unwrap();
        assert_eq!(back, TrainConfig::paper001());
        let mixed = TrainConfig {
            mixup_alpha: Some(0.2),
            ..TrainConfig::paper001()
        };
        let json = serde_json::to_value(&mixed).unwrap();
        assert_eq!(json["mixup_alpha"], 0.2);
    }
}
