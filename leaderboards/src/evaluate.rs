//! Verified scoring of a prediction file against a benchmark's [`Truth`]: the one function
//! that turns predictions into [`Scores`], used by the runner for its own models and by
//! boards and `score` for submissions.
