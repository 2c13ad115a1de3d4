//! Which burn backend the nets run on.
//!
//! The default is `flex`, burn's pure-Rust CPU backend (SIMD + rayon): it builds offline
//! and was the fastest CPU backend on our shapes (docs/performance.md, "Neural training
//! speed"). The same model code runs elsewhere by cargo feature and the
//! `TERRABENCH_BACKEND` environment variable:
//!
//! | `TERRABENCH_BACKEND` | cargo feature of `terrabench-models` | device |
//! |---|---|---|
//! | `flex` (default) | — | `Device::flex()` |
//! | `ndarray` | `ndarray` | `Device::ndarray()` (deprecated in burn 0.22; for comparison) |
//! | `cuda` | `cuda` | `Device::cuda(0)` |
//! | `wgpu` | `wgpu` | `Device::wgpu(default)` |
//!
//! Determinism (same seed → same predictions) is promised on the CPU backends only. A
//! `TERRABENCH_BACKEND` naming a backend this build lacks falls back to `flex`;
//! [`backend_name`] says which one runs. The `cuda` and `wgpu` features are not built in
//! CI (no GPU there): they compile the same model code against those burn backends
//! (`cargo check -p terrabench-models --features wgpu` passes, which fetches the wgpu
//! crates from crates.io; `cuda` was not checked) but are untested. The LSTM recurrence
//! (`recurrence.rs`) runs on the host on every backend, so on a GPU it copies its operands
//! to the host and back on every call.

use burn::prelude::Device;

/// Name of the backend that actually runs (for results files).
pub fn backend_name() -> &'static str {
    match std::env::var("TERRABENCH_BACKEND").as_deref() {
        #[cfg(feature = "ndarray")]
        Ok("ndarray") => "ndarray",
        #[cfg(feature = "cuda")]
        Ok("cuda") => "cuda",
        #[cfg(feature = "wgpu")]
        Ok("wgpu") => "wgpu",
        _ => "flex",
    }
}

/// The device inference runs on (no autodiff).
pub fn inference_device() -> Device {
    match backend_name() {
        #[cfg(feature = "ndarray")]
        #[allow(deprecated)]
        "ndarray" => Device::ndarray(),
        #[cfg(feature = "cuda")]
        "cuda" => Device::cuda(0),
        #[cfg(feature = "wgpu")]
        "wgpu" => Device::wgpu(Default::default()),
        _ => Device::flex(),
    }
}

/// The device training runs on: [`inference_device`] with autodiff.
pub fn training_device() -> Device {
    inference_device().autodiff()
}
