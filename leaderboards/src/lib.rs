//! # terrabench-leaderboards
//!
//! Re-scoring of submitted prediction files against fixed splits, and rendering of
//! boards. It arrives with the runner-and-leaderboards issue; until then it holds
//! nothing, on purpose: see `docs/roadmap.md`.
