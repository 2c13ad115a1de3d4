//! Which burn backend the nets run on.
//!
//! The default is `flex`, burn's pure-Rust CPU backend (SIMD + rayon): it builds offline and
//! was the fastest CPU backend on our shapes (docs/performance.md, "Neural backends").
//! The same model code runs elsewhere by cargo feature and the `TERRABENCH_BACKEND`
//! environment variable:
//!
//! | `TERRABENCH_BACKEND` | cargo feature of `terrabench-models` | device |
//! |---|---|---|
//! | `flex` (default) | — | `Device::flex()` |
//! | `ndarray` | `ndarray` | `Device::ndarray()` (deprecated in burn 0.22; for comparison) |
//! | `cuda` | `cuda` | `Device::cuda(0)` |
//! | `wgpu` | `wgpu` | `Device::wgpu(default)` |
//!
//! Determinism (same seed → same predictions) is promised on the CPU backends only.

use burn::prelude::Device;

/// Name of the selected backend (for results files).
pub fn backend_name() -> String {
    std::env::var("TERRABENCH_BACKEND").unwrap_or_else(|_| "flex".into())
}

/// The device inference runs on (no autodiff).
pub fn inference_device() -> Device {
    match backend_name().as_str() {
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
