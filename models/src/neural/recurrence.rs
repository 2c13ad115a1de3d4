//! The LSTM recurrence as one fused operation with a handwritten backward pass.
//!
//! Paper 001's recurrent nets (Vulpi et al., Sec. III-C) run a 15-unit LSTM over 25 steps on
//! batches of 10 windows: a few thousand multiply-adds per step, so as tensor operations
//! (a projection, four gate slices, five activations and four products per step, forward
//! and backward) the per-operation overhead of the runtime is nearly all of the training
//! time (docs/performance.md, "Neural training speed"). Here the whole recurrence is one
//! operation of the backend, `h_T = lstm(xp, Wh)`, computed on `f32` slices:
//!
//! - forward: with `[i f g o]ₜ = xpₜ + hₜ₋₁·Wh` (the input projection `xpₜ = xₜ·Wx + b` is an
//!   ordinary, differentiable linear layer computed for all steps at once),
//!   `cₜ = σ(f)·cₜ₋₁ + σ(i)·tanh(g)`, `hₜ = σ(o)·tanh(cₜ)`, `h₀ = c₀ = 0` — the equations of
//!   burn's `nn::Lstm`;
//! - backward: back-propagation through time over the gate activations and cell states the
//!   forward pass recorded (its [`Tape`]), giving `∂L/∂xp` and `∂L/∂Wh` from `∂L/∂h_T`.
//!
//! The backend hook is a burn backend extension ([`LstmBackend`]): every backend this crate
//! builds runs the same host kernel, and `Autodiff<B>` records the tape and registers the
//! backward step. A unit test checks both passes against the same net written with burn's
//! tensor operations (autodiff through the composed ops), and the batch-1 inference path
//! ([`super::fast`]) calls [`forward`] directly.

use std::sync::Arc;

use burn::backend::autodiff::checkpoint::base::Checkpointer;
use burn::backend::autodiff::checkpoint::strategy::CheckpointStrategy;
use burn::backend::autodiff::grads::Gradients;
use burn::backend::autodiff::ops::{Backward, Ops, OpsKind};
use burn::backend::tensor::FloatTensor;
use burn::backend::{backend_extension, Autodiff, Backend, Dispatch, Flex, TensorMetadata};
use burn::prelude::*;
use burn::tensor::read_sync;

/// Sizes of one recurrence: `batch` sequences of `steps` steps, `hidden` units.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Dims {
    pub batch: usize,
    pub steps: usize,
    pub hidden: usize,
}

/// What the forward pass keeps for the backward pass: the gate activations
/// `[σ(i) σ(f) tanh(g) σ(o)]` per step `[steps, batch, 4H]`, the cell and hidden states
/// `[steps + 1, batch, H]` (index 0 is the zero initial state) and the recurrent weights.
#[derive(Debug)]
pub(crate) struct Tape {
    dims: Dims,
    gates: Vec<f32>,
    cells: Vec<f32>,
    hiddens: Vec<f32>,
    wh: Vec<f32>,
}

fn sigmoid(v: f32) -> f32 {
    1.0 / (1.0 + (-v).exp())
}

/// Runs the recurrence over `xp` (`[batch, steps, 4H]`, row-major) with recurrent weights
/// `wh` (`[H, 4H]`) and returns the last hidden state `[batch, H]`; with `record`, also the
/// [`Tape`] for [`backward`].
pub(crate) fn forward(
    xp: &[f32],
    wh: &[f32],
    dims: Dims,
    record: bool,
) -> (Vec<f32>, Option<Tape>) {
    let Dims {
        batch,
        steps,
        hidden: n,
    } = dims;
    let g4 = 4 * n;
    debug_assert_eq!(xp.len(), batch * steps * g4);
    debug_assert_eq!(wh.len(), n * g4);
    let state = batch * n;
    let (mut gates, mut cells, mut hiddens) = if record {
        (
            vec![0.0f32; steps * batch * g4],
            vec![0.0f32; (steps + 1) * state],
            vec![0.0f32; (steps + 1) * state],
        )
    } else {
        (Vec::new(), Vec::new(), Vec::new())
    };
    let (mut h, mut c) = (vec![0.0f32; state], vec![0.0f32; state]);
    let mut g = vec![0.0f32; g4];
    for t in 0..steps {
        for b in 0..batch {
            let row = (b * steps + t) * g4;
            g.copy_from_slice(&xp[row..row + g4]);
            for (hk, wrow) in h[b * n..(b + 1) * n].iter().zip(wh.chunks_exact(g4)) {
                for (gj, w) in g.iter_mut().zip(wrow) {
                    *gj += hk * w;
                }
            }
            for j in 0..n {
                g[j] = sigmoid(g[j]);
                g[n + j] = sigmoid(g[n + j]);
                g[2 * n + j] = g[2 * n + j].tanh();
                g[3 * n + j] = sigmoid(g[3 * n + j]);
                let cj = g[n + j] * c[b * n + j] + g[j] * g[2 * n + j];
                c[b * n + j] = cj;
                h[b * n + j] = g[3 * n + j] * cj.tanh();
            }
            if record {
                gates[(t * batch + b) * g4..(t * batch + b + 1) * g4].copy_from_slice(&g);
            }
        }
        if record {
            cells[(t + 1) * state..(t + 2) * state].copy_from_slice(&c);
            hiddens[(t + 1) * state..(t + 2) * state].copy_from_slice(&h);
        }
    }
    let tape = record.then(|| Tape {
        dims,
        gates,
        cells,
        hiddens,
        wh: wh.to_vec(),
    });
    (h, tape)
}

/// Back-propagation through time: from `∂L/∂h_T` (`[batch, H]`) to `∂L/∂xp`
/// (`[batch, steps, 4H]`) and `∂L/∂Wh` (`[H, 4H]`).
pub(crate) fn backward(tape: &Tape, dh_last: Vec<f32>) -> (Vec<f32>, Vec<f32>) {
    let Dims {
        batch,
        steps,
        hidden: n,
    } = tape.dims;
    let g4 = 4 * n;
    let state = batch * n;
    let mut dxp = vec![0.0f32; batch * steps * g4];
    let mut dwh = vec![0.0f32; n * g4];
    let mut dh = dh_last;
    // Every element is written before it is read (each step overwrites all of it).
    let mut dh_prev = vec![0.0f32; state];
    let mut dc = vec![0.0f32; state];
    for t in (0..steps).rev() {
        for b in 0..batch {
            let row = (b * steps + t) * g4;
            let da = &mut dxp[row..row + g4];
            let a = &tape.gates[(t * batch + b) * g4..(t * batch + b + 1) * g4];
            let c_now = &tape.cells[(t + 1) * state + b * n..(t + 1) * state + (b + 1) * n];
            let c_before = &tape.cells[t * state + b * n..t * state + (b + 1) * n];
            for j in 0..n {
                let (i, f, g, o) = (a[j], a[n + j], a[2 * n + j], a[3 * n + j]);
                let tc = c_now[j].tanh();
                let dhj = dh[b * n + j];
                let dcj = dc[b * n + j] + dhj * o * (1.0 - tc * tc);
                da[j] = dcj * g * i * (1.0 - i);
                da[n + j] = dcj * c_before[j] * f * (1.0 - f);
                da[2 * n + j] = dcj * i * (1.0 - g * g);
                da[3 * n + j] = dhj * tc * o * (1.0 - o);
                dc[b * n + j] = dcj * f;
            }
            let da = &dxp[row..row + g4];
            let h_before = &tape.hiddens[t * state + b * n..t * state + (b + 1) * n];
            for k in 0..n {
                let wrow = &tape.wh[k * g4..(k + 1) * g4];
                let dwrow = &mut dwh[k * g4..(k + 1) * g4];
                let hk = h_before[k];
                let mut acc = 0.0f32;
                for ((dw, w), d) in dwrow.iter_mut().zip(wrow).zip(da) {
                    *dw += hk * d;
                    acc += w * d;
                }
                dh_prev[b * n + k] = acc;
            }
        }
        std::mem::swap(&mut dh, &mut dh_prev);
    }
    (dxp, dwh)
}

/// The host copy of a backend tensor, as `f32`, with its dimensions.
fn to_host<B: Backend>(tensor: FloatTensor<B>) -> (Vec<f32>, Vec<usize>) {
    let data = read_sync(B::float_into_data(tensor))
        .expect("reading an LSTM operand from the backend failed");
    let dims = data.shape().to_vec();
    let values = data
        .try_into_vec_as::<f32>()
        .expect("LSTM operands are float tensors");
    (values, dims)
}

fn to_backend<B: Backend>(values: Vec<f32>, dims: &[usize], device: &B::Device) -> FloatTensor<B> {
    B::float_from_data(TensorData::new(values, dims.to_vec()), device)
}

/// The sizes of `xp` `[batch, steps, 4H]`; panics on a layout [`super::nets::FusedLstm`]
/// never builds.
fn dims_of(xp: &[usize], wh: &[usize]) -> Dims {
    assert!(
        xp.len() == 3 && wh.len() == 2 && wh[1] == 4 * wh[0] && xp[2] == wh[1],
        "LSTM operands: xp [batch, steps, 4H] and Wh [H, 4H], got {xp:?} and {wh:?}"
    );
    Dims {
        batch: xp[0],
        steps: xp[1],
        hidden: wh[0],
    }
}

/// Forward on any backend, optionally recording the tape.
fn run<B: Backend>(
    xp: FloatTensor<B>,
    wh: FloatTensor<B>,
    record: bool,
) -> (FloatTensor<B>, Option<Tape>) {
    let device = xp.device();
    let (xp, xp_dims) = to_host::<B>(xp);
    let (wh, wh_dims) = to_host::<B>(wh);
    let dims = dims_of(&xp_dims, &wh_dims);
    let (h, tape) = forward(&xp, &wh, dims, record);
    (
        to_backend::<B>(h, &[dims.batch, dims.hidden], &device),
        tape,
    )
}

/// The fused recurrence as a backend operation (see the module docs).
#[backend_extension(
    Flex,
    NdArray: cfg(feature = "ndarray"),
    Cube: cfg(any(feature = "cuda", feature = "wgpu")),
    Autodiff
)]
pub trait LstmBackend: Backend {
    /// Last hidden state `[batch, H]` of the LSTM over the input projections `xp`
    /// (`[batch, steps, 4H]`, gate blocks i, f, g, o) with recurrent weights `wh` (`[H, 4H]`).
    fn lstm_last_hidden(xp: FloatTensor<Self>, wh: FloatTensor<Self>) -> FloatTensor<Self> {
        run::<Self>(xp, wh, false).0
    }
}

impl LstmBackend for Flex {}

#[cfg(feature = "ndarray")]
#[allow(deprecated)]
impl LstmBackend for burn::backend::NdArray {}

#[cfg(any(feature = "cuda", feature = "wgpu"))]
impl LstmBackend for burn::backend::Cube {}

/// The backward step of [`LstmBackend::lstm_last_hidden`] under autodiff.
#[derive(Debug)]
struct LstmBackward;

impl<B: Backend> Backward<B, 2> for LstmBackward {
    type State = Arc<Tape>;

    fn backward(self, ops: Ops<Self::State, 2>, grads: &mut Gradients, _: &mut Checkpointer) {
        let [node_xp, node_wh] = ops.parents;
        let grad = grads.consume::<B>(&ops.node);
        let device = grad.device();
        let (dh, _) = to_host::<B>(grad);
        let tape = ops.state;
        let (dxp, dwh) = backward(&tape, dh);
        let Dims {
            batch,
            steps,
            hidden,
        } = tape.dims;
        if let Some(node) = node_xp {
            let dxp = to_backend::<B>(dxp, &[batch, steps, 4 * hidden], &device);
            grads.register::<B>(node.id, dxp);
        }
        if let Some(node) = node_wh {
            let dwh = to_backend::<B>(dwh, &[hidden, 4 * hidden], &device);
            grads.register::<B>(node.id, dwh);
        }
    }
}

impl<B: LstmBackend, C: CheckpointStrategy> LstmBackend for Autodiff<B, C> {
    fn lstm_last_hidden(xp: FloatTensor<Self>, wh: FloatTensor<Self>) -> FloatTensor<Self> {
        match LstmBackward
            .prepare::<C>([xp.node(), wh.node()])
            .compute_bound()
            .stateful()
        {
            OpsKind::Tracked(prep) => {
                let (h, tape) = run::<B>(xp.into_primitive(), wh.into_primitive(), true);
                prep.finish(Arc::new(tape.expect("recorded")), h)
            }
            OpsKind::UnTracked(prep) => prep.finish(B::lstm_last_hidden(
                xp.into_primitive(),
                wh.into_primitive(),
            )),
        }
    }
}

/// [`LstmBackend::lstm_last_hidden`] on high-level tensors: `xp` `[batch, steps, 4H]`,
/// `wh` `[H, 4H]` → `[batch, H]`.
pub(crate) fn lstm_last_hidden(xp: Tensor<3>, wh: Tensor<2>) -> Tensor<2> {
    Tensor::from_dispatch(<Dispatch as LstmBackend>::lstm_last_hidden(
        xp.into_dispatch(),
        wh.into_dispatch(),
    ))
}

#[cfg(test)]
mod tests {
    use burn::tensor::Distribution;

    use super::super::nets::FusedLstm;
    use super::super::train::test_lock as lock;
    use super::*;

    fn values<const D: usize>(t: Tensor<D>) -> Vec<f32> {
        t.into_data().try_into_vec::<f32>().unwrap()
    }

    fn assert_close(what: &str, a: &[f32], b: &[f32]) {
        assert_eq!(a.len(), b.len(), "{what}: lengths");
        let scale = b.iter().fold(1e-3f32, |m, v| m.max(v.abs()));
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            assert!(
                (x - y).abs() <= 1e-5 * scale.max(1.0),
                "{what}[{i}]: fused {x} vs composed {y}"
            );
        }
    }

    /// A layer, an input and the loss weights, on `device`.
    fn setup(device: &Device) -> (FusedLstm, Tensor<3>, Tensor<2>) {
        let lstm = FusedLstm::new(10, 15, device);
        let x = Tensor::<3>::random([4, 25, 10], Distribution::Normal(0.0, 1.0), device);
        let r = Tensor::<2>::random([4, 15], Distribution::Normal(0.0, 1.0), device);
        (lstm, x, r)
    }

    #[test]
    fn forward_matches_the_composed_tensor_ops() {
        let _lock = lock();
        let device = Device::flex();
        let (lstm, x, _) = setup(&device);
        let fused = values(lstm.forward(x.clone()));
        let composed = values(lstm.forward_composed(x));
        assert!(
            fused.iter().any(|v| v.abs() > 1e-3),
            "a trivial hidden state"
        );
        assert_close("h_T", &fused, &composed);
    }

    /// The handwritten backward pass gives the gradients autodiff gives through the composed
    /// operations, for the input and for all three parameter tensors.
    #[test]
    fn backward_matches_autodiff_through_the_composed_ops() {
        let _lock = lock();
        let device = Device::flex().autodiff();
        let (lstm, x, r) = setup(&device);
        let x = x.require_grad();
        let grads = |composed: bool| {
            let h = if composed {
                lstm.forward_composed(x.clone())
            } else {
                lstm.forward(x.clone())
            };
            let grads = (h * r.clone()).sum().backward();
            [
                x.grad(&grads).unwrap(),
                lstm.input
                    .weight
                    .val()
                    .grad(&grads)
                    .unwrap()
                    .reshape([-1, 1, 1]),
                lstm.input
                    .bias
                    .as_ref()
                    .unwrap()
                    .val()
                    .grad(&grads)
                    .unwrap()
                    .reshape([-1, 1, 1]),
                lstm.recurrent
                    .weight
                    .val()
                    .grad(&grads)
                    .unwrap()
                    .reshape([-1, 1, 1]),
            ]
            .map(values)
        };
        let (fused, composed) = (grads(false), grads(true));
        for ((name, f), c) in ["∂x", "∂Wx", "∂b", "∂Wh"].iter().zip(&fused).zip(&composed) {
            assert!(f.iter().any(|v| v.abs() > 1e-4), "{name} is all zero");
            assert_close(name, f, c);
        }
    }

    #[test]
    fn a_sequence_of_one_step_and_a_batch_of_one() {
        let _lock = lock();
        let device = Device::flex();
        let lstm = FusedLstm::new(3, 2, &device);
        let x = Tensor::<3>::random([1, 1, 3], Distribution::Normal(0.0, 1.0), &device);
        assert_close(
            "h_T",
            &values(lstm.forward(x.clone())),
            &values(lstm.forward_composed(x)),
        );
    }
}
