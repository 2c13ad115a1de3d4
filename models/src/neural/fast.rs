//! Small-batch inference of the recurrent nets without the tensor runtime.
//!
//! A trained LSTM of paper 001 (Nh = 15, 25 steps) is a few tens of thousands of
//! multiply-adds; through burn, a window still costs tensor creation, the input projection,
//! the recurrence operation's host round trip and the classifier, whose fixed overhead
//! dominates batch-1 latency (the "per-window latency" of paper 001 Table 3). For rows one
//! at a time, [`FastNet`] runs the same arithmetic on plain `f32` slices with the weights
//! copied out of the trained module (the recurrence is the training kernel's,
//! [`recurrence::forward`]); a unit test checks it against burn's forward.
//! Gates follow [`FusedLstm`]: `[i f g o] = x·Wx + b + h·Wh`, `c ← σ(f)·c + σ(i)·tanh(g)`,
//! `h ← σ(o)·tanh(c)`; batch norm uses its running statistics.

use burn::nn::{BatchNorm, Linear};
use burn::prelude::*;

use super::nets::{FusedLstm, Net};
use super::recurrence;
use crate::error::{ModelError, Result};

fn to_vec<const D: usize>(t: Tensor<D>) -> Result<Vec<f32>> {
    t.into_data()
        .try_into_vec::<f32>()
        .map_err(|e| ModelError::Numerical(format!("reading weights: {e:?}")))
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
            b: match &l.bias {
                Some(b) => to_vec(b.val())?,
                None => vec![0.0; d_out],
            },
            d_out,
        })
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

/// A recurrent net ready for small-batch inference.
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
}

impl FastNet {
    /// The fast twin of `net`, for the recurrent nets; `None` for the others.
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
                    conv_b: match &n.conv.bias {
                        Some(b) => to_vec(b.val())?,
                        None => vec![0.0; scale.len()],
                    },
                    scale,
                    shift,
                    lstm: FastLstm::new(&n.lstm)?,
                    fc: Dense::new(&n.fc)?,
                    channels: n.shape[1],
                })
            }
            _ => None,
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
        };
        let mut out = fc.b.clone();
        fc.mul_add(&h, &mut out);
        out
    }
}
