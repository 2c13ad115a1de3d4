//! A [`NeuralClassifier`]'s checkpoint: its configuration, normaliser and burn weights
//! (burnpack bytes, hex-encoded inside the JSON envelope of [`Classifier::save`]), and
//! loading one into a model of the same architecture and input shape.

use std::path::Path;

use burn::module::Module;
use burn::store::ModuleRecord;
use burn::tensor::Bytes;
use serde::{Deserialize, Serialize};

use super::{backend, train, Fitted, Net, NeuralClassifier, NeuralConfig, Normalizer, SAVED_KIND};
use crate::classifier::Classifier;
use crate::error::{ModelError, Result};

/// The checkpoint: configuration, normaliser and burnpack weights (hex).
#[derive(Serialize, Deserialize)]
pub(crate) struct SavedNeural {
    config: NeuralConfig,
    normalizer: Normalizer,
    n_classes: usize,
    weights_burnpack_hex: String,
}

fn hex(bytes: &[u8]) -> String {
    const DIGITS: &[u8; 16] = b"0123456789abcdef";
    let mut s = String::with_capacity(bytes.len() * 2);
    for b in bytes {
        s.push(DIGITS[(b >> 4) as usize] as char);
        s.push(DIGITS[(b & 15) as usize] as char);
    }
    s
}

/// The bytes of `s`'s hex digits; `checkpoint` names the checkpoint in the error.
fn unhex(s: &str, checkpoint: &str) -> Result<Vec<u8>> {
    let bad = || ModelError::Checkpoint {
        checkpoint: checkpoint.to_string(),
        reason: "its weights are not valid hex".into(),
    };
    if !s.len().is_multiple_of(2) {
        return Err(bad());
    }
    s.as_bytes()
        .chunks_exact(2)
        .map(|p| {
            let d = |c: u8| (c as char).to_digit(16).ok_or_else(bad);
            Ok((d(p[0])? * 16 + d(p[1])?) as u8)
        })
        .collect()
}

impl NeuralClassifier {
    /// Writes the checkpoint ([`Classifier::save`]) to `path`, atomically.
    pub fn save_checkpoint(&self, path: &Path) -> Result<()> {
        let bytes = self.save()?;
        terrabench_core::output::write_file_atomic(path, &bytes).map_err(|source| ModelError::Io {
            action: "writing",
            source,
        })
    }

    /// Loads a checkpoint written for this model's architecture and input shape; a
    /// checkpoint of another network or shape is refused with both named.
    pub fn load_checkpoint(&mut self, path: &Path) -> Result<()> {
        let bytes = std::fs::read(path).map_err(|e| ModelError::Io {
            action: "reading",
            source: terrabench_core::Error::io(path, e),
        })?;
        let refused = |reason: String| ModelError::Checkpoint {
            checkpoint: path.display().to_string(),
            reason,
        };
        let not_ours = |e: ModelError| refused(format!("not a terrabench checkpoint: {e}"));
        let envelope = crate::classifier::Envelope::read(&bytes).map_err(not_ours)?;
        if envelope.kind != SAVED_KIND {
            let kind = &envelope.kind;
            return Err(refused(format!(
                "holds a {kind} model, not a neural network"
            )));
        }
        let saved: SavedNeural = envelope.model().map_err(not_ours)?;
        let (a, b) = (&saved.config, &self.config);
        if a.arch != b.arch || a.input != b.input {
            return Err(refused(format!(
                "the checkpoint is {} {:?} with input {:?}; this model is {} {:?} with input {:?}",
                a.name, a.arch, a.input, b.name, b.arch, b.input
            )));
        }
        let observer = self.observer.take();
        *self = Self::from_saved(saved)?;
        self.observer = observer;
        Ok(())
    }

    /// The model a checkpoint holds.
    pub(crate) fn from_saved(saved: SavedNeural) -> Result<Self> {
        let device = backend::inference_device();
        // The placeholder weights (replaced by the record below) come from burn's
        // process-wide generator: drawing them while another thread's seeded fit runs would
        // change that fit's draws (train.rs, "Determinism").
        let net = {
            let _guard = train::TRAIN_LOCK.lock().unwrap_or_else(|e| e.into_inner());
            Net::init(
                &saved.config.arch,
                &saved.config.input,
                saved.n_classes,
                &device,
            )?
        };
        let name = &saved.config.name;
        let refused = |reason: String| ModelError::Checkpoint {
            checkpoint: name.clone(),
            reason,
        };
        let bytes = unhex(&saved.weights_burnpack_hex, name)?;
        let record = ModuleRecord::from_bytes(Bytes::from_bytes_vec(bytes))
            .map_err(|e| refused(format!("weights do not decode: {e}")))?;
        let net = net.try_load_record(record).map_err(|e| {
            refused(format!(
                "weights do not fit {} with input {:?}: {e}",
                saved.config.arch.kind(),
                saved.config.input
            ))
        })?;
        Ok(NeuralClassifier {
            config: saved.config,
            fitted: Some(Fitted::new(saved.normalizer, saved.n_classes, net)?),
            observer: None,
        })
    }

    /// The checkpoint of a fitted model.
    pub(crate) fn saved(&self) -> Result<SavedNeural> {
        let f = self.fitted.as_ref().ok_or(ModelError::NotFitted)?;
        let bytes = f
            .net
            .clone()
            .into_record()
            .into_bytes()
            .map_err(|e| ModelError::Internal(format!("recording the weights: {e}")))?;
        Ok(SavedNeural {
            config: self.config.clone(),
            normalizer: f.normalizer.clone(),
            n_classes: f.n_classes,
            weights_burnpack_hex: hex(&bytes),
        })
    }
}
