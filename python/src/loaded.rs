//! A task opened and audited once, with its windows: what `Task`'s folds and the
//! `Results` scored against it share.

use terrabench::runner::columns::TaskWindows;
use terrabench::task::Task as RunnerTask;

/// A task and its audited windows, shared by its folds' arrays and its results.
pub struct Loaded {
    /// The task (file, dataset manifest, split, benchmark id).
    pub task: RunnerTask,
    /// Its windows at the chosen length, with their data columns.
    pub windows: TaskWindows,
}
