//! The synthetic generator: its bags read back by Python's `mcap` and `rosbags`, and the
//! whole pipeline on them.

mod pipeline;
mod python;
