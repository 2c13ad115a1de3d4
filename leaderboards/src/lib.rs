//! # terrabench-leaderboards
//!
//! Re-scoring of submitted prediction files against fixed splits, and rendering of
//! boards. It arrives with the runner-and-leaderboards issue (see the README's Status);
//! until then the crate is intentionally empty.
