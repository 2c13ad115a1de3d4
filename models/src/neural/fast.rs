//! Small-batch inference of the recurrent and spectrogram nets without the tensor runtime.
//!
//! A trained LSTM of paper 001 (Nh = 15, 25 steps) is a few tens of thousands of
//! multiply-adds, the spectrogram CNNs a hundred to three hundred thousand; through burn, a
//! window still costs tensor creation, a host round trip per operation and, for the
//! convolutions, an im2col copy and a matrix product sized for batches, whose fixed overhead
//! dominates batch-1 latency (the "per-window latency" of paper 001 Table 3). For rows one
//! at a time, [`FastNet`] runs the same arithmetic on plain `f32` slices with the weights
//! copied out of the trained module; a unit test checks it against burn's forward.
//!
//! - Recurrent nets: gates follow [`FusedLstm`]: `[i f g o] = x·Wx + b + h·Wh`,
//!   `c ← σ(f)·c + σ(i)·tanh(g)`, `h ← σ(o)·tanh(c)`; the recurrence is the training
//!   kernel's, [`recurrence::forward`].
//! - Spectrogram CNNs ([`Cnn`](super::nets::Cnn), [`DeepCnn`](super::nets::DeepCnn)): the
//!   planes stay channel-last as the rows hold them (`[Nwind, Nfreq, Nc]`), each conv 3×3
//!   "same" stage has the batch norm after it folded into its weights, and the fully
//!   connected layer's rows are permuted once from burn's channel-first flattening.
//!
//! Batch norm uses its running statistics; dropout is the identity at inference.

use burn::module::Param;
use burn::nn::{conv::Conv2d, BatchNorm, Linear};
use burn::prelude::*;

use super::nets::{FusedLstm, Net};
use super::recurrence;
use crate::error::{ModelError, Result};

fn to_vec<const D: usize>(t: Tensor<D>) -> Result<Vec<f32>> {
    t.into_data()
        .try_into_vec::<f32>()
        .map_err(|e| ModelError::Numerical(format!("reading weights: {e:?}")))
}

/// A layer's bias, or `n` zeros for a layer without one.
fn bias_or_zeros(bias: &Option<Param<Tensor<1>>>, n: usize) -> Result<Vec<f32>> {
    match bias {
        Some(b) => to_vec(b.val()),
        None => Ok(vec![0.0; n]),
    }
}

/// `y = x·W + b`, `W` row-major `[d_in, d_out]` (burn's in-memory layout).
pub(crate) struct Dense {
    w: Vec<f32>,
    b: Vec<f32>,
    d_out: usize,
}

impl Dense {
    fn new(l: &Linear) -> Result<Dense> {
        let [_, d_out] = l.weight.val().dims();
        Ok(Dense {
            w: to_vec(l.weight.val())?,
            b: bias_or_zeros(&l.bias, d_out)?,
            d_out,
        })
    }

    /// [`Dense::new`] reading its input in another order: input `i` here is input
    /// `source(i)` of `l`.
    fn permuted(l: &Linear, source: impl Fn(usize) -> usize) -> Result<Dense> {
        let d = Dense::new(l)?;
        let w = (0..d.w.len() / d.d_out)
            .flat_map(|i| {
                let row = source(i) * d.d_out;
                &d.w[row..row + d.d_out]
            })
            .copied()
            .collect();
        Ok(Dense { w, ..d })
    }

    /// `out += x·W` (no bias).
    fn mul_add(&self, x: &[f32], out: &mut [f32]) {
        for (xi, wrow) in x.iter().zip(self.w.chunks_exact(self.d_out)) {
            for (o, w) in out.iter_mut().zip(wrow) {
                *o += xi * w;
            }
        }
    }
}

pub(crate) struct FastLstm {
    /// Input projection `[d_in, 4H]` with bias; recurrent weights `[H, 4H]` row-major.
    input: Dense,
    recurrent: Vec<f32>,
    hidden: usize,
}

impl FastLstm {
    fn new(l: &FusedLstm) -> Result<FastLstm> {
        Ok(FastLstm {
            input: Dense::new(&l.input)?,
            recurrent: to_vec(l.recurrent.weight.val())?,
            hidden: l.hidden,
        })
    }

    /// Final hidden state over `steps` rows of `x` (`[steps, d]`): the input projection of
    /// every step, then the training kernel's recurrence ([`recurrence::forward`]).
    fn run(&self, x: &[f32], d: usize) -> Vec<f32> {
        let g4 = 4 * self.hidden;
        let steps = x.len() / d;
        let mut xp = Vec::with_capacity(steps * g4);
        for xt in x.chunks_exact(d) {
            let start = xp.len();
            xp.extend_from_slice(&self.input.b);
            self.input.mul_add(xt, &mut xp[start..]);
        }
        let dims = recurrence::Dims {
            batch: 1,
            steps,
            hidden: self.hidden,
        };
        recurrence::forward(&xp, &self.recurrent, dims, false).0
    }
}

/// Batch norm in inference mode folded to `y = x·scale + shift`.
fn folded_norm(bn: &BatchNorm) -> Result<(Vec<f32>, Vec<f32>)> {
    let (gamma, beta) = (to_vec(bn.gamma.val())?, to_vec(bn.beta.val())?);
    let (mean, var) = (
        to_vec(bn.running_mean.value())?,
        to_vec(bn.running_var.value())?,
    );
    let scale: Vec<f32> = gamma
        .iter()
        .zip(&var)
        .map(|(g, v)| g / (v + bn.epsilon as f32).sqrt())
        .collect();
    let shift = beta
        .iter()
        .zip(&mean)
        .zip(&scale)
        .map(|((b, m), s)| b - m * s)
        .collect();
    Ok((scale, shift))
}

/// Output planes per block of [`Conv3x3`]: one 256-bit register of `f32`.
const LANES: usize = 8;

/// A conv 3×3 "same" layer → affine (a folded batch norm, or none) → ReLU on channel-last
/// planes `[h, w, c_in]` → `[h, w, c_out]`, the affine folded into the weights.
///
/// The output planes are computed [`LANES`] at a time, each block's sums held in a fixed
/// array the compiler keeps in registers; the last block is padded with zero weights.
pub(crate) struct Conv3x3 {
    /// Weights `[blocks, 3, 3, c_in, LANES]`.
    w: Vec<[f32; LANES]>,
    /// Bias per block, `[blocks, LANES]`.
    b: Vec<[f32; LANES]>,
    c_in: usize,
    c_out: usize,
}

impl Conv3x3 {
    /// `conv`, followed by `y = x·scale + shift` per output plane when `norm` is given.
    fn new(conv: &Conv2d, norm: Option<&BatchNorm>) -> Result<Conv3x3> {
        let [c_out, c_in, kh, kw] = conv.weight.val().dims();
        if [kh, kw] != [3, 3] {
            return Err(ModelError::Internal(format!(
                "fast path: expected a 3x3 convolution, got {kh}x{kw}"
            )));
        }
        let (scale, shift) = match norm {
            Some(bn) => folded_norm(bn)?,
            None => (vec![1.0; c_out], vec![0.0; c_out]),
        };
        let bias = bias_or_zeros(&conv.bias, c_out)?;
        // burn's layout is [c_out, c_in, kh, kw].
        let burn_w = to_vec(conv.weight.val())?;
        let blocks = c_out.div_ceil(LANES);
        let mut w = vec![[0.0; LANES]; blocks * 9 * c_in];
        let mut b = vec![[0.0; LANES]; blocks];
        for o in 0..c_out {
            let (blk, lane) = (o / LANES, o % LANES);
            b[blk][lane] = bias[o] * scale[o] + shift[o];
            for i in 0..c_in {
                for k in 0..9 {
                    w[(blk * 9 + k) * c_in + i][lane] = burn_w[(o * c_in + i) * 9 + k] * scale[o];
                }
            }
        }
        Ok(Conv3x3 { w, b, c_in, c_out })
    }

    /// The stage's output planes for input planes `x` of `h × w` positions. Where the CPU
    /// has AVX2 the same code runs compiled for it: the same operations in the same order
    /// per plane (no fused multiply-add), so the result does not depend on the CPU.
    fn forward(&self, x: &[f32], planes: [usize; 2]) -> Vec<f32> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked just above).
            return unsafe { self.forward_avx2(x, planes) };
        }
        self.forward_any(x, planes)
    }

    /// [`Conv3x3::forward_any`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn forward_avx2(&self, x: &[f32], planes: [usize; 2]) -> Vec<f32> {
        self.forward_any(x, planes)
    }

    /// [`Conv3x3::forward`] on any CPU.
    #[inline(always)]
    fn forward_any(&self, x: &[f32], [h, w]: [usize; 2]) -> Vec<f32> {
        let c_in = self.c_in;
        let mut out = vec![0.0; h * w * self.c_out];
        for i in 0..h {
            for j in 0..w {
                let px = &mut out[(i * w + j) * self.c_out..][..self.c_out];
                for (blk, bias) in self.b.iter().enumerate() {
                    let mut acc = *bias;
                    // Taps inside the planes ("same" padding adds zeros, which add nothing).
                    for ii in i.saturating_sub(1)..(i + 2).min(h) {
                        for jj in j.saturating_sub(1)..(j + 2).min(w) {
                            let k = (ii + 1 - i) * 3 + (jj + 1 - j);
                            let xs = &x[(ii * w + jj) * c_in..][..c_in];
                            let ws = &self.w[(blk * 9 + k) * c_in..][..c_in];
                            // Each tap sums into its own array, so the taps' chains of
                            // dependent additions can overlap.
                            let mut tap = [0.0f32; LANES];
                            for (xv, wl) in xs.iter().zip(ws) {
                                for (t, wv) in tap.iter_mut().zip(wl) {
                                    *t += xv * wv;
                                }
                            }
                            for (a, t) in acc.iter_mut().zip(tap) {
                                *a += t;
                            }
                        }
                    }
                    let lanes = &mut px[blk * LANES..(blk * LANES + LANES).min(self.c_out)];
                    for (o, a) in lanes.iter_mut().zip(acc) {
                        *o = a.max(0.0);
                    }
                }
            }
        }
        out
    }
}

/// A net ready for small-batch inference.
pub(crate) enum FastNet {
    Lstm {
        lstm: FastLstm,
        fc: Dense,
        channels: usize,
    },
    CLstm {
        /// Conv weights `[filters, channels]` and bias.
        conv_w: Vec<f32>,
        conv_b: Vec<f32>,
        scale: Vec<f32>,
        shift: Vec<f32>,
        lstm: FastLstm,
        fc: Dense,
        channels: usize,
    },
    /// [`Cnn`](super::nets::Cnn) (one stage, no norm after it) and
    /// [`DeepCnn`](super::nets::DeepCnn).
    Cnn {
        /// The input batch norm, per channel.
        scale: Vec<f32>,
        shift: Vec<f32>,
        stages: Vec<Conv3x3>,
        /// Rows in channel-last order.
        fc: Dense,
        /// `[Nwind, Nfreq]`.
        planes: [usize; 2],
    },
}

impl FastNet {
    /// The fast twin of `net`, for the recurrent and spectrogram nets; `None` for the
    /// others.
    pub(crate) fn from_net(net: &Net) -> Result<Option<FastNet>> {
        Ok(match net {
            Net::Lstm(n) => Some(FastNet::Lstm {
                lstm: FastLstm::new(&n.lstm)?,
                fc: Dense::new(&n.fc)?,
                channels: n.shape[1],
            }),
            Net::CLstm(n) => {
                let (scale, shift) = folded_norm(&n.norm)?;
                Some(FastNet::CLstm {
                    conv_w: to_vec(n.conv.weight.val())?,
                    conv_b: bias_or_zeros(&n.conv.bias, scale.len())?,
                    scale,
                    shift,
                    lstm: FastLstm::new(&n.lstm)?,
                    fc: Dense::new(&n.fc)?,
                    channels: n.shape[1],
                })
            }
            Net::Cnn(n) => Some(FastNet::cnn(
                &n.norm,
                vec![Conv3x3::new(&n.conv, None)?],
                &n.fc,
                n.shape,
            )?),
            Net::DeepCnn(n) => Some(FastNet::cnn(
                &n.norm,
                n.stages
                    .iter()
                    .map(|s| Conv3x3::new(&s.conv, Some(&s.norm)))
                    .collect::<Result<_>>()?,
                &n.fc,
                n.shape,
            )?),
            Net::Mlp(_) | Net::ImageCnn(_) | Net::FusionHead(_) => None,
        })
    }

    fn cnn(
        norm: &BatchNorm,
        stages: Vec<Conv3x3>,
        fc: &Linear,
        [h, w, _]: [usize; 3],
    ) -> Result<FastNet> {
        let (scale, shift) = folded_norm(norm)?;
        let c = stages.last().map_or(scale.len(), |s| s.c_out);
        // burn flattens [c, h, w]; the planes here are [h, w, c].
        let fc = Dense::permuted(fc, |i| (i % c) * h * w + i / c)?;
        Ok(FastNet::Cnn {
            scale,
            shift,
            stages,
            fc,
            planes: [h, w],
        })
    }

    /// Logits of one flat row.
    pub(crate) fn logits(&self, row: &[f32]) -> Vec<f32> {
        let (h, fc) = match self {
            FastNet::Lstm { lstm, fc, channels } => (lstm.run(row, *channels), fc),
            FastNet::CLstm {
                conv_w,
                conv_b,
                scale,
                shift,
                lstm,
                fc,
                channels,
            } => {
                let f = conv_b.len();
                let mut z = Vec::with_capacity(row.len() / channels * f);
                for xt in row.chunks_exact(*channels) {
                    for k in 0..f {
                        let w = &conv_w[k * channels..(k + 1) * channels];
                        let v = conv_b[k] + w.iter().zip(xt).map(|(a, b)| a * b).sum::<f32>();
                        z.push((v * scale[k] + shift[k]).max(0.0));
                    }
                }
                (lstm.run(&z, f), fc)
            }
            FastNet::Cnn {
                scale,
                shift,
                stages,
                fc,
                planes,
            } => {
                let mut x: Vec<f32> = row
                    .chunks_exact(scale.len())
                    .flat_map(|px| px.iter().zip(scale).zip(shift).map(|((v, s), t)| v * s + t))
                    .collect();
                for stage in stages {
                    x = stage.forward(&x, *planes);
                }
                (x, fc)
            }
        };
        let mut out = fc.b.clone();
        fc.mul_add(&h, &mut out);
        out
    }
}

#[cfg(test)]
mod tests {
    use burn::nn::conv::Conv2dConfig;
    use burn::nn::PaddingConfig2d;

    use super::super::train::test_lock;
    use super::*;

    #[test]
    fn conv_is_the_same_on_every_cpu_path() {
        // 11 output planes: one whole block of lanes and one padded.
        let device = super::super::backend::inference_device();
        let conv = {
            let _lock = test_lock();
            Conv2dConfig::new([3, 11], [3, 3])
                .with_padding(PaddingConfig2d::Same)
                .init(&device)
        };
        let c = Conv3x3::new(&conv, None).unwrap();
        let x: Vec<f32> = (0..4 * 5 * 3).map(|i| (i as f32 * 0.37).sin()).collect();
        let out = c.forward(&x, [4, 5]);
        assert_eq!(out.len(), 4 * 5 * 11);
        assert_eq!(out, c.forward_any(&x, [4, 5]));
    }
}
