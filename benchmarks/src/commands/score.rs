//! `terrabench score TASK --predictions FILE --out RUN_DIR`.

use std::io::Write;

use anyhow::Result;

use crate::cli::ScoreArgs;
use crate::runner::score::score_external;
use crate::task::Task;

/// Runs `score`.
pub fn run(args: &ScoreArgs, out: &mut dyn Write) -> Result<()> {
    let task = Task::open(&args.task)?;
    let window = args.window.index(&task)?;
    let results = score_external(
        &task,
        &args.predictions,
        &args.out,
        args.name.as_deref(),
        window,
        args.force.is_set(),
    )?;
    if args.json.is_set() {
        return super::print_json(out, &results);
    }
    super::bench::print_results(out, &results, Some(&args.out))
}
