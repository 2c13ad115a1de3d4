//! The burn networks. Every net reads flat feature rows `[batch, d]` and reshapes them to its
//! own input layout, so one training loop ([`super::train`]) and one record format serve
//! them all.
//!
//! - [`Cnn`]: paper 001 (Vulpi et al., Sec. III-B, Fig. 5): batch norm → Conv2d 3×3 "same"
//!   → ReLU → fully connected → softmax over the multichannel spectrogram
//!   `[Nwind, Nfreq, Nc]` (channels become the convolution's input planes).
//! - [`DeepCnn`]: the same input through a stack of conv 3×3 "same" → batch norm → ReLU
//!   stages (no pooling: the spectrogram is 7 × 11 on Vulpi) before the classifier,
//!   compared with [`Cnn`] on the validation partitions (`docs/results/neural-design.md`, "A deeper
//!   spectrogram CNN").
//! - [`Lstm`]: paper 001's sequence-to-label LSTM (Nh = 15) over `[T, Nc]`, last hidden
//!   state → fully connected.
//! - [`CLstm`]: paper 001's C-LSTM: per time step a convolution over the channel vector
//!   (filters of size Nc, i.e. a 1×1 Conv1d with Nc input planes) → batch norm → ReLU →
//!   LSTM → fully connected.
//! - [`Mlp`]: paper 004 (VAST, Sec. IV) per-modality MLPs (spectral 256-128, IMU 512-256,
//!   dropout 0.25) and the learned-fusion head.
//! - [`ImageCnn`]: a small convolutional net on macro-image tiles `[H, W, 3]`, standing in
//!   for paper 004's ResNet-18 (no pretrained weights are reachable offline).

use burn::nn::conv::{Conv1d, Conv1dConfig, Conv2d, Conv2dConfig};
use burn::nn::pool::{AdaptiveAvgPool2d, AdaptiveAvgPool2dConfig, MaxPool2d, MaxPool2dConfig};
use burn::nn::{
    BatchNorm, BatchNormConfig, Dropout, DropoutConfig, Linear, LinearConfig, PaddingConfig2d, Relu,
};
use burn::prelude::*;

pub use super::architecture::Architecture;
use crate::error::{ModelError, Result};

/// Paper 001's spectrogram CNN.
#[derive(Module, Debug)]
pub struct Cnn {
    pub(super) norm: BatchNorm,
    pub(super) conv: Conv2d,
    relu: Relu,
    dropout: Dropout,
    pub(super) fc: Linear,
    pub(super) shape: [usize; 3],
}

impl Cnn {
    fn new(
        filters: usize,
        dropout: f64,
        [nw, nf, nc]: [usize; 3],
        n_classes: usize,
        device: &Device,
    ) -> Cnn {
        Cnn {
            norm: BatchNormConfig::new(nc).init(device),
            conv: conv3x3([nc, filters], device),
            relu: Relu::new(),
            dropout: DropoutConfig::new(dropout).init(),
            fc: LinearConfig::new(filters * nw * nf, n_classes).init(device),
            shape: [nw, nf, nc],
        }
    }

    fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        let x = planes(x, self.shape);
        let x = self.relu.forward(self.conv.forward(self.norm.forward(x)));
        self.fc.forward(self.dropout.forward(x.flatten::<2>(1, 3)))
    }
}

/// A conv 3×3 "same" layer from `planes[0]` to `planes[1]` planes: the one convolution
/// the spectrogram and image nets build.
fn conv3x3([from, to]: [usize; 2], device: &Device) -> Conv2d {
    Conv2dConfig::new([from, to], [3, 3])
        .with_padding(PaddingConfig2d::Same)
        .init(device)
}

/// One conv 3×3 → BN → ReLU stage of [`DeepCnn`].
#[derive(Module, Debug)]
pub struct ConvBnRelu {
    pub(super) conv: Conv2d,
    pub(super) norm: BatchNorm,
    relu: Relu,
}

impl ConvBnRelu {
    fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        self.relu.forward(self.norm.forward(self.conv.forward(x)))
    }
}

/// [`Cnn`] with a stack of conv → BN → ReLU stages in place of its one convolution.
#[derive(Module, Debug)]
pub struct DeepCnn {
    pub(super) norm: BatchNorm,
    pub(super) stages: Vec<ConvBnRelu>,
    dropout: Dropout,
    pub(super) fc: Linear,
    pub(super) shape: [usize; 3],
}

impl DeepCnn {
    fn new(
        widths: &[usize],
        dropout: f64,
        [nw, nf, nc]: [usize; 3],
        n_classes: usize,
        device: &Device,
    ) -> DeepCnn {
        let mut planes = vec![nc];
        planes.extend(widths);
        let last = *planes.last().expect("input planes");
        DeepCnn {
            norm: BatchNormConfig::new(nc).init(device),
            stages: planes
                .windows(2)
                .map(|p| ConvBnRelu {
                    conv: conv3x3([p[0], p[1]], device),
                    norm: BatchNormConfig::new(p[1]).init(device),
                    relu: Relu::new(),
                })
                .collect(),
            dropout: DropoutConfig::new(dropout).init(),
            fc: LinearConfig::new(last * nw * nf, n_classes).init(device),
            shape: [nw, nf, nc],
        }
    }

    fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        let mut x = self.norm.forward(planes(x, self.shape));
        for s in &self.stages {
            x = s.forward(x);
        }
        self.fc.forward(self.dropout.forward(x.flatten::<2>(1, 3)))
    }
}

/// An LSTM layer with the four gates fused: one input projection `x·Wx + b` (`d_in → 4H`,
/// computed for all steps in one matrix product) and the recurrence over the projections as
/// one backend operation with a handwritten backward pass
/// (`models/src/neural/recurrence.rs`), gate blocks in the order input, forget, cell,
/// output; returns the last hidden state. The same
/// equations as burn's `nn::Lstm` (`c ← σ(f)·c + σ(i)·tanh(g)`, `h ← σ(o)·tanh(c)`, zero
/// initial state) without its per-step tensor operations, whose overhead is what a 25-step
/// recurrence on small batches costs (docs/performance.md, "Neural training speed").
#[derive(Module, Debug)]
pub struct FusedLstm {
    pub(super) input: Linear,
    pub(super) recurrent: Linear,
    pub(super) hidden: usize,
}

impl FusedLstm {
    pub(super) fn new(d_in: usize, hidden: usize, device: &Device) -> FusedLstm {
        FusedLstm {
            input: LinearConfig::new(d_in, 4 * hidden).init(device),
            recurrent: LinearConfig::new(hidden, 4 * hidden)
                .with_bias(false)
                .init(device),
            hidden,
        }
    }

    /// Last hidden state `[B, H]` of `x` `[B, T, d_in]`.
    pub(super) fn forward(&self, x: Tensor<3>) -> Tensor<2> {
        super::recurrence::lstm_last_hidden(self.input.forward(x), self.recurrent.weight.val())
    }

    /// [`FusedLstm::forward`] written with burn's tensor operations, step by step: the
    /// reference the fused operation and its backward pass are tested against.
    #[cfg(test)]
    pub(super) fn forward_composed(&self, x: Tensor<3>) -> Tensor<2> {
        use burn::tensor::activation::sigmoid;
        let [b, t, _] = x.dims();
        let n = self.hidden;
        let device = x.device();
        let xp = self.input.forward(x);
        let mut h = Tensor::<2>::zeros([b, n], &device);
        let mut c = Tensor::<2>::zeros([b, n], &device);
        for s in 0..t {
            let g = xp.clone().narrow(1, s, 1).reshape([b, 4 * n]) + self.recurrent.forward(h);
            let i = sigmoid(g.clone().narrow(1, 0, n));
            let f = sigmoid(g.clone().narrow(1, n, n));
            let cand = g.clone().narrow(1, 2 * n, n).tanh();
            let o = sigmoid(g.narrow(1, 3 * n, n));
            c = f * c + i * cand;
            h = o * c.clone().tanh();
        }
        h
    }
}

/// Paper 001's LSTM (sequence to label).
#[derive(Module, Debug)]
pub struct Lstm {
    pub(super) lstm: FusedLstm,
    pub(super) fc: Linear,
    pub(super) shape: [usize; 2],
}

impl Lstm {
    fn new(hidden: usize, [t, nc]: [usize; 2], n_classes: usize, device: &Device) -> Lstm {
        Lstm {
            lstm: FusedLstm::new(nc, hidden, device),
            fc: LinearConfig::new(hidden, n_classes).init(device),
            shape: [t, nc],
        }
    }

    fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        self.fc.forward(self.lstm.forward(sequences(x, self.shape)))
    }
}

/// Paper 001's C-LSTM.
#[derive(Module, Debug)]
pub struct CLstm {
    pub(super) conv: Conv1d,
    pub(super) norm: BatchNorm,
    relu: Relu,
    pub(super) lstm: FusedLstm,
    pub(super) fc: Linear,
    pub(super) shape: [usize; 2],
}

impl CLstm {
    fn new(
        filters: usize,
        hidden: usize,
        [t, nc]: [usize; 2],
        n_classes: usize,
        device: &Device,
    ) -> CLstm {
        CLstm {
            conv: Conv1dConfig::new(nc, filters, 1).init(device),
            norm: BatchNormConfig::new(filters).init(device),
            relu: Relu::new(),
            lstm: FusedLstm::new(filters, hidden, device),
            fc: LinearConfig::new(hidden, n_classes).init(device),
            shape: [t, nc],
        }
    }

    fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        // [B, T, Nc] → [B, Nc, T]: a 1-wide Conv1d with Nc input planes is, at every step,
        // a filter of size Nc over the channel vector.
        let x = sequences(x, self.shape).swap_dims(1, 2);
        let x = self.relu.forward(self.norm.forward(self.conv.forward(x)));
        self.fc.forward(self.lstm.forward(x.swap_dims(1, 2)))
    }
}

/// Fully connected net with ReLU and dropout between layers.
#[derive(Module, Debug)]
pub struct Mlp {
    layers: Vec<Linear>,
    relu: Relu,
    dropout: Dropout,
}

impl Mlp {
    /// Layers `d_in → hidden… → n_classes`.
    fn new(d_in: usize, hidden: &[usize], dropout: f64, n_classes: usize, device: &Device) -> Mlp {
        let mut widths = vec![d_in];
        widths.extend(hidden);
        widths.push(n_classes);
        Mlp {
            layers: linear_stack(&widths, device),
            relu: Relu::new(),
            dropout: DropoutConfig::new(dropout).init(),
        }
    }

    fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        let last = self.layers.len() - 1;
        let mut x = x;
        for (i, layer) in self.layers.iter().enumerate() {
            x = layer.forward(x);
            if i < last {
                x = self.dropout.forward(self.relu.forward(x));
            }
        }
        x
    }
}

/// See [`Architecture::FusionHead`].
#[derive(Module, Debug)]
pub struct FusionHead {
    mlp: Mlp,
    modalities: usize,
    prior: bool,
}

impl FusionHead {
    /// The head for `modalities` blocks of `n_classes` log-probabilities (`d_in` must be
    /// their product); with the product `prior`, its correction's last layer at zero.
    fn new(
        modalities: usize,
        hidden: &[usize],
        prior: bool,
        d_in: usize,
        n_classes: usize,
        device: &Device,
    ) -> Result<FusionHead> {
        if d_in != modalities * n_classes {
            return Err(ModelError::Internal(format!(
                "fusion head for {modalities} modalities × {n_classes} classes got rows of {d_in}"
            )));
        }
        let mut widths = vec![d_in];
        widths.extend(hidden);
        let last = *widths.last().expect("input width");
        let mut layers = linear_stack(&widths, device);
        let out = LinearConfig::new(last, n_classes);
        layers.push(if prior {
            out.with_initializer(burn::nn::Initializer::Zeros)
                .init(device)
        } else {
            out.init(device)
        });
        Ok(FusionHead {
            mlp: Mlp {
                layers,
                relu: Relu::new(),
                dropout: DropoutConfig::new(0.0).init(),
            },
            modalities,
            prior,
        })
    }

    fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        if !self.prior {
            return self.mlp.forward(x);
        }
        let [b, d] = x.dims();
        let k = d / self.modalities;
        let product = x
            .clone()
            .reshape([b, self.modalities, k])
            .sum_dim(1)
            .reshape([b, k]);
        product + self.mlp.forward(x)
    }
}

/// One conv 3×3 → BN → ReLU → max-pool 2×2 stage of [`ImageCnn`].
#[derive(Module, Debug)]
pub struct ConvStage {
    conv: Conv2d,
    norm: BatchNorm,
    relu: Relu,
    pool: MaxPool2d,
}

/// Small CNN on RGB tiles.
#[derive(Module, Debug)]
pub struct ImageCnn {
    stages: Vec<ConvStage>,
    gap: AdaptiveAvgPool2d,
    dropout: Dropout,
    fc: Linear,
    shape: [usize; 3],
}

impl ImageCnn {
    fn new(
        widths: &[usize],
        dropout: f64,
        [h, w, c]: [usize; 3],
        n_classes: usize,
        device: &Device,
    ) -> ImageCnn {
        let mut planes = vec![c];
        planes.extend(widths);
        ImageCnn {
            stages: planes
                .windows(2)
                .map(|p| ConvStage {
                    conv: conv3x3([p[0], p[1]], device),
                    norm: BatchNormConfig::new(p[1]).init(device),
                    relu: Relu::new(),
                    pool: MaxPool2dConfig::new([2, 2]).init(),
                })
                .collect(),
            gap: AdaptiveAvgPool2dConfig::new([1, 1]).init(),
            dropout: DropoutConfig::new(dropout).init(),
            fc: LinearConfig::new(*planes.last().expect("input planes"), n_classes).init(device),
            shape: [h, w, c],
        }
    }

    fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        let mut x = planes(x, self.shape);
        for s in &self.stages {
            x = s
                .pool
                .forward(s.relu.forward(s.norm.forward(s.conv.forward(x))));
        }
        let x = self.gap.forward(x).flatten::<2>(1, 3);
        self.fc.forward(self.dropout.forward(x))
    }
}

/// Any of the nets: the unit the trainer, the recorder and the classifier handle.
#[derive(Module, Debug)]
#[allow(clippy::large_enum_variant)]
pub enum Net {
    /// [`Cnn`].
    Cnn(Cnn),
    /// [`Lstm`].
    Lstm(Lstm),
    /// [`CLstm`].
    CLstm(CLstm),
    /// [`Mlp`].
    Mlp(Mlp),
    /// [`ImageCnn`].
    ImageCnn(ImageCnn),
    /// [`FusionHead`].
    FusionHead(FusionHead),
    /// [`DeepCnn`] (last, so the records of the earlier variants keep their place).
    DeepCnn(DeepCnn),
}

fn arr<const N: usize>(shape: &[usize]) -> [usize; N] {
    std::array::from_fn(|i| shape[i])
}

/// Flat rows `[B, h·w·c]` holding `[h, w, c]` images (or spectrograms `[Nwind, Nfreq,
/// Nc]`) as convolution planes `[B, c, h, w]`.
fn planes(x: Tensor<2>, [h, w, c]: [usize; 3]) -> Tensor<4> {
    let b = x.dims()[0];
    x.reshape([b, h, w, c]).permute([0, 3, 1, 2])
}

/// Flat rows `[B, t·nc]` as sequences `[B, t, nc]`.
fn sequences(x: Tensor<2>, [t, nc]: [usize; 2]) -> Tensor<3> {
    let b = x.dims()[0];
    x.reshape([b, t, nc])
}

/// Fully connected layers `widths[0] → widths[1] → …`, initialised in order.
fn linear_stack(widths: &[usize], device: &Device) -> Vec<Linear> {
    widths
        .windows(2)
        .map(|w| LinearConfig::new(w[0], w[1]).init(device))
        .collect()
}

impl Net {
    /// A freshly initialised net for rows of `shape` and `n_classes` outputs, with
    /// parameters drawn from the device's (seeded) generator.
    pub fn init(
        arch: &Architecture,
        shape: &[usize],
        n_classes: usize,
        device: &Device,
    ) -> Result<Net> {
        arch.check_input(shape)?;
        let k = n_classes;
        Ok(match arch {
            Architecture::Cnn { filters, dropout } => {
                Net::Cnn(Cnn::new(*filters, *dropout, arr(shape), k, device))
            }
            Architecture::DeepCnn { widths, dropout } => {
                Net::DeepCnn(DeepCnn::new(widths, *dropout, arr(shape), k, device))
            }
            Architecture::Lstm { hidden } => Net::Lstm(Lstm::new(*hidden, arr(shape), k, device)),
            Architecture::CLstm { filters, hidden } => {
                Net::CLstm(CLstm::new(*filters, *hidden, arr(shape), k, device))
            }
            Architecture::Mlp { hidden, dropout } => {
                Net::Mlp(Mlp::new(shape[0], hidden, *dropout, k, device))
            }
            Architecture::FusionHead {
                modalities,
                hidden,
                prior,
            } => Net::FusionHead(FusionHead::new(
                *modalities,
                hidden,
                *prior,
                shape[0],
                k,
                device,
            )?),
            Architecture::ImageCnn { widths, dropout } => {
                Net::ImageCnn(ImageCnn::new(widths, *dropout, arr(shape), k, device))
            }
        })
    }

    /// Logits `[batch, n_classes]` of flat rows `[batch, d]`.
    pub fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        match self {
            Net::Cnn(n) => n.forward(x),
            Net::DeepCnn(n) => n.forward(x),
            Net::Lstm(n) => n.forward(x),
            Net::CLstm(n) => n.forward(x),
            Net::Mlp(n) => n.forward(x),
            Net::ImageCnn(n) => n.forward(x),
            Net::FusionHead(n) => n.forward(x),
        }
    }
}
