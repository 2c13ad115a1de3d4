//! The serialisable description of a network ([`Architecture`]): which net of
//! [`super::nets`], with its size parameters, saved with every checkpoint, and the input
//! shapes each one reads.

use serde::{Deserialize, Serialize};

use crate::error::{ModelError, Result};

/// Which network, with its size parameters (serialised with every checkpoint).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "net", rename_all = "kebab-case")]
pub enum Architecture {
    /// Spectrogram CNN; input `[n_wind, n_freq, n_channels]`.
    Cnn {
        /// Convolution filters (paper 001: 5).
        filters: usize,
        /// Dropout before the fully connected layer (0 = none, as in the paper).
        dropout: f64,
    },
    /// Spectrogram CNN of several conv stages; input `[n_wind, n_freq, n_channels]`.
    DeepCnn {
        /// Output planes of each conv 3×3 → BN → ReLU stage.
        widths: Vec<usize>,
        /// Dropout before the fully connected layer.
        dropout: f64,
    },
    /// LSTM; input `[steps, n_channels]`.
    Lstm {
        /// Hidden units Nh (paper 001: 15).
        hidden: usize,
    },
    /// C-LSTM; input `[steps, n_channels]`.
    CLstm {
        /// Filters of size Nc applied at every step (paper 001: 5).
        filters: usize,
        /// LSTM hidden units (paper 001: 15).
        hidden: usize,
    },
    /// Multi-layer perceptron; input `[d]`.
    Mlp {
        /// Hidden layer widths.
        hidden: Vec<usize>,
        /// Dropout after each hidden layer.
        dropout: f64,
    },
    /// Learned-fusion head; input `[modalities · classes]` (concatenated per-modality
    /// log-probabilities): logits = `Σ_m log p_m` (the product of experts, paper 004 eq. 6)
    /// plus an MLP's correction whose last layer starts at zero, so training starts from
    /// product fusion and learns where to depart from it. Inputs are not standardised.
    FusionHead {
        /// Number of modalities concatenated.
        modalities: usize,
        /// Hidden layer widths of the correction MLP.
        hidden: Vec<usize>,
        /// Start at the product of experts: output `Σ log p` plus the MLP, whose last
        /// layer starts at zero; `false`: the MLP alone, initialised as usual.
        #[serde(default = "product_prior")]
        prior: bool,
    },
    /// Small image CNN; input `[height, width, 3]`.
    ImageCnn {
        /// Output planes of each conv 3×3 → BN → ReLU → max-pool 2×2 stage.
        widths: Vec<usize>,
        /// Dropout before the classifier.
        dropout: f64,
    },
}

fn product_prior() -> bool {
    true
}

impl Architecture {
    /// The rank of the row shape this net reads (3 for the CNN, 2 for the recurrent nets, 1
    /// for the MLP, 3 for images).
    pub fn input_rank(&self) -> usize {
        match self {
            Architecture::Cnn { .. }
            | Architecture::DeepCnn { .. }
            | Architecture::ImageCnn { .. } => 3,
            Architecture::Lstm { .. } | Architecture::CLstm { .. } => 2,
            Architecture::Mlp { .. } | Architecture::FusionHead { .. } => 1,
        }
    }

    /// Short name for messages.
    pub fn kind(&self) -> &'static str {
        match self {
            Architecture::Cnn { .. } => "cnn",
            Architecture::DeepCnn { .. } => "deep-cnn",
            Architecture::Lstm { .. } => "lstm",
            Architecture::CLstm { .. } => "clstm",
            Architecture::Mlp { .. } => "mlp",
            Architecture::FusionHead { .. } => "fusion-head",
            Architecture::ImageCnn { .. } => "image-cnn",
        }
    }

    /// Checks `shape` against the net; the error says what the net expects.
    pub fn check_input(&self, shape: &[usize]) -> Result<()> {
        if shape.len() != self.input_rank() || shape.contains(&0) {
            let allowed = format!("a shape of rank {} without zeros", self.input_rank());
            return Err(ModelError::parameter(self.kind(), "input", shape, allowed));
        }
        if let Architecture::DeepCnn { widths, .. } = self {
            if widths.is_empty() || widths.contains(&0) {
                let allowed = "one or more stages of at least one plane";
                return Err(ModelError::parameter("deep-cnn", "widths", widths, allowed));
            }
        }
        if let Architecture::ImageCnn { widths, .. } = self {
            let shrink = 1usize << widths.len();
            if shape[2] != 3 || shape[0] < shrink || shape[1] < shrink {
                let allowed = format!("[h, w, 3] with h, w ≥ {shrink}");
                return Err(ModelError::parameter("image-cnn", "input", shape, allowed));
            }
        }
        Ok(())
    }
}
