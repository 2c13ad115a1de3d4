//! # terrabench-core
//!
//! The small layer under every other terrabench crate: what the dataset, the models, the
//! leaderboards and the CLI all need and none of them owns.
//!
//! - [`rng`]: SplitMix64 with named streams, the one generator of splits, models and the
//!   bootstrap (fixed forever, so files are identical on every platform and release);
//! - [`csv`]: the one CSV line and field splitter (sensor files, metadata tables,
//!   prediction files);
//! - [`hash`]: SHA-256 of bytes, files, streams and JSON documents, as `sha256:` + hex;
//! - [`budget`]: the process-wide memory budget (`--max-memory`) and resident memory;
//! - [`output`]: staged, locked, never-destructive outputs and atomic file writes;
//! - [`progress`]: the progress-reporting trait long operations report to.
//!
//! ```
//! use terrabench_core::rng::{tag, SplitRng};
//! let mut a = SplitRng::stream(21, &[tag("folds")]);
//! let mut b = SplitRng::stream(21, &[tag("folds")]);
//! assert_eq!(a.next_u64(), b.next_u64());
//! assert_eq!(
//!     terrabench_core::hash::sha256_hex(b"abc"),
//!     "sha256:ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
//! );
//! ```

pub mod budget;
pub mod csv;
pub mod error;
pub mod hash;
pub mod output;
pub mod progress;
pub mod rng;

pub use error::{Error, Result};
pub use output::{Output, OutputKind};
pub use progress::{NoProgress, Progress};
